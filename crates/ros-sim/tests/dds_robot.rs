//! The nodes as a ROS 2 robot would use them, over DDS in one process (each test refuses to run
//! outside a private network namespace):
//!
//!     scripts/netns-run.sh cargo test -p rung-ros-sim --test dds_robot -- --ignored --test-threads=1
//!
//! A camera of another size and intrinsics (848x480), TF published late, the parameter
//! services, the hook action's feedback, result and cancel.

mod common;

use std::time::{Duration, Instant};

use common::{config, guard, logged, logs, sim, stack, target, wait_for, Nodes};
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Parameter, ParameterValue, ServiceMapping, ServiceTypeName};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::geometry_msgs::{PointStamped, Twist};
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_msgs::tf2_msgs::TFMessage;
use rung_msgs::{HookFeedback, HookGoal, HookResult, RungEstimate};
use rung_ros::actions::Wire;
use rung_ros::{convert, drain, send, Bus, RosArgs, TopicKind};
use rung_sim::{SensorConfig, Simulator};

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_click_on_an_848x480_camera_gives_the_right_diameter() {
    guard();
    logs();
    let c = config("wide");
    let seed = 3;
    // A RealSense-like colour camera: 848x480, fx 608, its principal point off centre.
    let mut sensor = SensorConfig::default();
    (sensor.camera.width_px, sensor.camera.height_px) = (848, 480);
    (sensor.camera.fx_px, sensor.camera.fy_px, sensor.camera.cx_px, sensor.camera.cy_px) = (608.0, 607.0, 421.3, 243.8);
    let s = stack();
    let wide: &'static Simulator = Box::leak(Box::new(
        Simulator::new(Default::default(), sensor, &s.robot_model, &s.robot, &s.planner.claw).unwrap(),
    ));
    let (world, index, surface) = target(seed);
    let truth = world.rungs[index].diameter_m;
    let mut nodes = Nodes::new();
    nodes.sim_with(&c, wide, seed);
    nodes.assist(&c);
    let mut bus = Bus::new("rung_test_wide", &c.qos, &RosArgs::default()).unwrap();
    let click_pub = bus.publisher::<PointStamped>(&c.topics.clicked_point, TopicKind::Command).unwrap();
    let estimate_sub = bus.subscription::<RungEstimate>(&c.topics.estimate, TopicKind::Command).unwrap();
    let click =
        PointStamped { header: convert::header(convert::now(), &c.frames.odom), point: convert::point_msg(&surface) };
    std::thread::sleep(Duration::from_secs(3));
    let mut clicked_at = Instant::now() - Duration::from_secs(10);
    let estimate = wait_for(Duration::from_secs(60), || {
        if clicked_at.elapsed() > Duration::from_secs(4) {
            send(&click_pub, &c.topics.clicked_point, click.clone());
            clicked_at = Instant::now();
        }
        drain(&estimate_sub, &c.topics.estimate).pop()
    })
    .expect("an estimate within 60 s of clicking");
    let error_mm = (estimate.diameter_m - truth) * 1e3;
    println!(
        "848x480: rung {index}, truth {:.2} mm, estimate {:.2} mm ({error_mm:+.2} mm; {} frames)",
        truth * 1e3,
        estimate.diameter_m * 1e3,
        estimate.frames_fused
    );
    assert!(logged().contains("rung_assist: camera 848x480, fx 608.0"), "the stack was not built for the camera_info");
    assert!(error_mm.abs() < 1.0, "error {error_mm:+.2} mm");
    nodes.stop_within(Duration::from_secs(10));
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_tf_published_100_ms_late_is_waited_for_not_guessed() {
    guard();
    logs();
    let mut c = config("late_tf");
    // TF only: the camera's pose must come from odom -> base_link -> the optical frame.
    c.frames.camera_pose = rung_ros::config::CameraPoseSource::Tf;
    let seed = 3;
    let s = sim();
    let (world, index, surface) = target(seed);
    let truth = &world.rungs[index];
    let robot = s.robot(&world, seed);
    let traced = s.trace(&world, &robot).unwrap();
    let camera = s.camera();
    let mut nodes = Nodes::new();
    nodes.assist(&c);
    let mut bus = Bus::new("rung_test_late_tf", &c.qos, &RosArgs::default()).unwrap();
    let t = &c.topics;
    let color_pub = bus.publisher::<Image>(&t.color_image, TopicKind::Sensor).unwrap();
    let depth_pub = bus.publisher::<Image>(&t.depth_image, TopicKind::Sensor).unwrap();
    let info_pub = bus.publisher::<CameraInfo>(&t.camera_info, TopicKind::Sensor).unwrap();
    let tf_pub = bus.publisher::<TFMessage>(&t.tf, TopicKind::Command).unwrap();
    // /tf_static is latched (transient-local) as ROS 2 publishes it.
    let latched = ros2_client::QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Wait(Duration::from_millis(100)))
        .durability(ros2_client::qos::Durability::TransientLocal)
        .history(ros2_client::qos::History::KeepLast { depth: 100 });
    let tf_static_pub = bus.publisher_with::<TFMessage>(&t.tf_static, latched).unwrap();
    let click_pub = bus.publisher::<PointStamped>(&t.clicked_point, TopicKind::Command).unwrap();
    let estimate_sub = bus.subscription::<RungEstimate>(&t.estimate, TopicKind::Command).unwrap();
    let mount = convert::transform_stamped(
        &s.camera_in_base,
        convert::header(Time::default(), &c.frames.base),
        &c.frames.camera_optical,
    );
    let before = logged().len();
    let stamp = |k: u64| Time { sec: 500 + (k / 10) as i32, nanosec: (k % 10) as u32 * 100_000_000 };
    // Frames at 10 Hz; the odometry's transform for each frame's stamp only 100 ms later.
    let mut k = 0u64;
    let mut pending_tf: Vec<(Instant, Time)> = Vec::new();
    let click = PointStamped { header: convert::header(stamp(0), &c.frames.odom), point: convert::point_msg(&surface) };
    let estimate = wait_for(Duration::from_secs(40), || {
        let frame = traced.sense(seed, k);
        let h = convert::header(stamp(k), &c.frames.camera_optical);
        send(&info_pub, &t.camera_info, convert::camera_info_msg(&camera, h.clone()));
        send(&color_pub, &t.color_image, convert::color_msg(&frame.color, h.clone()));
        send(&depth_pub, &t.depth_image, convert::depth_msg(&frame.depth, h));
        send(&tf_static_pub, &t.tf_static, TFMessage { transforms: vec![mount.clone()] });
        pending_tf.push((Instant::now() + Duration::from_millis(100), stamp(k)));
        std::thread::sleep(Duration::from_millis(100));
        while pending_tf.first().is_some_and(|(due, _)| *due <= Instant::now()) {
            let (_, at) = pending_tf.remove(0);
            let base = convert::transform_stamped(
                &world.start.isometry(),
                convert::header(at, &c.frames.odom),
                &c.frames.base,
            );
            send(&tf_pub, &t.tf, TFMessage { transforms: vec![base] });
        }
        if k % 10 == 5 {
            send(&click_pub, &t.clicked_point, click.clone());
        }
        k += 1;
        drain(&estimate_sub, &t.estimate).pop()
    })
    .expect("an estimate from frames whose TF came 100 ms late");
    let since = &logged()[before..];
    // The estimate is in the optical frame of its newest frame: back to the world through the
    // true camera pose, its centre lies on the true axis.
    let camera_pose = world.start.isometry() * s.camera_in_base;
    let centre = camera_pose * convert::point(&estimate.pose.position);
    let off_axis_mm = truth.distance_to_axis(&centre) * 1e3;
    println!(
        "late TF: {:.2} mm (truth {:.2}), centre {off_axis_mm:.1} mm off the true axis, {} frames",
        estimate.diameter_m * 1e3,
        truth.diameter_m * 1e3,
        estimate.frames_fused
    );
    assert!(off_axis_mm < 10.0, "{off_axis_mm} mm off the axis: a guessed pose");
    assert!((estimate.diameter_m - truth.diameter_m).abs() < 1.5e-3);
    assert!(!since.contains("dropped the frame"), "frames were dropped instead of waited for");
    nodes.stop_within(Duration::from_secs(10));
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn parameters_are_listed_read_and_set_over_the_parameter_services() {
    guard();
    logs();
    let c = config("params");
    let mut nodes = Nodes::new();
    nodes.assist(&c);
    // The assist node waits for a camera: its parameter services run already.
    let mut bus = Bus::new("rung_test_params", &c.qos, &RosArgs::default()).unwrap();
    let qos = ros2_client::QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Wait(Duration::from_millis(100)));
    let node = bus.node_mut();
    let get = node
        .create_client::<GetParametersRequest, GetParametersResponse>(
            ServiceMapping::Enhanced,
            &ros2_client::Name::new("/rung_assist", "get_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
            qos.clone(),
            qos.clone(),
        )
        .unwrap();
    let set = node
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &ros2_client::Name::new("/rung_assist", "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos,
        )
        .unwrap();
    let names = vec!["control.rate_hz".to_string(), "window.frames".to_string()];
    let ask = |get: &ros2_client::service::Client<GetParametersRequest, GetParametersResponse>| {
        let mut sent = Instant::now() - Duration::from_secs(10);
        wait_for(Duration::from_secs(20), || {
            if sent.elapsed() > Duration::from_secs(2) {
                get.send_request(GetParametersRequest { names: names.clone() }).ok()?;
                sent = Instant::now();
            }
            get.receive_response()
                .ok()
                .flatten()
                .map(|(_, r)| r.values.into_iter().map(ParameterValue::from).collect::<Vec<_>>())
        })
    };
    let values = ask(&get).expect("get_parameters answered");
    println!("get: {values:?}");
    assert_eq!(values, vec![ParameterValue::Double(50.0), ParameterValue::Integer(5)]);
    let call = |p: Vec<Parameter>| {
        let mut sent = Instant::now() - Duration::from_secs(10);
        wait_for(Duration::from_secs(20), || {
            if sent.elapsed() > Duration::from_secs(2) {
                let request = SetParametersRequest { parameter: p.iter().cloned().map(Into::into).collect() };
                set.send_request(request).ok()?;
                sent = Instant::now();
            }
            set.receive_response().ok().flatten().map(|(_, r)| r.results)
        })
        .expect("set_parameters answered")
    };
    let ok = call(vec![Parameter { name: "control.rate_hz".into(), value: ParameterValue::Double(25.0) }]);
    assert!(ok[0].successful, "{}", ok[0].reason);
    let bad = call(vec![Parameter { name: "control.rate_hz".into(), value: ParameterValue::Double(-1.0) }]);
    assert!(!bad[0].successful && bad[0].reason.contains("control.rate_hz"), "{}", bad[0].reason);
    let fixed = call(vec![Parameter { name: "topics.cmd_vel".into(), value: ParameterValue::String("/x".into()) }]);
    assert!(!fixed[0].successful && fixed[0].reason.contains("fixed"), "{}", fixed[0].reason);
    let values = ask(&get).expect("get_parameters answered again");
    assert_eq!(values[0], ParameterValue::Double(25.0));
    nodes.stop_within(Duration::from_secs(10));
}

/// The hook action's client of a test, with the node's twists recorded.
struct HookClient {
    client: ros2_client::action::ActionClient<Wire<HookGoal>, Wire<HookResult>, Wire<HookFeedback>>,
}

impl HookClient {
    fn new(bus: &mut Bus, name: &str) -> Self {
        let qos = ros2_client::QosProfile::publisher_default()
            .reliability_reliable(ros2_client::qos::WhenFull::Wait(Duration::from_millis(100)))
            .history(ros2_client::qos::History::KeepLast { depth: 10 });
        let status = qos.clone().durability(ros2_client::qos::Durability::TransientLocal);
        let client = bus
            .node_mut()
            .create_action_client(
                ServiceMapping::Enhanced,
                &ros2_client::Name::parse(name).unwrap(),
                &ros2_client::ActionTypeName::new("rung_msgs", "Hook"),
                ros2_client::action::ActionClientQosPolicies {
                    goal_service: qos.clone(),
                    result_service: qos.clone(),
                    cancel_service: qos.clone(),
                    feedback_subscription: qos,
                    status_subscription: status,
                },
            )
            .unwrap();
        HookClient { client }
    }

    /// Sends the goal until the server accepts it; its id.
    fn send(&self, goal: HookGoal) -> ros2_client::action_msgs::GoalId {
        let mut pending: Option<(
            ros2_client::service::request_id::RmwRequestId,
            ros2_client::action_msgs::GoalId,
            Instant,
        )> = None;
        wait_for(Duration::from_secs(30), || {
            if pending.as_ref().is_none_or(|(_, _, at)| at.elapsed() > Duration::from_secs(2)) {
                let (request, id) = self.client.send_goal(Wire(goal.clone())).ok()?;
                pending = Some((request, id, Instant::now()));
            }
            let (request, id, _) = pending.as_ref()?;
            match self.client.receive_goal_response(*request) {
                Ok(Some(r)) if r.accepted => Some(*id),
                _ => None,
            }
        })
        .expect("the hook action accepted the goal")
    }
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn the_hook_action_reports_its_phases_and_result_and_a_cancel_stops_the_base_at_once() {
    guard();
    logs();
    let mut c = config("hook_action");
    c.control.auto_start = false;
    let seed = 3;
    let mut nodes = Nodes::new();
    nodes.sim(&c, seed);
    nodes.auto(&c);
    let mut bus = Bus::new("rung_test_hook", &c.qos, &RosArgs::default()).unwrap();
    let twists = bus.subscription::<Twist>(&c.topics.cmd_vel, TopicKind::Command).unwrap();
    let hook = HookClient::new(&mut bus, &c.topics.hook_action);
    // A whole hook: the phases in order, then success.
    let id = hook.send(HookGoal::default());
    let result_request = hook.client.request_result(id).unwrap();
    let mut phases: Vec<String> = Vec::new();
    let (status, Wire(result)) = wait_for(Duration::from_secs(120), || {
        while let Ok(Some(Wire(f))) = hook.client.receive_feedback(id) {
            if phases.last() != Some(&f.phase) {
                phases.push(f.phase.clone());
            }
        }
        hook.client.receive_result(result_request).ok().flatten()
    })
    .expect("a result within 120 s");
    println!("hook action: {status:?} {result:?}; phases {phases:?}");
    assert_eq!(status, GoalStatusEnum::Succeeded);
    assert!(result.success && result.reason.is_empty(), "{result:?}");
    assert!((result.estimate.diameter_m - target(seed).0.rungs[target(seed).1].diameter_m).abs() < 1.5e-3);
    for p in ["measuring", "base path", "move to pre-insert", "insertion", "lift"] {
        assert!(phases.iter().any(|q| q == p), "no {p} in {phases:?}");
    }
    nodes.stop_within(Duration::from_secs(10));

    // Again from the start, cancelled mid-drive: the base gets a zero twist within a control
    // period and no other after it.
    let c = config("hook_cancel");
    let mut c2 = c.clone();
    c2.control.auto_start = false;
    let mut nodes = Nodes::new();
    nodes.sim(&c2, seed);
    nodes.auto(&c2);
    let mut bus = Bus::new("rung_test_hook_cancel", &c2.qos, &RosArgs::default()).unwrap();
    let twists_2 = bus.subscription::<Twist>(&c2.topics.cmd_vel, TopicKind::Command).unwrap();
    let hook = HookClient::new(&mut bus, &c2.topics.hook_action);
    let id = hook.send(HookGoal::default());
    let result_request = hook.client.request_result(id).unwrap();
    let driving = wait_for(Duration::from_secs(60), || {
        drain(&twists_2, &c2.topics.cmd_vel).into_iter().find(|t| t.linear.x.abs() > 0.02)
    });
    assert!(driving.is_some(), "the base never drove");
    std::thread::sleep(Duration::from_millis(500));
    drain(&twists_2, &c2.topics.cmd_vel);
    let cancelled_at = Instant::now();
    hook.client.cancel_goal(id).unwrap();
    let stopped = wait_for(Duration::from_secs(5), || {
        drain(&twists_2, &c2.topics.cmd_vel).into_iter().find(|t| t.linear.x == 0.0 && t.angular.z == 0.0)
    });
    let latency = cancelled_at.elapsed();
    assert!(stopped.is_some(), "no zero twist after the cancel");
    std::thread::sleep(Duration::from_millis(500));
    let after: Vec<Twist> = drain(&twists_2, &c2.topics.cmd_vel);
    assert!(after.iter().all(|t| t.linear.x == 0.0 && t.angular.z == 0.0), "the base moved on: {after:?}");
    let (status, Wire(result)) =
        wait_for(Duration::from_secs(10), || hook.client.receive_result(result_request).ok().flatten())
            .expect("the cancelled goal's result");
    let period = 1.0 / c2.control.rate_hz;
    println!(
        "cancel mid-drive: zero twist {:.1} ms after the cancel request (control period {:.0} ms, the request's DDS round trip included); {status:?} {}",
        latency.as_secs_f64() * 1e3,
        period * 1e3,
        result.reason
    );
    assert_eq!(status, GoalStatusEnum::Canceled);
    assert_eq!(result.reason, "cancelled");
    assert!(latency.as_secs_f64() < 0.1, "{latency:?} from the cancel to the zero twist");
    drop(twists);
    nodes.stop_within(Duration::from_secs(10));
}
