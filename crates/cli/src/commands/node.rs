//! `rung node --mode assist|auto|sim`: the ROS 2 nodes. Assist and auto run the robot's stack
//! (crates/ros) built from the same files as `rung trials`; sim runs the trials' simulated
//! robot on the robot's topics (crates/ros-sim). Topics, frames and rates: config/node.toml.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use rung_ros::{MissionOutcome, NodeConfig, RosArgs};

use super::stack_args::{SimArgs, StackArgs};

/// Whose topic names the camera driver publishes on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraTopics {
    /// realsense-ros 4.54 and later (`/camera/camera/color/image_raw`, aligned depth with
    /// `align_depth.enable:=true`).
    Realsense,
    /// realsense-ros before 4.54 (`/camera/color/image_raw`): config/node.toml's names.
    RealsenseLegacy,
    /// openni2_camera (`/camera/rgb/image_raw`, `/camera/depth_registered/image_raw`).
    Openni2,
}

impl CameraTopics {
    /// The colour image, aligned depth and camera_info topics.
    fn names(self) -> Option<[&'static str; 3]> {
        match self {
            CameraTopics::Realsense => Some([
                "/camera/camera/color/image_raw",
                "/camera/camera/aligned_depth_to_color/image_raw",
                "/camera/camera/color/camera_info",
            ]),
            CameraTopics::RealsenseLegacy => None,
            CameraTopics::Openni2 => {
                Some(["/camera/rgb/image_raw", "/camera/depth_registered/image_raw", "/camera/rgb/camera_info"])
            }
        }
    }
}

/// What network the node may run on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Network {
    /// Only a private network namespace without a default route (scripts/netns-run.sh): DDS
    /// discovery is multicast and must not reach the machine's own network.
    Private,
    /// The robot's own network: DDS reaches every peer on it.
    Robot,
}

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
    /// The camera driver's topic names (default: config/node.toml's).
    #[arg(long, value_enum)]
    pub camera_topics: Option<CameraTopics>,
    /// Rename a topic: `--remap /camera/color/image_raw:=/camera/rgb/image_raw` (repeatable).
    #[arg(long = "remap", value_name = "FROM:=TO")]
    pub remaps: Vec<String>,
    /// `private` (the default) refuses to start in a network namespace with a default route;
    /// `robot` runs on the robot's own network.
    #[arg(long, value_enum, default_value = "private")]
    pub network: Network,
    /// Check the arguments and every file, print what would run, and exit without starting DDS.
    #[arg(long)]
    pub dry_run: bool,
    /// Take motion commands (true on the confirm topic, hook goals, the auto mode's own start)
    /// without DDS Security, from any participant on the domain: only on a network you trust.
    /// Without it such a node measures and plans but refuses to move (`--allow-unauthenticated`
    /// alone means true; launch files pass `--allow-unauthenticated=$(var ...)`). The sim node
    /// moves only the simulated robot and takes it regardless.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    pub allow_unauthenticated: Option<bool>,
    /// DDS Security: the keystore (`make keystore`, SROS2's layout); with --enclave, the node's
    /// participant authenticates with that enclave's certificate, its permissions are checked,
    /// and only authenticated participants reach it: motion commands are then taken.
    #[arg(long, value_name = "DIR")]
    pub keystore: Option<PathBuf>,
    /// The node's enclave in the keystore (`/rung/assist`, `/rung/auto`, `/rung/sim`; or
    /// `--ros-args --enclave NAME`).
    #[arg(long, value_name = "NAME")]
    pub enclave: Option<String>,
    /// Assist mode: also serve the operator's page in a browser here (`127.0.0.1:PORT` for this
    /// machine only; port 0 picks a free one). The URL printed carries the access token.
    #[arg(long, value_name = "ADDR")]
    pub web: Option<std::net::SocketAddr>,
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
    if args.web.is_some() && args.mode != Mode::Assist {
        anyhow::bail!("--web serves the operator's page of assist mode: give it with --mode assist");
    }
    if args.network == Network::Private && !args.dry_run {
        rung_ros::ensure_private_network()?;
    }
    let default_node = args.stack.config_dir.join("node.toml");
    let mut config = super::config_or_default(
        args.node_config.as_deref(),
        &default_node,
        |p| Ok(NodeConfig::from_file(p)?),
        NodeConfig::default,
    )?;
    if let Some(names) = args.camera_topics.and_then(CameraTopics::names) {
        let t = &mut config.topics;
        (t.color_image, t.depth_image, t.camera_info) = (names[0].into(), names[1].into(), names[2].into());
    }
    let mut ros = RosArgs::parse(&args.ros_args)?;
    ros.remaps.extend(RosArgs::parse(&args.remaps)?.remaps);
    config.remap(&ros.remaps)?;
    config.auth.allow_unauthenticated = args.allow_unauthenticated.unwrap_or(false);
    if args.keystore.is_some() {
        ros.keystore = args.keystore.clone();
    }
    if args.enclave.is_some() {
        ros.enclave = args.enclave.clone();
    }
    config.auth.dds_security = ros.enclave_dir()?.is_some();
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
    if args.dry_run {
        let name = format!("{:?}", args.mode).to_lowercase();
        let configured = ros.configure(&config, &format!("rung_{name}"))?;
        println!(
            "rung node --mode {name}: namespace {}, camera {} {} {}, the arm on {}, the hook on {}{}, motion commands {}, config {}, urdf {}",
            ros.namespace.as_deref().unwrap_or("/"),
            configured.topics.color_image,
            configured.topics.depth_image,
            configured.topics.camera_info,
            configured.topics.follow_joint_trajectory,
            configured.topics.hook_action,
            if ros.use_sim_time { ", on /clock" } else { "" },
            match (config.auth.dds_security, config.auth.motion_allowed()) {
                (true, _) => "from authenticated participants (DDS Security)",
                (false, true) => "from any participant (no DDS Security)",
                (false, false) => "refused (no DDS Security)",
            },
            args.stack.config_dir.display(),
            args.stack.urdf.display()
        );
        return Ok(());
    }
    match args.mode {
        Mode::Sim => {
            // The simulated robot: its commands move nothing real.
            config.auth.allow_unauthenticated = true;
            let (trials, sensor) = args.sim.simulator_parts(&args.stack.config_dir)?;
            let mut sim =
                rung_sim::Simulator::new(trials, sensor, &stack.robot_model, &stack.robot, &stack.planner.claw)?;
            sim.nominal_image_delay_s = stack.hook.perception.image_delay_s;
            rung_ros_sim::run(&config, &ros, &sim, args.seed, stop)?
        }
        Mode::Assist => {
            let web = match args.web {
                Some(addr) => {
                    let front = rung_web::WebFront::start(addr, rung_web::WebSettings::default())?;
                    println!("rung node --mode assist: the operator's page: open {}", front.url());
                    use std::io::Write;
                    std::io::stdout().flush().ok();
                    Some(front)
                }
                None => None,
            };
            rung_ros::assist::run(&config, &ros, &stack, camera, web.as_ref(), stop)?
        }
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
