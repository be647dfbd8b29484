//! The stack a node runs on (the trials' runner: perception, planner, judge, robot), built
//! from the repository's config files' built-in defaults and the robot's URDF. `rung node`
//! builds it from the config files instead (as `rung trials` does).

use std::path::Path;

use rung_cylinder::{
    DiameterEstimator, DiameterModel, EdgeEstimator, EstimatorConfig, IntrinsicsModel, Method, PointCounter,
};
use rung_detect::{DetectionConfig, Detector};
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
    let model = DiameterModel::Intrinsics(IntrinsicsModel {
        sphere_radius_m: 0.5 * estimator.point_count.sphere_diameter_m,
        losses: estimator.intrinsics,
    });
    let mut detection = DetectionConfig::default();
    detection.target.rule = rung_detect::TargetRule::NearestHeight;
    detection.target.height_m = config.perception.target_height_m;
    let camera = sensor.camera_model();
    let detector = Detector::new(camera.clone(), detection.clone(), estimator.point_count.clone(), model.clone())
        .map_err(|e| stack(e.to_string()))?;
    let perception = Perception {
        detector,
        estimator: DiameterEstimator {
            counter: PointCounter::new(camera.clone(), estimator.point_count.clone()),
            model,
            edges: EdgeEstimator::new(&camera, estimator.edge.clone()),
            fusion: estimator.fusion.clone(),
            method: Method::Fused,
        },
        mounting: detection.mounting,
        config: config.perception,
    };
    let robot_model = RobotModel::from_urdf_file(urdf).map_err(|e| stack(format!("{}: {e}", urdf.display())))?;
    let robot = RobotConfig::from_file(robot_config).map_err(|e| stack(format!("{}: {e}", robot_config.display())))?;
    TrialRunner::new(config, sensor, perception, &robot_model, &robot, PlannerConfig::default()).map_err(stack)
}
