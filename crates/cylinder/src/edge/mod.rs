//! The image-edge estimate of §IV-B: the cylinder's two outlines in the colour image, found
//! with the point count's help, and the diameter between them.
//!
//! In the sphere's pixel window only: Canny on the colour pixels, probabilistic Hough; the segments parallel
//! to the long axis of the ellipse of the sphere's pixels; the cylinder centre point (the
//! representative point moved one point-count radius toward the axis, which images at the
//! click); the segments at an outline's distance from it (below the expected half-width plus
//! a margin); each scored by the Canny edgels on its line; the best line on each side, refined
//! to sub-pixel on the linearised colour image; the diameter from the two tangent planes
//! ([`silhouette_radius`]).

mod lines;
mod silhouette;

use nalgebra::Point3;
use opencv::core::{Mat, MatTraitManual, Vec3b, Vec4i, Vector};
use opencv::imgproc;
use rung_rgbd::{CameraModel, ColorImage};

pub use silhouette::{silhouette_radius, ImageLine};

use crate::{sphere_window, CylinderError, EdgeConfig, PointCountMeasurement, CENTROID_DEPTH_FRACTION};
use lines::{best_pair, refine, Choice, Gate, LinearWindow};

/// Where to look for the outlines, from a point-count measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeSeed {
    /// The click (column, row): the image of the representative point and of the cylinder
    /// centre point behind it.
    pub u: f64,
    /// The click's row.
    pub v: f64,
    /// The sphere's centre (optical frame, m), on the click's ray at the depth of the centroid
    /// of its points; the range to the axis is taken as its range plus
    /// `(1 - CENTROID_DEPTH_FRACTION)` of a radius.
    pub sphere_center: Point3<f64>,
    /// The sphere's radius, m.
    pub sphere_radius_m: f64,
    /// The cylinder's radius from the point count, m.
    pub radius_m: f64,
    /// Image angle of the long axis of the ellipse of the sphere's pixels (radians in `[0, pi)`,
    /// from the image's x axis).
    pub axis_angle_rad: f64,
}

impl EdgeSeed {
    /// The seed of a point-count measurement whose diameter is `point_diameter_m`.
    pub fn new(m: &PointCountMeasurement, point_diameter_m: f64) -> Self {
        EdgeSeed {
            u: m.representative.u,
            v: m.representative.v,
            sphere_center: m.sphere.center,
            sphere_radius_m: m.sphere.radius,
            radius_m: 0.5 * point_diameter_m,
            axis_angle_rad: m.sphere.pixels.long_axis().0,
        }
    }

    /// The same seed for another frame's click `(u, v)` at the same depth: for a frame whose
    /// depth failed, seed it from the nearest frame of the approach whose depth did not.
    ///
    /// ```
    /// use rung_cylinder::EdgeSeed;
    /// let camera = rung_rgbd::CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
    /// let seed = EdgeSeed { u: 319.5, v: 239.5, sphere_center: nalgebra::Point3::new(0.0, 0.0, 1.0), sphere_radius_m: 0.08, radius_m: 0.01, axis_angle_rad: 0.0 };
    /// let moved = seed.at_click(&camera, 419.5, 239.5);
    /// assert!((moved.sphere_center.x - 0.2).abs() < 1e-12 && moved.sphere_center.z == 1.0);
    /// ```
    pub fn at_click(&self, camera: &CameraModel, u: f64, v: f64) -> Self {
        EdgeSeed { u, v, sphere_center: camera.back_project(u, v, self.sphere_center.z), ..*self }
    }
}

/// One frame's edge estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeEstimate {
    /// The diameter between the two outlines, m.
    pub diameter_m: f64,
    /// The two refined outlines as pixel segments `((u, v), (u, v))` over their edge samples
    /// (image coordinates, for overlays and markers): the upper (or, for a steep axis, the
    /// right) outline first.
    pub lines: [((f64, f64), (f64, f64)); 2],
    /// Canny edgels on each outline's Hough line.
    pub edgels: [usize; 2],
    /// Range from the camera centre to the axis along the click's ray, m.
    pub axis_range_m: f64,
    /// The processed window `(u0, v0, u1, v1)`, inclusive.
    pub window: (u32, u32, u32, u32),
    /// Hough segments that passed the angle and distance tests.
    pub candidates: usize,
}

/// The edge estimator for one camera's colour images.
#[derive(Debug, Clone)]
pub struct EdgeEstimator {
    /// The colour camera's model.
    pub camera: CameraModel,
    /// Its settings.
    pub config: EdgeConfig,
    linear: [f32; 256],
}

impl EdgeEstimator {
    /// An estimator for colour images of `camera`.
    pub fn new(camera: &CameraModel, config: EdgeConfig) -> Self {
        let mut linear = [0f32; 256];
        for (g, l) in linear.iter_mut().enumerate() {
            *l = (g as f64 / 255.0).powf(config.color_gamma) as f32;
        }
        EdgeEstimator { camera: camera.clone(), config, linear }
    }

    /// The edge estimate of the frame whose point-count measurement is `m` (diameter
    /// `point_diameter_m` by the point count).
    pub fn estimate(
        &self,
        color: &ColorImage,
        m: &PointCountMeasurement,
        point_diameter_m: f64,
    ) -> Result<EdgeEstimate, CylinderError> {
        self.estimate_seeded(color, &EdgeSeed::new(m, point_diameter_m))
    }

    /// The edge estimate around `seed`.
    ///
    /// ```
    /// use rung_cylinder::{EdgeEstimator, EdgeSeed};
    /// use rung_rgbd::{CameraModel, ColorImage};
    /// let camera = CameraModel::pinhole(640, 480, 570.0, 570.0, 319.5, 239.5);
    /// // A grey band on rows 230..=249 (outlines at 229.5 and 249.5: 20 px) across the image.
    /// let mut color = ColorImage::new(640, 480);
    /// for v in 230..250 { for u in 0..640 { color.set(u, v, [200, 200, 200]); } }
    /// let seed = EdgeSeed { u: 319.5, v: 239.5, sphere_center: nalgebra::Point3::new(0.0, 0.0, 1.0), sphere_radius_m: 0.08, radius_m: 0.017, axis_angle_rad: 0.0 };
    /// let e = EdgeEstimator::new(&camera, Default::default()).estimate_seeded(&color, &seed).unwrap();
    /// // 20 px at the axis's range (1 m + 0.785 r) is 2 r; a hard step is found within 0.2 px.
    /// let expected = 20.0 / 570.0 * (1.0 + 0.785 * 0.0175);
    /// assert!((e.diameter_m - expected).abs() < 0.2 / 570.0, "{}", e.diameter_m);
    /// ```
    pub fn estimate_seeded(&self, color: &ColorImage, seed: &EdgeSeed) -> Result<EdgeEstimate, CylinderError> {
        let fail = |reason: String| CylinderError::EdgeFailed { u: seed.u, v: seed.v, reason };
        let camera = &self.camera;
        if (color.width, color.height) != (camera.width, camera.height) {
            return Err(rung_rgbd::RgbdError::SizeMismatch {
                what: "colour image".into(),
                found_width: color.width,
                found_height: color.height,
                against: "the camera".into(),
                width: camera.width,
                height: camera.height,
            }
            .into());
        }
        let (r, big_r) = (seed.radius_m, seed.sphere_radius_m);
        if !(r > 0.0 && r < big_r) {
            return Err(fail(format!(
                "the point count's diameter {:.1} mm is not within (0, {:.0}) mm, so there is no outline to look for",
                2e3 * r,
                2e3 * big_r
            )));
        }
        let c = seed.sphere_center;
        let (u0, v0, u1, v1) =
            sphere_window(camera, &c, big_r).ok_or_else(|| fail("the sphere is off the image".into()))?;
        let (w, h) = ((u1 - u0 + 1) as usize, (v1 - v0 + 1) as usize);
        let (rgb, linear) = self.window_pixels(color, (u0, v0, u1, v1));

        // The expected image of the cylinder, from the point count.
        let focal = 0.5 * (camera.fx + camera.fy);
        let range = c.coords.norm();
        let range_per_radius = (1.0 - CENTROID_DEPTH_FRACTION) * range / c.z;
        let axis_range = range + range_per_radius * r;
        let half_width_px = focal * r / (axis_range * axis_range - r * r).sqrt();
        let strip_px = 2.0 * (big_r * big_r - r * r).sqrt() * focal / c.z;
        let cfg = &self.config;

        let opencv = |e: opencv::Error| fail(format!("OpenCV: {}", e.message));
        // Canny on the colour window: OpenCV takes, at each pixel, the channel of the largest
        // gradient, so an outline whose colours differ at equal brightness is still an edge.
        let rgb_mat = Mat::new_rows_cols_with_bytes::<Vec3b>(h as i32, w as i32, &rgb).map_err(opencv)?;
        let mut edges = Mat::default();
        imgproc::canny(&rgb_mat, &mut edges, cfg.canny_low, cfg.canny_high, cfg.canny_aperture, true)
            .map_err(opencv)?;
        // Edgels whose gradient is not across the axis cannot lie on an outline: dropped
        // before the Hough transform (fewer votes to cast, no crossing edges in the scores).
        let axis = (seed.axis_angle_rad.cos(), seed.axis_angle_rad.sin());
        let window = LinearWindow { width: w, height: h, data: &linear };
        let cos_limit = cfg.edgel_max_angle_deg.to_radians().cos();
        let edge_bytes = edges.data_bytes_mut().map_err(opencv)?;
        let mut edgels: Vec<(f32, f32)> = Vec::new();
        for (i, e) in edge_bytes.iter_mut().enumerate().filter(|(_, e)| **e != 0) {
            let (x, y) = (i % w, i / w);
            if window.gradient_across(x, y, axis) >= cos_limit {
                edgels.push((x as f32, y as f32));
            } else {
                *e = 0;
            }
        }
        let mut segments = Vector::<Vec4i>::new();
        imgproc::hough_lines_p(
            &edges,
            &mut segments,
            cfg.hough_rho_px,
            cfg.hough_theta_deg.to_radians(),
            ((cfg.hough_votes_fraction * strip_px).round() as i32).max(2),
            cfg.min_segment_fraction * strip_px,
            cfg.max_gap_px,
        )
        .map_err(opencv)?;
        let gate = Gate {
            axis,
            centre: (seed.u - u0 as f64, seed.v - v0 as f64),
            max_angle_rad: cfg.max_angle_deg.to_radians(),
            min_distance_px: cfg.min_distance_fraction * half_width_px,
            max_distance_px: half_width_px + cfg.distance_margin_px,
            edgel_distance_px: cfg.edgel_distance_px,
        };
        // Each candidate refined to sub-pixel, so the pair's width is measured, not quantised.
        let candidates: Vec<_> = segments
            .iter()
            .filter_map(|s| gate.candidate([s[0], s[1], s[2], s[3]], &edgels))
            .filter_map(|c| {
                let (line, span, _) = refine(&c.line, &edgels, cfg.edgel_distance_px, cfg.refine_search_px, &window)?;
                Some(lines::Candidate { line, distance_px: line.signed_distance(gate.centre).abs(), span, ..c })
            })
            .collect();
        let sides = if axis.0.abs() >= axis.1.abs() { ["upper", "lower"] } else { ["right", "left"] };
        let max_width_error_px = cfg.max_width_error_fraction * 2.0 * half_width_px;
        let pair = match best_pair(&candidates, half_width_px, cfg.edgel_tie_fraction, max_width_error_px) {
            Choice::Pair(pair) => pair,
            Choice::MissingSide(side) => {
                return Err(fail(format!(
                    "no edge segment within {:.1} deg of the cylinder's axis and {:.1}..{:.1} px from the centre on its {} side ({} segments in all); the outline is too faint or hidden",
                    cfg.max_angle_deg,
                    gate.min_distance_px,
                    gate.max_distance_px,
                    sides[side],
                    segments.len()
                )))
            }
            Choice::NoPair => {
                return Err(fail(format!(
                    "no pair of outlines {:.1} +- {max_width_error_px:.1} px apart (the point count's width) among {} candidates",
                    2.0 * half_width_px,
                    candidates.len()
                )))
            }
        };
        let min_edgels = (cfg.min_edgels_fraction * strip_px).ceil() as usize;
        if let Some((side, b)) = pair.iter().enumerate().find(|(_, b)| b.edgels < min_edgels) {
            return Err(fail(format!(
                "the best {} outline has {} edgels, at least {min_edgels} needed (a fraction {} of the {strip_px:.0} px strip)",
                sides[side], b.edgels, cfg.min_edgels_fraction
            )));
        }
        let image_line = |c: &lines::Candidate| ImageLine {
            point: (c.line.point.0 + u0 as f64, c.line.point.1 + v0 as f64),
            ..c.line
        };
        let refined = [image_line(&pair[0]), image_line(&pair[1])];
        let spans = [pair[0].span, pair[1].span];
        let counts = [pair[0].edgels, pair[1].edgels];
        let angle = refined[0].angle_to(&refined[1]).to_degrees();
        if angle > cfg.max_angle_deg {
            return Err(fail(format!(
                "the two outlines are {angle:.1} deg from parallel (at most {:.1})",
                cfg.max_angle_deg
            )));
        }
        let ray = camera.ray(seed.u, seed.v);
        let radius = silhouette_radius(camera, &refined, &ray, range, range_per_radius)
            .filter(|r| *r > 0.0 && *r < big_r)
            .ok_or_else(|| fail(format!("the outlines give no diameter within (0, {:.0}) mm", 2e3 * big_r)))?;
        let segment = |i: usize| (refined[i].at(spans[i].0), refined[i].at(spans[i].1));
        Ok(EdgeEstimate {
            diameter_m: 2.0 * radius,
            lines: [segment(0), segment(1)],
            edgels: counts,
            axis_range_m: range + range_per_radius * radius,
            window: (u0, v0, u1, v1),
            candidates: candidates.len(),
        })
    }

    /// The window's 8-bit RGB bytes and their linearised values (`(g / 255)^gamma`).
    fn window_pixels(&self, color: &ColorImage, (u0, v0, u1, v1): (u32, u32, u32, u32)) -> (Vec<u8>, Vec<f32>) {
        let n = ((u1 - u0 + 1) * (v1 - v0 + 1) * 3) as usize;
        let mut rgb = Vec::with_capacity(n);
        for v in v0..=v1 {
            let start = ((v * color.width + u0) * 3) as usize;
            let end = ((v * color.width + u1 + 1) * 3) as usize;
            rgb.extend_from_slice(&color.data[start..end]);
        }
        let linear = rgb.iter().map(|&g| self.linear[g as usize]).collect();
        (rgb, linear)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The standard normal distribution function (erf by Abramowitz-Stegun 7.1.26, |error| <
    /// 1.5e-7).
    pub(crate) fn normal_cdf(x: f64) -> f64 {
        let z = x / std::f64::consts::SQRT_2;
        let t = 1.0 / (1.0 + 0.3275911 * z.abs());
        let poly = ((((1.061405429 * t - 1.453152027) * t + 1.421413741) * t - 0.284496736) * t + 0.254829592) * t;
        let erf = (1.0 - poly * (-z * z).exp()).copysign(z);
        0.5 * (1.0 + erf)
    }

    const F: f64 = 570.0;
    const BLUR_PX: f64 = 0.8;

    /// A horizontal pipe of radius `r` whose axis passes through `(x, y, z)` (optical frame), in
    /// front of a background, imaged with a Gaussian blur of `BLUR_PX` in linear light, gamma
    /// 2.2, 8 bits and +-1 level of deterministic noise. Returns the image, the outlines' rows
    /// and a seed whose point-count radius is 4 % too large (the point count's error on thin
    /// pipes far away).
    fn pipe_image(
        r: f64,
        y: f64,
        z: f64,
        background: impl Fn(f64, f64) -> [f64; 3],
    ) -> (ColorImage, [f64; 2], EdgeSeed) {
        let camera = CameraModel::pinhole(640, 480, F, F, 319.5, 239.5);
        // The tangent rays in the y-z plane: the centre's direction +- asin(r / D).
        let (d, centre) = (y.hypot(z), y.atan2(z));
        let half = (r / d).asin();
        let rows = [239.5 + F * (centre - half).tan(), 239.5 + F * (centre + half).tan()];
        let pipe = [0.55, 0.35, 0.2];
        let mut image = ColorImage::new(640, 480);
        let mut state = 12345u64;
        for v in 0..480u32 {
            let inside = normal_cdf((v as f64 - rows[0]) / BLUR_PX) - normal_cdf((v as f64 - rows[1]) / BLUR_PX);
            for u in 0..640u32 {
                let bg = background(u as f64, v as f64);
                let rgb: [u8; 3] = std::array::from_fn(|c| {
                    state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    let noise = (state >> 62) as f64 - 1.5; // -1.5, -0.5, 0.5, 1.5
                    let linear = bg[c] + (pipe[c] - bg[c]) * inside;
                    (255.0 * linear.powf(1.0 / 2.2) + 0.67 * noise).round().clamp(0.0, 255.0) as u8
                });
                image.set(u, v, rgb);
            }
        }
        let (u, v) = (300.0, 239.5 + F * y / z);
        let seed = EdgeSeed {
            u,
            v,
            sphere_center: camera.back_project(u, v, z - (1.0 - CENTROID_DEPTH_FRACTION) * r),
            sphere_radius_m: 0.08,
            radius_m: 1.04 * r,
            axis_angle_rad: 0.0,
        };
        (image, rows, seed)
    }

    fn estimator() -> EdgeEstimator {
        EdgeEstimator::new(&CameraModel::pinhole(640, 480, F, F, 319.5, 239.5), EdgeConfig::default())
    }

    #[test]
    fn two_blurred_outlines_give_the_exact_diameter() {
        // 18 mm at 1.5 m: 6.84 px wide; 2 mm is 0.76 px, the sub-pixel location must do better.
        // And 48 mm at 0.9 m, 0.1 m below the optical axis (the outlines at 0.93 and 0.51 of a
        // pixel off the pixel grid).
        for (r, y, z) in [(0.009, 0.013, 1.5), (0.024, 0.1, 0.9)] {
            let (image, rows, seed) = pipe_image(r, y, z, |_, _| [0.2, 0.25, 0.3]);
            let e = estimator().estimate_seeded(&image, &seed).unwrap();
            assert!((e.diameter_m - 2.0 * r).abs() < 6e-5, "{} mm for {} mm", e.diameter_m * 1e3, 2e3 * r);
            for (line, row) in e.lines.iter().zip(rows) {
                assert!((line.0 .1 - row).abs() < 0.02 && (line.1 .1 - row).abs() < 0.02, "{line:?} vs {row}");
            }
            let expected_range = z * (((seed.u - 319.5) / F).powi(2) + (y / z).powi(2) + 1.0).sqrt();
            assert!((e.axis_range_m - expected_range).abs() < 1e-4, "{}", e.axis_range_m);
        }
    }

    #[test]
    fn distractor_edges_are_rejected() {
        let (r, y, z) = (0.013, 0.0, 1.2);
        // Outlines 6.18 px either side of the centre (6.43 expected from the seed); a wall
        // corner 11 px below the centre (beyond the half-width and the 3 px margin), with more
        // contrast than the pipe, and a shadow line crossing the pipe at 20 degrees.
        let corner = 239.5 + 11.0;
        let slope = 20f64.to_radians().tan();
        let background = |u: f64, v: f64| {
            let mut bg = if v > corner { [0.8, 0.8, 0.8] } else { [0.2, 0.25, 0.3] };
            if (v - 239.5 - slope * (u - 300.0)).abs() < 2.0 {
                bg = [0.02, 0.02, 0.02];
            }
            bg
        };
        let (image, _, seed) = pipe_image(r, y, z, background);
        let e = estimator().estimate_seeded(&image, &seed).unwrap();
        assert!((e.diameter_m - 2.0 * r).abs() < 2e-4, "{} mm {e:?}", e.diameter_m * 1e3);
        // The corner 9.5 px below the centre with a 5 px margin: within the gate, as long as
        // the outline, but the pair it makes is 15.67 px wide against the 12.83 px the point
        // count expects (the true pair: 12.35 px), so it is rejected.
        let corner = 239.5 + 9.5;
        let background = |_: f64, v: f64| if v > corner { [0.8, 0.8, 0.8] } else { [0.2, 0.25, 0.3] };
        let (image, _, seed) = pipe_image(r, y, z, background);
        let config = EdgeConfig { distance_margin_px: 5.0, ..Default::default() };
        let e = EdgeEstimator::new(&estimator().camera, config).estimate_seeded(&image, &seed).unwrap();
        assert!(e.candidates >= 3, "{e:?}");
        assert!((e.diameter_m - 2.0 * r).abs() < 2e-4, "{} mm", e.diameter_m * 1e3);
    }

    #[test]
    fn failures_are_errors_naming_the_pixel() {
        let (_, _, seed) = pipe_image(0.013, 0.0, 1.2, |_, _| [0.2, 0.25, 0.3]);
        let blank = ColorImage::new(640, 480);
        let e = estimator().estimate_seeded(&blank, &seed).unwrap_err().to_string();
        assert!(e.contains("pixel (300.0, 239.5)") && e.contains("upper side") && !e.contains('\n'), "{e}");
        let e = estimator().estimate_seeded(&blank, &EdgeSeed { radius_m: 0.0, ..seed }).unwrap_err().to_string();
        assert!(e.contains("diameter 0.0 mm"), "{e}");
        let e = estimator().estimate_seeded(&ColorImage::new(320, 240), &seed).unwrap_err().to_string();
        assert!(e.contains("320x240") || e.contains("320"), "{e}");
    }
}
