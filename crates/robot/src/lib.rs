//! The robot of the paper's trial, read from its URDF: the kinematic tree, FK of every link,
//! geometric Jacobians, closed-form and iterative IK, collision shapes placed by FK and the
//! differential base.
//!
//! ```
//! use rung_robot::{ClosedFormIk, IkSolver, RobotModel};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
//! let robot = RobotModel::from_urdf_file(path).unwrap();
//! let arm = robot.chain("base_link", "claw_tcp").unwrap();
//! let target = arm.fk(&[0.2, 0.3, -0.5, 0.1, 0.6, -0.2]).unwrap();
//! let solutions = ClosedFormIk::new(&arm).unwrap().solve(&target, &[0.0; 6]).unwrap();
//! assert!(solutions.iter().all(|s| s.error.within(1e-9, 1e-9)));
//! ```

pub mod base;
pub mod chain;
pub mod collision;
pub mod config;
pub mod errors;
pub mod ik;
pub mod ik_bench;
pub mod joint;
pub mod link;
pub mod model;
pub mod parry_bridge;
pub mod pose;
mod urdf;

/// The linear-algebra crate of every pose and matrix in this API.
pub use nalgebra;

pub use base::{BaseTrajectory, DiffDrive, DiffDriveGeometry, Odometry, Pose2};
pub use chain::Chain;
pub use collision::{CollisionModel, Contact, Obstacle};
pub use config::{ArmConfig, BaseLimits, FramesConfig, RobotConfig};
pub use errors::{Result, RobotError};
pub use ik::closed_form::ClosedFormIk;
pub use ik::iterative::{IterativeIk, IterativeIkConfig};
pub use ik::{IkSolution, IkSolver};
pub use ik_bench::{run_ik_bench, IkBenchReport};
pub use joint::{Joint, JointKind, Limits};
pub use link::{Collision, Link, Shape};
pub use model::RobotModel;
pub use pose::{pose_from_xyz_rpy, rotation_angle, rpy, PoseError};
