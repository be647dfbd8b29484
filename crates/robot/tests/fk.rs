//! FK at zero and at hand-computed configurations, and refusals.

mod common;

use common::{arm, full, robot, H};
use nalgebra::Vector3;
use rung_robot::RobotError;

fn assert_vec(v: &Vector3<f64>, x: f64, y: f64, z: f64) {
    assert!((v - Vector3::new(x, y, z)).norm() < 1e-12, "got {v:?}, want ({x}, {y}, {z})");
}

#[test]
fn model_has_the_expected_tree() {
    let r = robot();
    assert_eq!(r.root_link().name, "base_footprint");
    assert_eq!(r.dof(), 8); // two wheels + six arm joints
    for name in ["base_link", "claw_link", "claw_tcp", "camera_link", "camera_color_optical_frame", "link7"] {
        r.link_index(name).unwrap();
    }
    let a = arm(&r);
    let names: Vec<&str> = a.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6"]);
    let l = a.limits();
    assert!((l[0].upper - 0.75 * std::f64::consts::PI).abs() < 1e-15);
    assert!((l[5].lower + 0.9 * std::f64::consts::PI).abs() < 1e-15);
    assert_eq!(l[3].velocity, 6.5);
}

#[test]
fn tcp_at_zero() {
    let r = robot();
    let a = arm(&r);
    let t = a.fk(&[0.0; 6]).unwrap();
    // x: mount 0.15 + 0.030 + 0.195 + 0.063 + 0.123 + claw 0.06; z: 0.175 + 0.126 + 0.033 + 0.264 + 0.030
    assert_vec(&t.translation.vector, 0.621, 0.0, 0.628);
    assert!(t.rotation.angle() < 1e-15);
}

#[test]
fn camera_frames_at_zero() {
    let r = robot();
    let poses = r.link_poses(&vec![0.0; r.dof()]).unwrap();
    let cam = poses[r.link_index("camera_link").unwrap()];
    // mast at x = -0.15 on the body top (0.175), camera 0.02 ahead and 0.825 up: 1.00 m above the floor
    assert_vec(&cam.translation.vector, -0.13, 0.0, 1.0);
    let opt = poses[r.link_index("camera_color_optical_frame").unwrap()];
    // REP-103 optical: z forward (pitched down 0.2 rad), x right, y down
    let (s, c) = 0.2f64.sin_cos();
    assert_vec(&(opt.rotation * Vector3::z()), c, 0.0, -s);
    assert_vec(&(opt.rotation * Vector3::x()), 0.0, -1.0, 0.0);
    assert_vec(&(opt.rotation * Vector3::y()), -s, 0.0, -c);
}

#[test]
fn tcp_at_hand_computed_configurations() {
    let r = robot();
    let a = arm(&r);
    // joint1 = +90 deg: the TCP (0.471 m ahead of the joint1 axis at x = 0.15) swings to +y.
    let t = a.fk(&[H, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    assert_vec(&t.translation.vector, 0.15, 0.471, 0.628);
    assert_vec(&(t.rotation * Vector3::x()), 0.0, 1.0, 0.0);
    // joint2 = +90 deg about y through (0.15, 0.069, 0.334): (dx, dz) = (0.471, 0.294) -> (0.294, -0.471)
    let t = a.fk(&[0.0, H, 0.0, 0.0, 0.0, 0.0]).unwrap();
    assert_vec(&t.translation.vector, 0.444, 0.0, -0.137);
    // joint3 = -90 deg about y through (0.18, 0.0575, 0.598): (0.441, 0.030) -> (-0.030, 0.441); tool points up
    let t = a.fk(&[0.0, 0.0, -H, 0.0, 0.0, 0.0]).unwrap();
    assert_vec(&t.translation.vector, 0.15, 0.0, 1.039);
    assert_vec(&(t.rotation * Vector3::x()), 0.0, 0.0, 1.0);
    // joint5 = +90 deg about y through the wrist centre (0.438, 0, 0.628): the TCP 0.183 m below it
    let t = a.fk(&[0.0, 0.0, 0.0, 0.0, H, 0.0]).unwrap();
    assert_vec(&t.translation.vector, 0.438, 0.0, 0.445);
    // joint4 and joint6 roll about the tool axis: the TCP stays, the tool z axis turns
    let t = a.fk(&[0.0, 0.0, 0.0, 0.3, 0.0, 0.4]).unwrap();
    assert_vec(&t.translation.vector, 0.621, 0.0, 0.628);
    let (s, c) = 0.7f64.sin_cos();
    assert_vec(&(t.rotation * Vector3::z()), 0.0, -s, c);
    // joint2 = +30 deg and joint3 = -30 deg: the forearm stays level, shifted forward and down
    let d = std::f64::consts::FRAC_PI_6;
    let t = a.fk(&[0.0, d, -d, 0.0, 0.0, 0.0]).unwrap();
    // elbow (0.030, 0.264) from joint2 rotated by 30 deg: x' = 0.030 cos + 0.264 sin, z' = -0.030 sin + 0.264 cos
    let (s, c) = d.sin_cos();
    let (ex, ez) = (0.030 * c + 0.264 * s, -0.030 * s + 0.264 * c);
    assert_vec(&t.translation.vector, 0.15 + ex + 0.441, 0.0, 0.334 + ez + 0.030);
}

#[test]
fn full_tree_fk_matches_chain_fk() {
    let r = robot();
    let a = arm(&r);
    let q = [0.4, -0.3, 0.8, 1.0, -0.6, 2.0];
    let poses = r.link_poses(&full(&r, &a, &q)).unwrap();
    let tcp = poses[r.link_index("claw_tcp").unwrap()];
    let base = poses[r.link_index("base_link").unwrap()];
    let chain = a.fk(&q).unwrap();
    assert!(((base.inverse() * tcp).translation.vector - chain.translation.vector).norm() < 1e-14);
    // frames(): the flange is the last joint frame, the tip the last entry
    let frames = a.frames(&q).unwrap();
    assert_eq!(frames.len(), 7);
    assert!((frames[6].translation.vector - chain.translation.vector).norm() < 1e-15);
    let flange = poses[r.link_index("link7").unwrap()];
    assert!((flange.translation.vector - frames[5].translation.vector).norm() < 1e-14);
}

#[test]
fn fk_refuses_bad_joint_values() {
    let r = robot();
    let a = arm(&r);
    match a.fk(&[0.0; 5]) {
        Err(RobotError::WrongJointCount { expected: 6, got: 5, .. }) => {}
        other => panic!("{other:?}"),
    }
    let err = a.fk(&[0.0, 1.6, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(err, RobotError::OutsideLimits { ref joint, .. } if joint == "joint2"));
    assert!(err.to_string().contains("joint `joint2` value 1.600000 is outside its limits"));
    assert!(matches!(a.fk(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]), Err(RobotError::NotFinite { .. })));
    assert!(r.link_poses(&[0.0; 3]).is_err());
    assert!(a.jacobian(&[0.0, 0.0, 0.0, 0.0, 0.0, 3.0]).is_err());
}

#[test]
fn chains_between_unrelated_links_are_refused() {
    let r = robot();
    assert!(matches!(r.chain("claw_tcp", "base_link"), Err(RobotError::NotAChain { .. })));
    assert!(matches!(r.chain("base_link", "nope"), Err(RobotError::UnknownLink { .. })));
}
