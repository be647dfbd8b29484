//! Each fault injected alone at a known size changes what it must, and the robot's answer
//! takes back what it can: a 1 deg pitch of the camera on its mount moves the rung the robot
//! perceives by the range times tan(1 deg) before the mounting estimate and by a fraction of
//! that after; a depth scale error moves it along the view by the scale times the range; a
//! stamp delay moves the camera pose looked up for a moving base; a failed depth frame has
//! no readings; lens distortion moves an image corner and leaves the centre; a link 1 mm
//! longer moves the true claw by 1 mm along it, and not the claw the robot believes.

use std::sync::Arc;

use nalgebra::Point3;
use rung_hook::{estimate_mounting, RgbdFrame, RobotStack, StackConfig, StackPaths};
use rung_sim::{FaultGroup, FaultSizes, SimRobot, Simulator, TrialConfig, TrialFaults, TrialWorld, TrueCamera};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
const SEED: u64 = 9_810_001;

struct Setup {
    sim: Simulator,
    stack: RobotStack,
    config: StackConfig,
    world: TrialWorld,
}

fn setup() -> Setup {
    let root = std::path::Path::new(ROOT);
    let paths =
        StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    let config = StackConfig::load(&paths).unwrap();
    let sim = Simulator::new(
        TrialConfig::default(),
        Default::default(),
        &config.robot_model,
        &config.robot,
        &config.planner.claw,
    )
    .unwrap();
    let stack = RobotStack::new(&sim.camera(), &config).unwrap();
    let world = sim.world(SEED).unwrap();
    Setup { sim, stack, config, world }
}

fn faults(s: &Setup, mounting_rad: [f64; 3]) -> TrialFaults {
    TrialFaults { mounting_rad, ..TrialFaults::none(s.sim.joint_names.len()) }
}

/// Five frames at rest from the start, as the robot's driver delivers them (the URDF's pose).
fn frames(s: &Setup, camera: &TrueCamera) -> Vec<Arc<RgbdFrame>> {
    frames_in(s, &s.world, camera)
}

/// Five frames at rest in `world` from its start.
fn frames_in(s: &Setup, world: &TrialWorld, camera: &TrueCamera) -> Vec<Arc<RgbdFrame>> {
    let traced = camera.trace(&world.ladder.scene, &world.start).unwrap();
    (0..5)
        .map(|k| {
            let f = camera.sense(&traced, SEED, k);
            Arc::new(RgbdFrame {
                depth: f.depth,
                color: Some(f.color),
                camera_odom: s.stack.camera_in_odom(&s.world.start),
                stamp_ns: 0,
            })
        })
        .collect()
}

/// The target rung's centre the robot perceives in `frames` (odom).
fn perceived(s: &Setup, frames: &[Arc<RgbdFrame>]) -> Point3<f64> {
    let p = &s.stack.perception;
    let mut known = None;
    let sightings: Vec<_> = frames
        .iter()
        .filter_map(|f| {
            let (_, sighting) = p.sight(f, known.as_ref()).unwrap();
            let sighting = sighting?;
            known.get_or_insert(sighting.centre_odom);
            Some((&**f, sighting))
        })
        .collect();
    let pairs: Vec<_> = sightings.iter().map(|(f, s)| (*f, s)).collect();
    p.estimate(&pairs).unwrap().estimate.centre
}

/// The robot's mounting estimate from `frame` and the rungs detected in it.
fn mounting(s: &Setup, frame: &RgbdFrame) -> rung_hook::MountingEstimate {
    let believed = rung_detect::MountingConfig::from_camera_pose(&frame.camera_odom);
    let detection = s.stack.perception.detector.detect(&frame.depth, &believed).ok();
    estimate_mounting(frame, s.stack.perception.camera(), detection.as_ref(), &s.config.hook.mounting).unwrap()
}

#[test]
fn a_1_deg_pitch_moves_the_rung_by_its_range_times_tan_1_deg_and_the_mounting_estimate_takes_it_back() {
    let s = setup();
    let truth = perceived(&s, &frames(&s, &s.sim.true_camera(faults(&s, [0.0; 3]))));
    let pitched = frames(&s, &s.sim.true_camera(faults(&s, [1f64.to_radians(), 0.0, 0.0])));
    let before = perceived(&s, &pitched);
    let camera = s.stack.camera_in_odom(&s.world.start);
    let range = (truth - Point3::from(camera.translation.vector)).norm();
    let moved = (before - truth).norm();
    let expected = range * 1f64.to_radians().tan();
    assert!(
        (moved - expected).abs() < 0.25 * expected,
        "a 1 deg pitch moved the rung {:.1} mm at {range:.2} m, expected {:.1} mm",
        moved * 1e3,
        expected * 1e3
    );
    // A turn about the optical x axis by +1 deg tilts the view up: the camera, looking higher
    // than the URDF says, sees the rung lower than it is.
    assert!(before.z < truth.z - 0.7 * expected, "{before} against {truth}");
    // The robot's answer: its mounting from the wall and the rungs, applied to every pose.
    let m = mounting(&s, &pitched[0]);
    assert!((m.angle_deg() - 1.0).abs() < 0.3, "estimated {:.2} deg of the 1 deg", m.angle_deg());
    let corrected: Vec<_> =
        pitched.iter().map(|f| Arc::new(RgbdFrame { camera_odom: m.apply(&f.camera_odom), ..(**f).clone() })).collect();
    let after = (perceived(&s, &corrected) - truth).norm();
    assert!(after < 0.3 * moved, "after the answer {:.1} mm, before {:.1} mm", after * 1e3, moved * 1e3);
}

#[test]
fn a_1_percent_depth_scale_moves_the_rung_along_the_view_by_1_percent_of_its_range() {
    let s = setup();
    let plain = perceived(&s, &frames(&s, &s.sim.true_camera(faults(&s, [0.0; 3]))));
    let scaled = TrialFaults { depth_scale_error: 0.01, ..faults(&s, [0.0; 3]) };
    let far = perceived(&s, &frames(&s, &s.sim.true_camera(scaled)));
    let camera = Point3::from(s.stack.camera_in_odom(&s.world.start).translation.vector);
    let range = (plain - camera).norm();
    let along = (far - plain).dot(&(plain - camera).normalize());
    assert!((along - 0.01 * range).abs() < 0.004, "moved {:.1} mm along the view at {range:.2} m", along * 1e3);
}

#[test]
fn a_stamp_delay_shifts_the_pose_looked_up_for_a_moving_base_by_speed_times_delay() {
    let s = setup();
    let mut robot = SimRobot::new(
        s.world.start,
        s.sim.config.start.arm_rad.clone(),
        rung_sim::MotionConfig {
            wheel_slip_std_fraction: 0.0,
            wheel_slip_noise_std_per_sqrt_m: 0.0,
            ..s.sim.config.motion
        },
        s.sim.wheels.clone(),
        1,
    );
    // 1 s straight ahead at 0.2 m/s, in control periods.
    for _ in 0..100 {
        robot.step(0.01, (0.2, 0.0), None);
    }
    let (now, _) = robot.pose_at(robot.clock_s);
    let (earlier, _) = robot.pose_at(robot.clock_s - 0.045);
    let shift = (now.x - earlier.x).hypot(now.y - earlier.y);
    assert!((shift - 0.2 * 0.045).abs() < 1e-4, "{shift}");
    // The robot looks the pose up its configured delay before the stamp.
    assert_eq!(s.stack.image_instant_ns(1_000_000_000), 1_000_000_000 - 45_000_000);
}

#[test]
fn a_failed_depth_frame_has_no_readings_and_distortion_moves_the_corners_not_the_centre() {
    let s = setup();
    let failing = TrialFaults { failed_depth_frame_probability: 1.0, ..faults(&s, [0.0; 3]) };
    let camera = s.sim.true_camera(failing);
    assert!(frames(&s, &camera)[0].depth.valid_count() < 640 * 480 / 100);

    let k1 = TrialFaults { distortion_k1: 0.05, ..faults(&s, [0.0; 3]) };
    let distorted = s.sim.true_camera(k1);
    let lens = distorted.lens.as_ref().unwrap();
    let (u, v) = lens.source(0, 0).unwrap();
    // k1 > 0: a corner pixel sees a ray that a pinhole images a few pixels further in.
    assert!(u > 3.0 && v > 2.0 && u < 12.0, "{u} {v}");
    let (u, v) = lens.source(320, 240).unwrap();
    assert!((u - 320.0).abs() < 0.1 && (v - 240.0).abs() < 0.1, "{u} {v}");
}

#[test]
fn presets_and_sweeps_scale_the_realistic_sizes() {
    let realistic = TrialConfig::default().faults.realistic;
    let harsh = realistic.scaled(2.0);
    assert_eq!(harsh.mounting_angle_deg, 2.0 * realistic.mounting_angle_deg);
    assert_eq!(harsh.stamp_delay_s, [0.06, 0.12]);
    let one = FaultSizes::ZERO.with_group(&realistic, FaultGroup::Depth, 1.0);
    assert_eq!(one.depth_scale_fraction, realistic.depth_scale_fraction);
    assert_eq!((one.mounting_angle_deg, one.wheel_slip_fraction), (0.0, 0.0));
    // Every draw stays within its sizes.
    for seed in 0..200 {
        let f = TrialFaults::draw(&realistic, 6, seed);
        let a = realistic.mounting_angle_deg.to_radians() + 1e-12;
        assert!(f.mounting_rad.iter().all(|x| x.abs() <= a));
        assert!(f.mounting_offset_m.iter().all(|x| x.abs() <= realistic.mounting_position_m));
        assert!(f.joint_zero_rad.iter().all(|x| x.abs() <= realistic.joint_zero_deg.to_radians() + 1e-12));
        assert!(f.link_length_m.iter().all(|x| x.abs() <= realistic.link_length_m));
        assert_eq!(f.link_length_m.len(), 6);
        assert!(f.depth_scale_error.abs() <= realistic.depth_scale_fraction);
        assert!((0.03..=0.06).contains(&f.stamp_delay_s));
    }
}

#[test]
fn a_1_mm_longer_link_moves_the_true_claw_by_1_mm_along_it_and_the_robot_is_not_told() {
    let s = setup();
    let chain =
        s.config.robot_model.chain(&s.config.robot.frames.arm_root_link, &s.config.robot.frames.tcp_link).unwrap();
    let joints = chain.model_joints().to_vec();
    let model = &s.config.robot_model;
    // joint1 stands straight above the base; joint3 on the upper arm, ahead and above joint2.
    let k3 = joints.iter().position(|&j| model.joints()[j].name == "joint3").unwrap();
    let mut lengths = vec![0.0; joints.len()];
    lengths[0] = 0.001;
    lengths[k3] = -0.001;
    let faults = TrialFaults { link_length_m: lengths, ..TrialFaults::none(joints.len()) };
    let built = s.sim.as_built(&faults);
    let (base, arm) = (s.world.start, s.sim.config.start.arm_rad.clone());
    let claw = model.link_index("claw_tcp").unwrap();
    let truth = built.judge.link_poses_at(&base, &arm)[claw].translation.vector;
    let nominal = s.sim.judge.link_poses_at(&base, &arm)[claw].translation.vector;
    // Each moved joint shifts everything after it along its own offset, as its parent link lies.
    let nominal_links = s.sim.judge.link_poses_at(&base, &arm);
    let along = |k: usize| {
        let joint = &model.joints()[joints[k]];
        nominal_links[joint.parent].rotation * joint.origin.translation.vector.normalize()
    };
    let expected = along(0) * 0.001 - along(k3) * 0.001;
    assert!((along(0) - nalgebra::Vector3::z()).norm() < 1e-12);
    assert!((truth - nominal - expected).norm() < 1e-9, "{:?} against {expected:?}", truth - nominal);
    // The claw the camera sees moves with it; no error, the same simulator.
    let drawn = |sim: &Simulator| match sim.scene_with_arm(&s.world, &base, &arm).primitives.last().unwrap().shape {
        rung_sim::Shape::Cuboid { pose, .. } => pose.translation.vector,
        ref other => panic!("the claw's last box drawn as {other:?}"),
    };
    assert!((drawn(&built) - drawn(&s.sim) - expected).norm() < 1e-9);
    assert!(matches!(s.sim.as_built(&TrialFaults::none(joints.len())), std::borrow::Cow::Borrowed(_)));
    // The robot's own model is the URDF's.
    let believed = s.stack.planner.chain().fk(&arm).unwrap().translation.vector;
    let root = base.isometry();
    assert!(((root * nalgebra::Point3::from(believed)).coords - nominal).norm() < 1e-9);
}

#[test]
fn on_a_floor_tilted_1_deg_the_robot_sees_the_rung_where_it_stands_from_the_floor() {
    let s = setup();
    let camera = s.sim.true_camera(faults(&s, [0.0; 3]));
    let level = perceived(&s, &frames(&s, &camera));
    let tilt = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), 1f64.to_radians());
    let tilted_world = s.world.clone().on_floor_tilted(tilt);
    let tilted = frames_in(&s, &tilted_world, &camera);
    let seen = perceived(&s, &tilted);
    // The rung truly moves about the robot's start by 1 deg: some 20 mm at 1.2 m, mostly down.
    let moved = tilt * level - level;
    assert!(moved.norm() > 0.015 && moved.z < -0.015, "{moved:?}");
    let off = (seen - level) - moved;
    assert!(off.norm() < 0.2 * moved.norm(), "seen moved {:?}, truly {moved:?}", seen - level);
    // The mounting estimate reads the wall as vertical: with the floor below the image, the
    // wall's 1 deg lean against the floor is shared between the mount and the floor's slope by
    // their priors, most of it to the mount (the rungs, along the turn's axis, stay level).
    let m = mounting(&s, &tilted[0]);
    let (prior, slope) = (s.config.hook.mounting.prior_deg, s.config.hook.mounting.floor_slope_deg);
    let share = prior.powi(2) / (prior.powi(2) + slope.powi(2));
    assert!((m.angle_deg() - share).abs() < 0.35, "estimated {:.2} deg", m.angle_deg());
}
