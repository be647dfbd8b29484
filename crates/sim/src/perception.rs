//! The robot's perception in a trial: the rung detected in each frame (the detector's target at
//! first, later the candidate nearest what is already known), its centre and axis, the diameters of all frames fused as the paper does (point count and image edges, eq. 3),
//! and the sightings combined into one rung estimate in odom with its uncertainty.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rung_cylinder::{DiameterEstimator, WindowFrame};
use rung_detect::{Candidate, Detection, Detector, MountingConfig};
use rung_plan::RungEstimate;
use rung_rgbd::{ColorImage, DepthImage};
use rung_robot::{Obstacle, Pose2};
use serde::{Deserialize, Serialize};

/// How sightings become an estimate (`[perception]` in config/trials.toml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerceptionConfig {
    /// Frames measured at rest before planning (the paper fuses 5).
    pub frames_at_start: usize,
    /// When the planner finds an estimate too uncertain, the robot measures the rung again at
    /// rest in this many frames, fuses them in and plans once more (0: it refuses at once).
    #[serde(default = "default_frames_on_refusal")]
    pub frames_on_refusal: usize,
    /// The rung to hook: the reachable one whose axis is nearest this height above the floor
    /// (m; the detector's `nearest-height` rule).
    pub target_height_m: f64,
    /// A later frame's candidate is the rung already known when its axis passes within this
    /// distance (m) of the known centre.
    pub sighting_gate_m: f64,
    /// Smallest standard deviation (m) credited to a fused diameter: what the estimator's
    /// accuracy tables show for the model in use, not its spread within one window.
    pub diameter_std_floor_m: f64,
    /// Smallest standard deviation (m) credited to a fused centre: the detector's centre error
    /// that frames of one pose share (its measured accuracy, the camera's extrinsics).
    pub centre_std_floor_m: f64,
    /// Odometry's error growth (m of position per m travelled) credited to an estimate carried
    /// over while the base moves without seeing the rung.
    pub odometry_drift_fraction: f64,
    /// Added to every diameter estimate (m): 0, except to show that the judge depends on the
    /// truth (`rung trials --diameter-bias-mm`).
    pub diameter_bias_m: f64,
}

fn default_frames_on_refusal() -> usize {
    10
}

impl PerceptionConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=100).contains(&self.frames_at_start) {
            return Err(format!("`perception.frames_at_start` = {}: give 1 to 100", self.frames_at_start));
        }
        if self.frames_on_refusal > 100 {
            return Err(format!("`perception.frames_on_refusal` = {}: give 0 to 100", self.frames_on_refusal));
        }
        if !(self.target_height_m.is_finite() && (0.0..3.0).contains(&self.target_height_m)) {
            return Err(format!("`perception.target_height_m` = {}: give 0 to 3 m", self.target_height_m));
        }
        for (name, v) in [
            ("perception.sighting_gate_m", self.sighting_gate_m),
            ("perception.diameter_std_floor_m", self.diameter_std_floor_m),
            ("perception.centre_std_floor_m", self.centre_std_floor_m),
            ("perception.odometry_drift_fraction", self.odometry_drift_fraction),
        ] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(format!("`{name}` = {v}: give a value in [0, 1)"));
            }
        }
        if !(self.diameter_bias_m.is_finite() && self.diameter_bias_m.abs() < 0.05) {
            return Err(format!("`perception.diameter_bias_m` = {}: give less than 0.05 m", self.diameter_bias_m));
        }
        Ok(())
    }
}

/// The rung in one frame.
#[derive(Debug, Clone)]
pub struct Sighting {
    /// The detector's candidate (optical frame).
    pub candidate: Candidate,
    /// Its centre and axis in odom (through the believed camera pose).
    pub centre_odom: Point3<f64>,
    pub axis_odom: Unit<Vector3<f64>>,
}

/// One frame as perception sees it.
pub struct SeenFrame<'a> {
    pub depth: &'a DepthImage,
    pub color: &'a ColorImage,
    /// The optical frame in odom, as odometry believes.
    pub camera_odom: Isometry3<f64>,
}

/// The detector and the estimator of the robot's camera.
#[derive(Debug, Clone)]
pub struct Perception {
    pub detector: Detector,
    pub estimator: DiameterEstimator,
    pub mounting: MountingConfig,
    pub config: PerceptionConfig,
}

/// An estimate with the frames it came from.
#[derive(Debug, Clone)]
pub struct Measured {
    pub estimate: RungEstimate,
    pub sightings: usize,
    /// The estimator's fusion of the frames (each method's mean and std, eq. 3's weights).
    pub fusion: rung_cylinder::Fusion,
}

impl Perception {
    /// The perception of a camera: the detector with `detection`'s settings but its target rule
    /// set to the reachable rung nearest `config.target_height_m`, and the paper's estimator
    /// (point count and edges fused) with `estimator`'s settings and `model`.
    pub fn new(
        camera: &rung_rgbd::CameraModel,
        mut detection: rung_detect::DetectionConfig,
        estimator: &rung_cylinder::EstimatorConfig,
        model: rung_cylinder::DiameterModel,
        config: PerceptionConfig,
    ) -> Result<Self, rung_detect::DetectError> {
        detection.target.rule = rung_detect::TargetRule::NearestHeight;
        detection.target.height_m = config.target_height_m;
        let detector = Detector::new(camera.clone(), detection.clone(), estimator.point_count.clone(), model.clone())?;
        Ok(Perception {
            detector,
            estimator: DiameterEstimator {
                counter: rung_cylinder::PointCounter::new(camera.clone(), estimator.point_count.clone()),
                model,
                edges: rung_cylinder::EdgeEstimator::new(camera, estimator.edge.clone()),
                fusion: estimator.fusion.clone(),
                method: rung_cylinder::Method::Fused,
            },
            mounting: detection.mounting,
            config,
        })
    }

    /// Detects in `frame` and picks the rung: near `known` when given, else the detector's target.
    pub fn sight(
        &self,
        frame: &SeenFrame,
        known: Option<&Point3<f64>>,
    ) -> Result<(Detection, Option<Sighting>), rung_detect::DetectError> {
        let found = self.detector.detect(frame.depth, &self.mounting)?;
        let chosen = match known {
            None => found.target_candidate(),
            Some(k) => {
                let local = frame.camera_odom.inverse_transform_point(k);
                found
                    .candidates
                    .iter()
                    .map(|c| {
                        let d = local - c.center_m;
                        (c, (d - c.axis.into_inner() * c.axis.dot(&d)).norm())
                    })
                    .filter(|(_, d)| *d <= self.config.sighting_gate_m)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(c, _)| c)
            }
        };
        let sighting = chosen.map(|c| {
            let mut axis = frame.camera_odom * c.axis.into_inner();
            if axis.y < 0.0 {
                axis = -axis;
            }
            Sighting {
                candidate: c.clone(),
                centre_odom: frame.camera_odom * c.center_m,
                axis_odom: Unit::new_normalize(axis),
            }
        });
        Ok((found, sighting))
    }

    /// Fuses sightings (with their frames) into one estimate in odom. The diameter is the
    /// estimator's window over the frames at each sighting's representative pixel; the centre
    /// the mean of the sightings' centres, its std their spread over the root of their number,
    /// floored.
    pub fn estimate(&self, seen: &[(&SeenFrame, &Sighting)]) -> Option<Measured> {
        if seen.is_empty() {
            return None;
        }
        let frames: Vec<WindowFrame> = seen
            .iter()
            .map(|(f, s)| WindowFrame {
                depth: f.depth,
                color: Some(f.color),
                u: s.candidate.pixel.0,
                v: s.candidate.pixel.1,
            })
            .collect();
        let window = self.estimator.estimate_window(&frames);
        let fusion = window.fusion.ok()?;
        let n = seen.len() as f64;
        let spread = |stats: Option<&rung_cylinder::MethodStats>| stats.map(|m| m.std_m / (m.frames as f64).sqrt());
        let diameter_std = spread(fusion.point.as_ref())
            .into_iter()
            .chain(spread(fusion.edge.as_ref()))
            .fold(0.0, f64::max)
            .max(self.config.diameter_std_floor_m);
        let mut axis = Vector3::zeros();
        for (_, s) in seen {
            axis += s.axis_odom.into_inner();
        }
        let axis = Unit::new_normalize(axis);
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
        let centre_std = scatter.max(self.config.centre_std_floor_m);
        Some(Measured {
            estimate: RungEstimate {
                centre: origin + mean,
                axis,
                diameter_m: fusion.diameter_m + self.config.diameter_bias_m,
                diameter_std_m: diameter_std,
                centre_std_m: centre_std,
            },
            sightings: seen.len(),
            fusion,
        })
    }

    /// `estimate` carried over a base travel of `travelled_m` without seeing the rung: its centre
    /// std grown by the odometry's drift.
    pub fn carried(&self, estimate: &RungEstimate, travelled_m: f64) -> RungEstimate {
        let mut e = estimate.clone();
        e.centre_std_m = e.centre_std_m.hypot(self.config.odometry_drift_fraction * travelled_m);
        e
    }
}

/// Candidates as cylinder obstacles in odom for the planner, but for any whose centre lies
/// within 50 mm of `except` (the target: the planner models it itself).
pub fn candidate_obstacles(
    candidates: &[Candidate],
    camera_odom: &Isometry3<f64>,
    except: Option<&Point3<f64>>,
) -> Vec<Obstacle> {
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| except.is_none_or(|e| (camera_odom * c.center_m - e).norm() > 0.05))
        .map(|(i, c)| {
            let axis = camera_odom * c.axis.into_inner();
            let rotation = nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &axis)
                .unwrap_or_else(nalgebra::UnitQuaternion::identity);
            Obstacle {
                name: format!("seen rung {i}"),
                shape: rung_robot::Shape::Cylinder { radius: 0.5 * c.diameter_m, half_length: 0.5 * c.extent_m },
                pose: Isometry3::from_parts((camera_odom * c.center_m).coords.into(), rotation),
            }
        })
        .collect()
}

/// The believed optical frame in odom for the base at `base` (odom).
pub fn camera_in_odom(base: &Pose2, camera_in_base: &Isometry3<f64>) -> Isometry3<f64> {
    base.isometry() * camera_in_base
}

/// The scene the camera sees, as box obstacles for the planner: the depth readings (every
/// `pixel_step`-th pixel of every `pixel_step`-th row) in odom, above the floor and within
/// `range_m` of the camera, binned in cubes of `voxel_m`; cubes with at least `min_points`
/// readings, merged into columns of consecutive cubes. Readings within `clearance_m` of a
/// rung's surface in `rungs` are left out: the rungs are obstacles of their own.
pub fn occupancy_obstacles(
    depth: &DepthImage,
    camera: &rung_rgbd::CameraModel,
    camera_odom: &Isometry3<f64>,
    rungs: &[Obstacle],
    settings: &OccupancySettings,
) -> Vec<Obstacle> {
    use std::collections::BTreeMap;
    let s = settings;
    let mut cubes: BTreeMap<(i32, i32, i32), usize> = BTreeMap::new();
    let step = s.pixel_step.max(1);
    let near_rung = |p: &Point3<f64>| {
        rungs.iter().any(|o| {
            let rung_robot::Shape::Cylinder { radius, half_length } = o.shape else { return false };
            let local = o.pose.inverse_transform_point(p);
            local.z.abs() <= half_length + s.clearance_m && local.coords.xy().norm() <= radius + s.clearance_m
        })
    };
    for v in (0..camera.height).step_by(step) {
        for u in (0..camera.width).step_by(step) {
            let z = depth.get(u, v) as f64;
            if z <= 0.0 || z > s.range_m || is_mixed_pixel(depth, u, v, step as u32, s.mixed_pixel_jump_m) {
                continue;
            }
            let p = camera_odom * camera.back_project(u as f64, v as f64, z);
            if p.z < s.floor_clearance_m || near_rung(&p) {
                continue;
            }
            let key =
                ((p.x / s.voxel_m).floor() as i32, (p.y / s.voxel_m).floor() as i32, (p.z / s.voxel_m).floor() as i32);
            *cubes.entry(key).or_default() += 1;
        }
    }
    // Columns: runs of consecutive occupied cubes in z (the map is sorted by x, y, then z).
    let mut out = Vec::new();
    let mut run: Option<(i32, i32, i32, i32)> = None;
    let flush = |r: (i32, i32, i32, i32), out: &mut Vec<Obstacle>| {
        let (i, j, k0, k1) = r;
        let h = s.voxel_m;
        let centre = Vector3::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h, 0.5 * (k0 + k1 + 1) as f64 * h);
        out.push(Obstacle {
            name: format!("seen {:.2} {:.2} {:.2}", centre.x, centre.y, centre.z),
            shape: rung_robot::Shape::Box {
                half_extents: Vector3::new(0.5 * h, 0.5 * h, 0.5 * (k1 - k0 + 1) as f64 * h),
            },
            pose: Isometry3::translation(centre.x, centre.y, centre.z),
        });
    };
    for (&(i, j, k), &n) in &cubes {
        if n < s.min_points {
            continue;
        }
        run = match run {
            Some((ri, rj, k0, k1)) if ri == i && rj == j && k == k1 + 1 => Some((ri, rj, k0, k)),
            Some(r) => {
                flush(r, &mut out);
                Some((i, j, k, k))
            }
            None => Some((i, j, k, k)),
        };
    }
    if let Some(r) = run {
        flush(r, &mut out);
    }
    out
}

/// Whether the reading at `(u, v)` lies between two surfaces, off both its neighbours `step`
/// pixels away on one line (left and right, or above and below) by more than `jump_m` the same
/// way neither: a mixed (flying) pixel at a depth edge, not a surface.
fn is_mixed_pixel(depth: &DepthImage, u: u32, v: u32, step: u32, jump_m: f64) -> bool {
    let z = depth.get(u, v) as f64;
    let at = |du: i64, dv: i64| {
        let (x, y) = (u as i64 + du, v as i64 + dv);
        (x >= 0 && y >= 0 && (x as u32) < depth.width && (y as u32) < depth.height)
            .then(|| depth.get(x as u32, y as u32) as f64)
            .filter(|&d| d > 0.0)
    };
    let s = step.max(1) as i64;
    [((-s, 0), (s, 0)), ((0, -s), (0, s))].iter().any(|&(a, b)| match (at(a.0, a.1), at(b.0, b.1)) {
        (Some(za), Some(zb)) => {
            let (da, db) = (z - za, z - zb);
            da.abs() > jump_m && db.abs() > jump_m && da.signum() != db.signum()
        }
        _ => false,
    })
}

/// How [`occupancy_obstacles`] bins the depth readings (`[occupancy]` in config/trials.toml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OccupancySettings {
    /// Edge of the cubes (m).
    pub voxel_m: f64,
    /// Readings per cube to count it occupied (the sensor's stray readings stay below).
    pub min_points: usize,
    /// Every this many pixels and rows are read.
    pub pixel_step: usize,
    /// Readings farther than this from the camera are ignored (m).
    pub range_m: f64,
    /// Readings lower than this above the floor are the floor (m).
    pub floor_clearance_m: f64,
    /// Readings this close to a rung's surface belong to it (m).
    pub clearance_m: f64,
    /// A reading off both its neighbours on a line, in opposite directions, by more than this
    /// (m) is a mixed pixel between two surfaces and ignored.
    pub mixed_pixel_jump_m: f64,
}
