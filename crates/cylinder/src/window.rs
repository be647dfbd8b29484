//! One approach's estimate: every frame's point count and edge estimate, fused (§III, Fig. 1).

use rung_rgbd::{ColorImage, DepthImage};

use crate::{
    fuse, point_verdicts, CylinderError, DiameterModel, EdgeEstimate, EdgeEstimator, EdgeSeed, FrameDiameters, Fusion,
    FusionConfig, PointCountMeasurement, PointCounter, PointVerdict,
};

/// Which estimates a window combines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The point count alone (§IV-A).
    Point,
    /// The image edges alone (§IV-B), seeded by the point count.
    Edge,
    /// Both, by eq. 3 (§IV-C).
    Fused,
}

/// One frame of an approach: its images and the representative pixel.
#[derive(Debug, Clone, Copy)]
pub struct WindowFrame<'a> {
    /// The depth image (m).
    pub depth: &'a DepthImage,
    /// Needed by [`Method::Edge`] and [`Method::Fused`].
    pub color: Option<&'a ColorImage>,
    /// The representative pixel's column (px).
    pub u: f64,
    /// Its row (px).
    pub v: f64,
}

/// What one frame gave.
#[derive(Debug)]
pub struct FrameEstimate {
    /// The point count at the representative pixel, or why it failed.
    pub measurement: Result<PointCountMeasurement, CylinderError>,
    /// The point-count diameter, m (when the count measured).
    pub point_m: Option<f64>,
    /// The edge estimate; `None` when not attempted (method `point`, or no frame of the window
    /// had a valid count to seed it).
    pub edge: Option<Result<EdgeEstimate, CylinderError>>,
    /// Whether the count entered the fusion.
    pub verdict: PointVerdict,
}

/// The estimate of one approach.
#[derive(Debug)]
pub struct WindowEstimate {
    /// Each frame's estimates, in order.
    pub frames: Vec<FrameEstimate>,
    /// The fused diameter, or why there is none.
    pub fusion: Result<Fusion, CylinderError>,
}

/// The paper's estimator, from frames to a fused diameter.
#[derive(Debug, Clone)]
pub struct DiameterEstimator {
    /// The point count in the sphere (§IV-A).
    pub counter: PointCounter,
    /// The count-to-diameter model: calibrated, or from the camera model alone.
    pub model: DiameterModel,
    /// The image-edge estimate (§IV-B).
    pub edges: EdgeEstimator,
    /// The fusion's settings (§IV-C).
    pub fusion: FusionConfig,
    /// Which estimates are combined.
    pub method: Method,
}

impl DiameterEstimator {
    /// Estimates the diameter from the frames of one approach. Each frame's edge estimate is
    /// seeded by the nearest frame whose count is valid, so a frame whose depth failed still
    /// gives an edge estimate (the paper's Fig. 9).
    pub fn estimate_window(&self, frames: &[WindowFrame]) -> WindowEstimate {
        let measured: Vec<(Result<PointCountMeasurement, CylinderError>, Option<f64>)> = frames
            .iter()
            .map(|f| {
                let m = self.counter.measure(f.depth, f.u, f.v);
                let d = m.as_ref().ok().map(|m| self.model.diameter_m(m));
                (m, d)
            })
            .collect();
        let mut diameters: Vec<FrameDiameters> = measured
            .iter()
            .map(|(m, d)| FrameDiameters {
                point_m: *d,
                points: points_of(m),
                point_floor_m: m.as_ref().ok().map(|m| self.point_floor_m(m)),
                ..Default::default()
            })
            .collect();
        let verdicts = point_verdicts(&diameters, &self.fusion);
        let mut edges: Vec<Option<Result<EdgeEstimate, CylinderError>>> = Vec::with_capacity(frames.len());
        for (i, frame) in frames.iter().enumerate() {
            let edge = (self.method != Method::Point)
                .then(|| {
                    let nearest = (0..frames.len())
                        .filter(|&j| verdicts[j] == PointVerdict::Valid)
                        .min_by_key(|&j| j.abs_diff(i))?;
                    let (Ok(m), Some(d)) = &measured[nearest] else { return None };
                    let seed = EdgeSeed::new(m, *d).at_click(&self.counter.camera, frame.u, frame.v);
                    Some(match frame.color {
                        Some(color) => self.edges.estimate_seeded(color, &seed),
                        None => Err(CylinderError::EdgeFailed {
                            u: frame.u,
                            v: frame.v,
                            reason: "no colour image for the edge estimate".into(),
                        }),
                    })
                })
                .flatten();
            if let Some(Ok(e)) = &edge {
                diameters[i].edge_m = Some(e.diameter_m);
                diameters[i].edge_pixel_m = Some(e.axis_range_m / self.counter.camera.fx);
            }
            edges.push(edge);
        }
        if self.method == Method::Edge {
            diameters.iter_mut().for_each(|d| d.point_m = None);
        }
        let fusion = fuse(&diameters, &self.fusion);
        let frames = measured
            .into_iter()
            .zip(edges)
            .zip(verdicts)
            .map(|(((measurement, point_m), edge), verdict)| FrameEstimate { measurement, point_m, edge, verdict })
            .collect();
        WindowEstimate { frames, fusion }
    }

    /// The floor of a measurement's point-count std in eq. 3, m: the placement scatter the
    /// calibration measured, else `FusionConfig::point_std_floor_px`, at its range.
    fn point_floor_m(&self, m: &PointCountMeasurement) -> f64 {
        let px = self.model.placement_scatter_px(m).unwrap_or(self.fusion.point_std_floor_px);
        px * m.distance_m / self.counter.camera.fx
    }
}

/// The count of a measurement, or of a failed one that still counted its sphere.
fn points_of(m: &Result<PointCountMeasurement, CylinderError>) -> Option<usize> {
    match m {
        Ok(m) => Some(m.points),
        Err(CylinderError::TooFewPoints { found, .. }) => Some(*found),
        Err(_) => None,
    }
}
