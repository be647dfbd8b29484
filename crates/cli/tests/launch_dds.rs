//! The `rung` binary's nodes as processes over DDS, in the private namespace:
//!
//!     scripts/netns-run.sh cargo test -p rung-cli --test launch_dds -- --ignored --test-threads=1
//!
//! The sim loop launch file's expanded commands complete a hook (with ROS 2's launch parser, as
//! `launch.rs` finds it); SIGTERM mid-drive leaves a zero twist as the auto node's last command.

mod launch_parser;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rung_msgs::geometry_msgs::Twist;
use rung_msgs::std_msgs::StringMsg;
use rung_ros::{drain, Bus, NodeConfig, RosArgs, TopicKind};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn guard() {
    if let Err(e) = rung_ros::ensure_private_network() {
        panic!("refusing to run a DDS test: {e}\nrun: scripts/netns-run.sh cargo test -p rung-cli --test launch_dds -- --ignored --test-threads=1");
    }
}

/// Processes killed when dropped.
struct Processes(Vec<Child>);

impl Drop for Processes {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn spawn(words: &[&str]) -> Child {
    Command::new(words[0]).args(&words[1..]).stdout(Stdio::null()).stderr(Stdio::inherit()).spawn().unwrap()
}

fn wait_for<T>(limit: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let started = Instant::now();
    while started.elapsed() < limit {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn the_sim_loop_launch_file_s_commands_complete_a_hook() {
    guard();
    let Some(checker) = launch_parser::checker() else {
        eprintln!("skipped: no ROS 2 launch parser (set RUNG_LAUNCH_CHECK to one)");
        return;
    };
    let rung = env!("CARGO_BIN_EXE_rung");
    let file = Path::new(ROOT).join("launch/rung_sim_loop.launch.xml");
    let commands = launch_parser::expand(
        &checker,
        "jazzy",
        &file,
        &[format!("rung:={rung}"), format!("share:={ROOT}"), "seed:=3".into()],
    );
    assert_eq!(commands.len(), 2, "{commands:?}");
    let config = NodeConfig::default();
    let mut bus = Bus::new("rung_test_launch", &config.qos, &RosArgs::default()).unwrap();
    let verdicts = bus.subscription::<StringMsg>(&config.topics.verdict, TopicKind::Command).unwrap();
    let _processes = Processes(commands.iter().map(|c| spawn(&c.split_whitespace().collect::<Vec<_>>())).collect());
    let started = Instant::now();
    let verdict = wait_for(Duration::from_secs(150), || drain(&verdicts, &config.topics.verdict).pop())
        .expect("a verdict from the launched sim loop within 150 s");
    println!("launched sim loop: {} after {:.1} s", verdict.data, started.elapsed().as_secs_f64());
    let v: serde_json::Value = serde_json::from_str(&verdict.data).unwrap();
    assert_eq!(v["success"], true, "{}", verdict.data);
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn sigterm_mid_drive_leaves_a_zero_twist_as_the_last_command() {
    guard();
    let rung = env!("CARGO_BIN_EXE_rung");
    let (config_dir, urdf) = (format!("{ROOT}/config"), format!("{ROOT}/urdf/rung_robot.urdf"));
    let node = |mode: &str| {
        spawn(&[
            rung,
            "node",
            "--mode",
            mode,
            "--seed",
            "3",
            "--allow-unauthenticated",
            "--config-dir",
            &config_dir,
            "--urdf",
            &urdf,
        ])
    };
    let config = NodeConfig::default();
    let mut bus = Bus::new("rung_test_sigterm", &config.qos, &RosArgs::default()).unwrap();
    let twists = bus.subscription::<Twist>(&config.topics.cmd_vel, TopicKind::Command).unwrap();
    let mut processes = Processes(vec![node("sim"), node("auto")]);
    let moving = |t: &Twist| t.linear.x.abs() > 0.02 || t.angular.z.abs() > 0.02;
    assert!(
        wait_for(Duration::from_secs(90), || drain(&twists, &config.topics.cmd_vel).into_iter().find(moving)).is_some(),
        "the base never drove"
    );
    std::thread::sleep(Duration::from_millis(700));
    let before = drain(&twists, &config.topics.cmd_vel);
    assert!(before.iter().any(moving), "the base stopped driving before the signal: {before:?}");
    let auto = &mut processes.0[1];
    let sent = Instant::now();
    let status = Command::new("kill").args(["-TERM", &auto.id().to_string()]).status().unwrap();
    assert!(status.success());
    // Read the twists while the node stops (a reader may drop a writer's samples once its
    // participant is gone), until half a second after it exited.
    let mut after: Vec<Twist> = Vec::new();
    let exit = wait_for(Duration::from_secs(10), || {
        after.extend(drain(&twists, &config.topics.cmd_vel));
        auto.try_wait().unwrap()
    })
    .expect("the auto node exits on SIGTERM");
    let exited = Instant::now();
    while exited.elapsed() < Duration::from_millis(500) {
        after.extend(drain(&twists, &config.topics.cmd_vel));
        std::thread::sleep(Duration::from_millis(5));
    }
    let last = after.last().expect("twists after the signal");
    println!(
        "SIGTERM mid-drive: the node exited ({exit}) {:.0} ms after the signal; last of {} twists: linear {:.3} m/s, angular {:.3} rad/s",
        sent.elapsed().as_secs_f64() * 1e3,
        after.len(),
        last.linear.x,
        last.angular.z
    );
    assert!(!moving(last) && last.linear.x == 0.0 && last.angular.z == 0.0, "the last twist moves: {last:?}");
}
