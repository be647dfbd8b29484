//! The calibrated count-to-diameter model of the paper: per distance a line of diameter against
//! count (Fig. 3), the lines' coefficients against distance as quadratics (Fig. 4); with
//! vertical calibration frames, a term for cylinders whose edge borders the projector's shadow
//! (see [`crate::ProjectorGeometry`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{
    fit_powers, group_by_gaps, mean_std, CylinderError, IntrinsicsModel, PlacementScatter, PointCountMeasurement,
    PolyFit, ProjectorGeometry, SensorLosses,
};

/// One calibration frame: the true diameter and what the counter measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationSample {
    /// The cylinder's true diameter, m.
    pub diameter_m: f64,
    /// The measurement's distance (the sphere centre's depth), m.
    pub distance_m: f64,
    /// The measurement's `equivalent_points`.
    pub points: f64,
    /// `fx * fy` of the camera that took it, px^2.
    pub focal_px2: f64,
    /// How far the projector's shadow borders the cylinder's edge, in `[0, 1]` (0: an axis along
    /// the baseline; 1: across it, with the background far enough behind).
    pub shadow_border: f64,
}

impl CalibrationSample {
    /// The sample of a measurement of a cylinder of known diameter, seen by a sensor of
    /// projector geometry `geometry`.
    pub fn new(diameter_m: f64, m: &PointCountMeasurement, geometry: &ProjectorGeometry) -> Self {
        CalibrationSample {
            diameter_m,
            distance_m: m.distance_m,
            points: m.equivalent_points,
            focal_px2: m.focal_px2,
            shadow_border: shadow_border(m, geometry),
        }
    }
}

/// The shadow-border fraction of a measurement: its axis's image angle, its depth and its
/// background (no axis: taken as along the baseline).
pub fn shadow_border(m: &PointCountMeasurement, geometry: &ProjectorGeometry) -> f64 {
    m.axis.map_or(0.0, |a| geometry.shadow_border_fraction(a.image_angle(), m.distance_m, m.background_m, m.focal_px.0))
}

/// The count's change when the cylinder's edge borders the projector's shadow, fitted to
/// vertical calibration frames: `w += f (slope(z) n + intercept(z))`, `f` the shadow-border
/// fraction, each coefficient pair `c0 + c1 z`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowBorderTerms {
    /// The sensor geometry the fractions were computed with.
    pub geometry: ProjectorGeometry,
    /// The slope's `[c0, c1]` (m per point, and per point per metre of depth).
    pub slope_m_per_point: [f64; 2],
    /// The intercept's `[c0, c1]` (m, and m per metre of depth).
    pub intercept_m: [f64; 2],
}

/// Frames with a shadow-border fraction below this count as along the baseline ("horizontal"),
/// above `1 - ALONG_BASELINE_BELOW` as across it ("vertical").
pub const ALONG_BASELINE_BELOW: f64 = 0.25;

/// The shadow-border term is fitted when at least this share of the frames lies across the
/// baseline (and as many along it).
const MIN_ORIENTATION_SHARE: f64 = 0.1;

/// The line of effective width against count fitted at one distance (one line of Fig. 3, one
/// point of Fig. 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DistanceLine {
    /// The distance's mean depth, m.
    pub distance_m: f64,
    /// Diameter per point, m.
    pub slope_m_per_point: f64,
    /// Diameter at zero points, m.
    pub intercept_m: f64,
    /// The line's coefficient of determination.
    pub r2: f64,
    /// Its residuals' root mean square, mm.
    pub rms_mm: f64,
    /// Frames it was fitted to.
    pub frames: usize,
    /// `[diameter_mm, mean points, std points]` of each diameter at this distance.
    pub cells: Vec<[f64; 3]>,
}

/// A fitted calibration, as `calibration.toml` stores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Sphere diameter the counts were taken with, m.
    pub sphere_diameter_m: f64,
    /// `fx * fy` of the calibration camera, px^2; other cameras' counts are scaled to it.
    pub focal_px2: f64,
    /// Whether the counts were corrected for inclination and obliquity.
    pub inclination_corrected: bool,
    /// `w = slope(z) * points + intercept(z)`, each `c0 + c1 z + c2 z^2` with `z` the sphere
    /// centre's depth in metres, and `w` the cylinder's effective width (m): its diameter times
    /// the mean length of the strip the sphere cuts, over the sphere's diameter (eq. 1's `h/D`,
    /// integrated exactly), so that the count is linear in `w` where it bends in `d` for thick
    /// cylinders. Fitted to all frames at once; the per-distance `lines` (diameter against
    /// count) are the paper's Fig. 3, for inspection.
    pub slope_m_per_point: [f64; 3],
    /// The intercept's `[c0, c1, c2]`, as the slope's.
    pub intercept_m: [f64; 3],
    /// The calibration's depth range, m; estimates outside it are extrapolations.
    pub distance_range_m: [f64; 2],
    /// The term for cylinders across the baseline; `None` when the calibration saw none (the
    /// paper's horizontal protocol): then the count is taken as the same for every orientation.
    #[serde(default)]
    pub shadow_border: Option<ShadowBorderTerms>,
    /// How far the count's placements scatter beyond their frames' spread (measured by
    /// `rung calibrate` from the calibration's placements; eq. 3 floors the count's std with
    /// it). `None` in calibrations made before it was measured: then
    /// `FusionConfig::point_std_floor_px` applies.
    #[serde(default)]
    pub placement_scatter: Option<PlacementScatter>,
    /// Per-distance lines of the frames along the baseline (Fig. 3).
    pub lines: Vec<DistanceLine>,
}

/// A calibration and how well it fits its data.
#[derive(Debug, Clone)]
pub struct CalibrationFit {
    /// The fitted calibration.
    pub calibration: Calibration,
    /// Fig. 4: the per-distance slopes against distance (the two-stage fit of the paper).
    pub slope_fit: PolyFit,
    /// The per-distance intercepts against distance, when the data shows an intercept.
    pub intercept_fit: Option<PolyFit>,
    /// Per sample, the model's diameter minus the truth, mm.
    pub residuals_mm: Vec<f64>,
}

/// Options of [`Calibration::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationOptions {
    /// Depths closer than this belong to the same distance, m.
    pub distance_gap_m: f64,
    /// An intercept is kept when it differs from zero by more than this many standard errors
    /// at some distance.
    pub intercept_significance: f64,
    /// The sensor's projector geometry, for the shadow-border term.
    pub geometry: ProjectorGeometry,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions { distance_gap_m: 0.06, intercept_significance: 3.0, geometry: ProjectorGeometry::default() }
    }
}

impl Calibration {
    /// Fits the model to samples of known diameters at three or more distances.
    pub fn fit(
        samples: &[CalibrationSample],
        sphere_diameter_m: f64,
        inclination_corrected: bool,
        options: CalibrationOptions,
    ) -> Result<CalibrationFit, CylinderError> {
        let bad = |m: String| CylinderError::Calibration(m);
        if samples.is_empty() {
            return Err(bad(
                "no frames with a known diameter; calibrate on a folder whose frames.csv has diameter_mm".into()
            ));
        }
        let focal_px2 = samples[0].focal_px2;
        let points: Vec<f64> = samples.iter().map(|s| s.points * focal_px2 / s.focal_px2).collect();
        let depths: Vec<f64> = samples.iter().map(|s| s.distance_m).collect();
        let shape = ideal_shape(sphere_diameter_m);
        let widths: Vec<f64> = samples.iter().map(|s| effective_width(&shape, s.diameter_m, s.distance_m)).collect();
        let along = samples.iter().filter(|s| s.shadow_border < ALONG_BASELINE_BELOW).count();
        let across = samples.iter().filter(|s| s.shadow_border > 1.0 - ALONG_BASELINE_BELOW).count();
        let share = MIN_ORIENTATION_SHARE * samples.len() as f64;
        let with_shadow_border = along as f64 >= share && across as f64 >= share;
        // The paper's lines (Fig. 3, 4) from the frames along the baseline, when there are any.
        let line_frames: Vec<usize> = if along as f64 >= share {
            (0..samples.len()).filter(|&i| samples[i].shadow_border < ALONG_BASELINE_BELOW).collect()
        } else {
            (0..samples.len()).collect()
        };
        let line_depths: Vec<f64> = line_frames.iter().map(|&i| depths[i]).collect();
        let labels = group_by_gaps(&line_depths, options.distance_gap_m);
        let groups = labels.iter().max().map_or(0, |m| m + 1);
        if groups < 3 {
            return Err(bad(format!(
                "frames at {groups} distance(s); the quadratic against distance needs cylinders at 3 or more distances"
            )));
        }
        // Per distance: counts brought to the group's mean depth by the z^2 law, then the line.
        let mut group_data = Vec::new();
        for g in 0..groups {
            let idx: Vec<usize> = (0..line_frames.len()).filter(|&k| labels[k] == g).map(|k| line_frames[k]).collect();
            let z = idx.iter().map(|&i| depths[i]).sum::<f64>() / idx.len() as f64;
            let x: Vec<f64> = idx.iter().map(|&i| points[i] * (depths[i] / z).powi(2)).collect();
            let y: Vec<f64> = idx.iter().map(|&i| widths[i]).collect();
            let mut diameters: Vec<f64> = idx.iter().map(|&i| samples[i].diameter_m).collect();
            diameters.sort_by(f64::total_cmp);
            diameters.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
            if diameters.len() < 2 {
                return Err(bad(format!(
                    "at {z:.2} m every frame has the same diameter; a line needs 2 or more diameters"
                )));
            }
            let ds: Vec<f64> = idx.iter().map(|&i| samples[i].diameter_m).collect();
            group_data.push((z, x, y, ds, diameters));
        }
        let with_intercept = group_data.iter().any(|(_, x, y, _, _)| {
            fit_powers(x, y, &[0, 1])
                .is_some_and(|f| f.coefficients[0].abs() > options.intercept_significance * f.standard_errors[0])
        });
        let powers: &[i32] = if with_intercept { &[0, 1] } else { &[1] };
        let mut lines = Vec::new();
        for (z, x, y, ds, diameters) in &group_data {
            let fit = fit_powers(x, y, powers).ok_or_else(|| bad(format!("the line at {z:.2} m is degenerate")))?;
            let cells = diameters
                .iter()
                .map(|d| {
                    let n: Vec<f64> =
                        x.iter().zip(ds).filter(|(_, dd)| (*dd - d).abs() < 1e-6).map(|(xx, _)| *xx).collect();
                    let (mean, std) = mean_std(&n);
                    [d * 1e3, mean, std]
                })
                .collect();
            lines.push(DistanceLine {
                distance_m: *z,
                slope_m_per_point: fit.coefficients[1],
                intercept_m: fit.coefficients[0],
                r2: fit.r2,
                rms_mm: fit.rms() * 1e3,
                frames: x.len(),
                cells,
            });
        }
        // Fig. 4: the per-distance slopes (and intercepts) against distance.
        let zs: Vec<f64> = lines.iter().map(|l| l.distance_m).collect();
        let slopes: Vec<f64> = lines.iter().map(|l| l.slope_m_per_point).collect();
        let slope_fit =
            fit_powers(&zs, &slopes, &[0, 1, 2]).ok_or_else(|| bad("slope against distance is degenerate".into()))?;
        let intercept_fit = if with_intercept {
            let intercepts: Vec<f64> = lines.iter().map(|l| l.intercept_m).collect();
            Some(
                fit_powers(&zs, &intercepts, &[0, 1, 2])
                    .ok_or_else(|| bad("intercept against distance is degenerate".into()))?,
            )
        } else {
            None
        };
        // The model itself: the same form (quadratic slope, quadratic intercept) fitted to every
        // frame at its own depth at once, which weighs each frame equally and keeps the
        // correlation between a line's slope and intercept that the two-stage fit drops.
        let mut columns: Vec<Vec<f64>> =
            (0..3).map(|p| points.iter().zip(&depths).map(|(n, z)| n * z.powi(p)).collect()).collect();
        if with_intercept {
            columns.extend((0..3).map(|p| depths.iter().map(|z| z.powi(p)).collect::<Vec<f64>>()));
        }
        let base = columns.len();
        if with_shadow_border {
            let border: Vec<f64> = samples.iter().map(|s| s.shadow_border).collect();
            for p in 0..2 {
                columns.push((0..samples.len()).map(|i| border[i] * points[i] * depths[i].powi(p)).collect());
            }
            for p in 0..2 {
                columns.push((0..samples.len()).map(|i| border[i] * depths[i].powi(p)).collect());
            }
        }
        let (coefficients, _) = crate::least_squares(&columns, &widths)
            .ok_or_else(|| bad("the joint fit over all frames is degenerate".into()))?;
        let mut intercept_m = [0.0; 3];
        if with_intercept {
            intercept_m.copy_from_slice(&coefficients[3..6]);
        }
        let shadow_border = with_shadow_border.then(|| ShadowBorderTerms {
            geometry: options.geometry,
            slope_m_per_point: [coefficients[base], coefficients[base + 1]],
            intercept_m: [coefficients[base + 2], coefficients[base + 3]],
        });
        let calibration = Calibration {
            sphere_diameter_m,
            focal_px2,
            inclination_corrected,
            slope_m_per_point: [coefficients[0], coefficients[1], coefficients[2]],
            intercept_m,
            distance_range_m: [
                zs.iter().cloned().fold(f64::INFINITY, f64::min),
                zs.iter().cloned().fold(0.0, f64::max),
            ],
            shadow_border,
            placement_scatter: None,
            lines,
        };
        let residuals_mm = samples
            .iter()
            .zip(&points)
            .map(|(s, &n)| (calibration.diameter_from_bordered(n, s.distance_m, s.shadow_border) - s.diameter_m) * 1e3)
            .collect();
        Ok(CalibrationFit { calibration, slope_fit, intercept_fit, residuals_mm })
    }

    /// Diameter (m) of `points` (counted with the calibration camera's focal lengths) at depth `z`.
    ///
    /// ```
    /// let c = rung_cylinder::Calibration {
    ///     sphere_diameter_m: 0.16, focal_px2: 570.0 * 570.0, inclination_corrected: true,
    ///     slope_m_per_point: [0.0, 0.0, 2e-5], intercept_m: [0.0, 1e-3, 0.0],
    ///     distance_range_m: [0.8, 1.6], shadow_border: None, placement_scatter: None, lines: vec![],
    /// };
    /// // w = 2e-5 * 1.0^2 * 1000 points + 1e-3 * 1.0 = 0.021 m, a diameter 1 % wider.
    /// let d = c.diameter_from(1000.0, 1.0);
    /// assert!((c.effective_width_m(d, 1.0) - 0.021).abs() < 1e-9 && d > 0.021 && d < 0.0213);
    /// ```
    pub fn diameter_from(&self, points: f64, z: f64) -> f64 {
        self.diameter_from_bordered(points, z, 0.0)
    }

    /// [`Calibration::diameter_from`] for a cylinder whose edge borders the projector's shadow
    /// by the fraction `shadow_border` (the calibration's shadow-border term, when it has one).
    pub fn diameter_from_bordered(&self, points: f64, z: f64, shadow_border: f64) -> f64 {
        let q = |c: &[f64; 3]| c[0] + c[1] * z + c[2] * z * z;
        let mut width = q(&self.slope_m_per_point) * points + q(&self.intercept_m);
        if let Some(t) = &self.shadow_border {
            let l = |c: &[f64; 2]| c[0] + c[1] * z;
            width += shadow_border * (l(&t.slope_m_per_point) * points + l(&t.intercept_m));
        }
        let shape = ideal_shape(self.sphere_diameter_m);
        shape.diameter_m(width * self.sphere_diameter_m / (z * z), z, 1.0, 1.0)
    }

    /// The diameter (m) that `line` (one distance of Fig. 3) gives for `points`.
    pub fn diameter_on_line(&self, line: &DistanceLine, points: f64) -> f64 {
        let width = line.slope_m_per_point * points + line.intercept_m;
        let z = line.distance_m;
        ideal_shape(self.sphere_diameter_m).diameter_m(width * self.sphere_diameter_m / (z * z), z, 1.0, 1.0)
    }

    /// The effective width (m) the calibration's lines are written in, of a cylinder of
    /// `diameter_m` with the sphere's centre at depth `z`.
    pub fn effective_width_m(&self, diameter_m: f64, z: f64) -> f64 {
        effective_width(&ideal_shape(self.sphere_diameter_m), diameter_m, z)
    }

    /// The diameter (m) of a measurement, scaling its count to the calibration camera.
    pub fn diameter_of(&self, m: &PointCountMeasurement) -> f64 {
        let border = self.shadow_border.as_ref().map_or(0.0, |t| shadow_border(m, &t.geometry));
        self.diameter_from_bordered(m.equivalent_points * self.focal_px2 / m.focal_px2, m.distance_m, border)
    }

    /// Reads a calibration TOML written by [`Calibration::save`].
    pub fn load(path: &Path) -> Result<Self, CylinderError> {
        let config_error = |message: String| CylinderError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path)
            .map_err(|e| config_error(format!("{e} (run `rung calibrate` to make one)")))?;
        Self::load_str(&text, path)
    }

    /// Parses the text of a calibration TOML read from `path` (named in errors).
    fn load_str(text: &str, path: &Path) -> Result<Self, CylinderError> {
        let config_error = |message: String| CylinderError::Config { path: path.to_path_buf(), message };
        let c: Calibration = toml::from_str(text).map_err(|e| config_error(crate::config::one_line(&e.to_string())))?;
        if !(c.sphere_diameter_m > 0.0 && c.focal_px2 > 0.0)
            || c.slope_m_per_point.iter().chain(&c.intercept_m).any(|x| !x.is_finite())
        {
            return Err(config_error(
                "not a usable calibration (non-positive sphere or focal, or a non-finite coefficient); recalibrate"
                    .into(),
            ));
        }
        if let Some(p) = &c.placement_scatter {
            if ![p.along_baseline_px, p.across_baseline_px].iter().all(|x| x.is_finite() && *x >= 0.0) {
                return Err(config_error(
                    "placement_scatter must be zero or positive pixels (along_baseline_px, across_baseline_px); recalibrate or delete the section".into(),
                ));
            }
        }
        Ok(c)
    }

    /// Writes the calibration as TOML.
    pub fn save(&self, path: &Path) -> Result<(), CylinderError> {
        let text = toml::to_string(self).expect("a calibration always serialises");
        std::fs::write(path, text)
            .map_err(|e| CylinderError::Config { path: path.to_path_buf(), message: e.to_string() })
    }
}

/// The geometry of a cylinder in the sphere, free of sensor losses.
fn ideal_shape(sphere_diameter_m: f64) -> IntrinsicsModel {
    IntrinsicsModel { sphere_radius_m: 0.5 * sphere_diameter_m, losses: SensorLosses::none() }
}

/// `d` times the mean strip length over `D`: the ideal count per unit focal area at depth `z`,
/// times `z^2 / D`.
fn effective_width(shape: &IntrinsicsModel, diameter_m: f64, z: f64) -> f64 {
    shape.expected_points(0.5 * diameter_m, z, 1.0, 1.0) * z * z / (2.0 * shape.sphere_radius_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples from a known law: w(d) = k z^2 n + b z  =>  n = (w(d) - b z) / (k z^2).
    fn synthetic(k: f64, b: f64) -> Vec<CalibrationSample> {
        let shape = ideal_shape(0.16);
        let mut s = Vec::new();
        for z in [0.8, 1.0, 1.2, 1.4, 1.6] {
            for d in [0.018, 0.026, 0.032, 0.048] {
                for j in 0..3 {
                    let dz = (j as f64 - 1.0) * 0.004;
                    let zz: f64 = z + dz;
                    let w = effective_width(&shape, d, zz);
                    s.push(CalibrationSample {
                        diameter_m: d,
                        distance_m: zz,
                        points: (w - b * zz) / (k * zz * zz),
                        focal_px2: 570.0 * 570.0,
                        shadow_border: 0.0,
                    });
                }
            }
        }
        s
    }

    fn measurement(z: f64) -> PointCountMeasurement {
        use nalgebra::{Matrix3, Point3};
        let point = Point3::new(0.0, 0.0, z);
        PointCountMeasurement {
            representative: crate::RepresentativePoint { u: 0.0, v: 0.0, point, readings: 1 },
            sphere: crate::SphereSample {
                center: point,
                radius: 0.08,
                count: 0,
                mean: point,
                covariance: Matrix3::zeros(),
                pixels: Default::default(),
            },
            axis: None,
            distance_m: z,
            points: 0,
            undecided: 0.0,
            equivalent_points: 0.0,
            focal_px2: 1.0,
            focal_px: (1.0, 1.0),
            background_m: None,
        }
    }

    #[test]
    fn recovers_a_quadratic_law_without_intercept() {
        let fit = Calibration::fit(&synthetic(2e-5, 0.0), 0.16, true, Default::default()).unwrap();
        let c = &fit.calibration;
        assert!(fit.intercept_fit.is_none());
        assert!((c.slope_m_per_point[2] - 2e-5).abs() < 1e-12 && c.slope_m_per_point[0].abs() < 1e-12);
        // The effective width of a 48 mm pipe: eq. 1 gives h/D = 0.954 for a sphere centred on
        // the axis; centred near the front, the mean strip is a little longer.
        let ratio = c.effective_width_m(0.048, 1.0) / 0.048;
        assert!(ratio > 0.954 && ratio < 0.99, "{ratio}");
        assert_eq!(c.lines.len(), 5);
        assert!(fit.residuals_mm.iter().all(|r| r.abs() < 1e-6));
        assert!((c.distance_range_m[0] - 0.8).abs() < 1e-9 && (c.distance_range_m[1] - 1.6).abs() < 1e-9);
        assert_eq!(c.lines[0].cells.len(), 4);
    }

    #[test]
    fn keeps_an_intercept_the_data_shows() {
        let fit = Calibration::fit(&synthetic(2e-5, 0.002), 0.16, true, Default::default()).unwrap();
        let c = &fit.calibration;
        assert!(fit.intercept_fit.is_some());
        assert!((c.intercept_m[1] - 0.002).abs() < 1e-9, "{:?}", c.intercept_m);
        assert!(fit.residuals_mm.iter().all(|r| r.abs() < 1e-6));
        // A count of another camera is scaled to this one: half the focal area, half the points.
        let n = (c.effective_width_m(0.026, 1.1) - 0.002 * 1.1) / (2e-5 * 1.21);
        assert!((c.diameter_from(n, 1.1) - 0.026).abs() < 1e-9);
        let m = PointCountMeasurement { equivalent_points: n / 2.0, focal_px2: c.focal_px2 / 2.0, ..measurement(1.1) };
        assert!((c.diameter_of(&m) - 0.026).abs() < 1e-9);
    }

    #[test]
    fn fits_the_count_change_of_cylinders_across_the_baseline() {
        // Vertical frames count 4 % more at 0.8 m, 2 % more at 1.6 m: n_v = n (1 + g(z)).
        let gain = |z: f64| 0.04 - 0.025 * (z - 0.8);
        let horizontal = synthetic(2e-5, 0.001);
        let mut samples = horizontal.clone();
        samples.extend(horizontal.iter().map(|s| CalibrationSample {
            points: s.points * (1.0 + gain(s.distance_m)),
            shadow_border: 1.0,
            ..*s
        }));
        let fit = Calibration::fit(&samples, 0.16, true, Default::default()).unwrap();
        let c = &fit.calibration;
        assert!(c.shadow_border.is_some());
        // The linear term absorbs the gain to first order: within a few hundredths of a mm.
        let worst = fit.residuals_mm.iter().fold(0.0f64, |a, r| a.max(r.abs()));
        assert!(worst < 0.05, "{worst} mm");
        // Without the vertical frames there is no such term, and a vertical pipe reads 2-4 % wide.
        let plain = Calibration::fit(&horizontal, 0.16, true, Default::default()).unwrap();
        assert!(plain.calibration.shadow_border.is_none());
        let last = samples.last().unwrap();
        assert_eq!((last.diameter_m, last.shadow_border), (0.048, 1.0));
        let d = plain.calibration.diameter_from(last.points, last.distance_m);
        assert!((d / 0.048 - 1.02).abs() < 0.006, "{d}");
        assert!((c.diameter_from_bordered(last.points, last.distance_m, 1.0) - 0.048).abs() < 5e-5);
    }

    #[test]
    fn refuses_data_that_cannot_determine_it() {
        let two_distances: Vec<_> = synthetic(2e-5, 0.0).into_iter().filter(|s| s.distance_m < 1.1).collect();
        let e = Calibration::fit(&two_distances, 0.16, true, Default::default()).unwrap_err().to_string();
        assert!(e.contains("2 distance(s)"), "{e}");
        let one_diameter: Vec<_> = synthetic(2e-5, 0.0).into_iter().filter(|s| s.diameter_m == 0.018).collect();
        let e = Calibration::fit(&one_diameter, 0.16, true, Default::default()).unwrap_err().to_string();
        assert!(e.contains("same diameter"), "{e}");
        assert!(Calibration::fit(&[], 0.16, true, Default::default()).is_err());
    }

    #[test]
    fn toml_round_trip_and_bad_files() {
        let fit = Calibration::fit(&synthetic(2e-5, 0.002), 0.16, true, Default::default()).unwrap();
        let dir = std::env::temp_dir().join(format!("rung-cal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("calibration.toml");
        fit.calibration.save(&path).unwrap();
        assert_eq!(Calibration::load(&path).unwrap(), fit.calibration);
        // With the placement scatter `rung calibrate` measures, and without it (older files).
        let scatter = PlacementScatter { along_baseline_px: 0.55, across_baseline_px: 0.61 };
        let measured = Calibration { placement_scatter: Some(scatter), ..fit.calibration.clone() };
        measured.save(&path).unwrap();
        assert_eq!(Calibration::load(&path).unwrap(), measured);
        let text = std::fs::read_to_string(&path).unwrap();
        let (before, rest) = text.split_once("[placement_scatter]").unwrap();
        let older = format!("{before}{}", rest.split_once("across_baseline_px = 0.61\n").unwrap().1);
        assert_eq!(Calibration::load_str(&older, &path).unwrap(), fit.calibration);
        let negative = text.replace("along_baseline_px = 0.55", "along_baseline_px = -0.55");
        let e = Calibration::load_str(&negative, &path).unwrap_err().to_string();
        assert!(e.contains("placement_scatter"), "{e}");
        std::fs::write(&path, "sphere_diameter_m = 0.16\n").unwrap();
        let e = Calibration::load(&path).unwrap_err().to_string();
        assert!(e.contains("calibration.toml") && e.contains("missing field"), "{e}");
        let e = Calibration::load(&dir.join("absent.toml")).unwrap_err().to_string();
        assert!(e.contains("absent.toml") && e.contains("rung calibrate"), "{e}");
    }
}
