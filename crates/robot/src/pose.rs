//! Pose helpers: XYZ + roll-pitch-yaw (URDF/REP-103 convention) and pose errors.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// A pose from a position (m) and fixed-axis roll, pitch, yaw (rad): `R = Rz(yaw) Ry(pitch) Rx(roll)`.
///
/// ```
/// let p = rung_robot::pose_from_xyz_rpy(1.0, 2.0, 3.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
/// let x = p.rotation * nalgebra::Vector3::x();
/// assert!((x.y - 1.0).abs() < 1e-15);
/// ```
pub fn pose_from_xyz_rpy(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(roll, pitch, yaw))
}

/// Roll, pitch, yaw (rad) of a rotation, the inverse of [`pose_from_xyz_rpy`]'s rotation.
///
/// ```
/// let q = nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
/// let (r, p, y) = rung_robot::rpy(&q);
/// assert!((r - 0.1).abs() < 1e-12 && (p + 0.2).abs() < 1e-12 && (y - 0.3).abs() < 1e-12);
/// ```
pub fn rpy(rotation: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    rotation.euler_angles()
}

/// How far apart two poses are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseError {
    /// Distance between the origins (m).
    pub position: f64,
    /// Angle of the rotation from one orientation to the other (rad).
    pub orientation: f64,
}

impl PoseError {
    /// The error between `a` and `b`.
    ///
    /// ```
    /// let a = rung_robot::pose_from_xyz_rpy(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    /// let b = rung_robot::pose_from_xyz_rpy(0.3, 0.4, 0.0, 0.0, 0.0, 0.5);
    /// let e = rung_robot::PoseError::between(&a, &b);
    /// assert!((e.position - 0.5).abs() < 1e-15 && (e.orientation - 0.5).abs() < 1e-15);
    /// ```
    pub fn between(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Self {
        Self {
            position: (a.translation.vector - b.translation.vector).norm(),
            orientation: rotation_angle(&(a.rotation.inverse() * b.rotation)),
        }
    }

    /// Whether both parts are within the tolerances (m, rad).
    pub fn within(&self, position_m: f64, orientation_rad: f64) -> bool {
        self.position <= position_m && self.orientation <= orientation_rad
    }
}

/// The angle of a rotation (rad), accurate for tiny angles too (`atan2`, not `acos`).
///
/// ```
/// let q = nalgebra::UnitQuaternion::from_euler_angles(1e-12, 0.0, 0.0);
/// assert!((rung_robot::rotation_angle(&q) - 1e-12).abs() < 1e-24);
/// ```
pub fn rotation_angle(q: &UnitQuaternion<f64>) -> f64 {
    2.0 * q.imag().norm().atan2(q.scalar().abs())
}
