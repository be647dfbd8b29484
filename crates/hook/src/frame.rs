//! What the robot senses: a camera frame with the camera's pose at its stamp, and the robot's
//! own state.

use nalgebra::Isometry3;
use rung_rgbd::{ColorImage, DepthImage};
use rung_robot::Pose2;

/// One aligned colour and depth pair, and where the camera was when it was taken.
#[derive(Debug, Clone)]
pub struct RgbdFrame {
    /// Depth in metres (0: no reading), aligned to the colour image.
    pub depth: DepthImage,
    /// The colour image; `None` when none came with the depth (the edge estimate is skipped).
    pub color: Option<ColorImage>,
    /// The camera's optical frame in `odom` at the frame's stamp, as the robot believes it
    /// (odometry and the camera mount).
    pub camera_odom: Isometry3<f64>,
    /// The frame's stamp (ns on the robot's clock).
    pub stamp_ns: i64,
}

/// The robot's state as its own sensors report it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSnapshot {
    /// base_link in `odom` (what odometry believes).
    pub base_odom: Pose2,
    /// The arm's joint positions (rad, joint1..joint6), as the encoders read them.
    pub arm: Vec<f64>,
    /// Distance the wheels have rolled since the robot started (m; the mean of both wheels'
    /// absolute travel): what odometry's drift grows with.
    pub travelled_m: f64,
}
