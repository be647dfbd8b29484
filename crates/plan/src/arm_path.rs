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

/// How a Cartesian line is stepped and what its waypoints must keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LineRules {
    /// TCP travel between IK waypoints at most (m).
    pub step_m: f64,
    /// Largest joint change between two waypoints (rad).
    pub max_joint_step_rad: f64,
    /// Distance every waypoint after the seed keeps from each joint's limits (rad).
    pub limit_margin_rad: f64,
}

/// A straight line of the TCP from `from` to `to` (the orientation slerped, constant when both
/// share it), IK every `rules.step_m` at most, each solution the one nearest the previous;
/// `seed` must solve `from`. A step where a joint moves more than `rules.max_joint_step_rad` is
/// halved, up to [`MAX_STEP_HALVINGS`] times, and refused when its finest part still does; a
/// waypoint nearer a joint's limit than `rules.limit_margin_rad` is refused.
pub(crate) fn cartesian_line(
    ik: &ClosedFormIk,
    chain: &Chain,
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
    seed: &[f64],
    rules: LineRules,
    segment: crate::Phase,
) -> Result<Vec<Vec<f64>>> {
    let length = (to.translation.vector - from.translation.vector).norm();
    let n = ((length / rules.step_m).ceil() as usize).max(1);
    let line = Line { ik, chain, from, to, rules, segment, n };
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
    rules: LineRules,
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
        let unreachable = |reason: String| PlanError::Unreachable {
            pose: format!("{} waypoint {k}/{}", self.segment, self.n),
            x: p.x,
            y: p.y,
            z: p.z,
            reason,
        };
        let sol = self.ik.solve(&pose, prev).map_err(|e| unreachable(e.to_string()))?;
        let q = sol[0].positions.clone();
        let (j, jump) = q
            .iter()
            .zip(prev)
            .map(|(a, b)| (a - b).abs())
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if jump <= self.rules.max_joint_step_rad {
            if let Some((joint, room)) = self.nearest_limit(&q).filter(|&(_, room)| room < self.rules.limit_margin_rad)
            {
                return Err(unreachable(format!(
                    "joint `{joint}` {:.2} deg from its limit, less than arm.limit_margin_rad {:.2} deg",
                    room.to_degrees(),
                    self.rules.limit_margin_rad.to_degrees()
                )));
            }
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
            max_rad: self.rules.max_joint_step_rad,
        })
    }

    /// The joint of `q` nearest one of its limits and its distance from it (rad); `None` for a
    /// chain of continuous joints.
    fn nearest_limit(&self, q: &[f64]) -> Option<(&str, f64)> {
        self.chain
            .joints()
            .iter()
            .zip(q)
            .map(|(j, &v)| (j.name.as_str(), j.limits.room(v)))
            .filter(|(_, room)| room.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rung_robot::RobotModel;

    fn arm() -> (Chain, ClosedFormIk) {
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
        let chain = RobotModel::from_urdf_file(urdf).unwrap().chain("base_link", "claw_tcp").unwrap();
        let ik = ClosedFormIk::new(&chain).unwrap();
        (chain, ik)
    }

    /// A line that turns joint 4 from 5 deg to 0.3 deg short of its upper limit.
    fn toward_joint4_limit(limit_margin_rad: f64) -> Result<Vec<Vec<f64>>> {
        let (chain, ik) = arm();
        let upper = chain.joints()[3].limits.upper;
        let start = [0.0, 0.3, -0.5, upper - 5f64.to_radians(), 0.6, 0.0];
        let mut end = start;
        end[3] = upper - 0.3f64.to_radians();
        let (from, to) = (chain.fk(&start).unwrap(), chain.fk(&end).unwrap());
        let rules = LineRules { step_m: 0.002, max_joint_step_rad: 0.1, limit_margin_rad };
        cartesian_line(&ik, &chain, &from, &to, &start, rules, crate::Phase::Insertion)
    }

    #[test]
    fn a_waypoint_within_the_limit_margin_is_refused_naming_the_joint() {
        let err = toward_joint4_limit(1f64.to_radians()).unwrap_err().to_string();
        assert!(err.contains("joint `joint4`") && err.contains("less than arm.limit_margin_rad 1.00 deg"), "{err}");
        let path = toward_joint4_limit(0.1f64.to_radians()).unwrap();
        let (chain, _) = arm();
        let room = chain.joints()[3].limits.upper - path.last().unwrap()[3];
        assert!((room.to_degrees() - 0.3).abs() < 0.01, "joint 4 ends {} deg from its limit", room.to_degrees());
    }
}
