//! The robot's perception of its target rung over frames: the rung detected in each frame (the
//! detector's target at first, later the candidate nearest what is already known), or measured
//! at a pixel an operator gave; the diameters of the frames fused as the paper does (point
//! count and image edges, eq. 3); the sightings combined into one estimate in `odom` with its
//! uncertainty; the estimate carried while the base moves without seeing the rung.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rung_cylinder::{
    DiameterEstimator, DiameterModel, EdgeEstimator, EstimatorConfig, Fusion, Method, MethodStats, PointCounter,
    WindowFrame,
};
use rung_detect::{Candidate, Detection, DetectionConfig, Detector, MountingConfig, TargetRule};
use rung_plan::RungEstimate;
use rung_rgbd::CameraModel;

use crate::{HookError, PerceptionConfig, RgbdFrame};

/// The rung in one frame.
#[derive(Debug, Clone)]
pub struct Sighting {
    /// The detector's candidate (optical frame).
    pub candidate: Candidate,
    /// Its centre in odom, through the frame's camera pose.
    pub centre_odom: Point3<f64>,
    /// Its axis in odom, pointing to +y (either sign is the same rung).
    pub axis_odom: Unit<Vector3<f64>>,
}

/// An estimate and what it was made of.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The rung in odom.
    pub estimate: RungEstimate,
    /// Frames whose measurement entered it.
    pub frames: usize,
    /// The estimator's fusion of the frames (each method's mean and std, eq. 3's weights).
    pub fusion: Fusion,
    /// The newest measured frame's camera in odom, and its stamp (ns).
    pub camera_odom: Isometry3<f64>,
    /// The newest measured frame's stamp (ns).
    pub stamp_ns: i64,
    /// The point count's sphere (odom centre, radius m), when measured at a pixel.
    pub sphere: Option<(Point3<f64>, f64)>,
    /// The image-edge outlines back-projected to the axis's range (odom), when measured at a
    /// pixel.
    pub edges: Vec<[Point3<f64>; 2]>,
}

/// The detector and the estimator of the robot's camera.
#[derive(Debug, Clone)]
pub struct Perception {
    /// Finds the rungs in a depth image.
    pub detector: Detector,
    /// Measures the diameter over a window of frames.
    pub estimator: DiameterEstimator,
    /// How sightings become an estimate.
    pub config: PerceptionConfig,
    /// Added to every diameter the robot measures (m): 0 on a robot. The simulator's fault
    /// settings set it to show that the judge looks at the truth, not at the estimate.
    pub diameter_offset_m: f64,
}

/// The axis pointed to +y in odom (either sign is the same rung).
fn canonical(axis: Vector3<f64>) -> Unit<Vector3<f64>> {
    Unit::new_normalize(if axis.y < 0.0 { -axis } else { axis })
}

/// The larger of each method's standard error over its frames, at least `floor`.
fn diameter_std(fusion: &Fusion, floor: f64) -> f64 {
    let spread = |stats: &Option<MethodStats>| stats.as_ref().map(|m| m.std_m / (m.frames as f64).sqrt());
    spread(&fusion.point).into_iter().chain(spread(&fusion.edge)).fold(0.0, f64::max).max(floor)
}

impl Perception {
    /// The perception of `camera`: the detector with `detection`'s settings but its target rule
    /// set to the reachable rung nearest `config.target_height_m`, and the paper's estimator
    /// (point count and edges fused) with `estimator`'s settings and `model`.
    pub fn new(
        camera: &CameraModel,
        mut detection: DetectionConfig,
        estimator: &EstimatorConfig,
        model: DiameterModel,
        config: PerceptionConfig,
    ) -> Result<Self, HookError> {
        detection.target.rule = TargetRule::NearestHeight;
        detection.target.height_m = config.target_height_m;
        let detector = Detector::new(camera.clone(), detection, estimator.point_count.clone(), model.clone())?;
        Ok(Perception {
            detector,
            estimator: DiameterEstimator {
                counter: PointCounter::new(camera.clone(), estimator.point_count.clone()),
                model,
                edges: EdgeEstimator::new(camera, estimator.edge.clone()),
                fusion: estimator.fusion.clone(),
                method: Method::Fused,
            },
            config,
            diameter_offset_m: 0.0,
        })
    }

    /// The camera the perception is set up for.
    pub fn camera(&self) -> &CameraModel {
        &self.detector.camera
    }

    /// Detects in `frame` (gravity and the floor from its camera pose) and picks the rung: the
    /// candidate whose axis passes nearest `known` (within `sighting_gate_m`) when given, else
    /// the detector's target.
    pub fn sight(
        &self,
        frame: &RgbdFrame,
        known: Option<&Point3<f64>>,
    ) -> Result<(Detection, Option<Sighting>), HookError> {
        let mounting = MountingConfig::from_camera_pose(&frame.camera_odom);
        let found = self.detector.detect(&frame.depth, &mounting)?;
        // The known rung in this frame's optical frame.
        let local = known.map(|k| frame.camera_odom.inverse_transform_point(k));
        let chosen = match local {
            None => found.target_candidate(),
            Some(local) => found
                .candidates
                .iter()
                .map(|c| {
                    let d = local - c.center_m;
                    (c, (d - c.axis.into_inner() * c.axis.dot(&d)).norm())
                })
                .filter(|(_, d)| *d <= self.config.sighting_gate_m)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(c, _)| c),
        };
        if let (Some(local), None) = (local, chosen) {
            if let Some(r) = found
                .rejected
                .iter()
                .min_by(|a, b| (a.centroid_m - local).norm().total_cmp(&(b.centroid_m - local).norm()))
            {
                tracing::debug!(
                    "perception: the rung not seen; the nearest refused cluster, {:.0} mm from it: {}",
                    (r.centroid_m - local).norm() * 1e3,
                    r.reason
                );
            }
        }
        let sighting = chosen.map(|c| Sighting {
            candidate: c.clone(),
            centre_odom: frame.camera_odom * c.center_m,
            axis_odom: canonical(frame.camera_odom * c.axis.into_inner()),
        });
        Ok((found, sighting))
    }

    /// Fuses sightings (with their frames) into one estimate in odom. The diameter is the
    /// estimator's window over the frames at each sighting's representative pixel; the centre
    /// the mean of the sightings' centres across their common axis, its std their spread over
    /// the root of their number; both stds floored.
    pub fn estimate(&self, seen: &[(&RgbdFrame, &Sighting)]) -> Option<Measured> {
        let (last_frame, _) = seen.last()?;
        let frames: Vec<WindowFrame> = seen
            .iter()
            .map(|(f, s)| WindowFrame {
                depth: &f.depth,
                color: f.color.as_ref(),
                u: s.candidate.pixel.0,
                v: s.candidate.pixel.1,
            })
            .collect();
        let fusion = self.estimator.estimate_window(&frames).fusion.ok()?;
        let n = seen.len() as f64;
        let axis = canonical(seen.iter().map(|(_, s)| s.axis_odom.into_inner()).sum());
        // Centres moved along the common axis to the first one's foot, then averaged.
        let origin = seen[0].1.centre_odom;
        let across: Vec<Vector3<f64>> = seen
            .iter()
            .map(|(_, s)| {
                let d = s.centre_odom - origin;
                d - axis.into_inner() * axis.dot(&d)
            })
            .collect();
        let mean = across.iter().sum::<Vector3<f64>>() / n;
        let scatter = if seen.len() > 1 {
            (across.iter().map(|d| (d - mean).norm_squared()).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt()
        } else {
            0.0
        };
        Some(Measured {
            estimate: RungEstimate {
                centre: origin + mean,
                axis,
                diameter_m: fusion.diameter_m + self.diameter_offset_m,
                diameter_std_m: diameter_std(&fusion, self.config.diameter_std_floor_m),
                centre_std_m: scatter.max(self.config.centre_std_floor_m),
            },
            frames: seen.len(),
            fusion,
            camera_odom: last_frame.camera_odom,
            stamp_ns: last_frame.stamp_ns,
            sphere: None,
            edges: Vec::new(),
        })
    }

    /// The diameter over `frames` at the pixel of each (`pixels[k]` for `frames[k]`), as an
    /// operator gives it: the centre on the newest measured frame's ray at the edge estimate's
    /// axis range (or one radius behind the surface), the axis from the points in the sphere.
    pub fn at_pixels(&self, frames: &[&RgbdFrame], pixels: &[(f64, f64)]) -> Result<Measured, HookError> {
        let window: Vec<WindowFrame> = frames
            .iter()
            .zip(pixels)
            .map(|(f, (u, v))| WindowFrame { depth: &f.depth, color: f.color.as_ref(), u: *u, v: *v })
            .collect();
        let result = self.estimator.estimate_window(&window);
        let fusion = result.fusion?;
        let Some((k, m)) =
            result.frames.iter().enumerate().rev().find_map(|(k, f)| f.measurement.as_ref().ok().map(|m| (k, m)))
        else {
            return Err(HookError::NotMeasured(
                "no frame of the window has a point-count measurement at the pixel".into(),
            ));
        };
        let frame = frames[k];
        let (u, v) = pixels[k];
        let camera = self.camera();
        let ray = camera.ray(u, v).normalize();
        let edge = result.frames[k].edge.as_ref().and_then(|e| e.as_ref().ok());
        let centre_cam = match edge {
            Some(e) => Point3::from(ray * e.axis_range_m),
            None => m.representative.point + ray * (0.5 * fusion.diameter_m),
        };
        let axis_cam = m.axis.map(|a| a.direction.into_inner()).unwrap_or_else(|| ray.cross(&Vector3::y()).normalize());
        let to_odom = &frame.camera_odom;
        let edges = edge
            .map(|e| {
                let at = |(u, v): (f64, f64)| to_odom * Point3::from(camera.ray(u, v).normalize() * e.axis_range_m);
                e.lines.iter().map(|(a, b)| [at(*a), at(*b)]).collect()
            })
            .unwrap_or_default();
        Ok(Measured {
            estimate: RungEstimate {
                centre: to_odom * centre_cam,
                axis: canonical(to_odom * axis_cam),
                diameter_m: fusion.diameter_m + self.diameter_offset_m,
                diameter_std_m: diameter_std(&fusion, self.config.diameter_std_floor_m),
                centre_std_m: self.config.centre_std_floor_m,
            },
            frames: fusion.frames.len(),
            fusion,
            camera_odom: *to_odom,
            stamp_ns: frame.stamp_ns,
            sphere: Some((to_odom * m.sphere.center, m.sphere.radius)),
            edges,
        })
    }

    /// `estimate` carried over a base travel of `travelled_m` without seeing the rung: its
    /// centre std grown by the odometry's drift.
    ///
    /// ```
    /// # let camera = rung_rgbd::CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    /// # let estimator = rung_cylinder::EstimatorConfig::default();
    /// # let perception = rung_hook::Perception::new(&camera, Default::default(), &estimator,
    /// #     estimator.intrinsics_model(), rung_hook::HookConfig::default().perception).unwrap();
    /// let e = rung_plan::RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.003);
    /// // 0.4 m at 1 % drift: 4 mm of odometry error on top of 3 mm, in quadrature.
    /// assert!((perception.carried(&e, 0.4).centre_std_m - 0.005).abs() < 1e-12);
    /// ```
    pub fn carried(&self, estimate: &RungEstimate, travelled_m: f64) -> RungEstimate {
        let mut e = estimate.clone();
        e.centre_std_m = e.centre_std_m.hypot(self.config.odometry_drift_fraction * travelled_m);
        e
    }
}
