//! What the DDS tests share: the network guard, the stack, nodes on threads, a log capture, a
//! test participant and the true target of a trial world.

#![allow(dead_code)]

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nalgebra::Point3;
use rung_hook::{StackConfig, StackPaths};
use rung_ros::{MissionOutcome, NodeConfig, RosArgs};
use rung_sim::{Simulator, TrialWorld};

/// Refuses to go on outside a private network namespace.
pub fn guard() {
    if let Err(e) = rung_ros::ensure_private_network() {
        panic!("refusing to run a DDS test: {e}\nrun: scripts/netns-run.sh cargo test -p rung-ros-sim --test dds -- --ignored --test-threads=1");
    }
}

/// The robot's stack config at the repository's defaults, read once.
pub fn stack() -> &'static StackConfig {
    static STACK: OnceLock<StackConfig> = OnceLock::new();
    STACK.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let paths = StackPaths {
            config_dir: root.join("config"),
            urdf: root.join("urdf/rung_robot.urdf"),
            ..Default::default()
        };
        StackConfig::load(&paths).expect("the stack's files load")
    })
}

/// The trials' simulator at the repository's defaults, built once.
pub fn sim() -> &'static Simulator {
    static SIM: OnceLock<Simulator> = OnceLock::new();
    SIM.get_or_init(|| {
        let s = stack();
        let mut sim = Simulator::new(Default::default(), Default::default(), &s.robot_model, &s.robot, &s.planner.claw)
            .expect("the simulator builds");
        // Its camera as late as the robot believes.
        sim.nominal_image_delay_s = s.hook.perception.image_delay_s;
        sim
    })
}

/// Everything logged, for tests that check a logged reason.
pub fn logs() -> &'static Mutex<Vec<u8>> {
    static LOGS: OnceLock<Mutex<Vec<u8>>> = OnceLock::new();
    static INIT: OnceLock<()> = OnceLock::new();
    let buffer = LOGS.get_or_init(|| Mutex::new(Vec::new()));
    INIT.get_or_init(|| {
        struct Capture;
        impl Write for Capture {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                logs().lock().unwrap().extend_from_slice(b);
                std::io::stderr().write_all(b)?;
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let _ = tracing_subscriber::fmt()
            .with_env_filter(tracing_subscriber::EnvFilter::new("info,rustdds=warn,ros2_client=warn"))
            .with_ansi(false)
            .with_writer(|| Capture)
            .try_init();
    });
    buffer
}

/// The text logged so far.
pub fn logged() -> String {
    String::from_utf8_lossy(&logs().lock().unwrap()).into_owned()
}

/// The node config with every topic under `/<prefix>` (tests do not hear each other's nodes).
pub fn config(prefix: &str) -> NodeConfig {
    let mut c = NodeConfig::default();
    let remaps: Vec<(String, String)> =
        c.topics.all().iter().map(|(_, t)| (t.to_string(), format!("/{prefix}{t}"))).collect();
    c.remap(&remaps).unwrap();
    c.control.frame_timeout_s = 1.0;
    // The tests' own participants, in a private namespace, command the simulated robot.
    c.auth.allow_unauthenticated = true;
    c
}

/// Nodes on threads, stopped and joined when dropped.
pub struct Nodes {
    pub stop: Arc<AtomicBool>,
    handles: Vec<JoinHandle<()>>,
}

impl Nodes {
    pub fn new() -> Self {
        Nodes { stop: Arc::new(AtomicBool::new(false)), handles: Vec::new() }
    }

    pub fn sim(&mut self, config: &NodeConfig, seed: u64) {
        self.sim_with(config, sim(), seed);
    }

    /// The sim node of `simulator` (another sensor, say).
    pub fn sim_with(&mut self, config: &NodeConfig, simulator: &'static Simulator, seed: u64) {
        let (c, stop) = (config.clone(), self.stop.clone());
        self.handles.push(std::thread::spawn(move || {
            rung_ros_sim::run(&c, &RosArgs::default(), simulator, seed, &stop).expect("the sim node runs")
        }));
    }

    pub fn assist(&mut self, config: &NodeConfig) {
        self.assist_with(config, RosArgs::default());
    }

    /// The assist node with these ROS arguments (an enclave, say).
    pub fn assist_with(&mut self, config: &NodeConfig, ros: RosArgs) {
        let (c, stop) = (config.clone(), self.stop.clone());
        self.handles.push(std::thread::spawn(move || {
            rung_ros::assist::run(&c, &ros, stack(), None, None, &stop).expect("the assist node runs")
        }));
    }

    /// The sim node with these ROS arguments.
    pub fn sim_args(&mut self, config: &NodeConfig, ros: RosArgs, seed: u64) {
        let (c, stop) = (config.clone(), self.stop.clone());
        self.handles.push(std::thread::spawn(move || {
            rung_ros_sim::run(&c, &ros, sim(), seed, &stop).expect("the sim node runs")
        }));
    }

    pub fn auto(&mut self, config: &NodeConfig) -> Arc<Mutex<Option<MissionOutcome>>> {
        let (c, stop) = (config.clone(), self.stop.clone());
        let outcome = Arc::new(Mutex::new(None));
        let out = outcome.clone();
        self.handles.push(std::thread::spawn(move || {
            let o = rung_ros::auto::run(&c, &RosArgs::default(), stack(), None, &stop).expect("the auto node runs");
            *out.lock().unwrap() = Some(o);
        }));
        outcome
    }

    /// Stops every node and waits for them; panics when one does not stop within `limit`.
    pub fn stop_within(&mut self, limit: Duration) {
        self.stop.store(true, Ordering::Relaxed);
        let started = Instant::now();
        for h in self.handles.drain(..) {
            assert!(finished_by(&h, started, limit), "a node did not stop within {limit:?}: it hangs");
            h.join().expect("a node thread panicked");
        }
    }
}

/// Waits until `h` has finished or `limit` has passed since `started`; whether it finished.
fn finished_by(h: &JoinHandle<()>, started: Instant, limit: Duration) -> bool {
    while !h.is_finished() && started.elapsed() < limit {
        std::thread::sleep(Duration::from_millis(10));
    }
    h.is_finished()
}

impl Drop for Nodes {
    /// Stops every node and joins those that stop within 30 s; a node hung in its DDS
    /// participant is left behind (the test has failed by then), so that the run goes on to its
    /// end instead of waiting for it.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        let started = Instant::now();
        for h in self.handles.drain(..) {
            if finished_by(&h, started, Duration::from_secs(30)) {
                let _ = h.join();
            } else {
                eprintln!("a node did not stop within 30 s; left running");
            }
        }
    }
}

/// The trial world of `seed` and its target rung (the one nearest the perception's target
/// height), with the point of its surface facing the start camera (world = odom at the start).
pub fn target(seed: u64) -> (TrialWorld, usize, Point3<f64>) {
    let s = sim();
    let world = s.world(seed).unwrap();
    let h = stack().hook.perception.target_height_m;
    let (index, rung) = world
        .rungs
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1.centre.z - h).abs().total_cmp(&(b.1.centre.z - h).abs()))
        .unwrap();
    let camera = (world.start.isometry() * s.camera_in_base).translation.vector;
    let to_camera = camera - rung.centre.coords;
    let across = (to_camera - rung.axis.into_inner() * rung.axis.dot(&to_camera)).normalize();
    let surface = rung.centre + across * (0.5 * rung.diameter_m);
    (world, index, surface)
}

/// Polls `f` every 5 ms until it gives a value or `limit` passes.
pub fn wait_for<T>(limit: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let started = Instant::now();
    while started.elapsed() < limit {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}
