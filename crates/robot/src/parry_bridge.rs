//! The one boundary with parry in the workspace: its glam-based types never leave this module;
//! callers (this crate's collision model, the hooking planner) see nalgebra poses only.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;

use crate::link::Shape;

/// A shape converted for parry, with the rotation that maps parry's axis (y) onto URDF's (z).
#[derive(Clone)]
pub struct ParryShape {
    shape: SharedShape,
    axis_fix: Option<UnitQuaternion<f64>>,
}

impl std::fmt::Debug for ParryShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParryShape").field("axis_fix", &self.axis_fix).finish_non_exhaustive()
    }
}

impl ParryShape {
    /// Converts a primitive (sizes already checked positive by the URDF reader).
    pub fn new(shape: &Shape) -> Self {
        let to_z = Some(UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2));
        match *shape {
            Shape::Box { half_extents: h } => Self { shape: SharedShape::cuboid(h.x, h.y, h.z), axis_fix: None },
            Shape::Sphere { radius } => Self { shape: SharedShape::ball(radius), axis_fix: None },
            Shape::Cylinder { radius, half_length } => {
                Self { shape: SharedShape::cylinder(half_length, radius), axis_fix: to_z }
            }
            Shape::Capsule { radius, half_length } => {
                Self { shape: SharedShape::capsule_y(half_length, radius), axis_fix: to_z }
            }
        }
    }

    fn pose(&self, pose: &Isometry3<f64>) -> Pose {
        let p = match self.axis_fix {
            Some(r) => pose * r,
            None => *pose,
        };
        let t = p.translation.vector;
        let q = p.rotation.into_inner().coords; // (i, j, k, w)
        Pose::from_parts(Vector::new(t.x, t.y, t.z), Rotation::from_xyzw(q.x, q.y, q.z, q.w).normalize())
    }
}

/// Whether two placed shapes touch or overlap.
pub fn intersects(a: &ParryShape, pa: &Isometry3<f64>, b: &ParryShape, pb: &Isometry3<f64>) -> bool {
    // Every pair of the supported primitives is convex; parry answers them all. An unsupported
    // pair would be a parry regression: count it as a contact (the safe answer).
    query::intersection_test(&a.pose(pa), a.shape.as_ref(), &b.pose(pb), b.shape.as_ref())
        .map(|r| r.intersecting)
        .unwrap_or(true)
}

/// The distance between two placed shapes (0 when they touch or overlap).
pub fn distance(a: &ParryShape, pa: &Isometry3<f64>, b: &ParryShape, pb: &Isometry3<f64>) -> f64 {
    query::distance(&a.pose(pa), a.shape.as_ref(), &b.pose(pb), b.shape.as_ref()).map(|r| r.distance).unwrap_or(0.0)
}

/// How deep two placed shapes overlap (m, 0 when apart; infinite for an unsupported pair).
pub fn penetration(a: &ParryShape, pa: &Isometry3<f64>, b: &ParryShape, pb: &Isometry3<f64>) -> f64 {
    match query::contact(&a.pose(pa), a.shape.as_ref(), &b.pose(pb), b.shape.as_ref(), 0.0) {
        Ok(Some(c)) => (-c.dist).max(0.0),
        Ok(None) => 0.0,
        Err(_) => f64::INFINITY,
    }
}
