//! The mission driven step by step by a fake robot (no simulator): a robot that moves exactly
//! as commanded and whose camera sees one pipe, painted exactly into its depth images (no
//! colour: the point count alone). Each test follows the mission through its commands:
//! refusal, second look, approach, re-plan, hook, cancel, a failed motion, assist mode.

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use rung_hook::{
    Command, Ending, Event, Look, Mission, MissionMode, Motion, Refusal, RgbdFrame, RobotSnapshot, RobotStack,
    StackConfig, StackPaths, TargetChoice,
};
use rung_plan::{HookPlan, Phase, PlanError};
use rung_rgbd::{CameraModel, DepthImage};
use rung_robot::Pose2;

const STOWED: [f64; 6] = [0.0, -1.05, 1.05, 0.0, -1.5, 0.0];

fn stack_with(edit: impl FnOnce(&mut StackConfig)) -> RobotStack {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let paths =
        StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    let mut config = StackConfig::load(&paths).unwrap();
    edit(&mut config);
    RobotStack::new(&CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5), &config).unwrap()
}

/// A robot that moves exactly as commanded, in front of one pipe across y.
struct FakeRobot<'a> {
    stack: &'a RobotStack,
    base: Pose2,
    arm: Vec<f64>,
    travelled_m: f64,
    rung: Point3<f64>,
    diameter_m: f64,
    /// Millimetres the painted pipe is moved, frame by frame (cycled): a shaky first look.
    jitter_mm: Vec<f64>,
    frames: usize,
    /// Whether the camera sees the pipe at all.
    visible: bool,
    /// Where the claw truly is against where the arm's model puts it (odom, m): a joint zero's
    /// error, say.
    claw_offset: Vector3<f64>,
    commands: Vec<String>,
    /// The arm's joints at each look at the claw.
    looked_from: Vec<Vec<f64>>,
    /// Boxes (odom pose, half extents) standing in the scene: the ladder's rails.
    rails: Vec<(nalgebra::Isometry3<f64>, Vector3<f64>)>,
}

impl<'a> FakeRobot<'a> {
    fn new(stack: &'a RobotStack, rung: [f64; 3], diameter_m: f64) -> Self {
        FakeRobot {
            stack,
            base: Pose2::new(0.0, 0.0, 0.0),
            arm: STOWED.to_vec(),
            travelled_m: 0.0,
            rung: Point3::from(rung),
            diameter_m,
            jitter_mm: vec![0.0],
            frames: 0,
            visible: true,
            claw_offset: Vector3::zeros(),
            commands: Vec::new(),
            looked_from: Vec::new(),
            rails: Vec::new(),
        }
    }

    fn snapshot(&self) -> Event {
        Event::Robot(RobotSnapshot { base_odom: self.base, arm: self.arm.clone(), travelled_m: self.travelled_m })
    }

    /// What the camera sees from where the base stands.
    fn frame(&mut self) -> Arc<RgbdFrame> {
        let camera_odom = self.stack.camera_in_odom(&self.base);
        let camera = self.stack.perception.camera();
        let mut depth = DepthImage::new(camera.width, camera.height);
        if self.visible {
            let dz = 1e-3 * self.jitter_mm[self.frames % self.jitter_mm.len()];
            let centre = camera_odom.inverse_transform_point(&(self.rung + Vector3::z() * dz));
            let axis = camera_odom.inverse_transform_vector(&Vector3::y());
            rung_detect::paint_pipe(camera, &mut depth, &centre, &axis, self.diameter_m, 0.4);
        }
        // The claw's boxes where the arm truly holds them, ray-cast, read from the Xtion's 0.5 m
        // minimum range (the claw stowed for travel is nearer).
        let to_camera = camera_odom.inverse() * nalgebra::Translation3::from(self.claw_offset) * self.base.isometry();
        let boxes: Vec<(nalgebra::Isometry3<f64>, Vector3<f64>)> = self
            .stack
            .claw
            .parts_in_base(&self.arm)
            .iter()
            .filter_map(|p| match p.shape {
                rung_robot::Shape::Box { half_extents } => Some((to_camera * p.pose, half_extents)),
                _ => None,
            })
            .chain(self.rails.iter().map(|(pose, h)| (camera_odom.inverse() * pose, *h)))
            .collect();
        for v in 0..camera.height {
            for u in 0..camera.width {
                let ray = camera.ray(u as f64, v as f64);
                let nearest = boxes.iter().filter_map(|(pose, h)| slab(pose, h, &ray)).fold(f64::INFINITY, f64::min);
                let z = nearest * ray.z;
                let held = depth.get(u, v) as f64;
                if nearest.is_finite() && z >= 0.5 && (held <= 0.0 || z < held) {
                    depth.set(u, v, z as f32);
                }
            }
        }
        self.frames += 1;
        Arc::new(RgbdFrame { depth, color: None, camera_odom, stamp_ns: self.frames as i64 * 33_333_333 })
    }

    fn move_to(&mut self, pose: Pose2) {
        self.travelled_m += self.stack.wheel_travel(&self.base, &pose);
        self.base = pose;
    }

    /// Carries out `command` and returns the mission's next one.
    fn answer(&mut self, mission: &mut Mission, command: Command) -> Option<Command> {
        self.commands.push(describe(&command));
        match command {
            Command::Measure { frames, look } => {
                if look == Look::Claw {
                    self.looked_from.push(self.arm.clone());
                }
                for _ in 0..frames {
                    let frame = self.frame();
                    if let Some(next) = mission.handle(Event::Frame(frame)) {
                        return Some(next);
                    }
                }
                None
            }
            Command::Confirm { .. } => mission.handle(Event::Confirm),
            Command::Drive { plan, motion } => {
                let mut observations = plan.observation_poses.iter().peekable();
                for point in &plan.base_path {
                    self.move_to(point.pose.into());
                    while observations.next_if(|o| o.time_from_start_s <= point.time_from_start_s + 1e-9).is_some() {
                        if motion == Motion::Approach {
                            let frame = self.frame();
                            mission.handle(self.snapshot());
                            mission.handle(Event::Frame(frame));
                        }
                    }
                }
                mission.handle(self.snapshot());
                mission.handle(Event::MotionDone)
            }
            Command::Arm { plan, phase } => {
                self.arm = plan.arm.positions_at(plan.phase(phase).unwrap().end_s);
                mission.handle(self.snapshot());
                mission.handle(Event::MotionDone)
            }
            Command::Finish => None,
        }
    }

    /// Runs a mission to its end from `target`; the commands it gave, in order.
    fn play(&mut self, mission: &mut Mission, target: TargetChoice) {
        mission.handle(self.snapshot());
        let mut command = mission.handle(Event::Target(target));
        while let Some(c) = command {
            command = self.answer(mission, c);
        }
    }
}

/// The distance along `ray` (from the camera's origin) to the box of half extents `h` at `pose`.
fn slab(pose: &nalgebra::Isometry3<f64>, h: &Vector3<f64>, ray: &Vector3<f64>) -> Option<f64> {
    let o = pose.inverse_transform_point(&Point3::origin());
    let d = pose.inverse_transform_vector(ray);
    let (mut t0, mut t1) = (0.0_f64, f64::INFINITY);
    for i in 0..3 {
        if d[i].abs() < 1e-12 {
            if o[i].abs() > h[i] {
                return None;
            }
            continue;
        }
        let (a, b) = ((-h[i] - o[i]) / d[i], (h[i] - o[i]) / d[i]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

fn describe(command: &Command) -> String {
    match command {
        Command::Measure { frames, look: Look::Start } => format!("measure {frames}"),
        Command::Measure { frames, look: Look::Again } => format!("look again {frames}"),
        Command::Measure { frames, look: Look::Claw } => format!("look at the claw {frames}"),
        Command::Confirm { motion, .. } => format!("confirm {motion:?}"),
        Command::Drive { motion, .. } => format!("drive {motion:?}"),
        Command::Arm { phase, .. } => format!("arm {phase}"),
        Command::Finish => "finish".into(),
    }
}

fn hook_commands(with_correction: bool, level_view: bool) -> Vec<String> {
    let mut out = vec!["measure 5".to_string(), "drive Approach".into()];
    if with_correction {
        out.push("drive Hook".into());
    }
    // The claw raised to its view (in front of the rung and carried level over it, when the
    // pose in front is in reach) and looked at, then the arm's three phases.
    out.push("arm move to pre-insert".into());
    if level_view {
        out.push("arm insertion".into());
    }
    out.push("look at the claw 3".into());
    out.extend(Phase::ARM.iter().map(|p| format!("arm {p}")));
    out.push("finish".into());
    out
}

#[test]
fn a_rung_in_front_is_measured_approached_re_planned_and_hooked() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.05, 0.6], 0.032);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    robot.play(&mut mission, TargetChoice::Detected);
    assert!(matches!(mission.ending(), Some(Ending::Hooked)), "{:?}", mission.ending());
    // Measure at rest, drive while measuring, then the re-planned hook: a base correction when
    // the second plan moves the goal, then the arm's three phases.
    let correction = robot.commands.contains(&"drive Hook".to_string());
    let level_view = robot.commands.iter().filter(|c| *c == "arm insertion").count() == 2;
    assert_eq!(robot.commands, hook_commands(correction, level_view));
    let r = mission.record();
    assert_eq!(r.sightings_at_start, 5);
    assert!(r.approach_frames >= 2, "{r:?}");
    assert!(r.sightings_on_approach >= 1 && r.sightings_on_approach <= r.approach_frames, "{r:?}");
    assert_eq!(r.second_looks, 0);
    // The exact pipe: the estimate at the hook within 3 mm of the truth in diameter (the
    // camera model's sensor losses are an Xtion's, not a noise-free camera's) and across the
    // axis.
    let e = r.hook_estimate.as_ref().unwrap();
    assert!((e.diameter_m - 0.032).abs() < 3e-3, "{}", e.diameter_m);
    let d = e.centre - robot.rung;
    assert!((d - Vector3::y() * d.y).norm() < 3e-3, "{d:?}");
    // The last plan is the hook's, from where the approach ended.
    let plan: &HookPlan = r.plan.as_deref().unwrap();
    assert!(plan.start.x_m > 0.2, "{:?}", plan.start);
    // The claw was seen where the arm's model puts it, in every frame of the look.
    let look = r.claw_look.as_ref().unwrap();
    assert_eq!(look.claw_frames(), 3, "{look:?}");
    // One view, at the lowest height that puts the claw in the image.
    assert_eq!(look.views.len(), 1, "{look:?}");
    assert!(look.claw_offset().unwrap().norm() < 1.5e-3, "{look:?}");
    // Held straight above the insert pose, so that what the look cannot tell (a rotation between
    // the camera and the arm) moves the claw along the insertion, and to one side of the rung's
    // middle, where the wrist does not hide it: the configured rise, 5 cm along the rung (y).
    let settings = &stack.config.claw_look;
    let held = stack.planner.chain().fk(&robot.looked_from[0]).unwrap().translation.vector;
    let insert = Vector3::from(plan.insert_tcp.position_m);
    // (The hook's insert pose is the one after the look, which moved the rung by up to 1.5 mm.)
    let d = held - insert;
    assert!(d.x.abs() < 1.5e-3, "{d:?}");
    assert!((d.y.abs() - settings.along_rung_m).abs() < 1.5e-3, "{d:?}");
    assert!((d.z - look.views[0].rise_m).abs() < 1.5e-3, "{d:?}");
    assert!(settings.rise_candidates_m.contains(&look.views[0].rise_m));
    // Its lower tine (38.5 mm below the TCP) clear of the 32 mm rung and the look's clearance.
    assert!(d.z - 0.0385 > 0.016 + settings.clearance_m, "{d:?}");
}

#[test]
fn the_last_look_moves_the_rung_by_the_claw_s_offset_from_the_arm_s_model() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.05, 0.6], 0.032);
    // The claw truly 6 mm lower and 4 mm nearer than the arm's model says.
    robot.claw_offset = Vector3::new(-0.004, 0.0, -0.006);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    robot.play(&mut mission, TargetChoice::Detected);
    assert!(matches!(mission.ending(), Some(Ending::Hooked)), "{:?}", mission.ending());
    let r = mission.record();
    let look = r.claw_look.as_ref().unwrap();
    let offset = look.claw_offset().unwrap();
    assert!((offset - robot.claw_offset).norm() < 1.5e-3, "{look:?}");
    // The hook aims the arm's model at the rung moved the other way: where the true claw
    // then goes is the rung.
    let e = r.hook_estimate.as_ref().unwrap();
    let d = e.centre - robot.rung;
    let across = d - Vector3::y() * d.y;
    assert!((across + robot.claw_offset).norm() < 3e-3, "{across:?}");
}

#[test]
fn the_obstacles_seen_move_with_the_claw_s_offset_along_the_rung_too() {
    let stack = stack_with(|_| {});
    // The rung's rails, 3 cm square and 1.2 m tall, 22 cm either side of its middle.
    let rail = |y: f64| (nalgebra::Isometry3::translation(1.0, 0.05 + y, 0.6), Vector3::new(0.015, 0.015, 0.6));
    let obstacles_after = |claw_offset: Vector3<f64>| {
        let mut robot = FakeRobot::new(&stack, [1.0, 0.05, 0.6], 0.032);
        robot.rails = vec![rail(-0.22), rail(0.22)];
        robot.claw_offset = claw_offset;
        let mut mission = Mission::new(&stack, MissionMode::Auto);
        robot.play(&mut mission, TargetChoice::Detected);
        assert!(matches!(mission.ending(), Some(Ending::Hooked)), "{:?}", mission.ending());
        assert_eq!(mission.record().claw_look.as_ref().unwrap().claw_frames(), 3);
        let on_rails: Vec<Vector3<f64>> = mission
            .obstacles()
            .iter()
            .map(|o| o.pose.translation.vector)
            .filter(|p| ((p.y - 0.05).abs() - 0.22).abs() < 0.05)
            .collect();
        assert!(on_rails.len() >= 4, "{} obstacles on the rails", on_rails.len());
        on_rails.iter().sum::<Vector3<f64>>() / on_rails.len() as f64
    };
    // The claw truly 8 mm along the rung from where the arm's model puts it: the look tells,
    // and the rails, seen by the same camera, are where the arm's model has to avoid them
    // 8 mm the other way, although the rung, the same along its axis, moves not at all.
    let shift = obstacles_after(Vector3::new(0.0, 0.008, 0.0)) - obstacles_after(Vector3::zeros());
    assert!((shift - Vector3::new(0.0, -0.008, 0.0)).norm() < 1.5e-3, "{shift:?}");
}

#[test]
fn without_the_claw_in_view_the_hook_goes_on_from_the_estimate() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.05, 0.6], 0.032);
    // A claw 10 cm off is not registered (nothing lies where the arm's model puts it).
    robot.claw_offset = Vector3::new(0.0, 0.0, 0.1);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    robot.play(&mut mission, TargetChoice::Detected);
    assert!(matches!(mission.ending(), Some(Ending::Hooked)), "{:?}", mission.ending());
    let look = mission.record().claw_look.clone().unwrap();
    assert_eq!(look.claw_frames(), 0);
    assert!(look.failure.is_some() && look.correction_m == 0.0, "{look:?}");
    // Not registered at the lowest height in view, the claw was raised to each next one.
    assert!(look.views.len() >= 2, "{look:?}");
    assert!(look.views.windows(2).all(|w| w[0].rise_m < w[1].rise_m), "{look:?}");
}

#[test]
fn a_rung_too_wide_for_the_claw_is_refused_before_any_motion() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.056);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    robot.play(&mut mission, TargetChoice::Detected);
    match mission.ending() {
        Some(Ending::Refused(Refusal::PlanRefused(PlanError::RungTooWide { diameter_mm, .. }))) => {
            assert!((diameter_mm - 56.0).abs() < 1.5, "{diameter_mm}")
        }
        other => panic!("expected a too-wide refusal, got {other:?}"),
    }
    assert_eq!(robot.commands, ["measure 5", "finish"]);
}

#[test]
fn no_rung_in_view_is_refused_with_its_reason() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.032);
    robot.visible = false;
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    robot.play(&mut mission, TargetChoice::Detected);
    assert!(
        matches!(mission.ending(), Some(Ending::Refused(Refusal::NoRungDetected(d))) if d.contains("5 frames")),
        "{:?}",
        mission.ending()
    );
}

#[test]
fn a_shaky_first_look_is_followed_by_a_second_look_at_rest() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.048);
    // The first five frames see the rung up to 8 mm off (a vibrating mast): too uncertain for a
    // 48 mm rung's 4.5 mm of clearance. The ten frames of the second look are steady.
    robot.jitter_mm = vec![8.0, -8.0, 6.0, -6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    robot.play(&mut mission, TargetChoice::Detected);
    assert_eq!(robot.commands[..2], ["measure 5".to_string(), "look again 10".into()]);
    assert!(mission.record().second_looks >= 1);
    assert!(matches!(mission.ending(), Some(Ending::Hooked)), "{:?} after {:?}", mission.ending(), robot.commands);
}

#[test]
fn a_rung_lost_on_the_approach_is_refused_as_lost() {
    // A floor on the centre's std the carried estimate cannot meet once odometry's drift is
    // added: without a sighting on the way, the hook is refused as lost.
    let stack = stack_with(|c| c.hook.perception.odometry_drift_fraction = 0.05);
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.040);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    mission.handle(robot.snapshot());
    let mut command = mission.handle(Event::Target(TargetChoice::Detected));
    while let Some(c) = command {
        // The camera goes blind once the base moves.
        if matches!(c, Command::Drive { .. }) {
            robot.visible = false;
        }
        command = robot.answer(&mut mission, c);
    }
    assert!(matches!(mission.ending(), Some(Ending::Refused(Refusal::RungLost(_)))), "{:?}", mission.ending());
    assert_eq!(mission.record().sightings_on_approach, 0);
    // It looked again at the goal before giving up.
    assert_eq!(robot.commands[robot.commands.len() - 2..], ["look again 10".to_string(), "finish".into()]);
}

#[test]
fn a_cancel_mid_drive_finishes_the_mission() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.032);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    mission.handle(robot.snapshot());
    let mut command = mission.handle(Event::Target(TargetChoice::Detected));
    loop {
        match command {
            Some(Command::Drive { .. }) => break,
            Some(c) => command = robot.answer(&mut mission, c),
            None => panic!("the mission never drove"),
        }
    }
    assert!(mission.is_moving());
    assert!(matches!(mission.handle(Event::Cancel), Some(Command::Finish)));
    assert!(matches!(mission.ending(), Some(Ending::Cancelled)));
    // Nothing moves it any more.
    assert!(mission.handle(Event::MotionDone).is_none());
}

#[test]
fn a_motion_the_robot_cannot_finish_ends_the_mission_with_the_reason() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.032);
    let mut mission = Mission::new(&stack, MissionMode::Auto);
    mission.handle(robot.snapshot());
    let mut command = mission.handle(Event::Target(TargetChoice::Detected));
    // The hook's insertion, after the look at the claw (whose view is reached by one too).
    let mut looked = false;
    while let Some(c) = command {
        looked |= matches!(c, Command::Measure { look: Look::Claw, .. });
        if looked && matches!(c, Command::Arm { phase: Phase::Insertion, .. }) {
            command = mission.handle(Event::MotionFailed("the controller aborted the goal".into()));
            assert!(matches!(command, Some(Command::Finish)));
            break;
        }
        command = robot.answer(&mut mission, c);
    }
    match mission.ending() {
        Some(Ending::Refused(r @ Refusal::MotionFailed { .. })) => {
            assert_eq!(r.to_string(), "the arm's insertion failed: the controller aborted the goal")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn assist_mode_measures_at_the_click_and_waits_for_each_confirmation() {
    let stack = stack_with(|_| {});
    let mut robot = FakeRobot::new(&stack, [1.0, 0.0, 0.6], 0.026);
    // The pixel where the rung's front surface images.
    let camera_odom = stack.camera_in_odom(&robot.base);
    let front = camera_odom.inverse_transform_point(&(robot.rung - Vector3::x() * 0.013));
    let (u, v) = stack.perception.camera().project(&front).unwrap();
    let mut mission = Mission::new(&stack, MissionMode::Assist);
    // Nothing happens without a target.
    assert!(mission.handle(robot.snapshot()).is_none());
    assert!(mission.handle(Event::Confirm).is_none());
    let mut command = mission.handle(Event::Target(TargetChoice::Pixel(u, v)));
    assert_eq!(mission.target(), TargetChoice::Pixel(u, v));
    // Measuring at rest: the frames so far are there to show, the first of five at first.
    assert!(matches!(mission.measuring(), Some((frames, 5, Look::Start)) if frames.is_empty()));
    mission.handle(Event::Frame(robot.frame()));
    assert!(matches!(mission.measuring(), Some((frames, 5, Look::Start)) if frames.len() == 1));
    assert!(mission.awaiting_confirmation().is_none());
    let mut confirmations = Vec::new();
    while let Some(c) = command {
        if let Command::Confirm { motion, plan } = &c {
            let (shown, waiting_for) = mission.awaiting_confirmation().expect("a plan shown");
            assert!(Arc::ptr_eq(shown, plan) && waiting_for == *motion);
            assert!(mission.measuring().is_none());
            confirmations.push(*motion);
            // Not moving until confirmed: frames and state change nothing.
            let frame = robot.frame();
            assert!(mission.handle(Event::Frame(frame)).is_none());
            assert!(!mission.is_moving());
        }
        command = robot.answer(&mut mission, c);
    }
    assert_eq!(confirmations, [Motion::Approach, Motion::Hook]);
    assert!(matches!(mission.ending(), Some(Ending::Hooked)), "{:?}", mission.ending());
    let start = mission.record().start.as_ref().unwrap();
    assert!((start.estimate.diameter_m - 0.026).abs() < 3e-3, "{}", start.estimate.diameter_m);
    assert!(start.sphere.is_some(), "a measurement at a pixel carries its sphere");
}
