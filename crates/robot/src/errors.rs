//! The crate's error type: one enum, each message one line naming the input and what to do.

use std::path::PathBuf;

/// Everything that can go wrong while loading the robot or answering a kinematic question.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file could not be read or is not well-formed URDF XML.
    #[error("cannot read URDF {path}: {message}; check the path and that it is well-formed URDF XML")]
    UrdfRead {
        /// The file (or `<string>` when parsed from memory).
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// The URDF parsed but does not describe a usable kinematic tree.
    #[error("invalid URDF {path}: {reason}; fix the URDF")]
    UrdfInvalid {
        /// The file (or `<string>` when parsed from memory).
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A link name that the model does not have.
    #[error("no link named `{name}` in the robot; use one of the URDF's link names (`rung robot info` lists them)")]
    UnknownLink {
        /// The name asked for.
        name: String,
    },
    /// No serial chain of joints joins the two links.
    #[error("link `{tip}` is not a descendant of `{root}`; pick a root link above the tip in the tree")]
    NotAChain {
        /// The chain's root link.
        root: String,
        /// The chain's tip link.
        tip: String,
    },
    /// A joint vector of the wrong length.
    #[error("{what} needs {expected} joint values, got {got}; pass one value per movable joint in URDF order")]
    WrongJointCount {
        /// What was being computed.
        what: &'static str,
        /// How many values it needs.
        expected: usize,
        /// How many it got.
        got: usize,
    },
    /// A slice of link poses that does not match the model.
    #[error("collision checks need {expected} link poses (one per link), got {got}; pass the output of RobotModel::link_poses")]
    WrongLinkPoseCount {
        /// Links in the model.
        expected: usize,
        /// Poses given.
        got: usize,
    },
    /// An obstacle primitive with a size that is not positive.
    #[error("obstacle `{name}` has a size that is not positive and finite; give positive dimensions in metres")]
    InvalidObstacle {
        /// The obstacle's name.
        name: String,
    },
    /// A joint value that is NaN or infinite.
    #[error("joint `{joint}` value {value} is not a finite number; pass finite radians or metres")]
    NotFinite {
        /// The joint's name.
        joint: String,
        /// The value given.
        value: f64,
    },
    /// A joint value outside the URDF limits.
    #[error("joint `{joint}` value {value:.6} is outside its limits [{lower:.6}, {upper:.6}]; pass a value within the limits")]
    OutsideLimits {
        /// The joint's name.
        joint: String,
        /// The value given.
        value: f64,
        /// The lower limit.
        lower: f64,
        /// The upper limit.
        upper: f64,
    },
    /// A pose that is not finite (NaN or infinite components).
    #[error("target pose has a non-finite component; pass finite metres and radians")]
    TargetNotFinite,
    /// The arm cannot reach the target with its joints within limits.
    #[error("target out of reach: {reason}; move the target (or the base) closer or change its orientation")]
    Unreachable {
        /// Why no solution exists.
        reason: String,
    },
    /// The chain is not one the closed-form solver handles.
    #[error("closed-form IK does not apply to chain `{root}` -> `{tip}`: {reason}; use the iterative solver")]
    ClosedFormUnsupported {
        /// The chain's root link.
        root: String,
        /// The chain's tip link.
        tip: String,
        /// Which structural condition failed.
        reason: String,
    },
    /// The iterative solver did not converge within its restarts.
    #[error("iterative IK did not converge after {attempts} starts (best error {position_error:.3e} m, {orientation_error:.3e} rad); the target is likely out of reach, or raise ik restarts in the config")]
    NoConvergence {
        /// How many seeds were tried.
        attempts: usize,
        /// Best position error reached (m).
        position_error: f64,
        /// Best orientation error reached (rad).
        orientation_error: f64,
    },
    /// The QP step solver failed.
    #[error("QP step failed ({status}); report this with the target pose")]
    QpFailed {
        /// The solver's status.
        status: String,
    },
    /// The config file could not be read or parsed.
    #[error("cannot load config {path}: {message}; fix the TOML (see config/robot.toml for every field)")]
    Config {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A parameter (config or argument) outside its valid range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The valid range and what to do.
        reason: String,
    },
}

/// `Result` with [`RobotError`].
pub type Result<T> = std::result::Result<T, RobotError>;
