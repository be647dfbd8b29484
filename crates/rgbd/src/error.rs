use std::path::PathBuf;

/// Everything that can go wrong reading or using RGB-D data; each message names the input and
/// what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum RgbdError {
    #[error("{path}: {source} (check that the file exists and is readable)")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a readable PNG ({message})")]
    Image { path: PathBuf, message: String },
    #[error("{path}: depth PNG is {found}; depth must be a 16-bit single-channel PNG in millimetres (16UC1)")]
    DepthNot16Bit { path: PathBuf, found: String },
    #[error("{path}: colour PNG is {found}; colour must be 8-bit RGB, RGBA or grey")]
    ColorNot8Bit { path: PathBuf, found: String },
    #[error("{what}: image is {found_width}x{found_height} but {against} is {width}x{height}; record depth aligned to colour at the camera's resolution")]
    SizeMismatch { what: String, found_width: u32, found_height: u32, against: String, width: u32, height: u32 },
    #[error("pixel ({u}, {v}) is outside the {width}x{height} image; give u in [0, {width}) and v in [0, {height})")]
    PixelOutside { u: f64, v: f64, width: u32, height: u32 },
    #[error("{path}: malformed camera_info YAML: {message}")]
    CameraYaml { path: PathBuf, message: String },
    #[error("{path}: malformed frames CSV at line {line}: {message}")]
    Csv { path: PathBuf, line: u64, message: String },
    #[error("{what}: {message}")]
    Invalid { what: String, message: String },
    #[error("{path}: {message}")]
    Bag { path: PathBuf, message: String },
    /// A bag message that does not decode (the message error is part of this one's text).
    #[error("{what}: {error}")]
    Message { what: String, error: rung_msgs::MsgError },
}

impl RgbdError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RgbdError::Io { path: path.into(), source }
    }
}
