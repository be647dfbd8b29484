//! Executing a hook plan on the robot's topics: the arm's phases as `JointTrajectory`
//! messages (one per phase, in the order the sim labels them: pre-insert, insertion, lift),
//! the base path as `/cmd_vel` twists that follow the plan's path on `/odom` (Kanayama's
//! tracking law: the plan's v and omega plus corrections of the odometry's error).

use std::collections::VecDeque;
use std::time::Instant;

use rung_msgs::geometry_msgs::{Twist, Vector3};
use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_plan::{BasePathPoint, HookPlan};
use rung_robot::Pose2;

use crate::bus::send;
use crate::config::ControlSettings;
use crate::convert;
use crate::perceive::RobotInput;

/// One step of an execution.
#[derive(Debug, Clone)]
enum Step {
    Arm { phase: String, msg: JointTrajectory, end: Vec<f64>, duration_s: f64 },
    Base { path: Vec<BasePathPoint> },
}

/// How an execution is going.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    Running,
    Done,
    Failed(String),
}

/// Where the execution publishes.
pub struct Outputs<'a> {
    pub cmd_vel: &'a ros2_client::Publisher<Twist>,
    pub cmd_vel_topic: &'a str,
    pub trajectory: &'a ros2_client::Publisher<JointTrajectory>,
    pub trajectory_topic: &'a str,
}

/// A plan being executed, step by step, without blocking.
pub struct Execution {
    steps: VecDeque<Step>,
    current: Option<(Step, Instant)>,
    last_twist: Option<Instant>,
}

fn twist(v: f64, omega: f64) -> Twist {
    Twist { linear: Vector3 { x: v, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: omega } }
}

/// The path's reference (pose, v, omega) at `t` (s from the plan's start), holding the last
/// pose (at rest) after its end.
fn reference(path: &[BasePathPoint], t: f64) -> (Pose2, f64, f64) {
    let pose = |p: &BasePathPoint| Pose2::new(p.pose.x_m, p.pose.y_m, p.pose.theta_rad);
    let last = path.last().expect("a base step has points");
    if t >= last.time_from_start_s {
        return (pose(last), 0.0, 0.0);
    }
    let i = path.partition_point(|p| p.time_from_start_s <= t).max(1);
    let (a, b) = (&path[i - 1], &path[i]);
    let s = ((t - a.time_from_start_s) / (b.time_from_start_s - a.time_from_start_s).max(1e-9)).clamp(0.0, 1.0);
    let (pa, pb) = (pose(a), pose(b));
    let d = pa.relative(&pb);
    let theta = pa.theta + s * d.theta;
    (Pose2::new(pa.x + s * (pb.x - pa.x), pa.y + s * (pb.y - pa.y), theta), a.v_m_per_s, a.omega_rad_per_s)
}

impl Execution {
    /// The steps of `plan` in the order of its timeline (the base path, the arm to pre-insert,
    /// insertion, lift).
    pub fn of(plan: &HookPlan) -> Self {
        let mut steps = VecDeque::new();
        let mut phases: Vec<&rung_plan::PhaseTiming> = plan.timings.phases.iter().collect();
        phases.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        for phase in phases {
            let name = phase.name.as_str();
            if name == "base path" {
                if plan.base_path.len() >= 2 {
                    steps.push_back(Step::Base { path: plan.base_path.clone() });
                }
                continue;
            }
            let msg = convert::trajectory_msg(&plan.arm, phase.start_s, phase.end_s, Default::default());
            steps.push_back(Step::Arm {
                phase: name.into(),
                msg,
                end: plan.arm.positions_at(phase.end_s),
                duration_s: phase.end_s - phase.start_s,
            });
        }
        Execution { steps, current: None, last_twist: None }
    }

    /// Advances: starts the next step when the current one is done, publishes twists at the
    /// control rate during the base path.
    pub fn tick(&mut self, robot: &RobotInput, out: &Outputs, control: &ControlSettings) -> Progress {
        if self.current.is_none() {
            let Some(step) = self.steps.pop_front() else { return Progress::Done };
            if let Step::Arm { phase, msg, .. } = &step {
                tracing::info!("executing {phase}: a {}-point trajectory", msg.points.len());
                send(out.trajectory, out.trajectory_topic, msg.clone());
            } else {
                tracing::info!("executing the base path");
            }
            self.current = Some((step, Instant::now()));
        }
        let Some((step, started)) = &self.current else { return Progress::Running };
        let elapsed = started.elapsed().as_secs_f64();
        match step {
            Step::Arm { phase, end, duration_s, .. } => {
                let arrived = robot
                    .arm
                    .as_ref()
                    .is_some_and(|q| q.iter().zip(end).all(|(a, b)| (a - b).abs() <= control.arm_tolerance_rad));
                if elapsed >= *duration_s && arrived {
                    self.current = None;
                } else if elapsed > duration_s + control.arm_timeout_s {
                    return Progress::Failed(format!(
                        "the arm did not reach the end of {phase} within {:.1} s (joint_states {})",
                        duration_s + control.arm_timeout_s,
                        if robot.arm.is_some() { "off the target" } else { "missing" }
                    ));
                }
            }
            Step::Base { path } => {
                let due = self.last_twist.is_none_or(|t| t.elapsed().as_secs_f64() >= 1.0 / control.rate_hz);
                if !due {
                    return Progress::Running;
                }
                self.last_twist = Some(Instant::now());
                let Some(odom) = robot.odom else {
                    send(out.cmd_vel, out.cmd_vel_topic, twist(0.0, 0.0));
                    return if elapsed > control.frame_timeout_s {
                        Progress::Failed("no /odom during the base path".into())
                    } else {
                        Progress::Running
                    };
                };
                let t0 = path[0].time_from_start_s;
                let end_s = path.last().map_or(t0, |p| p.time_from_start_s);
                let (r, v_r, w_r) = reference(path, t0 + elapsed);
                let e = odom.relative(&r);
                let v = v_r * e.theta.cos() + control.k_along_per_s * e.x;
                let w = w_r
                    + v_r * (control.k_cross_per_m2 * e.y + control.k_heading_per_m * e.theta.sin())
                    + if v_r == 0.0 { control.k_heading_per_m * e.theta } else { 0.0 };
                let at_rest = t0 + elapsed >= end_s;
                let close = e.x.hypot(e.y) < 0.002 && e.theta.abs() < 0.005;
                if at_rest && (close || t0 + elapsed > end_s + 3.0) {
                    send(out.cmd_vel, out.cmd_vel_topic, twist(0.0, 0.0));
                    tracing::info!(
                        "base path done; odometry {:.1} mm, {:.2} deg off its end",
                        e.x.hypot(e.y) * 1e3,
                        e.theta.to_degrees()
                    );
                    self.current = None;
                } else {
                    send(out.cmd_vel, out.cmd_vel_topic, twist(v.clamp(-0.3, 0.3), w.clamp(-1.0, 1.0)));
                }
            }
        }
        Progress::Running
    }
}
