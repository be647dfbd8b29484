//! `control_msgs`: the arm controller's `FollowJointTrajectory` action, as ros2_control's
//! JointTrajectoryController and ROBOTIS' ROS 2 arms serve it (the Humble and Jazzy layouts
//! are the same).

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::cdr::{ros_action_part, ros_message, ros_string, ros_strings};
use crate::std_msgs::Header;
use crate::trajectory_msgs::{
    JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint,
};

/// `control_msgs/msg/JointTolerance`: how far a joint may be off (0: the controller's default,
/// negative: no limit).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTolerance {
    /// The joint.
    #[serde(with = "ros_string")]
    pub name: String,
    /// Position (rad or m).
    pub position: f64,
    /// Velocity (rad/s or m/s).
    pub velocity: f64,
    /// Acceleration (rad/s^2 or m/s^2).
    pub acceleration: f64,
}
ros_message!(JointTolerance, "control_msgs", "JointTolerance");

/// `control_msgs/msg/JointComponentTolerance`: the tolerance of one component of a
/// multi-degree-of-freedom joint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointComponentTolerance {
    /// The joint.
    #[serde(with = "ros_string")]
    pub joint_name: String,
    /// `X_AXIS` (1), `Y_AXIS`, `Z_AXIS`, `TRANSLATION` or `ROTATION` (5).
    pub component: u16,
    /// Position (rad or m).
    pub position: f64,
    /// Velocity.
    pub velocity: f64,
    /// Acceleration.
    pub acceleration: f64,
}
ros_message!(JointComponentTolerance, "control_msgs", "JointComponentTolerance");

/// `control_msgs/action/FollowJointTrajectory` goal: the trajectory and its tolerances.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryGoal {
    /// The joints' trajectory.
    pub trajectory: JointTrajectory,
    /// Multi-degree-of-freedom joints' trajectory (empty for an arm).
    pub multi_dof_trajectory: MultiDOFJointTrajectory,
    /// How far a joint may be off along the way.
    pub path_tolerance: Vec<JointTolerance>,
    /// The same for multi-degree-of-freedom joints.
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    /// How far a joint may be off at the end.
    pub goal_tolerance: Vec<JointTolerance>,
    /// The same for multi-degree-of-freedom joints.
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    /// How long after the trajectory's end the goal tolerance must be met.
    pub goal_time_tolerance: Duration,
}
ros_action_part!(FollowJointTrajectoryGoal, "control_msgs", "FollowJointTrajectory", "Goal");

/// `control_msgs/action/FollowJointTrajectory` result.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryResult {
    /// [`FollowJointTrajectoryResult::SUCCESSFUL`] or one of the errors.
    pub error_code: i32,
    /// What went wrong, for people.
    #[serde(with = "ros_string")]
    pub error_string: String,
}
ros_action_part!(FollowJointTrajectoryResult, "control_msgs", "FollowJointTrajectory", "Result");

impl FollowJointTrajectoryResult {
    /// The trajectory was executed within its tolerances.
    pub const SUCCESSFUL: i32 = 0;
    /// The goal is malformed.
    pub const INVALID_GOAL: i32 = -1;
    /// The goal names joints the controller does not have.
    pub const INVALID_JOINTS: i32 = -2;
    /// The goal's header stamp lies in the past.
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    /// A joint left its path tolerance.
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    /// A joint missed its goal tolerance.
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;

    /// The name of an error code, for logs.
    ///
    /// ```
    /// use rung_msgs::control_msgs::FollowJointTrajectoryResult as R;
    /// assert_eq!(R::code_name(R::PATH_TOLERANCE_VIOLATED), "PATH_TOLERANCE_VIOLATED");
    /// ```
    pub fn code_name(code: i32) -> &'static str {
        match code {
            Self::SUCCESSFUL => "SUCCESSFUL",
            Self::INVALID_GOAL => "INVALID_GOAL",
            Self::INVALID_JOINTS => "INVALID_JOINTS",
            Self::OLD_HEADER_TIMESTAMP => "OLD_HEADER_TIMESTAMP",
            Self::PATH_TOLERANCE_VIOLATED => "PATH_TOLERANCE_VIOLATED",
            Self::GOAL_TOLERANCE_VIOLATED => "GOAL_TOLERANCE_VIOLATED",
            _ => "an unknown error code",
        }
    }
}

/// `control_msgs/action/FollowJointTrajectory` feedback: where the joints should be and are.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryFeedback {
    /// When the state was read.
    pub header: Header,
    /// The joints, in the order of the points below.
    #[serde(with = "ros_strings")]
    pub joint_names: Vec<String>,
    /// The trajectory's point now.
    pub desired: JointTrajectoryPoint,
    /// The joints' state now.
    pub actual: JointTrajectoryPoint,
    /// `desired - actual`.
    pub error: JointTrajectoryPoint,
    /// Multi-degree-of-freedom joints.
    #[serde(with = "ros_strings")]
    pub multi_dof_joint_names: Vec<String>,
    /// Their trajectory's point now.
    pub multi_dof_desired: MultiDOFJointTrajectoryPoint,
    /// Their state now.
    pub multi_dof_actual: MultiDOFJointTrajectoryPoint,
    /// Their error.
    pub multi_dof_error: MultiDOFJointTrajectoryPoint,
}
ros_action_part!(FollowJointTrajectoryFeedback, "control_msgs", "FollowJointTrajectory", "Feedback");
