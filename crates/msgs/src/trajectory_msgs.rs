//! `trajectory_msgs`: joint trajectories for an arm controller.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::cdr::{ros_message, ros_strings};
use crate::std_msgs::Header;

/// `trajectory_msgs/msg/JointTrajectory`: every point lists the joints in `joint_names` order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// `stamp` is the reference time the points' `time_from_start` count from (zero: start on
    /// receipt); `frame_id` the coordinate frame.
    pub header: Header,
    /// The names of the active joints, in the order every point lists its values.
    #[serde(with = "ros_strings")]
    pub joint_names: Vec<String>,
    /// The waypoints, in time order.
    pub points: Vec<JointTrajectoryPoint>,
}
ros_message!(JointTrajectory, "trajectory_msgs", "JointTrajectory");

/// `trajectory_msgs/msg/JointTrajectoryPoint`: empty vectors are "not given".
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Joint positions relative to their zero: rad for revolute joints, m for prismatic ones.
    pub positions: Vec<f64>,
    /// Joint velocities: rad/s or m/s.
    pub velocities: Vec<f64>,
    /// Joint accelerations: rad/s² or m/s².
    pub accelerations: Vec<f64>,
    /// Torque (N·m, revolute joints) or force (N, prismatic joints) to apply at each joint.
    pub effort: Vec<f64>,
    /// When the joints should reach this point, counted from the trajectory's start.
    pub time_from_start: Duration,
}
ros_message!(JointTrajectoryPoint, "trajectory_msgs", "JointTrajectoryPoint");

/// `trajectory_msgs/msg/MultiDOFJointTrajectory`: a trajectory of multi-degree-of-freedom joints
/// (floating bases, planar joints); the stack sends none, but the controller's action carries
/// the field.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDOFJointTrajectory {
    /// When the trajectory starts (0: now) and its frame.
    pub header: Header,
    /// The joints each point lists, in order.
    #[serde(with = "ros_strings")]
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<MultiDOFJointTrajectoryPoint>,
}
ros_message!(MultiDOFJointTrajectory, "trajectory_msgs", "MultiDOFJointTrajectory");

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint`: each joint's transform and motion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDOFJointTrajectoryPoint {
    /// One transform per joint.
    pub transforms: Vec<crate::geometry_msgs::Transform>,
    /// One velocity per joint (may be empty).
    pub velocities: Vec<crate::geometry_msgs::Twist>,
    /// One acceleration per joint (may be empty).
    pub accelerations: Vec<crate::geometry_msgs::Twist>,
    /// Time from the trajectory's start.
    pub time_from_start: Duration,
}
ros_message!(MultiDOFJointTrajectoryPoint, "trajectory_msgs", "MultiDOFJointTrajectoryPoint");
