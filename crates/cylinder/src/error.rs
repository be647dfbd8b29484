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
    #[error("{path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error("calibration: {0}")]
    Calibration(String),
}
