use std::path::PathBuf;

/// What can go wrong detecting rungs; each message is one line naming the input and what to do.
#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    /// Reading the dataset or its images failed.
    #[error(transparent)]
    Rgbd(#[from] rung_rgbd::RgbdError),
    /// The depth image has no valid reading (every pixel is 0).
    #[error("{what}: the depth image has no valid reading (every pixel is 0); check the depth stream or the PNG (16-bit millimetres, 0 = no reading)")]
    NoDepth {
        /// The image.
        what: String,
    },
    /// The depth image's size differs from the detector's camera.
    #[error("{what}: depth image is {found_width}x{found_height} but the camera is {width}x{height}; record depth aligned to colour at the camera's resolution")]
    SizeMismatch {
        /// The image.
        what: String,
        /// The image's width, px.
        found_width: u32,
        /// The image's height, px.
        found_height: u32,
        /// The camera's width, px.
        width: u32,
        /// The camera's height, px.
        height: u32,
    },
    /// A detection config cannot be read, does not parse (an unknown field, a wrong type), or
    /// holds a setting out of its range.
    #[error("{path}: {message}")]
    Config {
        /// The TOML file (`detection config` for settings checked by
        /// [`DetectionConfig::validate`](crate::DetectionConfig::validate)).
        path: PathBuf,
        /// What is wrong, naming the setting.
        message: String,
    },
    /// A frame has no `truth` column, or its truth sidecar is missing or malformed.
    #[error("{what}: {message}")]
    Truth {
        /// The sidecar's path, or the `frames.csv` line.
        what: String,
        /// What is wrong.
        message: String,
    },
}
