//! The camera's mounting angles estimated from what it sees: a hand-assembled mast camera is
//! off its URDF pose by a degree or so, and a degree of pitch moves a rung seen at 0.8 m by
//! 14 mm. Gravity in the camera's frame follows from the scene's own geometry: walls and the
//! sides of boxes are vertical (their normals level), floors and table tops horizontal (their
//! normals along gravity), and a ladder's rungs are level, leaning ladder or not. The believed
//! gravity (the URDF's) is moved to the one that best fits these, under a prior on the mount's
//! error; the correction is a rotation of the camera in its mount (its yaw about gravity
//! stays unknown: nothing level in the scene tells it).
//!
//! The robot's frame is its floor's, and a floor may slope against gravity: the floor the robot
//! stands on (the horizontal plane at the camera's height below it) tells the mount alone, while
//! walls, box sides, table tops and rungs, built to gravity, tell the mount plus the floor's
//! slope. The slope is a second unknown under its own prior (`floor_slope_deg`), common to all of
//! them: with the floor out of view, their reading is shared between the two by the priors.
//!
//! The planes are found by RANSAC on a grid of the depth image's pixels, refined by the
//! principal axes of their inliers.

use nalgebra::{Isometry3, Matrix2, Matrix3, Matrix4, Point3, UnitQuaternion, Vector2, Vector3, Vector4};
use rung_detect::Detection;
use rung_rgbd::CameraModel;
use serde::{Deserialize, Serialize};

use crate::RgbdFrame;

/// How the robot estimates its camera's mounting (`[mounting]` in config/hook.toml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountingSettings {
    /// Estimate the mounting angles from the first frames at rest (false: trust the URDF).
    pub estimate: bool,
    /// The mount's angle error the robot expects before it looks (deg, one std per axis).
    pub prior_deg: f64,
    /// The mount's roll error expected (deg, one std) when it differs from `prior_deg`: a
    /// camera aimed at a scene by pitching it is still levelled in roll. A nearly parallel pair
    /// of planes (a leaning ladder before its wall) then cannot roll the estimate: the roll
    /// their disagreement asks for is out of the prior's reach and the second one is left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_prior_deg: Option<f64>,
    /// The floor's slope against gravity the robot expects (deg, one std per axis): what is
    /// built to gravity tells the mount only to within it (0: the floor is level).
    pub floor_slope_deg: f64,
    /// The depth image is read every this many pixels and rows for the planes...
    pub pixel_step: usize,
    /// ... within this range (m), where the sensor's noise leaves a plane's normal sharp.
    pub max_range_m: f64,
    /// A reading lies on a plane within this distance (m) at 1 m, growing with the square of
    /// the range as the sensor's depth step does.
    pub inlier_at_1m_m: f64,
    /// A plane counts when it holds at least this share of the grid's readings.
    pub min_plane_share: f64,
    /// A plane's normal is level (a vertical surface) or along gravity (a horizontal one)
    /// within this angle (deg) by the believed gravity; other planes say nothing.
    pub class_tolerance_deg: f64,
    /// The error of a plane's normal (deg): the sensor's depth scale and focal errors tilt it.
    pub plane_normal_std_deg: f64,
    /// The error of a detected rung's axis (deg).
    pub rung_axis_std_deg: f64,
}

/// What the robot learnt of its camera's mounting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountingEstimate {
    /// The camera's true optical frame in the one the URDF gives: applied on the right of
    /// every camera pose the robot looks up.
    pub correction: UnitQuaternion<f64>,
    /// The estimate's standard deviation (rad), the larger of its two axes.
    pub std_rad: f64,
    /// Vertical planes, horizontal planes and rung axes that entered it.
    pub vertical_planes: usize,
    /// Horizontal planes that entered it.
    pub horizontal_planes: usize,
    /// Rung axes that entered it.
    pub rung_axes: usize,
    /// The camera's height above the lowest horizontal plane below it (the floor, m), when one
    /// entered the estimate.
    pub floor_distance_m: Option<f64>,
}

impl MountingEstimate {
    /// No correction.
    pub const NONE: MountingEstimate = MountingEstimate {
        correction: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        std_rad: 0.0,
        vertical_planes: 0,
        horizontal_planes: 0,
        rung_axes: 0,
        floor_distance_m: None,
    };

    /// `camera_odom` (the URDF's mounting) corrected by this estimate.
    pub fn apply(&self, camera_odom: &Isometry3<f64>) -> Isometry3<f64> {
        let mut out = *camera_odom;
        out.rotation *= self.correction;
        out
    }

    /// `camera_odom` as the URDF's mounting gives it, from one this estimate corrected.
    pub fn undo(&self, camera_odom: &Isometry3<f64>) -> Isometry3<f64> {
        let mut out = *camera_odom;
        out.rotation *= self.correction.inverse();
        out
    }

    /// The correction's angle (deg).
    pub fn angle_deg(&self) -> f64 {
        self.correction.angle().to_degrees()
    }
}

/// A small deterministic generator for RANSAC's samples (splitmix64).
struct Samples(u64);

impl Samples {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % n as u64) as usize
    }
}

/// A plane through points: its unit normal and its offset (`normal . p` on it).
#[derive(Debug, Clone, Copy)]
struct Plane {
    normal: Vector3<f64>,
    offset: f64,
}

const RANSAC_ITERATIONS: usize = 200;

/// Whether `p` lies within `band` times the tolerance of the plane through `centre` with unit
/// normal `n`.
fn inlier(settings: &MountingSettings, p: &Point3<f64>, centre: &Point3<f64>, n: &Vector3<f64>, band: f64) -> bool {
    (p - centre).dot(n).abs() <= band * settings.inlier_at_1m_m * p.z.max(0.3).powi(2)
}

/// The largest planes in `points` (each at least `min` points), up to `max_planes`.
fn planes(points: &mut Vec<Point3<f64>>, settings: &MountingSettings, min: usize, max_planes: usize) -> Vec<Plane> {
    let mut rng = Samples(0x6d6f_756e_7469_6e67);
    let mut found = Vec::new();
    while found.len() < max_planes && points.len() >= min.max(3) {
        let mut best: Option<(usize, Point3<f64>, Vector3<f64>)> = None;
        for _ in 0..RANSAC_ITERATIONS {
            let (a, b, c) =
                (points[rng.below(points.len())], points[rng.below(points.len())], points[rng.below(points.len())]);
            let n = (b - a).cross(&(c - a));
            if n.norm() < 1e-6 {
                continue;
            }
            let n = n.normalize();
            let count = points.iter().filter(|p| inlier(settings, p, &a, &n, 1.0)).count();
            if best.is_none_or(|(k, _, _)| count > k) {
                best = Some((count, a, n));
            }
        }
        let Some((count, a, n)) = best else { break };
        if count < min {
            break;
        }
        // Refined: the least-variance axis through the mean of the readings within half the
        // tolerance of the plane so far (a wide band leans toward the surfaces the plane
        // meets at its edges; a band symmetric about the plane leaves its normal unbiased).
        let (mut centre, mut normal) = (a, n);
        for band in [1.0, 0.5, 0.5, 0.5] {
            let inliers: Vec<&Point3<f64>> =
                points.iter().filter(|p| inlier(settings, p, &centre, &normal, band)).collect();
            if inliers.len() < 3 {
                break;
            }
            let mean = inliers.iter().map(|p| p.coords).sum::<Vector3<f64>>() / inliers.len() as f64;
            let scatter: Matrix3<f64> = inliers.iter().map(|p| (p.coords - mean) * (p.coords - mean).transpose()).sum();
            let eigen = scatter.symmetric_eigen();
            normal = eigen.eigenvectors.column(eigen.eigenvalues.imin()).into_owned().normalize();
            centre = Point3::from(mean);
        }
        points.retain(|p| !inlier(settings, p, &centre, &normal, 1.0));
        found.push(Plane { normal, offset: normal.dot(&centre.coords) });
    }
    found
}

/// The mounting that `frame` shows: planes of its depth and the axes of `detection`'s rungs
/// (optical frame, as detected under the believed mounting), against the gravity that
/// `frame.camera_odom` (odom z up) believes. `None` when nothing in view constrains it.
pub fn estimate_mounting(
    frame: &RgbdFrame,
    camera: &CameraModel,
    detection: Option<&Detection>,
    settings: &MountingSettings,
) -> Option<MountingEstimate> {
    let believed = (frame.camera_odom.inverse() * -Vector3::z()).normalize();
    let step = settings.pixel_step.max(1);
    let depth = &frame.depth;
    let mut points = Vec::new();
    for v in (step / 2..depth.height as usize).step_by(step) {
        for u in (step / 2..depth.width as usize).step_by(step) {
            let z = depth.get(u as u32, v as u32) as f64;
            if z > 0.0 && z <= settings.max_range_m {
                points.push(camera.back_project(u as f64, v as f64, z));
            }
        }
    }
    let min = ((points.len() as f64) * settings.min_plane_share).ceil() as usize;
    let found = planes(&mut points, settings, min.max(50), 4);
    let tolerance = settings.class_tolerance_deg.to_radians();
    // The correction's two degrees of freedom: gravity moved within the plane normal to it.
    let e1 =
        believed.cross(&Vector3::x()).try_normalize(1e-6).unwrap_or_else(|| believed.cross(&Vector3::y()).normalize());
    let e2 = believed.cross(&e1).normalize();
    // Each observation as rows `row . x = target` with a standard deviation, strongest first:
    // planes by their size, then the rungs' axes.
    let mut observations: Vec<Observation> = Vec::new();
    let plane_std = settings.plane_normal_std_deg.to_radians();
    for p in &found {
        let along = p.normal.dot(&believed);
        if along.abs() < tolerance.sin() {
            observations.push(Observation::level(&p.normal, &believed, &e1, &e2, plane_std, Kind::Vertical));
        } else if along.abs() > tolerance.cos() {
            // Gravity along the normal: believed + x1 e1 + x2 e2 parallel to n.
            let n = p.normal * along.signum();
            let scale = n.dot(&believed);
            observations.push(Observation {
                rows: vec![(Vector2::new(1.0, 0.0), n.dot(&e1) / scale), (Vector2::new(0.0, 1.0), n.dot(&e2) / scale)],
                std: plane_std,
                kind: Kind::Horizontal,
                below_m: Some(p.offset * along.signum()),
            });
        }
    }
    let rung_std = settings.rung_axis_std_deg.to_radians();
    for c in detection.map(|d| d.candidates.as_slice()).unwrap_or_default() {
        observations.push(Observation::level(&c.principal_axis, &believed, &e1, &e2, rung_std, Kind::Rung));
    }
    // The unknowns: the mount's correction (x1, x2; the floor's normal = believed + x1 e1 +
    // x2 e2) and the floor's slope (s1, s2; gravity = the floor's normal + s1 e1 + s2 e2). The
    // floor under the robot observes x, everything built to gravity x + s.
    let believed_height = frame.camera_odom.translation.vector.z;
    let is_floor = |o: &Observation| o.below_m.is_some_and(|d| (d - believed_height).abs() <= FLOOR_MATCH_M);
    let lift = |o: &Observation, row: &Vector2<f64>| {
        let s = if is_floor(o) { Vector2::zeros() } else { *row };
        Vector4::new(row.x, row.y, s.x, s.y)
    };
    // Taken in turn, each only when it agrees with what the others so far say within three
    // standard deviations (a leaning ladder's plane is not vertical, a table edge may not be
    // level): the first against the priors alone.
    // x1 turns gravity about the optical x axis (pitch), x2 about the forward one (roll).
    let pitch_prior = settings.prior_deg.to_radians();
    let roll_prior = settings.roll_prior_deg.unwrap_or(settings.prior_deg).to_radians();
    let slope = settings.floor_slope_deg.to_radians().max(MIN_SLOPE_RAD);
    let mut information = Matrix4::from_diagonal(&Vector4::new(
        pitch_prior.powi(-2),
        roll_prior.powi(-2),
        slope.powi(-2),
        slope.powi(-2),
    ));
    let mut evidence = Vector4::zeros();
    let mut counts = [0usize; 3];
    let mut floor_distance_m: Option<f64> = None;
    for o in &observations {
        let covariance = information.try_inverse()?;
        let x = covariance * evidence;
        let agrees = o.rows.iter().all(|(row, target)| {
            let row = lift(o, row);
            let spread = (o.std * o.std + (row.transpose() * covariance * row)[0]).sqrt();
            (row.dot(&x) - target).abs() <= 3.0 * spread
        });
        if !agrees {
            continue;
        }
        let w = 1.0 / (o.std * o.std);
        for (row, target) in &o.rows {
            let row = lift(o, row);
            information += w * row * row.transpose();
            evidence += w * row * *target;
        }
        counts[o.kind as usize] += 1;
        if let Some(d) = o.below_m.filter(|d| *d > 0.0) {
            floor_distance_m = Some(floor_distance_m.map_or(d, |f| f.max(d)));
        }
    }
    if counts.iter().sum::<usize>() == 0 {
        return None;
    }
    let covariance = information.try_inverse()?;
    let x = covariance * evidence;
    let floor_normal = (believed + e1 * x.x + e2 * x.y).normalize();
    let correction =
        UnitQuaternion::rotation_between(&floor_normal, &believed).unwrap_or_else(UnitQuaternion::identity);
    let mount: Matrix2<f64> = covariance.fixed_view::<2, 2>(0, 0).into_owned();
    let std_rad = mount.symmetric_eigen().eigenvalues.max().max(0.0).sqrt();
    Some(MountingEstimate {
        correction,
        std_rad,
        vertical_planes: counts[Kind::Vertical as usize],
        horizontal_planes: counts[Kind::Horizontal as usize],
        rung_axes: counts[Kind::Rung as usize],
        floor_distance_m,
    })
}

/// The mounting of a camera that nothing tells, from its depth frame alone (a recording
/// without the robot's TF, a folder of frames): gravity from the scene's planes and the rungs
/// the detector finds, starting from `nominal`, twice (the second time with the rungs found
/// under the first estimate); the height from the floor when it is seen, else the nominal one.
/// `settings.prior_deg` and `class_tolerance_deg` should cover how far the camera may be from
/// `nominal`.
pub fn mounting_from_scene(
    depth: &rung_rgbd::DepthImage,
    detector: &rung_detect::Detector,
    nominal: &rung_detect::MountingConfig,
    settings: &MountingSettings,
) -> rung_detect::MountingConfig {
    let mut mounting = *nominal;
    for _ in 0..2 {
        let pose = mounting.camera_pose();
        let frame = RgbdFrame { depth: depth.clone(), color: None, camera_odom: pose, stamp_ns: 0 };
        let detection = detector.detect(depth, &mounting).ok();
        let Some(m) = estimate_mounting(&frame, &detector.camera, detection.as_ref(), settings) else { break };
        let height = m.floor_distance_m.unwrap_or(mounting.camera_height_m);
        mounting = rung_detect::MountingConfig {
            camera_height_m: height,
            ..rung_detect::MountingConfig::from_camera_pose(&m.apply(&pose))
        };
        tracing::debug!(
            "mounting from the scene: pitch {:.2} deg down, roll {:.2} deg, {:.3} m high (std {:.2} deg; {} vertical and {} horizontal planes, {} rung axes)",
            mounting.camera_pitch_down_deg,
            mounting.camera_roll_deg,
            mounting.camera_height_m,
            m.std_rad.to_degrees(),
            m.vertical_planes,
            m.horizontal_planes,
            m.rung_axes
        );
    }
    mounting
}

/// A horizontal plane this close (m) to the camera's believed height above the floor is the
/// floor the robot stands on: the mount's position is known to a centimetre, and tables and
/// shelves stand far higher.
const FLOOR_MATCH_M: f64 = 0.1;

/// The floor's slope prior is never tighter than this (rad): a level floor pins the slope
/// without making the information matrix singular.
const MIN_SLOPE_RAD: f64 = 1e-6;

/// What an observation of gravity comes from.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Vertical = 0,
    Horizontal = 1,
    Rung = 2,
}

/// Linear constraints on the correction `x` (gravity = believed + x1 e1 + x2 e2).
struct Observation {
    rows: Vec<(Vector2<f64>, f64)>,
    std: f64,
    kind: Kind,
    /// For a horizontal plane, how far below the camera it lies (m; negative above).
    below_m: Option<f64>,
}

impl Observation {
    /// A level direction `d`: `d . (believed + x1 e1 + x2 e2) = 0`.
    fn level(
        d: &Vector3<f64>,
        believed: &Vector3<f64>,
        e1: &Vector3<f64>,
        e2: &Vector3<f64>,
        std: f64,
        kind: Kind,
    ) -> Observation {
        Observation { rows: vec![(Vector2::new(d.dot(e1), d.dot(e2)), -d.dot(believed))], std, kind, below_m: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rung_rgbd::DepthImage;

    fn settings() -> MountingSettings {
        crate::HookConfig::default().mounting
    }

    /// A depth image of a wall `d` m ahead of a camera truly pitched down by `pitch` (rad),
    /// and of the floor `h` m below it.
    fn wall_and_floor(camera: &CameraModel, pitch: f64, d: f64, h: f64) -> DepthImage {
        sloped_wall_and_floor(camera, pitch, 0.0, d, h)
    }

    /// Like [`wall_and_floor`], the wall's top leaning `lean` (rad) toward the camera against
    /// the floor (away when negative): a wall built to gravity on a floor sloping by `lean`.
    fn sloped_wall_and_floor(camera: &CameraModel, pitch: f64, lean: f64, d: f64, h: f64) -> DepthImage {
        let mut depth = DepthImage::new(camera.width, camera.height);
        // In the true optical frame: down (the floor's -z) and the wall's normal, forward (the
        // floor's x) turned by the lean.
        let down = Vector3::new(0.0, pitch.cos(), pitch.sin());
        let level = Vector3::new(0.0, -pitch.sin(), pitch.cos());
        let forward = level * lean.cos() + down * lean.sin();
        for v in 0..camera.height {
            for u in 0..camera.width {
                let ray = camera.ray(u as f64, v as f64);
                let t_wall = d / ray.dot(&forward);
                let t_floor = if ray.dot(&down) > 1e-6 { h / ray.dot(&down) } else { f64::INFINITY };
                let t = t_wall.min(t_floor);
                if t > 0.0 && t.is_finite() {
                    depth.set(u, v, (ray * t).z as f32);
                }
            }
        }
        depth
    }

    #[test]
    fn a_pitched_camera_is_found_from_the_wall_and_the_floor() {
        let camera = CameraModel::pinhole(160, 120, 142.6, 142.6, 79.5, 59.5);
        let believed_pitch = 0.2_f64;
        let true_pitch = believed_pitch + 1f64.to_radians();
        let depth = wall_and_floor(&camera, true_pitch, 2.2, 1.0);
        // The believed camera: pitched 0.2 rad down, optical z forward-down.
        let optical = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), believed_pitch)
            * UnitQuaternion::from_matrix(&Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0));
        let frame = RgbdFrame {
            depth,
            color: None,
            camera_odom: Isometry3::from_parts(Vector3::new(0.0, 0.0, 1.0).into(), optical),
            stamp_ns: 0,
        };
        let mut s = settings();
        s.pixel_step = 2;
        let m = estimate_mounting(&frame, &camera, None, &s).unwrap();
        assert_eq!((m.vertical_planes, m.horizontal_planes), (1, 1), "{m:?}");
        // The corrected pose sees gravity as the true camera does.
        let corrected = m.apply(&frame.camera_odom);
        let seen = corrected.inverse() * -Vector3::z();
        let truth = Vector3::new(0.0, true_pitch.cos(), true_pitch.sin());
        let error = seen.angle(&truth).to_degrees();
        assert!(error < 0.05, "gravity off by {error} deg after the correction of {} deg", m.angle_deg());
        assert!((m.angle_deg() - 1.0).abs() < 0.05, "{}", m.angle_deg());
    }

    /// The believed camera of the tests: 1 m above the floor, pitched 0.2 rad down.
    fn believed_frame(depth: DepthImage) -> RgbdFrame {
        let optical = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.2)
            * UnitQuaternion::from_matrix(&Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0));
        RgbdFrame {
            depth,
            color: None,
            camera_odom: Isometry3::from_parts(Vector3::new(0.0, 0.0, 1.0).into(), optical),
            stamp_ns: 0,
        }
    }

    #[test]
    fn on_a_sloping_floor_the_floor_in_view_gives_the_mount_and_a_wall_alone_a_share_of_its_lean() {
        let camera = CameraModel::pinhole(160, 120, 142.6, 142.6, 79.5, 59.5);
        // The camera truly 1 deg more pitched than the URDF says against the floor; the wall,
        // built to gravity, leans 1 deg away from the camera against the floor.
        let (mount, lean) = (1f64.to_radians(), -1f64.to_radians());
        let mut s = settings();
        s.pixel_step = 2;
        let both = believed_frame(sloped_wall_and_floor(&camera, 0.2 + mount, lean, 2.2, 1.0));
        let m = estimate_mounting(&both, &camera, None, &s).unwrap();
        assert_eq!((m.vertical_planes, m.horizontal_planes), (1, 1), "{m:?}");
        assert!((m.angle_deg() - 1.0).abs() < 0.1, "{} deg with the floor in view", m.angle_deg());
        // A level-floor model splits the two: the wall's 2 deg against the floor's 1.
        let level = MountingSettings { floor_slope_deg: 0.0, ..s };
        let l = estimate_mounting(&both, &camera, None, &level).unwrap();
        assert!(l.angle_deg() > 1.2, "{} deg believing the floor level", l.angle_deg());
        // The wall alone (the floor 100 m down, out of range) reads mount + lean, 2 deg, of
        // which the priors give the mount 2^2 / (2^2 + 1^2).
        let wall = believed_frame(sloped_wall_and_floor(&camera, 0.2 + mount, lean, 2.2, 100.0));
        let w = estimate_mounting(&wall, &camera, None, &s).unwrap();
        assert_eq!(w.horizontal_planes, 0);
        let share = s.prior_deg.powi(2) / (s.prior_deg.powi(2) + s.floor_slope_deg.powi(2));
        assert!((w.angle_deg() - 2.0 * share).abs() < 0.1, "{} deg from the wall alone", w.angle_deg());
    }

    /// A wall `d` m ahead of a level-rolled camera truly pitched down by `pitch` (rad), and in the
    /// middle third of the image a ladder's plane 0.2 m in front of it, its top leaning back by
    /// `lean` and turned `yaw` about the vertical against the wall (rad).
    fn wall_and_ladder_plane(camera: &CameraModel, pitch: f64, d: f64, lean: f64, yaw: f64) -> DepthImage {
        let down = Vector3::new(0.0, pitch.cos(), pitch.sin());
        let forward = Vector3::new(0.0, -pitch.sin(), pitch.cos());
        let ladder = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(down), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -lean)
            * forward;
        let mut depth = DepthImage::new(camera.width, camera.height);
        for v in 0..camera.height {
            for u in 0..camera.width {
                let ray = camera.ray(u as f64, v as f64);
                let t_wall = d / ray.dot(&forward);
                let t_ladder = (d - 0.2) * forward.dot(&ladder) / ray.dot(&ladder);
                let middle = (camera.width / 3..2 * camera.width / 3).contains(&u);
                let t = if middle { t_ladder.min(t_wall) } else { t_wall };
                depth.set(u, v, (ray * t).z as f32);
            }
        }
        depth
    }

    #[test]
    fn a_ladder_plane_turned_against_its_wall_does_not_roll_a_camera_levelled_in_roll() {
        // Two vertical-looking planes 10 deg apart fix gravity as their normals' cross product:
        // a ladder leaning 6 deg and turned 8 deg against the wall asks for a 40 deg roll. Under
        // `rung detect`'s wide prior for an unknown camera (20 deg) that roll was taken; a
        // camera is aimed by pitching it and levelled in roll, and the roll's own prior leaves
        // the ladder's plane out.
        let camera = CameraModel::pinhole(160, 120, 142.6, 142.6, 79.5, 59.5);
        let frame = believed_frame(wall_and_ladder_plane(&camera, 0.2, 1.8, 6f64.to_radians(), 8f64.to_radians()));
        let unknown = MountingSettings {
            prior_deg: 20.0,
            class_tolerance_deg: 30.0,
            floor_slope_deg: 0.0,
            pixel_step: 2,
            ..settings()
        };
        let rolled = estimate_mounting(&frame, &camera, None, &unknown).unwrap();
        assert_eq!(rolled.vertical_planes, 2, "{rolled:?}");
        assert!(rolled.angle_deg() > 10.0, "the pair of planes alone: {} deg", rolled.angle_deg());
        let levelled = MountingSettings { roll_prior_deg: Some(5.0), ..unknown };
        let m = estimate_mounting(&frame, &camera, None, &levelled).unwrap();
        assert_eq!(m.vertical_planes, 1, "{m:?}");
        assert!(m.angle_deg() < 0.5, "{} deg with the roll's prior", m.angle_deg());
    }

    #[test]
    fn nothing_in_view_says_nothing() {
        let camera = CameraModel::pinhole(16, 12, 14.0, 14.0, 7.5, 5.5);
        let frame =
            RgbdFrame { depth: DepthImage::new(16, 12), color: None, camera_odom: Isometry3::identity(), stamp_ns: 0 };
        assert!(estimate_mounting(&frame, &camera, None, &settings()).is_none());
    }
}
