//! The stack a node runs on (the trials' runner: perception, planner, judge, robot), built
//! from the repository's config files' built-in defaults and the robot's URDF. `rung node`
//! builds it from the config files instead (as `rung trials` does).

use std::path::Path;

use rung_robot::{RobotConfig, RobotModel};
use rung_sim::TrialRunner;

use crate::NodeError;

/// The trials' runner with every setting at its default, the robot from `urdf` and its
/// `robot_config` (config/robot.toml).
pub fn default_runner(urdf: &Path, robot_config: &Path) -> Result<TrialRunner, NodeError> {
    let stack = |e: String| NodeError::Stack(e);
    let robot_model = RobotModel::from_urdf_file(urdf).map_err(|e| stack(format!("{}: {e}", urdf.display())))?;
    let robot = RobotConfig::from_file(robot_config).map_err(|e| stack(format!("{}: {e}", robot_config.display())))?;
    TrialRunner::with_defaults(&robot_model, &robot).map_err(stack)
}
