//! `rung node --mode sim`: the simulated robot of the trials speaking the robot's topics, apart
//! from the robot's own nodes (as Nav2 keeps its loopback simulator apart from its planners). It
//! renders the mast camera (rgb8 colour, 16UC1 depth, camera_info) at the rate the renderer
//! reaches (at most `sim.frame_rate_hz`), publishes `/odom` (what the wheel encoders believe)
//! and `/joint_states` (what the servo encoders read), drives the base by `/cmd_vel` with the
//! trials' wheel slip (the true pose drifts from odometry), and executes each
//! `JointTrajectory` with the trials' servo lag.
//!
//! It serves the arm controller's `FollowJointTrajectory` action (as ros2_control's
//! JointTrajectoryController does), publishes `odom -> base_link` on `/tf`, the camera's mount
//! (the URDF's, as robot_state_publisher would) on `/tf_static`, and its time on `/clock`: a
//! node started with `use_sim_time:=true` follows it. Its base stops when `/cmd_vel` goes quiet
//! for `sim.cmd_vel_timeout_s` (the base driver's watchdog).
//!
//! The judge needs to know which phase of a hook each arm motion is: the sim labels each
//! trajectory it receives by where it leaves the claw (an insertion ends with a rung in the
//! throat; the trajectories after it lift; any before it, the moves to view the claw and to
//! pre-insert, are [`Phase::ToPreInsert`]), and base motion [`Phase::BasePath`]. When the lift has
//! settled it judges the whole motion against the true world and publishes the verdict as JSON
//! on `topics.verdict` (`std_msgs/String`), again every second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use ros2_client::action_msgs::GoalStatusEnum;
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::control_msgs::{FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult};
use rung_msgs::geometry_msgs::Twist;
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::rosgraph_msgs::Clock;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::StringMsg;
use rung_msgs::tf2_msgs::TFMessage;
use rung_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use rung_plan::Phase;
use rung_robot::Pose2;
use rung_ros::actions::{GoalServer, ServerEvent};
use rung_ros::{convert, drain, send, Bus, NodeConfig, NodeError, RosArgs, TopicKind};
use rung_sim::{Frame, SimRobot, Simulator, Trace, TrialWorld};
use serde::Serialize;

/// The verdict the sim publishes.
#[derive(Debug, Clone, Serialize)]
pub struct SimVerdict {
    /// The world's seed.
    pub seed: u64,
    /// Whether the judge found a successful hook.
    pub success: bool,
    /// Why not.
    pub failure: Option<rung_sim::Failure>,
    /// Where the rung sat in the claw.
    pub figures: Option<rung_sim::HookFigures>,
    /// Odometry's error at the end (m).
    pub odometry_error_m: f64,
}

/// An arm trajectory being executed.
struct ArmMotion {
    trajectory: rung_plan::JointTrajectory,
    started_s: f64,
    phase: Phase,
}

/// The simulated robot between control steps: the trials' robot, the commands it got last.
struct Robot {
    body: SimRobot,
    twist: (f64, f64),
    twist_at_s: f64,
    arm: Option<ArmMotion>,
    /// The phase of the last trajectory received.
    last_phase: Option<Phase>,
    lifted: bool,
}

impl Robot {
    /// One control period: the base by the last twist (unless stale), the servos toward the
    /// trajectory.
    fn step(&mut self, dt: f64, cmd_vel_timeout_s: f64) {
        let clock = self.body.clock_s + dt;
        let twist = if clock - self.twist_at_s <= cmd_vel_timeout_s { self.twist } else { (0.0, 0.0) };
        let target = self.arm.as_ref().map(|arm| {
            let t = clock - arm.started_s;
            (arm.trajectory.positions_at(t.min(arm.trajectory.duration_s())), arm.phase)
        });
        self.body.step(dt, twist, target.as_ref().map(|(q, p)| (q.as_slice(), *p)));
        if let Some(arm) = &self.arm {
            let t = self.body.clock_s - arm.started_s;
            let duration = arm.trajectory.duration_s();
            let end = arm.trajectory.positions_at(duration);
            let error = self.body.arm_encoders.iter().zip(&end).map(|(q, r)| (q - r).abs()).fold(0.0, f64::max);
            let motion = self.body.motion();
            let timed_out = t > duration + 100.0 * motion.servo_time_constant_s.max(dt);
            if t >= duration && (error <= motion.settle_tolerance_rad || timed_out) {
                if arm.phase == Phase::Lift {
                    self.lifted = true;
                }
                tracing::info!("sim: {} done after {:.2} s", arm.phase, t);
                self.arm = None;
            }
        }
    }

    /// Starts a received trajectory (replacing one under way); the robot starts from where
    /// its encoders are when the first point lies in the future. Refused, with the reason, when
    /// it lacks a joint or is malformed.
    fn accept(
        &mut self,
        msg: &JointTrajectory,
        names: &[String],
        sim: &Simulator,
        world: &TrialWorld,
    ) -> Result<(), String> {
        let mut trajectory = convert::trajectory_from_msg(msg, names).map_err(|e| e.to_string())?;
        if trajectory.points[0].time_from_start_s > 0.0 {
            let here = rung_plan::TrajectoryPoint {
                positions: self.body.arm_encoders.clone(),
                velocities: vec![0.0; names.len()],
                accelerations: vec![0.0; names.len()],
                time_from_start_s: 0.0,
            };
            trajectory.points.insert(0, here);
        }
        let end: Vec<f64> = trajectory
            .positions_at(trajectory.duration_s())
            .iter()
            .zip(&self.body.joint_offsets)
            .map(|(q, offset)| q + offset)
            .collect();
        let phase = match self.last_phase {
            Some(Phase::Insertion | Phase::Lift) => Phase::Lift,
            _ if sim.judge.holds_a_rung(&self.body.base_true, &end, world) => Phase::Insertion,
            _ => Phase::ToPreInsert,
        };
        self.last_phase = Some(phase);
        tracing::info!(
            "sim: executing a {}-point trajectory as {phase} ({:.2} s)",
            trajectory.points.len(),
            trajectory.duration_s()
        );
        self.arm = Some(ArmMotion { trajectory, started_s: self.body.clock_s, phase });
        Ok(())
    }

    /// The arm's command and state now, as the controller's feedback.
    fn feedback(&self, names: &[String], header: rung_msgs::std_msgs::Header) -> FollowJointTrajectoryFeedback {
        let actual = self.body.arm_encoders.clone();
        let desired = self.arm.as_ref().map_or(actual.clone(), |arm| {
            let t = (self.body.clock_s - arm.started_s).min(arm.trajectory.duration_s());
            arm.trajectory.positions_at(t)
        });
        let error = desired.iter().zip(&actual).map(|(d, a)| d - a).collect();
        let point = |positions: Vec<f64>| JointTrajectoryPoint { positions, ..Default::default() };
        FollowJointTrajectoryFeedback {
            header,
            joint_names: names.to_vec(),
            desired: point(desired),
            actual: point(actual),
            error: point(error),
            ..Default::default()
        }
    }
}

/// The simulator's clock: the wall clock at its start plus the time since (ns), what it
/// stamps everything with and publishes on `/clock`.
#[derive(Clone, Copy)]
struct SimClock {
    epoch_ns: i64,
    started: Instant,
}

impl SimClock {
    fn start() -> Self {
        SimClock { epoch_ns: convert::time_ns(&convert::now()), started: Instant::now() }
    }

    fn now(&self) -> Time {
        convert::time_of_ns(self.epoch_ns + self.started.elapsed().as_nanos() as i64)
    }
}

/// A rendered frame and the moment its pose was taken.
struct Rendered {
    stamp: Time,
    frame: Frame,
}

/// Renders the camera at the true base pose and arm joints in `pose`, as fast as `rate_hz`
/// allows; a trace is kept while the robot stands still, so frames at rest only add sensor
/// noise.
fn render_loop(
    world: &TrialWorld,
    sim: &Simulator,
    seed: u64,
    rate_hz: f64,
    pose: &Mutex<(Pose2, Vec<f64>)>,
    clock: SimClock,
    stop: &AtomicBool,
    out: mpsc::SyncSender<Rendered>,
) {
    let mut cached: Option<((Pose2, Vec<f64>), Trace)> = None;
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let mut index = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let started = Instant::now();
        let state = pose.lock().unwrap_or_else(|e| e.into_inner()).clone();
        // Stamped as a camera driver does: as late after the instant it shows as the camera's
        // delay.
        let delay_ns = (sim.nominal_image_delay_s * 1e9).round() as i64;
        let stamp = convert::time_of_ns(convert::time_ns(&clock.now()) + delay_ns);
        let fresh = cached.as_ref().is_none_or(|(p, _)| p != &state);
        if fresh {
            match sim.trace_from(world, &state.0, &state.1) {
                Ok(t) => cached = Some((state, t)),
                Err(e) => {
                    tracing::warn!("sim: rendering failed: {e}");
                    thread::sleep(period);
                    continue;
                }
            }
        }
        let Some((_, traced)) = &cached else { continue };
        let frame = traced.sense(seed, index);
        index += 1;
        if out.send(Rendered { stamp, frame }).is_err() {
            return;
        }
        if let Some(rest) = period.checked_sub(started.elapsed()) {
            thread::sleep(rest);
        }
    }
}

/// Runs the simulated robot of trial world `seed` until `stop` is set.
pub fn run(
    config: &NodeConfig,
    args: &RosArgs,
    sim: &Simulator,
    seed: u64,
    stop: &AtomicBool,
) -> Result<(), NodeError> {
    let world = sim.world(seed).map_err(|e| NodeError::Stack(format!("trial world of seed {seed}: {e}")))?;
    let mut bus = Bus::new("rung_sim", &config.qos, args)?;
    let t = &config.topics;
    let color_pub = bus.publisher::<Image>(&t.color_image, TopicKind::Sensor)?;
    let depth_pub = bus.publisher::<Image>(&t.depth_image, TopicKind::Sensor)?;
    let info_pub = bus.publisher::<CameraInfo>(&t.camera_info, TopicKind::Sensor)?;
    let odom_pub = bus.publisher::<Odometry>(&t.odom, TopicKind::Command)?;
    let joints_pub = bus.publisher::<JointState>(&t.joint_states, TopicKind::Command)?;
    let verdict_pub = bus.publisher::<StringMsg>(&t.verdict, TopicKind::Command)?;
    let cmd_sub = bus.subscription::<Twist>(&t.cmd_vel, TopicKind::Command)?;
    let tf_pub = bus.publisher_with::<TFMessage>(&t.tf, rung_ros::tf::tf_qos())?;
    let tf_static_pub = bus.publisher_with::<TFMessage>(&t.tf_static, rung_ros::tf::static_qos())?;
    let clock_pub = bus.publisher::<Clock>(&t.clock, TopicKind::Command)?;
    let mut arm_server: GoalServer<
        FollowJointTrajectoryGoal,
        FollowJointTrajectoryResult,
        FollowJointTrajectoryFeedback,
    > = GoalServer::new(&mut bus, &t.follow_joint_trajectory)?;
    bus.start_spinner()?;
    let names = sim.joint_names.clone();
    let mut robot = Robot {
        body: sim.robot(&world, seed),
        twist: (0.0, 0.0),
        twist_at_s: f64::NEG_INFINITY,
        arm: None,
        last_phase: None,
        lifted: false,
    };
    let camera = sim.camera();
    let frames = &config.frames;
    let pose = Arc::new(Mutex::new((world.start, robot.body.arm_true())));
    let render_stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::sync_channel::<Rendered>(1);
    let dt = sim.config.motion.control_period_s;
    let state_period = 1.0 / config.sim.state_rate_hz;
    let mut verdict: Option<(String, f64)> = None;
    let clock = SimClock::start();
    // The camera's mount as the URDF gives it (robot_state_publisher's part on a robot).
    let mount = convert::transform_stamped(
        &sim.camera_in_base,
        convert::header(clock.now(), &frames.base),
        &frames.camera_optical,
    );
    let mut mount_sent_s = f64::NEG_INFINITY;
    tracing::info!("sim: trial world of seed {seed}, {} rungs; robot at {:?}", world.rungs.len(), world.start);
    thread::scope(|scope| {
        let (pose_r, stop_r, world_r) = (pose.clone(), render_stop.clone(), &world);
        scope.spawn(move || render_loop(world_r, sim, seed, config.sim.frame_rate_hz, &pose_r, clock, &stop_r, tx));
        let started = Instant::now();
        let mut next_state_s = 0.0;
        while !stop.load(Ordering::Relaxed) {
            let now_s = started.elapsed().as_secs_f64();
            for twist in drain(&cmd_sub, &t.cmd_vel) {
                robot.twist = (twist.linear.x, twist.angular.z);
                robot.twist_at_s = robot.body.clock_s;
            }
            for event in arm_server.poll(clock.now()) {
                match event {
                    ServerEvent::Goal(g) => {
                        if let Err(why) = robot.accept(&g.goal.trajectory, &names, sim, &world) {
                            tracing::warn!("sim: aborted a FollowJointTrajectory goal: {why}");
                            let result = FollowJointTrajectoryResult {
                                error_code: FollowJointTrajectoryResult::INVALID_JOINTS,
                                error_string: why,
                            };
                            arm_server.finish(GoalStatusEnum::Aborted, result);
                        }
                    }
                    ServerEvent::Cancel => {
                        tracing::info!("sim: the arm's goal was cancelled; holding where it is");
                        robot.arm = None;
                        arm_server.finish(GoalStatusEnum::Canceled, FollowJointTrajectoryResult::default());
                    }
                }
            }
            let moving = robot.arm.is_some();
            while robot.body.clock_s + dt <= now_s {
                robot.step(dt, config.sim.cmd_vel_timeout_s);
            }
            if moving && robot.arm.is_none() && arm_server.current().is_some() {
                arm_server.finish(GoalStatusEnum::Succeeded, FollowJointTrajectoryResult::default());
            }
            *pose.lock().unwrap_or_else(|e| e.into_inner()) = (robot.body.base_true, robot.body.arm_true());
            if now_s >= next_state_s {
                next_state_s = now_s + state_period;
                let stamp = clock.now();
                if config.sim.publish_clock {
                    send(&clock_pub, &t.clock, Clock { clock: stamp });
                }
                let base = convert::transform_stamped(
                    &robot.body.base_odom.isometry(),
                    convert::header(stamp, &frames.odom),
                    &frames.base,
                );
                send(&tf_pub, &t.tf, TFMessage { transforms: vec![base] });
                if now_s - mount_sent_s >= 1.0 {
                    mount_sent_s = now_s;
                    send(&tf_static_pub, &t.tf_static, TFMessage { transforms: vec![mount.clone()] });
                }
                if arm_server.current().is_some() {
                    arm_server.feedback(robot.feedback(&names, convert::header(stamp, &frames.base)));
                }
                let (v, omega) = if robot.body.clock_s - robot.twist_at_s <= config.sim.cmd_vel_timeout_s {
                    robot.twist
                } else {
                    (0.0, 0.0)
                };
                let odom = convert::odometry_msg(
                    &robot.body.base_odom,
                    v,
                    omega,
                    convert::header(stamp, &frames.odom),
                    &frames.base,
                );
                send(&odom_pub, &t.odom, odom);
                let joints =
                    convert::joint_state_msg(&names, &robot.body.arm_encoders, convert::header(stamp, &frames.base));
                send(&joints_pub, &t.joint_states, joints);
            }
            if let Ok(r) = rx.try_recv() {
                let header = convert::header(r.stamp, &frames.camera_optical);
                send(&color_pub, &t.color_image, convert::color_msg(&r.frame.color, header.clone()));
                send(&depth_pub, &t.depth_image, convert::depth_msg(&r.frame.depth, header.clone()));
                send(&info_pub, &t.camera_info, convert::camera_info_msg(&camera, header));
            }
            if robot.lifted && verdict.is_none() {
                let v = sim.judge.judge(&robot.body.log, &world);
                let out = SimVerdict {
                    seed,
                    success: v.failure.is_none(),
                    failure: v.failure,
                    figures: v.figures,
                    odometry_error_m: robot.body.odometry_error_m(),
                };
                let json = serde_json::to_string(&out).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
                tracing::info!("sim: verdict {json}");
                verdict = Some((json, f64::NEG_INFINITY));
            }
            if let Some((json, sent_s)) = &mut verdict {
                if now_s - *sent_s >= 1.0 {
                    *sent_s = now_s;
                    send(&verdict_pub, &t.verdict, StringMsg { data: json.clone() });
                }
            }
            thread::sleep(Duration::from_millis(1));
        }
        render_stop.store(true, Ordering::Relaxed);
        // Unblock the renderer if it waits to hand over a frame.
        drop(rx);
    });
    Ok(())
}
