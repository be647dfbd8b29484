//! `rung_msgs/action/Hook`: the hook as an action, defined in `action/Hook.action`: the goal
//! names the rung, the feedback the phase and the estimate, the result the success or the
//! refusal's reason; a cancel stops the robot.

use serde::{Deserialize, Serialize};

use crate::cdr::{ros_action_part, ros_string};
use crate::RungEstimate;

/// The goal: which rung to hook.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct HookGoal {
    /// `true`: the rung at pixel (`u`, `v`); `false`: the detector's target.
    pub use_pixel: bool,
    /// Column of the pixel.
    pub u: f64,
    /// Row of the pixel.
    pub v: f64,
}
ros_action_part!(HookGoal, "rung_msgs", "Hook", "Goal");

/// The result.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct HookResult {
    /// Whether the hook was executed to the end of the lift.
    pub success: bool,
    /// Empty on success; else the refusal's kind (`plan-refused`, `rung-lost`, ...) or
    /// `cancelled`.
    #[serde(with = "ros_string")]
    pub reason: String,
    /// The refusal in full.
    #[serde(with = "ros_string")]
    pub detail: String,
    /// The estimate the hook was planned with.
    pub estimate: RungEstimate,
}
ros_action_part!(HookResult, "rung_msgs", "Hook", "Result");

/// The feedback.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct HookFeedback {
    /// What the robot is doing.
    #[serde(with = "ros_string")]
    pub phase: String,
    /// The latest estimate of the rung.
    pub estimate: RungEstimate,
}
ros_action_part!(HookFeedback, "rung_msgs", "Hook", "Feedback");
