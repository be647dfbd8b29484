use std::path::PathBuf;

/// Everything that can go wrong reading or using RGB-D data; each message names the input and
/// what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum RgbdError {
    /// Opening, reading, seeking in or writing a file failed.
    #[error("{path}: {source} (check that the file exists and is readable)")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A PNG does not decode (corrupt, or not an image), or an image cannot be encoded and saved.
    #[error("{path}: not a readable PNG ({message})")]
    Image {
        /// The PNG file.
        path: PathBuf,
        /// The `image` crate's description of the failure.
        message: String,
    },
    /// A depth PNG decodes but is not 16-bit single-channel (millimetres).
    #[error("{path}: depth PNG is {found}; depth must be a 16-bit single-channel PNG in millimetres (16UC1)")]
    DepthNot16Bit {
        /// The PNG file.
        path: PathBuf,
        /// Its layout, as `1-channel 8-bit`.
        found: String,
    },
    /// A colour PNG decodes but is not 8-bit RGB, RGBA, grey or grey with alpha.
    #[error("{path}: colour PNG is {found}; colour must be 8-bit RGB, RGBA or grey")]
    ColorNot8Bit {
        /// The PNG file.
        path: PathBuf,
        /// Its layout, as `3-channel 16-bit`.
        found: String,
    },
    /// An image's size differs from the camera's: a dataset PNG against `camera.yaml`, a bag
    /// image against its `camera_info`, an image handed to an estimator against its camera.
    #[error("{what}: image is {found_width}x{found_height} but {against} is {width}x{height}; record depth aligned to colour at the camera's resolution")]
    SizeMismatch {
        /// The image (a path, or a topic and stamp).
        what: String,
        /// The image's width, px.
        found_width: u32,
        /// The image's height, px.
        found_height: u32,
        /// What gives the expected size (the camera file, the `camera_info` topic, the camera).
        against: String,
        /// The expected width, px.
        width: u32,
        /// The expected height, px.
        height: u32,
    },
    /// A pixel lies outside the camera's image (see
    /// [`CameraModel::contains`](crate::CameraModel::contains)).
    #[error("pixel ({u}, {v}) is outside the {width}x{height} image; give u in [0, {width}) and v in [0, {height})")]
    PixelOutside {
        /// The pixel's column, px.
        u: f64,
        /// The pixel's row, px.
        v: f64,
        /// The image's width, px.
        width: u32,
        /// The image's height, px.
        height: u32,
    },
    /// A camera_info YAML file does not parse, or holds an unusable camera: a zero image size, a
    /// matrix of the wrong shape or with a non-finite value, a non-positive focal length, an
    /// unsupported distortion model.
    #[error("{path}: malformed camera_info YAML: {message}")]
    CameraYaml {
        /// The YAML file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// `frames.csv` cannot be read or written, lacks a required column or any row, or has a row
    /// with a bad value or a pixel outside the image.
    #[error("{path}: malformed frames CSV at line {line}: {message}")]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// The offending line (the header is line 1; 0 when writing, or when the reader cannot
        /// tell).
        line: u64,
        /// What is wrong with it.
        message: String,
    },
    /// An input that is readable but unusable: a dataset path that is not a folder, a buffer of
    /// the wrong length, an image message with an unsupported encoding or inconsistent sizes, a
    /// camera_info message with bad intrinsics, binning or a region of interest, an unknown column.
    #[error("{what}: {message}")]
    Invalid {
        /// The input (a path, a message and its topic, a column).
        what: String,
        /// What is wrong with it and what to do.
        message: String,
    },
    /// A bag cannot be opened or read: no such path, no or bad `metadata.yaml`, storage other
    /// than MCAP, compressed files or chunks, a listed file missing, not an MCAP file, a topic it
    /// lacks or of the wrong type.
    #[error("{path}: {message}")]
    Bag {
        /// The bag folder or `.mcap` file (or the file inside it at fault).
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A bag message that does not decode (the message error is part of this one's text).
    #[error("{what}: {error}")]
    Message {
        /// The message's topic and log time.
        what: String,
        /// Why its CDR does not decode.
        error: rung_msgs::MsgError,
    },
}

impl RgbdError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RgbdError::Io { path: path.into(), source }
    }
}
