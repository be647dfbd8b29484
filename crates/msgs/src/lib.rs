//! ROS 2 messages the stack sends and receives, as serde types in the Humble/Jazzy layouts, with
//! byte-exact CDR: [`to_cdr`] gives the bytes a ROS 2 publisher sends (little endian, with the
//! encapsulation header), [`from_cdr`] reads them back and refuses malformed input with a
//! [`MsgError`].
//!
//! Modules follow ROS packages (`sensor_msgs::Image` is `sensor_msgs/msg/Image`); every type
//! implements [`RosMessage`] with its ROS and DDS type names. The stack's own result is
//! [`RungEstimate`] (`rung_msgs/msg/RungEstimate`, also a rosidl package beside this crate).
//!
//! ```
//! use rung_msgs::{from_cdr, to_cdr, RosMessage, sensor_msgs::Image};
//! let image = Image { height: 1, width: 2, encoding: "16UC1".into(), step: 4, data: vec![0, 0, 232, 3], ..Default::default() };
//! let bytes = to_cdr(&image);
//! assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
//! assert_eq!(from_cdr::<Image>(&bytes).unwrap(), image);
//! assert_eq!(Image::DDS_TYPE, "sensor_msgs::msg::dds_::Image_");
//! ```

mod cdr;

pub mod builtin_interfaces;
pub mod control_msgs;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod rosgraph_msgs;
mod rung_estimate;
mod rung_hook_action;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod trajectory_msgs;
pub mod visualization_msgs;

pub use cdr::{from_cdr, to_cdr, MsgError, RosMessage};
pub use rung_estimate::RungEstimate;
pub use rung_hook_action::{HookFeedback, HookGoal, HookResult};
