//! Motion only on authenticated commands, with DDS Security (RustDDS's builtin plugins) and a
//! keystore from `make keystore` (scripts/keystore.sh): the assist and sim nodes run with their
//! enclaves; a participant without a certificate is never heard (its click and confirmation
//! reach nobody, the robot does not move); one whose permissions do not allow publishing the
//! confirmation is refused the writer; the operator's enclave clicks, confirms, and the robot
//! moves. Default topic names (the permissions name them). In the private namespace:
//!
//!     scripts/netns-run.sh cargo test -p rung-ros-sim --test dds_security -- --ignored --test-threads=1

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::{guard, logged, logs, target, wait_for, Nodes};
use rung_msgs::geometry_msgs::{PointStamped, Twist};
use rung_msgs::std_msgs::Bool;
use rung_msgs::RungEstimate;
use rung_ros::{convert, drain, send, Bus, NodeConfig, RosArgs, TopicKind};

fn keystore(dir: &Path) -> Option<PathBuf> {
    if Command::new("openssl").arg("version").output().is_err() {
        return None;
    }
    let ks = dir.join("keystore");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/keystore.sh");
    let out = Command::new(script).arg(&ks).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    Some(ks)
}

fn enclave(ks: &Path, name: &str) -> RosArgs {
    RosArgs { keystore: Some(ks.to_path_buf()), enclave: Some(name.into()), ..Default::default() }
}

/// A participant that clicks the target of `seed` and confirms, watching the base's command.
struct Operator {
    click: ros2_client::Publisher<PointStamped>,
    confirm: ros2_client::Publisher<Bool>,
    estimates: Option<ros2_client::Subscription<RungEstimate>>,
    twists: Option<ros2_client::Subscription<Twist>>,
    _bus: Bus,
}

impl Operator {
    fn new(c: &NodeConfig, name: &str, ros: &RosArgs) -> Self {
        let mut bus = Bus::new(name, &c.qos, ros).unwrap();
        let t = &c.topics;
        Operator {
            click: bus.publisher(&t.clicked_point, TopicKind::Command).unwrap(),
            confirm: bus.publisher(&t.confirm, TopicKind::Command).unwrap(),
            estimates: bus.subscription(&t.estimate, TopicKind::Command).ok(),
            twists: bus.subscription(&t.cmd_vel, TopicKind::Command).ok(),
            _bus: bus,
        }
    }

    fn moved(&self, c: &NodeConfig) -> bool {
        self.twists.as_ref().is_some_and(|s| {
            drain(s, &c.topics.cmd_vel).iter().any(|t| t.linear.x.abs() > 1e-6 || t.angular.z.abs() > 1e-6)
        })
    }

    /// Clicks the target every 4 s until an estimate comes (or `limit` passes).
    fn click_until_estimate(
        &self,
        c: &NodeConfig,
        surface: &nalgebra::Point3<f64>,
        limit: Duration,
    ) -> Option<RungEstimate> {
        let click = PointStamped {
            header: convert::header(convert::now(), &c.frames.odom),
            point: convert::point_msg(surface),
        };
        let mut clicked_at = Instant::now() - Duration::from_secs(10);
        wait_for(limit, || {
            if clicked_at.elapsed() > Duration::from_secs(4) {
                send(&self.click, &c.topics.clicked_point, click.clone());
                clicked_at = Instant::now();
            }
            drain(self.estimates.as_ref()?, &c.topics.estimate).pop()
        })
    }
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn only_a_participant_with_a_permitted_certificate_moves_the_robot() {
    guard();
    logs();
    let dir = tempfile::tempdir().unwrap();
    let Some(ks) = keystore(dir.path()) else {
        eprintln!("skipped: openssl is not installed (the keystore is made with it)");
        return;
    };
    let mut c = NodeConfig::default();
    c.control.frame_timeout_s = 1.0;
    c.auth.dds_security = true;
    let seed = 3;
    let (_, _, surface) = target(seed);
    let start = logged().len();
    let mut nodes = Nodes::new();
    nodes.sim_args(&c, enclave(&ks, "/rung/sim"), seed);
    nodes.assist_with(&c, enclave(&ks, "/rung/assist"));
    // The two nodes authenticate each other: the assist node takes the sim camera's camera_info.
    let secured =
        wait_for(Duration::from_secs(60), || logged()[start..].contains("rung_assist: camera 640x480").then_some(()));
    assert!(secured.is_some(), "the secured nodes did not hear each other:\n{}", &logged()[start..]);
    std::thread::sleep(Duration::from_secs(2));

    // Without a certificate: nothing it publishes reaches the node, nothing moves.
    let stranger = Operator::new(&c, "rung_test_stranger", &RosArgs::default());
    let heard = stranger.click_until_estimate(&c, &surface, Duration::from_secs(10));
    for _ in 0..10 {
        send(&stranger.confirm, &c.topics.confirm, Bool { data: true });
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(heard.is_none(), "a participant without a certificate got an estimate");
    assert!(!logged()[start..].contains("rung_assist: measuring the rung"), "the node took a stranger's click");
    assert!(!stranger.moved(&c), "the stranger saw the base move");
    drop(stranger);

    // A certificate whose permissions do not allow publishing the confirmation: refused.
    let viewer = Bus::new("rung_test_viewer", &c.qos, &enclave(&ks, "/rung/viewer"));
    let mut viewer = viewer.expect("the viewer's participant authenticates");
    let refused = viewer.publisher::<Bool>(&c.topics.confirm, TopicKind::Command);
    let why = refused.err().expect("the viewer may not publish the confirmation").to_string();
    println!("viewer refused: {why}");
    assert!(why.contains("rung/confirm") && why.to_lowercase().replace([' ', '_'], "").contains("notallowed"), "{why}");
    drop(viewer);

    // The operator's enclave: its click is measured and its confirmation moves the robot.
    let operator = Operator::new(&c, "rung_test_operator", &enclave(&ks, "/rung/operator"));
    assert!(!operator.moved(&c), "the base moved before any confirmation");
    let estimate =
        operator.click_until_estimate(&c, &surface, Duration::from_secs(60)).expect("the operator's click is measured");
    assert!(estimate.diameter_m > 0.01 && estimate.diameter_m < 0.06, "{}", estimate.diameter_m);
    let moved = wait_for(Duration::from_secs(20), || {
        send(&operator.confirm, &c.topics.confirm, Bool { data: true });
        std::thread::sleep(Duration::from_millis(200));
        operator.moved(&c).then_some(())
    });
    assert!(moved.is_some(), "the operator's confirmation did not move the robot:\n{}", &logged()[start..]);
    println!("operator: estimate {:.2} mm, confirmed, the base drives", estimate.diameter_m * 1e3);
    send(&operator.confirm, &c.topics.confirm, Bool { data: false });
    nodes.stop_within(Duration::from_secs(15));
}
