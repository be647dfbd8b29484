//! The phases of a hook plan, in the order the robot executes them.

use serde::{Deserialize, Serialize};

/// One phase of a hook: the base drives with the arm stowed, then the arm moves to pre-insert,
/// inserts the claw along the throat and lifts. Shared by the planner, the robot's mission, the
/// simulator and the ROS nodes; serialised as its [`Phase::name`].
///
/// ```
/// use rung_plan::Phase;
/// assert_eq!(Phase::ToPreInsert.name(), "move to pre-insert");
/// assert_eq!(serde_json::to_string(&Phase::BasePath).unwrap(), "\"base path\"");
/// assert_eq!(Phase::ARM, [Phase::ToPreInsert, Phase::Insertion, Phase::Lift]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Phase {
    /// The base drives to its goal, the arm held stowed.
    #[serde(rename = "base path")]
    BasePath,
    /// The arm moves from its travel pose to pre-insert, the tine tips in front of the rung.
    #[serde(rename = "move to pre-insert")]
    ToPreInsert,
    /// The claw moves straight along its throat until the rung sits inside.
    #[serde(rename = "insertion")]
    Insertion,
    /// The claw rises until the lower tine carries the rung.
    #[serde(rename = "lift")]
    Lift,
}

impl Phase {
    /// Every phase in execution order.
    pub const ALL: [Phase; 4] = [Phase::BasePath, Phase::ToPreInsert, Phase::Insertion, Phase::Lift];
    /// The arm's phases in execution order.
    pub const ARM: [Phase; 3] = [Phase::ToPreInsert, Phase::Insertion, Phase::Lift];

    /// The name used in plans, logs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::BasePath => "base path",
            Phase::ToPreInsert => "move to pre-insert",
            Phase::Insertion => "insertion",
            Phase::Lift => "lift",
        }
    }

    /// The arm phase after this one, if any.
    ///
    /// ```
    /// use rung_plan::Phase;
    /// assert_eq!(Phase::Insertion.next_arm(), Some(Phase::Lift));
    /// assert_eq!(Phase::Lift.next_arm(), None);
    /// ```
    pub fn next_arm(self) -> Option<Phase> {
        match self {
            Phase::BasePath => Some(Phase::ToPreInsert),
            Phase::ToPreInsert => Some(Phase::Insertion),
            Phase::Insertion => Some(Phase::Lift),
            Phase::Lift => None,
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}
