//! Motion only on authenticated commands: an assist node without DDS Security and without
//! `--allow-unauthenticated` says so at start, still measures a click, and refuses the
//! confirmation: the robot does not move. In the private namespace:
//!
//!     scripts/netns-run.sh cargo test -p rung-ros-sim --test dds_auth -- --ignored --test-threads=1

mod common;

use std::time::{Duration, Instant};

use common::{config, guard, logged, logs, target, wait_for, Nodes};
use rung_msgs::geometry_msgs::{PointStamped, Twist};
use rung_msgs::std_msgs::Bool;
use rung_msgs::RungEstimate;
use rung_ros::{convert, drain, send, Bus, RosArgs, TopicKind};

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn without_security_or_the_flag_a_confirmation_is_refused_and_the_robot_does_not_move() {
    guard();
    logs();
    let mut c = config("noauth");
    c.auth.allow_unauthenticated = false;
    let seed = 3;
    let (_, _, surface) = target(seed);
    let start = logged().len();
    let mut nodes = Nodes::new();
    let mut sim_config = c.clone();
    sim_config.auth.allow_unauthenticated = true;
    nodes.sim(&sim_config, seed);
    nodes.assist(&c);
    let mut bus = Bus::new("rung_test_noauth", &c.qos, &RosArgs::default()).unwrap();
    let t = &c.topics;
    let click_pub = bus.publisher::<PointStamped>(&t.clicked_point, TopicKind::Command).unwrap();
    let confirm_pub = bus.publisher::<Bool>(&t.confirm, TopicKind::Command).unwrap();
    let estimates = bus.subscription::<RungEstimate>(&t.estimate, TopicKind::Command).unwrap();
    let twists = bus.subscription::<Twist>(&t.cmd_vel, TopicKind::Command).unwrap();
    let moving = |tw: &Twist| tw.linear.x.abs() > 1e-6 || tw.angular.z.abs() > 1e-6;
    let click =
        PointStamped { header: convert::header(convert::now(), &c.frames.odom), point: convert::point_msg(&surface) };
    std::thread::sleep(Duration::from_secs(3));
    let mut clicked_at = Instant::now() - Duration::from_secs(10);
    let mut moved = false;
    let estimate = wait_for(Duration::from_secs(60), || {
        if clicked_at.elapsed() > Duration::from_secs(4) {
            send(&click_pub, &t.clicked_point, click.clone());
            clicked_at = Instant::now();
        }
        moved |= drain(&twists, &t.cmd_vel).iter().any(moving);
        drain(&estimates, &t.estimate).pop()
    })
    .expect("the node still measures a click");
    assert!(estimate.diameter_m > 0.01 && estimate.diameter_m < 0.06, "{}", estimate.diameter_m);
    let log = logged()[start..].to_string();
    assert!(
        log.contains("rung_assist: DDS Security is not enabled")
            && log.contains("motion commands (true on /noauth/rung/confirm"),
        "{log}"
    );
    // The operator confirms: refused, said once, and nothing moves.
    let before = logged().len();
    let refused = wait_for(Duration::from_secs(10), || {
        send(&confirm_pub, &t.confirm, Bool { data: true });
        std::thread::sleep(Duration::from_millis(100));
        moved |= drain(&twists, &t.cmd_vel).iter().any(moving);
        logged()[before..]
            .contains("/noauth/rung/confirm: dropped a message: a motion command from an unauthenticated participant")
            .then_some(())
    });
    assert!(refused.is_some(), "the confirmation was not refused:\n{}", &logged()[before..]);
    std::thread::sleep(Duration::from_millis(1500));
    moved |= drain(&twists, &t.cmd_vel).iter().any(moving);
    assert!(!moved, "the base was commanded to move");
    nodes.stop_within(Duration::from_secs(10));
}
