//! `rung node --mode auto`: the autonomous hook. The robot's mission (`rung-hook`) in auto
//! mode on the robot's topics: it detects the rung in the frames at rest, measures it, plans,
//! drives while measuring it again at the plan's observation poses, re-plans from where odometry
//! says it stands (looking again at rest when the planner finds the estimate too uncertain) and
//! hooks: the base path as `/cmd_vel` on `/odom`, then the arm's pre-insert, insertion and lift.
//! A camera that stops publishing only makes it wait (and say so); it never blocks the loop.

use std::sync::atomic::AtomicBool;

use rung_hook::{MissionMode, StackConfig};
use rung_rgbd::CameraModel;

use crate::config::{NodeConfig, RosArgs};
use crate::mission_node::{self, MissionOutcome};
use crate::NodeError;

/// Runs the autonomous hook once; returns when it has hooked, has given up, or `stop` is set.
pub fn run(
    config: &NodeConfig,
    args: &RosArgs,
    stack: &StackConfig,
    camera: Option<CameraModel>,
    stop: &AtomicBool,
) -> Result<MissionOutcome, NodeError> {
    mission_node::run(MissionMode::Auto, config, args, stack, camera, None, stop)
}
