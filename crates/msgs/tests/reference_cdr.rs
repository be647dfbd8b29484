//! Byte-for-byte checks against the reference CDR files written by the `rosbags` library (an
//! independent ROS 2 serializer) in `tests/data/cdr`, round trips, and malformed input.

use std::path::PathBuf;

use proptest::prelude::*;
use rung_msgs::builtin_interfaces::{Duration, Time};
use rung_msgs::geometry_msgs::{
    Point, PointStamped, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image, JointState, RegionOfInterest};
use rung_msgs::std_msgs::{ColorRGBA, Header};
use rung_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use rung_msgs::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use rung_msgs::{from_cdr, to_cdr, MsgError, RosMessage, RungEstimate};

/// The reference encodings kept in the repository (`tests/data/cdr`, see its README).
fn cdr_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/cdr"))
}

fn header() -> Header {
    Header { stamp: Time { sec: 1_700_000_000, nanosec: 123_456_789 }, frame_id: "camera_color_optical_frame".into() }
}

fn pose() -> Pose {
    Pose {
        position: Point { x: 0.1, y: -0.2, z: 1.25 },
        orientation: Quaternion { x: 0.0, y: 0.0, z: 0.38268343236, w: 0.92387953251 },
    }
}

fn stamp(sec: i32, nanosec: u32, frame_id: &str) -> Header {
    Header { stamp: Time { sec, nanosec }, frame_id: frame_id.into() }
}

/// Encodes `value`, compares with the file named for `T` in the index, and decodes the file.
fn check<T: RosMessage + PartialEq + std::fmt::Debug>(index: &serde_json::Value, value: T) -> String {
    let entry = &index[T::ROS_TYPE];
    let file = entry["file"].as_str().unwrap_or_else(|| panic!("index.json has no entry for {}", T::ROS_TYPE));
    let bytes = std::fs::read(cdr_dir().join(file)).unwrap();
    assert_eq!(bytes.len() as u64, entry["bytes"].as_u64().unwrap(), "{file}: size differs from index.json");
    let encoded = to_cdr(&value);
    assert_eq!(encoded, bytes, "{}: our encoding differs from {file}", T::ROS_TYPE);
    assert_eq!(from_cdr::<T>(&bytes).unwrap(), value, "{}: decoding {file}", T::ROS_TYPE);
    file.to_string()
}

#[test]
fn every_reference_file_matches_byte_for_byte() {
    let dir = cdr_dir();
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    let mut checked = vec![
        check(&index, header()),
        check(
            &index,
            Image {
                header: header(),
                height: 2,
                width: 3,
                encoding: "16UC1".into(),
                is_bigendian: 0,
                step: 6,
                data: [0u16, 800, 801, 1500, 65535, 7].iter().flat_map(|d| d.to_le_bytes()).collect(),
            },
        ),
        check(
            &index,
            CameraInfo {
                header: header(),
                height: 480,
                width: 640,
                distortion_model: "plumb_bob".into(),
                d: vec![0.01, -0.02, 0.0, 0.0, 0.003],
                k: [570.3, 0.0, 319.5, 0.0, 570.3, 239.5, 0.0, 0.0, 1.0],
                r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                p: [570.3, 0.0, 319.5, 0.0, 0.0, 570.3, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0],
                binning_x: 0,
                binning_y: 0,
                roi: RegionOfInterest::default(),
            },
        ),
        check(&index, PointStamped { header: header(), point: Point { x: 0.05, y: 0.1, z: 0.9 } }),
        check(&index, PoseStamped { header: header(), pose: pose() }),
        check(
            &index,
            Twist { linear: Vector3 { x: 0.2, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: -0.5 } },
        ),
        check(
            &index,
            JointState {
                header: stamp(5, 0, ""),
                name: vec!["joint1".into(), "joint2".into()],
                position: vec![0.1, -0.2],
                velocity: vec![],
                effort: vec![],
            },
        ),
        check(
            &index,
            Odometry {
                header: stamp(5, 500, "odom"),
                child_frame_id: "base_footprint".into(),
                pose: PoseWithCovariance { pose: pose(), covariance: [0.0; 36] },
                twist: TwistWithCovariance {
                    twist: Twist {
                        linear: Vector3 { x: 0.2, y: 0.0, z: 0.0 },
                        angular: Vector3 { x: 0.0, y: 0.0, z: 0.1 },
                    },
                    covariance: [0.0; 36],
                },
            },
        ),
        check(
            &index,
            JointTrajectory {
                header: stamp(0, 0, ""),
                joint_names: vec!["joint1".into(), "joint2".into()],
                points: vec![
                    JointTrajectoryPoint {
                        positions: vec![0.0, 0.1],
                        velocities: vec![0.0, 0.0],
                        ..Default::default()
                    },
                    JointTrajectoryPoint {
                        positions: vec![0.5, 0.6],
                        time_from_start: Duration { sec: 1, nanosec: 500_000_000 },
                        ..Default::default()
                    },
                ],
            },
        ),
        check(
            &index,
            Marker {
                header: header(),
                ns: "rung".into(),
                id: 3,
                type_: Marker::CYLINDER,
                action: Marker::ADD,
                pose: pose(),
                scale: Vector3 { x: 0.032, y: 0.032, z: 0.4 },
                color: ColorRGBA { r: 0.1, g: 0.8, b: 0.2, a: 1.0 },
                ..Default::default()
            },
        ),
    ];
    // Every file in the folder (and in the index) has been compared.
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|name| name.ends_with(".cdr"))
        .collect();
    files.sort();
    checked.sort();
    assert_eq!(checked, files, "a reference file in {} is not checked here", dir.display());
    assert_eq!(index.as_object().unwrap().len(), files.len());
}

#[test]
fn type_names_follow_ros_and_dds() {
    assert_eq!(Image::ROS_TYPE, "sensor_msgs/msg/Image");
    assert_eq!(Image::DDS_TYPE, "sensor_msgs::msg::dds_::Image_");
    assert_eq!(MarkerArray::DDS_TYPE, "visualization_msgs::msg::dds_::MarkerArray_");
    assert_eq!(Time::ROS_TYPE, "builtin_interfaces/msg/Time");
    assert_eq!(RungEstimate::ROS_TYPE, "rung_msgs/msg/RungEstimate");
    assert_eq!(RungEstimate::DDS_TYPE, "rung_msgs::msg::dds_::RungEstimate_");
}

#[test]
fn rung_estimate_matches_its_msg_file() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/msg/RungEstimate.msg")).unwrap();
    let fields: Vec<(&str, &str)> = text
        .lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty())
        .map(|l| l.split_once(' ').unwrap())
        .collect();
    let expected = [
        ("std_msgs/Header", "header"),
        ("geometry_msgs/Pose", "pose"),
        ("float64", "diameter_m"),
        ("float64", "point_mean_m"),
        ("float64", "point_std_m"),
        ("float64", "edge_mean_m"),
        ("float64", "edge_std_m"),
        ("float64", "weight_point"),
        ("float64", "weight_edge"),
        ("uint32", "frames_fused"),
        ("string", "method"),
    ];
    assert_eq!(fields, expected);
    // Every field has its comment line.
    assert_eq!(text.lines().filter(|l| l.starts_with('#')).count(), expected.len() + 2);
    let estimate = RungEstimate { header: header(), method: "fused".into(), frames_fused: 5, ..Default::default() };
    // 4 header + Header (8 + 4 + 27) + pad to 8 (1) + Pose 56 + 7 float64 + uint32 + string (4 + 6).
    assert_eq!(to_cdr(&estimate).len(), 4 + 39 + 1 + 56 + 56 + 4 + 10);
    assert_eq!(from_cdr::<RungEstimate>(&to_cdr(&estimate)).unwrap(), estimate);
}

fn text() -> impl Strategy<Value = String> {
    "[a-z_/0-9\u{e9}\u{4e2d}]{0,12}"
}

fn any_header() -> impl Strategy<Value = Header> {
    (any::<i32>(), any::<u32>(), text())
        .prop_map(|(sec, nanosec, frame_id)| Header { stamp: Time { sec, nanosec }, frame_id })
}

fn finite() -> impl Strategy<Value = f64> {
    -1e6f64..1e6
}

proptest! {
    #[test]
    fn image_round_trips(header in any_header(), width in 0u32..9, height in 0u32..5, encoding in text(), big in 0u8..2, seed in any::<u8>()) {
        let step = width * 2;
        let data = (0..step * height).map(|i| (i as u8).wrapping_mul(seed)).collect();
        let image = Image { header, height, width, encoding, is_bigendian: big, step, data };
        prop_assert_eq!(from_cdr::<Image>(&to_cdr(&image)).unwrap(), image);
    }

    #[test]
    fn joint_state_round_trips(header in any_header(), name in prop::collection::vec(text(), 0..5), position in prop::collection::vec(finite(), 0..5), velocity in prop::collection::vec(finite(), 0..3)) {
        let state = JointState { header, name, position, velocity, effort: vec![] };
        prop_assert_eq!(from_cdr::<JointState>(&to_cdr(&state)).unwrap(), state);
    }

    #[test]
    fn marker_round_trips(header in any_header(), ns in text(), id in any::<i32>(), points in prop::collection::vec((finite(), finite(), finite()), 0..4), bytes in prop::collection::vec(any::<u8>(), 0..7), text_ in text(), flags in (any::<bool>(), any::<bool>())) {
        let marker = Marker {
            header: header.clone(),
            ns,
            id,
            type_: Marker::LINE_STRIP,
            action: Marker::MODIFY,
            points: points.iter().map(|&(x, y, z)| Point { x, y, z }).collect(),
            colors: points.iter().map(|&(x, _, _)| ColorRGBA { r: x as f32, g: 0.5, b: 0.0, a: 1.0 }).collect(),
            frame_locked: flags.0,
            texture_resource: text_.clone(),
            texture: CompressedImage { header, format: "png".into(), data: bytes.clone() },
            uv_coordinates: vec![UVCoordinate { u: 0.25, v: 0.75 }; bytes.len() % 3],
            text: text_,
            mesh_file: MeshFile { filename: "m.stl".into(), data: bytes },
            mesh_use_embedded_materials: flags.1,
            ..Default::default()
        };
        let bytes = to_cdr(&marker);
        prop_assert_eq!(&from_cdr::<Marker>(&bytes).unwrap(), &marker);
        let array = MarkerArray { markers: vec![marker.clone(), marker] };
        prop_assert_eq!(from_cdr::<MarkerArray>(&to_cdr(&array)).unwrap(), array);
    }

    #[test]
    fn no_prefix_of_a_message_decodes_and_none_panics(cut in 0usize..200) {
        let bytes = to_cdr(&JointState { header: header(), name: vec!["joint1".into()], position: vec![1.0], ..Default::default() });
        let cut = cut.min(bytes.len() - 1);
        prop_assert!(from_cdr::<JointState>(&bytes[..cut]).is_err());
    }
}

fn one_line(e: &MsgError) -> String {
    let text = e.to_string();
    assert!(!text.contains('\n'), "{text}");
    text
}

#[test]
fn big_endian_decodes_too() {
    // Header { stamp: 1 s 2 ns, frame_id: "ab" } in big-endian CDR.
    let bytes = [0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, b'a', b'b', 0];
    assert_eq!(from_cdr::<Header>(&bytes).unwrap(), stamp(1, 2, "ab"));
}

#[test]
fn malformed_input_gives_one_line_errors() {
    let good = to_cdr(&header());

    let e = from_cdr::<Header>(&good[..30]).unwrap_err();
    assert!(
        matches!(e, MsgError::Truncated { .. }) && one_line(&e).starts_with("std_msgs/msg/Header: truncated"),
        "{e}"
    );

    let e = from_cdr::<Header>(&good[..3]).unwrap_err();
    assert!(matches!(e, MsgError::NoHeader { len: 3, .. }), "{e}");

    let mut wrong = good.clone();
    wrong[1] = 0x07; // PL_CDR2_LE
    let e = from_cdr::<Header>(&wrong).unwrap_err();
    assert!(one_line(&e).contains("encapsulation [00, 07]") && one_line(&e).contains("std_msgs/msg/Header"), "{e}");

    // The string's last byte is not NUL.
    let mut no_nul = good.clone();
    *no_nul.last_mut().unwrap() = b'x';
    let e = from_cdr::<Header>(&no_nul).unwrap_err();
    assert!(one_line(&e).contains("not its NUL terminator"), "{e}");

    // The string's bytes are not UTF-8.
    let mut bad_utf8 = good.clone();
    bad_utf8[20] = 0xff;
    let e = from_cdr::<Header>(&bad_utf8).unwrap_err();
    assert!(one_line(&e).contains("not valid UTF-8"), "{e}");

    // A zero string length (no room even for the NUL).
    let zero = [0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0];
    assert!(one_line(&from_cdr::<Header>(&zero).unwrap_err()).contains("length 0"));

    // A sequence (the image data) claiming more bytes than the buffer holds.
    let image = to_cdr(&Image {
        header: header(),
        height: 1,
        width: 2,
        encoding: "mono8".into(),
        step: 2,
        data: vec![1, 2],
        ..Default::default()
    });
    let mut long = image.clone();
    let at = long.len() - 6; // the data's u32 count, then 2 bytes
    long[at..at + 4].copy_from_slice(&1_000_000u32.to_le_bytes());
    let e = from_cdr::<Image>(&long).unwrap_err();
    assert!(matches!(e, MsgError::Truncated { .. }), "{e}");
    // The same for a sequence of structs and of strings.
    let state = to_cdr(&JointState { header: stamp(0, 0, ""), name: vec!["a".into()], ..Default::default() });
    let mut long = state.clone();
    // 4 header + 8 stamp + 4 + 1 empty frame_id, padded to 20: the names' count.
    long[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
    // (the bytes after the one name are then read as names: an error either way)
    assert!(from_cdr::<JointState>(&long).is_err());
    let array = to_cdr(&MarkerArray { markers: vec![Marker::default()] });
    let mut long = array.clone();
    long[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(from_cdr::<MarkerArray>(&long).is_err());

    // A bool that is neither 0 nor 1.
    let roi = to_cdr(&RegionOfInterest { do_rectify: true, ..Default::default() });
    let mut bad_bool = roi.clone();
    *bad_bool.last_mut().unwrap() = 7;
    assert!(one_line(&from_cdr::<RegionOfInterest>(&bad_bool).unwrap_err()).contains("Boolean"));

    // Another type's bytes: a Header read as a Twist has bytes left over or runs short.
    let e = from_cdr::<Vector3>(&to_cdr(&PoseStamped { header: header(), pose: pose() })).unwrap_err();
    assert!(
        matches!(e, MsgError::TrailingBytes { .. }) && one_line(&e).contains("really a geometry_msgs/msg/Vector3"),
        "{e}"
    );
}
