use std::path::PathBuf;

/// What can go wrong estimating a diameter; each message names the input and what to do.
#[derive(Debug, thiserror::Error)]
pub enum CylinderError {
    #[error(transparent)]
    Rgbd(#[from] rung_rgbd::RgbdError),
    #[error("no depth reading within {radius_px} px of pixel ({u:.1}, {v:.1}); click on the cylinder where the depth image has readings")]
    NoDepthAtClick { u: f64, v: f64, radius_px: u32 },
    #[error("only {found} depth points inside the {sphere_mm:.0} mm sphere at pixel ({u:.1}, {v:.1}) (at least {needed} needed); the depth failed there or the click is off the cylinder")]
    TooFewPoints { u: f64, v: f64, found: usize, needed: usize, sphere_mm: f64 },
    #[error("the cylinder at pixel ({u:.1}, {v:.1}) points {angle_deg:.0} deg from the viewing ray; its count cannot be corrected beyond {limit_deg:.0} deg, view it more from the side")]
    AlongTheRay { u: f64, v: f64, angle_deg: f64, limit_deg: f64 },
    #[error("the points in the sphere at pixel ({u:.1}, {v:.1}) are not elongated like a cylinder (elongation {elongation:.2}, at least {needed:.2} needed); click on the cylinder, not on a wall or a blob")]
    NotACylinder { u: f64, v: f64, elongation: f64, needed: f64 },
    #[error("edge estimate at pixel ({u:.1}, {v:.1}) failed: {reason}")]
    EdgeFailed { u: f64, v: f64, reason: String },
    #[error("none of the {frames} frames of the window has a valid point-count or edge estimate ({point_failed} point counts failed, {edge_failed} edge estimates failed); check the depth and colour images at the click, or fuse more frames")]
    NoValidFrames { frames: usize, point_failed: usize, edge_failed: usize },
    #[error("{path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error("calibration: {0}")]
    Calibration(String),
}
