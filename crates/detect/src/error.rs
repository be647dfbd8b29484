use std::path::PathBuf;

/// What can go wrong detecting rungs; each message is one line naming the input and what to do.
#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    #[error(transparent)]
    Rgbd(#[from] rung_rgbd::RgbdError),
    #[error("{what}: the depth image has no valid reading (every pixel is 0); check the depth stream or the PNG (16-bit millimetres, 0 = no reading)")]
    NoDepth { what: String },
    #[error("{what}: depth image is {found_width}x{found_height} but the camera is {width}x{height}; record depth aligned to colour at the camera's resolution")]
    SizeMismatch { what: String, found_width: u32, found_height: u32, width: u32, height: u32 },
    #[error("{path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error("{what}: {message}")]
    Truth { what: String, message: String },
}
