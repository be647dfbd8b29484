//! The crate's error type: one line naming the input and what to do.

use std::path::PathBuf;

/// What can go wrong building the robot's stack or measuring with it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HookError {
    /// A config file or value is unusable.
    #[error("{path}: {message}")]
    Config {
        /// The file (`<string>` for text, or the setting's owner).
        path: PathBuf,
        /// What is wrong and what to give instead.
        message: String,
    },
    /// Detection could not run on a frame.
    #[error(transparent)]
    Detect(#[from] rung_detect::DetectError),
    /// The estimator could not run.
    #[error(transparent)]
    Cylinder(#[from] rung_cylinder::CylinderError),
    /// The planner could not be built.
    #[error(transparent)]
    Plan(#[from] rung_plan::PlanError),
    /// The robot model is unusable.
    #[error(transparent)]
    Robot(#[from] rung_robot::RobotError),
    /// The camera model is unusable.
    #[error(transparent)]
    Rgbd(#[from] rung_rgbd::RgbdError),
    /// No usable measurement came out of the frames.
    #[error("{0}")]
    NotMeasured(String),
}
