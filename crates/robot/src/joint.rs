//! Joints: the kind, the fixed origin, the axis, the limits and the motion they produce.

use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};

use crate::errors::{Result, RobotError};

/// What a joint lets its child link do relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// No motion.
    Fixed,
    /// Rotation about the axis within limits (rad).
    Revolute,
    /// Rotation about the axis without limits (rad).
    Continuous,
    /// Translation along the axis within limits (m).
    Prismatic,
}

/// Position and velocity limits of a movable joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lowest position (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Highest position (rad or m); `+inf` for a continuous joint.
    pub upper: f64,
    /// Largest speed (rad/s or m/s); `+inf` when the URDF gives none.
    pub velocity: f64,
}

impl Limits {
    /// Whether `value` lies within `[lower, upper]`.
    ///
    /// ```
    /// let l = rung_robot::Limits { lower: -1.0, upper: 1.0, velocity: 2.0 };
    /// assert!(l.contains(0.5) && !l.contains(1.5));
    /// ```
    pub fn contains(&self, value: f64) -> bool {
        value >= self.lower && value <= self.upper
    }

    /// How far `value` lies inside its nearer limit (negative outside; `+inf` for a continuous
    /// joint).
    ///
    /// ```
    /// let l = rung_robot::Limits { lower: -1.0, upper: 1.0, velocity: 2.0 };
    /// assert_eq!(l.room(0.75), 0.25);
    /// assert_eq!(l.room(-1.5), -0.5);
    /// let continuous = rung_robot::Limits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: 2.0 };
    /// assert_eq!(continuous.room(3.0), f64::INFINITY);
    /// ```
    pub fn room(&self, value: f64) -> f64 {
        (value - self.lower).min(self.upper - value)
    }
}

/// One URDF joint.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The URDF name.
    pub name: String,
    /// The kind of motion.
    pub kind: JointKind,
    /// The child frame in the parent link's frame at zero position.
    pub origin: Isometry3<f64>,
    /// The unit axis in the joint frame (meaningless for a fixed joint).
    pub axis: Unit<Vector3<f64>>,
    /// Limits (`-inf..inf` for fixed and continuous joints).
    pub limits: Limits,
    /// Index of the parent link in the model.
    pub parent: usize,
    /// Index of the child link in the model.
    pub child: usize,
}

impl Joint {
    /// Whether the joint has a position variable.
    pub fn is_movable(&self) -> bool {
        self.kind != JointKind::Fixed
    }

    /// The motion of the child relative to the joint frame for position `q`.
    ///
    /// ```
    /// use nalgebra::{Isometry3, Vector3};
    /// use rung_robot::{Joint, JointKind, Limits};
    /// let j = Joint {
    ///     name: "j".into(),
    ///     kind: JointKind::Prismatic,
    ///     origin: Isometry3::identity(),
    ///     axis: Vector3::z_axis(),
    ///     limits: Limits { lower: 0.0, upper: 1.0, velocity: 1.0 },
    ///     parent: 0,
    ///     child: 1,
    /// };
    /// assert_eq!(j.motion(0.25).translation.vector, Vector3::new(0.0, 0.0, 0.25));
    /// ```
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => Isometry3::identity(),
            JointKind::Revolute | JointKind::Continuous => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&self.axis, q))
            }
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(self.axis.into_inner() * q), UnitQuaternion::identity())
            }
        }
    }

    /// The child link's frame in the parent link's frame for position `q`.
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => self.origin,
            _ => self.origin * self.motion(q),
        }
    }

    /// `parent * self.transform(q)`, with fewer operations than the two products.
    #[inline]
    pub(crate) fn apply(&self, parent: &Isometry3<f64>, q: f64) -> Isometry3<f64> {
        let mut t = parent * self.origin;
        match self.kind {
            JointKind::Fixed => {}
            JointKind::Revolute | JointKind::Continuous => {
                let (s, c) = (0.5 * q).sin_cos();
                let a = self.axis.as_ref();
                let m = UnitQuaternion::new_unchecked(Quaternion::new(c, s * a.x, s * a.y, s * a.z));
                t.rotation *= m;
            }
            JointKind::Prismatic => {
                t.translation.vector += t.rotation * (self.axis.into_inner() * q);
            }
        }
        t
    }

    /// Checks that `q` is finite and within the limits, naming the joint otherwise.
    pub fn check(&self, q: f64) -> Result<()> {
        if !q.is_finite() {
            return Err(RobotError::NotFinite { joint: self.name.clone(), value: q });
        }
        if !self.limits.contains(q) {
            return Err(RobotError::OutsideLimits {
                joint: self.name.clone(),
                value: q,
                lower: self.limits.lower,
                upper: self.limits.upper,
            });
        }
        Ok(())
    }
}
