//! RGB-D core: the camera model, depth and colour images, back-projection, the dataset folder,
//! conversions from ROS 2 image and camera_info messages, and rosbag2 (MCAP) input ([`Bag`]).
//!
//! Points are in the camera's optical frame (REP-103: x right, y down, z forward), in metres.
//!
//! ```
//! use rung_rgbd::{CameraModel, DepthImage};
//! let camera = CameraModel::pinhole(640, 480, 570.0, 570.0, 319.5, 239.5);
//! let mut depth = DepthImage::new(640, 480);
//! depth.set(320, 240, 1.0);
//! let p = camera.back_project(320.0, 240.0, depth.get(320, 240) as f64);
//! assert!((p.z - 1.0).abs() < 1e-12 && (p.x - 0.5 / 570.0).abs() < 1e-12);
//! ```

mod bag;
mod camera;
mod camera_info;
mod color;
mod dataset;
mod depth;
mod error;
mod ros;

pub use bag::{
    Bag, BagFrame, BagFrames, BagMessage, FrameTopics, Messages, TopicInfo, METADATA_FILE, REALSENSE_CAMERA_INFO_TOPIC,
    REALSENSE_COLOR_TOPIC, REALSENSE_DEPTH_TOPIC,
};
pub use camera::{CameraModel, PixelRays};
pub use camera_info::{read_camera_info, write_camera_info};
pub use color::ColorImage;
pub use dataset::{Dataset, FrameRow, CAMERA_FILE, FRAMES_FILE};
pub use depth::DepthImage;
pub use error::RgbdError;
