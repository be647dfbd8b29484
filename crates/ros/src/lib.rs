//! ROS 2 nodes on `ros2-client` (RustDDS): the one entry `rung node --mode assist|auto|sim`.
//!
//! - [`sim`]: the trials' simulated robot on the robot's topics (camera, odometry, joints,
//!   `/cmd_vel`, the arm's `JointTrajectory`) with its judge.
//! - [`assist`]: teleop assist: an operator clicks a rung in RViz ("Publish Point") or sends a
//!   pixel; the node estimates the diameter over the last frames, shows the estimate and the
//!   planned claw poses as markers, and moves only after a confirmation on `/rung/confirm`.
//! - [`auto`]: detects the rung itself, estimates, plans and executes the hook.
//!
//! Every participant checks first that it runs without a default route
//! ([`ensure_private_network`]): DDS discovery is multicast.

pub mod assist;
pub mod auto;
mod bus;
pub mod config;
pub mod convert;
mod error;
pub mod exec;
mod guard;
pub mod measure;
pub mod perceive;
pub mod sim;
pub mod stack;

pub use bus::{drain, latest, send, Bus, TopicKind};
pub use config::{NodeConfig, RosArgs};
pub use error::NodeError;
pub use guard::{ensure_private_network, GuardError};
