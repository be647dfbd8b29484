//! `rung node --mode assist|auto|sim`: the ROS 2 nodes. Assist and auto run the robot's stack
//! (crates/ros) built from the same files as `rung trials`; sim runs the trials' simulated
//! robot on the robot's topics (crates/ros-sim). Topics, frames and rates: config/node.toml.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use rung_ros::{MissionOutcome, NodeConfig, RosArgs};

use super::stack_args::{SimArgs, StackArgs};

/// Which node runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Teleop assist: measure and plan at an operator's click; each motion after /rung/confirm.
    Assist,
    /// Detect, measure, plan and hook on its own.
    Auto,
    /// The simulated robot of the trials on the robot's topics.
    Sim,
}

#[derive(clap::Args, Clone, Debug)]
pub struct NodeArgs {
    /// Which node.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Topics, frames, QoS and rates (default CONFIG_DIR/node.toml, else the built-in defaults).
    #[arg(long)]
    pub node_config: Option<PathBuf>,
    /// The camera's intrinsics as a ROS camera_info YAML file (default: the first camera_info
    /// message the driver publishes).
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Rename a topic: `--remap /camera/color/image_raw:=/camera/rgb/image_raw` (repeatable).
    #[arg(long = "remap", value_name = "FROM:=TO")]
    pub remaps: Vec<String>,
    /// Start even when the network namespace has a default route (a real robot network).
    /// Without it the node refuses: DDS discovery is multicast.
    #[arg(long)]
    pub allow_network: bool,
    /// The sim's trial world: that of `rung trials --seed S --count 1`.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// ROS arguments, last: `--ros-args -r from:=to -p use_sim_time:=true`.
    #[arg(long = "ros-args", num_args = 0.., allow_hyphen_values = true, value_name = "ARGS")]
    pub ros_args: Vec<String>,
    #[command(flatten)]
    pub sim: SimArgs,
    #[command(flatten)]
    pub stack: StackArgs,
}

pub fn run(args: NodeArgs) -> anyhow::Result<()> {
    if !args.allow_network {
        rung_ros::ensure_private_network()?;
    }
    let default_node = args.stack.config_dir.join("node.toml");
    let mut config = super::config_or_default(
        args.node_config.as_deref(),
        &default_node,
        |p| Ok(NodeConfig::from_file(p)?),
        NodeConfig::default,
    )?;
    let mut ros = RosArgs::parse(&args.ros_args)?;
    ros.remaps.extend(RosArgs::parse(&args.remaps)?.remaps);
    config.remap(&ros.remaps)?;
    let stack = args.stack.load()?;
    let camera = match &args.camera {
        Some(p) => Some(
            rung_rgbd::read_camera_info(p)
                .with_context(|| format!("reading the camera's intrinsics from {}", p.display()))?,
        ),
        None => None,
    };
    // SIGINT and SIGTERM end the node's loop, which stops the base (a zero twist) and cancels
    // the arm's goal on its way out.
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone()).context("installing the signal handlers")?;
    }
    let stop = &*stop;
    match args.mode {
        Mode::Sim => {
            let (trials, sensor) = args.sim.simulator_parts(&args.stack.config_dir)?;
            let sim = rung_sim::Simulator::new(trials, sensor, &stack.robot_model, &stack.robot, &stack.planner.claw)?;
            rung_ros_sim::run(&config, &ros, &sim, args.seed, stop)?
        }
        Mode::Assist => rung_ros::assist::run(&config, &ros, &stack, camera, stop)?,
        Mode::Auto => {
            let outcome = rung_ros::auto::run(&config, &ros, &stack, camera, stop)?;
            println!("auto: {outcome:?}");
            if let MissionOutcome::Refused { detail, .. } = outcome {
                anyhow::bail!("auto mode: {detail}");
            }
        }
    }
    Ok(())
}
