//! The base goal: where the base stands so that the arm hooks the rung comfortably. The claw
//! approaches perpendicular to the rung, throat facing it, tines above and below; preferably
//! horizontally (the claw's TCP orientation at the arm's zero configuration: x forward, z up, so
//! the wrist works near the middle of its ranges and a 10 mm lift is a small move of joints 2
//! and 3), pitched up or down about the rung axis when the rung is too high or too low for that
//! (the level approach reaches rungs at about 0.45 to 0.75 m).
//! Candidates (standoff x lateral offset of the rung in the goal's base_link frame) are scored
//! by the smallest distance of any joint from its limits over the pre-insert, insert and lift
//! configurations (as a fraction of the joint's range), ties broken by manipulability.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rung_robot::{Chain, ClosedFormIk, IkSolver, Pose2};

use crate::claw::ClawGeometry;
use crate::config::HookConfig;
use crate::error::{PlanError, Result};
use crate::estimate::RungEstimate;

/// The hook's axes in odom: x the insertion direction (horizontal for a level rung, toward the
/// ladder), y along the rung, z = x cross y (up for a level rung); and the base's heading.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HookAxes {
    pub(crate) heading_rad: f64,
    pub(crate) x: Vector3<f64>,
    pub(crate) y: Vector3<f64>,
    pub(crate) z: Vector3<f64>,
}

/// The hook axes for a rung seen from `start` (the robot faces the rung along its normal).
pub(crate) fn hook_axes(estimate: &RungEstimate, start: &Pose2) -> HookAxes {
    let a = estimate.axis.into_inner();
    let ah = Vector3::new(a.x, a.y, 0.0).normalize();
    let mut n = Vector3::new(-ah.y, ah.x, 0.0);
    let towards = Vector3::new(estimate.centre.x - start.x, estimate.centre.y - start.y, 0.0);
    let reference =
        if towards.norm() > 1e-9 { towards } else { Vector3::new(start.theta.cos(), start.theta.sin(), 0.0) };
    if n.dot(&reference) < 0.0 {
        n = -n;
    }
    let x = (n - a * n.dot(&a)).normalize();
    let mut y = a;
    if x.cross(&y).z < 0.0 {
        y = -y;
    }
    // `+ 0.0` turns a heading of -0 into 0.
    HookAxes { heading_rad: n.y.atan2(n.x) + 0.0, x, y, z: x.cross(&y) }
}

impl HookAxes {
    /// The axes with the insertion direction pitched by `pitch_rad` about the rung axis
    /// (> 0: pointing up).
    pub(crate) fn pitched(&self, pitch_rad: f64) -> Self {
        let (s, c) = pitch_rad.sin_cos();
        Self { heading_rad: self.heading_rad, x: c * self.x + s * self.z, y: self.y, z: -s * self.x + c * self.z }
    }
}

/// The three TCP poses of a hook in base_link at the goal.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KeyPoses {
    pub(crate) pre_insert: Isometry3<f64>,
    pub(crate) insert: Isometry3<f64>,
    pub(crate) lift: Isometry3<f64>,
}

impl KeyPoses {
    /// The claw held `rise_m` straight above (base_link z) the insert pose and moved `along`
    /// (base_link, m), and kept there; `from_behind`: reached level from as far back as
    /// pre-insert (so that its tines pass over the rung no lower than they are held), which
    /// becomes the pre-insert pose, else every pose the view.
    pub(crate) fn held_above_insert(self, rise_m: f64, along: Vector3<f64>, from_behind: bool) -> Self {
        let mut view = self.insert;
        view.translation.vector += Vector3::z() * rise_m + along;
        let mut behind = view;
        if from_behind {
            behind.translation.vector += self.pre_insert.translation.vector - self.insert.translation.vector;
        }
        KeyPoses { pre_insert: behind, insert: view, lift: view }
    }
}

/// The base goal for a standoff and lateral offset (m), and the key TCP poses there.
pub(crate) fn key_poses(
    estimate: &RungEstimate,
    claw: &ClawGeometry,
    hook: &HookConfig,
    axes: &HookAxes,
    standoff_m: f64,
    lateral_m: f64,
) -> (Pose2, KeyPoses) {
    let th = axes.heading_rad;
    let (s, c) = th.sin_cos();
    let goal = Pose2::new(
        estimate.centre.x - (c * standoff_m - s * lateral_m),
        estimate.centre.y - (s * standoff_m + c * lateral_m),
        th,
    );
    let to_base = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -th);
    let (xb, yb, zb) = (to_base * axes.x, to_base * axes.y, to_base * axes.z);
    let hook_frame = Matrix3::from_columns(&[xb, yb, zb]);
    let claw_frame = Matrix3::from_columns(&[claw.insert_axis, claw.rung_axis, claw.open_axis]);
    let rot =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(hook_frame * claw_frame.transpose()));
    let centre = Vector3::new(standoff_m, lateral_m, estimate.centre.z);
    let r = 0.5 * estimate.diameter_m;
    // The TCP such that the rung axis sits `depth` along the claw's insert axis, centred
    // between the tines.
    let seat = claw.open_centre_m;
    let at = |depth: f64| Isometry3::from_parts(Translation3::from(centre - xb * depth - zb * seat), rot);
    let insert = at(claw.bottom_face_m + r + hook.bottom_gap_m);
    let mut lift = insert;
    lift.translation.vector += zb * (claw.seat_gap_m(estimate.diameter_m) + hook.lift_m);
    (goal, KeyPoses { pre_insert: at(claw.tips_m + hook.pre_insert_distance_m + r), insert, lift })
}

/// A scored base goal.
#[derive(Clone, Debug)]
pub(crate) struct Candidate {
    pub(crate) goal: Pose2,
    pub(crate) poses: KeyPoses,
    /// Pre-insert, insert and lift configurations.
    pub(crate) q: [Vec<f64>; 3],
    /// Smallest distance of a joint from a limit over the three, as a fraction of its range.
    pub(crate) limit_margin: f64,
    /// `sqrt(det(J J^T))` at the insert configuration.
    pub(crate) manipulability: f64,
}

/// The fraction of its range by which the closest joint of `q` stays inside its limits, and
/// that joint's index.
pub(crate) fn limit_margin(chain: &Chain, q: &[f64]) -> (f64, usize) {
    chain
        .joints()
        .iter()
        .zip(q)
        .enumerate()
        .map(|(i, (j, &v))| {
            let (lo, hi) = (j.limits.lower, j.limits.upper);
            let m = if lo.is_finite() && hi.is_finite() && hi > lo { j.limits.room(v) / (hi - lo) } else { 0.5 };
            (m, i)
        })
        .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a })
}

/// IK of the three key poses and their score: one candidate per IK branch of pre-insert (nearest
/// `seed` first, at most `max_branches`), insert seeded by it and lift by insert. Refuses a pose
/// without a solution keeping `min_margin` of every joint's range. More than one branch matters
/// for an arm that starts away from stowed (at a view pose, say): the nearest branch may be a
/// wrist flip whose insertion crosses a singularity.
pub(crate) fn evaluate_branches(
    ik: &ClosedFormIk,
    chain: &Chain,
    seed: &[f64],
    goal: Pose2,
    poses: KeyPoses,
    min_margin: f64,
    max_branches: usize,
) -> Result<Vec<Candidate>> {
    let names = ["pre-insert", "insert", "lift"];
    let targets = [&poses.pre_insert, &poses.insert, &poses.lift];
    let solve = |k: usize, from: &[f64]| -> Result<Vec<Vec<f64>>> {
        let p = targets[k].translation.vector;
        let unreachable =
            |reason: String| PlanError::Unreachable { pose: names[k].into(), x: p.x, y: p.y, z: p.z, reason };
        let sols = ik.solve(targets[k], from).map_err(|e| unreachable(e.to_string()))?;
        let kept: Vec<Vec<f64>> = sols
            .iter()
            .filter(|s| limit_margin(chain, &s.positions).0 >= min_margin)
            .map(|s| s.positions.clone())
            .collect();
        if kept.is_empty() {
            let (m, j) = limit_margin(chain, &sols[0].positions);
            return Err(unreachable(format!(
                "joint `{}` within {:.1} % of its range from a limit, less than goal.min_limit_margin_fraction {:.1} %",
                chain.joints()[j].name,
                100.0 * m,
                100.0 * min_margin
            )));
        }
        Ok(kept)
    };
    let mut out = Vec::new();
    let mut first_error = None;
    for pre in solve(0, seed)?.into_iter().take(max_branches.max(1)) {
        let branch = solve(1, &pre).and_then(|insert| {
            let insert = insert[0].clone();
            let lift = solve(2, &insert)?[0].clone();
            Ok((insert, lift))
        });
        let (insert, lift) = match branch {
            Ok(b) => b,
            Err(err) => {
                first_error.get_or_insert(err);
                continue;
            }
        };
        let margin = [&pre, &insert, &lift].iter().map(|q| limit_margin(chain, q).0).fold(f64::INFINITY, f64::min);
        let j = chain.jacobian(&insert)?;
        let manipulability = (j.clone() * j.transpose()).determinant().max(0.0).sqrt();
        out.push(Candidate { goal, poses, q: [pre, insert, lift], limit_margin: margin, manipulability });
    }
    match (out.is_empty(), first_error) {
        (true, Some(err)) => Err(err),
        _ => Ok(out),
    }
}
