//! The differential base: geometry from the URDF, wheel kinematics, paths within limits,
//! odometry.

mod common;

use proptest::prelude::*;
use rung_robot::{BaseLimits, BaseTrajectory, DiffDrive, DiffDriveGeometry, Odometry, Pose2};

fn base() -> DiffDrive {
    let limits = BaseLimits { max_wheel_speed_rad_per_s: 6.9, max_wheel_acceleration_rad_per_s2: 6.9 };
    DiffDrive::from_model(&common::robot(), limits).unwrap()
}

/// Largest wheel speed and acceleration along a trajectory, from its samples.
fn wheel_extremes(b: &DiffDrive, t: &BaseTrajectory) -> (f64, f64) {
    let mut vmax: f64 = 0.0;
    let mut amax: f64 = 0.0;
    for w in t.samples.windows(2) {
        let (l0, r0) = b.wheel_speeds(w[0].v, w[0].omega);
        let (l1, r1) = b.wheel_speeds(w[1].v, w[1].omega);
        vmax = vmax.max(l1.abs()).max(r1.abs());
        let dt = w[1].t - w[0].t;
        if dt > 1e-9 {
            amax = amax.max(((l1 - l0) / dt).abs()).max(((r1 - r0) / dt).abs());
        }
    }
    (vmax, amax)
}

/// Replays a trajectory's twists through odometry (midpoint twist per interval).
fn replay(b: &DiffDrive, t: &BaseTrajectory) -> Pose2 {
    let mut odo = Odometry::new(b.geometry.clone(), t.samples[0].pose);
    for w in t.samples.windows(2) {
        odo.update_twist(0.5 * (w[0].v + w[1].v), 0.5 * (w[0].omega + w[1].omega), w[1].t - w[0].t);
    }
    odo.pose
}

#[test]
fn geometry_comes_from_the_urdf() {
    let g = DiffDriveGeometry::from_model(&common::robot()).unwrap();
    assert_eq!(g.wheel_radius_m, 0.0725);
    assert!((g.tread_m - 0.30).abs() < 1e-15);
    assert_eq!((g.left_wheel_joint.as_str(), g.right_wheel_joint.as_str()), ("left_wheel_joint", "right_wheel_joint"));
    let arm_only = rung_robot::RobotModel::from_urdf_file(common::data("offset_wrist.urdf")).unwrap();
    assert!(DiffDriveGeometry::from_model(&arm_only)
        .unwrap_err()
        .to_string()
        .contains("exactly two continuous joints"));
}

#[test]
fn wheel_speeds_and_twist_are_inverse() {
    let b = base();
    let (l, r) = b.wheel_speeds(0.4, -0.7);
    let (v, w) = b.twist(l, r);
    assert!((v - 0.4).abs() < 1e-15 && (w + 0.7).abs() < 1e-15);
    assert!((b.max_speed_m_per_s() - 6.9 * 0.0725).abs() < 1e-15);
    assert!((b.max_turn_rate_rad_per_s() - 2.0 * 6.9 * 0.0725 / 0.30).abs() < 1e-12);
}

#[test]
fn turn_drive_turn_times_a_straight_run_by_hand() {
    let b = base();
    let t = b.turn_drive_turn(Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0)).unwrap();
    // wheel angle 1 / 0.0725 = 13.79 rad at 6.9 rad/s and 6.9 rad/s^2: 1 s up, 1 s down, cruise 13.79/6.9 - 1
    let expected = 2.0 + (1.0 / 0.0725 - 6.9) / 6.9;
    assert!((t.duration() - expected).abs() < 1e-9, "{}", t.duration());
    let mid = t.at(0.5 * t.duration()).unwrap();
    assert!((mid.pose.x - 0.5).abs() < 1e-9 && mid.pose.y.abs() < 1e-12);
    assert!((mid.v - b.max_speed_m_per_s()).abs() < 1e-9);
}

#[test]
fn turn_in_place_only() {
    let b = base();
    let t = b.turn_drive_turn(Pose2::new(1.0, 2.0, 0.0), Pose2::new(1.0, 2.0, 3.0)).unwrap();
    assert!(t.samples.iter().all(|s| s.pose.x == 1.0 && s.pose.y == 2.0));
    assert!((t.samples.last().unwrap().pose.theta - 3.0).abs() < 1e-12);
}

#[test]
fn absurd_goals_and_empty_trajectories_are_refused() {
    let b = base();
    assert!(b.turn_drive_turn(Pose2::new(0.0, 0.0, 0.0), Pose2::new(1e9, 0.0, 0.0)).is_err());
    assert!(b.turn_drive_turn(Pose2::new(f64::NAN, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0)).is_err());
    assert!(BaseTrajectory { samples: Vec::new() }.at(1.0).is_none());
}

#[test]
fn smooth_path_refuses_cusps() {
    let b = base();
    let e = b.smooth_path(Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.0, 0.0, 1.0)).unwrap_err();
    assert!(e.to_string().contains("use turn-drive-turn"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn turn_drive_turn_stays_within_limits_and_arrives(
        x in -2.0f64..2.0, y in -2.0f64..2.0, th0 in -3.0f64..3.0, th1 in -3.0f64..3.0,
    ) {
        let b = base();
        let start = Pose2::new(0.1, -0.2, th0);
        let goal = Pose2::new(x, y, th1);
        let t = b.turn_drive_turn(start, goal).unwrap();
        let (v, a) = wheel_extremes(&b, &t);
        prop_assert!(v <= 6.9 * (1.0 + 1e-9), "wheel speed {v}");
        prop_assert!(a <= 6.9 * (1.0 + 1e-6), "wheel acceleration {a}");
        let end = replay(&b, &t);
        prop_assert!((end.x - x).abs() < 2e-3 && (end.y - y).abs() < 2e-3, "{end:?}");
    }

    #[test]
    fn smooth_paths_stay_within_limits_and_arrive(
        x in 0.5f64..2.0, y in -1.0f64..1.0, th1 in -0.6f64..0.6,
    ) {
        let b = base();
        let t = b.smooth_path(Pose2::new(0.0, 0.0, 0.0), Pose2::new(x, y, th1)).unwrap();
        let (v, _) = wheel_extremes(&b, &t);
        prop_assert!(v <= 6.9 * (1.0 + 1e-9), "wheel speed {v}");
        let end = t.samples.last().unwrap();
        prop_assert!((end.pose.x - x).abs() < 1e-9 && (end.pose.y - y).abs() < 1e-9);
        prop_assert!((end.pose.theta - th1).abs() < 1e-9);
        let replayed = replay(&b, &t);
        prop_assert!((replayed.x - x).abs() < 5e-3 && (replayed.y - y).abs() < 5e-3, "{replayed:?}");
    }

    #[test]
    fn odometry_of_a_circle_is_exact(r_wheel in 0.0f64..20.0, steps in 1usize..50) {
        let g = DiffDriveGeometry { wheel_radius_m: 0.0725, tread_m: 0.3, left_wheel_joint: "l".into(), right_wheel_joint: "r".into() };
        let mut odo = Odometry::new(g, Pose2::new(0.0, 0.0, 0.0));
        // left wheel still, right wheel turns r_wheel rad: a circle about the left wheel (radius tread/2)
        for _ in 0..steps {
            odo.update(0.0, r_wheel / steps as f64);
        }
        let dth = 0.0725 * r_wheel / 0.3;
        let rc = 0.15;
        prop_assert!((odo.pose.x - rc * dth.sin()).abs() < 1e-12);
        prop_assert!((odo.pose.y - rc * (1.0 - dth.cos())).abs() < 1e-12);
    }
}
