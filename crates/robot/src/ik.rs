//! Inverse kinematics: one trait, a closed form for spherical-wrist 6R arms and an iterative
//! QP solver for any chain.

pub mod closed_form;
pub mod iterative;

use nalgebra::Isometry3;

use crate::chain::Chain;
use crate::errors::{Result, RobotError};
use crate::pose::PoseError;

/// One IK answer: joint values within the limits and how well they reach the target.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint values, root first (rad or m).
    pub positions: Vec<f64>,
    /// The FK pose of `positions` against the target.
    pub error: PoseError,
}

/// An inverse-kinematics solver for one chain.
pub trait IkSolver {
    /// Joint values that put the chain's tip at `target` (a pose in the chain's root frame),
    /// best first (nearest `seed` in joint space); never empty when `Ok`.
    fn solve(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<IkSolution>>;
}

/// Refuses targets with NaN or infinite components.
pub(crate) fn check_target(target: &Isometry3<f64>) -> Result<()> {
    let finite =
        target.translation.vector.iter().all(|v| v.is_finite()) && target.rotation.coords.iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(RobotError::TargetNotFinite)
    }
}

/// Checks a seed's length and finiteness (values outside the limits are allowed: they are
/// only a preference).
pub(crate) fn check_seed(chain: &Chain, seed: &[f64]) -> Result<()> {
    if seed.len() != chain.dof() {
        return Err(RobotError::WrongJointCount { what: "the IK seed", expected: chain.dof(), got: seed.len() });
    }
    match chain.joints().iter().zip(seed).find(|(_, v)| !v.is_finite()) {
        Some((j, &v)) => Err(RobotError::NotFinite { joint: j.name.clone(), value: v }),
        None => Ok(()),
    }
}

/// Euclidean distance in joint space.
pub(crate) fn joint_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}
