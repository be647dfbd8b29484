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
