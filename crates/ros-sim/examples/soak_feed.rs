//! The camera and the operator for a soak of the assist node (`scripts/soak.sh`): one frame of
//! the trial world of a seed, rendered once, published as a camera driver does at a rate with
//! fresh stamps (colour, aligned depth, camera_info) with the robot's odometry at rest; every
//! few seconds a click on the target rung, and once its estimate comes a `false` on the confirm
//! topic (the operator declines the plan). Prints the estimates it got. Only in a private
//! network namespace:
//!
//!     scripts/netns-run.sh cargo run --release -p rung-ros-sim --example soak_feed -- SECONDS [HZ] [SEED]

use std::path::Path;
use std::time::{Duration, Instant};

use rung_hook::{StackConfig, StackPaths};
use rung_msgs::geometry_msgs::PointStamped;
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_msgs::std_msgs::Bool;
use rung_msgs::RungEstimate;
use rung_ros::{convert, drain, send, Bus, NodeConfig, RosArgs, TopicKind};
use rung_sim::Simulator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    rung_ros::ensure_private_network()?;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: f64| -> Result<f64, String> {
        args.get(i).map_or(Ok(default), |a| a.parse().map_err(|_| format!("argument {}: {a:?} is not a number", i + 1)))
    };
    let (seconds, hz, seed) = (number(0, 60.0)?, number(1, 30.0)?, number(2, 3.0)? as u64);
    if !(seconds > 0.0 && hz > 0.0 && hz <= 200.0) {
        return Err("give SECONDS > 0 and HZ in (0, 200]".into());
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let paths =
        StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    let stack = StackConfig::load(&paths)?;
    let sim =
        Simulator::new(Default::default(), Default::default(), &stack.robot_model, &stack.robot, &stack.planner.claw)?;
    let world = sim.world(seed)?;
    let frame = sim.trace(&world, &sim.robot(&world, seed))?.sense(seed, 0);
    // The target: the surface of the rung nearest the perception's target height, facing the camera.
    let h = stack.hook.perception.target_height_m;
    let rung =
        world.rungs.iter().min_by(|a, b| (a.centre.z - h).abs().total_cmp(&(b.centre.z - h).abs())).ok_or("no rung")?;
    let camera_world = world.start.isometry() * sim.camera_in_base;
    let to_camera = camera_world.translation.vector - rung.centre.coords;
    let across = (to_camera - rung.axis.into_inner() * rung.axis.dot(&to_camera)).normalize();
    let local = camera_world.inverse() * (rung.centre + across * (0.5 * rung.diameter_m));

    let c = NodeConfig::default();
    let t = &c.topics;
    let mut bus = Bus::new("rung_soak_feed", &c.qos, &RosArgs::default())?;
    let info_pub = bus.publisher::<CameraInfo>(&t.camera_info, TopicKind::Sensor)?;
    let color_pub = bus.publisher::<Image>(&t.color_image, TopicKind::Sensor)?;
    let depth_pub = bus.publisher::<Image>(&t.depth_image, TopicKind::Sensor)?;
    let odom_pub = bus.publisher::<Odometry>(&t.odom, TopicKind::Command)?;
    let click_pub = bus.publisher::<PointStamped>(&t.clicked_point, TopicKind::Command)?;
    let confirm_pub = bus.publisher::<Bool>(&t.confirm, TopicKind::Command)?;
    let estimates = bus.subscription::<RungEstimate>(&t.estimate, TopicKind::Command)?;
    bus.start_spinner()?;
    let model = sim.camera();
    let period = Duration::from_secs_f64(1.0 / hz);
    let started = Instant::now();
    let (mut published, mut clicks, mut got) = (0u64, 0u64, Vec::new());
    let mut next = started;
    let mut last_click = started;
    while started.elapsed().as_secs_f64() < seconds {
        let header = convert::header(bus.now(), &c.frames.camera_optical);
        send(&info_pub, &t.camera_info, convert::camera_info_msg(&model, header.clone()));
        send(&color_pub, &t.color_image, convert::color_msg(&frame.color, header.clone()));
        send(&depth_pub, &t.depth_image, convert::depth_msg(&frame.depth, header.clone()));
        let odom_header = convert::header(header.stamp, &c.frames.odom);
        send(&odom_pub, &t.odom, convert::odometry_msg(&world.start, 0.0, 0.0, odom_header, &c.frames.base));
        published += 1;
        if last_click.elapsed() > Duration::from_secs(5) {
            send(
                &click_pub,
                &t.clicked_point,
                PointStamped { header: header.clone(), point: convert::point_msg(&local) },
            );
            clicks += 1;
            last_click = Instant::now();
        }
        for e in drain(&estimates, &t.estimate) {
            got.push(e.diameter_m * 1e3);
            send(&confirm_pub, &t.confirm, Bool { data: false });
        }
        next += period;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    let took = started.elapsed().as_secs_f64();
    let (lo, hi) = got.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(*d), hi.max(*d)));
    println!(
        "soak_feed: {published} frames in {took:.0} s ({:.1} Hz), {clicks} clicks, {} estimates ({lo:.2} to {hi:.2} mm; the rung is {:.2} mm)",
        published as f64 / took,
        got.len(),
        rung.diameter_m * 1e3
    );
    Ok(())
}
