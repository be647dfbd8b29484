//! Serial chains: FK of the tip and the geometric Jacobian.

use nalgebra::{Isometry3, Matrix6xX, Vector3};
use rand::Rng;

use crate::errors::{Result, RobotError};
use crate::joint::{Joint, JointKind, Limits};
use crate::model::RobotModel;

/// A serial chain of movable joints between two links of a [`RobotModel`].
///
/// Fixed joints on the way are folded into the origins of the movable joints and into the
/// fixed tail transform, so FK costs one product per movable joint.
#[derive(Clone, Debug)]
pub struct Chain {
    root: String,
    tip: String,
    joints: Vec<Joint>,
    model_joints: Vec<usize>,
    tail: Isometry3<f64>,
}

impl Chain {
    pub(crate) fn from_path(model: &RobotModel, root: &str, tip: &str, path: &[usize]) -> Self {
        let mut pending = Isometry3::identity();
        let mut joints = Vec::new();
        let mut model_joints = Vec::new();
        for &j in path {
            let joint = &model.joints()[j];
            if joint.is_movable() {
                let mut folded = joint.clone();
                folded.origin = pending * joint.origin;
                joints.push(folded);
                model_joints.push(j);
                pending = Isometry3::identity();
            } else {
                pending *= joint.origin;
            }
        }
        Self { root: root.into(), tip: tip.into(), joints, model_joints, tail: pending }
    }

    /// The root link's name (the frame of every pose this chain returns).
    pub fn root(&self) -> &str {
        &self.root
    }

    /// The tip link's name.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// The number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The movable joints, root first; their origins include the fixed joints before them.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The URDF-order indices of the movable joints in the model.
    pub fn model_joints(&self) -> &[usize] {
        &self.model_joints
    }

    /// Whether the pose of `model`'s link `link` depends on the chain's joints: one of them lies
    /// between the model's root and the link.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// assert!(arm.moves(&robot, robot.link_index("claw_link").unwrap()));
    /// assert!(!arm.moves(&robot, robot.link_index("camera_link").unwrap()));
    /// ```
    pub fn moves(&self, model: &RobotModel, link: usize) -> bool {
        let mut at = link;
        while let Some(j) = model.links()[at].parent_joint {
            if self.model_joints.contains(&j) {
                return true;
            }
            at = model.joints()[j].parent;
        }
        false
    }

    /// The fixed transform from the last movable joint's frame to the tip.
    pub fn tail(&self) -> &Isometry3<f64> {
        &self.tail
    }

    /// The limits of each joint, root first.
    pub fn limits(&self) -> Vec<Limits> {
        self.joints.iter().map(|j| j.limits).collect()
    }

    /// Checks the length, finiteness and limits of a joint vector.
    pub fn check(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.joints.len() {
            return Err(RobotError::WrongJointCount { what: "the chain", expected: self.joints.len(), got: q.len() });
        }
        self.joints.iter().zip(q).try_for_each(|(j, &v)| j.check(v))
    }

    /// Whether every value is within its joint's limits (no error, for inner loops).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.joints.len() && self.joints.iter().zip(q).all(|(j, &v)| j.limits.contains(v))
    }

    /// The tip's pose in the root frame; refuses wrong lengths and values outside the limits.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("link1", "link7").unwrap();
    /// let flange = arm.fk(&[0.0; 6]).unwrap().translation.vector;
    /// assert!((flange.x - 0.411).abs() < 1e-12 && (flange.z - 0.453).abs() < 1e-12);
    /// assert!(arm.fk(&[4.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_err());
    /// ```
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        self.check(q)?;
        Ok(self.fk_unchecked(q))
    }

    /// FK without checks: `q` must have [`Chain::dof`] values (extra values are ignored).
    pub(crate) fn fk_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (j, &v) in self.joints.iter().zip(q) {
            t = j.apply(&t, v);
        }
        t * self.tail
    }

    /// Each joint's frame (after its motion) in the root frame, then the tip: `dof + 1` poses.
    pub fn frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        self.check(q)?;
        Ok(self.frames_unchecked(q))
    }

    pub(crate) fn frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut out = Vec::with_capacity(self.joints.len() + 1);
        let mut t = Isometry3::identity();
        for (j, &v) in self.joints.iter().zip(q) {
            t *= j.transform(v);
            out.push(t);
        }
        out.push(t * self.tail);
        out
    }

    /// The geometric Jacobian at the tip, in the root frame: rows 0-2 the tip's linear velocity,
    /// rows 3-5 its angular velocity, one column per joint.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("link1", "link7").unwrap();
    /// let j = arm.jacobian(&[0.0; 6]).unwrap();
    /// // joint1 turns about z: the flange, 0.411 m ahead, moves along +y at 0.411 m/s per rad/s
    /// assert!((j[(1, 0)] - 0.411).abs() < 1e-12 && (j[(5, 0)] - 1.0).abs() < 1e-12);
    /// ```
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        self.check(q)?;
        let mut jac = Matrix6xX::zeros(self.joints.len());
        self.jacobian_into(q, &mut jac);
        Ok(jac)
    }

    /// Jacobian without checks into a 6 x dof matrix; returns the tip pose as a by-product.
    pub(crate) fn jacobian_into(&self, q: &[f64], jac: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        let n = self.joints.len();
        let mut axes = [Vector3::zeros(); 16];
        let mut points = [Vector3::zeros(); 16];
        let mut big_axes = Vec::new();
        let mut big_points = Vec::new();
        let (axes, points): (&mut [Vector3<f64>], &mut [Vector3<f64>]) = if n <= 16 {
            (&mut axes[..n], &mut points[..n])
        } else {
            big_axes.resize(n, Vector3::zeros());
            big_points.resize(n, Vector3::zeros());
            (&mut big_axes[..], &mut big_points[..])
        };
        let mut t = Isometry3::identity();
        for (i, (j, &v)) in self.joints.iter().zip(q).enumerate() {
            t = j.apply(&t, v);
            axes[i] = t.rotation * j.axis.into_inner();
            points[i] = t.translation.vector;
        }
        let tip = t * self.tail;
        let p = tip.translation.vector;
        for (i, j) in self.joints.iter().enumerate() {
            let a = axes[i];
            let (lin, ang) = match j.kind {
                JointKind::Prismatic => (a, Vector3::zeros()),
                _ => (a.cross(&(p - points[i])), a),
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        tip
    }

    /// The largest distance (m) of the tip from the first joint's origin over `samples`
    /// random configurations within the limits (a sampled estimate of the reach).
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// let reach = arm.sampled_reach(2000, 1);
    /// // at most the sum of the segments: joint1 to joint2, upper arm, forearm, wrist to TCP
    /// assert!(reach > 0.6 && reach < 0.0765 + 0.2657 + 0.2597 + 0.183);
    /// ```
    pub fn sampled_reach(&self, samples: usize, seed: u64) -> f64 {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let Some(first) = self.joints.first() else {
            return self.tail.translation.vector.norm();
        };
        let origin = first.origin.translation.vector;
        (0..samples)
            .map(|_| (self.fk_unchecked(&self.random_positions(&mut rng)).translation.vector - origin).norm())
            .fold(0.0, f64::max)
    }

    /// A uniformly random joint vector within the limits (continuous joints in `[-pi, pi]`).
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    /// assert!(arm.within_limits(&arm.random_positions(&mut rng)));
    /// ```
    pub fn random_positions<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| {
                let pi = std::f64::consts::PI;
                let lo = if j.limits.lower.is_finite() { j.limits.lower } else { -pi };
                let hi = if j.limits.upper.is_finite() { j.limits.upper } else { pi };
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            })
            .collect()
    }
}
