//! `rung`: find ladder rungs in RGB-D frames, measure their diameter, plan the hook.

mod commands;
mod plots;
mod progress;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Ladder-rung grasp planning: simulate, calibrate and estimate cylinder diameters.
#[derive(Parser)]
#[command(name = "rung", version, about, propagate_version = true)]
struct Cli {
    /// More log output (-v info, -vv debug); RUST_LOG overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Teleop assist in a browser against the simulated world, in process (no DDS): the page
    /// shows the camera; click a rung, preview the hook, confirm while holding the deadman.
    Assist(commands::assist::AssistArgs),
    /// Fit the count-to-diameter model on a dataset folder with known diameters.
    Calibrate(commands::calibrate::CalibrateArgs),
    /// Find the rungs in each frame of a dataset folder (no pointing), draw them, report accuracy.
    Detect(commands::detect::DetectArgs),
    /// Estimate the diameter at each frame's representative pixel of a dataset folder.
    Estimate(commands::estimate::EstimateArgs),
    /// One hook plan for a given rung pose or a dataset frame: plan.json and trajectory.csv.
    Plan(commands::plan::PlanArgs),
    /// Re-validate a saved plan's limits and collisions against a scene file.
    Check(commands::plan::CheckArgs),
    /// A ROS 2 node: teleop assist, the autonomous hook, or the simulated robot (DDS; refuses
    /// to start on a network with a default route unless --network robot).
    Node(commands::node::NodeArgs),
    /// The robot's kinematics: info, fk, ik, ik-bench.
    Robot {
        #[command(subcommand)]
        command: commands::robot::RobotCommand,
    },
    /// Render the paper's protocol with the simulated Xtion into a dataset folder.
    Simulate(commands::simulate::SimulateArgs),
    /// Autonomous ladder hooking trials in simulation: detect, estimate, plan, execute, judge.
    Trials(commands::trials::TrialsArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = match cli.verbose {
        // A ROS node reports what it does as it goes (to the terminal and /rosout).
        0 if matches!(cli.command, Command::Node(_)) => "info,rustdds=warn,ros2_client=warn,ros2_client::rosout=off",
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| level.into());
    use tracing_subscriber::prelude::*;
    let terminal = tracing_subscriber::fmt::layer().with_writer(std::io::stderr).with_filter(filter);
    // The nodes' own log also goes to /rosout (nothing else starts a ROS node).
    tracing_subscriber::registry().with(terminal).with(rung_ros::RosoutLayer).init();
    let result = match cli.command {
        Command::Assist(args) => commands::assist::run(args),
        Command::Calibrate(args) => commands::calibrate::run(args),
        Command::Detect(args) => commands::detect::run(args),
        Command::Estimate(args) => commands::estimate::run(args),
        Command::Node(args) => commands::node::run(args),
        Command::Simulate(args) => commands::simulate::run(args),
        Command::Robot { command } => commands::robot::run(command),
        Command::Trials(args) => commands::trials::run(args),
        Command::Plan(args) => commands::plan::run_plan(args),
        Command::Check(args) => commands::plan::run_check(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
