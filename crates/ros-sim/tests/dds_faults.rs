//! The assist node under faults over DDS, in one process: fed 10,000 malformed or wrongly typed
//! messages it keeps running, says why it dropped them at a bounded rate and answers good
//! frames after them; its peer participant disappears and another comes, and it answers that
//! one without a restart. Each test refuses to run outside a private network namespace:
//!
//!     scripts/netns-run.sh cargo test -p rung-ros-sim --test dds_faults -- --ignored --test-threads=1

mod common;

use std::time::{Duration, Instant};

use common::{config, guard, logged, logs, sim, target, wait_for, Nodes};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::geometry_msgs::PointStamped;
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_msgs::std_msgs::Bool;
use rung_msgs::{RosMessage, RungEstimate};
use rung_ros::{convert, drain, send, Bus, NodeConfig, RosArgs, TopicKind};

/// Three numbers published as a `sensor_msgs/msg/Image`: bytes of the wrong type (the third, as
/// the header's frame_id length, runs past the data).
#[derive(serde::Serialize, serde::Deserialize)]
struct NotAnImage {
    a: u32,
    b: u32,
    c: u32,
}

impl RosMessage for NotAnImage {
    const ROS_TYPE: &'static str = Image::ROS_TYPE;
    const DDS_TYPE: &'static str = Image::DDS_TYPE;
}

/// A participant that shows the assist node the start frame of `seed` and clicks its target.
struct Operator {
    bus: Bus,
    info: ros2_client::Publisher<CameraInfo>,
    color: ros2_client::Publisher<Image>,
    depth: ros2_client::Publisher<Image>,
    odom: ros2_client::Publisher<Odometry>,
    click: ros2_client::Publisher<PointStamped>,
    confirm: ros2_client::Publisher<Bool>,
    estimate: ros2_client::Subscription<RungEstimate>,
}

impl Operator {
    fn new(name: &str, c: &NodeConfig) -> Self {
        let mut bus = Bus::new(name, &c.qos, &RosArgs::default()).unwrap();
        let t = &c.topics;
        Operator {
            info: bus.publisher(&t.camera_info, TopicKind::Sensor).unwrap(),
            color: bus.publisher(&t.color_image, TopicKind::Sensor).unwrap(),
            depth: bus.publisher(&t.depth_image, TopicKind::Sensor).unwrap(),
            odom: bus.publisher(&t.odom, TopicKind::Command).unwrap(),
            click: bus.publisher(&t.clicked_point, TopicKind::Command).unwrap(),
            confirm: bus.publisher(&t.confirm, TopicKind::Command).unwrap(),
            estimate: bus.subscription(&t.estimate, TopicKind::Command).unwrap(),
            bus,
        }
    }

    fn header(c: &NodeConfig, sec: i32) -> rung_msgs::std_msgs::Header {
        convert::header(Time { sec, nanosec: 0 }, &c.frames.camera_optical)
    }

    /// Frames stamped from `first_sec` on and a click on the target until an estimate comes.
    fn click_target(&self, c: &NodeConfig, seed: u64, first_sec: i32, limit: Duration) -> Option<RungEstimate> {
        let s = sim();
        let (world, _, surface) = target(seed);
        let good = s.trace(&world, &s.robot(&world, seed)).unwrap().sense(seed, 0);
        let local = (s.camera_in_base.inverse() * world.start.isometry().inverse()) * surface;
        let t = &c.topics;
        let camera = s.camera();
        let mut k = first_sec;
        wait_for(limit, || {
            k += 1;
            let h = Self::header(c, k);
            send(&self.info, &t.camera_info, convert::camera_info_msg(&camera, h.clone()));
            send(&self.color, &t.color_image, convert::color_msg(&good.color, h.clone()));
            send(&self.depth, &t.depth_image, convert::depth_msg(&good.depth, h.clone()));
            // Odometry from the instant the frame shows (the camera's delay before its stamp)
            // to its stamp.
            for back_ns in [100_000_000, 0] {
                let at = convert::time_of_ns(convert::time_ns(&h.stamp) - back_ns);
                let odom_header = convert::header(at, &c.frames.odom);
                send(&self.odom, &t.odom, convert::odometry_msg(&world.start, 0.0, 0.0, odom_header, &c.frames.base));
            }
            std::thread::sleep(Duration::from_millis(100));
            if k % 5 == 0 {
                let click = PointStamped { header: Self::header(c, k), point: convert::point_msg(&local) };
                send(&self.click, &t.clicked_point, click);
            }
            drain(&self.estimate, &t.estimate).pop()
        })
    }
}

/// The count a drop line gives: 1 for the first ("dropped a message"), N for "dropped N more".
fn dropped_count(line: &str) -> u64 {
    if line.contains("dropped a message") {
        return 1;
    }
    line.split("dropped ").nth(1).and_then(|r| r.split(' ').next()).and_then(|n| n.parse().ok()).unwrap_or(0)
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn ten_thousand_malformed_messages_are_dropped_with_reasons_at_a_bounded_rate() {
    guard();
    logs();
    let c = config("flood");
    let mut nodes = Nodes::new();
    nodes.assist(&c);
    let mut op = Operator::new("rung_test_flood", &c);
    let t = &c.topics;
    let camera = sim().camera();
    let start = logged().len();
    let built = wait_for(Duration::from_secs(20), || {
        send(&op.info, &t.camera_info, convert::camera_info_msg(&camera, Operator::header(&c, 0)));
        std::thread::sleep(Duration::from_millis(100));
        logged()[start..].contains("rung_assist: camera 640x480").then_some(())
    });
    assert!(built.is_some(), "the node did not take the camera_info");
    let wrong_type = op.bus.publisher::<NotAnImage>(&t.depth_image, TopicKind::Sensor).unwrap();
    // Tiny images, so that 10,000 go by in a few seconds.
    let depth = |encoding: &str, step: u32, data: usize, sec: i32, nanosec: u32| {
        let mut m =
            Image { height: 3, width: 4, encoding: encoding.into(), step, data: vec![0; data], ..Default::default() };
        m.header = Operator::header(&c, sec);
        m.header.stamp.nanosec = nanosec;
        m
    };
    let start_pose = target(3).0.start;
    let odom = |x: f64, sec: i32| {
        let mut o = convert::odometry_msg(
            &start_pose,
            0.0,
            0.0,
            convert::header(Time { sec, nanosec: 0 }, &c.frames.odom),
            &c.frames.base,
        );
        o.pose.pose.position.x = x;
        o
    };
    let before = logged().len();
    let flood_started = Instant::now();
    for i in 0..10_000u32 {
        match i % 8 {
            0 => send(&op.depth, &t.depth_image, depth("mono8", 4, 12, 5, 0)),
            1 => send(&op.depth, &t.depth_image, depth("16UC1", 2, 6, 5, 0)),
            2 => send(&op.depth, &t.depth_image, depth("16UC1", 8, 24, 5, 0)),
            3 => send(&op.odom, &t.odom, odom(f64::NAN, 5)),
            4 => send(&op.odom, &t.odom, odom(0.0, i32::MAX)),
            5 => send(&wrong_type, &t.depth_image, NotAnImage { a: 1, b: 2, c: u32::MAX }),
            6 => send(&op.color, &t.color_image, depth("rgb8", 12, 36, 5, 2_000_000_000)),
            _ => send(&op.color, &t.color_image, depth("yuv422", 8, 24, 5, 0)),
        }
        if i % 100 == 99 {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    // Every reason said, and the counts of the rest once their second has passed.
    std::thread::sleep(Duration::from_millis(2500));
    let took = flood_started.elapsed().as_secs_f64();
    let log = logged()[before..].to_string();
    let lines: Vec<&str> = log.lines().filter(|l| l.contains(": dropped ")).collect();
    for reason in [
        "depth image: dropped a message: a wrong encoding",
        "depth image: dropped a message: a step, size or byte order that does not fit its data",
        "depth image: dropped a message: not the camera's size",
        "dropped a message: a pose that is not finite",
        "dropped a message: a stamp that is not a time",
        "dropped a message: does not decode as sensor_msgs/msg/Image",
        "colour image: dropped a message: a stamp that is not a time",
        "colour image: dropped a message: a wrong encoding",
    ] {
        assert!(lines.iter().any(|l| l.contains(reason)), "no line with {reason:?}:\n{log}");
    }
    let counted: u64 = lines.iter().map(|l| dropped_count(l)).sum();
    println!("{} drop lines for {counted} dropped messages counted in {took:.1} s", lines.len());
    // At most one line per topic and reason per second (8 of them), with the counts: the
    // 2,500 odometry messages (reliable) nearly all counted; images are best effort, as camera
    // drivers publish them, and many are lost on the way.
    assert!(lines.len() as f64 <= 8.0 * (took + 1.0), "{} lines in {took:.1} s:\n{log}", lines.len());
    let odom: u64 = lines.iter().filter(|l| l.contains("/flood/odom: ")).map(|l| dropped_count(l)).sum();
    assert!((2_250..=2_500).contains(&odom), "{odom} odometry messages counted of 2500:\n{log}");
    assert!(counted <= 10_000, "{counted} counted:\n{log}");
    // Still running: good frames after it give an estimate.
    let estimate =
        op.click_target(&c, 3, 100, Duration::from_secs(30)).expect("the node answers good frames after the flood");
    assert!(estimate.diameter_m > 0.01 && estimate.diameter_m < 0.06, "{}", estimate.diameter_m);
    nodes.stop_within(Duration::from_secs(10));
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_peer_that_disappears_and_another_that_comes_are_answered_without_a_restart() {
    guard();
    logs();
    let c = config("peer");
    let seed = 3;
    let mut nodes = Nodes::new();
    nodes.assist(&c);
    let first = Operator::new("rung_test_peer_a", &c);
    let a = first.click_target(&c, seed, 100, Duration::from_secs(30)).expect("an estimate for the first peer");
    // The operator stops the plan and its participant goes away.
    send(&first.confirm, &c.topics.confirm, Bool { data: false });
    std::thread::sleep(Duration::from_millis(300));
    drop(first);
    std::thread::sleep(Duration::from_secs(2));
    // A new participant (another GUID, as a restarted operator station has) on the same topics.
    let second = Operator::new("rung_test_peer_b", &c);
    let b =
        second.click_target(&c, seed, 200, Duration::from_secs(30)).expect("an estimate for the peer that came back");
    println!("before: {:.2} mm, after the peer came back: {:.2} mm", a.diameter_m * 1e3, b.diameter_m * 1e3);
    assert!((a.diameter_m - b.diameter_m).abs() < 2e-3, "{} vs {}", a.diameter_m, b.diameter_m);
    assert!(b.header.stamp.sec > 200, "an estimate of the second peer's frames: {:?}", b.header.stamp);
    nodes.stop_within(Duration::from_secs(10));
}
