//! Between the stack's types and the ROS messages: images and camera_info out of the simulated
//! camera, odometry and joint states of the simulated robot, the plan's arm trajectory in and
//! out of `trajectory_msgs/JointTrajectory`, stamps.

use std::time::{SystemTime, UNIX_EPOCH};

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rung_msgs::builtin_interfaces::{Duration, Time};
use rung_msgs::geometry_msgs::{
    Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3 as V3,
};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::Header;
use rung_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use rung_rgbd::{CameraModel, ColorImage, DepthImage};
use rung_robot::Pose2;

use crate::NodeError;

/// The wall clock as a ROS stamp.
pub fn now() -> Time {
    let d = SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default();
    Time { sec: d.as_secs() as i32, nanosec: d.subsec_nanos() }
}

/// A stamp as nanoseconds since the epoch.
pub fn time_ns(t: &Time) -> i64 {
    t.sec as i64 * 1_000_000_000 + t.nanosec as i64
}

/// Nanoseconds since the epoch as a stamp.
pub fn time_of_ns(ns: i64) -> Time {
    Time { sec: ns.div_euclid(1_000_000_000) as i32, nanosec: ns.rem_euclid(1_000_000_000) as u32 }
}

/// A header stamped `stamp` in `frame`.
pub fn header(stamp: Time, frame: &str) -> Header {
    Header { stamp, frame_id: frame.to_string() }
}

/// A colour image as `rgb8`.
pub fn color_msg(image: &ColorImage, header: Header) -> Image {
    Image {
        header,
        height: image.height,
        width: image.width,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: image.width * 3,
        data: image.data.clone(),
    }
}

/// A depth image as `16UC1` millimetres (0 = no reading), as RealSense and OpenNI publish.
pub fn depth_msg(image: &DepthImage, header: Header) -> Image {
    let data = image.to_millimetres().iter().flat_map(|d| d.to_le_bytes()).collect();
    Image {
        header,
        height: image.height,
        width: image.width,
        encoding: "16UC1".into(),
        is_bigendian: 0,
        step: image.width * 2,
        data,
    }
}

/// The camera as `sensor_msgs/CameraInfo`.
pub fn camera_info_msg(camera: &CameraModel, header: Header) -> CameraInfo {
    CameraInfo {
        header,
        height: camera.height,
        width: camera.width,
        distortion_model: if camera.distortion_model.is_empty() {
            "plumb_bob".into()
        } else {
            camera.distortion_model.clone()
        },
        d: if camera.distortion.is_empty() { vec![0.0; 5] } else { camera.distortion.clone() },
        k: [camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0],
        r: camera.rectification,
        p: camera.projection,
        ..Default::default()
    }
}

/// A pose message of an isometry.
pub fn pose_msg(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.coords;
    let t = p.translation.vector;
    Pose { position: Point { x: t.x, y: t.y, z: t.z }, orientation: Quaternion { x: q.x, y: q.y, z: q.z, w: q.w } }
}

/// The isometry of a pose message (a zero quaternion reads as the identity).
pub fn pose_iso(p: &Pose) -> Isometry3<f64> {
    let o = &p.orientation;
    let q = nalgebra::Quaternion::new(o.w, o.x, o.y, o.z);
    let rotation = if q.norm() > 1e-9 { UnitQuaternion::from_quaternion(q) } else { UnitQuaternion::identity() };
    Isometry3::from_parts(Vector3::new(p.position.x, p.position.y, p.position.z).into(), rotation)
}

/// A point message's point.
pub fn point(p: &Point) -> Point3<f64> {
    Point3::new(p.x, p.y, p.z)
}

/// A point message.
pub fn point_msg(p: &Point3<f64>) -> Point {
    Point { x: p.x, y: p.y, z: p.z }
}

/// Odometry of `base` (odom) moving at `v`, `omega`.
pub fn odometry_msg(base: &Pose2, v: f64, omega: f64, header: Header, child_frame: &str) -> Odometry {
    Odometry {
        header,
        child_frame_id: child_frame.into(),
        pose: PoseWithCovariance { pose: pose_msg(&base.isometry()), covariance: [0.0; 36] },
        twist: TwistWithCovariance {
            twist: Twist { linear: V3 { x: v, y: 0.0, z: 0.0 }, angular: V3 { x: 0.0, y: 0.0, z: omega } },
            covariance: [0.0; 36],
        },
    }
}

/// The planar pose of an odometry message (yaw of its quaternion).
pub fn odometry_pose(odom: &Odometry) -> Pose2 {
    let iso = pose_iso(&odom.pose.pose);
    let (_, _, yaw) = iso.rotation.euler_angles();
    Pose2::new(iso.translation.vector.x, iso.translation.vector.y, yaw)
}

/// Joint states of `names` at `positions`.
pub fn joint_state_msg(names: &[String], positions: &[f64], header: Header) -> JointState {
    JointState { header, name: names.to_vec(), position: positions.to_vec(), velocity: Vec::new(), effort: Vec::new() }
}

/// A transform message as an isometry.
pub fn transform_iso(t: &rung_msgs::geometry_msgs::Transform) -> Isometry3<f64> {
    let q = t.rotation;
    Isometry3::from_parts(
        Vector3::new(t.translation.x, t.translation.y, t.translation.z).into(),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// An isometry as a transform message.
pub fn transform_msg(p: &Isometry3<f64>) -> rung_msgs::geometry_msgs::Transform {
    let pose = pose_msg(p);
    rung_msgs::geometry_msgs::Transform {
        translation: V3 { x: pose.position.x, y: pose.position.y, z: pose.position.z },
        rotation: pose.orientation,
    }
}

/// `child`'s pose `p` in `header.frame_id` as a stamped transform.
pub fn transform_stamped(
    p: &Isometry3<f64>,
    header: Header,
    child: &str,
) -> rung_msgs::geometry_msgs::TransformStamped {
    rung_msgs::geometry_msgs::TransformStamped { header, child_frame_id: child.into(), transform: transform_msg(p) }
}

/// The positions of `names` in a joint state message, if it has them all.
pub fn joint_positions(state: &JointState, names: &[String]) -> Option<Vec<f64>> {
    names.iter().map(|n| state.name.iter().position(|m| m == n).and_then(|i| state.position.get(i).copied())).collect()
}

/// The part of the plan's arm trajectory between `start_s` and `end_s`, its times shifted to
/// start at 0, as a ROS message (positions, velocities, accelerations).
pub fn trajectory_msg(arm: &rung_plan::JointTrajectory, start_s: f64, end_s: f64, header: Header) -> JointTrajectory {
    let mut points: Vec<JointTrajectoryPoint> = arm
        .points
        .iter()
        .filter(|p| p.time_from_start_s >= start_s - 1e-9 && p.time_from_start_s <= end_s + 1e-9)
        .map(|p| JointTrajectoryPoint {
            positions: p.positions.clone(),
            velocities: p.velocities.clone(),
            accelerations: p.accelerations.clone(),
            effort: Vec::new(),
            time_from_start: Duration::from_secs_f64(p.time_from_start_s - start_s),
        })
        .collect();
    if points.is_empty() {
        points.push(JointTrajectoryPoint {
            positions: arm.positions_at(end_s),
            time_from_start: Duration::from_secs_f64(0.0),
            ..Default::default()
        });
    }
    JointTrajectory { header, joint_names: arm.joint_names.clone(), points }
}

/// A ROS trajectory as the plan's type, its joints reordered to `names`; refused (with the
/// reason) when it lacks a joint, has ragged points or times that go back.
pub fn trajectory_from_msg(msg: &JointTrajectory, names: &[String]) -> Result<rung_plan::JointTrajectory, NodeError> {
    trajectory_points(msg, names).map_err(|reason| NodeError::Rejected { what: "a JointTrajectory".into(), reason })
}

fn trajectory_points(msg: &JointTrajectory, names: &[String]) -> Result<rung_plan::JointTrajectory, String> {
    let index: Vec<usize> = names
        .iter()
        .map(|n| msg.joint_names.iter().position(|m| m == n).ok_or_else(|| format!("it has no joint {n}")))
        .collect::<Result<_, _>>()?;
    if msg.points.is_empty() {
        return Err("it has no points".into());
    }
    let mut points = Vec::with_capacity(msg.points.len());
    let mut last = f64::NEG_INFINITY;
    for (k, p) in msg.points.iter().enumerate() {
        if p.positions.len() != msg.joint_names.len() || p.positions.iter().any(|q| !q.is_finite()) {
            return Err(format!("point {k} has {} positions for {} joints", p.positions.len(), msg.joint_names.len()));
        }
        let t = p.time_from_start.as_secs_f64();
        if t < last {
            return Err(format!("point {k} goes back in time ({t:.3} s after {last:.3} s)"));
        }
        last = t;
        let pick = |v: &[f64]| {
            if v.len() == msg.joint_names.len() {
                index.iter().map(|&i| v[i]).collect()
            } else {
                Vec::new()
            }
        };
        points.push(rung_plan::TrajectoryPoint {
            positions: index.iter().map(|&i| p.positions[i]).collect(),
            velocities: pick(&p.velocities),
            accelerations: pick(&p.accelerations),
            time_from_start_s: t,
        });
    }
    Ok(rung_plan::JointTrajectory { joint_names: names.to_vec(), points })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_round_trip_through_the_rgbd_readers() {
        let mut depth = DepthImage::new(3, 2);
        depth.set(1, 0, 1.234);
        let msg = depth_msg(&depth, Header::default());
        assert_eq!((msg.step, msg.data.len()), (6, 12));
        assert_eq!(DepthImage::from_msg(&msg).unwrap().get(1, 0), 1.234);
        let mut color = ColorImage::new(2, 1);
        color.set(1, 0, [1, 2, 3]);
        assert_eq!(ColorImage::from_msg(&color_msg(&color, Header::default())).unwrap().get(1, 0), [1, 2, 3]);
        let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
        let back = CameraModel::from_camera_info(&camera_info_msg(&camera, Header::default())).unwrap();
        assert_eq!((back.fx, back.cx, back.width), (570.3, 319.5, 640));
    }

    #[test]
    fn odometry_keeps_the_planar_pose() {
        let base = Pose2::new(0.3, -0.2, 2.5);
        let back = odometry_pose(&odometry_msg(&base, 0.1, 0.0, Header::default(), "base_link"));
        assert!((back.x - 0.3).abs() < 1e-12 && (back.y + 0.2).abs() < 1e-12 && (back.theta - 2.5).abs() < 1e-12);
    }

    #[test]
    fn trajectories_are_cut_shifted_and_reordered() {
        let point = |t: f64, q: [f64; 2]| rung_plan::TrajectoryPoint {
            positions: q.to_vec(),
            velocities: vec![0.0; 2],
            accelerations: vec![0.0; 2],
            time_from_start_s: t,
        };
        let arm = rung_plan::JointTrajectory {
            joint_names: vec!["a".into(), "b".into()],
            points: vec![point(0.0, [0.0, 0.0]), point(1.0, [1.0, 2.0]), point(3.0, [2.0, 4.0])],
        };
        let msg = trajectory_msg(&arm, 1.0, 3.0, Header::default());
        assert_eq!(msg.points.len(), 2);
        assert_eq!(msg.points[1].time_from_start.as_secs_f64(), 2.0);
        let back = trajectory_from_msg(&msg, &["b".into(), "a".into()]).unwrap();
        assert_eq!(back.points[1].positions, [4.0, 2.0]);
        let err = trajectory_from_msg(&msg, &["c".into()]).unwrap_err().to_string();
        assert!(err.contains("no joint c"), "{err}");
    }
}
