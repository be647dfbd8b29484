//! Carrying out the mission's motions on the robot's topics: a plan's base path as `/cmd_vel`
//! twists that follow it on `/odom` (Kanayama's tracking law: the plan's v and omega plus
//! corrections of the odometry's error), an arm phase as one `JointTrajectory` message whose
//! end the arm must reach (read on `/joint_states`).

use std::time::Instant;

use rung_msgs::geometry_msgs::{Twist, Vector3};
use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_plan::{BasePathPoint, HookPlan, Phase};
use rung_robot::Pose2;

use crate::bus::send;
use crate::config::ControlSettings;
use crate::convert;
use crate::perceive::RobotInput;

/// The motion under way.
#[derive(Debug, Clone)]
enum Motion {
    Base { path: Vec<BasePathPoint> },
    Arm { phase: Phase, end: Vec<f64>, duration_s: f64 },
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

/// Where the motions publish.
pub struct Outputs<'a> {
    /// The base's velocity command.
    pub cmd_vel: &'a ros2_client::Publisher<Twist>,
    /// Its topic, for logs.
    pub cmd_vel_topic: &'a str,
    /// The arm controller's trajectory command.
    pub trajectory: &'a ros2_client::Publisher<JointTrajectory>,
    /// Its topic, for logs.
    pub trajectory_topic: &'a str,
}

impl Outputs<'_> {
    /// A zero twist: the base stops.
    pub fn stop_base(&self) {
        send(self.cmd_vel, self.cmd_vel_topic, twist(0.0, 0.0));
    }
}

/// One motion at a time, advanced without blocking.
#[derive(Default)]
pub struct Executor {
    current: Option<(Motion, Instant)>,
    last_twist: Option<Instant>,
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
    /// Starts driving `plan`'s base path.
    pub fn drive(&mut self, plan: &HookPlan) {
        tracing::info!("executing the base path ({} points)", plan.base_path.len());
        self.current = Some((Motion::Base { path: plan.base_path.clone() }, Instant::now()));
        self.last_twist = None;
    }

    /// Sends `phase` of `plan`'s arm trajectory to the arm controller.
    pub fn arm(&mut self, plan: &HookPlan, phase: Phase, out: &Outputs) {
        let Some(timing) = plan.phase(phase) else {
            tracing::warn!("the plan has no {phase} phase");
            return;
        };
        let msg = convert::trajectory_msg(&plan.arm, timing.start_s, timing.end_s, Default::default());
        tracing::info!("executing {phase}: a {}-point trajectory on {}", msg.points.len(), out.trajectory_topic);
        send(out.trajectory, out.trajectory_topic, msg);
        let motion =
            Motion::Arm { phase, end: plan.arm.positions_at(timing.end_s), duration_s: timing.end_s - timing.start_s };
        self.current = Some((motion, Instant::now()));
    }

    /// Whether a motion is under way.
    pub fn is_busy(&self) -> bool {
        self.current.is_some()
    }

    /// Stops whatever moves: a zero twist, and the motion forgotten.
    pub fn stop(&mut self, out: &Outputs) {
        if self.current.take().is_some() {
            tracing::info!("motion stopped");
        }
        out.stop_base();
    }

    /// Advances the motion: twists at the control rate on the base path, the arm's arrival.
    pub fn tick(&mut self, robot: &RobotInput, out: &Outputs, control: &ControlSettings) -> Progress {
        let Some((motion, started)) = &self.current else { return Progress::Idle };
        let elapsed = started.elapsed().as_secs_f64();
        match motion {
            Motion::Arm { phase, end, duration_s } => {
                let arrived = robot
                    .arm
                    .as_ref()
                    .is_some_and(|q| q.iter().zip(end).all(|(a, b)| (a - b).abs() <= control.arm_tolerance_rad));
                if elapsed >= *duration_s && arrived {
                    self.current = None;
                    return Progress::Done;
                }
                if elapsed > duration_s + control.arm_timeout_s {
                    let why = format!(
                        "the arm did not reach the end of {phase} within {:.1} s (joint_states {})",
                        duration_s + control.arm_timeout_s,
                        if robot.arm.is_some() { "off the target" } else { "missing" }
                    );
                    self.current = None;
                    return Progress::Failed(why);
                }
                Progress::Running
            }
            Motion::Base { path } => {
                let due = self.last_twist.is_none_or(|t| t.elapsed().as_secs_f64() >= 1.0 / control.rate_hz);
                if !due {
                    return Progress::Running;
                }
                self.last_twist = Some(Instant::now());
                let Some(odom) = robot.odom else {
                    out.stop_base();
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
                    out.stop_base();
                    tracing::info!(
                        "base path done; odometry {:.1} mm, {:.2} deg off its end",
                        e.x.hypot(e.y) * 1e3,
                        e.theta.to_degrees()
                    );
                    self.current = None;
                    return Progress::Done;
                }
                send(out.cmd_vel, out.cmd_vel_topic, twist(v.clamp(-0.3, 0.3), w.clamp(-1.0, 1.0)));
                Progress::Running
            }
        }
    }
}
