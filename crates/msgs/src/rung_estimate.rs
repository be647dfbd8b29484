//! `rung_msgs/msg/RungEstimate`: the stack's result, defined in `msg/RungEstimate.msg`.

use serde::{Deserialize, Serialize};

use crate::cdr::{ros_message, ros_string};
use crate::geometry_msgs::Pose;
use crate::std_msgs::Header;

/// A rung's fused diameter estimate (the paper's eq. 3 over a window of frames); the fields and
/// their order are those of `msg/RungEstimate.msg`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RungEstimate {
    /// Stamp of the newest fused frame; `frame_id` the camera's optical frame.
    pub header: Header,
    /// The rung's centre; the orientation's x axis lies along the rung's axis.
    pub pose: Pose,
    /// The fused diameter, m.
    pub diameter_m: f64,
    /// Mean of the point-count diameters over the window, m.
    pub point_mean_m: f64,
    /// Sample standard deviation of the point-count diameters over the window, m.
    pub point_std_m: f64,
    /// Mean of the image-edge diameters over the window, m.
    pub edge_mean_m: f64,
    /// Sample standard deviation of the image-edge diameters over the window, m.
    pub edge_std_m: f64,
    /// Weight of the point-count mean in `diameter_m` (eq. 3); `weight_point + weight_edge = 1`.
    pub weight_point: f64,
    /// Weight of the image-edge mean in `diameter_m` (eq. 3).
    pub weight_edge: f64,
    /// How many frames entered the estimate.
    pub frames_fused: u32,
    /// `point`, `edge` or `fused`.
    #[serde(with = "ros_string")]
    pub method: String,
}
ros_message!(RungEstimate, "rung_msgs", "RungEstimate");
