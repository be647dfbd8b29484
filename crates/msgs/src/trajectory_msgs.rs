//! `trajectory_msgs`: joint trajectories for an arm controller.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::cdr::{ros_message, ros_strings};
use crate::std_msgs::Header;

/// `trajectory_msgs/msg/JointTrajectory`: every point lists the joints in `joint_names` order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    pub header: Header,
    #[serde(with = "ros_strings")]
    pub joint_names: Vec<String>,
    pub points: Vec<JointTrajectoryPoint>,
}
ros_message!(JointTrajectory, "trajectory_msgs", "JointTrajectory");

/// `trajectory_msgs/msg/JointTrajectoryPoint`: empty vectors are "not given".
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    pub effort: Vec<f64>,
    pub time_from_start: Duration,
}
ros_message!(JointTrajectoryPoint, "trajectory_msgs", "JointTrajectoryPoint");
