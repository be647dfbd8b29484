use std::path::PathBuf;

/// What can go wrong estimating a diameter; each message names the input and what to do.
#[derive(Debug, thiserror::Error)]
pub enum CylinderError {
    /// Reading the images or their metadata failed.
    #[error(transparent)]
    Rgbd(#[from] rung_rgbd::RgbdError),
    /// No depth reading near the click.
    #[error("no depth reading within {radius_px} px of pixel ({u:.1}, {v:.1}); click on the cylinder where the depth image has readings")]
    NoDepthAtClick {
        /// The clicked column (px).
        u: f64,
        /// The clicked row (px).
        v: f64,
        /// How far around the click readings were searched (px).
        radius_px: u32,
    },
    /// Too few points inside the sphere at the click.
    #[error("only {found} depth points inside the {sphere_mm:.0} mm sphere at pixel ({u:.1}, {v:.1}) (at least {needed} needed); the depth failed there or the click is off the cylinder")]
    TooFewPoints {
        /// The clicked column (px).
        u: f64,
        /// The clicked row (px).
        v: f64,
        /// Points found inside the sphere.
        found: usize,
        /// Points the estimate needs.
        needed: usize,
        /// The sphere's diameter (mm).
        sphere_mm: f64,
    },
    /// The cylinder points too nearly along the viewing ray for the count's correction.
    #[error("the cylinder at pixel ({u:.1}, {v:.1}) points {angle_deg:.0} deg from the viewing ray; its count cannot be corrected beyond {limit_deg:.0} deg, view it more from the side")]
    AlongTheRay {
        /// The clicked column (px).
        u: f64,
        /// The clicked row (px).
        v: f64,
        /// The axis's angle from the viewing ray (deg).
        angle_deg: f64,
        /// The largest angle the count is corrected for (deg).
        limit_deg: f64,
    },
    /// The points at the click are not elongated like a cylinder's.
    #[error("the points in the sphere at pixel ({u:.1}, {v:.1}) are not elongated like a cylinder (elongation {elongation:.2}, at least {needed:.2} needed); click on the cylinder, not on a wall or a blob")]
    NotACylinder {
        /// The clicked column (px).
        u: f64,
        /// The clicked row (px).
        v: f64,
        /// The points' elongation (largest over second principal spread).
        elongation: f64,
        /// The elongation a cylinder shows at least.
        needed: f64,
    },
    /// The image-edge estimate failed.
    #[error("edge estimate at pixel ({u:.1}, {v:.1}) failed: {reason}")]
    EdgeFailed {
        /// The clicked column (px).
        u: f64,
        /// The clicked row (px).
        v: f64,
        /// Why.
        reason: String,
    },
    /// No frame of a fusion window gave an estimate.
    #[error("none of the {frames} frames of the window has a valid point-count or edge estimate ({point_failed} point counts failed, {edge_failed} edge estimates failed); check the depth and colour images at the click, or fuse more frames")]
    NoValidFrames {
        /// Frames in the window.
        frames: usize,
        /// Frames whose point-count estimate failed.
        point_failed: usize,
        /// Frames whose edge estimate failed.
        edge_failed: usize,
    },
    /// A settings file is unreadable or out of range.
    #[error("{path}: {message}")]
    Config {
        /// The settings file.
        path: PathBuf,
        /// What is wrong in it.
        message: String,
    },
    /// The calibration could not be fitted or read; the message says why.
    #[error("calibration: {0}")]
    Calibration(String),
}
