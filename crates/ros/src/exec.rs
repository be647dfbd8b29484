//! Carrying out the mission's motions on the robot: a plan's base path as `/cmd_vel` twists that
//! follow it on `/odom` (Kanayama's tracking law: the plan's v and omega plus corrections of the
//! odometry's error), an arm phase as a goal of the arm controller's `FollowJointTrajectory`
//! action whose result says whether the arm got there. Every time is the node's clock (ns).

use ros2_client::action_msgs::GoalStatusEnum;
use rung_msgs::control_msgs::FollowJointTrajectoryResult;
use rung_msgs::geometry_msgs::{Twist, Vector3};
use rung_plan::{BasePathPoint, HookPlan, Phase};
use rung_robot::Pose2;

use crate::actions::{ArmController, GoalProgress};
use crate::bus::send;
use crate::config::ControlSettings;
use crate::convert;
use crate::perceive::RobotInput;

/// The motion under way.
#[derive(Debug, Clone)]
enum Motion {
    Base { path: Vec<BasePathPoint> },
    Arm { phase: Phase, duration_s: f64 },
}

/// How the motion is going.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Nothing to do.
    Idle,
    /// Under way.
    Running,
    /// Just finished.
    Done,
    /// The robot did not do it, and why.
    Failed(String),
}

/// One motion at a time, advanced without blocking.
pub struct Executor {
    arm: ArmController,
    cmd_vel: ros2_client::Publisher<Twist>,
    cmd_vel_topic: String,
    current: Option<(Motion, i64)>,
    last_twist_ns: Option<i64>,
    /// The twist sent last (a cell: sent from `&self` while the motion is borrowed).
    twist: std::cell::Cell<(f64, f64)>,
}

fn twist(v: f64, omega: f64) -> Twist {
    Twist { linear: Vector3 { x: v, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: omega } }
}

/// The path's reference (pose, v, omega) at `t` (s from the plan's start), holding the last
/// pose (at rest) after its end.
fn reference(path: &[BasePathPoint], t: f64) -> (Pose2, f64, f64) {
    let last = path.last().expect("a base motion has points");
    if t >= last.time_from_start_s {
        return (last.pose.into(), 0.0, 0.0);
    }
    let i = path.partition_point(|p| p.time_from_start_s <= t).max(1);
    let (a, b) = (&path[i - 1], &path[i]);
    let s = ((t - a.time_from_start_s) / (b.time_from_start_s - a.time_from_start_s).max(1e-9)).clamp(0.0, 1.0);
    let (pa, pb): (Pose2, Pose2) = (a.pose.into(), b.pose.into());
    let d = pa.relative(&pb);
    let theta = pa.theta + s * d.theta;
    (Pose2::new(pa.x + s * (pb.x - pa.x), pa.y + s * (pb.y - pa.y), theta), a.v_m_per_s, a.omega_rad_per_s)
}

impl Executor {
    /// An executor publishing twists on `cmd_vel` (`cmd_vel_topic`, for logs) and sending
    /// trajectories to `arm`.
    pub fn new(arm: ArmController, cmd_vel: ros2_client::Publisher<Twist>, cmd_vel_topic: &str) -> Self {
        Executor {
            arm,
            cmd_vel,
            cmd_vel_topic: cmd_vel_topic.into(),
            current: None,
            last_twist_ns: None,
            twist: std::cell::Cell::new((0.0, 0.0)),
        }
    }

    /// A zero twist: the base stops.
    pub fn stop_base(&self) {
        self.send_twist(0.0, 0.0);
    }

    fn send_twist(&self, v: f64, omega: f64) {
        self.twist.set((v, omega));
        send(&self.cmd_vel, &self.cmd_vel_topic, twist(v, omega));
    }

    /// The twist sent last, (v m/s, omega rad/s).
    pub fn twist(&self) -> (f64, f64) {
        self.twist.get()
    }

    /// The phase under way and the fraction of its planned time elapsed at `now_ns` (0 to 1).
    pub fn progress(&self, now_ns: i64) -> Option<(Phase, f64)> {
        let (motion, started_ns) = self.current.as_ref()?;
        let elapsed = (now_ns - started_ns) as f64 * 1e-9;
        let (phase, duration) = match motion {
            Motion::Base { path } => {
                let t0 = path[0].time_from_start_s;
                (Phase::BasePath, path.last().map_or(0.0, |p| p.time_from_start_s - t0))
            }
            Motion::Arm { phase, duration_s } => (*phase, *duration_s),
        };
        Some((phase, (elapsed / duration.max(1e-9)).clamp(0.0, 1.0)))
    }

    /// Starts driving `plan`'s base path at `now_ns`.
    pub fn drive(&mut self, plan: &HookPlan, now_ns: i64) {
        tracing::info!("executing the base path ({} points)", plan.base_path.len());
        self.current = Some((Motion::Base { path: plan.base_path.clone() }, now_ns));
        self.last_twist_ns = None;
    }

    /// Sends `phase` of `plan`'s arm trajectory to the arm controller, ending within
    /// `control.arm_tolerance_rad` at most `control.arm_timeout_s` late.
    pub fn arm(&mut self, plan: &HookPlan, phase: Phase, control: &ControlSettings, now_ns: i64) -> Progress {
        let Some(timing) = plan.phase(phase) else {
            return Progress::Failed(format!("the plan has no {phase} phase"));
        };
        let msg = convert::trajectory_msg(&plan.arm, timing.start_s, timing.end_s, Default::default());
        tracing::info!("executing {phase}: a {}-point trajectory", msg.points.len());
        if let Err(e) = self.arm.send(msg, control.arm_tolerance_rad, control.arm_timeout_s, now_ns) {
            return Progress::Failed(e.to_string());
        }
        self.current = Some((Motion::Arm { phase, duration_s: timing.end_s - timing.start_s }, now_ns));
        Progress::Running
    }

    /// Whether a motion is under way.
    pub fn is_busy(&self) -> bool {
        self.current.is_some()
    }

    /// Whether the base path is what moves.
    pub fn is_driving(&self) -> bool {
        matches!(self.current, Some((Motion::Base { .. }, _)))
    }

    /// Stops whatever moves: a zero twist, the arm's goal cancelled, the motion forgotten.
    pub fn stop(&mut self) {
        if self.current.take().is_some() {
            tracing::info!("motion stopped");
        }
        self.arm.cancel();
        self.stop_base();
    }

    /// Advances the motion at `now_ns`: twists at the control rate on the base path, the
    /// arm controller's answer.
    pub fn tick(&mut self, robot: &RobotInput, control: &ControlSettings, now_ns: i64) -> Progress {
        let Some((motion, started_ns)) = &self.current else { return Progress::Idle };
        let elapsed = (now_ns - started_ns) as f64 * 1e-9;
        match motion {
            Motion::Arm { phase, .. } => {
                let phase = *phase;
                match self.arm.poll(now_ns, control.arm_timeout_s) {
                    GoalProgress::Pending | GoalProgress::Accepted => Progress::Running,
                    GoalProgress::Finished(GoalStatusEnum::Succeeded, r) if r.error_code == 0 => {
                        self.current = None;
                        Progress::Done
                    }
                    GoalProgress::Finished(status, r) => {
                        self.current = None;
                        Progress::Failed(format!(
                            "the arm controller ended {phase} {status:?} ({}{}{})",
                            FollowJointTrajectoryResult::code_name(r.error_code),
                            if r.error_string.is_empty() { "" } else { ": " },
                            r.error_string
                        ))
                    }
                    GoalProgress::Failed(why) => {
                        self.current = None;
                        Progress::Failed(format!("{phase}: {why}"))
                    }
                }
            }
            Motion::Base { path } => {
                let due = self.last_twist_ns.is_none_or(|t| (now_ns - t) as f64 * 1e-9 >= 1.0 / control.rate_hz);
                if !due {
                    return Progress::Running;
                }
                self.last_twist_ns = Some(now_ns);
                let Some(odom) = robot.odom else {
                    self.stop_base();
                    if elapsed > control.frame_timeout_s {
                        self.current = None;
                        return Progress::Failed("no /odom during the base path".into());
                    }
                    return Progress::Running;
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
                    self.stop_base();
                    tracing::info!(
                        "base path done; odometry {:.1} mm, {:.2} deg off its end",
                        e.x.hypot(e.y) * 1e3,
                        e.theta.to_degrees()
                    );
                    self.current = None;
                    return Progress::Done;
                }
                self.send_twist(v.clamp(-0.3, 0.3), w.clamp(-1.0, 1.0));
                Progress::Running
            }
        }
    }
}
