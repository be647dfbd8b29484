//! Writes the binary seeds of the fuzz corpora under `fuzz/corpus/<target>/` with the
//! project's own writers: small PNGs (`DepthImage::write_png`, `ColorImage::write_png` and the
//! other layouts a user may hand in), CDR messages (`rung_msgs::to_cdr`) and small MCAP bags
//! (the `mcap` writer as `crates/rgbd/tests/bag.rs` uses it). Text seeds (configs, URDF, plan,
//! CSV, YAML) are copied by `fuzz/seed.sh`. Run it from `fuzz/`: `cargo run --manifest-path
//! seedgen/Cargo.toml`.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use rung_msgs::builtin_interfaces::{Duration, Time};
use rung_msgs::geometry_msgs::{Point, PointStamped, Pose, Quaternion};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::{Bool, Header};
use rung_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use rung_msgs::{to_cdr, RosMessage, RungEstimate};
use rung_rgbd::{ColorImage, DepthImage, REALSENSE_CAMERA_INFO_TOPIC, REALSENSE_COLOR_TOPIC, REALSENSE_DEPTH_TOPIC};

fn put(target: &str, name: &str, bytes: &[u8]) {
    let dir = Path::new("corpus").join(target);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

fn header(ms: i64) -> Header {
    Header { stamp: Time::from_nanos(1_000_000_000_000 + ms * 1_000_000), frame_id: "cam".into() }
}

fn info(ms: i64) -> CameraInfo {
    CameraInfo {
        header: header(ms),
        width: 4,
        height: 3,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [3.0, 0.0, 1.5, 0.0, 3.0, 1.0, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [3.0, 0.0, 1.5, 0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..Default::default()
    }
}

fn image(ms: i64, encoding: &str, bytes_per_pixel: u32, fill: u8) -> Image {
    Image {
        header: header(ms),
        width: 4,
        height: 3,
        encoding: encoding.into(),
        step: 4 * bytes_per_pixel,
        data: (0..12 * bytes_per_pixel).map(|i| fill.wrapping_add(i as u8)).collect(),
        ..Default::default()
    }
}

fn depth16(ms: i64, mm: u16) -> Image {
    let mut m = image(ms, "16UC1", 2, 0);
    m.data = (0..12).flat_map(|_| mm.to_le_bytes()).collect();
    m
}

fn pngs() {
    let mut depth = DepthImage::new(8, 6);
    for (i, d) in depth.data.iter_mut().enumerate() {
        *d = if i % 7 == 0 { 0.0 } else { 0.8 + 0.01 * i as f32 };
    }
    let mut color = ColorImage::new(8, 6);
    for (i, c) in color.data.iter_mut().enumerate() {
        *c = (i * 5) as u8;
    }
    let dir = std::env::temp_dir().join("rung-seedgen");
    std::fs::create_dir_all(&dir).unwrap();
    depth.write_png(&dir.join("d.png")).unwrap();
    color.write_png(&dir.join("c.png")).unwrap();
    put("png", "depth16_8x6.png", &std::fs::read(dir.join("d.png")).unwrap());
    put("png", "rgb8_8x6.png", &std::fs::read(dir.join("c.png")).unwrap());
    let encode = |img: image::DynamicImage| {
        let mut out = Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    };
    let grey = image::GrayImage::from_fn(5, 3, |x, y| image::Luma([(x * 40 + y) as u8]));
    put("png", "grey8_5x3.png", &encode(grey.clone().into()));
    put("png", "rgba8_3x2.png", &encode(image::RgbaImage::from_pixel(3, 2, image::Rgba([1, 2, 3, 4])).into()));
    put("png", "greya8_2x2.png", &encode(image::DynamicImage::ImageLumaA8(image::GrayAlphaImage::new(2, 2))));
    put("png", "rgb16_2x2.png", &encode(image::DynamicImage::ImageRgb16(image::ImageBuffer::new(2, 2))));
}

fn cdr() {
    let mut n = 0;
    let mut put_msg = |selector: u8, name: &str, bytes: Vec<u8>| {
        let mut data = vec![selector];
        data.extend(bytes);
        put("cdr", &format!("{n:02}_{name}.bin"), &data);
        n += 1;
    };
    put_msg(0, "image_16uc1", to_cdr(&depth16(0, 900)));
    put_msg(1, "image_32fc1", to_cdr(&image(0, "32FC1", 4, 0x3f)));
    put_msg(0, "image_rgb8", to_cdr(&image(0, "rgb8", 3, 9)));
    put_msg(1, "image_bgr8", to_cdr(&image(0, "bgr8", 3, 9)));
    put_msg(2, "camera_info", to_cdr(&info(0)));
    let click = PointStamped { header: header(0), point: Point { x: 0.1, y: 0.0, z: 1.0 } };
    put_msg(3, "point_stamped", to_cdr(&click));
    let mut odom = Odometry { child_frame_id: "base_footprint".into(), ..Default::default() };
    odom.header.frame_id = "odom".into();
    odom.pose.pose = Pose { position: Point { x: 1.0, y: 0.5, z: 0.0 }, orientation: Quaternion::default() };
    put_msg(4, "odometry", to_cdr(&odom));
    let names: Vec<String> = (1..=6).map(|i| format!("joint{i}")).collect();
    let state = JointState {
        header: header(0),
        name: names.clone(),
        position: vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0],
        velocity: vec![],
        effort: vec![],
    };
    put_msg(5, "joint_state", to_cdr(&state));
    let point = |t: f64, q: f64| JointTrajectoryPoint {
        positions: vec![q; 6],
        velocities: vec![0.0; 6],
        accelerations: vec![],
        effort: vec![],
        time_from_start: Duration::from_secs_f64(t),
    };
    let trajectory =
        JointTrajectory { header: header(0), joint_names: names, points: vec![point(0.0, 0.0), point(1.5, 0.2)] };
    put_msg(6, "joint_trajectory", to_cdr(&trajectory));
    put_msg(7, "bool", to_cdr(&Bool { data: true }));
    let estimate = RungEstimate {
        header: header(0),
        diameter_m: 0.032,
        point_mean_m: 0.031,
        point_std_m: 0.001,
        edge_mean_m: 0.033,
        edge_std_m: 0.002,
        weight_point: 0.6,
        weight_edge: 0.4,
        frames_fused: 5,
        method: "fused".into(),
        ..Default::default()
    };
    put_msg(8, "rung_estimate", to_cdr(&estimate));
}

/// `(topic, log time ms, CDR bytes)`: two frames 100 ms apart, colour 5 ms after depth.
fn recording() -> Vec<(&'static str, i64, Vec<u8>)> {
    let mut out = Vec::new();
    for k in 0..2i64 {
        let t = 100 * k;
        out.push((REALSENSE_DEPTH_TOPIC, t + 1, to_cdr(&depth16(t, 1000 + k as u16))));
        out.push((REALSENSE_CAMERA_INFO_TOPIC, t + 2, to_cdr(&info(t))));
        out.push((REALSENSE_COLOR_TOPIC, t + 6, to_cdr(&image(t + 5, "rgb8", 3, 10 * k as u8))));
    }
    out.push(("/odom", 50, vec![0, 1, 0, 0]));
    out
}

fn mcap_bytes(chunked: bool) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    let mut writer = mcap::WriteOptions::new().use_chunks(chunked).profile("ros2").create(&mut out).unwrap();
    let mut channels = BTreeMap::new();
    let image_schema = writer.add_schema(Image::ROS_TYPE, "ros2msg", b"").unwrap();
    let info_schema = writer.add_schema(CameraInfo::ROS_TYPE, "ros2msg", b"").unwrap();
    let odom_schema = writer.add_schema("nav_msgs/msg/Odometry", "ros2msg", b"").unwrap();
    for (sequence, (topic, ms, data)) in recording().into_iter().enumerate() {
        let schema = match topic {
            REALSENSE_CAMERA_INFO_TOPIC => info_schema,
            "/odom" => odom_schema,
            _ => image_schema,
        };
        let id = *channels
            .entry(topic)
            .or_insert_with(|| writer.add_channel(schema, topic, "cdr", &BTreeMap::new()).unwrap());
        let log_time = header(ms).stamp.as_nanos() as u64;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: sequence as u32,
            log_time,
            publish_time: log_time,
        };
        writer.write_to_known_channel(&header, &data).unwrap();
    }
    writer.finish().unwrap();
    drop(writer);
    out.into_inner()
}

const METADATA: &str = "rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - rec_0.mcap
  compression_format: ''
  compression_mode: ''
  topics_with_message_count:
  - message_count: 2
    topic_metadata:
      name: /camera/aligned_depth_to_color/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
  - message_count: 2
    topic_metadata:
      name: /camera/color/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
  - message_count: 2
    topic_metadata:
      name: /camera/color/camera_info
      type: sensor_msgs/msg/CameraInfo
      serialization_format: cdr
  - message_count: 1
    topic_metadata:
      name: /odom
      type: nav_msgs/msg/Odometry
      serialization_format: cdr
";

fn bags(sample_metadata: &str) {
    for chunked in [true, false] {
        let mcap = mcap_bytes(chunked);
        let kind = if chunked { "chunked" } else { "plain" };
        put("bag", &format!("bare_{kind}.mcap"), &mcap);
        for (name, meta) in [("written", METADATA), ("sample", sample_metadata)] {
            let meta = meta.replace("sample_bag.mcap", "rec_0.mcap");
            let mut data = (meta.len() as u16).to_le_bytes().to_vec();
            data.extend(meta.as_bytes());
            data.extend(&mcap);
            put("bag", &format!("folder_{name}_metadata_{kind}.bin"), &data);
        }
    }
}

fn main() {
    pngs();
    cdr();
    bags(&std::fs::read_to_string("../tests/data/sample_bag/metadata.yaml").unwrap());
}
