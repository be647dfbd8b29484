//! The assist node's figures over DDS (in the private namespace; run with
//! `scripts/netns-run.sh cargo test --release -p rung-ros-sim --test dds_bench -- --ignored --nocapture`):
//! latency from a frame to its estimate (a pixel after every frame, 100 frames), and the CPU
//! the node uses while frames arrive at 30 Hz without clicks.

mod common;

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use common::{config, guard, logs, sim, stack, target};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::geometry_msgs::{Point, PointStamped};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_msgs::RungEstimate;
use rung_ros::{convert, drain, send, Bus, RosArgs, TopicKind};

/// utime + stime of a thread (`/proc/self/task/<tid>/stat`) or the process, s.
fn cpu_s(path: &str) -> f64 {
    let stat = std::fs::read_to_string(path).unwrap();
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = after.split_whitespace().collect();
    // Fields 14 and 15 of stat, counted from the state (field 3) on.
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn frame_to_estimate_latency_and_cpu_at_30_hz() {
    guard();
    logs();
    let c = config("bench");
    let seed = 3;
    let s = sim();
    let (world, _, surface) = target(seed);
    let robot = s.robot(&world, seed);
    let traced = s.trace(&world, &robot).unwrap();
    let frames: Vec<rung_sim::Frame> = (0..10).map(|k| traced.sense(seed, k)).collect();
    let camera = s.camera();
    let camera_pose = world.start.isometry() * s.camera_in_base;
    let pixel = camera.project(&(camera_pose.inverse() * surface)).unwrap();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (tid_tx, tid_rx) = std::sync::mpsc::channel();
    let node = {
        let (c, stop) = (c.clone(), stop.clone());
        std::thread::spawn(move || {
            let me = std::fs::read_link("/proc/thread-self").unwrap();
            tid_tx.send(me.file_name().unwrap().to_string_lossy().into_owned()).unwrap();
            rung_ros::assist::run(&c, &RosArgs::default(), stack(), None, None, &stop).unwrap()
        })
    };
    let tid = tid_rx.recv().unwrap();
    let thread_stat = format!("/proc/self/task/{tid}/stat");
    let mut bus = Bus::new("rung_bench", &c.qos, &RosArgs::default()).unwrap();
    let t = &c.topics;
    let color_pub = bus.publisher::<Image>(&t.color_image, TopicKind::Sensor).unwrap();
    let depth_pub = bus.publisher::<Image>(&t.depth_image, TopicKind::Sensor).unwrap();
    let info_pub = bus.publisher::<CameraInfo>(&t.camera_info, TopicKind::Sensor).unwrap();
    let pixel_pub = bus.publisher::<PointStamped>(&t.pixel, TopicKind::Command).unwrap();
    let odom_pub = bus.publisher::<Odometry>(&t.odom, TopicKind::Command).unwrap();
    let estimate_sub = bus.subscription::<RungEstimate>(&t.estimate, TopicKind::Command).unwrap();
    let colors: Vec<Image> = frames.iter().map(|f| convert::color_msg(&f.color, Default::default())).collect();
    let depths: Vec<Image> = frames.iter().map(|f| convert::depth_msg(&f.depth, Default::default())).collect();
    let publish = |k: usize| -> Time {
        let stamp = Time { sec: 1000 + k as i32 / 30, nanosec: (k as u32 % 30) * 33_000_000 };
        let h = convert::header(stamp, &c.frames.camera_optical);
        let mut color = colors[k % colors.len()].clone();
        color.header = h.clone();
        let mut depth = depths[k % depths.len()].clone();
        depth.header = h.clone();
        send(&info_pub, &t.camera_info, convert::camera_info_msg(&camera, h));
        send(&color_pub, &t.color_image, color);
        send(&depth_pub, &t.depth_image, depth);
        // The robot at rest: its odometry covers every frame's stamp.
        let odom_header = convert::header(stamp, &c.frames.odom);
        send(&odom_pub, &t.odom, convert::odometry_msg(&world.start, 0.0, 0.0, odom_header, &c.frames.base));
        stamp
    };
    std::thread::sleep(Duration::from_secs(2));
    // Warm the window.
    for k in 0..10 {
        publish(k);
        std::thread::sleep(Duration::from_millis(33));
    }
    // Latency: a frame, a pixel, wait for the estimate stamped with that frame.
    let mut latencies = Vec::new();
    let mut missed = 0;
    for k in 10..110 {
        let sent = Instant::now();
        let stamp = publish(k);
        std::thread::sleep(Duration::from_millis(2));
        send(
            &pixel_pub,
            &t.pixel,
            PointStamped { header: convert::header(stamp, ""), point: Point { x: pixel.0, y: pixel.1, z: 0.0 } },
        );
        let got = common::wait_for(Duration::from_secs(2), || {
            drain(&estimate_sub, &t.estimate).into_iter().find(|e| e.header.stamp == stamp).map(|_| sent.elapsed())
        });
        match got {
            Some(d) => latencies.push(d.as_secs_f64() * 1e3),
            None => missed += 1,
        }
    }
    latencies.sort_by(f64::total_cmp);
    println!(
        "latency frame -> estimate over DDS ({} frames, {missed} without an estimate of their stamp): median {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        latencies.len(),
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.99),
        latencies.last().unwrap()
    );
    // CPU at 30 Hz, frames only.
    let (thread0, process0, wall0) = (cpu_s(&thread_stat), cpu_s("/proc/self/stat"), Instant::now());
    let mut k = 200;
    while wall0.elapsed() < Duration::from_secs(10) {
        let next = wall0 + Duration::from_secs_f64((k - 199) as f64 / 30.0);
        publish(k);
        k += 1;
        if let Some(rest) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(rest);
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    let (thread1, process1) = (cpu_s(&thread_stat), cpu_s("/proc/self/stat"));
    println!(
        "CPU at {:.1} Hz over {wall:.1} s: the assist node's thread {:.1} % of a core; the whole process (publisher, node and both DDS participants' threads) {:.1} %",
        (k - 200) as f64 / wall,
        100.0 * (thread1 - thread0) / wall,
        100.0 * (process1 - process0) / wall
    );
    stop.store(true, Ordering::Relaxed);
    node.join().unwrap();
    assert!(latencies.len() >= 90, "{missed} of 100 frames got no estimate");
}
