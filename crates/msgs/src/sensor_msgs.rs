//! `sensor_msgs`: images, camera calibration, joint states.

use serde::{Deserialize, Serialize};

use crate::cdr::{ros_bytes, ros_message, ros_string, ros_strings};
use crate::std_msgs::Header;

/// `sensor_msgs/msg/Image`: `height` rows of `step` bytes each in `data`.
///
/// `encoding` names the pixel layout (`16UC1`, `32FC1`, `rgb8`, `bgr8`, ...); `is_bigendian` the
/// byte order of multi-byte pixels.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Image {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    #[serde(with = "ros_string")]
    pub encoding: String,
    pub is_bigendian: u8,
    pub step: u32,
    #[serde(with = "ros_bytes")]
    pub data: Vec<u8>,
}
ros_message!(Image, "sensor_msgs", "Image");

/// `sensor_msgs/msg/CompressedImage`: `format` is `jpeg`, `png`, ...
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    #[serde(with = "ros_string")]
    pub format: String,
    #[serde(with = "ros_bytes")]
    pub data: Vec<u8>,
}
ros_message!(CompressedImage, "sensor_msgs", "CompressedImage");

/// `sensor_msgs/msg/RegionOfInterest`: all zeros means the full image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RegionOfInterest {
    pub x_offset: u32,
    pub y_offset: u32,
    pub height: u32,
    pub width: u32,
    pub do_rectify: bool,
}
ros_message!(RegionOfInterest, "sensor_msgs", "RegionOfInterest");

/// `sensor_msgs/msg/CameraInfo`: the calibration of the images published beside it.
///
/// `k` (3x3 intrinsics), `r` (3x3 rectification) and `p` (3x4 projection) are row-major.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraInfo {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    #[serde(with = "ros_string")]
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
    pub binning_x: u32,
    pub binning_y: u32,
    pub roi: RegionOfInterest,
}
ros_message!(CameraInfo, "sensor_msgs", "CameraInfo");

/// `sensor_msgs/msg/JointState`: `position`, `velocity` and `effort` are each empty or as long as
/// `name`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    #[serde(with = "ros_strings")]
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}
ros_message!(JointState, "sensor_msgs", "JointState");
