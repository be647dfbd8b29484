//! Re-validation of a saved plan (`rung check PLAN --scene SCENE`): joint limits, velocity and
//! acceleration limits, continuity, and collisions of every link along the whole motion against
//! the given obstacles (a cylinder lying where the plan's estimate puts the rung is checked with
//! the claw's rules, as the true target), at the resolution the plan states.

use rung_robot::{CollisionModel, Obstacle, Pose2, RobotModel};
use serde::{Deserialize, Serialize};

use crate::claw::ClawGeometry;
use crate::collision_check::{Checker, Scene, StartContacts};
use crate::error::{PlanError, Result};
use crate::phase::Phase;
use crate::plan::{arm_slots, base_links, HookPlan};

/// What `check_plan` verified.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckReport {
    /// Arm configurations checked for collisions.
    pub configurations_checked: usize,
    /// Base poses checked for collisions.
    pub base_poses_checked: usize,
    /// Caller obstacles recognised as the target rung.
    pub target_obstacles: usize,
    /// Largest `|velocity| / limit` over the points and joints.
    pub max_velocity_fraction: f64,
    /// Largest `|finite-difference acceleration| / limit` between consecutive points.
    pub max_acceleration_fraction: f64,
    /// Smallest distance of a joint from a limit over the points (rad).
    pub min_limit_distance_rad: f64,
    /// Largest joint change between consecutive points (rad).
    pub max_joint_step_rad: f64,
    /// The base's links to the nearest obstacle at the goal (m); `None` without obstacles.
    pub base_clearance_m: Option<f64>,
    /// The arm's closest approach to an obstacle other than the target over the trajectory's
    /// points; `None` without such obstacles.
    pub arm_clearance: Option<ArmClearance>,
}

/// Where along a plan its arm comes nearest an obstacle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmClearance {
    /// The distance (m) from the arm's links to the obstacle.
    pub distance_m: f64,
    /// The obstacle's name.
    pub obstacle: String,
    /// When (s from the plan's start).
    pub time_s: f64,
    /// In which phase.
    pub phase: String,
}

/// Re-validates `plan` against `obstacles` (odom) with the robot `model`.
///
/// ```
/// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
/// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
/// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
/// let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
/// let request = rung_plan::PlanRequest {
///     estimate: rung_plan::RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002),
///     base: rung_robot::Pose2::new(0.0, 0.0, 0.0),
///     arm: vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0], // stowed: config/trials.toml
///     obstacles: vec![],
/// };
/// let plan = planner.plan(&request).unwrap();
/// let report = rung_plan::check_plan(&plan, &[], &model).unwrap();
/// assert!(report.max_velocity_fraction <= 1.0 && report.max_acceleration_fraction <= 1.0);
/// ```
pub fn check_plan(plan: &HookPlan, obstacles: &[Obstacle], model: &RobotModel) -> Result<CheckReport> {
    let s = &plan.settings;
    let chain = model.chain(&s.arm_root_link, &s.tcp_link)?;
    let claw = ClawGeometry::from_model(model, &s.claw, &s.tcp_link)?;
    let collisions = CollisionModel::new(model);
    let slots = arm_slots(model, &chain)?;
    let names: Vec<String> = chain.joints().iter().map(|j| j.name.clone()).collect();
    let violation = |what: String| PlanError::LimitViolation { what };
    if plan.arm.joint_names != names {
        return Err(violation(format!("joint names {:?}, the robot's arm has {:?}", plan.arm.joint_names, names)));
    }
    if s.velocity_limits_rad_per_s.len() != names.len() {
        return Err(violation("the plan's velocity limits do not match the arm's joints".into()));
    }
    let limits = chain.limits();
    let mut report = CheckReport {
        configurations_checked: 0,
        base_poses_checked: 0,
        target_obstacles: 0,
        max_velocity_fraction: 0.0,
        max_acceleration_fraction: 0.0,
        min_limit_distance_rad: f64::INFINITY,
        max_joint_step_rad: 0.0,
        base_clearance_m: None,
        arm_clearance: None,
    };
    let pts = &plan.arm.points;
    for (k, p) in pts.iter().enumerate() {
        let t = p.time_from_start_s;
        if [&p.positions, &p.velocities, &p.accelerations].iter().any(|v| v.len() != names.len()) {
            return Err(violation(format!("point {k} does not have one value per joint")));
        }
        chain.check(&p.positions).map_err(|e| violation(format!("point {k} at {t:.3} s: {e}")))?;
        for (j, (&q, l)) in p.positions.iter().zip(&limits).enumerate() {
            report.min_limit_distance_rad = report.min_limit_distance_rad.min(l.room(q));
            let f = p.velocities[j].abs() / s.velocity_limits_rad_per_s[j];
            report.max_velocity_fraction = report.max_velocity_fraction.max(f);
            if f > 1.0 + 1e-9 {
                return Err(violation(format!(
                    "joint `{}` at {t:.3} s moves at {:.4} rad/s, above its limit {:.4} rad/s",
                    names[j], p.velocities[j], s.velocity_limits_rad_per_s[j]
                )));
            }
        }
        if k > 0 {
            let prev = &pts[k - 1];
            let dt = t - prev.time_from_start_s;
            if dt.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return Err(violation(format!("point {k} at {t:.6} s does not come after point {}", k - 1)));
            }
            for (j, name) in names.iter().enumerate() {
                let acc = (p.velocities[j] - prev.velocities[j]).abs() / dt;
                let f = acc / s.max_joint_acceleration_rad_per_s2;
                report.max_acceleration_fraction = report.max_acceleration_fraction.max(f);
                if f > 1.0 + 1e-6 {
                    return Err(violation(format!(
                        "joint `{}` accelerates at {acc:.4} rad/s^2 between {:.3} and {t:.3} s, above {:.4} rad/s^2",
                        name, prev.time_from_start_s, s.max_joint_acceleration_rad_per_s2
                    )));
                }
                let step = (p.positions[j] - prev.positions[j]).abs();
                report.max_joint_step_rad = report.max_joint_step_rad.max(step);
            }
        }
    }
    // Collisions, phase by phase.
    let scene = Scene::new(&plan.estimate, obstacles, &s.target_rules(), true);
    report.target_obstacles = scene.recognised_targets();
    let checker = Checker {
        model,
        collisions: &collisions,
        claw: &claw,
        chain: &chain,
        arm_slots: &slots,
        joint_resolution_rad: s.collision_joint_resolution_rad,
        tcp_resolution_m: s.collision_tcp_resolution_m,
    };
    let goal = Pose2::from(plan.base_goal).isometry();
    for (segment, base) in [(Phase::ToPreInsert, &goal), (Phase::Insertion, &goal), (Phase::Lift, &goal)] {
        let Some(phase) = plan.phase(segment) else {
            return Err(violation(format!("the plan has no `{}` phase", segment.name())));
        };
        let in_phase: Vec<_> = pts
            .iter()
            .filter(|p| p.time_from_start_s >= phase.start_s - 1e-9 && p.time_from_start_s <= phase.end_s + 1e-9)
            .collect();
        let waypoints: Vec<Vec<f64>> = in_phase.iter().map(|p| p.positions.clone()).collect();
        report.configurations_checked +=
            checker.check_path(&waypoints, base, &scene, segment, &mut StartContacts::default())?;
        for p in in_phase {
            let (distance_m, obstacle) = checker.min_distance(&p.positions, base, &scene, &[], false)?;
            if distance_m.is_finite() && report.arm_clearance.as_ref().is_none_or(|c| distance_m < c.distance_m) {
                let (time_s, phase) = (p.time_from_start_s, segment.name().to_string());
                report.arm_clearance = Some(ArmClearance { distance_m, obstacle, time_s, phase });
            }
        }
    }
    let held = plan
        .phase(Phase::BasePath)
        .and_then(|b| pts.iter().rev().find(|p| p.time_from_start_s <= b.start_s + 1e-9))
        .or(pts.first())
        .map(|p| p.positions.clone())
        .ok_or_else(|| violation("the arm trajectory has no points".into()))?;
    let path: Vec<Pose2> = plan.base_path.iter().map(|b| b.pose.into()).collect();
    report.base_poses_checked = checker.check_base_path(
        &held,
        &path,
        &scene,
        s.base_check_step_m,
        s.base_check_step_rad,
        &mut StartContacts::default(),
    )?;
    let (d, _) = checker.min_distance(&held, &goal, &scene, &base_links(model, &chain), true)?;
    report.base_clearance_m = d.is_finite().then_some(d);
    Ok(report)
}
