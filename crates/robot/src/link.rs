//! Links: a name, their place in the tree and their collision primitives.

use nalgebra::{Isometry3, Vector3};

/// A collision primitive in its link's frame (URDF conventions: cylinders along local z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box with these half extents (m).
    Box {
        /// Half the size along x, y, z (m).
        half_extents: Vector3<f64>,
    },
    /// A cylinder along local z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half the length (m).
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A capsule along local z (URDF 1.2).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half the length of the segment between the two cap centres (m).
        half_length: f64,
    },
}

impl Shape {
    /// Whether every size is positive and finite.
    ///
    /// ```
    /// assert!(!rung_robot::Shape::Sphere { radius: 0.0 }.is_valid());
    /// ```
    pub fn is_valid(&self) -> bool {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        match *self {
            Shape::Box { half_extents } => half_extents.iter().all(|&v| ok(v)),
            Shape::Cylinder { radius, half_length } | Shape::Capsule { radius, half_length } => {
                ok(radius) && ok(half_length)
            }
            Shape::Sphere { radius } => ok(radius),
        }
    }

    /// Radius of the smallest sphere about the shape's centre that holds it (m).
    ///
    /// ```
    /// use rung_robot::Shape;
    /// let s = Shape::Cylinder { radius: 3.0, half_length: 4.0 };
    /// assert_eq!(s.bounding_radius(), 5.0);
    /// ```
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Box { half_extents } => half_extents.norm(),
            Shape::Cylinder { radius, half_length } => radius.hypot(half_length),
            Shape::Sphere { radius } => radius,
            Shape::Capsule { radius, half_length } => radius + half_length,
        }
    }
}

/// One collision element of a link.
#[derive(Clone, Debug)]
pub struct Collision {
    /// The URDF `name` attribute, if any.
    pub name: Option<String>,
    /// The primitive's frame in the link frame.
    pub origin: Isometry3<f64>,
    /// The primitive.
    pub shape: Shape,
}

/// One URDF link.
#[derive(Clone, Debug)]
pub struct Link {
    /// The URDF name.
    pub name: String,
    /// Collision primitives (empty for pure frames such as `claw_tcp`).
    pub collisions: Vec<Collision>,
    /// The joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// The joints whose parent this link is.
    pub child_joints: Vec<usize>,
}
