//! Hook plans against hand-computed geometry, limits and refusals.

use nalgebra::{UnitQuaternion, Vector3};
use rung_plan::{
    check_plan, HookPlan, HookPlanner, JointTrajectory, Phase, PlanError, PlanRequest, PlannerConfig, RungEstimate,
};
use rung_robot::{pose_from_xyz_rpy, Obstacle, Pose2, RobotConfig, RobotModel, Shape};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn robot() -> (RobotModel, RobotConfig) {
    (
        RobotModel::from_urdf_file(format!("{ROOT}/urdf/rung_robot.urdf")).unwrap(),
        RobotConfig::from_file(format!("{ROOT}/config/robot.toml")).unwrap(),
    )
}

fn planner(config: PlannerConfig) -> (HookPlanner, RobotModel, RobotConfig) {
    let (model, robot) = robot();
    (HookPlanner::new(&model, &robot, config).unwrap(), model, robot)
}

/// A ladder across odom y at `x`: rungs of `diameter` at `heights`, two rails, a wall behind.
fn ladder(x: f64, heights: &[f64], diameter: f64, wall_behind_m: f64) -> Vec<Obstacle> {
    let half_pi = std::f64::consts::FRAC_PI_2;
    let mut out: Vec<Obstacle> = heights
        .iter()
        .enumerate()
        .map(|(i, &z)| Obstacle {
            name: format!("rung {i}"),
            shape: Shape::Cylinder { radius: 0.5 * diameter, half_length: 0.2 },
            pose: pose_from_xyz_rpy(x, 0.0, z, half_pi, 0.0, 0.0),
        })
        .collect();
    for (name, y) in [("left rail", 0.22), ("right rail", -0.22)] {
        out.push(Obstacle {
            name: name.into(),
            shape: Shape::Box { half_extents: Vector3::new(0.02, 0.02, 0.9) },
            pose: pose_from_xyz_rpy(x, y, 0.9, 0.0, 0.0, 0.0),
        });
    }
    out.push(Obstacle {
        name: "wall".into(),
        shape: Shape::Box { half_extents: Vector3::new(0.01, 1.5, 1.5) },
        pose: pose_from_xyz_rpy(x + wall_behind_m + 0.01, 0.0, 1.5, 0.0, 0.0, 0.0),
    });
    out
}

/// The known rung: 32 mm, 0.55 m ahead of base_link at the goal, 0.6 m high, across.
fn known_request() -> PlanRequest {
    PlanRequest {
        estimate: RungEstimate::horizontal_across([0.55, 0.0, 0.6], 0.032, 0.0005, 0.002),
        base: Pose2::new(-0.3, 0.0, 0.0),
        arm: vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0], // stowed: config/trials.toml
        obstacles: ladder(0.55, &[0.3, 0.6, 0.9, 1.2], 0.032, 0.25),
    }
}

fn fixed_goal_config() -> PlannerConfig {
    let mut c = PlannerConfig::default();
    c.goal.standoff_candidates_m = vec![0.55];
    c.goal.lateral_candidates_m = vec![0.0];
    c
}

fn assert_close(a: [f64; 3], b: [f64; 3], tol: f64) {
    for i in 0..3 {
        assert!((a[i] - b[i]).abs() < tol, "{a:?} vs {b:?}");
    }
}

fn points_in<'a>(plan: &'a HookPlan, phase: Phase) -> Vec<&'a rung_plan::TrajectoryPoint> {
    let p = plan.phase(phase).unwrap();
    plan.arm
        .points
        .iter()
        .filter(|x| x.time_from_start_s >= p.start_s - 1e-9 && x.time_from_start_s <= p.end_s + 1e-9)
        .collect()
}

#[test]
fn known_rung_has_the_hand_checked_pre_insert_pose() {
    let (planner, _, _) = planner(fixed_goal_config());
    let plan = planner.plan(&known_request()).unwrap();
    // The base stands with the rung 0.55 m straight ahead: at the odom origin, heading 0.
    assert!(plan.base_goal.x_m.abs() < 1e-12 && plan.base_goal.y_m.abs() < 1e-12 && plan.base_goal.theta_rad == 0.0);
    // By hand, from the URDF: the tine tips are 0.05 m ahead of the TCP, the throat bottom's inner
    // face 0.05 m behind it. Pre-insert puts the tips 0.08 m before the rung's near surface
    // (0.55 - 0.016): TCP x = 0.55 - 0.016 - 0.08 - 0.05 = 0.404 m. The tines' inner faces are
    // 28.5 mm either side of the TCP along z; the rung is centred between them, its axis level
    // with the TCP: TCP z = 0.6 m. Orientation: the zero configuration's, x forward, z up
    // (identity).
    assert_close(plan.pre_insert_tcp.position_m, [0.404, 0.0, 0.6], 1e-12);
    let q = plan.pre_insert_tcp.isometry().rotation;
    assert!(q.angle_to(&UnitQuaternion::identity()) < 1e-12);
    // End of insertion: the bottom 10 mm from the surface: TCP x = 0.55 + 0.05 - 0.016 - 0.010.
    assert_close(plan.insert_tcp.position_m, [0.574, 0.0, 0.6], 1e-12);
    // The lift: the (57 - 32) / 2 = 12.5 mm below the rung, then 10 mm carrying it.
    assert_close(plan.lift_tcp.position_m, [0.574, 0.0, 0.6225], 1e-12);
    // Figures: 12.5 mm clearance either side; 2 x (2 + 0.25) mm = 4.5 mm uncertainty; the axis
    // 0.05 - (-0.05 + 0.016 + 0.010) = 0.074 m past the tips; after the lift the lower tine
    // carries the rung by 10 mm.
    let c = &plan.clearances;
    assert!((c.throat_clearance_m - 0.0125).abs() < 1e-12 && (c.uncertainty_m - 0.0045).abs() < 1e-12);
    assert!((c.axis_past_tips_m - 0.074).abs() < 1e-12);
    assert!((c.lower_tine_gap_after_lift_m + 0.010).abs() < 1e-12);
    assert!(c.base_clearance_m.unwrap() >= 0.10);
    // FK of the trajectory's first insertion point is the pre-insert pose.
    let arm = planner.chain();
    let first = points_in(&plan, Phase::Insertion)[0];
    let fk = arm.fk(&first.positions).unwrap();
    assert_close(fk.translation.vector.into(), [0.404, 0.0, 0.6], 1e-9);
    assert!(fk.rotation.angle_to(&UnitQuaternion::identity()) < 1e-9);
    // The base drives 0.3 m straight ahead.
    let last = plan.base_path.last().unwrap();
    assert!((plan.base_path[0].pose.x_m + 0.3).abs() < 1e-12 && last.pose.x_m.abs() < 1e-9);
}

#[test]
fn default_candidates_put_the_pre_insert_in_front_of_the_rung_from_the_chosen_goal() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    request.estimate.centre = nalgebra::Point3::new(1.0, 0.1, 0.6);
    request.obstacles = ladder(1.0, &[0.3, 0.6, 0.9, 1.2], 0.032, 0.25);
    request.base = Pose2::new(0.0, 0.0, 0.0);
    let plan = planner.plan(&request).unwrap();
    let g = plan.base_goal;
    // The rung in the goal's base_link frame, then the pre-insert 0.146 m before it and level
    // with its axis (the rung centred between the tines).
    let (s, c) = g.theta_rad.sin_cos();
    let (dx, dy) = (1.0 - g.x_m, 0.1 - g.y_m);
    let rung = [c * dx + s * dy, -s * dx + c * dy, 0.6];
    assert!(g.theta_rad.abs() < 1e-12);
    assert!(planner.config().goal.standoff_candidates_m.iter().any(|&x| (x - rung[0]).abs() < 1e-9));
    assert_close(plan.pre_insert_tcp.position_m, [rung[0] - 0.146, rung[1], 0.6], 1e-9);
    assert!(plan.clearances.limit_margin_fraction >= 0.05);
    // The camera re-measures during the approach, within the Xtion's range.
    assert!(!plan.observation_poses.is_empty());
    assert!(plan.observation_poses.iter().all(|o| o.range_m >= 0.8 && o.range_m <= 3.5));
}

#[test]
fn insertion_waypoints_lie_on_a_straight_line() {
    let (planner, _, _) = planner(fixed_goal_config());
    let plan = planner.plan(&known_request()).unwrap();
    let arm = planner.chain();
    let a = Vector3::from(plan.pre_insert_tcp.position_m);
    let b = Vector3::from(plan.insert_tcp.position_m);
    let dir = (b - a).normalize();
    let pts = points_in(&plan, Phase::Insertion);
    assert!(pts.len() >= 30, "{} insertion points", pts.len()); // 0.175 m at 5 mm steps
    let mut prev = -1.0;
    for p in &pts {
        let fk = arm.fk(&p.positions).unwrap();
        let v = fk.translation.vector - a;
        let off_line = (v - dir * dir.dot(&v)).norm();
        assert!(off_line < 1e-6, "{off_line} m off the line");
        assert!(fk.rotation.angle_to(&UnitQuaternion::identity()) < 1e-6);
        let along = dir.dot(&v);
        assert!(along > prev && along <= (b - a).norm() + 1e-9);
        prev = along;
    }
    // The lift goes straight up by 12.5 + 10 mm.
    for p in points_in(&plan, Phase::Lift) {
        let t = arm.fk(&p.positions).unwrap().translation.vector;
        assert!((t.x - 0.574).abs() < 1e-6 && t.y.abs() < 1e-6 && t.z >= 0.6 - 1e-9 && t.z <= 0.6225 + 1e-9);
    }
}

#[test]
fn every_point_is_within_the_velocity_and_acceleration_limits() {
    let (planner, model, robot) = planner(fixed_goal_config());
    let plan = planner.plan(&known_request()).unwrap();
    let arm = planner.chain();
    let vmax: Vec<f64> = robot.arm.joint_speed_limits(arm);
    let amax = planner.config().timing.max_joint_acceleration_rad_per_s2;
    assert!((vmax[0] - 0.3 * 6.5).abs() < 1e-12);
    let pts = &plan.arm.points;
    let mut peak_v: f64 = 0.0;
    for (k, p) in pts.iter().enumerate() {
        assert!(arm.within_limits(&p.positions));
        for (v, limit) in p.velocities.iter().zip(&vmax) {
            assert!(v.abs() <= limit + 1e-12);
            peak_v = peak_v.max(v.abs() / limit);
        }
        if k > 0 {
            let prev = &pts[k - 1];
            let dt = p.time_from_start_s - prev.time_from_start_s;
            assert!(dt > 0.0);
            for j in 0..6 {
                let acc = (p.velocities[j] - prev.velocities[j]).abs() / dt;
                assert!(acc <= amax * (1.0 + 1e-6), "joint {j}: {acc} rad/s^2 at point {k}");
                // joint motion between points stays below the continuity threshold
                assert!((p.positions[j] - prev.positions[j]).abs() <= 0.1);
            }
        }
    }
    // The move to pre-insert uses the speed limit of its leading joint, not a crawl.
    assert!(peak_v > 0.3, "peak velocity fraction {peak_v}");
    // The whole plan starts and ends at rest.
    assert!(pts[0].velocities.iter().chain(&pts[pts.len() - 1].velocities).all(|v| *v == 0.0));
    // And check_plan agrees, against the true ladder including the target rung.
    let report = check_plan(&plan, &known_request().obstacles, &model).unwrap();
    assert_eq!(report.target_obstacles, 1);
    assert!(report.max_velocity_fraction <= 1.0 && report.max_acceleration_fraction <= 1.0 + 1e-6);
    assert!(report.configurations_checked > 100 && report.base_poses_checked > 5);
}

#[test]
fn a_60_mm_rung_is_refused_as_too_wide() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    request.estimate.diameter_m = 0.060;
    let err = planner.plan(&request).unwrap_err();
    assert!(matches!(err, PlanError::RungTooWide { diameter_mm, .. } if (diameter_mm - 60.0).abs() < 1e-9));
    assert_eq!(
        err.to_string(),
        "rung too wide: 60.0 mm exceeds the throat opening 57.0 mm minus the margin 4.0 mm; the claw cannot hook it"
    );
}

#[test]
fn a_rung_2_m_high_is_refused_as_unreachable_naming_the_pose() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    request.estimate.centre.z = 2.0;
    request.obstacles.clear();
    let err = planner.plan(&request).unwrap_err();
    match &err {
        PlanError::Unreachable { pose, z, .. } => {
            assert_eq!(pose, "pre-insert");
            // The TCP level with the rung's axis (the rung centred between the tines).
            assert!((z - 2.0).abs() < 1e-12, "{z}");
        }
        other => panic!("expected unreachable, got {other}"),
    }
    assert!(err.to_string().starts_with("unreachable: the pre-insert TCP pose at"), "{err}");
}

#[test]
fn an_obstacle_behind_the_rung_blocks_the_insertion() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    // A wall 40 mm behind the rung's axis: the tine tips end 79 mm past it.
    request.obstacles = ladder(0.55, &[0.3, 0.6, 0.9], 0.032, 0.04);
    let err = planner.plan(&request).unwrap_err();
    match &err {
        PlanError::Collision { segment, other, link, percent } => {
            assert_eq!(*segment, Phase::Insertion);
            assert_eq!(other, "wall");
            assert!(link.starts_with("claw_link"), "{link}");
            assert!(*percent > 50.0 && *percent < 100.0, "{percent}");
        }
        other => panic!("expected a collision, got {other}"),
    }
}

#[test]
fn uncertain_estimates_are_refused_naming_the_rule() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    // 48 mm: 4.5 mm clearance; 2 x (2 + 0.25) mm = 4.5 mm passes, 2 x (2.5 + 0.25) = 5.5 does not.
    request.estimate.diameter_m = 0.048;
    request.estimate.centre_std_m = 0.0025;
    let err = planner.plan(&request).unwrap_err();
    match &err {
        PlanError::TooUncertain { rule, needed_mm, available_mm, .. } => {
            assert_eq!(*rule, "lateral");
            assert!((needed_mm - 5.5).abs() < 1e-9 && (available_mm - 4.5).abs() < 1e-9);
        }
        other => panic!("expected too uncertain, got {other}"),
    }
    // An 18 mm rung, centred 19.5 mm from either tine, with a 7 mm centre std passes the lateral
    // rule (14.5 <= 19.5 mm) but not the depth rule: 2 x 7 mm = 14 mm > 10 mm gap + 2 mm allowed
    // interference.
    request.estimate.diameter_m = 0.018;
    request.estimate.centre_std_m = 0.007;
    let err = planner.plan(&request).unwrap_err();
    assert!(matches!(err, PlanError::TooUncertain { rule: "depth", .. }), "{err}");
}

#[test]
fn plans_round_trip_through_json_and_csv() {
    let (planner, _, _) = planner(fixed_goal_config());
    let plan = planner.plan(&known_request()).unwrap();
    let json = plan.to_json().unwrap();
    assert_eq!(HookPlan::from_json(&json).unwrap(), plan);
    let mut csv = Vec::new();
    plan.arm.write_csv(&mut csv).unwrap();
    let back = JointTrajectory::read_csv(&csv[..]).unwrap();
    assert_eq!(back, plan.arm);
    assert_eq!(String::from_utf8(csv).unwrap().lines().count(), plan.arm.points.len() + 1);
}

#[test]
fn check_plan_finds_a_tampered_plan_and_a_rung_off_its_estimate() {
    let (planner, model, _) = planner(fixed_goal_config());
    let plan = planner.plan(&known_request()).unwrap();
    let mut fast = plan.clone();
    let k = fast.arm.points.len() / 2;
    fast.arm.points[k].velocities[1] = 10.0;
    assert!(matches!(check_plan(&fast, &[], &model), Err(PlanError::LimitViolation { .. })));
    // The true rung 13 mm lower than estimated: beyond the 12.5 mm gap, the lower tine hits it.
    let mut scene = known_request().obstacles;
    scene[1].pose.translation.vector.z -= 0.013;
    match check_plan(&plan, &scene, &model).unwrap_err() {
        PlanError::Collision { link, other, segment, .. } => {
            assert_eq!((link.as_str(), other.as_str(), segment), ("claw_link/lower_tine", "rung 1", Phase::Insertion));
        }
        other => panic!("expected a collision, got {other}"),
    }
}

#[test]
fn fusion_weights_the_less_uncertain_estimate_more() {
    let a = RungEstimate::horizontal_across([1.0, 0.0, 0.60], 0.030, 0.001, 0.002);
    let b = RungEstimate::horizontal_across([1.0, 0.0, 0.61], 0.036, 0.002, 0.004);
    let f = RungEstimate::fuse(&[a, b]).unwrap();
    // eq. 3: s_b^2/(s_a^2+s_b^2) m_a + s_a^2/(s_a^2+s_b^2) m_b
    assert!((f.diameter_m - (0.8 * 0.030 + 0.2 * 0.036)).abs() < 1e-12);
    assert!((f.centre.z - (0.8 * 0.60 + 0.2 * 0.61)).abs() < 1e-12);
    assert!((f.centre_std_m - (1.0_f64 / (1.0 / 4e-6 + 1.0 / 16e-6)).sqrt()).abs() < 1e-12);
}

#[test]
fn the_default_config_is_the_repository_file() {
    let file = PlannerConfig::from_file(format!("{ROOT}/config/planner.toml")).unwrap();
    assert_eq!(file, PlannerConfig::default());
    let bad = std::fs::read_to_string(format!("{ROOT}/config/planner.toml"))
        .unwrap()
        .replace("lift_m = 0.010", "lift_m = -1.0");
    assert!(PlannerConfig::from_toml(&bad).unwrap_err().to_string().contains("hook.lift_m"));
}

#[test]
fn a_steep_rung_is_refused_as_tilted() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    // 30 deg from horizontal, more than hook.max_rung_tilt_rad (0.35 rad, 20.1 deg).
    let t = 30f64.to_radians();
    request.estimate.axis = nalgebra::Unit::new_normalize(Vector3::new(0.0, t.cos(), t.sin()));
    let err = planner.plan(&request).unwrap_err();
    assert!(matches!(err, PlanError::TiltedRung { tilt_deg, .. } if (tilt_deg - 30.0).abs() < 1e-9), "{err}");
}

#[test]
fn a_rung_at_an_angle_is_approached_along_its_normal() {
    let (planner, _, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    request.obstacles.clear();
    // A level rung whose axis is turned 20 deg about z: the base faces along its normal.
    let yaw = 20f64.to_radians();
    request.estimate.axis = nalgebra::Unit::new_normalize(Vector3::new(-yaw.sin(), yaw.cos(), 0.0));
    request.estimate.centre = nalgebra::Point3::new(1.0, 0.0, 0.6);
    request.base = Pose2::new(0.0, 0.0, 0.0);
    let plan = planner.plan(&request).unwrap();
    assert!((plan.base_goal.theta_rad - yaw).abs() < 1e-12);
    // In the goal's frame the pre-insert orientation is again the identity, the rung straight ahead.
    assert!(plan.pre_insert_tcp.isometry().rotation.angle_to(&UnitQuaternion::identity()) < 1e-12);
    assert!(plan.pre_insert_tcp.position_m[1].abs() <= 0.04 + 1e-12);
}

#[test]
fn a_high_rung_is_hooked_with_the_claw_pitched_up() {
    let (planner, model, _) = planner(PlannerConfig::default());
    let mut request = known_request();
    // 0.9 m: beyond the level approach's band (about 0.45 to 0.75 m).
    request.estimate.centre = nalgebra::Point3::new(1.0, 0.0, 0.9);
    request.base = Pose2::new(0.0, 0.0, 0.0);
    request.obstacles = ladder(1.0, &[0.3, 0.6, 0.9, 1.2], 0.032, 0.15);
    let plan = planner.plan(&request).unwrap();
    let rot = plan.pre_insert_tcp.isometry().rotation;
    let x = rot * Vector3::x();
    let pitch = x.z.atan2(x.x);
    assert!(
        planner.config().hook.approach_pitch_candidates_rad.iter().any(|&p| p > 0.0 && (p - pitch).abs() < 1e-9),
        "pitch {pitch}"
    );
    // Still across the rung, and the lift goes along the claw's opening axis: the 12.5 mm the
    // 32 mm rung leaves to the lower tine, then the configured 10 mm carrying it.
    assert!((rot * Vector3::y()).y > 1.0 - 1e-12);
    let lift = Vector3::from(plan.lift_tcp.position_m) - Vector3::from(plan.insert_tcp.position_m);
    assert!((lift - rot * Vector3::z() * (0.0125 + planner.config().hook.lift_m)).norm() < 1e-12);
    check_plan(&plan, &request.obstacles, &model).unwrap();
}

#[test]
fn a_low_rung_is_hooked_from_a_goal_whose_camera_sees_it() {
    // The last look at the claw beside the rung is taken from the goal: a 0.52 m rung must be
    // inside the mast camera's image there, which takes a standoff of about 0.65 m.
    let rung = nalgebra::Point3::new(1.2, 0.0, 0.52);
    let mut request = known_request();
    request.base = Pose2::new(0.0, 0.0, 0.0);
    request.estimate.centre = rung;
    request.obstacles = ladder(rung.x, &[0.22, 0.52, 0.82, 1.12], 0.032, 0.25);
    let (planner, model, robot) = planner(PlannerConfig::default());
    let plan = planner.plan(&request).unwrap();
    let links = model.link_poses(&vec![0.0; model.dof()]).unwrap();
    let camera_in_base = links[model.link_index(&robot.frames.camera_link).unwrap()];
    let goal = Pose2::new(plan.base_goal.x_m, plan.base_goal.y_m, plan.base_goal.theta_rad);
    let seen = (goal.isometry() * camera_in_base).inverse_transform_point(&rung);
    // The optical frame: z forward, y down; the Xtion's 45 deg vertical field of view.
    let below_axis = seen.y.atan2(seen.z);
    let half_fov = 0.5 * planner.config().approach.camera_vertical_fov_rad;
    // Inside by 0.03 rad: the rung's section at 0.8 m and one of the detector's 32 grid rows.
    assert!(below_axis > 0.0 && below_axis < half_fov - 0.03, "{below_axis} rad below the axis, half fov {half_fov}");
    assert!(1.2 - plan.base_goal.x_m > 0.63, "standoff {:.3} m", 1.2 - plan.base_goal.x_m);
}

/// The claw held over the rung for the last look, and the request to plan the hook from there.
fn held_over_the_rung() -> (HookPlanner, RobotModel, PlanRequest, Vec<f64>) {
    let (planner, model, _) = planner(PlannerConfig::default());
    let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002);
    let arm = vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0];
    let mut request = PlanRequest { estimate, base: Pose2::new(0.45, 0.0, 0.0), arm, obstacles: vec![] };
    let view = planner.plan_view_in_place(&request, 0.08, 0.05).unwrap();
    let held = view.arm.points.last().unwrap().positions.clone();
    request.arm = held.clone();
    (planner, model, request, held)
}

/// A 2 cm cube at `tcp_offset` (TCP frame) from the TCP of the arm at `q`, the base at 0.45 m.
fn cube_at_claw(planner: &HookPlanner, q: &[f64], tcp_offset: Vector3<f64>) -> Obstacle {
    let tcp = planner.chain().fk(q).unwrap();
    let at = tcp * nalgebra::Point3::from(tcp_offset) + Vector3::new(0.45, 0.0, 0.0);
    Obstacle {
        name: "seen cube".into(),
        shape: Shape::Box { half_extents: Vector3::repeat(0.01) },
        pose: pose_from_xyz_rpy(at.x, at.y, at.z, 0.0, 0.0, 0.0),
    }
}

#[test]
fn a_hook_may_start_in_contact_with_what_it_leaves_but_not_run_into_it() {
    let (planner, model, mut request, held) = held_over_the_rung();
    // The upper tine (33.5 mm above the TCP) inside a seen cube where the arm stands: the model's
    // errors, since the arm got there. Backing out leaves it: the plan is made.
    let upper_tine = Vector3::new(0.0, 0.0, 0.0335);
    request.obstacles = vec![cube_at_claw(&planner, &held, upper_tine)];
    let plan = planner.plan_from_view(&request).unwrap();
    // A check against the world as it is excuses nothing: the plan starts in that cube.
    match check_plan(&plan, &request.obstacles, &model) {
        Err(PlanError::Collision { other, percent, .. }) => assert_eq!((other.as_str(), percent), ("seen cube", 0.0)),
        other => panic!("expected the start in collision, got {other:?}"),
    }
    // The same cube where the upper tine will be at pre-insert, not where it is: refused.
    let q_pre = points_in(&plan, Phase::Insertion)[0].positions.clone();
    request.obstacles = vec![cube_at_claw(&planner, &q_pre, upper_tine)];
    match planner.plan_from_view(&request) {
        Err(PlanError::Collision { link, other, .. }) => assert_eq!(other, "seen cube", "{link}"),
        other => panic!("expected a collision with the cube on the way down, got {other:?}"),
    }
}

/// The claw held over a rung the look then found 20 mm nearer and 10 mm lower comes down
/// straight over the new pre-insert, not on a slant across the rung.
#[test]
fn from_the_view_the_claw_comes_down_over_the_rung_where_the_look_put_it() {
    let (planner, _, mut request, held) = held_over_the_rung();
    let held_z = planner.chain().fk(&held).unwrap().translation.vector.z;
    request.estimate.centre -= Vector3::new(0.02, 0.0, 0.01);
    let plan = planner.plan_from_view(&request).unwrap();
    let pre = plan.pre_insert_tcp.position_m;
    let mut came_down = false;
    for p in points_in(&plan, Phase::ToPreInsert) {
        let tcp = planner.chain().fk(&p.positions).unwrap().translation.vector;
        let over_pre = (tcp.x - pre[0]).abs() < 1e-3 && (tcp.y - pre[1]).abs() < 1e-3;
        assert!((tcp.z - held_z).abs() < 1e-3 || over_pre, "the TCP at {tcp:?}, pre-insert at {pre:?}");
        came_down |= over_pre && tcp.z < held_z - 0.05;
    }
    assert!(came_down);
}

#[test]
fn check_plan_reports_where_the_arm_comes_nearest_an_obstacle() {
    let (planner, model, _) = planner(fixed_goal_config());
    let plan = planner.plan(&known_request()).unwrap();
    // The other rungs and the rails: the arm passes them, nearer than a metre, never touching.
    let near = check_plan(&plan, &known_request().obstacles, &model).unwrap().arm_clearance.unwrap();
    assert!(near.distance_m > 0.0 && near.distance_m < 1.0, "{near:?}");
    // The target alone is no obstacle of the arm's.
    let target: Vec<Obstacle> = known_request().obstacles.into_iter().filter(|o| o.name == "rung 1").collect();
    assert_eq!(check_plan(&plan, &target, &model).unwrap().arm_clearance, None);
    // A ball 25 cm above the flange's origin (on link7, inside its collision box) where the
    // lift ends: the arm comes at least that near it, 23 cm to its surface, and never touches.
    let flange = model.chain("base_link", "link7").unwrap();
    let last = plan.arm.points.last().unwrap();
    let goal = Pose2::from(plan.base_goal).isometry();
    let above = goal * (flange.fk(&last.positions).unwrap() * nalgebra::Point3::origin()) + Vector3::z() * 0.25;
    let ball = Obstacle {
        name: "ball".into(),
        shape: Shape::Sphere { radius: 0.02 },
        pose: nalgebra::Isometry3::translation(above.x, above.y, above.z),
    };
    let near = check_plan(&plan, &[ball], &model).unwrap().arm_clearance.unwrap();
    assert_eq!(near.obstacle, "ball");
    assert!(near.distance_m <= 0.25 - 0.02 + 1e-9 && near.distance_m > 0.0, "{near:?}");
    let phase = plan.phase(Phase::ARM.into_iter().find(|p| p.name() == near.phase).unwrap()).unwrap();
    assert!((phase.start_s - 1e-9..=phase.end_s + 1e-9).contains(&near.time_s), "{near:?}");
}
