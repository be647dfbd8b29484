//! Inputs the `cdr` fuzz target (`fuzz/`) found crashing what the nodes do with a message.

use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_ros::convert::trajectory_from_msg;

#[test]
fn a_trajectory_message_with_positions_only_is_executed_without_a_panic() {
    // The reference JointTrajectory (tests/data/cdr, written by rosbags) gives its second point
    // no velocities: converted and sampled as the simulated robot node does, it panicked in
    // positions_at.
    let bytes = include_bytes!("../../../tests/data/cdr/trajectory_msgs__msg__JointTrajectory.cdr");
    let msg: JointTrajectory = rung_msgs::from_cdr(bytes).unwrap();
    assert!(msg.points[1].velocities.is_empty());
    let names: Vec<String> = msg.joint_names.clone();
    let trajectory = trajectory_from_msg(&msg, &names).unwrap();
    let (first, last) = (&trajectory.points[0], trajectory.points.last().unwrap());
    let mid = 0.5 * (first.time_from_start_s + last.time_from_start_s);
    // At rest at both ends: half way at half time, (0, 0.1) -> (0.5, 0.6).
    let q = trajectory.positions_at(mid);
    assert!((q[0] - 0.25).abs() < 1e-12 && (q[1] - 0.35).abs() < 1e-12, "{q:?}");
    assert_eq!(trajectory.positions_at(last.time_from_start_s + 1.0), last.positions);
}
