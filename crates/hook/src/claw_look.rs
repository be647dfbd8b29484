//! The last look before the hook: the claw held above the rung, where the camera sees the claw
//! and the rung in one image. The claw's known shape (the URDF's boxes and cylinders near the
//! TCP) is registered in the depth image, turned and moved, and the rung seen beside it is brought
//! back by the claw's motion from where the arm's model puts it, taken where the claw will cross
//! the rung: what lies between the camera and the claw (the camera's place and turn on its mast,
//! a floor slope the mounting estimate took for the mount's, the principal point, the arm's
//! joint zeros) cancels, since the rung and the claw are seen through the same camera at nearly
//! the same range. (With the claw's offset alone, taken at the middle of its readings some 9 cm
//! behind its TCP, a camera turned a degree about the rung's axis moved the claw 1.5 mm across
//! the throat.)
//!
//! What the look cannot tell is a scale: a focal length or a depth scale off lengthens the lever
//! from the claw down to the rung, about 13 cm, as much. Held straight above its insert pose, the
//! claw's way down to the rung is short, and a joint zero that moves the claw differently at
//! another reach acts over those 10 cm only.

use nalgebra::{Isometry3, Matrix6, Point3, UnitQuaternion, Vector3, Vector6};
use rung_rgbd::{CameraModel, DepthImage};
use rung_robot::{RobotConfig, RobotModel, Shape};
use serde::{Deserialize, Serialize};

use crate::HookError;

/// How the robot looks at its claw before the hook (`[claw_look]` in config/hook.toml).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClawLookSettings {
    /// Look at the claw before the hook (false: hook from the approach's estimate).
    pub enabled: bool,
    /// The heights (m) straight above its insert pose the claw may be held at for the look,
    /// lowest first: the lowest the arm reaches, clear of the rung, with the claw in the
    /// camera's image is taken, and the next one up when the claw is not registered there.
    pub rise_candidates_m: Vec<f64>,
    /// The claw is held this far (m) along the rung from its insert pose, to one side or the
    /// other, so that the arm's wrist does not hide the rung's middle from the camera.
    pub along_rung_m: f64,
    /// The view and the ways to and from it are checked against the rung this much (m) higher
    /// than estimated: as far as the look itself may move it.
    pub clearance_m: f64,
    /// A view is taken when at least this share of the claw's outline (its parts' centres and
    /// corners) is predicted inside the camera's image.
    pub min_share_in_view: f64,
    /// Frames taken at the look.
    pub frames: usize,
    /// The claw's model is every collision primitive of the arm within this distance (m) of the
    /// claw link's origin.
    pub model_radius_m: f64,
    /// Depth readings this close (m) to the claw's predicted surface are searched first ...
    pub search_m: f64,
    /// ... and those within this distance (m) of the registered surface fit at the end: the
    /// depth noise at the claw's range, a few millimetres.
    pub inlier_m: f64,
    /// Fewer fitted readings than this and the look is not trusted.
    pub min_points: usize,
    /// A registered offset larger than this (m) is not trusted: more than the errors between
    /// the camera and the claw can make.
    pub max_offset_m: f64,
    /// A registered rotation larger than this (deg) is not trusted, for the same reason.
    pub max_rotation_deg: f64,
}

impl ClawLookSettings {
    /// Checks every value; the error names the field.
    pub(crate) fn range_error(&self) -> Result<(), String> {
        let rises = &self.rise_candidates_m;
        if rises.is_empty() || rises.iter().any(|r| !r.is_finite()) || rises.windows(2).any(|w| w[0] >= w[1]) {
            return Err(format!("`claw_look.rise_candidates_m` = {rises:?}: give one or more heights, lowest first"));
        }
        for (name, v, max) in [
            ("claw_look.rise_candidates_m", rises.iter().copied().fold(f64::NAN, f64::min), 0.5),
            ("claw_look.rise_candidates_m", rises.iter().copied().fold(f64::NAN, f64::max), 0.5),
            ("claw_look.min_share_in_view", self.min_share_in_view, 1.0),
            ("claw_look.clearance_m", self.clearance_m, 0.1),
            ("claw_look.along_rung_m", self.along_rung_m, 0.3),
            ("claw_look.model_radius_m", self.model_radius_m, 1.0),
            ("claw_look.search_m", self.search_m, 0.2),
            ("claw_look.inlier_m", self.inlier_m, 0.05),
            ("claw_look.max_offset_m", self.max_offset_m, 0.2),
            ("claw_look.max_rotation_deg", self.max_rotation_deg, 20.0),
        ] {
            crate::config::positive_up_to(name, v, max)?;
        }
        if !(1..=30).contains(&self.frames) {
            return Err(format!("`claw_look.frames` = {}: give 1 to 30", self.frames));
        }
        if self.min_points < 10 {
            return Err(format!("`claw_look.min_points` = {}: give at least 10", self.min_points));
        }
        Ok(())
    }
}

/// A solid of the arm's model, placed in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClawPart {
    /// The primitive's frame (URDF conventions: cylinders along its z).
    pub pose: Isometry3<f64>,
    /// The primitive.
    pub shape: Shape,
    /// Whether it is the claw's, whose readings the registration fits; the rest of the arm's
    /// readings are only explained away (the wrist's links move with other joints).
    pub fitted: bool,
}

impl ClawPart {
    /// The nearest point of the part's surface to `p`, and the surface's outward normal there.
    ///
    /// ```
    /// use nalgebra::{Isometry3, Point3, Vector3};
    /// let shape = rung_robot::Shape::Box { half_extents: Vector3::new(0.1, 0.2, 0.3) };
    /// let part = rung_hook::ClawPart { pose: Isometry3::identity(), shape, fitted: true };
    /// let (on, normal) = part.closest(&Point3::new(0.0, 0.0, 0.5));
    /// assert!((on.z - 0.3).abs() < 1e-12 && (normal.z - 1.0).abs() < 1e-12);
    /// // From inside, the nearest face.
    /// let (on, normal) = part.closest(&Point3::new(0.09, 0.0, 0.0));
    /// assert!((on.x - 0.1).abs() < 1e-12 && (normal.x - 1.0).abs() < 1e-12);
    /// ```
    pub fn closest(&self, p: &Point3<f64>) -> (Point3<f64>, Vector3<f64>) {
        let local = self.pose.inverse_transform_point(p);
        let (on, normal) = match self.shape {
            Shape::Box { half_extents: h } => closest_on_box(&local, &h),
            Shape::Cylinder { radius, half_length } => closest_on_cylinder(&local, radius, half_length),
            Shape::Capsule { radius, half_length } => {
                let axis = Point3::new(0.0, 0.0, local.z.clamp(-half_length, half_length));
                closest_on_sphere(&local, &axis, radius)
            }
            Shape::Sphere { radius } => closest_on_sphere(&local, &Point3::origin(), radius),
        };
        (self.pose * on, self.pose * normal)
    }

    /// Whether the part, grown by `margin_m` on every side, lies on the sight line from `eye` to
    /// `p` or holds `p`: a reading there is the part, or a flying pixel between the part and
    /// what is behind it. Every shape is taken as its bounding box (grown along each axis).
    ///
    /// ```
    /// use nalgebra::{Isometry3, Point3, Vector3};
    /// let shape = rung_robot::Shape::Box { half_extents: Vector3::new(0.1, 0.2, 0.3) };
    /// let part = rung_hook::ClawPart { pose: Isometry3::translation(1.0, 0.0, 0.0), shape, fitted: false };
    /// // Seen along +y, level: on it, within the margin, behind it, the part's.
    /// let hides = |p: Point3<f64>| part.hides(&Point3::new(p.x, -5.0, p.z), &p, 0.05);
    /// assert!(hides(Point3::new(1.0, 0.0, 0.34)));
    /// assert!(hides(Point3::new(1.0, 2.0, 0.0)));
    /// // Beside it or in front of it: not.
    /// assert!(!hides(Point3::new(1.0, 0.0, 0.36)));
    /// assert!(!hides(Point3::new(1.0, -1.0, 0.0)));
    /// ```
    pub fn hides(&self, eye: &Point3<f64>, p: &Point3<f64>, margin_m: f64) -> bool {
        let half = match self.shape {
            Shape::Box { half_extents } => half_extents,
            Shape::Cylinder { radius, half_length } => Vector3::new(radius, radius, half_length),
            Shape::Capsule { radius, half_length } => Vector3::new(radius, radius, half_length + radius),
            Shape::Sphere { radius } => Vector3::repeat(radius),
        }
        .add_scalar(margin_m);
        // Slab test of the segment eye -> p against the grown box, in the part's frame.
        let (a, b) = (self.pose.inverse_transform_point(eye), self.pose.inverse_transform_point(p));
        let d = b - a;
        let (mut enter, mut exit) = (0.0_f64, 1.0_f64);
        for i in 0..3 {
            if d[i].abs() < 1e-12 {
                if a[i].abs() > half[i] {
                    return false;
                }
                continue;
            }
            let (t0, t1) = ((-half[i] - a[i]) / d[i], (half[i] - a[i]) / d[i]);
            enter = enter.max(t0.min(t1));
            exit = exit.min(t0.max(t1));
            if enter > exit {
                return false;
            }
        }
        true
    }
}

fn closest_on_sphere(p: &Point3<f64>, centre: &Point3<f64>, radius: f64) -> (Point3<f64>, Vector3<f64>) {
    let d = p - centre;
    let n = if d.norm() > 1e-12 { d.normalize() } else { Vector3::z() };
    (centre + n * radius, n)
}

fn closest_on_box(p: &Point3<f64>, h: &Vector3<f64>) -> (Point3<f64>, Vector3<f64>) {
    let clamped = Point3::from(p.coords.zip_map(h, |x, e| x.clamp(-e, e)));
    let outside = p - clamped;
    if outside.norm() > 1e-12 {
        return (clamped, outside.normalize());
    }
    // Inside: the nearest face.
    let (axis, _) =
        (0..3).map(|i| (i, h[i] - p[i].abs())).fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let mut on = *p;
    let sign = if p[axis] < 0.0 { -1.0 } else { 1.0 };
    on[axis] = sign * h[axis];
    let mut n = Vector3::zeros();
    n[axis] = sign;
    (on, n)
}

fn closest_on_cylinder(p: &Point3<f64>, radius: f64, half_length: f64) -> (Point3<f64>, Vector3<f64>) {
    let rho = p.x.hypot(p.y);
    let radial = if rho > 1e-12 { Vector3::new(p.x / rho, p.y / rho, 0.0) } else { Vector3::x() };
    let z = p.z.clamp(-half_length, half_length);
    let r = rho.min(radius);
    let side = Point3::new(radial.x * radius, radial.y * radius, z);
    let cap = Point3::new(radial.x * r, radial.y * r, half_length.copysign(p.z));
    let inside = rho <= radius && p.z.abs() <= half_length;
    let cap_normal = Vector3::new(0.0, 0.0, 1f64.copysign(p.z));
    if inside {
        return if radius - rho < half_length - p.z.abs() { (side, radial) } else { (cap, cap_normal) };
    }
    if p.z.abs() <= half_length {
        (side, radial)
    } else if rho <= radius {
        (cap, cap_normal)
    } else {
        let edge = Point3::new(radial.x * radius, radial.y * radius, half_length.copysign(p.z));
        let d = p - edge;
        (edge, d.normalize())
    }
}

/// The arm's primitives near its claw, for registering the claw in depth images.
#[derive(Debug, Clone)]
pub struct ClawModel {
    model: RobotModel,
    arm_slots: Vec<usize>,
    /// (link, primitive frame in the link, primitive, whether it is the claw's).
    parts: Vec<(usize, Isometry3<f64>, Shape, bool)>,
}

impl ClawModel {
    /// The primitives of `model`'s arm links (the chain of `robot`'s frames); those within
    /// `radius_m` of the origin of link `claw_link` (the planner's claw) at the arm's zero are
    /// the claw's.
    pub fn new(model: &RobotModel, robot: &RobotConfig, claw_link: usize, radius_m: f64) -> Result<Self, HookError> {
        let chain = model.chain(&robot.frames.arm_root_link, &robot.frames.tcp_link)?;
        let arm_slots: Vec<usize> = chain.model_joints().iter().filter_map(|&j| model.slot_of(j)).collect();
        let poses = model.link_poses(&vec![0.0; model.dof()])?;
        let origin = poses[claw_link].translation.vector;
        let mut parts = Vec::new();
        for (l, link) in model.links().iter().enumerate().filter(|(l, _)| chain.moves(model, *l)) {
            for c in &link.collisions {
                let centre = (poses[l] * c.origin).translation.vector;
                parts.push((l, c.origin, c.shape, (centre - origin).norm() <= radius_m));
            }
        }
        if !parts.iter().any(|p| p.3) {
            return Err(HookError::Config {
                path: model.source().to_path_buf(),
                message: format!("no collision primitive of the arm within {radius_m} m of the claw to register"),
            });
        }
        Ok(ClawModel { model: model.clone(), arm_slots, parts })
    }

    /// The claw's parts in base_link with the arm's joints at `arm` (chain order).
    pub fn parts_in_base(&self, arm: &[f64]) -> Vec<ClawPart> {
        let mut q = vec![0.0; self.model.dof()];
        for (&s, &v) in self.arm_slots.iter().zip(arm) {
            q[s] = v;
        }
        let Ok(poses) = self.model.link_poses(&q) else { return Vec::new() };
        self.parts
            .iter()
            .map(|(l, origin, shape, fitted)| ClawPart { pose: poses[*l] * origin, shape: *shape, fitted: *fitted })
            .collect()
    }

    /// The share of the claw's outline inside `camera`'s image, with the arm's joints at `arm`:
    /// the centres and box corners of its parts, those in front of the camera and projecting
    /// into the image against all of them. `base_to_camera` takes base_link coordinates to the
    /// camera's optical frame.
    ///
    /// ```
    /// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// let claw_link = model.link_index("claw_link").unwrap();
    /// let claw = rung_hook::ClawModel::new(&model, &robot, claw_link, 0.15).unwrap();
    /// let camera = rung_rgbd::CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    /// let optical = model.link_index("camera_color_optical_frame").unwrap();
    /// let camera_in_base = model.link_poses(&vec![0.0; model.dof()]).unwrap()[optical];
    /// // Stowed for travel, the claw is below the mast camera's image.
    /// let stowed = [0.0, -1.05, 1.05, 0.0, -1.5, 0.0];
    /// let share = claw.share_in_view(&stowed, &camera_in_base.inverse(), &camera);
    /// assert!(share < 0.4, "{share}");
    /// // Reaching forward and up, the claw is in front of the camera.
    /// let reaching = [0.0, 0.4, -0.6, 0.0, 0.2, 0.0];
    /// let share = claw.share_in_view(&reaching, &camera_in_base.inverse(), &camera);
    /// assert!(share > 0.9, "{share}");
    /// ```
    pub fn share_in_view(&self, arm: &[f64], base_to_camera: &Isometry3<f64>, camera: &CameraModel) -> f64 {
        let (w, h) = (camera.width as f64, camera.height as f64);
        let mut points = Vec::new();
        for part in self.parts_in_base(arm).iter().filter(|p| p.fitted) {
            points.push(part.pose * Point3::origin());
            if let Shape::Box { half_extents: e } = part.shape {
                for k in 0..8 {
                    let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    points.push(part.pose * Point3::new(s(1) * e.x, s(2) * e.y, s(4) * e.z));
                }
            }
        }
        let inside = points
            .iter()
            .filter(|p| {
                camera
                    .project(&(base_to_camera * *p))
                    .is_some_and(|(u, v)| (0.0..w).contains(&u) && (0.0..h).contains(&v))
            })
            .count();
        if points.is_empty() {
            0.0
        } else {
            inside as f64 / points.len() as f64
        }
    }
}

/// A direction of the claw's motion is fitted when the readings' normals along it add up to at
/// least this share of the readings: the tines' edges constrain a claw seen on its top face by
/// about 5 %; a direction nothing constrains keeps the motion it had.
const MIN_CONSTRAINT_SHARE: f64 = 0.01;

/// Rotations are fitted in radians times this length (m), the claw's size, to be weighed
/// against translations.
const TURN_SCALE_M: f64 = 0.05;

/// The claw's rotation is drawn toward its model as if each reading also held it there at this
/// lever (m) from the turn's axis: a claw seen on faces that spread 2 cm (rms) around an axis is
/// turned about it by 93 % of what they say, about an axis only its edges tell (its top face's
/// normal) hardly at all, and a turn is never left out the way an unconstrained translation is
/// (its prior alone weighs more than `MIN_CONSTRAINT_SHARE`).
const TURN_PRIOR_LEVER_M: f64 = 0.0055;

/// Where the claw was found in a depth image, against where it was expected: the rigid motion
/// (camera frame) that takes the expected claw onto the readings, a rotation about `pivot`
/// and then `offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClawSighting {
    /// The claw's offset at `pivot` (camera frame, m): where it is seen less where it was expected.
    pub offset: Vector3<f64>,
    /// The claw's rotation from where it was expected (camera frame), about `pivot`: a camera
    /// turned against the arm, or the arm's wrist turned against its model.
    pub rotation: UnitQuaternion<f64>,
    /// The point the rotation turns about: the middle of the readings, on the expected claw
    /// (camera frame, m).
    pub pivot: Point3<f64>,
    /// Depth readings on the registered claw.
    pub points: usize,
    /// Their RMS distance to its surface (m).
    pub rms_m: f64,
}

impl ClawSighting {
    /// Where a point seen at `seen` that moved with the claw would be with the claw where it
    /// was expected: the rung seen beside the claw, as the arm's model has to reach it.
    ///
    /// ```
    /// use nalgebra::{Point3, UnitQuaternion, Vector3};
    /// // The claw seen turned 1 deg about x around its middle and 2 mm to the right.
    /// let rotation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 1f64.to_radians());
    /// let pivot = Point3::new(0.0, 0.0, 0.5);
    /// let seen = rung_hook::ClawSighting { offset: Vector3::new(0.002, 0.0, 0.0), rotation, pivot, points: 5000, rms_m: 0.001 };
    /// // A rung 9 cm beyond the claw's middle in depth, seen 1.6 mm higher in the image (-y):
    /// // for the arm's model it lies 9 cm straight beyond the claw's expected middle.
    /// let rung = Point3::new(0.002, -0.09 * 1f64.to_radians().sin(), 0.5 + 0.09 * 1f64.to_radians().cos());
    /// let for_the_arm = seen.as_expected(&rung);
    /// assert!((for_the_arm - Point3::new(0.0, 0.0, 0.59)).norm() < 1e-9, "{for_the_arm}");
    /// ```
    pub fn as_expected(&self, seen: &Point3<f64>) -> Point3<f64> {
        self.pivot + self.rotation.inverse() * (seen - self.pivot - self.offset)
    }
}

/// The nearest part's surface point and normal to `p`, the distance, whether that part is
/// fitted, and its index (the first such part when several are as near).
///
/// Part `hint` is tested first (the part nearest a neighbouring reading, or nearest this one a
/// round before); a part whose bounding sphere (about its frame's origin, where every shape is
/// centred) lies farther than the nearest surface found so far is then not tested: its surface
/// cannot be nearer.
fn nearest(parts: &[ClawPart], p: &Point3<f64>, hint: usize) -> Nearest {
    let mut best =
        Nearest { on: Point3::origin(), normal: Vector3::z(), distance: f64::INFINITY, fitted: false, part: 0 };
    let order = parts.get(hint).map(|part| (hint, part)).into_iter().chain(parts.iter().enumerate());
    for (i, part) in order {
        let centre = Point3::from(part.pose.translation.vector);
        if (p - centre).norm() - part.shape.bounding_radius() > best.distance {
            continue;
        }
        let (on, normal) = part.closest(p);
        let distance = (p - on).norm();
        if distance < best.distance || (distance == best.distance && i < best.part) {
            best = Nearest { on, normal, distance, fitted: part.fitted, part: i };
        }
    }
    best
}

/// What [`nearest`] finds.
struct Nearest {
    on: Point3<f64>,
    normal: Vector3<f64>,
    distance: f64,
    fitted: bool,
    part: usize,
}

/// Registers the claw whose parts (camera frame) are `expected` in `depth`: the rigid motion (a
/// rotation about the readings' middle, then a translation) that brings the readings near the
/// parts onto their surfaces (point-to-plane, the search shrinking from `search_m` to
/// `inlier_m`). Readings `excluded` (the rung's) are left out. Refused with a reason when too
/// few readings fit or the motion is beyond `max_offset_m` or `max_rotation_deg`.
///
/// ```
/// use nalgebra::{Isometry3, Translation3, Vector3};
/// use rung_hook::{register_claw, ClawPart, HookConfig};
/// use rung_rgbd::{CameraModel, DepthImage};
/// let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
/// // A 10 cm box 0.5 m ahead, seen 6 mm right of where it was expected.
/// let truth = Isometry3::from_parts(Translation3::new(0.006, 0.0, 0.5), Default::default());
/// let shape = rung_robot::Shape::Box { half_extents: Vector3::new(0.05, 0.05, 0.02) };
/// let mut depth = DepthImage::new(640, 480);
/// for v in 0..480 { for u in 0..640 {
///     let (x, y) = camera.normalized(u as f64, v as f64);
///     if (x * 0.48 - 0.006).abs() < 0.05 && (y * 0.48).abs() < 0.05 { depth.set(u, v, 0.48); }
/// } }
/// let expected = [ClawPart { pose: Isometry3::translation(0.0, 0.0, 0.5), shape, fitted: true }];
/// let settings = HookConfig::default().claw_look;
/// let seen = register_claw(&depth, &camera, &expected, |_| false, &settings).unwrap();
/// assert!((seen.offset.x - 0.006).abs() < 0.001, "{:?}", seen.offset);
/// ```
pub fn register_claw(
    depth: &DepthImage,
    camera: &CameraModel,
    expected: &[ClawPart],
    excluded: impl Fn(&Point3<f64>) -> bool,
    settings: &ClawLookSettings,
) -> Result<ClawSighting, String> {
    // The readings within the search distance of the expected claw, from the pixels its
    // bounding spheres cover.
    let (mut u0, mut v0, mut u1, mut v1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for part in expected.iter().filter(|p| p.fitted) {
        let c = part.pose * Point3::origin();
        let r = part.shape.bounding_radius() + settings.search_m + settings.max_offset_m;
        if c.z <= r {
            return Err("the claw is expected too near the camera".into());
        }
        let Some((u, v)) = camera.project(&c) else { continue };
        let px = camera.fx.max(camera.fy) * r / (c.z - r);
        (u0, v0, u1, v1) = (u0.min(u - px), v0.min(v - px), u1.max(u + px), v1.max(v + px));
    }
    let (w, h) = (depth.width as f64, depth.height as f64);
    let (u0, v0, u1, v1) = (u0.max(0.0), v0.max(0.0), u1.min(w - 1.0), v1.min(h - 1.0));
    if !(u0 <= u1 && v0 <= v1) {
        return Err("the claw is expected outside the image".into());
    }
    let reach = settings.search_m + settings.max_offset_m;
    // Each reading with the part nearest it, the hint of its next search.
    let (mut points, mut hints) = (Vec::new(), Vec::new());
    let mut hint = 0;
    for v in (v0 as u32)..=(v1 as u32) {
        for u in (u0 as u32)..=(u1 as u32) {
            let z = depth.get(u, v) as f64;
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            let p = camera.back_project(u as f64, v as f64, z);
            let found = nearest(expected, &p, hint);
            hint = found.part;
            if found.fitted && found.distance <= reach && !excluded(&p) {
                points.push(p);
                hints.push(found.part);
            }
        }
    }
    if points.len() < settings.min_points {
        return Err(format!(
            "{} depth readings near the claw, fewer than claw_look.min_points {}",
            points.len(),
            settings.min_points
        ));
    }
    let pivot = Point3::from(points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / points.len() as f64);
    let (mut rotation, mut offset) = (UnitQuaternion::identity(), Vector3::zeros());
    let rounds = 12;
    let mut fitted = (0, f64::INFINITY);
    for round in 0..rounds {
        let gate = settings.search_m + (settings.inlier_m - settings.search_m) * round as f64 / (rounds - 1) as f64;
        let gate = gate.max(settings.inlier_m);
        // Point to plane, linearised about the motion so far: the expected claw turned by w
        // about the pivot and moved by t meets a reading q (brought back by that motion) along
        // the surface's normal n when w . ((on - pivot) x n) + t . n = n . (q - on).
        let mut a = Matrix6::zeros();
        let mut b = Vector6::zeros();
        let (mut n_in, mut sq) = (0usize, 0.0);
        for (p, hint) in points.iter().zip(&mut hints) {
            let q = pivot + rotation.inverse() * (p - pivot - offset);
            let Nearest { on, normal: n, distance: d, fitted, part } = nearest(expected, &q, *hint);
            *hint = part;
            if d > gate || !fitted {
                continue;
            }
            let turn = (on - pivot).cross(&n) / TURN_SCALE_M;
            let j = Vector6::new(turn.x, turn.y, turn.z, n.x, n.y, n.z);
            a += j * j.transpose();
            b += j * n.dot(&(q - on));
            n_in += 1;
            sq += d * d;
        }
        if n_in < settings.min_points {
            return Err(format!(
                "{n_in} depth readings on the claw within {:.0} mm, fewer than claw_look.min_points {}",
                gate * 1e3,
                settings.min_points
            ));
        }
        // The turn's prior: no turn.
        let prior = n_in as f64 * (TURN_PRIOR_LEVER_M / TURN_SCALE_M).powi(2);
        let turned = rotation.scaled_axis() * TURN_SCALE_M;
        for i in 0..3 {
            a[(i, i)] += prior;
            b[i] -= prior * turned[i];
        }
        // Only the directions that enough of the readings constrain are moved; the others keep
        // the motion they had (the arm's model at first): a claw seen on one face slides along it
        // otherwise, and an edge that fitted a direction is no longer an edge once fitted. The
        // prior keeps every turn among them.
        let eigen = a.symmetric_eigen();
        let mut step = Vector6::zeros();
        for (i, value) in eigen.eigenvalues.iter().enumerate() {
            if *value >= MIN_CONSTRAINT_SHARE * n_in as f64 {
                let e = eigen.eigenvectors.column(i);
                step += e * (e.dot(&b) / value);
            }
        }
        let turn = UnitQuaternion::from_scaled_axis(step.fixed_rows::<3>(0) / TURN_SCALE_M);
        // Seen = motion(step(expected)): the step turns about the pivot, then moves.
        offset += rotation * step.fixed_rows::<3>(3);
        rotation *= turn;
        fitted = (n_in, (sq / n_in as f64).sqrt());
    }
    if offset.norm() > settings.max_offset_m {
        return Err(format!(
            "the claw seen {:.1} mm from where the arm puts it, beyond claw_look.max_offset_m {:.0} mm",
            offset.norm() * 1e3,
            settings.max_offset_m * 1e3
        ));
    }
    if rotation.angle() > settings.max_rotation_deg.to_radians() {
        return Err(format!(
            "the claw seen turned {:.1} deg from where the arm puts it, beyond claw_look.max_rotation_deg {:.1} deg",
            rotation.angle().to_degrees(),
            settings.max_rotation_deg
        ));
    }
    Ok(ClawSighting { offset, rotation, pivot, points: fitted.0, rms_m: fitted.1 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    fn shape(kind: u8, a: f64, b: f64) -> Shape {
        match kind % 4 {
            0 => Shape::Box { half_extents: Vector3::new(a, b, 0.5 * (a + b)) },
            1 => Shape::Cylinder { radius: a, half_length: b },
            2 => Shape::Capsule { radius: a, half_length: b },
            _ => Shape::Sphere { radius: a },
        }
    }

    proptest! {
        /// Starting from any part and skipping those whose bounding sphere is too far changes
        /// nothing: the same part, surface point and distance as testing every part in turn.
        #[test]
        fn the_pruned_search_finds_what_testing_every_part_finds(
            parts in prop::collection::vec(
                (0u8..4, 0.005..0.08f64, 0.005..0.1f64, prop::array::uniform3(-0.2..0.2f64),
                 prop::array::uniform3(-3.2..3.2f64), any::<bool>()),
                1..12),
            p in prop::array::uniform3(-0.3..0.3f64),
            hint in 0usize..12,
        ) {
            let parts: Vec<ClawPart> = parts
                .into_iter()
                .map(|(kind, a, b, t, r, fitted)| ClawPart {
                    pose: Isometry3::from_parts(
                        Translation3::new(t[0], t[1], t[2]),
                        UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
                    ),
                    shape: shape(kind, a, b),
                    fitted,
                })
                .collect();
            let p = Point3::from(p);
            let every = parts
                .iter()
                .enumerate()
                .map(|(i, part)| ((p - part.closest(&p).0).norm(), i))
                .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
            let found = nearest(&parts, &p, hint % parts.len());
            prop_assert_eq!(found.distance, every.0);
            prop_assert_eq!(found.part, every.1);
            prop_assert_eq!(found.fitted, parts[every.1].fitted);
            prop_assert!(((p - found.on).norm() - found.distance).abs() < 1e-12);
        }
    }
}
