//! `std_msgs`: the header every stamped message starts with, colours, and `Bool` and `String`.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::cdr::{ros_message, ros_string};

/// `std_msgs/msg/Header`: when the data was measured and in which frame.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When the data was acquired (for an image, its acquisition time).
    pub stamp: Time,
    /// The coordinate frame the data is expressed in.
    #[serde(with = "ros_string")]
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "Header");

/// `std_msgs/msg/ColorRGBA`: components in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red, in `[0, 1]`.
    pub r: f32,
    /// Green, in `[0, 1]`.
    pub g: f32,
    /// Blue, in `[0, 1]`.
    pub b: f32,
    /// Alpha (opacity: 0 transparent, 1 opaque).
    pub a: f32,
}
ros_message!(ColorRGBA, "std_msgs", "ColorRGBA");

/// `std_msgs/msg/Bool`: the operator's go-ahead on `/rung/confirm`.
///
/// ```
/// use rung_msgs::{from_cdr, to_cdr, std_msgs::Bool};
/// assert_eq!(to_cdr(&Bool { data: true }), [0, 1, 0, 0, 1]);
/// assert!(from_cdr::<Bool>(&[0, 1, 0, 0, 2]).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Bool {
    /// The value.
    pub data: bool,
}
ros_message!(Bool, "std_msgs", "Bool");

/// `std_msgs/msg/String` (named `StringMsg` here so it does not shadow `String`): the simulated
/// robot's verdict as JSON.
///
/// ```
/// use rung_msgs::{from_cdr, to_cdr, std_msgs::StringMsg};
/// let m = StringMsg { data: "ok".into() };
/// assert_eq!(to_cdr(&m), [0, 1, 0, 0, 3, 0, 0, 0, b'o', b'k', 0]);
/// assert_eq!(from_cdr::<StringMsg>(&to_cdr(&m)).unwrap(), m);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text (UTF-8).
    #[serde(with = "ros_string")]
    pub data: String,
}
ros_message!(StringMsg, "std_msgs", "String");
