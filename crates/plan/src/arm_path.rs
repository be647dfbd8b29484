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

/// A straight line of the TCP from `from` to `to` (the orientation slerped, constant when both
/// share it), IK every `step_m` at most, each solution the one nearest the previous; `seed`
/// must solve `from`. Refuses a step where a joint moves more than `max_joint_step_rad`.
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
    let mut out = vec![seed.to_vec()];
    for k in 1..=n {
        let u = k as f64 / n as f64;
        let pose = from.lerp_slerp(to, u);
        let prev = &out[k - 1];
        let p = pose.translation.vector;
        let sol = ik.solve(&pose, prev).map_err(|e| PlanError::Unreachable {
            pose: format!("{segment} waypoint {k}/{n}"),
            x: p.x,
            y: p.y,
            z: p.z,
            reason: e.to_string(),
        })?;
        let q = sol[0].positions.clone();
        if let Some((j, jump)) =
            q.iter().zip(prev).map(|(a, b)| (a - b).abs()).enumerate().max_by(|a, b| a.1.total_cmp(&b.1))
        {
            if jump > max_joint_step_rad {
                return Err(PlanError::JointJump {
                    segment,
                    percent: 100.0 * u,
                    joint: chain.joints()[j].name.clone(),
                    jump_rad: jump,
                    max_rad: max_joint_step_rad,
                });
            }
        }
        out.push(q);
    }
    Ok(out)
}
