//! The claw hooking planner: from a rung estimate and the robot's state, a hook plan — the base
//! goal in front of the rung, the base path with the poses where the camera measures the rung
//! again, the arm's pre-insert pose, straight insertion along the throat, stop a small gap from
//! the throat bottom and 10 mm lift — collision-checked link by link and timed within the joint
//! limits; or a one-line refusal (rung too wide, estimate too uncertain, unreachable, in
//! collision).
//!
//! ```
//! use rung_plan::{HookPlanner, PlanRequest, PlannerConfig, RungEstimate};
//! let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
//! let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
//! let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
//! let planner = HookPlanner::new(&model, &robot, PlannerConfig::default()).unwrap();
//! let request = PlanRequest {
//!     estimate: RungEstimate::horizontal_across([1.0, 0.1, 0.6], 0.032, 0.0005, 0.002),
//!     base: rung_robot::Pose2::new(0.0, 0.0, 0.0),
//!     arm: vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0], // stowed: config/trials.toml
//!     obstacles: vec![],
//! };
//! let plan = planner.plan(&request).unwrap();
//! assert_eq!(plan.base_goal.theta_rad, 0.0); // facing the rung
//! assert!(plan.clearances.lateral_margin_m > 0.0);
//! ```

mod approach;
pub mod arm_path;
pub mod check;
pub mod claw;
mod collision_check;
pub mod config;
pub mod error;
pub mod estimate;
mod goal;
mod phase;
pub mod plan;
pub mod scene_file;
pub mod trajectory;

pub use arm_path::joint_line;
pub use check::{check_plan, ArmClearance, CheckReport};
pub use claw::{ClawGeometry, ClawPart};
pub use config::{
    ApproachConfig, ArmPathConfig, BasePathConfig, BasePathKind, ClawConfig, GoalConfig, HookConfig, PlannerConfig,
    TimingConfig, UncertaintyConfig,
};
pub use error::{PlanError, Result};
pub use estimate::RungEstimate;
pub use phase::Phase;
pub use plan::{
    BasePathPoint, CheckSettings, Clearances, HookPlan, HookPlanner, ObservationPose, PhaseTiming, PlanRequest,
    PlanarPose, TcpPose, Timings,
};
pub use scene_file::{parse_scene, read_scene, scene_text};
pub use trajectory::{time_path, JointTrajectory, TrajectoryPoint};
