//! `rung node --mode auto`: the autonomous hook. The node waits for a window of frames at
//! rest (and `/odom`, `/joint_states`), detects the target rung in each (the detector on the
//! depth), fuses the estimate, publishes it with markers, plans, and executes the plan: the
//! base path as `/cmd_vel` on `/odom` (the arm stowed), the arm to pre-insert, insertion and lift. A camera
//! that stops publishing only makes it wait (and say so); it never blocks the loop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use rung_msgs::geometry_msgs::Twist;
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_msgs::visualization_msgs::MarkerArray;
use rung_plan::PlanRequest;
use rung_sim::TrialRunner;

use crate::bus::{drain, send, Bus, TopicKind};
use crate::config::{NodeConfig, RosArgs};
use crate::exec::{Execution, Outputs, Progress};
use crate::measure;
use crate::perceive::{estimate_msg, CameraInput, RobotInput};
use crate::{convert, NodeError};

/// How the autonomous hook ended.
#[derive(Debug, Clone, PartialEq)]
pub enum AutoOutcome {
    /// The plan was executed to the end of the lift.
    Executed,
    /// It stopped: why.
    Failed(String),
    /// `stop` was set first.
    Stopped,
}

/// Runs the autonomous hook once; returns when it is executed, has failed, or `stop` is set.
pub fn run(
    config: &NodeConfig,
    args: &RosArgs,
    stack: &TrialRunner,
    stop: &AtomicBool,
) -> Result<AutoOutcome, NodeError> {
    let mut bus = Bus::new("rung_auto", &config.qos, args)?;
    let t = &config.topics;
    let color_sub = bus.subscription::<Image>(&t.color_image, TopicKind::Sensor)?;
    let depth_sub = bus.subscription::<Image>(&t.depth_image, TopicKind::Sensor)?;
    let info_sub = bus.subscription::<CameraInfo>(&t.camera_info, TopicKind::Sensor)?;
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
    let mut execution: Option<Execution> = None;
    let mut last_frame = Instant::now();
    let mut warned_at = Instant::now();
    let needed = stack.config.perception.frames_at_start.min(config.window.frames).max(1);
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
            if camera.on_depth(&image, robot.camera_odom(stack)) {
                last_frame = Instant::now();
            }
        }
        camera.pair_late_colors();
        if let Some(e) = &mut execution {
            match e.tick(&robot, &outputs, &config.control) {
                Progress::Running => {}
                Progress::Done => return Ok(AutoOutcome::Executed),
                Progress::Failed(why) => {
                    send(&cmd_pub, &t.cmd_vel, Twist::default());
                    return Ok(AutoOutcome::Failed(why));
                }
            }
        } else {
            if last_frame.elapsed().as_secs_f64() > config.control.frame_timeout_s
                && warned_at.elapsed().as_secs_f64() > config.control.frame_timeout_s
            {
                tracing::warn!(
                    "auto: no depth frame for {:.1} s; waiting for {}",
                    last_frame.elapsed().as_secs_f64(),
                    t.depth_image
                );
                warned_at = Instant::now();
            }
            let ready = robot.odom.is_some() && robot.arm.is_some();
            let frames: Vec<_> = camera.fresh().into_iter().filter(|f| f.color.is_some()).cloned().collect();
            if ready && frames.len() >= needed {
                let refs: Vec<_> = frames.iter().rev().take(needed).rev().collect();
                let (m, candidates) = match measure::detected(stack, &refs, None) {
                    Ok(found) => found,
                    Err(e) => {
                        tracing::warn!("auto: {e}; trying the next frames");
                        camera.clear();
                        continue;
                    }
                };
                let header = convert::header(m.stamp, &config.frames.camera_optical);
                send(
                    &estimate_pub,
                    &t.estimate,
                    estimate_msg(&m.estimate, &m.fusion, &m.camera_odom, header, m.frames),
                );
                tracing::info!(
                    "auto: rung of {:.1} mm at {:.3?}",
                    m.estimate.diameter_m * 1e3,
                    m.estimate.centre.coords.as_slice()
                );
                let newest = refs.last().expect("frames");
                let request = PlanRequest {
                    estimate: m.estimate.clone(),
                    base: robot.odom.expect("ready"),
                    arm: robot.arm.clone().expect("ready"),
                    obstacles: stack.planner_obstacles(
                        &newest.depth,
                        &newest.camera_odom,
                        &candidates,
                        &m.estimate.centre,
                    ),
                };
                let plan = match stack.planner.plan(&request) {
                    Ok(p) => p,
                    Err(e) => return Ok(AutoOutcome::Failed(format!("no hook plan: {e}"))),
                };
                send(
                    &markers_pub,
                    &t.markers,
                    measure::markers(&m, Some(&plan), &convert::header(m.stamp, &config.frames.odom)),
                );
                tracing::info!("auto: plan of {:.1} s; executing", plan.timings.total_s);
                execution = Some(Execution::of(&plan));
            }
        }
        thread::sleep(Duration::from_millis(1));
    }
    send(&cmd_pub, &t.cmd_vel, Twist::default());
    Ok(AutoOutcome::Stopped)
}
