//! `geometry_msgs`: points, poses, twists (REP-103 units: metres, radians, seconds).

use serde::{Deserialize, Serialize};

use crate::cdr::{ros_array, ros_message, ros_string};
use crate::std_msgs::Header;

/// `geometry_msgs/msg/Point`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x coordinate, m.
    pub x: f64,
    /// y coordinate, m.
    pub y: f64,
    /// z coordinate, m.
    pub z: f64,
}
ros_message!(Point, "geometry_msgs", "Point");

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component (in the unit of what the vector holds: m, m/s, rad/s, ...).
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}
ros_message!(Vector3, "geometry_msgs", "Vector3");

/// `geometry_msgs/msg/Quaternion`; the default is the identity (`w = 1`), as in ROS.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x of the vector part.
    pub x: f64,
    /// y of the vector part.
    pub y: f64,
    /// z of the vector part.
    pub z: f64,
    /// The scalar part.
    pub w: f64,
}
ros_message!(Quaternion, "geometry_msgs", "Quaternion");

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// The origin of the posed frame, m.
    pub position: Point,
    /// The orientation of the posed frame, a unit quaternion.
    pub orientation: Quaternion,
}
ros_message!(Pose, "geometry_msgs", "Pose");

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// The pose's time and the frame it is expressed in.
    pub header: Header,
    /// The pose, in `header.frame_id`.
    pub pose: Pose,
}
ros_message!(PoseStamped, "geometry_msgs", "PoseStamped");

/// `geometry_msgs/msg/PointStamped` (what RViz's "Publish Point" sends on `/clicked_point`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointStamped {
    /// The point's time and the frame it is expressed in.
    pub header: Header,
    /// The point, in `header.frame_id`, m.
    pub point: Point,
}
ros_message!(PointStamped, "geometry_msgs", "PointStamped");

/// `geometry_msgs/msg/Twist`: linear (m/s) and angular (rad/s) velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity about x, y and z, rad/s.
    pub angular: Vector3,
}
ros_message!(Twist, "geometry_msgs", "Twist");

/// `geometry_msgs/msg/PoseWithCovariance`: row-major 6x6 covariance of (x, y, z, rot x, rot y,
/// rot z).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The estimated pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance of (x, y, z, rotation about X, rotation about Y, rotation about
    /// Z), the rotations about fixed axes; m² and rad².
    #[serde(with = "ros_array")]
    pub covariance: [f64; 36],
}
ros_message!(PoseWithCovariance, "geometry_msgs", "PoseWithCovariance");

impl Default for PoseWithCovariance {
    fn default() -> Self {
        PoseWithCovariance { pose: Pose::default(), covariance: [0.0; 36] }
    }
}

/// `geometry_msgs/msg/TwistWithCovariance`: row-major 6x6 covariance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The estimated twist.
    pub twist: Twist,
    /// Row-major 6x6 covariance of (vx, vy, vz, ωx, ωy, ωz), (m/s)² and (rad/s)².
    #[serde(with = "ros_array")]
    pub covariance: [f64; 36],
}
ros_message!(TwistWithCovariance, "geometry_msgs", "TwistWithCovariance");

impl Default for TwistWithCovariance {
    fn default() -> Self {
        TwistWithCovariance { twist: Twist::default(), covariance: [0.0; 36] }
    }
}

/// `geometry_msgs/msg/Transform`: a translation, then a rotation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// Translation (m).
    pub translation: Vector3,
    /// Rotation (unit quaternion).
    pub rotation: Quaternion,
}
ros_message!(Transform, "geometry_msgs", "Transform");

/// `geometry_msgs/msg/TransformStamped`: the pose of `child_frame_id` in `header.frame_id` at
/// `header.stamp` (it maps points from the child frame to the parent).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// The parent frame and the time the transform holds at.
    pub header: Header,
    /// The child frame.
    #[serde(with = "ros_string")]
    pub child_frame_id: String,
    /// The child frame's pose in the parent.
    pub transform: Transform,
}
ros_message!(TransformStamped, "geometry_msgs", "TransformStamped");
