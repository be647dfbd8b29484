//! `rung node --mode assist`: teleop assist. The operator points at a rung, with RViz's
//! "Publish Point" on `/clicked_point` (any of the odom, base or optical frames) or a pixel on
//! `topics.pixel`; the node estimates the diameter over the window of the newest frames at that
//! point's pixel in each, publishes the estimate and markers (sphere, rung and axis, edges),
//! plans the hook and shows the planned claw poses. It moves only after a `true` on
//! `topics.confirm` (`std_msgs/Bool`), executing the plan shown last.

use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::Duration;

use rung_msgs::geometry_msgs::{PointStamped, Twist};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::Bool;
use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_msgs::visualization_msgs::MarkerArray;
use rung_plan::{HookPlan, PlanRequest};
use rung_sim::TrialRunner;

use crate::bus::{drain, send, Bus, TopicKind};
use crate::config::{NodeConfig, RosArgs};
use crate::exec::{Execution, Outputs, Progress};
use crate::measure;
use crate::perceive::{estimate_msg, CameraInput, Pointing, RobotInput};
use crate::{convert, NodeError};

/// Runs teleop assist until `stop` is set.
pub fn run(config: &NodeConfig, args: &RosArgs, stack: &TrialRunner, stop: &AtomicBool) -> Result<(), NodeError> {
    let mut bus = Bus::new("rung_assist", &config.qos, args)?;
    let t = &config.topics;
    let color_sub = bus.subscription::<Image>(&t.color_image, TopicKind::Sensor)?;
    let depth_sub = bus.subscription::<Image>(&t.depth_image, TopicKind::Sensor)?;
    let info_sub = bus.subscription::<CameraInfo>(&t.camera_info, TopicKind::Sensor)?;
    let click_sub = bus.subscription::<PointStamped>(&t.clicked_point, TopicKind::Command)?;
    let pixel_sub = bus.subscription::<PointStamped>(&t.pixel, TopicKind::Command)?;
    let confirm_sub = bus.subscription::<Bool>(&t.confirm, TopicKind::Command)?;
    let odom_sub = bus.subscription::<Odometry>(&t.odom, TopicKind::Command)?;
    let joints_sub = bus.subscription::<JointState>(&t.joint_states, TopicKind::Command)?;
    let estimate_pub = bus.publisher::<rung_msgs::RungEstimate>(&t.estimate, TopicKind::Command)?;
    let markers_pub = bus.publisher::<MarkerArray>(&t.markers, TopicKind::Command)?;
    let cmd_pub = bus.publisher::<Twist>(&t.cmd_vel, TopicKind::Command)?;
    let traj_pub = bus.publisher::<JointTrajectory>(&t.joint_trajectory, TopicKind::Command)?;
    let outputs = Outputs {
        cmd_vel: &cmd_pub,
        cmd_vel_topic: &t.cmd_vel,
        trajectory: &traj_pub,
        trajectory_topic: &t.joint_trajectory,
    };
    let names: Vec<String> = stack.planner.chain().joints().iter().map(|j| j.name.clone()).collect();
    let mut camera = CameraInput::new(stack.sensor.camera_model(), config.window.clone());
    let mut robot = RobotInput::default();
    let mut plan: Option<HookPlan> = None;
    let mut execution: Option<Execution> = None;
    tracing::info!("assist: waiting for a click on {} or a pixel on {}", t.clicked_point, t.pixel);
    while !stop.load(Ordering::Relaxed) {
        if let Some(o) = drain(&odom_sub, &t.odom).pop() {
            robot.odom = Some(convert::odometry_pose(&o));
        }
        if let Some(j) = drain(&joints_sub, &t.joint_states).pop() {
            robot.arm = convert::joint_positions(&j, &names).or(robot.arm.take());
        }
        if let Some(info) = drain(&info_sub, &t.camera_info).pop() {
            camera.on_camera_info(&info);
        }
        for image in drain(&color_sub, &t.color_image) {
            camera.on_color(&image);
        }
        for image in drain(&depth_sub, &t.depth_image) {
            camera.on_depth(&image, robot.camera_odom(stack));
        }
        camera.pair_late_colors();
        let clicks: Vec<Pointing> = drain(&click_sub, &t.clicked_point).iter().map(Pointing::clicked).collect();
        let pixels = drain(&pixel_sub, &t.pixel).iter().map(Pointing::pixel).collect::<Vec<_>>();
        if let Some(pointing) = clicks.into_iter().chain(pixels).last() {
            if execution.is_some() {
                tracing::warn!("assist: ignored a click while a plan executes");
            } else {
                plan = answer(config, stack, &mut camera, &robot, &pointing, &estimate_pub, &markers_pub);
            }
        }
        if drain(&confirm_sub, &t.confirm).iter().any(|b| b.data) {
            match (&plan, &execution) {
                (_, Some(_)) => tracing::warn!("assist: already executing"),
                (None, None) => tracing::warn!("assist: confirmed, but no plan is shown: click a rung first"),
                (Some(p), None) => {
                    tracing::info!("assist: confirmed; executing the plan");
                    execution = Some(Execution::of(p));
                }
            }
        }
        if let Some(e) = &mut execution {
            match e.tick(&robot, &outputs, &config.control) {
                Progress::Running => {}
                Progress::Done => {
                    tracing::info!("assist: hook executed");
                    execution = None;
                    plan = None;
                }
                Progress::Failed(why) => {
                    tracing::warn!("assist: execution stopped: {why}");
                    send(&cmd_pub, &t.cmd_vel, Twist::default());
                    execution = None;
                    plan = None;
                }
            }
        }
        thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}

/// Estimates at the pointing, publishes the estimate and markers, and returns the plan (if
/// one was found) for a later confirmation.
fn answer(
    config: &NodeConfig,
    stack: &TrialRunner,
    camera: &mut CameraInput,
    robot: &RobotInput,
    pointing: &Pointing,
    estimate_pub: &ros2_client::Publisher<rung_msgs::RungEstimate>,
    markers_pub: &ros2_client::Publisher<MarkerArray>,
) -> Option<HookPlan> {
    let t = &config.topics;
    let model = camera.camera().clone();
    let frames = camera.fresh();
    if frames.is_empty() {
        tracing::warn!(
            "assist: no camera frames in the last {:.1} s; is the camera publishing?",
            config.window.max_age_s
        );
        return None;
    }
    let mut used = Vec::new();
    let mut pixels = Vec::new();
    for f in &frames {
        match pointing.pixel_in(f, &model, &config.frames, &stack.camera_in_base) {
            Ok(px) => {
                used.push(*f);
                pixels.push(px);
            }
            Err(e) => tracing::warn!("assist: skipped a frame: {e}"),
        }
    }
    let m = match measure::at_pixels(stack, &used, &pixels) {
        Ok(m) => m,
        Err(e) => {
            tracing::warn!("assist: no estimate at {pointing:?}: {e}");
            return None;
        }
    };
    let header = convert::header(m.stamp, &config.frames.camera_optical);
    send(estimate_pub, &t.estimate, estimate_msg(&m.estimate, &m.fusion, &m.camera_odom, header, m.frames));
    tracing::info!("assist: diameter {:.2} mm over {} frames", m.estimate.diameter_m * 1e3, m.frames);
    let newest = used.last().copied();
    let plan = match (robot.odom, &robot.arm, newest) {
        (Some(base), Some(arm), Some(frame)) => {
            let candidates = stack
                .perception
                .sight(&frame_seen(frame), Some(&m.estimate.centre))
                .map(|(d, _)| d.candidates)
                .unwrap_or_default();
            let request = PlanRequest {
                estimate: m.estimate.clone(),
                base,
                arm: arm.clone(),
                obstacles: stack.planner_obstacles(&frame.depth, &frame.camera_odom, &candidates, &m.estimate.centre),
            };
            stack.planner.plan(&request).map_err(|e| tracing::warn!("assist: no hook plan: {e}")).ok()
        }
        _ => {
            tracing::warn!("assist: no plan: /odom or /joint_states has not arrived");
            None
        }
    };
    let header = convert::header(m.stamp, &config.frames.odom);
    send(markers_pub, &t.markers, measure::markers(&m, plan.as_ref(), &header));
    if plan.is_some() {
        tracing::info!("assist: plan shown; publish true on {} to execute it", t.confirm);
    }
    plan
}

/// A window frame as the perception's input (a frame without colour gets a black image).
fn frame_seen(frame: &crate::perceive::RgbdFrame) -> rung_sim::SeenFrame<'_> {
    static BLACK: std::sync::OnceLock<rung_rgbd::ColorImage> = std::sync::OnceLock::new();
    let color = frame.color.as_ref().unwrap_or_else(|| BLACK.get_or_init(|| rung_rgbd::ColorImage::new(1, 1)));
    rung_sim::SeenFrame { depth: &frame.depth, color, camera_odom: frame.camera_odom }
}
