//! `tf2_msgs`: the transforms on `/tf` and `/tf_static`.

use serde::{Deserialize, Serialize};

use crate::cdr::ros_message;
use crate::geometry_msgs::TransformStamped;

/// `tf2_msgs/msg/TFMessage`: transforms between frames, each stamped (static ones on
/// `/tf_static`, latched: transient-local).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    /// Each transform takes a point from `child_frame_id` to `header.frame_id`.
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs", "TFMessage");
