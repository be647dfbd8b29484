//! The robot's mission on ROS topics, for both the autonomous and the teleop-assist node: topics
//! become the mission's events (frames with the camera's pose, the robot's state, the
//! operator's click, confirmation or cancel, a finished motion) and its commands become topics
//! (hold still, the plan shown as markers, `/cmd_vel` along the base path, a `JointTrajectory`
//! per arm phase). The mission itself, and everything it perceives and plans with, is
//! `rung-hook`'s: the same code the simulated trials run.
//!
//! The stack is built for the camera its driver reports: from `--camera FILE` when given, else
//! from the first `camera_info`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use rung_hook::{Command, Ending, Event, Mission, MissionMode, RobotStack, StackConfig, TargetChoice};
use rung_msgs::geometry_msgs::{PointStamped, Twist};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::Bool;
use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_msgs::visualization_msgs::MarkerArray;
use rung_rgbd::CameraModel;

use crate::bus::{drain, send, Bus, TopicKind};
use crate::config::{NodeConfig, RosArgs};
use crate::exec::{Executor, Outputs, Progress};
use crate::markers::{estimate_msg, markers};
use crate::perceive::{CameraInput, Pointing, RobotInput};
use crate::{convert, NodeError};

/// How a mission on the robot ended.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionOutcome {
    /// The hook was executed to the end of the lift.
    Hooked,
    /// The mission gave up: the kind of refusal ([`rung_hook::Refusal::name`]) and why.
    Refused {
        /// `no-rung-detected`, `not-measured`, `plan-refused`, `rung-lost` or `motion-failed`.
        reason: &'static str,
        /// The refusal in full.
        detail: String,
    },
    /// Cancelled, or `stop` was set first.
    Stopped,
}

impl From<&Ending> for MissionOutcome {
    fn from(e: &Ending) -> Self {
        match e {
            Ending::Hooked => MissionOutcome::Hooked,
            Ending::Refused(r) => MissionOutcome::Refused { reason: r.name(), detail: r.to_string() },
            Ending::Cancelled => MissionOutcome::Stopped,
        }
    }
}

/// The node's topics.
struct Io {
    color: ros2_client::Subscription<Image>,
    depth: ros2_client::Subscription<Image>,
    info: ros2_client::Subscription<CameraInfo>,
    click: ros2_client::Subscription<PointStamped>,
    pixel: ros2_client::Subscription<PointStamped>,
    confirm: ros2_client::Subscription<Bool>,
    odom: ros2_client::Subscription<Odometry>,
    joints: ros2_client::Subscription<JointState>,
    estimate: ros2_client::Publisher<rung_msgs::RungEstimate>,
    markers: ros2_client::Publisher<MarkerArray>,
    cmd_vel: ros2_client::Publisher<Twist>,
    trajectory: ros2_client::Publisher<JointTrajectory>,
}

impl Io {
    /// Where the motions publish.
    fn outputs<'b>(&'b self, config: &'b NodeConfig) -> Outputs<'b> {
        let t = &config.topics;
        Outputs {
            cmd_vel: &self.cmd_vel,
            cmd_vel_topic: &t.cmd_vel,
            trajectory: &self.trajectory,
            trajectory_topic: &t.joint_trajectory,
        }
    }

    fn new(bus: &mut Bus, config: &NodeConfig) -> Result<Self, NodeError> {
        let t = &config.topics;
        Ok(Io {
            color: bus.subscription(&t.color_image, TopicKind::Sensor)?,
            depth: bus.subscription(&t.depth_image, TopicKind::Sensor)?,
            info: bus.subscription(&t.camera_info, TopicKind::Sensor)?,
            click: bus.subscription(&t.clicked_point, TopicKind::Command)?,
            pixel: bus.subscription(&t.pixel, TopicKind::Command)?,
            confirm: bus.subscription(&t.confirm, TopicKind::Command)?,
            odom: bus.subscription(&t.odom, TopicKind::Command)?,
            joints: bus.subscription(&t.joint_states, TopicKind::Command)?,
            estimate: bus.publisher(&t.estimate, TopicKind::Command)?,
            markers: bus.publisher(&t.markers, TopicKind::Command)?,
            cmd_vel: bus.publisher(&t.cmd_vel, TopicKind::Command)?,
            trajectory: bus.publisher(&t.joint_trajectory, TopicKind::Command)?,
        })
    }
}

/// Runs the mission node in `mode` until `stop` is set; in auto mode it returns when its one
/// mission ends. `camera`: the camera file's model, else the first `camera_info`'s.
pub fn run(
    mode: MissionMode,
    config: &NodeConfig,
    args: &RosArgs,
    stack: &StackConfig,
    camera: Option<CameraModel>,
    stop: &AtomicBool,
) -> Result<MissionOutcome, NodeError> {
    let name = match mode {
        MissionMode::Auto => "rung_auto",
        MissionMode::Assist => "rung_assist",
    };
    let mut bus = Bus::new(name, &config.qos, args)?;
    let io = Io::new(&mut bus, config)?;
    let t = &config.topics;
    let camera = match camera {
        Some(c) => c,
        None => {
            tracing::info!("{name}: waiting for the camera's intrinsics on {}", t.camera_info);
            let mut warned = Instant::now();
            loop {
                if stop.load(Ordering::Relaxed) {
                    return Ok(MissionOutcome::Stopped);
                }
                if let Some(info) = drain(&io.info, &t.camera_info).pop() {
                    match CameraModel::from_camera_info(&info) {
                        Ok(c) => break c,
                        Err(e) => tracing::warn!("{name}: rejected camera_info: {e}"),
                    }
                }
                if warned.elapsed().as_secs_f64() > config.control.frame_timeout_s {
                    tracing::warn!("{name}: no camera_info yet on {}; is the camera driver running?", t.camera_info);
                    warned = Instant::now();
                }
                thread::sleep(Duration::from_millis(5));
            }
        }
    };
    tracing::info!(
        "{name}: camera {}x{}, fx {:.1} fy {:.1} cx {:.1} cy {:.1}",
        camera.width,
        camera.height,
        camera.fx,
        camera.fy,
        camera.cx,
        camera.cy
    );
    let robot_stack = RobotStack::new(&camera, stack).map_err(|e| NodeError::Stack(e.to_string()))?;
    Node::new(name, mode, config, &robot_stack, camera, io).run(stop)
}

/// A mission node's state between loop passes.
struct Node<'a> {
    name: &'static str,
    mode: MissionMode,
    config: &'a NodeConfig,
    stack: &'a RobotStack,
    camera: CameraInput,
    camera_model: CameraModel,
    robot: RobotInput,
    io: Io,
    executor: Executor,
    mission: Option<Mission<'a>>,
    published_start: bool,
    /// Since when the robot has stood still: frames from then on measure it at rest.
    still_since: Instant,
    /// Events to give the mission on the next pass (frames already at hand for a measurement).
    queued: Vec<Event>,
}

impl<'a> Node<'a> {
    fn new(
        name: &'static str,
        mode: MissionMode,
        config: &'a NodeConfig,
        stack: &'a RobotStack,
        camera_model: CameraModel,
        io: Io,
    ) -> Self {
        Node {
            name,
            mode,
            config,
            stack,
            camera: CameraInput::new(camera_model.clone(), config.window.clone()),
            camera_model,
            robot: RobotInput::default(),
            io,
            executor: Executor::default(),
            mission: None,
            published_start: false,
            still_since: Instant::now(),
            queued: Vec::new(),
        }
    }

    /// Starts a mission for `target`.
    fn begin(&mut self, target: TargetChoice) -> Option<Command> {
        let mut mission = Mission::new(self.stack, self.mode);
        if let Some(s) = self.robot.snapshot() {
            mission.handle(Event::Robot(s));
        }
        let command = mission.handle(Event::Target(target));
        self.mission = Some(mission);
        self.published_start = false;
        command
    }

    fn event(&mut self, event: Event) -> Option<Command> {
        self.mission.as_mut()?.handle(event)
    }

    fn run(mut self, stop: &AtomicBool) -> Result<MissionOutcome, NodeError> {
        let t = &self.config.topics;
        let names = self.stack.joint_names();
        let mut last_frame = Instant::now();
        let mut warned_at = Instant::now();
        match self.mode {
            MissionMode::Auto => tracing::info!("{}: waiting for frames and the robot's state", self.name),
            MissionMode::Assist => tracing::info!(
                "{}: waiting for a click on {} or a pixel on {}; true on {} confirms a plan, false cancels",
                self.name,
                t.clicked_point,
                t.pixel,
                t.confirm
            ),
        }
        let mut command: Option<Command> = None;
        while !stop.load(Ordering::Relaxed) {
            let mut robot_changed = false;
            for o in drain(&self.io.odom, &t.odom) {
                self.robot.on_odom(&o.header.stamp, convert::odometry_pose(&o), self.stack);
                robot_changed = true;
            }
            if let Some(j) = drain(&self.io.joints, &t.joint_states).pop() {
                self.robot.arm = convert::joint_positions(&j, &names).or(self.robot.arm.take());
                robot_changed = true;
            }
            if let Some(info) = drain(&self.io.info, &t.camera_info).pop() {
                self.check_camera_info(&info);
            }
            for image in drain(&self.io.color, &t.color_image) {
                self.camera.on_color(&image);
            }
            for image in drain(&self.io.depth, &t.depth_image) {
                if self.camera.on_depth(&image) {
                    last_frame = Instant::now();
                }
            }
            let mut events: Vec<Event> = std::mem::take(&mut self.queued);
            if robot_changed {
                if let Some(s) = self.robot.snapshot() {
                    events.push(Event::Robot(s));
                }
            }
            let (robot, stack) = (&self.robot, self.stack);
            events.extend(self.camera.ready(|stamp| robot.camera_odom_at(stamp, stack)).into_iter().map(Event::Frame));
            // The operator: true on confirm goes ahead, false cancels; a click or pixel picks
            // the rung (a new mission, begun after this pass's frames went to the old one: the
            // frames at hand are queued for it).
            if self.mode == MissionMode::Assist {
                for c in drain(&self.io.confirm, &t.confirm) {
                    events.push(if c.data { Event::Confirm } else { Event::Cancel });
                }
            }
            for event in events {
                if let Some(c) = self.event(event) {
                    command = Some(c);
                }
            }
            let pointing = drain(&self.io.click, &t.clicked_point)
                .iter()
                .map(Pointing::clicked)
                .chain(drain(&self.io.pixel, &t.pixel).iter().map(Pointing::pixel))
                .last();
            match (self.mode, pointing) {
                (MissionMode::Assist, Some(p)) => command = self.on_pointing(&p).or(command),
                (MissionMode::Auto, _)
                    if self.mission.is_none() && self.robot.snapshot().is_some() && self.camera.newest().is_some() =>
                {
                    command = self.begin(TargetChoice::Detected)
                }
                _ => {}
            }
            if let Some(c) = command.take() {
                self.carry_out(c);
            }
            // The motion under way.
            let progress = self.executor.tick(&self.robot, &self.io.outputs(self.config), &self.config.control);
            if matches!(progress, Progress::Done | Progress::Failed(_)) {
                self.still_since = Instant::now();
            }
            match progress {
                Progress::Done => {
                    if let Some(s) = self.robot.snapshot() {
                        self.event(Event::Robot(s));
                    }
                    command = self.event(Event::MotionDone);
                }
                Progress::Failed(why) => {
                    tracing::warn!("{}: {why}", self.name);
                    command = self.event(Event::MotionFailed(why));
                }
                Progress::Idle | Progress::Running => {}
            }
            self.publish_start();
            if let Some(ending) = self.mission.as_ref().and_then(|m| m.ending()) {
                let outcome = MissionOutcome::from(ending);
                tracing::info!("{}: mission over: {outcome:?}", self.name);
                self.executor.stop(&self.io.outputs(self.config));
                if self.mode == MissionMode::Auto {
                    return Ok(outcome);
                }
                self.mission = None;
            }
            let waiting = self.mission.is_some() || self.mode == MissionMode::Auto;
            if waiting
                && last_frame.elapsed().as_secs_f64() > self.config.control.frame_timeout_s
                && warned_at.elapsed().as_secs_f64() > self.config.control.frame_timeout_s
            {
                tracing::warn!(
                    "{}: no depth frame for {:.1} s; waiting for {}",
                    self.name,
                    last_frame.elapsed().as_secs_f64(),
                    t.depth_image
                );
                warned_at = Instant::now();
            }
            thread::sleep(Duration::from_millis(1));
        }
        self.executor.stop(&self.io.outputs(self.config));
        Ok(MissionOutcome::Stopped)
    }

    /// Warns (once per change) when the driver's intrinsics differ from the stack's camera.
    fn check_camera_info(&mut self, info: &CameraInfo) {
        match CameraModel::from_camera_info(info) {
            Err(e) => tracing::warn!("{}: rejected camera_info: {e}", self.name),
            Ok(c) => {
                let c0 = &self.camera_model;
                let off =
                    (c.fx - c0.fx).abs().max((c.fy - c0.fy).abs()).max((c.cx - c0.cx).abs()).max((c.cy - c0.cy).abs());
                if (c.width, c.height) != (c0.width, c0.height) || off > 0.5 {
                    tracing::warn!(
                        "{}: camera_info changed to {}x{} fx {:.1} (the stack was built for {}x{} fx {:.1}); restart the node to use it",
                        self.name,
                        c.width,
                        c.height,
                        c.fx,
                        c0.width,
                        c0.height,
                        c0.fx
                    );
                    self.camera_model = c;
                }
            }
        }
    }

    /// The operator points at a rung: a new mission for it, unless the robot moves.
    fn on_pointing(&mut self, pointing: &Pointing) -> Option<Command> {
        if self.mission.as_ref().is_some_and(|m| m.is_moving()) {
            tracing::warn!(
                "{}: ignored a click while the robot moves; publish false on the confirm topic to stop",
                self.name
            );
            return None;
        }
        let Some(frame) = self.camera.newest() else {
            tracing::warn!(
                "{}: no camera frame in the last {:.1} s; is the camera publishing?",
                self.name,
                self.config.window.max_age_s
            );
            return None;
        };
        match pointing.pixel_in(frame, &self.camera_model, &self.config.frames, &self.stack.camera_in_base) {
            Ok((u, v)) => {
                tracing::info!("{}: measuring the rung at pixel ({u:.1}, {v:.1})", self.name);
                self.begin(TargetChoice::Pixel(u, v))
            }
            Err(e) => {
                tracing::warn!("{}: ignored the click: {e}", self.name);
                None
            }
        }
    }

    fn carry_out(&mut self, command: Command) {
        let header = convert::header(convert::now(), &self.config.frames.odom);
        match command {
            Command::Measure { frames, look } => {
                if self.executor.is_busy() {
                    self.executor.stop(&self.io.outputs(self.config));
                    self.still_since = Instant::now();
                }
                // The frames already seen at rest count: an operator's click is answered at once.
                let at_hand = self.camera.recent_since(self.still_since);
                tracing::info!(
                    "{}: measuring at rest in {frames} frames ({look:?}; {} at hand)",
                    self.name,
                    at_hand.len().min(frames)
                );
                self.queued.extend(at_hand.into_iter().rev().take(frames).rev().map(Event::Frame));
            }
            Command::Confirm { plan, motion } => {
                if let Some(start) = self.mission.as_ref().and_then(|m| m.record().start.as_ref()) {
                    send(&self.io.markers, &self.config.topics.markers, markers(start, Some(&plan), &header));
                }
                tracing::info!(
                    "{}: {motion:?} planned ({:.1} s of motion); publish true on {} to execute it, false to cancel",
                    self.name,
                    plan.timings.total_s,
                    self.config.topics.confirm
                );
            }
            Command::Drive { plan, .. } => {
                if let Some(start) = self.mission.as_ref().and_then(|m| m.record().start.as_ref()) {
                    send(&self.io.markers, &self.config.topics.markers, markers(start, Some(&plan), &header));
                }
                self.executor.drive(&plan);
            }
            Command::Arm { plan, phase } => {
                self.executor.arm(&plan, phase, &self.io.outputs(self.config));
            }
            Command::Finish => self.executor.stop(&self.io.outputs(self.config)),
        }
    }

    /// Publishes the first measurement once, as the estimate and its markers.
    fn publish_start(&mut self) {
        if self.published_start {
            return;
        }
        let Some(m) = self.mission.as_ref().and_then(|m| m.record().start.clone()) else { return };
        self.published_start = true;
        let stamp = rung_msgs::builtin_interfaces::Time {
            sec: m.stamp_ns.div_euclid(1_000_000_000) as i32,
            nanosec: m.stamp_ns.rem_euclid(1_000_000_000) as u32,
        };
        let t = &self.config.topics;
        let optical = convert::header(stamp, &self.config.frames.camera_optical);
        send(&self.io.estimate, &t.estimate, estimate_msg(&m.estimate, &m.fusion, &m.camera_odom, optical, m.frames));
        send(&self.io.markers, &t.markers, markers(&m, None, &convert::header(stamp, &self.config.frames.odom)));
        tracing::info!(
            "{}: rung of {:.2} mm at {:.3} {:.3} {:.3} m in odom over {} frames",
            self.name,
            m.estimate.diameter_m * 1e3,
            m.estimate.centre.x,
            m.estimate.centre.y,
            m.estimate.centre.z,
            m.frames
        );
    }
}
