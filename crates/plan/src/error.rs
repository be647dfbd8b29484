//! The planner's error type: every refusal in one line, naming the rule or the pose and the numbers.

use std::path::PathBuf;

use rung_robot::RobotError;

use crate::phase::Phase;

/// Why no plan (or no check) came out.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The rung does not fit the claw's throat.
    #[error("rung too wide: {diameter_mm:.1} mm exceeds the throat opening {throat_mm:.1} mm minus the margin {margin_mm:.1} mm; the claw cannot hook it")]
    RungTooWide {
        /// The estimated diameter (mm).
        diameter_mm: f64,
        /// The claw's throat opening from the URDF (mm).
        throat_mm: f64,
        /// `claw.diameter_margin_m` (mm).
        margin_mm: f64,
    },
    /// The estimate's uncertainty exceeds what the claw tolerates.
    #[error("estimate too uncertain ({rule} rule): {needed_mm:.2} mm ({detail}) exceeds the {available_mm:.2} mm the claw allows; measure the rung again (closer, more frames)")]
    TooUncertain {
        /// `lateral` or `depth`.
        rule: &'static str,
        /// The uncertainty the rule computes (mm).
        needed_mm: f64,
        /// The clearance it must fit in (mm).
        available_mm: f64,
        /// How `needed_mm` was computed.
        detail: String,
    },
    /// The rung's axis is too far from horizontal.
    #[error("rung axis tilted {tilt_deg:.1} deg from horizontal, more than the {max_deg:.1} deg the planner hooks (hook.max_rung_tilt_rad)")]
    TiltedRung {
        /// The estimate's tilt (deg).
        tilt_deg: f64,
        /// The limit (deg).
        max_deg: f64,
    },
    /// An estimate with NaN, a non-positive diameter or a negative standard deviation.
    #[error("invalid rung estimate: {reason}; pass finite metres with a positive diameter and non-negative standard deviations")]
    InvalidEstimate {
        /// What is wrong.
        reason: String,
    },
    /// A pose the arm cannot reach within its limits.
    #[error("unreachable: the {pose} TCP pose at ({x:.3}, {y:.3}, {z:.3}) m in base_link at the base goal has no IK solution well inside the limits ({reason}); move the rung or the base")]
    Unreachable {
        /// Which pose (`pre-insert`, `insert`, `lift`, `insertion waypoint 3/35`, ...).
        pose: String,
        /// The TCP position in base_link at the goal (m).
        x: f64,
        /// y (m).
        y: f64,
        /// z (m).
        z: f64,
        /// What IK or the limit-margin rule said.
        reason: String,
    },
    /// Two consecutive Cartesian waypoints whose IK solutions are far apart.
    #[error("joint jump on the {segment} at {percent:.0} %: joint `{joint}` moves {jump_rad:.3} rad in one step, more than {max_rad:.3} rad (arm.max_joint_step_rad); the line crosses a singularity or a limit")]
    JointJump {
        /// The phase.
        segment: Phase,
        /// Where along it (% of the segment).
        percent: f64,
        /// The joint.
        joint: String,
        /// Its change (rad).
        jump_rad: f64,
        /// The threshold (rad).
        max_rad: f64,
    },
    /// A link touches an obstacle, the target rung beyond what is allowed, or another link.
    #[error("in collision: `{link}` touches `{other}` at {percent:.0} % of the {segment}; clear the obstacle or move the rung")]
    Collision {
        /// The phase.
        segment: Phase,
        /// Where along it (% of the segment).
        percent: f64,
        /// The robot link (`claw_link/upper_tine` for a claw box).
        link: String,
        /// The obstacle or other link.
        other: String,
    },
    /// No base goal keeps the base clear of the obstacles.
    #[error("no base goal: the base would come {clearance_m:.3} m from `{obstacle}`, less than base_clearance_m {needed_m:.3} m, at every candidate; give the robot room in front of the rung")]
    BaseBlocked {
        /// The best clearance found (m).
        clearance_m: f64,
        /// The required clearance (m).
        needed_m: f64,
        /// The nearest obstacle.
        obstacle: String,
    },
    /// A saved plan breaks a limit (found by `check_plan`).
    #[error("plan breaks a limit: {what}")]
    LimitViolation {
        /// Which limit, where, by how much.
        what: String,
    },
    /// The URDF's claw is not the C-shaped fork the planner needs.
    #[error("claw geometry unusable: {reason}; the claw link needs three boxes (throat bottom, upper and lower tine) aligned with the TCP")]
    Claw {
        /// What is missing or inconsistent.
        reason: String,
    },
    /// A malformed request (wrong joint count, non-finite pose).
    #[error("invalid request: {reason}")]
    InvalidRequest {
        /// What is wrong.
        reason: String,
    },
    /// The config could not be read or is out of range.
    #[error("cannot load planner config {path}: {message}; fix the TOML (config/planner.toml lists every field)")]
    Config {
        /// The file (`<string>` for text).
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A plan or trajectory file could not be read or written.
    #[error("cannot {action} {what}: {message}")]
    Io {
        /// `read` or `write`.
        action: &'static str,
        /// The file or format.
        what: String,
        /// The underlying error.
        message: String,
    },
    /// An error from the robot model.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

/// `Result` with [`PlanError`].
pub type Result<T> = std::result::Result<T, PlanError>;
