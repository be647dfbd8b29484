//! `rung node --mode assist`: teleop assist. The operator points at a rung, with RViz's
//! "Publish Point" on `/clicked_point` (any of the odom, base or optical frames) or a pixel on
//! `topics.pixel`; the robot's mission (`rung-hook`) in assist mode measures the diameter at
//! that pixel over the next frames, publishes the estimate and markers (sphere, rung and axis,
//! edges), plans the approach and shows the planned claw poses. Each motion waits for a `true`
//! on `topics.confirm` (`std_msgs/Bool`): the approach, then (after the re-plan from where the
//! robot stands) the hook. A `false` cancels and stops the robot. With a web front
//! (`--web ADDR`) the operator does all this in a browser instead (`rung-web`'s page).

use std::sync::atomic::AtomicBool;

use rung_hook::{MissionMode, StackConfig};
use rung_rgbd::CameraModel;

use crate::config::{NodeConfig, RosArgs};
use crate::mission_node;
use crate::NodeError;

/// Runs teleop assist until `stop` is set, with the browser's page on `web` when given.
pub fn run(
    config: &NodeConfig,
    args: &RosArgs,
    stack: &StackConfig,
    camera: Option<CameraModel>,
    web: Option<&rung_web::WebFront>,
    stop: &AtomicBool,
) -> Result<(), NodeError> {
    mission_node::run(MissionMode::Assist, config, args, stack, camera, web, stop).map(|_| ())
}
