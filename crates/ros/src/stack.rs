//! The stack a node runs on (the trials' runner: perception, planner, judge, robot), built
//! from the repository's config files' built-in defaults and the robot's URDF. `rung node`
//! builds it from the config files instead (as `rung trials` does).

use std::path::Path;

use rung_cylinder::EstimatorConfig;
use rung_detect::DetectionConfig;
use rung_plan::PlannerConfig;
use rung_robot::{RobotConfig, RobotModel};
use rung_sim::{Perception, SensorConfig, TrialConfig, TrialRunner};

use crate::NodeError;

/// The trials' runner with every setting at its default, the robot from `urdf` and its
/// `robot_config` (config/robot.toml).
pub fn default_runner(urdf: &Path, robot_config: &Path) -> Result<TrialRunner, NodeError> {
    let stack = |e: String| NodeError::Stack(e);
    let config = TrialConfig::default();
    let sensor = SensorConfig::default();
    let estimator = EstimatorConfig::default();
    let perception = Perception::new(
        &sensor.camera_model(),
        DetectionConfig::default(),
        &estimator,
        estimator.intrinsics_model(),
        config.perception,
    )
    .map_err(|e| stack(e.to_string()))?;
    let robot_model = RobotModel::from_urdf_file(urdf).map_err(|e| stack(format!("{}: {e}", urdf.display())))?;
    let robot = RobotConfig::from_file(robot_config).map_err(|e| stack(format!("{}: {e}", robot_config.display())))?;
    TrialRunner::new(config, sensor, perception, &robot_model, &robot, PlannerConfig::default()).map_err(stack)
}
