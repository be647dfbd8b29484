//! Arm paths: a joint-space line to the pre-insert configuration and straight Cartesian lines
//! of the TCP (insertion, lift) by IK at a fixed step, each step seeded by the previous
//! solution and refused when a joint jumps.

use nalgebra::Isometry3;
use rung_robot::{Chain, ClosedFormIk, IkSolver};

use crate::error::{PlanError, Result};

/// Waypoints of a straight joint-space line from `a` to `b`, no joint moving more than
/// `step_rad` between two of them (both ends included).
///
/// ```
/// let w = rung_plan::joint_line(&[0.0, 0.0], &[0.1, -0.05], 0.02);
/// assert_eq!(w.len(), 6);
/// assert!((w[1][0] - 0.02).abs() < 1e-15 && w[5] == vec![0.1, -0.05]);
/// ```
pub fn joint_line(a: &[f64], b: &[f64], step_rad: f64) -> Vec<Vec<f64>> {
    let dq = a.iter().zip(b).map(|(x, y)| (y - x).abs()).fold(0.0, f64::max);
    let n = ((dq / step_rad).ceil() as usize).max(1);
    (0..=n)
        .map(|i| {
            let u = i as f64 / n as f64;
            if i == n {
                b.to_vec()
            } else {
                a.iter().zip(b).map(|(x, y)| x + (y - x) * u).collect()
            }
        })
        .collect()
}

/// How many times a step of a Cartesian line is halved where a joint moves too far in it: near
/// the wrist's singularity joints 4 and 6 turn fast for a short way of the TCP, and the halves
/// tell that from a jump to another IK branch, whose size no halving shrinks.
const MAX_STEP_HALVINGS: u32 = 3;

/// A straight line of the TCP from `from` to `to` (the orientation slerped, constant when both
/// share it), IK every `step_m` at most, each solution the one nearest the previous; `seed`
/// must solve `from`. A step where a joint moves more than `max_joint_step_rad` is halved, up
/// to [`MAX_STEP_HALVINGS`] times, and refused when its finest part still does.
#[allow(clippy::too_many_arguments)]
pub(crate) fn cartesian_line(
    ik: &ClosedFormIk,
    chain: &Chain,
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
    seed: &[f64],
    step_m: f64,
    max_joint_step_rad: f64,
    segment: crate::Phase,
) -> Result<Vec<Vec<f64>>> {
    let length = (to.translation.vector - from.translation.vector).norm();
    let n = ((length / step_m).ceil() as usize).max(1);
    let line = Line { ik, chain, from, to, max_joint_step_rad, segment, n };
    let mut out = vec![seed.to_vec()];
    for k in 1..=n {
        line.step((k - 1) as f64 / n as f64, k as f64 / n as f64, k, MAX_STEP_HALVINGS, &mut out)?;
    }
    Ok(out)
}

/// One Cartesian line being solved.
struct Line<'a> {
    ik: &'a ClosedFormIk,
    chain: &'a Chain,
    from: &'a Isometry3<f64>,
    to: &'a Isometry3<f64>,
    max_joint_step_rad: f64,
    segment: crate::Phase,
    /// Its number of whole steps.
    n: usize,
}

impl Line<'_> {
    /// The IK from the last waypoint of `out` (at fraction `u0`) to `u1`, in halves while a
    /// joint moves too far and `halvings` are left; step `k` of the line's whole steps.
    fn step(&self, u0: f64, u1: f64, k: usize, halvings: u32, out: &mut Vec<Vec<f64>>) -> Result<()> {
        let pose = self.from.lerp_slerp(self.to, u1);
        let prev = out.last().expect("a line starts at its seed");
        let p = pose.translation.vector;
        let sol = self.ik.solve(&pose, prev).map_err(|e| PlanError::Unreachable {
            pose: format!("{} waypoint {k}/{}", self.segment, self.n),
            x: p.x,
            y: p.y,
            z: p.z,
            reason: e.to_string(),
        })?;
        let q = sol[0].positions.clone();
        let (j, jump) = q
            .iter()
            .zip(prev)
            .map(|(a, b)| (a - b).abs())
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if jump <= self.max_joint_step_rad {
            out.push(q);
            return Ok(());
        }
        if halvings > 0 {
            let mid = 0.5 * (u0 + u1);
            self.step(u0, mid, k, halvings - 1, out)?;
            return self.step(mid, u1, k, halvings - 1, out);
        }
        Err(PlanError::JointJump {
            segment: self.segment,
            percent: 100.0 * u1,
            joint: self.chain.joints()[j].name.clone(),
            jump_rad: jump,
            max_rad: self.max_joint_step_rad,
        })
    }
}
