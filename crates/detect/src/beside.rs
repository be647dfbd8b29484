//! What lies beside a candidate, across its axis: a surface receding from its outline.
//!
//! A board's or a table top's front edge, seen from above or below, shows its top or its
//! underside beside it: a surface that starts at the edge's outline and runs away from the
//! camera, steeply in depth for what it covers in the image. A rung has nothing beside it but
//! what stands behind it (a wall, facing the camera) or nothing at all. Over the middle half of
//! a candidate (its ends meet the rails) the readings up to [`BAND_M`] beyond its outline on
//! each side are fitted with a line of depth behind the axis against distance across it; a
//! side whose line turns more than the configured angle from facing the camera, on the band's
//! outer half too (readings just beyond the outline and a wall behind make a steep line only
//! together), and whose readings just beyond the outline reach near the candidate, holds such a
//! surface.

use nalgebra::{Point3, Unit, Vector3};
use rung_rgbd::{CameraModel, DepthImage, PixelRays};

/// How far beyond a candidate's outline (across its axis, m) the readings beside it are taken:
/// a board's top seen 15 deg from its plane covers 13 mm of it per 5 cm of depth.
pub(crate) const BAND_M: f64 = 0.05;
/// The readings nearest the outline: within this of it (m) ...
const INNER_M: f64 = 0.015;
/// ... and not in the outline's own mixed and flying pixels, within this fraction of the
/// radius of it or [`OUTLINE_MARGIN_PX`], whichever is wider.
const OUTLINE_MARGIN: f64 = 0.3;
const OUTLINE_MARGIN_PX: f64 = 3.0;
/// A surface spreads across the band, its readings' distances from the outline by at least
/// this std (m; evenly over the band, 14 mm): flying pixels trail behind the outline itself.
const MIN_SPREAD_M: f64 = 0.008;
/// Readings beside the candidate farther behind its axis (m) than this are the scene behind
/// (a board's top seen 10 deg from its plane runs 0.28 m deep within the band).
const DEPTH_WINDOW_M: f64 = 0.4;
/// A side needs this many readings for its line ...
const MIN_READINGS: usize = 20;
/// ... and this many just beyond the outline.
const MIN_INNER_READINGS: usize = 10;
/// The band's outer half is judged on its own with at least this many readings there (fewer:
/// the surface's far part is lost, and the whole band's line stands).
const MIN_OUTER_READINGS: usize = 10;
/// The readings just beyond the outline reach the candidate when their median lies within this
/// many diameters (and three depth sigmas) behind its axis.
const REACH_DIAMETERS: f64 = 3.0;

/// A surface receding beside a candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RecedingSurface {
    /// Its readings beside the candidate.
    pub readings: usize,
    /// How far it turns from facing the camera (deg): 90 runs along the line of sight.
    pub angle_deg: f64,
    /// The median depth behind the axis of its readings just beyond the outline (m).
    pub behind_m: f64,
}

/// Least-squares sums of the line `q = a + b x`.
#[derive(Debug, Default)]
struct LineSums {
    n: f64,
    x: f64,
    xx: f64,
    q: f64,
    xq: f64,
}

impl LineSums {
    fn add(&mut self, x: f64, q: f64) {
        self.n += 1.0;
        self.x += x;
        self.xx += x * x;
        self.q += q;
        self.xq += x * q;
    }

    /// The readings' std across (m).
    fn spread(&self) -> f64 {
        (self.xx / self.n - (self.x / self.n).powi(2)).max(0.0).sqrt()
    }

    /// The slope `b`, when the readings spread across.
    fn slope(&self) -> Option<f64> {
        let den = self.n * self.xx - self.x * self.x;
        (den > 1e-12 * self.n * self.n).then(|| (self.n * self.xq - self.x * self.q) / den)
    }
}

/// The candidate whose surroundings are read: its axis through `center` along `axis`, the
/// middle half `half_length` either side of the centre, its `diameter` (optical frame, m).
pub(crate) struct Beside<'a> {
    pub camera: &'a CameraModel,
    pub rays: &'a PixelRays,
    pub center: Point3<f64>,
    pub axis: Unit<Vector3<f64>>,
    pub half_length: f64,
    pub diameter: f64,
    /// The depth noise's sigma at the candidate's range (m).
    pub sigma: f64,
}

impl Beside<'_> {
    /// The first side of the candidate on which a surface recedes by more than `min_angle_deg`
    /// from facing the camera and reaches its outline; `None` when neither does.
    pub fn receding_surface(&self, depth: &DepthImage, min_angle_deg: f64) -> Option<RecedingSurface> {
        let r = 0.5 * self.diameter;
        let view = self.center.coords.normalize();
        let across = Unit::try_new(view.cross(&self.axis), 1e-9)?;
        let behind = Unit::try_new(view - self.axis.as_ref() * view.dot(&self.axis), 1e-9)?;
        let mut sums = [LineSums::default(), LineSums::default()];
        // The band's outer half alone: a surface receding from the outline still recedes there,
        // where readings just beyond the outline and a wall behind make a steep line only
        // together.
        let mut outer = [LineSums::default(), LineSums::default()];
        let mut inner: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let (u0, v0, u1, v1) = self.window(depth, r + BAND_M)?;
        let pixel_m = self.center.z / self.camera.fx.max(self.camera.fy);
        let margin = (OUTLINE_MARGIN * r).max(OUTLINE_MARGIN_PX * pixel_m);
        // Every second pixel of every second row, as the line scans read.
        for v in (v0..=v1).step_by(2) {
            for u in (u0..=u1).step_by(2) {
                let z = depth.data[(v * depth.width + u) as usize];
                if z.is_nan() || z <= 0.0 {
                    continue;
                }
                let (x, y) = self.rays.get(u, v);
                let p = Vector3::new((x * z) as f64, (y * z) as f64, z as f64) - self.center.coords;
                if p.dot(&self.axis).abs() > self.half_length {
                    continue;
                }
                let (s, q) = (p.dot(&across), p.dot(&behind));
                let out = s.abs() - r;
                if out <= margin || out > BAND_M || q <= -r || q > DEPTH_WINDOW_M {
                    continue;
                }
                let side = usize::from(s > 0.0);
                sums[side].add(out, q);
                if out > 0.5 * BAND_M {
                    outer[side].add(out, q);
                }
                if out <= INNER_M {
                    inner[side].push(q);
                }
            }
        }
        let min_slope = min_angle_deg.to_radians().tan();
        let reach = REACH_DIAMETERS * self.diameter + 3.0 * self.sigma;
        (0..2).find_map(|side| {
            let (line, near) = (&sums[side], &mut inner[side]);
            let n = line.n as usize;
            if n < MIN_READINGS || near.len() < MIN_INNER_READINGS || line.spread() < MIN_SPREAD_M {
                return None;
            }
            let slope = line.slope()?;
            let outer_steep =
                outer[side].n < MIN_OUTER_READINGS as f64 || outer[side].slope().is_some_and(|b| b >= min_slope);
            near.sort_by(f64::total_cmp);
            let behind_m = near[near.len() / 2];
            (slope >= min_slope && outer_steep && behind_m <= reach).then_some(RecedingSurface {
                readings: n,
                angle_deg: slope.atan().to_degrees(),
                behind_m,
            })
        })
    }

    /// The image rectangle that holds the middle half's readings within `reach` of the axis.
    fn window(&self, depth: &DepthImage, reach: f64) -> Option<(u32, u32, u32, u32)> {
        let ends = [-1.0, 1.0].map(|sign| self.center + self.axis.as_ref() * (sign * self.half_length));
        if ends.iter().any(|p| p.z <= reach + 0.05) {
            return None;
        }
        let margin = self.camera.fx.max(self.camera.fy) * reach / (ends[0].z.min(ends[1].z) - reach) + 2.0;
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for p in &ends {
            let (u, v) = self.camera.project(p)?;
            lo = (lo.0.min(u - margin), lo.1.min(v - margin));
            hi = (hi.0.max(u + margin), hi.1.max(v + margin));
        }
        let clamp = |x: f64, max: u32| x.clamp(0.0, (max - 1) as f64) as u32;
        let (u0, u1) = (clamp(lo.0.floor(), depth.width), clamp(hi.0.ceil(), depth.width));
        let (v0, v1) = (clamp(lo.1.floor(), depth.height), clamp(hi.1.ceil(), depth.height));
        (u0 < u1 && v0 < v1).then_some((u0, v0, u1, v1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn camera() -> CameraModel {
        CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5)
    }

    /// A depth image of a level board `thickness` thick whose front face stands `z` m ahead,
    /// its top `top_below_m` below the camera (negative: above), reaching `depth_m` back to a
    /// wall; the camera level.
    fn board(thickness: f64, z: f64, top_below_m: f64, depth_m: f64) -> DepthImage {
        let camera = camera();
        let mut image = DepthImage::new(640, 480);
        let wall = z + depth_m;
        for v in 0..480 {
            for u in 0..640 {
                let ray = camera.ray(u as f64, v as f64);
                let ray = ray / ray.z;
                let (x_extent, mut t) = (0.3, wall);
                // The front face: y (down) from top_below to top_below + thickness at depth z.
                let y = ray.y * z;
                if (top_below_m..=top_below_m + thickness).contains(&y) && (ray.x * z).abs() < x_extent {
                    t = z;
                } else {
                    // The top face (y = top_below, seen from above) or the underside (y =
                    // top_below + thickness, seen from below), between z and the wall.
                    for face in [top_below_m, top_below_m + thickness] {
                        if ray.y.abs() > 1e-9 {
                            let d = face / ray.y;
                            if d > z && d < wall && (ray.x * d).abs() < x_extent {
                                t = t.min(d);
                            }
                        }
                    }
                }
                image.set(u, v, t as f32);
            }
        }
        image
    }

    fn beside<'a>(camera: &'a CameraModel, rays: &'a PixelRays, center: Point3<f64>, d: f64) -> Beside<'a> {
        Beside {
            camera,
            rays,
            center,
            axis: Vector3::x_axis(),
            half_length: 0.1,
            diameter: d,
            sigma: 0.0063 * center.z * center.z,
        }
    }

    #[test]
    fn a_board_seen_from_above_has_its_top_receding_beside_it() {
        let (camera, t, z) = (camera(), 0.025, 1.2);
        let rays = PixelRays::new(&camera);
        // The board's top 0.3 m below the camera: its top face recedes above its front edge.
        let depth = board(t, z, 0.3, 0.3);
        let centre = Point3::new(0.0, 0.3 + t / 2.0, z + t / 2.0);
        let found = beside(&camera, &rays, centre, t).receding_surface(&depth, 63.0).expect("the top face");
        // The top seen 14 deg from its plane turns 76 deg from facing the camera.
        assert!((found.angle_deg - 76.0).abs() < 4.0, "{found:?}");
        assert!(found.behind_m < 0.05, "{found:?}");
    }

    #[test]
    fn a_rung_before_a_wall_has_nothing_receding_beside_it() {
        let (camera, d, z) = (camera(), 0.03, 1.2);
        let rays = PixelRays::new(&camera);
        let mut depth = DepthImage::new(640, 480);
        let centre = Point3::new(0.0, 0.2, z);
        // A wall 4 cm behind the rung's back, and the rung's front.
        for v in 0..480 {
            for u in 0..640 {
                let ray = camera.ray(u as f64, v as f64);
                let ray = ray / ray.z;
                let on_rung = (ray.y * z - centre.y).abs() < d / 2.0 && (ray.x * z).abs() < 0.2;
                depth.set(u, v, if on_rung { (z - d / 2.0) as f32 } else { (z + d / 2.0 + 0.04) as f32 });
            }
        }
        assert_eq!(beside(&camera, &rays, centre, d).receding_surface(&depth, 63.0), None);
        // Nothing at all behind it.
        let mut alone = DepthImage::new(640, 480);
        for (i, z) in depth.data.iter().enumerate() {
            if *z < 1.2 {
                alone.data[i] = *z;
            }
        }
        assert_eq!(beside(&camera, &rays, centre, d).receding_surface(&alone, 63.0), None);
        // Seen close (0.6 m) with flying pixels trailing from both outlines to a wall 0.5 m
        // behind, over the two pixel rows beyond each, and the axis estimated 4 mm off.
        let z = 0.6;
        let centre = Point3::new(0.0, 0.1, z);
        let mut flying = DepthImage::new(640, 480);
        for v in 0..480 {
            for u in 0..640 {
                let ray = camera.ray(u as f64, v as f64);
                let ray = ray / ray.z;
                let (across, along) = ((ray.y * z - centre.y).abs(), (ray.x * z).abs());
                let pixel = z / 570.3;
                let t = if across < d / 2.0 && along < 0.2 {
                    z - d / 2.0
                } else if across < d / 2.0 + 2.0 * pixel && along < 0.2 {
                    // Anywhere between the rung's front and the wall.
                    z - d / 2.0 + 0.5 * ((u * 37 + v * 11) % 97) as f64 / 97.0
                } else {
                    z + 0.5
                };
                flying.set(u, v, t as f32);
            }
        }
        let off = Point3::new(0.0, centre.y + 0.004, z);
        assert_eq!(beside(&camera, &rays, off, d).receding_surface(&flying, 63.0), None);
    }

    #[test]
    fn a_rung_s_own_flank_beside_a_misplaced_axis_is_not_a_receding_surface() {
        // A 48 mm rung 0.9 m ahead and 0.3 m below a level camera, its axis estimated 10 mm too
        // high and its diameter 44 mm (as when its lower half is hidden): its lower flank,
        // steep near its outline, lies beyond the estimated outline, in front of the axis. With
        // the wall 0.35 m behind, a line from the flank to the wall is steep.
        let camera = camera();
        let rays = PixelRays::new(&camera);
        let (d, centre) = (0.048, Point3::new(0.0, 0.3, 0.9));
        let mut depth = DepthImage::new(640, 480);
        crate::paint_pipe(&camera, &mut depth, &centre, &Vector3::x(), d, 0.4);
        for t in depth.data.iter_mut().filter(|t| **t == 0.0) {
            *t = (centre.z + 0.35) as f32;
        }
        let misplaced = beside(&camera, &rays, centre - Vector3::y() * 0.010, 0.044);
        assert_eq!(misplaced.receding_surface(&depth, 63.0), None);
    }

    proptest! {
        /// The line's slope is the angle of a plane receding at any angle from facing the
        /// camera, whatever its offset.
        #[test]
        fn the_slope_of_a_line_is_recovered(angle in 1.0f64..85.0, offset in -0.05f64..0.2) {
            let slope = angle.to_radians().tan();
            let mut line = LineSums::default();
            for i in 0..30 {
                let x = 0.004 + 0.0015 * i as f64;
                line.add(x, offset + slope * x);
            }
            let fitted = line.slope().unwrap();
            prop_assert!((fitted.atan().to_degrees() - angle).abs() < 1e-6);
        }
    }
}
