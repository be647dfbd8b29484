//! `rung node --mode assist|auto|sim`: the ROS 2 nodes (crates/ros) with the stack built from
//! config/ as `rung trials` builds it, and settings from config/node.toml.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use rung_ros::{NodeConfig, RosArgs};

use super::trials::TrialsArgs;

/// Which node runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Teleop assist: estimate and plan at an operator's click; move after /rung/confirm.
    Assist,
    /// Detect, estimate, plan and hook on its own.
    Auto,
    /// The simulated robot of the trials on the robot's topics.
    Sim,
}

#[derive(clap::Args, Clone, Debug)]
pub struct NodeArgs {
    /// Which node.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Topics, frames, QoS and rates (default config/node.toml, else the built-in defaults).
    #[arg(long)]
    pub node_config: Option<PathBuf>,
    /// Rename a topic: `--remap /camera/color/image_raw:=/camera/rgb/image_raw` (repeatable).
    #[arg(long = "remap", value_name = "FROM:=TO")]
    pub remaps: Vec<String>,
    /// Start even when the network namespace has a default route (a real robot network).
    /// Without it the node refuses: DDS discovery is multicast.
    #[arg(long)]
    pub allow_network: bool,
    /// ROS arguments, last: `--ros-args -r from:=to -p use_sim_time:=true`.
    #[arg(long = "ros-args", num_args = 0.., allow_hyphen_values = true, value_name = "ARGS")]
    pub ros_args: Vec<String>,
    /// The stack's settings as `rung trials` takes them; `--seed S` picks the sim's trial world
    /// (that of `rung trials --seed S --count 1`).
    #[command(flatten)]
    pub stack: TrialsArgs,
}

pub fn run(args: NodeArgs) -> anyhow::Result<()> {
    if !args.allow_network {
        rung_ros::ensure_private_network()?;
    }
    let mut config = match &args.node_config {
        Some(p) => NodeConfig::from_file(p)?,
        None if std::path::Path::new("config/node.toml").exists() => {
            NodeConfig::from_file("config/node.toml".as_ref())?
        }
        None => NodeConfig::default(),
    };
    let mut ros = RosArgs::parse(&args.ros_args)?;
    ros.remaps.extend(RosArgs::parse(&args.remaps)?.remaps);
    config.remap(&ros.remaps)?;
    let stack = super::trials::runner(&args.stack).context("building the stack from config/")?;
    let stop = AtomicBool::new(false);
    match args.mode {
        Mode::Sim => rung_ros::sim::run(&config, &ros, &stack, args.stack.seed, &stop)?,
        Mode::Assist => rung_ros::assist::run(&config, &ros, &stack, &stop)?,
        Mode::Auto => {
            let outcome = rung_ros::auto::run(&config, &ros, &stack, &stop)?;
            println!("auto: {outcome:?}");
            if let rung_ros::auto::AutoOutcome::Failed(why) = outcome {
                anyhow::bail!("auto mode: {why}");
            }
        }
    }
    Ok(())
}
