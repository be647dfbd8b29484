//! The simulated robot executing plans (exactly, and with slipping wheels, joint offsets and
//! servo lag), and the judge on hand-made hooks: a plan for an estimate executed exactly, judged
//! against true rungs placed where the estimate is, or off it.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rung_plan::{HookPlanner, Phase, PlanRequest, PlannerConfig, RungEstimate};
use rung_robot::{DiffDriveGeometry, Obstacle, Pose2, RobotConfig, RobotModel, Shape};
use rung_sim::{
    FailureReason, Judge, JudgeCriteria, LadderProtocol, LadderScene, MotionConfig, MotionSample, RungGeometry,
    SimRobot, TrialWorld,
};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
/// The travel pose of config/trials.toml.
const STOWED: [f64; 6] = [0.0, -1.05, 1.05, 0.0, -1.5, 0.0];

struct Setup {
    planner: HookPlanner,
    judge: Judge,
    wheels: DiffDriveGeometry,
}

fn setup() -> Setup {
    let model = RobotModel::from_urdf_file(format!("{ROOT}/urdf/rung_robot.urdf")).unwrap();
    let robot = RobotConfig::from_file(format!("{ROOT}/config/robot.toml")).unwrap();
    let config = PlannerConfig::default();
    Setup {
        planner: HookPlanner::new(&model, &robot, config.clone()).unwrap(),
        judge: Judge::new(&model, &robot, &config.claw, JudgeCriteria::FACTS).unwrap(),
        wheels: DiffDriveGeometry::from_model(&model).unwrap(),
    }
}

/// A perfect robot: no slip, no joint offsets, servos that follow at once.
fn exact() -> MotionConfig {
    MotionConfig {
        wheel_slip_std_fraction: 0.0,
        wheel_slip_noise_std_per_sqrt_m: 0.0,
        joint_offset_std_rad: 0.0,
        servo_time_constant_s: 0.0,
        control_period_s: 0.01,
        settle_tolerance_rad: 1e-6,
    }
}

/// A world of one rung across y at `centre` of `diameter`, and optionally a wall `wall_behind_m`
/// behind its axis.
fn world(centre: Point3<f64>, diameter: f64, wall_behind_m: Option<f64>) -> TrialWorld {
    let ladder = LadderScene::generate(&LadderProtocol::default(), 1, 0).unwrap();
    let rung = RungGeometry {
        index: 0,
        centre,
        axis: Vector3::y_axis(),
        diameter_m: diameter,
        half_length_m: 0.2,
        free_half_length_m: 0.18,
    };
    let mut obstacles = vec![Obstacle {
        name: "rung 0".into(),
        shape: Shape::Cylinder { radius: 0.5 * diameter, half_length: 0.2 },
        pose: nalgebra::Isometry3::from_parts(
            centre.coords.into(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        ),
    }];
    if let Some(d) = wall_behind_m {
        obstacles.push(Obstacle {
            name: "wall".into(),
            shape: Shape::Box { half_extents: Vector3::new(0.05, 2.0, 2.0) },
            pose: nalgebra::Isometry3::translation(centre.x + d + 0.05, 0.0, 1.0),
        });
    }
    TrialWorld { ladder, rungs: vec![rung], obstacles, start: Pose2::new(0.0, 0.0, 0.0) }
}

fn plan(s: &Setup, estimate: RungEstimate) -> rung_plan::HookPlan {
    s.planner
        .plan(&PlanRequest { estimate, base: Pose2::new(0.0, 0.0, 0.0), arm: STOWED.to_vec(), obstacles: vec![] })
        .unwrap()
}

/// The robot at the origin, arm stowed, moving as `motion` says.
fn robot(s: &Setup, motion: &MotionConfig, seed: u64) -> SimRobot {
    SimRobot::new(Pose2::new(0.0, 0.0, 0.0), STOWED.to_vec(), *motion, s.wheels.clone(), seed)
}

/// Every phase of `plan` executed by `robot`, in the plan's order.
fn execute(robot: &mut SimRobot, plan: &rung_plan::HookPlan) {
    robot.drive(&plan.base_path, &[], |_| {});
    for phase in Phase::ARM {
        let t = plan.phase(phase).unwrap();
        robot.run_arm(&plan.arm, phase, t.start_s, t.end_s);
    }
}

/// `plan` executed from the origin with `motion`; the log and the final robot.
fn run(s: &Setup, plan: &rung_plan::HookPlan, motion: &MotionConfig, seed: u64) -> (Vec<MotionSample>, SimRobot) {
    let mut state = robot(s, motion, seed);
    execute(&mut state, plan);
    (state.log.clone(), state)
}

/// The plan for `estimate` from the origin, executed exactly.
fn executed(s: &Setup, estimate: RungEstimate) -> Vec<MotionSample> {
    run(s, &plan(s, estimate), &exact(), 1).0
}

#[test]
fn an_exact_robot_ends_where_it_was_planned_to() {
    let s = setup();
    let p = plan(&s, RungEstimate::horizontal_across([1.0, 0.2, 0.6], 0.032, 0.0005, 0.001));
    let (log, state) = run(&s, &p, &exact(), 1);
    // The wheels roll each planned step as an arc: the goal within a fraction of a millimetre,
    // and without slip odometry is the truth.
    let g = p.base_goal;
    assert!((state.base_true.x - g.x_m).hypot(state.base_true.y - g.y_m) < 2e-4, "{:?} vs {g:?}", state.base_true);
    assert_eq!(state.base_true, state.base_odom);
    let last = p.arm.points.last().unwrap();
    for (q, planned) in state.arm_true().iter().zip(&last.positions) {
        assert!((q - planned).abs() < 1e-6, "{q} vs {planned}");
    }
    // The phases come in the plan's order, on a rising clock.
    let phases: Vec<Phase> = log.iter().map(|m| m.phase).fold(Vec::new(), |mut v, p| {
        if v.last() != Some(&p) {
            v.push(p);
        }
        v
    });
    assert_eq!(phases, Phase::ALL);
    assert!(log.windows(2).all(|w| w[1].t_s > w[0].t_s));
}

#[test]
fn slipping_wheels_drift_the_true_pose_from_odometry() {
    let s = setup();
    let p = plan(&s, RungEstimate::horizontal_across([1.2, 0.0, 0.6], 0.032, 0.0005, 0.001));
    // Both wheels 2 % long, no noise: the base goes 2 % farther than odometry says, straight.
    let mut motion = exact();
    motion.wheel_slip_std_fraction = 1e-12;
    let mut state = robot(&s, &motion, 3);
    state.slip = (0.02, 0.02);
    state.drive(&p.base_path, &[], |_| {});
    let travelled = p.base_goal.x_m;
    assert!(travelled > 0.5, "{travelled}");
    assert!((state.base_true.x - 1.02 * travelled).abs() < 1e-6, "{:?}", state.base_true);
    assert!(state.base_true.y.abs() < 1e-9 && state.base_true.theta.abs() < 1e-9);
    assert!((state.base_odom.x - travelled).abs() < 1e-9);
    // The default noise: a few millimetres over half a metre, different per seed.
    let noisy = rung_sim::TrialConfig::default().motion;
    let ends: Vec<Pose2> = (0..20).map(|seed| run(&s, &p, &noisy, seed).1.base_true).collect();
    let errors: Vec<f64> = ends.iter().map(|e| (e.x - p.base_goal.x_m).hypot(e.y - p.base_goal.y_m)).collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean > 5e-4 && mean < 0.01, "mean drift {mean} m");
}

#[test]
fn servos_lag_their_command_and_joint_offsets_shift_the_true_arm() {
    let s = setup();
    let p = plan(&s, RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.001));
    let mut motion = exact();
    motion.servo_time_constant_s = 0.05;
    motion.joint_offset_std_rad = 0.001;
    let (log, state) = run(&s, &p, &motion, 5);
    // At rest after each phase (settled), the true arm is the command plus the drawn offsets.
    let last = p.arm.points.last().unwrap();
    for ((q, planned), offset) in state.arm_true().iter().zip(&last.positions).zip(&state.joint_offsets) {
        assert!((q - planned - offset).abs() < 1e-5);
    }
    assert!(state.joint_offsets.iter().any(|o| o.abs() > 1e-5));
    // Mid-insertion the servos trail the command.
    let insertion = p.phase(Phase::Insertion).unwrap();
    let base_end = p.phase(Phase::BasePath).unwrap().end_s;
    let mid = log
        .iter()
        .find(|m| m.phase == Phase::Insertion && m.t_s > base_end + 0.5 * (insertion.end_s - base_end))
        .unwrap();
    let commanded = p.arm.positions_at(mid.t_s);
    let lag: f64 = mid
        .arm_true
        .iter()
        .zip(&commanded)
        .zip(&state.joint_offsets)
        .map(|((a, c), o)| (a - o - c).abs())
        .fold(0.0, f64::max);
    assert!(lag > 1e-5, "{lag}");
}

#[test]
fn an_exact_hook_succeeds_with_the_planned_seat() {
    let s = setup();
    let centre = Point3::new(1.0, 0.05, 0.6);
    let log = executed(&s, RungEstimate::horizontal_across(centre.into(), 0.032, 0.0005, 0.001));
    let verdict = s.judge.judge(&log, &world(centre, 0.032, Some(0.2)));
    assert!(verdict.failure.is_none(), "{:?}", verdict.failure);
    let f = verdict.figures.unwrap();
    // Planned: centred, (57 - 32) / 2 = 12.5 mm from either tine, the throat bottom 10 mm from
    // the surface (interference -10 mm), the axis 0.05 - (-0.05 + 0.016 + 0.010) = 74 mm behind
    // the tips.
    assert!((f.lower_gap_m - 0.0125).abs() < 1e-4, "{f:?}");
    assert!((f.upper_gap_m - 0.0125).abs() < 1e-4, "{f:?}");
    assert!((f.bottom_interference_m + 0.010).abs() < 1e-4, "{f:?}");
    assert!((f.axis_past_tips_m - 0.074).abs() < 1e-4, "{f:?}");
}

#[test]
fn a_claw_6_mm_off_centre_on_a_48_mm_rung_fails() {
    let s = setup();
    let truth = Point3::new(1.0, 0.0, 0.6);
    // 4.5 mm either side in the throat: 6 mm off puts a tine into the rung.
    for dz in [0.006, -0.006] {
        let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6 + dz], 0.048, 0.0003, 0.0005);
        let verdict = s.judge.judge(&executed(&s, estimate), &world(truth, 0.048, None));
        let failure = verdict.failure.expect("6 mm off must fail");
        assert_eq!(failure.reason, FailureReason::TineContact, "{}", failure.detail);
        assert!(failure.detail.contains("insertion"), "{}", failure.detail);
    }
    // 3 mm off passes.
    let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.603], 0.048, 0.0003, 0.0005);
    assert!(s.judge.judge(&executed(&s, estimate), &world(truth, 0.048, None)).failure.is_none());
}

#[test]
fn a_rung_out_of_the_lift_s_reach_is_not_held() {
    let s = setup();
    // An 18 mm rung 11 mm higher than estimated: 19.5 + 11 = 30.5 mm above the lower tine,
    // beyond the 19.5 + 10 mm lift.
    let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.018, 0.0003, 0.0005);
    let verdict = s.judge.judge(&executed(&s, estimate), &world(Point3::new(1.0, 0.0, 0.611), 0.018, None));
    let failure = verdict.failure.unwrap();
    assert_eq!(failure.reason, FailureReason::NotHeld, "{}", failure.detail);
    assert!((verdict.figures.unwrap().lower_gap_m - 0.0305).abs() < 1e-4);
}

#[test]
fn a_rung_nearer_than_estimated_meets_the_throat_bottom() {
    let s = setup();
    // 13 mm nearer: the bottom presses 3 mm into it (2 mm allowed).
    let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0003, 0.0005);
    let verdict = s.judge.judge(&executed(&s, estimate), &world(Point3::new(0.987, 0.0, 0.6), 0.032, None));
    let failure = verdict.failure.unwrap();
    assert_eq!(failure.reason, FailureReason::BottomInterference, "{}", failure.detail);
}

#[test]
fn a_wall_close_behind_the_rung_is_a_collision() {
    let s = setup();
    let centre = Point3::new(1.0, 0.0, 0.6);
    let estimate = RungEstimate::horizontal_across(centre.into(), 0.032, 0.0003, 0.0005);
    // The tine tips end 74 mm past the axis: a wall 50 mm behind it is hit.
    let verdict = s.judge.judge(&executed(&s, estimate), &world(centre, 0.032, Some(0.05)));
    let failure = verdict.failure.unwrap();
    assert_eq!(failure.reason, FailureReason::Collision, "{}", failure.detail);
    assert!(failure.detail.contains("wall") && failure.detail.contains("insertion"), "{}", failure.detail);
}

#[test]
fn no_insertion_is_not_a_hook() {
    let s = setup();
    let verdict = s.judge.judge(&[], &world(Point3::new(1.0, 0.0, 0.6), 0.032, None));
    assert_eq!(verdict.failure.unwrap().reason, FailureReason::NotDeep);
}

#[test]
fn the_travel_pose_stays_clear_of_the_robot_under_joint_errors() {
    let model = RobotModel::from_urdf_file(format!("{ROOT}/urdf/rung_robot.urdf")).unwrap();
    let chain = model.chain("base_link", "claw_tcp").unwrap();
    let collisions = rung_robot::CollisionModel::new(&model);
    let stowed = rung_sim::TrialConfig::default().start.arm_rad;
    assert_eq!(stowed, STOWED);
    let free = |q6: &[f64]| {
        let mut q = vec![0.0; model.dof()];
        for ((&j, v), joint) in chain.model_joints().iter().zip(q6).zip(chain.joints()) {
            q[model.slot_of(j).unwrap()] = v.clamp(joint.limits.lower, joint.limits.upper);
        }
        !collisions.in_self_collision(&model.link_poses(&q).unwrap()).unwrap()
    };
    assert!(free(&stowed));
    // 0.08 rad on any joint (160 times the joint offsets' std; a joint at its limit stops there)
    // still touches nothing.
    for j in 0..6 {
        for d in [-0.08, 0.08] {
            let mut q = stowed.clone();
            q[j] += d;
            assert!(free(&q), "joint {} {d:+} rad", j + 1);
        }
    }
}

#[test]
fn a_claw_that_hooks_outside_the_rails_fails() {
    let s = setup();
    // The rung's free length between the rails' inner faces is +-180 mm; the fork is 40 mm wide.
    let truth = Point3::new(1.0, 0.0, 0.6);
    let at = |y: f64| {
        let estimate = RungEstimate::horizontal_across([1.0, y, 0.6], 0.032, 0.0003, 0.0005);
        s.judge.judge(&executed(&s, estimate), &world(truth, 0.032, None))
    };
    let inside = at(0.15);
    assert!(inside.failure.is_none(), "{:?}", inside.failure);
    assert!((inside.figures.unwrap().along_rung_m - 0.15).abs() < 1e-3);
    let outside = at(0.17).failure.expect("the fork reaches past the rail");
    assert_eq!(outside.reason, FailureReason::OutsideRails, "{}", outside.detail);
    assert!(outside.detail.contains("170 mm"), "{}", outside.detail);
}

#[test]
fn the_lift_carries_the_rung_on_the_lower_tine() {
    let s = setup();
    let centre = Point3::new(1.0, 0.0, 0.6);
    let verdict = s.judge.judge(
        &executed(&s, RungEstimate::horizontal_across(centre.into(), 0.032, 0.0005, 0.001)),
        &world(centre, 0.032, None),
    );
    assert!(verdict.failure.is_none(), "{:?}", verdict.failure);
    let f = verdict.figures.unwrap();
    // Centred, 12.5 mm above the lower tine; lifted 12.5 + 10 mm: the tine raised the rung by
    // the configured 10 mm.
    assert!((f.lower_gap_m - 0.0125).abs() < 2e-4 && (f.upper_gap_m - 0.0125).abs() < 2e-4, "{f:?}");
    assert!((f.lift_m - 0.0225).abs() < 2e-4, "{f:?}");
    assert!((f.rung_raised_m - 0.010).abs() < 2e-4, "{f:?}");
}

#[test]
fn a_rung_that_slips_off_during_the_lift_is_not_held() {
    let s = setup();
    let centre = Point3::new(1.0, 0.0, 0.6);
    let mut log = executed(&s, RungEstimate::horizontal_across(centre.into(), 0.032, 0.0005, 0.001));
    // The base rolls back 100 mm while the claw lifts: the rung, which the ladder keeps where it
    // is but for rising, leaves the lower tine past its tips (its axis sat 79 mm inside).
    let lift: Vec<usize> = (0..log.len()).filter(|&i| log[i].phase == Phase::Lift).collect();
    for (k, &i) in lift.iter().enumerate() {
        log[i].base_true.x -= 0.1 * (k + 1) as f64 / lift.len() as f64;
    }
    let failure = s.judge.judge(&log, &world(centre, 0.032, None)).failure.expect("the rung slipped off");
    assert_eq!(failure.reason, FailureReason::NotHeld, "{}", failure.detail);
    assert!(failure.detail.contains("slipped off the lower tine"), "{}", failure.detail);
}

#[test]
fn a_claw_that_touches_the_floor_fails() {
    let s = setup();
    let centre = Point3::new(1.0, 0.0, 0.6);
    let mut log = executed(&s, RungEstimate::horizontal_across(centre.into(), 0.032, 0.0005, 0.001));
    // The arm reaching down in front of the base: the lowest of shoulder, elbow and wrist
    // pitched either way to near their limits.
    let model = RobotModel::from_urdf_file(format!("{ROOT}/urdf/rung_robot.urdf")).unwrap();
    let tcp_link = model.link_index("claw_tcp").unwrap();
    let mut sample = log[0].clone();
    sample.phase = Phase::ToPreInsert;
    let mut lowest = (f64::INFINITY, vec![]);
    for q2 in [-1.5, 0.0, 1.5] {
        for q3 in [-1.5, 0.0, 1.5] {
            for q5 in [-1.5, 0.0, 1.5] {
                sample.arm_true = vec![0.0, q2, q3, 0.0, q5, 0.0];
                let z = s.judge.link_poses(&sample)[tcp_link].translation.vector.z;
                if z < lowest.0 {
                    lowest = (z, sample.arm_true.clone());
                }
            }
        }
    }
    sample.arm_true = lowest.1;
    assert!(lowest.0 < -0.02, "the pose reaches below the floor: {}", lowest.0);
    log.insert(1, sample);
    let failure = s.judge.judge(&log, &world(centre, 0.032, None)).failure.expect("the arm hit the floor");
    assert_eq!(failure.reason, FailureReason::Collision, "{}", failure.detail);
    assert!(failure.detail.contains("touched the floor"), "{}", failure.detail);
}

#[test]
fn the_judge_holds_the_facts_not_the_planner() {
    // A planner loosened to no carry at all plans a hook the judge still measures against the
    // criterion's 10 mm: a 50 mm rung centred 3.5 mm above the lower tine, and a lift of those
    // 3.5 mm.
    let model = RobotModel::from_urdf_file(format!("{ROOT}/urdf/rung_robot.urdf")).unwrap();
    let robot = RobotConfig::from_file(format!("{ROOT}/config/robot.toml")).unwrap();
    let mut loose = PlannerConfig::default();
    loose.hook.lift_m = 0.0;
    let planner = HookPlanner::new(&model, &robot, loose.clone()).unwrap();
    let judge = Judge::new(&model, &robot, &loose.claw, JudgeCriteria::FACTS).unwrap();
    let centre = Point3::new(1.0, 0.0, 0.6);
    let plan = planner
        .plan(&PlanRequest {
            estimate: RungEstimate::horizontal_across(centre.into(), 0.050, 0.0003, 0.0005),
            base: Pose2::new(0.0, 0.0, 0.0),
            arm: STOWED.to_vec(),
            obstacles: vec![],
        })
        .unwrap();
    let mut state = SimRobot::new(
        Pose2::new(0.0, 0.0, 0.0),
        STOWED.to_vec(),
        exact(),
        DiffDriveGeometry::from_model(&model).unwrap(),
        1,
    );
    execute(&mut state, &plan);
    let failure = judge.judge(&state.log, &world(centre, 0.050, None)).failure.expect("a 3.5 mm lift is too little");
    assert_eq!(failure.reason, FailureReason::NotHeld, "{}", failure.detail);
    assert!(failure.detail.contains("less than 10 mm"), "{}", failure.detail);
}

#[test]
fn a_plan_stepped_a_control_period_at_a_time_ends_where_it_was_planned_to_and_stops_at_once() {
    use rung_sim::{MotionStepper, StepOutcome};
    use std::sync::Arc;
    let s = setup();
    let p = Arc::new(plan(&s, RungEstimate::horizontal_across([1.0, 0.2, 0.6], 0.032, 0.0005, 0.001)));
    let mut state = robot(&s, &exact(), 1);
    let mut stepper = MotionStepper::new();
    // Idle: only the clock runs.
    assert_eq!(stepper.step(&mut state), StepOutcome::Idle);
    assert!((state.clock_s - 0.01).abs() < 1e-12 && state.log.is_empty());
    stepper.drive(p.clone());
    let mut periods = 0;
    while stepper.step(&mut state) == StepOutcome::Running {
        periods += 1;
        let (phase, done) = stepper.progress().unwrap();
        assert!(phase == Phase::BasePath && (0.0..=1.0).contains(&done));
    }
    // As many periods as the path's duration takes, and odometry at its end.
    let duration = p.base_path.last().unwrap().time_from_start_s - p.base_path[0].time_from_start_s;
    let n = (periods + 1) as f64;
    assert!(n >= duration / 0.01 - 1e-6 && n < duration / 0.01 + 1.0 + 1e-6, "{n} periods for {duration} s");
    let g = p.base_goal;
    assert!((state.base_odom.x - g.x_m).hypot(state.base_odom.y - g.y_m) < 2e-4, "{:?} vs {g:?}", state.base_odom);
    assert!(!stepper.is_moving() && stepper.twist() == (0.0, 0.0));
    for phase in Phase::ARM {
        stepper.arm(p.clone(), phase).unwrap();
        while stepper.step(&mut state) == StepOutcome::Running {}
    }
    let last = p.arm.points.last().unwrap();
    assert!(state.arm_encoders.iter().zip(&last.positions).all(|(q, r)| (q - r).abs() < 1e-6));
    // Stopped mid-drive: the twist is zero and the base stays where it was.
    let mut state = robot(&s, &exact(), 1);
    stepper.drive(p.clone());
    for _ in 0..100 {
        stepper.step(&mut state);
    }
    let (v, omega) = stepper.twist();
    assert!(v.abs() + omega.abs() > 0.01, "moving at {v} m/s, {omega} rad/s");
    stepper.stop();
    let at = state.base_true;
    for _ in 0..10 {
        assert_eq!(stepper.step(&mut state), StepOutcome::Idle);
    }
    assert_eq!((state.base_true, stepper.twist()), (at, (0.0, 0.0)));
}
