//! `nav_msgs`: odometry.

use serde::{Deserialize, Serialize};

use crate::cdr::{ros_message, ros_string};
use crate::geometry_msgs::{PoseWithCovariance, TwistWithCovariance};
use crate::std_msgs::Header;

/// `nav_msgs/msg/Odometry`: the pose in `header.frame_id`, the twist in `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// The estimate's time; `frame_id` is the pose's parent frame (typically REP-105 `odom`).
    pub header: Header,
    /// The frame the pose places (typically `base_link`); the twist is expressed in it.
    #[serde(with = "ros_string")]
    pub child_frame_id: String,
    /// The pose of `child_frame_id` in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// The velocity of `child_frame_id`, expressed in `child_frame_id`.
    pub twist: TwistWithCovariance,
}
ros_message!(Odometry, "nav_msgs", "Odometry");
