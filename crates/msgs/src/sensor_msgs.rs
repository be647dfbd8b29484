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
    /// `stamp` is the acquisition time of the image; `frame_id` the camera's optical frame
    /// (origin at the optical centre, x right, y down, z forward into the scene).
    pub header: Header,
    /// Image height: the number of rows, px.
    pub height: u32,
    /// Image width: the number of columns, px.
    pub width: u32,
    /// Pixel encoding: channel meaning, ordering and size (`image_encodings.hpp` names).
    #[serde(with = "ros_string")]
    pub encoding: String,
    /// Nonzero when multi-byte pixel values are big endian.
    pub is_bigendian: u8,
    /// Full row length, bytes.
    pub step: u32,
    /// The pixels, `step * height` bytes, row after row.
    #[serde(with = "ros_bytes")]
    pub data: Vec<u8>,
}
ros_message!(Image, "sensor_msgs", "Image");

/// `sensor_msgs/msg/CompressedImage`: `format` is `jpeg`, `png`, ...
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// `stamp` is the acquisition time of the image; `frame_id` the camera's optical frame.
    pub header: Header,
    /// The compression format: `jpeg`, `png` or `tiff` (for `compressed_image_transport`,
    /// prefixed with the raw encoding, `rgb8; jpeg compressed bgr8`).
    #[serde(with = "ros_string")]
    pub format: String,
    /// The compressed image buffer.
    #[serde(with = "ros_bytes")]
    pub data: Vec<u8>,
}
ros_message!(CompressedImage, "sensor_msgs", "CompressedImage");

/// `sensor_msgs/msg/RegionOfInterest`: all zeros means the full image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RegionOfInterest {
    /// Leftmost pixel column of the ROI (0 if it includes the image's left edge).
    pub x_offset: u32,
    /// Topmost pixel row of the ROI (0 if it includes the image's top edge).
    pub y_offset: u32,
    /// Height of the ROI, px.
    pub height: u32,
    /// Width of the ROI, px.
    pub width: u32,
    /// True when a distinct rectified ROI should be computed from this raw one (typically true
    /// for a captured subwindow, false for the full image).
    pub do_rectify: bool,
}
ros_message!(RegionOfInterest, "sensor_msgs", "RegionOfInterest");

/// `sensor_msgs/msg/CameraInfo`: the calibration of the images published beside it.
///
/// `k` (3x3 intrinsics), `r` (3x3 rectification) and `p` (3x4 projection) are row-major.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraInfo {
    /// `stamp` is the acquisition time of the image; `frame_id` the camera's optical frame.
    pub header: Header,
    /// Height of the images the camera was calibrated with, px (normally the full resolution).
    pub height: u32,
    /// Width of the images the camera was calibrated with, px.
    pub width: u32,
    /// The distortion model `d` belongs to: `plumb_bob`, `rational_polynomial`, ...
    #[serde(with = "ros_string")]
    pub distortion_model: String,
    /// The distortion parameters, as many as the model has: `plumb_bob` (k1, k2, t1, t2, k3),
    /// `rational_polynomial` (k1, k2, t1, t2, k3, k4, k5, k6).
    pub d: Vec<f64>,
    /// The 3x3 row-major intrinsic matrix of the raw (distorted) images,
    /// `[fx 0 cx; 0 fy cy; 0 0 1]`, px.
    pub k: [f64; 9],
    /// The 3x3 row-major rectification matrix (stereo cameras only; identity otherwise): the
    /// rotation that aligns the camera frame with the ideal stereo image plane.
    pub r: [f64; 9],
    /// The 3x4 row-major projection matrix of the rectified images,
    /// `[fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]`, px (`Tx = Ty = 0` for a monocular camera).
    pub p: [f64; 12],
    /// Horizontal binning (pixels combined into one); 0 and 1 both mean none.
    pub binning_x: u32,
    /// Vertical binning; 0 and 1 both mean none.
    pub binning_y: u32,
    /// The subwindow of the full resolution the images are, in unbinned pixels; all zeros is the
    /// full image.
    pub roi: RegionOfInterest,
}
ros_message!(CameraInfo, "sensor_msgs", "CameraInfo");

/// `sensor_msgs/msg/JointState`: `position`, `velocity` and `effort` are each empty or as long as
/// `name`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// `stamp` is when the joint states were measured.
    pub header: Header,
    /// The joints' names.
    #[serde(with = "ros_strings")]
    pub name: Vec<String>,
    /// Joint positions in `name` order: rad for revolute joints, m for prismatic ones.
    pub position: Vec<f64>,
    /// Joint velocities in `name` order: rad/s or m/s.
    pub velocity: Vec<f64>,
    /// Joint efforts in `name` order: N·m for revolute joints, N for prismatic ones.
    pub effort: Vec<f64>,
}
ros_message!(JointState, "sensor_msgs", "JointState");
