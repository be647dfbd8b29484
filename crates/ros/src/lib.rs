//! ROS 2 nodes on `ros2-client` (RustDDS) for the robot: `rung node --mode assist|auto`.
//!
//! - [`assist`]: teleop assist: an operator clicks a rung in RViz ("Publish Point") or sends a
//!   pixel; the robot's mission measures it, shows the estimate and the planned claw poses as
//!   markers, and moves only after each confirmation on `/rung/confirm`.
//! - [`auto`]: the robot's mission on its own: detect, measure, plan, approach, re-plan, hook.
//! - With `--web ADDR`, assist mode also serves the browser's page of `rung-web` (the camera,
//!   the click, the estimate, the plan previewed, Confirm under a deadman, Stop).
//!
//! Both translate topics into the events of the robot's mission (`rung-hook`) and its commands
//! into topics ([`mission_node`]); no mission or perception logic lives here. The simulated
//! robot on the same topics is the `rung-ros-sim` crate.
//!
//! Every participant checks first that it runs without a default route
//! ([`ensure_private_network`]): DDS discovery is multicast.

pub mod actions;
pub mod assist;
pub mod auto;
mod bus;
pub mod config;
pub mod convert;
pub mod drops;
mod error;
pub mod exec;
mod guard;
pub mod markers;
pub mod mission_node;
pub mod params;
pub mod perceive;
mod rosout;
pub mod tf;
mod web_page;

pub use bus::{drain, latest, send, Bus, NodeParameters, TopicKind};
pub use config::{CommandAuth, NodeConfig, RosArgs};
pub use error::NodeError;
pub use guard::{ensure_private_network, GuardError};
pub use mission_node::MissionOutcome;
pub use rosout::RosoutLayer;
