//! Automatic rung detection after §V-E of Kawagoshi and Yamazaki: nobody points at the rung.
//!
//! The flow ([`Detector::detect`]): the depth image is cut into cells of 48x32 pixels
//! ([`GridConfig`] says how "48x32" is read); per cell the nearest reading and the readings
//! within a depth band of it; the PCA of their 3-D points; cells kept whose principal axis is
//! horizontal (gravity from the camera's [`MountingConfig`]), elongated, thin across and free
//! of a surface continuing behind; the kept cells' points clustered ([`euclidean_clusters`] on
//! a `kiddo` k-d tree, a capped sample of each cell's points); per cluster its centre, axis,
//! extent and point count, and the point-count diameter (`rung-cylinder`) at its middle's
//! pixel, which must be a rung's; the target by [`TargetRule`]. [`evaluate`] measures the
//! detections against the simulator's ground truth.
//!
//! Beyond the paper, for clutter: a kept cell's foreground must stand free (few readings in a
//! depth gap just behind it), or stand in front of a backdrop plane (a wall a few centimetres
//! behind a rung fills that gap: [`Backdrop`], whose readings the cluster's line scans and point
//! count then leave out), a cluster is extended pixel by pixel along its axis to the rails
//! (where readings around the axis outnumber those on it) and its axis refitted to those pixels
//! and laid level; it must be free-standing over its middle half (a table's or a box's edge has
//! its top face behind) and round on both sides of its axis, have no surface receding from its
//! outline beside it (a board's top or underside), lie across the line of sight, keep
//! its point-count sphere in the image, and measure 12-60 mm. Its centre is the visible surface's middle moved back along the ray by
//! `r pi / 4` (the visible surface's mean lies that far in front of the axis).
//!
//! **Subsampling** (the 3 ms budget of a 640x480 frame): a cell's statistics read every second
//! row (`row_step_px`); the clustering takes a cell's foreground on a 4-pixel grid
//! (`sample_step_px`) and grows each region through at most 6 nearest neighbours within the
//! radius; the line scans read every second pixel of every second line.
//!
//! Points are in the camera's optical frame (REP-103: x right, y down, z forward), in metres.
//!
//! ```
//! use rung_rgbd::{CameraModel, DepthImage};
//! let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
//! let detector = rung_detect::Detector::with_defaults(camera.clone()).unwrap();
//! // A 30 mm pipe 0.4 m long across the view 1.2 m ahead (its front surface), nothing behind it.
//! let mut depth = DepthImage::new(640, 480);
//! let level = rung_detect::MountingConfig { camera_pitch_down_deg: 0.0, camera_roll_deg: 0.0, camera_height_m: 1.0 };
//! rung_detect::paint_pipe(&camera, &mut depth, &nalgebra::Point3::new(0.0, 0.0, 1.2), &nalgebra::Vector3::x(), 0.03, 0.4);
//! let found = detector.detect(&depth, &level).unwrap();
//! let target = found.target_candidate().unwrap();
//! assert!((target.diameter_m - 0.03).abs() < 0.004);
//! assert!(target.axis.x > 0.99);
//! ```

mod backdrop;
mod beside;
mod cluster;
mod config;
mod detector;
mod error;
mod evaluate;
mod grid;
mod synthetic;

pub use backdrop::{Backdrop, PlaneSums};
pub use cluster::euclidean_clusters;
pub use config::{
    ClusterConfig, DetectionConfig, GridConfig, HorizontalityConfig, MountingConfig, RungConfig, TargetConfig,
    TargetRule,
};
pub use detector::{Candidate, Detection, Detector, Rejected, Target, OUTLINE_WIDENINGS};
pub use error::DetectError;
pub use evaluate::{
    evaluate, frame_mounting, match_frame, read_truth, DetectionReport, FrameOutcome, FrameTruth, TruthRung,
};
pub use grid::{Cell, CellVerdict, Moments};
pub use synthetic::paint_pipe;
