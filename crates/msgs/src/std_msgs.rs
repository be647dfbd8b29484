//! `std_msgs`: the header every stamped message starts with, and colours.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::cdr::{ros_message, ros_string};

/// `std_msgs/msg/Header`: when the data was measured and in which frame.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    #[serde(with = "ros_string")]
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "Header");

/// `std_msgs/msg/ColorRGBA`: components in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}
ros_message!(ColorRGBA, "std_msgs", "ColorRGBA");
