//! rosbag2 input: the sample bag written by the independent `rosbags` library, and bags written
//! here with the `mcap` crate's writer (round trip, pairing, errors).

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use rung_msgs::builtin_interfaces::Time;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_msgs::std_msgs::Header;
use rung_msgs::{to_cdr, RosMessage};
use rung_rgbd::{Bag, FrameTopics, REALSENSE_CAMERA_INFO_TOPIC, REALSENSE_COLOR_TOPIC, REALSENSE_DEPTH_TOPIC};

/// The sample bag kept in the repository (`tests/data/sample_bag`, see `tests/data/README.md`).
fn sample_bag() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/sample_bag"))
}

#[test]
fn sample_bag_lists_its_topics_and_gives_five_frames() {
    let root = sample_bag();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("truth.json")).unwrap()).unwrap();
    for path in [root.clone(), root.join("sample_bag.mcap")] {
        let bag = Bag::open(&path).unwrap();
        let topics: Vec<(&str, &str, u64)> =
            bag.topics().iter().map(|t| (t.name.as_str(), t.type_name.as_str(), t.message_count)).collect();
        for expected in [
            (REALSENSE_COLOR_TOPIC, "sensor_msgs/msg/Image", 5),
            (REALSENSE_DEPTH_TOPIC, "sensor_msgs/msg/Image", 5),
            (REALSENSE_CAMERA_INFO_TOPIC, "sensor_msgs/msg/CameraInfo", 5),
        ] {
            assert!(topics.contains(&expected), "{}: {topics:?}", path.display());
        }
        let times: Vec<u64> = bag.messages(&[REALSENSE_DEPTH_TOPIC]).unwrap().map(|m| m.unwrap().log_time_ns).collect();
        assert_eq!(times.len(), 5);
        assert!(times.windows(2).all(|w| w[0] < w[1]) && times[0] == 1_700_000_000_000_000_000, "{times:?}");

        let mut frames = bag.frames(&FrameTopics::default(), 0.01).unwrap();
        let frames_vec: Vec<_> = frames.by_ref().collect::<Result<_, _>>().unwrap();
        assert!(frames.skipped().is_empty(), "{:?}", frames.skipped());
        assert_eq!(frames_vec.len(), 5);
        for (frame, row) in frames_vec.iter().zip(truth["frames"].as_array().unwrap()) {
            let c = &frame.camera;
            assert_eq!((c.width, c.height), (frame.depth.width, frame.depth.height));
            assert_eq!((frame.color.width, frame.color.height), (c.width, c.height));
            assert!(c.fx > 400.0 && c.fx < 800.0, "fx {}", c.fx);
            // The pipe's near surface at the representative pixel, 0.9 m away less a radius.
            let (u, v) = (row["u"].as_f64().unwrap(), row["v"].as_f64().unwrap());
            let (i, j) = c.pixel_index(u, v).unwrap();
            let z = frame.depth.get(i, j) as f64;
            assert!((0.87..0.91).contains(&z), "frame {}: depth {z} m at ({u}, {v})", frame.index);
        }
        assert!(frames_vec.windows(2).all(|w| w[0].stamp < w[1].stamp));
    }
}

#[test]
fn lz4_and_zstd_chunks_read_as_uncompressed_ones() {
    let dir = tempfile::tempdir().unwrap();
    let frames = |path: &Path| {
        let bag = Bag::open(path).unwrap();
        let f = bag.frames(&FrameTopics::default(), 0.02).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
        f.into_iter().map(|f| (f.stamp, f.depth.data, f.color.data)).collect::<Vec<_>>()
    };
    let plain = dir.path().join("plain.mcap");
    write_mcap(&plain, true);
    let expected = frames(&plain);
    assert!(!expected.is_empty());
    for compression in [mcap::Compression::Lz4, mcap::Compression::Zstd] {
        let path = dir.path().join(format!("{compression:?}.mcap"));
        write_mcap_compressed(&path, true, Some(compression));
        assert_eq!(frames(&path), expected, "{compression:?}");
    }
}

#[test]
fn a_zstd_compressed_twin_gives_the_same_frames() {
    let plain = Bag::open(&sample_bag()).unwrap();
    let zstd = Bag::open(&sample_bag().with_file_name("sample_bag_zstd")).unwrap();
    let frames = |bag: &Bag| bag.frames(&FrameTopics::default(), 0.01).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    let (a, b) = (frames(&plain), frames(&zstd));
    assert_eq!(a.len(), 5);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.stamp, x.index), (y.stamp, y.index));
        assert_eq!(x.depth.data, y.depth.data);
        assert_eq!(x.color.data, y.color.data);
        assert_eq!(x.camera.fx, y.camera.fx);
    }
}

/// A tiny RGB-D camera: 4x3 pixels.
fn info(stamp: Time) -> CameraInfo {
    CameraInfo {
        header: Header { stamp, frame_id: "cam".into() },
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

fn depth(stamp: Time, mm: u16) -> Image {
    Image {
        header: Header { stamp, frame_id: "cam".into() },
        width: 4,
        height: 3,
        encoding: "16UC1".into(),
        step: 8,
        data: (0..12).flat_map(|_| mm.to_le_bytes()).collect(),
        ..Default::default()
    }
}

fn color(stamp: Time, shade: u8) -> Image {
    Image {
        header: Header { stamp, frame_id: "cam".into() },
        width: 4,
        height: 3,
        encoding: "rgb8".into(),
        step: 12,
        data: vec![shade; 36],
        ..Default::default()
    }
}

fn at_ms(ms: i64) -> Time {
    Time::from_nanos(1_000_000_000_000 + ms * 1_000_000)
}

/// `(topic, log time ms, CDR bytes)`: four depth frames 100 ms apart, each with its camera_info;
/// colour 5 ms after each depth (logged before it for the second frame); no colour near the third.
fn recording() -> Vec<(&'static str, i64, Vec<u8>)> {
    let mut out = Vec::new();
    for k in 0..4i64 {
        let t = 100 * k;
        out.push((REALSENSE_DEPTH_TOPIC, t + 1, to_cdr(&depth(at_ms(t), 1000 + k as u16))));
        out.push((REALSENSE_CAMERA_INFO_TOPIC, t + 2, to_cdr(&info(at_ms(t)))));
        if k != 2 {
            let logged = if k == 1 { t - 1 } else { t + 6 };
            out.push((REALSENSE_COLOR_TOPIC, logged, to_cdr(&color(at_ms(t + 5), 10 * k as u8))));
        }
    }
    out.push(("/odom", 50, vec![0, 1, 0, 0]));
    out
}

/// Writes `recording()` (in the order given, log times as given) as an MCAP file.
fn write_mcap(path: &Path, chunked: bool) {
    write_mcap_compressed(path, chunked, None);
}

/// [`write_mcap`] with its chunks compressed by `compression`.
fn write_mcap_compressed(path: &Path, chunked: bool, compression: Option<mcap::Compression>) {
    let file = BufWriter::new(std::fs::File::create(path).unwrap());
    let mut writer =
        mcap::WriteOptions::new().use_chunks(chunked).compression(compression).profile("ros2").create(file).unwrap();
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
        let log_time = at_ms(ms).as_nanos() as u64;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: sequence as u32,
            log_time,
            publish_time: log_time,
        };
        writer.write_to_known_channel(&header, &data).unwrap();
    }
    writer.finish().unwrap();
}

const METADATA: &str = "rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - FILE
  compression_format: ''
  compression_mode: ''
  topics_with_message_count:
  - message_count: 4
    topic_metadata:
      name: /camera/aligned_depth_to_color/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
  - message_count: 3
    topic_metadata:
      name: /camera/color/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
  - message_count: 4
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

fn bag_folder(dir: &Path, chunked: bool) -> PathBuf {
    let root = dir.join(if chunked { "chunked" } else { "plain" });
    std::fs::create_dir_all(&root).unwrap();
    write_mcap(&root.join("rec_0.mcap"), chunked);
    std::fs::write(root.join("metadata.yaml"), METADATA.replace("FILE", "rec_0.mcap")).unwrap();
    root
}

#[test]
fn written_bag_round_trips_in_log_time_order_and_pairs_by_stamp() {
    let dir = tempfile::tempdir().unwrap();
    for chunked in [true, false] {
        let root = bag_folder(dir.path(), chunked);
        for path in [root.clone(), root.join("rec_0.mcap")] {
            let bag = Bag::open(&path).unwrap();
            let counts: Vec<(String, u64)> = bag.topics().iter().map(|t| (t.name.clone(), t.message_count)).collect();
            assert!(
                counts.contains(&(REALSENSE_COLOR_TOPIC.into(), 3)) && counts.contains(&("/odom".into(), 1)),
                "{counts:?}"
            );

            // Every chosen message comes back byte for byte, sorted by log time.
            let chosen = [REALSENSE_COLOR_TOPIC, REALSENSE_DEPTH_TOPIC];
            let got: Vec<(String, u64, Vec<u8>)> = bag
                .messages(&chosen)
                .unwrap()
                .map(|m| m.unwrap())
                .map(|m| (m.topic.to_string(), m.log_time_ns, m.data))
                .collect();
            let mut expected: Vec<(String, u64, Vec<u8>)> = recording()
                .into_iter()
                .filter(|(t, _, _)| chosen.contains(t))
                .map(|(t, ms, d)| (t.to_string(), at_ms(ms).as_nanos() as u64, d))
                .collect();
            expected.sort_by_key(|e| e.1);
            assert_eq!(got, expected, "chunked {chunked}, {}", path.display());

            let mut frames = bag.frames(&FrameTopics::default(), 0.02).unwrap();
            let got: Vec<_> = frames.by_ref().map(|f| f.unwrap()).collect();
            // Frame 2 has no colour within 20 ms (the nearest is 95 ms off): skipped.
            assert_eq!(got.len(), 3);
            assert_eq!(frames.skipped().len(), 1, "{:?}", frames.skipped());
            assert!(
                frames.skipped()[0].contains("1000.200 s") && frames.skipped()[0].contains("95.0 ms off"),
                "{:?}",
                frames.skipped()
            );
            for (frame, k) in got.iter().zip([0u32, 1, 3]) {
                assert_eq!(frame.stamp, at_ms(100 * k as i64));
                assert_eq!(frame.depth.get(3, 2), (1000 + k) as f32 / 1000.0);
                assert_eq!(frame.color.get(0, 0), [10 * k as u8; 3]);
                assert_eq!((frame.camera.fx, frame.camera.width, frame.frame_id.as_str()), (3.0, 4, "cam"));
            }
            assert_eq!(got.iter().map(|f| f.index).collect::<Vec<_>>(), [0, 1, 2]);
        }
    }
}

fn error(path: &Path) -> String {
    let e = Bag::open(path).unwrap_err().to_string();
    assert!(!e.contains('\n'), "{e}");
    e
}

#[test]
fn bad_bags_give_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = error(&dir.path().join("nope"));
    assert!(e.contains("nope") && e.contains("no such file or folder"), "{e}");

    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let e = error(&empty);
    assert!(e.contains("no metadata.yaml"), "{e}");

    let root = bag_folder(dir.path(), true);
    let meta = root.join("metadata.yaml");
    std::fs::write(
        &meta,
        METADATA.replace("FILE", "rec_0.mcap").replace("compression_format: ''", "compression_format: zstd"),
    )
    .unwrap();
    let e = error(&root);
    assert!(e.contains("compressed with zstd") && e.contains("metadata.yaml"), "{e}");
    std::fs::write(
        &meta,
        METADATA.replace("FILE", "rec_0.mcap").replace("storage_identifier: mcap", "storage_identifier: sqlite3"),
    )
    .unwrap();
    assert!(error(&root).contains("storage \"sqlite3\" is not supported"));
    std::fs::write(&meta, METADATA.replace("FILE", "rec_1.mcap")).unwrap();
    let e = error(&root);
    assert!(e.contains("rec_1.mcap") && e.contains("missing"), "{e}");
    std::fs::write(&meta, "rosbag2_bagfile_information: [1, 2]\n").unwrap();
    assert!(error(&root).contains("not rosbag2 metadata"));
    std::fs::write(&meta, METADATA.replace("FILE", "rec_0.mcap")).unwrap();

    let not_mcap = dir.path().join("frames.csv");
    std::fs::write(&not_mcap, "color,depth,u,v\n").unwrap();
    assert!(error(&not_mcap).contains("not an MCAP file"));

    let bag = Bag::open(&root).unwrap();
    let e = bag.messages(&["/camera/depth/image_rect_raw"]).err().unwrap().to_string();
    assert!(
        e.contains("no topic /camera/depth/image_rect_raw")
            && e.contains("/camera/color/image_raw (sensor_msgs/msg/Image)")
            && e.contains("/odom"),
        "{e}"
    );
    let topics = FrameTopics { camera_info: "/odom".into(), ..Default::default() };
    let e = bag.frames(&topics, 0.02).err().unwrap().to_string();
    assert!(e.contains("topic /odom is nav_msgs/msg/Odometry, not sensor_msgs/msg/CameraInfo"), "{e}");

    // A frame whose message is not a valid CDR image is an error naming the topic.
    let topics =
        FrameTopics { color: REALSENSE_DEPTH_TOPIC.into(), depth: REALSENSE_COLOR_TOPIC.into(), ..Default::default() };
    let e = bag.frames(&topics, 0.02).unwrap().find_map(|f| f.err()).unwrap().to_string();
    assert!(e.contains("/camera/color/image_raw") && e.contains("is not depth"), "{e}");

    // A truncated file: its messages up to the damage, which is named (as on the sample bag
    // below), never a panic.
    let bytes = std::fs::read(root.join("rec_0.mcap")).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let mut messages = Bag::open(&cut).unwrap().messages(&[REALSENSE_DEPTH_TOPIC]).unwrap();
    let read = messages.by_ref().collect::<Result<Vec<_>, _>>().unwrap();
    let all = Bag::open(&root.join("rec_0.mcap")).unwrap().messages(&[REALSENSE_DEPTH_TOPIC]).unwrap().count();
    assert!(read.len() < all && messages.damage().len() == 1, "{} of {all}: {:?}", read.len(), messages.damage());
    assert!(messages.damage()[0].contains(&format!("of {} (", bytes.len() / 2)), "{:?}", messages.damage());
}

#[test]
fn a_bag_cut_short_replays_up_to_the_damage_and_says_where() {
    // The sample bag's MCAP cut at 7,000,000 of its 7,688,848 bytes (a recording stopped by a
    // crash or a full disk: no summary, no footer), alone and in its folder.
    let root = sample_bag();
    let whole = std::fs::read(root.join("sample_bag.mcap")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("cut");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(root.join("metadata.yaml"), folder.join("metadata.yaml")).unwrap();
    let cut = folder.join("sample_bag.mcap");
    std::fs::write(&cut, &whole[..7_000_000]).unwrap();
    let all = [REALSENSE_COLOR_TOPIC, REALSENSE_DEPTH_TOPIC, REALSENSE_CAMERA_INFO_TOPIC];
    let complete: Vec<_> = Bag::open(&root).unwrap().messages(&all).unwrap().map(|m| m.unwrap()).collect();
    for path in [folder.clone(), cut.clone()] {
        let bag = Bag::open(&path).unwrap();
        let mut messages = bag.messages(&all).unwrap();
        let read: Vec<_> = messages.by_ref().map(|m| m.unwrap()).collect();
        // The messages before the damage, as the whole file has them.
        assert!(!read.is_empty() && read.len() < complete.len(), "{} of {}", read.len(), complete.len());
        for (a, b) in read.iter().zip(&complete) {
            assert_eq!((&a.topic, a.log_time_ns, &a.data), (&b.topic, b.log_time_ns, &b.data));
        }
        let damage = messages.damage();
        assert_eq!(damage.len(), 1, "{damage:?}");
        let note = &damage[0];
        assert!(note.contains(&format!("replayed the {} messages before it", read.len())), "{note}");
        let after: u64 = note.split("after byte ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        // The bytes of the records read whole: every message read lies inside them.
        let payload: usize = read.iter().map(|m| m.data.len()).sum();
        assert!(after as usize >= payload && after < 7_000_000, "{note}");
        assert!(note.contains("sample_bag.mcap: cut short or damaged") && note.contains("of 7000000"), "{note}");
        // Paired into frames up to it.
        let mut frames = bag.frames(&FrameTopics::default(), 0.01).unwrap();
        let n = frames.by_ref().collect::<Result<Vec<_>, _>>().unwrap().len();
        assert!((1..5).contains(&n) && frames.damage().len() == 1, "{n} frames");
    }
}
