//! The robot's mission on ROS 2, for both the autonomous and the teleop-assist node: topics,
//! TF and actions become the mission's events (frames with the camera's pose at their stamp,
//! the robot's state, the operator's click, confirmation or cancel, a finished motion) and its
//! commands become topics and goals (hold still, the plan shown as markers, `/cmd_vel` along
//! the base path, a `FollowJointTrajectory` goal per arm phase). The mission itself, and
//! everything it perceives and plans with, is `rung-hook`'s: the same code the simulated trials
//! run.
//!
//! - The stack is built for the camera its driver reports: from `--camera FILE` when given,
//!   else from the first `camera_info`.
//! - The hook is also an action (`rung_msgs/action/Hook`): a goal starts it (in assist mode, a
//!   goal is the operator's go-ahead for the whole hook), feedback gives the phase and the
//!   estimate, the result the success or the refusal, a cancel stops the robot.
//! - Every timeout and rate runs on the node's clock (`/clock` with `use_sim_time`).
//! - The settings are ROS parameters (`ros2 param list|get|set`), changed live.
//! - On stop (SIGINT/SIGTERM through the caller's flag), a cancel or a mission's end, the base
//!   gets a zero twist and the arm's goal is cancelled.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use nalgebra::Isometry3;
use ros2_client::action_msgs::GoalStatusEnum;
use rung_hook::{Command, Ending, Event, Mission, MissionMode, RobotStack, StackConfig, TargetChoice};
use rung_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use rung_msgs::geometry_msgs::{PointStamped, Twist};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::Bool;
use rung_msgs::tf2_msgs::TFMessage;
use rung_msgs::visualization_msgs::MarkerArray;
use rung_msgs::{HookFeedback, HookGoal, HookResult};
use rung_rgbd::CameraModel;
use rung_web::OperatorRequest;

use crate::actions::{ArmController, GoalServer, ServerEvent};
use crate::bus::{drain, send, Bus, NodeParameters, TopicKind};
use crate::config::{CameraPoseSource, NodeConfig, RosArgs};
use crate::exec::{Executor, Progress};
use crate::markers::{estimate_msg, markers};
use crate::perceive::{CameraInput, Pointing, RobotInput};
use crate::tf::{Lookup, TfBuffer};
use crate::web_page::WebPage;
use crate::{convert, params, NodeError};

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

/// The node's topics and actions.
struct Io {
    color: ros2_client::Subscription<Image>,
    depth: ros2_client::Subscription<Image>,
    info: ros2_client::Subscription<CameraInfo>,
    click: ros2_client::Subscription<PointStamped>,
    pixel: ros2_client::Subscription<PointStamped>,
    confirm: ros2_client::Subscription<Bool>,
    odom: ros2_client::Subscription<Odometry>,
    joints: ros2_client::Subscription<JointState>,
    tf: ros2_client::Subscription<TFMessage>,
    tf_static: ros2_client::Subscription<TFMessage>,
    estimate: ros2_client::Publisher<rung_msgs::RungEstimate>,
    markers: ros2_client::Publisher<MarkerArray>,
    diagnostics: ros2_client::Publisher<DiagnosticArray>,
    hook: GoalServer<HookGoal, HookResult, HookFeedback>,
}

impl Io {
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
            tf: bus.subscription_with(&t.tf, crate::tf::tf_qos())?,
            tf_static: bus.subscription_with(&t.tf_static, crate::tf::static_qos())?,
            estimate: bus.publisher(&t.estimate, TopicKind::Command)?,
            markers: bus.publisher(&t.markers, TopicKind::Command)?,
            diagnostics: bus.publisher(&t.diagnostics, TopicKind::Command)?,
            hook: GoalServer::new(bus, &t.hook_action)?,
        })
    }
}

/// The node's settings as ROS parameters: served, validated, changed live.
fn parameters(config: &NodeConfig, shared: Arc<Mutex<NodeConfig>>, changed: Arc<AtomicBool>) -> NodeParameters {
    let current = shared.clone();
    NodeParameters {
        declared: params::of(config),
        validate: Box::new(move |name, value| {
            if name == "use_sim_time" {
                return Ok(());
            }
            let now = current.lock().unwrap_or_else(|e| e.into_inner()).clone();
            let changed = params::apply(&now, name, value)?;
            if params::is_read_only(name) && changed != now {
                return Err(format!("{name} is fixed once the node runs; remap topics on its command line"));
            }
            Ok(())
        }),
        on_set: Box::new(move |name, value| {
            if name == "use_sim_time" {
                return Ok(());
            }
            let mut c = shared.lock().unwrap_or_else(|e| e.into_inner());
            let next = params::apply(&c, name, value)?;
            if next != *c {
                *c = next;
                changed.store(true, Ordering::Relaxed);
                tracing::info!("parameter {name} set to {value:?}");
            }
            Ok(())
        }),
    }
}

/// Runs the mission node in `mode` until `stop` is set; in auto mode it returns when its
/// mission ends. `camera`: the camera file's model, else the first `camera_info`'s. `web`: the
/// browser's page to serve the operator on (assist mode).
pub fn run(
    mode: MissionMode,
    config: &NodeConfig,
    args: &RosArgs,
    stack: &StackConfig,
    camera: Option<CameraModel>,
    web: Option<&rung_web::WebFront>,
    stop: &AtomicBool,
) -> Result<MissionOutcome, NodeError> {
    let name = match mode {
        MissionMode::Auto => "rung_auto",
        MissionMode::Assist => "rung_assist",
    };
    let mut args = args.clone();
    let node_name = args.node_name.clone().unwrap_or_else(|| name.to_string());
    let config = args.configure(config, &node_name)?;
    let shared = Arc::new(Mutex::new(config.clone()));
    let changed = Arc::new(AtomicBool::new(false));
    let mut bus =
        Bus::with_parameters(name, &config.qos, &args, Some(parameters(&config, shared.clone(), changed.clone())))?;
    let io = Io::new(&mut bus, &config)?;
    let t = &config.topics;
    let arm = ArmController::new(&mut bus, &t.follow_joint_trajectory)?;
    let executor = Executor::new(arm, bus.publisher::<Twist>(&t.cmd_vel, TopicKind::Command)?, &t.cmd_vel);
    bus.start_spinner()?;
    let camera = match camera {
        Some(c) => c,
        None => {
            tracing::info!("{name}: waiting for the camera's intrinsics on {}", t.camera_info);
            let mut warned = bus.now_ns();
            loop {
                if stop.load(Ordering::Relaxed) {
                    executor.stop_base();
                    return Ok(MissionOutcome::Stopped);
                }
                if let Some(info) = drain(&io.info, &t.camera_info).pop() {
                    match CameraModel::from_camera_info(&info) {
                        Ok(c) => break c,
                        Err(e) => tracing::warn!("{name}: rejected camera_info: {e}"),
                    }
                }
                if (bus.now_ns() - warned) as f64 * 1e-9 > config.control.frame_timeout_s {
                    tracing::warn!("{name}: no camera_info yet on {}; is the camera driver running?", t.camera_info);
                    warned = bus.now_ns();
                }
                thread::sleep(Duration::from_millis(5));
            }
        }
    };
    tracing::info!(
        "{name}: camera {}x{}, fx {:.1} fy {:.1} cx {:.1} cy {:.1}, distortion {} {:?}",
        camera.width,
        camera.height,
        camera.fx,
        camera.fy,
        camera.cx,
        camera.cy,
        camera.distortion_model,
        camera.distortion
    );
    let robot_stack = RobotStack::new(&camera, stack).map_err(|e| NodeError::Stack(e.to_string()))?;
    let mut node = Node::new(name, mode, config, &robot_stack, camera, io, executor, bus);
    node.parameters = Some((shared, changed));
    node.web = web.map(|front| WebPage::new(front, &robot_stack));
    node.run(stop)
}

/// What the node counts for `/diagnostics`.
#[derive(Debug, Default)]
struct Counters {
    colour: usize,
    depth: usize,
    odom: usize,
    frames_to_mission: usize,
    latency_sum_s: f64,
    since_ns: i64,
    last_refusal: Option<String>,
}

/// The camera's pose in odom for an image of `frame_id` stamped `stamp_ns`, at the instant the
/// image shows (the stamp less the camera's image delay): TF when it carries the odom frame (or
/// must), else odometry with the URDF's mount.
fn camera_pose(
    tf: &TfBuffer,
    robot: &RobotInput,
    stack: &RobotStack,
    config: &NodeConfig,
    frame_id: &str,
    stamp_ns: i64,
) -> Result<Isometry3<f64>, String> {
    let frames = &config.frames;
    let frame = if frame_id.is_empty() { frames.camera_optical.as_str() } else { frame_id };
    let stamp_ns = stack.image_instant_ns(stamp_ns);
    let use_tf = match frames.camera_pose {
        CameraPoseSource::Tf => true,
        CameraPoseSource::Odometry => false,
        CameraPoseSource::Auto => tf.knows(&frames.odom),
    };
    if use_tf {
        return match tf.lookup(&frames.odom, frame, stamp_ns) {
            Lookup::Found(p) => Ok(p),
            Lookup::NotYet(why) | Lookup::Unavailable(why) => Err(format!("TF {} -> {frame}: {why}", frames.odom)),
        };
    }
    robot
        .camera_odom_at(stamp_ns, stack)
        .ok_or_else(|| format!("/odom does not reach the stamp (is {} published?)", config.topics.odom))
}

/// A mission node's state between loop passes.
struct Node<'a> {
    name: &'static str,
    mode: MissionMode,
    config: NodeConfig,
    stack: &'a RobotStack,
    camera: CameraInput,
    camera_model: CameraModel,
    robot: RobotInput,
    tf: TfBuffer,
    io: Io,
    bus: Bus,
    executor: Executor,
    mission: Option<Mission<'a>>,
    published_start: bool,
    /// Since when the robot has stood still (ns): frames from then on measure it at rest.
    still_since_ns: i64,
    /// Events to give the mission on the next pass (frames already at hand for a measurement).
    queued: Vec<Event>,
    /// The hook goal being served, and whether it stands for the operator's go-ahead.
    hook_goal: bool,
    phase: String,
    counters: Counters,
    parameters: Option<(Arc<Mutex<NodeConfig>>, Arc<AtomicBool>)>,
    /// The browser's page, when served.
    web: Option<WebPage<'a>>,
}

impl<'a> Node<'a> {
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &'static str,
        mode: MissionMode,
        config: NodeConfig,
        stack: &'a RobotStack,
        camera_model: CameraModel,
        io: Io,
        executor: Executor,
        bus: Bus,
    ) -> Self {
        let now = bus.now_ns();
        Node {
            name,
            mode,
            camera: CameraInput::new(camera_model.clone(), config.window.clone()),
            tf: TfBuffer::new(config.control.tf_cache_s),
            config,
            stack,
            camera_model,
            robot: RobotInput::default(),
            io,
            bus,
            executor,
            mission: None,
            published_start: false,
            still_since_ns: now,
            queued: Vec::new(),
            hook_goal: false,
            phase: "idle".into(),
            counters: Counters { since_ns: now, ..Default::default() },
            parameters: None,
            web: None,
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
        if let Some(web) = self.web.as_mut() {
            web.begun();
        }
        command
    }

    fn event(&mut self, event: Event) -> Option<Command> {
        self.mission.as_mut()?.handle(event)
    }

    fn run(mut self, stop: &AtomicBool) -> Result<MissionOutcome, NodeError> {
        let names = self.stack.joint_names();
        let mut last_frame_ns = self.bus.now_ns();
        let mut warned_ns = last_frame_ns;
        let mut diagnosed_ns = last_frame_ns;
        {
            let t = &self.config.topics;
            match self.mode {
                MissionMode::Auto if self.config.control.auto_start && self.config.auth.motion_allowed() => {
                    tracing::info!("{}: waiting for frames and the robot's state", self.name)
                }
                MissionMode::Auto => {
                    tracing::info!("{}: waiting for a goal on the hook action {}", self.name, t.hook_action)
                }
                MissionMode::Assist => tracing::info!(
                    "{}: waiting for a click on {} or a pixel on {}; true on {} (or a goal on {}) confirms a plan, false (or a cancel) stops",
                    self.name,
                    t.clicked_point,
                    t.pixel,
                    t.confirm,
                    t.hook_action
                ),
            }
        }
        match (self.config.auth.dds_security, self.config.auth.allow_unauthenticated) {
            (true, _) => tracing::info!("{}: DDS Security on: only authenticated, permitted participants reach it", self.name),
            (false, false) => tracing::warn!(
                "{}: DDS Security is not enabled: any participant on the domain could send goals, confirmations and clicks, so motion commands (true on {}, goals on {}{}) are refused; start it with --allow-unauthenticated on a network you trust",
                self.name,
                self.config.topics.confirm,
                self.config.topics.hook_action,
                if self.mode == MissionMode::Auto && self.config.control.auto_start { ", the auto start" } else { "" }
            ),
            (false, true) => tracing::warn!(
                "{}: DDS Security is not enabled; --allow-unauthenticated: motion commands from any participant on the domain are taken",
                self.name
            ),
        }
        let mut command: Option<Command> = None;
        while !stop.load(Ordering::Relaxed) {
            let now = self.bus.now_ns();
            crate::drops::flush_dropped();
            self.refresh_parameters();
            // The auto mode's own start is a motion command too (a parameter may change it).
            let auto_start = self.config.control.auto_start && self.config.auth.motion_allowed();
            let t = self.config.topics.clone();
            let mut robot_changed = false;
            for o in drain(&self.io.odom, &t.odom) {
                let pose = convert::odometry_pose(&o);
                if let Some(why) = crate::drops::absurd_stamp(&o.header.stamp, now) {
                    crate::drops::dropped(&t.odom, "a stamp that is not a time", &why);
                    continue;
                }
                if ![pose.x, pose.y, pose.theta].iter().all(|v| v.is_finite()) {
                    let p = &o.pose.pose.position;
                    let detail = format!("position {} {} {}, heading {}", p.x, p.y, p.z, pose.theta);
                    crate::drops::dropped(&t.odom, "a pose that is not finite", &detail);
                    continue;
                }
                self.robot.on_odom(&o.header.stamp, pose, self.stack);
                self.counters.odom += 1;
                robot_changed = true;
            }
            if let Some(j) = drain(&self.io.joints, &t.joint_states).pop() {
                match convert::joint_positions(&j, &names) {
                    Some(q) if !q.iter().all(|v| v.is_finite()) => {
                        crate::drops::dropped(&t.joint_states, "joint positions that are not finite", &format!("{q:?}"))
                    }
                    q => {
                        self.robot.arm = q.or(self.robot.arm.take());
                        robot_changed = true;
                    }
                }
            }
            for msg in drain(&self.io.tf_static, &t.tf_static) {
                self.tf.insert(&msg, true);
            }
            for msg in drain(&self.io.tf, &t.tf) {
                self.tf.insert(&msg, false);
            }
            if let Some(info) = drain(&self.io.info, &t.camera_info).pop() {
                self.check_camera_info(&info);
            }
            for image in drain(&self.io.color, &t.color_image) {
                self.counters.colour += 1;
                self.camera.on_color(&image, now);
            }
            for image in drain(&self.io.depth, &t.depth_image) {
                self.counters.depth += 1;
                if self.camera.on_depth(&image, now) {
                    last_frame_ns = now;
                }
            }
            let mut events: Vec<Event> = std::mem::take(&mut self.queued);
            if robot_changed {
                if let Some(s) = self.robot.snapshot() {
                    events.push(Event::Robot(s));
                }
            }
            let (tf, robot, stack, config) = (&self.tf, &self.robot, self.stack, &self.config);
            let frames = self.camera.ready(now, |frame, stamp| camera_pose(tf, robot, stack, config, frame, stamp));
            for f in &frames {
                self.counters.frames_to_mission += 1;
                self.counters.latency_sum_s += (now - f.stamp_ns) as f64 * 1e-9;
            }
            let newest = frames.last().cloned();
            events.extend(frames.into_iter().map(Event::Frame));
            // The operator (assist): true on confirm goes ahead, false cancels.
            if self.mode == MissionMode::Assist {
                for c in drain(&self.io.confirm, &t.confirm) {
                    if c.data && !self.config.auth.motion_allowed() {
                        crate::drops::dropped(
                            &t.confirm,
                            "a motion command from an unauthenticated participant",
                            "DDS Security is not enabled; start the node with --allow-unauthenticated to take it",
                        );
                        continue;
                    }
                    events.push(if c.data { Event::Confirm } else { Event::Cancel });
                }
            }
            // The hook action: a goal starts a mission, a cancel stops it.
            let mut started: Option<TargetChoice> = None;
            for e in self.io.hook.poll(self.bus.now()) {
                match e {
                    ServerEvent::Goal(_) if !self.config.auth.motion_allowed() => {
                        crate::drops::dropped(
                            &t.hook_action,
                            "a motion command from an unauthenticated participant",
                            "DDS Security is not enabled; start the node with --allow-unauthenticated to take it",
                        );
                        let result = HookResult {
                            success: false,
                            reason: "unauthenticated".into(),
                            detail: "DDS Security is not enabled and the node was not started with --allow-unauthenticated: it takes no motion command".into(),
                            ..Default::default()
                        };
                        self.io.hook.finish(GoalStatusEnum::Aborted, result);
                    }
                    ServerEvent::Goal(g) => {
                        let target = if g.goal.use_pixel {
                            TargetChoice::Pixel(g.goal.u, g.goal.v)
                        } else {
                            TargetChoice::Detected
                        };
                        tracing::info!("{}: a hook goal for {target:?}", self.name);
                        if self.mission.as_ref().is_some_and(|m| m.is_moving()) {
                            self.executor.stop();
                        }
                        started = Some(target);
                    }
                    ServerEvent::Cancel => {
                        tracing::info!("{}: the hook goal was cancelled", self.name);
                        events.push(Event::Cancel);
                    }
                }
            }
            for event in events {
                if let Some(c) = self.event(event) {
                    command = Some(c);
                }
            }
            if let (Some(web), Some(frame)) = (self.web.as_mut(), &newest) {
                web.frame(frame, self.mission.as_ref());
            }
            command = self.on_page(now).or(command);
            let pointing = drain(&self.io.click, &t.clicked_point)
                .iter()
                .map(Pointing::clicked)
                .chain(drain(&self.io.pixel, &t.pixel).iter().map(Pointing::pixel))
                .last();
            if let Some(target) = started {
                self.hook_goal = true;
                command = self.begin(target);
            } else {
                match (self.mode, pointing) {
                    (MissionMode::Assist, Some(p)) => {
                        self.hook_goal = false;
                        command = self.on_pointing(&p, now).or(command);
                    }
                    (MissionMode::Auto, _)
                        if auto_start
                            && self.mission.is_none()
                            && self.robot.snapshot().is_some()
                            && self.camera.newest(now).is_some() =>
                    {
                        command = self.begin(TargetChoice::Detected)
                    }
                    _ => {}
                }
            }
            if let Some(c) = command.take() {
                command = self.carry_out(c, now);
            }
            // A motion confirmed from the page goes on only under its permit.
            if let Some(web) = self.web.as_mut() {
                let permit = web.permit();
                if web.confirmed_here && self.executor.is_busy() && !permit.is_granted() {
                    web.message =
                        format!("stopped: {permit}; the base has a zero twist and the arm's goal is cancelled");
                    tracing::warn!("{}: {}", self.name, web.message);
                    self.executor.stop();
                    self.still_since_ns = now;
                    command = self.event(Event::Cancel).or(command);
                }
            }
            // A camera silent on the approach stops the base.
            if self.executor.is_driving() && (now - last_frame_ns) as f64 * 1e-9 > self.config.control.frame_timeout_s {
                self.executor.stop();
                self.still_since_ns = now;
                command = self.event(Event::MotionFailed(format!(
                    "no depth frame for {:.1} s on the approach: the camera stopped",
                    (now - last_frame_ns) as f64 * 1e-9
                )));
            }
            // The motion under way.
            let progress = self.executor.tick(&self.robot, &self.config.control, now);
            if matches!(progress, Progress::Done | Progress::Failed(_)) {
                self.still_since_ns = now;
            }
            match progress {
                Progress::Done => {
                    if let Some(s) = self.robot.snapshot() {
                        self.event(Event::Robot(s));
                    }
                    command = self.event(Event::MotionDone).or(command);
                }
                Progress::Failed(why) => {
                    tracing::warn!("{}: {why}", self.name);
                    command = self.event(Event::MotionFailed(why)).or(command);
                }
                Progress::Idle | Progress::Running => {}
            }
            if let Some(c) = command.take() {
                command = self.carry_out(c, now);
            }
            self.publish_start();
            if let Some(ending) = self.mission.as_ref().and_then(|m| m.ending()) {
                let outcome = MissionOutcome::from(ending);
                tracing::info!("{}: mission over: {outcome:?}", self.name);
                self.executor.stop();
                self.finish_goal(&outcome);
                if let MissionOutcome::Refused { detail, .. } = &outcome {
                    self.counters.last_refusal = Some(detail.clone());
                }
                self.phase = "idle".into();
                if let (Some(web), Some(mission)) = (self.web.as_mut(), self.mission.as_ref()) {
                    let base = self.robot.snapshot().map_or(rung_robot::Pose2::new(0.0, 0.0, 0.0), |s| s.base_odom);
                    web.ended(mission, &base);
                }
                self.mission = None;
                if self.mode == MissionMode::Auto && auto_start {
                    return Ok(outcome);
                }
            }
            let waiting = self.mission.is_some() || (self.mode == MissionMode::Auto && auto_start);
            if waiting
                && (now - last_frame_ns) as f64 * 1e-9 > self.config.control.frame_timeout_s
                && (now - warned_ns) as f64 * 1e-9 > self.config.control.frame_timeout_s
            {
                tracing::warn!(
                    "{}: no depth frame for {:.1} s; waiting for {}",
                    self.name,
                    (now - last_frame_ns) as f64 * 1e-9,
                    t.depth_image
                );
                warned_ns = now;
            }
            if let Some(web) = self.web.as_mut() {
                let base = self.robot.snapshot().map_or(rung_robot::Pose2::new(0.0, 0.0, 0.0), |s| s.base_odom);
                let progress = self.executor.progress(now);
                web.publish(self.mission.as_ref(), progress, &base, self.executor.twist(), now);
            }
            if (now - diagnosed_ns) as f64 * 1e-9 >= 1.0 {
                self.diagnose(now);
                diagnosed_ns = now;
            }
            thread::sleep(Duration::from_millis(1));
        }
        tracing::info!("{}: stopping: zero twist, arm goal cancelled", self.name);
        self.executor.stop();
        self.finish_goal(&MissionOutcome::Stopped);
        // The process may end right after: repeat the zero twist for a few control periods so
        // that it reaches the base before the writer goes.
        for _ in 0..5 {
            thread::sleep(Duration::from_secs_f64(1.0 / self.config.control.rate_hz));
            self.executor.stop_base();
        }
        Ok(MissionOutcome::Stopped)
    }

    /// The page's requests: a click starts a mission at its pixel (unless the robot moves), a
    /// confirmation goes to the mission, a stop stops the robot and the mission.
    fn on_page(&mut self, now: i64) -> Option<Command> {
        let requests = self.web.as_ref().map(|w| w.requests()).unwrap_or_default();
        let mut command = None;
        for request in requests {
            match request {
                OperatorRequest::Click { u, v } => {
                    if self.mission.as_ref().is_some_and(|m| m.is_moving()) {
                        if let Some(web) = self.web.as_mut() {
                            web.message = "the robot moves: press Stop before pointing at another rung".into();
                        }
                        continue;
                    }
                    self.hook_goal = false;
                    tracing::info!("{}: the page points at pixel ({u:.1}, {v:.1})", self.name);
                    command = self.begin(TargetChoice::Pixel(u, v));
                    if let Some(web) = self.web.as_mut() {
                        web.message = format!("measuring the rung at pixel ({u:.0}, {v:.0})");
                    }
                }
                OperatorRequest::Confirm => {
                    if let Some(web) = self.web.as_mut() {
                        web.confirmed_here = true;
                        web.message = "confirmed: the robot moves while the deadman is held".into();
                    }
                    command = self.event(Event::Confirm).or(command);
                }
                OperatorRequest::Stop => {
                    tracing::info!("{}: stopped from the page", self.name);
                    self.executor.stop();
                    self.still_since_ns = now;
                    if let Some(web) = self.web.as_mut() {
                        web.message = "stopped by the operator".into();
                    }
                    command = self.event(Event::Cancel).or(command);
                }
            }
        }
        command
    }

    /// Takes parameters changed through the parameter services.
    fn refresh_parameters(&mut self) {
        let Some((shared, changed)) = &self.parameters else { return };
        if changed.swap(false, Ordering::Relaxed) {
            // Who may command motion is no parameter: it stays as the node started.
            let auth = self.config.auth;
            self.config = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
            self.config.auth = auth;
            self.camera.set_settings(self.config.window.clone());
        }
    }

    /// Ends the hook goal being served, if any, with `outcome`.
    fn finish_goal(&mut self, outcome: &MissionOutcome) {
        if self.io.hook.current().is_none() {
            return;
        }
        let estimate = self.estimate_in_odom();
        let (status, result) = match outcome {
            MissionOutcome::Hooked => {
                (GoalStatusEnum::Succeeded, HookResult { success: true, estimate, ..Default::default() })
            }
            MissionOutcome::Refused { reason, detail } => (
                GoalStatusEnum::Aborted,
                HookResult { success: false, reason: reason.to_string(), detail: detail.clone(), estimate },
            ),
            MissionOutcome::Stopped => (
                GoalStatusEnum::Canceled,
                HookResult {
                    success: false,
                    reason: "cancelled".into(),
                    detail: "the robot was stopped".into(),
                    estimate,
                },
            ),
        };
        self.io.hook.finish(status, result);
        self.hook_goal = false;
    }

    /// The mission's latest estimate as a message in odom.
    fn estimate_in_odom(&self) -> rung_msgs::RungEstimate {
        let Some(m) = self.mission.as_ref() else { return Default::default() };
        let (Some(e), Some(start)) = (m.estimate(), m.record().start.as_ref()) else { return Default::default() };
        estimate_msg(
            e,
            &start.fusion,
            &Isometry3::identity(),
            convert::header(self.bus.now(), &self.config.frames.odom),
            start.frames,
        )
    }

    /// Publishes the phase and the estimate as the hook goal's feedback.
    fn feedback(&mut self, phase: &str) {
        self.phase = phase.into();
        if self.io.hook.current().is_some() {
            let estimate = self.estimate_in_odom();
            self.io.hook.feedback(HookFeedback { phase: phase.into(), estimate });
        }
    }

    /// Warns when the driver's intrinsics differ from the stack's camera.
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
    fn on_pointing(&mut self, pointing: &Pointing, now: i64) -> Option<Command> {
        if self.mission.as_ref().is_some_and(|m| m.is_moving()) {
            tracing::warn!(
                "{}: ignored a click while the robot moves; publish false on the confirm topic to stop",
                self.name
            );
            return None;
        }
        let Some(frame) = self.camera.newest(now) else {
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
                tracing::warn!("{}: ignored {e}", self.name);
                None
            }
        }
    }

    /// Carries out `command`; the mission's next command when carrying it out gave one at once.
    fn carry_out(&mut self, command: Command, now: i64) -> Option<Command> {
        let header = convert::header(self.bus.now(), &self.config.frames.odom);
        match command {
            Command::Measure { frames, look } => {
                if self.executor.is_busy() {
                    self.executor.stop();
                    self.still_since_ns = now;
                }
                // The frames already seen at rest count: an operator's click is answered at once.
                let at_hand = self.camera.recent_since(self.still_since_ns, now);
                tracing::info!(
                    "{}: measuring at rest in {frames} frames ({look:?}; {} at hand)",
                    self.name,
                    at_hand.len().min(frames)
                );
                self.queued.extend(at_hand.into_iter().rev().take(frames).rev().map(Event::Frame));
                self.feedback("measuring");
                None
            }
            Command::Confirm { plan, motion } => {
                if let Some(start) = self.mission.as_ref().and_then(|m| m.record().start.as_ref()) {
                    send(&self.io.markers, &self.config.topics.markers, markers(start, Some(&plan), &header));
                }
                if self.hook_goal {
                    tracing::info!("{}: {motion:?} planned; the hook goal confirms it", self.name);
                    return self.event(Event::Confirm);
                }
                tracing::info!(
                    "{}: {motion:?} planned ({:.1} s of motion); publish true on {} to execute it, false to cancel",
                    self.name,
                    plan.timings.total_s,
                    self.config.topics.confirm
                );
                self.feedback("waiting for confirmation");
                None
            }
            Command::Drive { plan, .. } => {
                if let Some(start) = self.mission.as_ref().and_then(|m| m.record().start.as_ref()) {
                    send(&self.io.markers, &self.config.topics.markers, markers(start, Some(&plan), &header));
                }
                self.executor.drive(&plan, now);
                self.feedback(rung_plan::Phase::BasePath.name());
                None
            }
            Command::Arm { plan, phase } => {
                self.feedback(phase.name());
                match self.executor.arm(&plan, phase, &self.config.control, now) {
                    Progress::Failed(why) => self.event(Event::MotionFailed(why)),
                    _ => None,
                }
            }
            Command::Finish => {
                self.executor.stop();
                None
            }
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

    /// `/diagnostics`: the inputs' rates, the frames' latency, the phase, the last refusal.
    fn diagnose(&mut self, now: i64) {
        let c = &mut self.counters;
        let span = ((now - c.since_ns) as f64 * 1e-9).max(1e-3);
        let rate = |n: usize| format!("{:.1}", n as f64 / span);
        let latency_ms =
            if c.frames_to_mission > 0 { 1e3 * c.latency_sum_s / c.frames_to_mission as f64 } else { f64::NAN };
        let t = &self.config.topics;
        let stale = c.depth == 0;
        let values = vec![
            KeyValue { key: format!("{} rate (Hz)", t.color_image), value: rate(c.colour) },
            KeyValue { key: format!("{} rate (Hz)", t.depth_image), value: rate(c.depth) },
            KeyValue { key: format!("{} rate (Hz)", t.odom), value: rate(c.odom) },
            KeyValue { key: "frames to the mission (Hz)".into(), value: rate(c.frames_to_mission) },
            KeyValue { key: "stamp to mission latency (ms)".into(), value: format!("{latency_ms:.1}") },
            KeyValue { key: "phase".into(), value: self.phase.clone() },
            KeyValue { key: "last refusal".into(), value: c.last_refusal.clone().unwrap_or_default() },
        ];
        let status = DiagnosticStatus {
            level: if stale { DiagnosticStatus::WARN } else { DiagnosticStatus::OK },
            name: format!("{}: mission", self.name),
            message: if stale { "no depth frames".into() } else { format!("{}, inputs flowing", self.phase) },
            hardware_id: String::new(),
            values,
        };
        let header = convert::header(self.bus.now(), "");
        send(&self.io.diagnostics, &t.diagnostics, DiagnosticArray { header, status: vec![status] });
        *c = Counters { since_ns: now, last_refusal: c.last_refusal.take(), ..Default::default() };
    }
}
