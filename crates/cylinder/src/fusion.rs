//! The fusion of §IV-C: each method's mean and standard deviation over the frames of one
//! approach, combined by inverse variance (eq. 3):
//! `d = s_e^2 / (s_e^2 + s_p^2) m_p + s_p^2 / (s_e^2 + s_p^2) m_e`.

use crate::{mean_std, median, CylinderError, FusionConfig};

/// One frame's two estimates, `None` where a method failed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameDiameters {
    /// The point-count diameter, m.
    pub point_m: Option<f64>,
    /// Points in the sphere; give it when the count is known even if the estimate failed
    /// (a `TooFewPoints` error), it enters the window's median.
    pub points: Option<usize>,
    /// The edge diameter, m.
    pub edge_m: Option<f64>,
    /// One pixel at the axis's range for the edge estimate (range / fx), m: with
    /// `FusionConfig::edge_std_floor_px` it floors the edge method's std in eq. 3.
    pub edge_pixel_m: Option<f64>,
    /// The point count's placement scatter at this frame's range, m (a
    /// [`crate::PlacementScatter`] or `FusionConfig::point_std_floor_px` in pixels, times
    /// range / fx): it floors the count's std in eq. 3.
    pub point_floor_m: Option<f64>,
}

/// Whether a frame's point count enters the fusion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointVerdict {
    /// It enters.
    Valid,
    /// No point-count estimate (the depth failed at the click, or the measurement did).
    Missing,
    /// The depth failed in part: far fewer points than the window's median count.
    FewPoints {
        /// The frame's count.
        points: usize,
        /// The window's median count.
        median: f64,
    },
}

/// A frame's verdicts and the fused weights with the frames up to and including it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameVerdict {
    /// Whether its point count enters.
    pub point: PointVerdict,
    /// Whether its edge estimate enters.
    pub edge_valid: bool,
    /// eq. 3's weights of the point-count and edge means over frames `1..=k`, `None` while
    /// neither method has a valid frame (for plots of the weights as frames arrive).
    pub running_weights: Option<(f64, f64)>,
}

/// A method's summary over the valid frames of a window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodStats {
    /// The mean diameter, m.
    pub mean_m: f64,
    /// Sample standard deviation (0 for one frame), m.
    pub std_m: f64,
    /// Valid frames.
    pub frames: usize,
}

/// The fused estimate of one window.
#[derive(Debug, Clone, PartialEq)]
pub struct Fusion {
    /// The fused diameter (eq. 3), m.
    pub diameter_m: f64,
    /// The point count over the window, when any frame has one.
    pub point: Option<MethodStats>,
    /// The image edges over the window, when any frame has them.
    pub edge: Option<MethodStats>,
    /// eq. 3's weights (sum 1); one method alone when the other has no valid frame.
    pub weight_point: f64,
    /// The edge method's weight.
    pub weight_edge: f64,
    /// Each frame's verdicts, in order.
    pub frames: Vec<FrameVerdict>,
}

/// Fuses the frames of one window (all of `frames`; split a sequence into windows of
/// `config.window_frames` first).
///
/// ```
/// use rung_cylinder::{fuse, FrameDiameters};
/// let f = |p: f64, e: f64| FrameDiameters { point_m: Some(p), points: Some(300), edge_m: Some(e), edge_pixel_m: None, point_floor_m: None };
/// let frames = [f(0.020, 0.0180), f(0.018, 0.0182), f(0.022, 0.0181)];
/// let fused = fuse(&frames, &Default::default()).unwrap();
/// // s_p = 2 mm, s_e = 0.1 mm (floored to 0.3 mm): w_p = 0.09 / (0.09 + 4) = 0.022.
/// assert!((fused.weight_point - 0.09 / 4.09).abs() < 1e-12);
/// assert!((fused.diameter_m - (0.020 * 0.09 + 0.0181 * 4.0) / 4.09).abs() < 1e-12);
/// ```
pub fn fuse(frames: &[FrameDiameters], config: &FusionConfig) -> Result<Fusion, CylinderError> {
    let verdicts: Vec<(PointVerdict, bool)> = point_verdicts(frames, config)
        .into_iter()
        .zip(frames)
        .map(|(point, f)| (point, f.edge_m.is_some_and(|d| d.is_finite() && d > 0.0)))
        .collect();
    let stats = |upto: usize| {
        let point: Vec<f64> = frames[..upto]
            .iter()
            .zip(&verdicts)
            .filter(|(_, v)| v.0 == PointVerdict::Valid)
            .filter_map(|(f, _)| f.point_m)
            .collect();
        let edge: Vec<f64> =
            frames[..upto].iter().zip(&verdicts).filter(|(_, v)| v.1).filter_map(|(f, _)| f.edge_m).collect();
        (summary(&point), summary(&edge))
    };
    // Each method's floor at the window's mean range, over the frames where it is valid: the
    // edge's in pixels, the count's its placement scatter.
    let edge_floor_m = floored_mean(
        config.edge_std_floor_m,
        frames.iter().zip(&verdicts).filter(|(_, v)| v.1).filter_map(|(f, _)| f.edge_pixel_m),
        config.edge_std_floor_px,
    );
    let point_floor_m = floored_mean(
        config.point_std_floor_m,
        frames.iter().zip(&verdicts).filter(|(_, v)| v.0 == PointVerdict::Valid).filter_map(|(f, _)| f.point_floor_m),
        1.0,
    );
    let weights = |point: &Option<MethodStats>, edge: &Option<MethodStats>| match (point, edge) {
        (Some(p), Some(e)) => {
            let (vp, ve) = (p.std_m.max(point_floor_m).powi(2), e.std_m.max(edge_floor_m).powi(2));
            Some((ve / (ve + vp), vp / (ve + vp)))
        }
        (Some(_), None) => Some((1.0, 0.0)),
        (None, Some(_)) => Some((0.0, 1.0)),
        (None, None) => None,
    };
    let running: Vec<FrameVerdict> = (1..=frames.len())
        .map(|k| {
            let (p, e) = stats(k);
            FrameVerdict { point: verdicts[k - 1].0, edge_valid: verdicts[k - 1].1, running_weights: weights(&p, &e) }
        })
        .collect();
    let (point, edge) = stats(frames.len());
    let Some((weight_point, weight_edge)) = weights(&point, &edge) else {
        return Err(CylinderError::NoValidFrames {
            frames: frames.len(),
            point_failed: verdicts.iter().filter(|v| v.0 != PointVerdict::Valid).count(),
            edge_failed: verdicts.iter().filter(|v| !v.1).count(),
        });
    };
    let mean = |m: &Option<MethodStats>| m.map_or(0.0, |m| m.mean_m);
    Ok(Fusion {
        diameter_m: weight_point * mean(&point) + weight_edge * mean(&edge),
        point,
        edge,
        weight_point,
        weight_edge,
        frames: running,
    })
}

/// Which frames' point counts enter the fusion (the edges do not matter): the verdicts
/// [`fuse`] uses. Seed a frame's edge estimate from the nearest frame whose verdict is
/// [`PointVerdict::Valid`].
///
/// ```
/// use rung_cylinder::{point_verdicts, FrameDiameters, PointVerdict};
/// let f = |n: usize| FrameDiameters { point_m: Some(0.02), points: Some(n), edge_m: None, edge_pixel_m: None, point_floor_m: None };
/// let v = point_verdicts(&[f(300), f(40), f(310)], &Default::default());
/// assert_eq!((v[0], v[1]), (PointVerdict::Valid, PointVerdict::FewPoints { points: 40, median: 300.0 }));
/// ```
pub fn point_verdicts(frames: &[FrameDiameters], config: &FusionConfig) -> Vec<PointVerdict> {
    let counts: Vec<f64> = frames.iter().filter_map(|f| f.points).map(|n| n as f64).collect();
    let median_points = median(&counts);
    frames
        .iter()
        .map(|f| match (f.point_m, f.points) {
            (Some(d), _) if !(d.is_finite() && d > 0.0) => PointVerdict::Missing,
            (None, _) => PointVerdict::Missing,
            (Some(_), Some(n)) if (n as f64) < config.min_points_fraction_of_median * median_points => {
                PointVerdict::FewPoints { points: n, median: median_points }
            }
            (Some(_), _) => PointVerdict::Valid,
        })
        .collect()
}

/// `floor_m`, or `scale` times the mean of `values` where that is larger (no values: `floor_m`).
fn floored_mean(floor_m: f64, values: impl Iterator<Item = f64>, scale: f64) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    match n {
        0 => floor_m,
        _ => floor_m.max(scale * sum / n as f64),
    }
}

fn summary(values: &[f64]) -> Option<MethodStats> {
    (!values.is_empty()).then(|| {
        let (mean_m, std_m) = mean_std(values);
        MethodStats { mean_m, std_m, frames: values.len() }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(point_mm: Option<f64>, points: Option<usize>, edge_mm: Option<f64>) -> FrameDiameters {
        FrameDiameters {
            point_m: point_mm.map(|d| d * 1e-3),
            points,
            edge_m: edge_mm.map(|d| d * 1e-3),
            edge_pixel_m: None,
            point_floor_m: None,
        }
    }

    #[test]
    fn edge_floor_in_pixels_grows_with_range() {
        // Point 19 +- 2 mm; edges identical (std 0) one 2.6 mm pixel at 1.5 m: floor 0.5 px = 1.3 mm.
        let f = |p: f64, n| FrameDiameters { edge_pixel_m: Some(0.0026), ..frame(Some(p), Some(n), Some(18.2)) };
        let frames = [f(17.0, 300), f(19.0, 310), f(21.0, 290)];
        let fused = fuse(&frames, &Default::default()).unwrap();
        let (vp, ve) = (4.0, 1.3f64 * 1.3);
        assert!((fused.weight_point - ve / (ve + vp)).abs() < 1e-9, "{}", fused.weight_point);
        assert!((fused.diameter_m * 1e3 - (19.0 * ve + 18.2 * vp) / (ve + vp)).abs() < 1e-9);
    }

    #[test]
    fn the_counts_placement_floor_shifts_the_weight_to_the_edges() {
        // Counts that agree to 0.1 mm frame to frame, but whose placement scatter is 1.2 mm (the
        // outline the frames share); edges 18.0 +- 0.5 mm (floored 0.3 mm, no pixel floor).
        let f = |p: f64, e: f64, floor: Option<f64>| FrameDiameters {
            point_floor_m: floor,
            ..frame(Some(p), Some(300), Some(e))
        };
        let plain = [f(19.9, 17.5, None), f(20.0, 18.0, None), f(20.1, 18.5, None)];
        let config = FusionConfig { point_std_floor_m: 1e-5, ..Default::default() };
        let before = fuse(&plain, &config).unwrap();
        // Without the floor the count's 0.1 mm spread takes 96 % of the weight.
        assert!((before.weight_point - 0.25 / 0.26).abs() < 1e-9, "{}", before.weight_point);
        let floored = [f(19.9, 17.5, Some(0.0012)), f(20.0, 18.0, Some(0.0012)), f(20.1, 18.5, Some(0.0012))];
        let after = fuse(&floored, &config).unwrap();
        let (vp, ve) = (1.44, 0.25);
        assert!((after.weight_point - ve / (vp + ve)).abs() < 1e-9, "{}", after.weight_point);
        assert!((after.diameter_m * 1e3 - (20.0 * ve + 18.0 * vp) / (vp + ve)).abs() < 1e-9);
        // A frame whose count failed does not bring its floor: the count keeps its 1.2 mm against
        // the edges' 0.354 mm (17.5 and 18.0), not 50 mm.
        let mixed = [f(19.9, 17.5, Some(0.0012)), FrameDiameters { point_m: None, ..f(0.0, 18.0, Some(0.05)) }];
        let mixed = fuse(&mixed, &config).unwrap();
        assert!((mixed.weight_point - 0.125 / 1.565).abs() < 1e-9, "{}", mixed.weight_point);
    }

    #[test]
    fn equation_3_by_hand() {
        // Point: 17, 19, 21 mm (mean 19, s 2); edge: 18.0, 18.4, 18.2 mm (mean 18.2, s 0.2).
        let frames = [
            frame(Some(17.0), Some(300), Some(18.0)),
            frame(Some(19.0), Some(310), Some(18.4)),
            frame(Some(21.0), Some(290), Some(18.2)),
        ];
        let f = fuse(&frames, &FusionConfig { point_std_floor_m: 1e-5, edge_std_floor_m: 1e-5, ..Default::default() })
            .unwrap();
        // w_p = 0.04 / (0.04 + 4) = 0.0099010, w_e = 4 / 4.04; d = 0.0099 * 19 + 0.9901 * 18.2.
        assert!((f.weight_point - 0.04 / 4.04).abs() < 1e-12 && (f.weight_edge - 4.0 / 4.04).abs() < 1e-12);
        assert!((f.diameter_m * 1e3 - (0.04 * 19.0 + 4.0 * 18.2) / 4.04).abs() < 1e-9, "{}", f.diameter_m);
        let (p, e) = (f.point.unwrap(), f.edge.unwrap());
        assert!((p.mean_m - 0.019).abs() < 1e-12 && (p.std_m - 0.002).abs() < 1e-12 && p.frames == 3);
        assert!((e.mean_m - 0.0182).abs() < 1e-12 && (e.std_m - 0.0002).abs() < 1e-12);
        // Running weights: after frame 1 both have one frame, both floored: equal weights.
        assert_eq!(f.frames[0].running_weights, Some((0.5, 0.5)));
        // After frame 2: s_p = 1.41421 mm, s_e = 0.28284 mm: w_p = 0.08 / (0.08 + 2) = 0.03846.
        let (wp, we) = f.frames[1].running_weights.unwrap();
        assert!((wp - 0.08 / 2.08).abs() < 1e-9 && (wp + we - 1.0).abs() < 1e-12, "{wp}");
        assert_eq!(f.frames[2].running_weights, Some((f.weight_point, f.weight_edge)));
    }

    #[test]
    fn the_std_floor_keeps_identical_frames_from_taking_all_the_weight() {
        let frames = [frame(Some(20.0), Some(300), Some(18.0)), frame(Some(20.0), Some(300), Some(18.0))];
        let config = FusionConfig { point_std_floor_m: 0.0003, edge_std_floor_m: 0.0006, ..Default::default() };
        let f = fuse(&frames, &config).unwrap();
        // Variances 0.09 and 0.36 mm^2: w_p = 0.36 / 0.45 = 0.8.
        assert!((f.weight_point - 0.8).abs() < 1e-12 && (f.diameter_m * 1e3 - (0.8 * 20.0 + 0.2 * 18.0)).abs() < 1e-9);
    }

    #[test]
    fn a_depth_failed_frame_is_dropped_not_averaged() {
        // Frame 4's depth failed: 40 points against a median of 300 gives a "diameter" of 3 mm.
        let frames = [
            frame(Some(18.5), Some(300), Some(18.1)),
            frame(Some(17.5), Some(290), Some(17.9)),
            frame(Some(18.0), Some(305), Some(18.0)),
            frame(Some(3.0), Some(40), Some(18.2)),
            frame(Some(18.0), Some(310), Some(17.8)),
        ];
        let f = fuse(&frames, &Default::default()).unwrap();
        assert_eq!(f.frames[3].point, PointVerdict::FewPoints { points: 40, median: 300.0 });
        assert!(f.frames.iter().enumerate().all(|(i, v)| (v.point == PointVerdict::Valid) == (i != 3) && v.edge_valid));
        let p = f.point.unwrap();
        assert_eq!(p.frames, 4);
        assert!((p.mean_m - 0.018).abs() < 1e-12);
        assert!((f.diameter_m - 0.018).abs() < 2e-4, "{}", f.diameter_m);
    }

    #[test]
    fn one_method_alone_and_the_all_failed_error() {
        let edge_only = [frame(None, None, Some(26.2)), frame(Some(f64::NAN), Some(0), Some(26.0))];
        let f = fuse(&edge_only, &Default::default()).unwrap();
        assert_eq!((f.weight_point, f.weight_edge, f.point), (0.0, 1.0, None));
        assert!((f.diameter_m - 0.0261).abs() < 1e-12);
        let point_only = [frame(Some(32.0), Some(500), None), frame(Some(31.0), Some(480), None)];
        let f = fuse(&point_only, &Default::default()).unwrap();
        assert_eq!((f.weight_point, f.edge), (1.0, None));
        assert!((f.diameter_m - 0.0315).abs() < 1e-12);
        // The running weights start empty while no frame is valid.
        let late = [frame(None, None, None), frame(None, None, Some(18.0))];
        let f = fuse(&late, &Default::default()).unwrap();
        assert_eq!((f.frames[0].running_weights, f.frames[1].running_weights), (None, Some((0.0, 1.0))));
        let failed = [frame(None, None, None), frame(Some(5.0), Some(10), None), frame(Some(18.0), Some(400), None)];
        let f = fuse(&failed[..2], &Default::default());
        // Frame 2 alone is its own median: it is valid. With frame 3 it is not.
        assert!(f.is_ok());
        let f = fuse(&failed, &Default::default()).unwrap();
        assert_eq!(
            (f.point.unwrap().frames, f.frames[1].point),
            (1, PointVerdict::FewPoints { points: 10, median: 205.0 })
        );
        let e = fuse(&failed[..1], &Default::default()).unwrap_err().to_string();
        assert!(
            e.contains("none of the 1 frames") && e.contains("1 point counts failed, 1 edge estimates failed"),
            "{e}"
        );
        assert!(fuse(&[], &Default::default()).is_err());
    }
}
