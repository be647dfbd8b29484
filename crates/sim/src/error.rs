use std::path::PathBuf;

use rung_rgbd::RgbdError;

/// Everything that can go wrong configuring or running the simulator; each message is one line
/// naming the input and what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{path}: {error} (check that the sensor config exists and is readable)")]
    /// A sensor config that could not be read.
    ConfigIo {
        /// The file.
        path: PathBuf,
        /// Why it could not be read.
        error: std::io::Error,
    },
    #[error("{source_name}: malformed sensor config: {message}")]
    /// A sensor config that is not valid TOML or does not match the settings' shape.
    ConfigSyntax {
        /// The file, or what the text came from.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    #[error("{source_name}: {field} is {value}; {expected}")]
    /// A setting outside the range it may take.
    ConfigValue {
        /// The file, or what the settings came from.
        source_name: String,
        /// The setting, as `section.key`.
        field: String,
        /// The value given.
        value: String,
        /// The range it must lie in, in words.
        expected: String,
    },
    #[error("unknown preset `{name}`; use paper-calibration or paper-evaluation")]
    /// A dataset preset that does not exist.
    UnknownPreset {
        /// The name given.
        name: String,
    },
    #[error("unknown lighting `{name}`; use room, bright, dim or side")]
    /// A lighting preset that does not exist.
    UnknownLighting {
        /// The name given.
        name: String,
    },
    #[error("unknown depth model `{name}`; use parametric or speckle")]
    /// A depth model that does not exist.
    UnknownDepthModel {
        /// The name given.
        name: String,
    },
    #[error("unknown orientation `{name}`; use horizontal or vertical")]
    /// A pipe orientation that does not exist.
    UnknownOrientation {
        /// The name given.
        name: String,
    },
    #[error("{what} is {value}; {expected}")]
    /// A protocol (diameters, distances, counts) that cannot be rendered.
    InvalidProtocol {
        /// The protocol's setting.
        what: String,
        /// The value given.
        value: String,
        /// What it must be, in words.
        expected: String,
    },
    #[error("scene: {message}")]
    /// A scene that cannot be rendered (a degenerate primitive, a camera inside a body).
    InvalidScene {
        /// What is wrong with it.
        message: String,
    },
    #[error("{path}: {error} (check that the output folder is writable)")]
    /// An output file that could not be written.
    OutputIo {
        /// The file.
        path: PathBuf,
        /// Why it could not be written.
        error: std::io::Error,
    },
    #[error(transparent)]
    /// Writing or reading a dataset's frames failed.
    Dataset(#[from] RgbdError),
    #[error("{what}: {message}")]
    /// A trials or simulation setting that is not valid.
    Config {
        /// The setting or file.
        what: String,
        /// What is wrong with it and what to give.
        message: String,
    },
    #[error(transparent)]
    /// The robot's stack could not be built (its config, URDF or calibration).
    Hook(#[from] rung_hook::HookError),
    #[error(transparent)]
    /// The robot's model refused an input (the URDF, a configuration).
    Robot(#[from] rung_robot::RobotError),
    #[error(transparent)]
    /// The planner's settings could not be used.
    Plan(#[from] rung_plan::PlanError),
}
