use std::path::PathBuf;

use rung_rgbd::RgbdError;

/// Everything that can go wrong configuring or running the simulator; each message is one line
/// naming the input and what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{path}: {error} (check that the sensor config exists and is readable)")]
    ConfigIo { path: PathBuf, error: std::io::Error },
    #[error("{source_name}: malformed sensor config: {message}")]
    ConfigSyntax { source_name: String, message: String },
    #[error("{source_name}: {field} is {value}; {expected}")]
    ConfigValue { source_name: String, field: String, value: String, expected: String },
    #[error("unknown preset `{name}`; use paper-calibration or paper-evaluation")]
    UnknownPreset { name: String },
    #[error("unknown lighting `{name}`; use room, bright, dim or side")]
    UnknownLighting { name: String },
    #[error("unknown depth model `{name}`; use parametric or speckle")]
    UnknownDepthModel { name: String },
    #[error("unknown orientation `{name}`; use horizontal or vertical")]
    UnknownOrientation { name: String },
    #[error("{what} is {value}; {expected}")]
    InvalidProtocol { what: String, value: String, expected: String },
    #[error("scene: {message}")]
    InvalidScene { message: String },
    #[error("{path}: {error} (check that the output folder is writable)")]
    OutputIo { path: PathBuf, error: std::io::Error },
    #[error(transparent)]
    Dataset(#[from] RgbdError),
    #[error("{what}: {message}")]
    Config { what: String, message: String },
    #[error(transparent)]
    Hook(#[from] rung_hook::HookError),
    #[error(transparent)]
    Robot(#[from] rung_robot::RobotError),
    #[error(transparent)]
    Plan(#[from] rung_plan::PlanError),
}
