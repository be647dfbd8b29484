//! Inputs the fuzz targets (`fuzz/`) found crashing the trajectory code, and their neighbours,
//! each now an answer or a one-line error.

use rung_plan::{JointTrajectory, TrajectoryPoint};

fn point(t: f64, q: f64) -> TrajectoryPoint {
    TrajectoryPoint { time_from_start_s: t, positions: vec![q, -q], velocities: vec![], accelerations: vec![] }
}

#[test]
fn a_trajectory_without_velocities_is_sampled_as_starting_and_ending_at_rest() {
    // A ROS JointTrajectory may carry positions alone (the reference CDR in tests/data/cdr does):
    // positions_at indexed the missing velocities and panicked (the `cdr` target, through
    // rung_ros::convert::trajectory_from_msg, as the simulated robot node executes it).
    let t =
        JointTrajectory { joint_names: vec!["a".into(), "b".into()], points: vec![point(0.0, 0.0), point(2.0, 1.0)] };
    assert_eq!(t.positions_at(1.0), vec![0.5, -0.5]);
    let quarter = t.positions_at(0.5)[0];
    assert!((quarter - 0.15625).abs() < 1e-12, "{quarter}"); // 3 s^2 - 2 s^3 at s = 1/4
    assert_eq!(t.positions_at(3.0), vec![1.0, -1.0]);
}

#[test]
fn times_that_are_not_numbers_hold_the_last_point_instead_of_panicking() {
    let t = JointTrajectory {
        joint_names: vec!["a".into(), "b".into()],
        points: vec![point(f64::NAN, 0.0), point(f64::NAN, 1.0)],
    };
    assert_eq!(t.positions_at(0.5), vec![1.0, -1.0]);
}

fn csv_error(text: &str) -> String {
    let e = JointTrajectory::read_csv(text.as_bytes()).unwrap_err().to_string();
    assert!(!e.contains('\n'), "{e}");
    e
}

#[test]
fn a_trajectory_csv_with_a_value_that_is_not_finite_or_a_time_going_back_is_refused() {
    let header = "time_from_start_s,j_position_rad,j_velocity_rad_per_s,j_acceleration_rad_per_s2\n";
    let e = csv_error(&format!("{header}NaN,0,0,0\n"));
    assert!(e.contains("trajectory CSV") && e.contains("row 2: \"NaN\" is not a finite number"), "{e}");
    let e = csv_error(&format!("{header}0,0,0,0\n0.5,inf,0,0\n"));
    assert!(e.contains("row 3: \"inf\" is not a finite number"), "{e}");
    let e = csv_error(&format!("{header}0,0,0,0\n1,0,0,0\n0.5,0,0,0\n"));
    assert!(e.contains("row 4: time_from_start_s 0.5 comes before the previous row's 1"), "{e}");
    let ok = JointTrajectory::read_csv(format!("{header}0,0,0,0\n1,0.5,0,0\n").as_bytes()).unwrap();
    assert_eq!(ok.positions_at(1.0), vec![0.5]);
}

#[test]
fn a_plan_json_whose_unknown_phase_name_holds_line_breaks_gives_one_line() {
    // The `plan_files` target's five crashes: serde_json quotes an unknown phase name as it
    // decoded it, so the `\n` and `\r` escapes in the file became line breaks in the message.
    let text = r#"{"timings":{"phases":[{"name":"lift\nnow\r","start_s":0,"end_s":1}]}}"#;
    let e = rung_plan::HookPlan::from_json(text).unwrap_err().to_string();
    assert!(!e.contains('\n') && !e.contains('\r'), "{e:?}");
    assert!(e.starts_with("cannot read plan JSON: unknown variant `lift\\nnow\\r`"), "{e}");
}
