//! The nodes over DDS, in one process: the sim, assist and auto nodes on threads, this test as
//! a further participant. Each test refuses to run outside a private network namespace:
//!
//!     scripts/netns-run.sh cargo test -p rung-ros-sim --test dds -- --ignored --test-threads=1

mod common;

use std::time::{Duration, Instant};

use common::{config, guard, logged, logs, sim, target, wait_for, Nodes};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::geometry_msgs::PointStamped;
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::StringMsg;
use rung_msgs::RungEstimate;
use rung_ros::{convert, drain, send, Bus, RosArgs, TopicKind};

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_click_on_the_sim_rung_gives_its_diameter_within_a_millimetre() {
    guard();
    logs();
    let c = config("click");
    let seed = 3;
    let (world, index, surface) = target(seed);
    let truth = world.rungs[index].diameter_m;
    let mut nodes = Nodes::new();
    nodes.sim(&c, seed);
    nodes.assist(&c);
    let mut bus = Bus::new("rung_test_click", &c.qos, &RosArgs::default()).unwrap();
    let click_pub = bus.publisher::<PointStamped>(&c.topics.clicked_point, TopicKind::Command).unwrap();
    let estimate_sub = bus.subscription::<RungEstimate>(&c.topics.estimate, TopicKind::Command).unwrap();
    let click =
        PointStamped { header: convert::header(convert::now(), &c.frames.odom), point: convert::point_msg(&surface) };
    // Wait for the window to fill, then click (again every few seconds until answered).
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
        "click: rung {index} of seed {seed}, truth {:.2} mm, estimate {:.2} mm (error {error_mm:+.2} mm; point {:.2}, edge {:.2} mm, {} frames)",
        truth * 1e3,
        estimate.diameter_m * 1e3,
        estimate.point_mean_m * 1e3,
        estimate.edge_mean_m * 1e3,
        estimate.frames_fused
    );
    assert_eq!(estimate.method, "fused");
    assert!(estimate.frames_fused >= 3, "{} frames fused", estimate.frames_fused);
    assert!(error_mm.abs() < 1.0, "error {error_mm:+.2} mm");
    nodes.stop_within(Duration::from_secs(10));
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn auto_mode_hooks_the_sim_rung() {
    guard();
    logs();
    let c = config("auto");
    let seed = 3;
    let mut nodes = Nodes::new();
    nodes.sim(&c, seed);
    let outcome = nodes.auto(&c);
    let mut bus = Bus::new("rung_test_auto", &c.qos, &RosArgs::default()).unwrap();
    let verdict_sub = bus.subscription::<StringMsg>(&c.topics.verdict, TopicKind::Command).unwrap();
    let verdict = wait_for(Duration::from_secs(120), || {
        if let Some(o) = outcome.lock().unwrap().as_ref() {
            if *o != rung_ros::MissionOutcome::Hooked {
                panic!("auto mode stopped: {o:?}");
            }
        }
        drain(&verdict_sub, &c.topics.verdict).pop()
    })
    .expect("a verdict from the sim within 120 s");
    println!("verdict: {}", verdict.data);
    let v: serde_json::Value = serde_json::from_str(&verdict.data).unwrap();
    assert_eq!(v["success"], true, "{}", verdict.data);
    nodes.stop_within(Duration::from_secs(10));
}

/// A frame of the trial world of `seed` from the start pose, as the sim renders it.
fn frame(seed: u64) -> rung_sim::Frame {
    let s = sim();
    let (world, _, _) = target(seed);
    s.trace(&world, &s.robot(&world, seed)).unwrap().sense(seed, 0)
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_malformed_image_is_rejected_and_the_node_answers_a_later_good_frame() {
    guard();
    logs();
    let c = config("malformed");
    let seed = 3;
    let (_, _, surface) = target(seed);
    let good = frame(seed);
    let mut nodes = Nodes::new();
    nodes.assist(&c);
    let mut bus = Bus::new("rung_test_malformed", &c.qos, &RosArgs::default()).unwrap();
    let t = &c.topics;
    let color_pub = bus.publisher::<Image>(&t.color_image, TopicKind::Sensor).unwrap();
    let depth_pub = bus.publisher::<Image>(&t.depth_image, TopicKind::Sensor).unwrap();
    let info_pub = bus.publisher::<CameraInfo>(&t.camera_info, TopicKind::Sensor).unwrap();
    let pixel_pub = bus.publisher::<PointStamped>(&t.pixel, TopicKind::Command).unwrap();
    let click_pub = bus.publisher::<PointStamped>(&t.clicked_point, TopicKind::Command).unwrap();
    let odom_pub = bus.publisher::<Odometry>(&t.odom, TopicKind::Command).unwrap();
    let estimate_sub = bus.subscription::<RungEstimate>(&t.estimate, TopicKind::Command).unwrap();
    let camera = sim().camera();
    let start_pose = target(seed).0.start;
    let header = |k: i32| convert::header(Time { sec: 100 + k, nanosec: 0 }, &c.frames.camera_optical);
    // The node builds its stack for the camera its driver reports.
    let start = logged().len();
    let built = wait_for(Duration::from_secs(20), || {
        send(&info_pub, &t.camera_info, convert::camera_info_msg(&camera, header(0)));
        std::thread::sleep(Duration::from_millis(100));
        logged()[start..].contains("rung_assist: camera 640x480").then_some(())
    });
    assert!(built.is_some(), "the node did not take the camera_info");
    // Bad encoding, then a size mismatch (data for fewer rows than height says).
    let mut bad = convert::depth_msg(&good.depth, header(0));
    bad.encoding = "mono8".into();
    let mut short = convert::depth_msg(&good.depth, header(1));
    short.data.truncate(short.data.len() / 2);
    // A pixel on the malformed frames alone gives no estimate.
    send(&pixel_pub, &t.pixel, PointStamped { header: header(1), point: Default::default() });
    let before = logged().len();
    let seen = wait_for(Duration::from_secs(10), || {
        send(&depth_pub, &t.depth_image, bad.clone());
        send(&depth_pub, &t.depth_image, short.clone());
        std::thread::sleep(Duration::from_millis(50));
        let l = &logged()[before..];
        (l.contains("depth image: dropped a message") && l.contains("\"mono8\"") && l.contains("data holds"))
            .then_some(())
    });
    assert!(seen.is_some(), "the rejections were not logged with their reasons:\n{}", logged());
    assert!(drain(&estimate_sub, &t.estimate).is_empty(), "an estimate from malformed frames");
    // Good frames next: the node still answers (a click in the optical frame).
    let local = (sim().camera_in_base.inverse() * target(seed).0.start.isometry().inverse()) * surface;
    let click = PointStamped { header: header(9), point: convert::point_msg(&local) };
    let mut k = 2;
    let estimate = wait_for(Duration::from_secs(30), || {
        k += 1;
        send(&info_pub, &t.camera_info, convert::camera_info_msg(&camera, header(k)));
        send(&color_pub, &t.color_image, convert::color_msg(&good.color, header(k)));
        send(&depth_pub, &t.depth_image, convert::depth_msg(&good.depth, header(k)));
        // The robot at rest where the frame was rendered: its odometry covers each frame, from
        // the instant it shows (the camera's delay before its stamp) to the stamp.
        for back_ns in [100_000_000, 0] {
            let at = convert::time_of_ns(convert::time_ns(&header(k).stamp) - back_ns);
            let odom_header = convert::header(at, &c.frames.odom);
            send(&odom_pub, &t.odom, convert::odometry_msg(&start_pose, 0.0, 0.0, odom_header, &c.frames.base));
        }
        std::thread::sleep(Duration::from_millis(100));
        if k % 5 == 0 {
            send(&click_pub, &t.clicked_point, click.clone());
        }
        drain(&estimate_sub, &t.estimate).pop()
    })
    .expect("the node answers good frames after malformed ones");
    println!("after malformed frames: {:.2} mm", estimate.diameter_m * 1e3);
    assert!(estimate.diameter_m > 0.01 && estimate.diameter_m < 0.06, "{}", estimate.diameter_m);
    nodes.stop_within(Duration::from_secs(10));
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_depth_stream_that_stops_does_not_hang_the_node() {
    guard();
    logs();
    let c = config("stopped");
    let good = frame(3);
    let mut nodes = Nodes::new();
    let outcome = nodes.auto(&c);
    let mut bus = Bus::new("rung_test_stopped", &c.qos, &RosArgs::default()).unwrap();
    let t = &c.topics;
    let depth_pub = bus.publisher::<Image>(&t.depth_image, TopicKind::Sensor).unwrap();
    let color_pub = bus.publisher::<Image>(&t.color_image, TopicKind::Sensor).unwrap();
    let odom_pub = bus.publisher::<Odometry>(&t.odom, TopicKind::Command).unwrap();
    let joints_pub = bus.publisher::<JointState>(&t.joint_states, TopicKind::Command).unwrap();
    let info_pub = bus.publisher::<CameraInfo>(&t.camera_info, TopicKind::Sensor).unwrap();
    let camera = sim().camera();
    let start = logged().len();
    let built = wait_for(Duration::from_secs(20), || {
        send(&info_pub, &t.camera_info, convert::camera_info_msg(&camera, convert::header(convert::now(), "x")));
        std::thread::sleep(Duration::from_millis(100));
        logged()[start..].contains("rung_auto: camera 640x480").then_some(())
    });
    assert!(built.is_some(), "the node did not take the camera_info");
    let names = sim().joint_names.clone();
    // Two frames (fewer than the detector's window), robot state, then nothing.
    let before = logged().len();
    for k in 0..2 {
        let h = convert::header(Time { sec: 200 + k, nanosec: 0 }, &c.frames.camera_optical);
        send(&color_pub, &t.color_image, convert::color_msg(&good.color, h.clone()));
        send(&depth_pub, &t.depth_image, convert::depth_msg(&good.depth, h));
        send(
            &odom_pub,
            &t.odom,
            convert::odometry_msg(
                &rung_robot::Pose2::new(0.0, 0.0, 0.0),
                0.0,
                0.0,
                convert::header(convert::now(), "odom"),
                "base_link",
            ),
        );
        send(
            &joints_pub,
            &t.joint_states,
            convert::joint_state_msg(&names, &[0.0; 6], convert::header(convert::now(), "base_link")),
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let warned =
        wait_for(Duration::from_secs(10), || logged()[before..].contains("auto: no depth frame for").then_some(()));
    assert!(warned.is_some(), "the node did not report the stopped stream");
    assert!(outcome.lock().unwrap().is_none(), "auto mode gave up or acted on a stopped stream");
    // It still runs its loop: asked to stop, it returns promptly.
    let asked = Instant::now();
    nodes.stop_within(Duration::from_secs(3));
    println!("stopped {:.0} ms after asked", asked.elapsed().as_secs_f64() * 1e3);
    assert_eq!(*outcome.lock().unwrap(), Some(rung_ros::MissionOutcome::Stopped));
}
