//! One autonomous ladder hooking trial, as the paper's robot trial: the world (a ladder scene),
//! a simulated robot that answers the robot's mission ([`rung_hook::Mission`], the very code
//! the real robot runs) and the judge. The robot starts about 1 m in front of the ladder; the
//! mission measures, plans, drives while measuring, re-plans and hooks; the simulator renders
//! what the camera sees and moves the robot as its wheels and servos truly do; the judge decides
//! against the true geometry.
//!
//! Trial `k` of `rung trials --seed S` is trial 0 of `--seed S+k`: every failure reproduces
//! alone with `rung trials --seed S+k --count 1`.

use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use nalgebra::Isometry3;
use rung_detect::Detection;
use rung_hook::{
    Command, Ending, Event, Look, Mission, MissionMode, Refusal, RgbdFrame, RobotStack, StackConfig, TargetChoice,
};
use rung_plan::{HookPlan, RungEstimate};
use rung_rgbd::{CameraModel, ColorImage};
use rung_robot::{DiffDriveGeometry, RobotConfig, RobotModel};
use serde::{Deserialize, Serialize};

use crate::judge::{Failure, FailureReason, HookFigures, Judge, JudgeCriteria};
use crate::robot::{MotionConfig, MotionSample, SimRobot};
use crate::{
    trace, FaultConfig, Frame, LadderProtocol, RobotBody, RungGeometry, Scene, SensorConfig, SimError, Trace,
    TrialFaults, TrialWorld, TrueCamera,
};

/// What only the simulator has (`config/trials.toml`): where trials start, how the robot's
/// motion deviates from its commands, the faults injected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialConfig {
    /// Where trials start.
    pub start: StartConfig,
    /// What the ladders are made of.
    #[serde(default)]
    pub ladder: LadderConfig,
    /// How the robot's wheels and servos deviate from their commands.
    pub motion: MotionConfig,
    /// Errors injected into what the robot does not know.
    pub faults: FaultConfig,
    /// How long a trial may take.
    pub budget: BudgetConfig,
}

/// What the trials' ladders are made of (`[ladder]`).
///
/// ```
/// use rung_sim::{LadderScene, TrialConfig};
/// let mut config = TrialConfig::default();
/// assert_eq!(config.ladder.dark_or_shiny_fraction, 0.0); // the robot's own ladders are PVC
/// config.ladder.dark_or_shiny_fraction = 1.0;
/// let scene = LadderScene::generate(&config.ladder_protocol(), 3, 0).unwrap();
/// assert!(scene.truth.rungs.iter().all(|r| r.surface == "dark" || r.surface == "shiny"));
/// config.ladder.dark_or_shiny_fraction = 1.5;
/// assert!(config.validate().unwrap_err().to_string().contains("ladder.dark_or_shiny_fraction"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LadderConfig {
    /// The share of ladders whose rails and rungs are dark (black rubber or paint) or polished
    /// metal, half each, where the sensor loses depth (`LadderProtocol::dark_or_shiny_fraction`).
    pub dark_or_shiny_fraction: f64,
}

/// How long a trial may take before it fails (`[budget]`): a trial that hangs fails with a
/// reason instead of stopping the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetConfig {
    /// Wall time one trial may take (s), checked between the mission's steps and frames; a
    /// trial over it fails as `over-time-budget`.
    pub trial_s: f64,
}

/// The start of a trial relative to the ladder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartConfig {
    /// base_link to the ladder's foot line (m).
    pub distance_m: f64,
    /// The ladder's lateral offset, uniform within +- this (m).
    pub lateral_m: f64,
    /// The robot's heading from the ladder's normal, uniform within +- this (deg).
    pub heading_deg: f64,
    /// Distractors stand at least this much farther aside from the rails than in the
    /// detection scenes (m): out of the base's corridor, where the mast camera cannot see.
    pub distractor_clearance_m: f64,
    /// The arm's joints at the start (rad, joint1..joint6).
    pub arm_rad: Vec<f64>,
}

impl Default for TrialConfig {
    /// The repository's `config/trials.toml`.
    fn default() -> Self {
        TrialConfig::from_toml(include_str!("../../../config/trials.toml")).expect("config/trials.toml is valid")
    }
}

impl TrialConfig {
    /// Parses and checks TOML text.
    ///
    /// ```
    /// let err = rung_sim::TrialConfig::from_toml("[start]\ndistance_m = -1").unwrap_err();
    /// assert!(err.to_string().contains("start"), "{err}");
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        let config: TrialConfig = toml::from_str(text).map_err(|e| SimError::Config {
            what: "trials config".into(),
            message: e.to_string().split_whitespace().collect::<Vec<_>>().join(" "),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and checks a config file; the error names the file.
    pub fn from_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::Config {
            what: format!("cannot read {}", path.display()),
            message: format!("{e}; give the path of a trials TOML (config/trials.toml lists every field)"),
        })?;
        Self::from_toml(&text).map_err(|e| match e {
            SimError::Config { message, .. } => SimError::Config { what: path.display().to_string(), message },
            other => other,
        })
    }

    /// Checks every value; the error names the field.
    ///
    /// ```
    /// let mut config = rung_sim::TrialConfig::default();
    /// config.faults.diameter_bias_m = 0.2;
    /// assert!(config.validate().unwrap_err().to_string().contains("faults.diameter_bias_m"));
    /// ```
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |message: String| Err(SimError::Config { what: "trials config".into(), message });
        let s = &self.start;
        if !(s.distance_m.is_finite() && (0.5..=5.0).contains(&s.distance_m)) {
            return bad(format!("`start.distance_m` = {}: give 0.5 to 5 m", s.distance_m));
        }
        if !(s.lateral_m.is_finite() && (0.0..=2.0).contains(&s.lateral_m)) {
            return bad(format!("`start.lateral_m` = {}: give 0 to 2 m", s.lateral_m));
        }
        if !(s.heading_deg.is_finite() && (0.0..=45.0).contains(&s.heading_deg)) {
            return bad(format!("`start.heading_deg` = {}: give 0 to 45 deg", s.heading_deg));
        }
        if !(s.distractor_clearance_m.is_finite() && (0.0..=3.0).contains(&s.distractor_clearance_m)) {
            return bad(format!("`start.distractor_clearance_m` = {}: give 0 to 3 m", s.distractor_clearance_m));
        }
        let dark = self.ladder.dark_or_shiny_fraction;
        if !(0.0..=1.0).contains(&dark) {
            return bad(format!("`ladder.dark_or_shiny_fraction` = {dark}: give a fraction in [0, 1]"));
        }
        if s.arm_rad.len() != 6 || !s.arm_rad.iter().all(|q| q.is_finite()) {
            return bad(format!("`start.arm_rad` has {} values: give 6 finite joint angles", s.arm_rad.len()));
        }
        let bias = self.faults.diameter_bias_m;
        if !(bias.is_finite() && bias.abs() < 0.05) {
            return bad(format!("`faults.diameter_bias_m` = {bias}: give less than 0.05 m"));
        }
        self.faults.realistic.validate("faults.realistic")?;
        let budget = self.budget.trial_s;
        if !(budget.is_finite() && budget > 0.0 && budget <= 86_400.0) {
            return bad(format!("`budget.trial_s` = {budget}: give more than 0 and at most 86400 s"));
        }
        self.motion.validate()
    }

    /// The ladder protocol of the detection scenes, placed as this config's start says.
    pub fn ladder_protocol(&self) -> LadderProtocol {
        LadderProtocol {
            frames: 1,
            distance_m: (self.start.distance_m, self.start.distance_m),
            lateral_m: self.start.lateral_m,
            heading_deg: self.start.heading_deg,
            distractor_clearance_m: self.start.distractor_clearance_m,
            dark_or_shiny_fraction: self.ladder.dark_or_shiny_fraction,
            ..LadderProtocol::default()
        }
    }
}

/// Wall time per stage of a trial (ms).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Ray casting and sensor noise.
    pub render_ms: f64,
    /// Rung detection and the axis fits.
    pub detect_ms: f64,
    /// Diameter fusion.
    pub estimate_ms: f64,
    /// Every plan.
    pub plan_ms: f64,
    /// Simulated execution.
    pub execute_ms: f64,
    /// The judge.
    pub judge_ms: f64,
}

/// The true rung the robot went for (the one nearest its first estimate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetTruth {
    /// Index of the rung from the bottom.
    pub index: usize,
    /// Its diameter (mm).
    pub diameter_mm: f64,
    /// Height of its axis above the floor (m).
    pub height_m: f64,
    /// Camera to its centre at the start (m).
    pub start_range_m: f64,
    /// What it is made of (`plastic`, `dark`, `shiny`: [`crate::Surface`]).
    #[serde(default)]
    pub surface: Option<String>,
}

impl TargetTruth {
    /// The truth of `rung` of `world`, its range taken from the camera at the trial's start
    /// (`camera_in_base`, [`Simulator::camera_in_base`]).
    pub fn of(world: &TrialWorld, rung: &RungGeometry, camera_in_base: &Isometry3<f64>) -> Self {
        let camera = world.start.isometry() * camera_in_base;
        TargetTruth {
            index: rung.index,
            diameter_mm: rung.diameter_m * 1e3,
            height_m: rung.centre.z,
            start_range_m: camera.inverse_transform_point(&rung.centre).coords.norm(),
            surface: world.ladder.truth.rungs.get(rung.index).map(|r| r.surface.clone()),
        }
    }
}

/// One view of the claw in the robot's last look (its own figures, not the truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClawViewOutcome {
    /// The claw's height above its pre-insert pose (mm).
    pub rise_mm: f64,
    /// The claw's offset from the arm's model (odom, mm), at the rung beside it, when registered.
    pub offset_mm: Option<[f64; 3]>,
    /// The claw's rotation from the arm's model (odom, axis times angle, deg), when registered.
    #[serde(default)]
    pub rotation_deg: Option<[f64; 3]>,
    /// Frames in which the claw was registered.
    pub claw_frames: usize,
    /// Frames in which the rung was seen beside it.
    pub rung_frames: usize,
}

/// The robot's last look at its claw beside the rung, as it reported it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClawLookOutcome {
    /// The views, in order.
    pub views: Vec<ClawViewOutcome>,
    /// The offset the robot applied at the hook's height (odom, mm), when the claw was registered.
    pub offset_mm: Option<[f64; 3]>,
    /// How far the look moved the rung across its axis (mm).
    pub correction_mm: f64,
}

impl From<&rung_hook::ClawLook> for ClawLookOutcome {
    fn from(look: &rung_hook::ClawLook) -> Self {
        let mm = |v: nalgebra::Vector3<f64>| [v.x * 1e3, v.y * 1e3, v.z * 1e3];
        ClawLookOutcome {
            views: look
                .views
                .iter()
                .map(|v| ClawViewOutcome {
                    rise_mm: v.rise_m * 1e3,
                    offset_mm: v.offset.map(mm),
                    rotation_deg: v.rotation.map(|r| r.map(f64::to_degrees).into()),
                    claw_frames: v.claw_frames,
                    rung_frames: v.rung_frames,
                })
                .collect(),
            offset_mm: look.claw_offset().map(mm),
            correction_mm: look.correction_m * 1e3,
        }
    }
}

/// What a trial gave.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrialOutcome {
    /// The trial's seed.
    pub seed: u64,
    /// Whether the judge found a successful hook.
    pub success: bool,
    /// Why not.
    pub failure: Option<Failure>,
    /// The rung the robot went for.
    pub target: Option<TargetTruth>,
    /// The estimate the hook was planned with (odom).
    pub estimate: Option<RungEstimate>,
    /// The start estimate's axis off the true axis, across it (mm): perception alone, before
    /// the base moves (odom = world).
    pub start_centre_error_mm: Option<f64>,
    /// Final diameter estimate minus truth (mm).
    pub diameter_error_mm: Option<f64>,
    /// The final estimate's axis off the true axis, as seen from the robot (believed pose
    /// against true pose), across the axis (mm).
    pub centre_error_mm: Option<f64>,
    /// The faults this trial drew (hidden from the robot).
    pub faults: Option<TrialFaults>,
    /// The camera mounting's correction the robot estimated (deg), when it did.
    pub mounting_correction_deg: Option<f64>,
    /// Gravity as the robot saw it after its mounting estimate, off the truth (deg).
    pub gravity_error_deg: Option<f64>,
    /// Frames in which the rung was seen at the start.
    pub sightings_at_start: usize,
    /// Frames in which the rung was seen during the approach.
    pub sightings_on_approach: usize,
    /// Times the planner found the estimate too uncertain and the robot measured again at rest.
    pub remeasured_at_rest: usize,
    /// The robot's last look at its claw, when it took one.
    #[serde(default)]
    pub claw_look: Option<ClawLookOutcome>,
    /// Where the rung sat in the claw at the end of insertion.
    pub figures: Option<HookFigures>,
    /// Odometry's error at the end (m): believed minus true position.
    pub odometry_error_m: f64,
    /// The true base path (x, y, heading), decimated.
    pub base_true: Vec<[f64; 3]>,
    /// The believed base path (x, y, heading), decimated.
    pub base_odom: Vec<[f64; 3]>,
    /// Wall time per stage.
    pub times: StageTimes,
    /// For failure reports: the start frame, its detection and the last plan.
    #[serde(skip)]
    pub evidence: Option<Evidence>,
}

impl TrialOutcome {
    /// A trial that has not run yet: no success, nothing measured.
    pub fn unfinished(seed: u64) -> Self {
        TrialOutcome {
            seed,
            success: false,
            failure: None,
            target: None,
            estimate: None,
            start_centre_error_mm: None,
            diameter_error_mm: None,
            centre_error_mm: None,
            faults: None,
            mounting_correction_deg: None,
            gravity_error_deg: None,
            sightings_at_start: 0,
            sightings_on_approach: 0,
            remeasured_at_rest: 0,
            claw_look: None,
            figures: None,
            odometry_error_m: 0.0,
            base_true: Vec::new(),
            base_odom: Vec::new(),
            times: StageTimes::default(),
            evidence: None,
        }
    }
}

/// What a failure report shows.
#[derive(Debug, Clone)]
pub struct Evidence {
    /// The first colour frame.
    pub color: ColorImage,
    /// Its detection.
    pub detection: Option<Detection>,
    /// The last plan.
    pub plan: Option<HookPlan>,
    /// The trial's world.
    pub world: TrialWorld,
}

/// The simulated world's side of a trial: the sensor, the true robot, its motion and the judge.
#[derive(Debug, Clone)]
pub struct Simulator {
    /// Start poses, motion errors, faults.
    pub config: TrialConfig,
    /// The simulated RGB-D sensor.
    pub sensor: SensorConfig,
    /// The judge.
    pub judge: Judge,
    /// The true wheels.
    pub wheels: DiffDriveGeometry,
    /// The camera's true optical frame in base_link.
    pub camera_in_base: Isometry3<f64>,
    /// The arm's joint names (joint1..joint6).
    pub joint_names: Vec<String>,
    /// How long after the instant they show the camera's images are stamped when no fault is
    /// drawn (s): what the robot is configured with, so that no fault means none.
    pub nominal_image_delay_s: f64,
    /// The arm as the camera sees it.
    pub body: RobotBody,
}

/// The first frame number of the frames measured at rest after a refusal.
const REST_FRAME_BASE: u64 = 1_000_000;
/// The first frame number of the frames of the last look, at the claw (each view after the
/// previous one's).
const CLAW_FRAME_BASE: u64 = 2_000_000;

impl Simulator {
    /// The simulator of the true robot `model` with `robot`'s frames and its claw's boxes named
    /// as `claw` says.
    pub fn new(
        config: TrialConfig,
        sensor: SensorConfig,
        model: &RobotModel,
        robot: &RobotConfig,
        claw: &rung_plan::ClawConfig,
    ) -> Result<Self, SimError> {
        config.validate()?;
        let judge = Judge::new(model, robot, claw, JudgeCriteria::FACTS)?;
        let zero = model.link_poses(&vec![0.0; model.dof()])?;
        let camera_in_base = zero[model.link_index(&robot.frames.camera_link)?];
        let wheels = DiffDriveGeometry::from_model(model)?;
        let chain = model.chain(&robot.frames.arm_root_link, &robot.frames.tcp_link)?;
        let joint_names = chain.joints().iter().map(|j| j.name.clone()).collect();
        let nominal_image_delay_s = 0.0;
        let body = RobotBody::new(model, judge.arm_links());
        Ok(Simulator { config, sensor, judge, wheels, camera_in_base, joint_names, nominal_image_delay_s, body })
    }

    /// The camera as its driver reports it (the `camera_info` the robot is given).
    pub fn camera(&self) -> CameraModel {
        self.sensor.camera_model()
    }

    /// The world of trial `seed`.
    pub fn world(&self, seed: u64) -> Result<TrialWorld, SimError> {
        TrialWorld::generate(&self.config.ladder_protocol(), &self.camera_in_base, seed, 0)
    }

    /// The world of trial `seed` with every rung `diameter_m` across (to a nanometre: the
    /// diameter is still drawn, from a range that narrow, so every other draw is
    /// [`Simulator::world`]'s): the same ladder, place and distractors, for trying one diameter.
    ///
    /// ```
    /// # let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    /// # let paths = rung_hook::StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    /// # let stack = rung_hook::StackConfig::load(&paths).unwrap();
    /// # let sim = rung_sim::Simulator::new(Default::default(), Default::default(), &stack.robot_model, &stack.robot, &stack.planner.claw).unwrap();
    /// let drawn = sim.world(4).unwrap();
    /// let fixed = sim.world_with_rung_diameter(4, 0.032).unwrap();
    /// assert!(fixed.rungs.iter().all(|r| (r.diameter_m - 0.032).abs() < 1e-8));
    /// assert_eq!(fixed.rungs.len(), drawn.rungs.len());
    /// assert!((fixed.rungs[0].centre - drawn.rungs[0].centre).norm() < 1e-12);
    /// ```
    pub fn world_with_rung_diameter(&self, seed: u64, diameter_m: f64) -> Result<TrialWorld, SimError> {
        let protocol =
            LadderProtocol { rung_diameter_m: (diameter_m, diameter_m + 1e-9), ..self.config.ladder_protocol() };
        TrialWorld::generate(&protocol, &self.camera_in_base, seed, 0)
    }

    /// The robot of trial `seed` at the world's start, arm stowed, without faults.
    pub fn robot(&self, world: &TrialWorld, seed: u64) -> SimRobot {
        SimRobot::new(world.start, self.config.start.arm_rad.clone(), self.config.motion, self.wheels.clone(), seed)
    }

    /// The faults of trial `seed`, as the config's preset draws them. With no stamp delay
    /// drawn the camera's images are as late as the robot is configured to believe.
    pub fn faults(&self, seed: u64) -> TrialFaults {
        let sizes = self.config.faults.sizes();
        let mut faults = TrialFaults::draw(&sizes, self.joint_names.len(), seed);
        if sizes.stamp_delay_s == [0.0, 0.0] {
            faults.stamp_delay_s = self.nominal_image_delay_s;
        }
        faults
    }

    /// The simulator of the robot with `faults` as it truly is built: its arm's links as long
    /// as the faults say (the same simulator when they are as the URDF says).
    pub fn as_built(&self, faults: &TrialFaults) -> Cow<'_, Simulator> {
        if faults.link_length_m.iter().all(|&e| e == 0.0) {
            return Cow::Borrowed(self);
        }
        Cow::Owned(Simulator { judge: self.judge.as_built(&faults.link_length_m), ..self.clone() })
    }

    /// The camera of a robot with `faults`, as it truly is.
    pub fn true_camera(&self, faults: TrialFaults) -> TrueCamera {
        TrueCamera::new(&self.sensor, &self.camera_in_base, faults)
    }

    /// The world traced from the camera of `robot` as it truly stands (its base and its arm).
    pub fn trace(&self, world: &TrialWorld, robot: &SimRobot) -> Result<Trace, SimError> {
        self.trace_from(world, &robot.base_true, &robot.arm_true())
    }

    /// The world traced from the camera of a base truly standing at `base` with the arm's
    /// joints truly at `arm`.
    pub fn trace_from(&self, world: &TrialWorld, base: &rung_robot::Pose2, arm: &[f64]) -> Result<Trace, SimError> {
        let mut scene = self.scene_with_arm(world, base, arm);
        scene.camera_pose = base.isometry() * self.camera_in_base;
        trace(&scene, &self.sensor)
    }

    /// The world's scene with the robot's arm drawn in: the base at `base`, the arm's joints at
    /// `arm` (true).
    pub fn scene_with_arm(&self, world: &TrialWorld, base: &rung_robot::Pose2, arm: &[f64]) -> Scene {
        self.body.drawn_into(&world.ladder.scene, &self.judge.link_poses_at(base, arm))
    }
}

/// Everything a trial needs, built once for many trials: the simulator and the robot's stack.
#[derive(Debug, Clone)]
pub struct TrialRunner {
    /// The world's side.
    pub sim: Simulator,
    /// The robot's side: the stack it runs, built for the camera the simulator reports.
    pub stack: RobotStack,
}

/// A trial under way: the clock of its stages and what the report keeps.
struct Trial<'a> {
    runner: &'a TrialRunner,
    /// The world's side with the arm as this trial's faults build it.
    sim: Cow<'a, Simulator>,
    world: TrialWorld,
    robot: SimRobot,
    camera: TrueCamera,
    seed: u64,
    outcome: TrialOutcome,
    color: Option<ColorImage>,
    /// Frames at rest so far, second looks so far, views of the claw so far, approach frames so
    /// far.
    rest_frames: u64,
    second_looks: u64,
    claw_views: u64,
    approach_frames: u64,
    /// When the trial started, for its time budget.
    started: Instant,
}

impl TrialRunner {
    /// A runner of the simulator's world with the robot's stack set up as `stack` says (its
    /// camera the simulated sensor's `camera_info`, the diameter bias of `config.faults`).
    pub fn new(config: TrialConfig, sensor: SensorConfig, stack: &StackConfig) -> Result<Self, SimError> {
        let sim = Simulator::new(config, sensor, &stack.robot_model, &stack.robot, &stack.planner.claw)?;
        let mut sim = sim;
        sim.nominal_image_delay_s = stack.hook.perception.image_delay_s;
        let mut robot_stack = RobotStack::new(&sim.camera(), stack)?;
        robot_stack.perception.diameter_offset_m = sim.config.faults.diameter_bias_m;
        Ok(TrialRunner { sim, stack: robot_stack })
    }

    /// Runs the trial of `seed`; `keep_evidence` keeps the start frame and plan of a failure.
    pub fn run(&self, seed: u64, keep_evidence: bool) -> Result<TrialOutcome, SimError> {
        let faults = self.sim.faults(seed);
        let world = self.sim.world(seed)?.on_floor_tilted(faults.floor_tilt());
        let robot = self.sim.robot(&world, seed).with_faults(&faults);
        let camera = self.sim.true_camera(faults.clone());
        let mut trial = Trial {
            runner: self,
            sim: self.sim.as_built(&faults),
            world,
            robot,
            camera,
            seed,
            outcome: TrialOutcome::unfinished(seed),
            color: None,
            rest_frames: 0,
            second_looks: 0,
            claw_views: 0,
            approach_frames: 0,
            started: Instant::now(),
        };
        let mut mission = Mission::new(&self.stack, MissionMode::Auto);
        let result = trial.play(&mut mission);
        let record = mission.record();
        let mut outcome = trial.outcome;
        outcome.times.detect_ms = record.times.detect_ms;
        outcome.times.estimate_ms = record.times.estimate_ms;
        outcome.times.plan_ms = record.times.plan_ms;
        outcome.sightings_at_start = record.sightings_at_start;
        outcome.sightings_on_approach = record.sightings_on_approach;
        outcome.remeasured_at_rest = record.second_looks;
        outcome.claw_look = record.claw_look.as_ref().map(ClawLookOutcome::from);
        outcome.faults = Some(faults);
        outcome.mounting_correction_deg = record.mounting.map(|m| m.angle_deg());
        if let Some(m) = record.mounting {
            // Gravity in the true camera against gravity in the camera the robot believes.
            let start = trial.world.start.isometry();
            let truth = (start * trial.camera.camera_in_base).inverse() * -nalgebra::Vector3::z();
            let believed = m.apply(&self.stack.camera_in_odom(&trial.world.start)).inverse() * -nalgebra::Vector3::z();
            outcome.gravity_error_deg = Some(truth.angle(&believed).to_degrees());
        }
        outcome.odometry_error_m = trial.robot.odometry_error_m();
        let log = &trial.robot.log;
        let decimate = |f: fn(&MotionSample) -> [f64; 3]| -> Vec<[f64; 3]> {
            let step = (log.len() / 200).max(1);
            log.iter().step_by(step).chain(log.last()).map(f).collect()
        };
        outcome.base_true = decimate(|s| [s.base_true.x, s.base_true.y, s.base_true.theta]);
        outcome.base_odom = decimate(|s| [s.base_odom.x, s.base_odom.y, s.base_odom.theta]);
        match result {
            Ok(()) => outcome.success = outcome.failure.is_none(),
            Err(failure) => outcome.failure = Some(failure),
        }
        if keep_evidence && !outcome.success {
            outcome.evidence = Some(Evidence {
                color: trial.color.unwrap_or_else(|| ColorImage::new(1, 1)),
                detection: record.first_detection.clone(),
                plan: record.plan.as_deref().cloned(),
                world: trial.world,
            });
        }
        Ok(outcome)
    }
}

/// The world as the camera of `robot` sees it: the scene with the robot's arm in it, traced
/// from where the base truly stood at the instant the image shows.
fn seen(sim: &Simulator, world: &TrialWorld, camera: &TrueCamera, robot: &SimRobot) -> Result<Trace, SimError> {
    let base = shown(camera, robot);
    camera.trace(&sim.scene_with_arm(world, &base, &robot.arm_true()), &base)
}

/// Where the base truly stood at the instant the camera's newest image shows: its stamp (the
/// robot's clock now) less the camera's true delay.
fn shown(camera: &TrueCamera, robot: &SimRobot) -> rung_robot::Pose2 {
    robot.pose_at(robot.clock_s - camera.faults.stamp_delay_s).0
}

/// Frame `index` of `traced` as the robot's driver delivers it: stamped now, with the camera's
/// pose in odom as the robot looks it up (odometry at the stamp less the robot's own idea of
/// the delay, and the URDF's mount).
fn delivered(
    camera: &TrueCamera,
    traced: &Trace,
    stack: &RobotStack,
    robot: &SimRobot,
    seed: u64,
    index: u64,
) -> Arc<RgbdFrame> {
    let Frame { depth, color } = camera.sense(traced, seed, index);
    let stamp_ns = (robot.clock_s * 1e9).round() as i64;
    let looked_up = robot.pose_at(stack.image_instant_ns(stamp_ns) as f64 * 1e-9).1;
    Arc::new(RgbdFrame { depth, color: Some(color), camera_odom: stack.camera_in_odom(&looked_up), stamp_ns })
}

fn failure(reason: FailureReason, detail: impl Into<String>) -> Failure {
    Failure { reason, detail: detail.into() }
}

impl Trial<'_> {
    /// Fails the trial once it has run longer than its budget.
    fn check_budget(&self) -> Result<(), Failure> {
        let budget = self.sim.config.budget.trial_s;
        let took = self.started.elapsed().as_secs_f64();
        if took > budget {
            return Err(failure(
                FailureReason::OverTimeBudget,
                format!("still running after {took:.3} s, over its budget of {budget} s (`budget.trial_s`, --trial-budget-s)"),
            ));
        }
        Ok(())
    }

    fn timed<T>(&mut self, stage: fn(&mut StageTimes) -> &mut f64, f: impl FnOnce(&mut Self) -> T) -> T {
        let t = Instant::now();
        let out = f(self);
        *stage(&mut self.outcome.times) += t.elapsed().as_secs_f64() * 1e3;
        out
    }

    /// The camera's frame `index` from where the robot truly stands, as the robot's driver
    /// delivers it: stamped, with the camera's pose in odom as the robot believes it.
    fn frame(&self, traced: &Trace, index: u64) -> Arc<RgbdFrame> {
        delivered(&self.camera, traced, &self.runner.stack, &self.robot, self.seed, index)
    }

    /// Plays the mission to its end: answers each command as the world would.
    fn play(&mut self, mission: &mut Mission) -> Result<(), Failure> {
        let render_error = |e: SimError| failure(FailureReason::NoRungDetected, format!("render: {e}"));
        mission.handle(Event::Robot(self.robot.snapshot()));
        let mut command = mission.handle(Event::Target(TargetChoice::Detected));
        loop {
            self.check_budget()?;
            self.check_target(mission)?;
            command = match command {
                Some(Command::Measure { frames, look }) => {
                    let traced = self.timed(|t| &mut t.render_ms, |s| seen(&s.sim, &s.world, &s.camera, &s.robot));
                    let traced = traced.map_err(render_error)?;
                    let first = match look {
                        Look::Start => {
                            let f = self.rest_frames;
                            self.rest_frames += frames as u64;
                            f
                        }
                        Look::Again => {
                            let f = REST_FRAME_BASE + self.second_looks * frames as u64;
                            self.second_looks += 1;
                            f
                        }
                        Look::Claw => {
                            let f = CLAW_FRAME_BASE + self.claw_views * frames as u64;
                            self.claw_views += 1;
                            f
                        }
                    };
                    let mut next = None;
                    for k in 0..frames as u64 {
                        self.check_budget()?;
                        let frame = self.timed(|t| &mut t.render_ms, |s| s.frame(&traced, first + k));
                        if self.color.is_none() {
                            self.color = frame.color.clone();
                        }
                        if let Some(c) = mission.handle(Event::Frame(frame)) {
                            next = Some(c);
                            break;
                        }
                    }
                    next
                }
                Some(Command::Drive { plan, motion }) => {
                    let observe: Vec<f64> = match motion {
                        rung_hook::Motion::Approach => {
                            plan.observation_poses.iter().map(|o| o.time_from_start_s).collect()
                        }
                        rung_hook::Motion::Hook => Vec::new(),
                    };
                    let started = Instant::now();
                    let mut render_ms = 0.0;
                    let mut mission_ms = 0.0;
                    let mut render_failed = None;
                    let mut robot = self.robot.clone();
                    let (camera, world, stack, seed) = (&self.camera, &self.world, &self.runner.stack, self.seed);
                    let sim = &self.sim;
                    let first = self.rest_frames + self.approach_frames;
                    let mut taken = 0u64;
                    let (budget, trial_started) = (self.sim.config.budget.trial_s, self.started);
                    robot.drive(&plan.base_path, &observe, |at| {
                        if trial_started.elapsed().as_secs_f64() > budget {
                            // Over budget: the frames are no longer rendered; the check after
                            // the drive fails the trial.
                            return;
                        }
                        let t = Instant::now();
                        let frame = seen(sim, world, camera, at)
                            .map(|traced| delivered(camera, &traced, stack, at, seed, first + taken));
                        render_ms += t.elapsed().as_secs_f64() * 1e3;
                        taken += 1;
                        match frame {
                            Ok(frame) => {
                                let t = Instant::now();
                                mission.handle(Event::Robot(at.snapshot()));
                                mission.handle(Event::Frame(frame));
                                mission_ms += t.elapsed().as_secs_f64() * 1e3;
                            }
                            Err(e) => render_failed = Some(e),
                        }
                    });
                    self.robot = robot;
                    self.approach_frames += taken;
                    // The approach frames were rendered and seen inside the drive: book them as
                    // rendering and as the mission's own stages.
                    self.outcome.times.execute_ms += started.elapsed().as_secs_f64() * 1e3 - render_ms - mission_ms;
                    self.outcome.times.render_ms += render_ms;
                    if let Some(e) = render_failed {
                        return Err(render_error(e));
                    }
                    self.check_budget()?;
                    mission.handle(Event::Robot(self.robot.snapshot()));
                    mission.handle(Event::MotionDone)
                }
                Some(Command::Arm { plan, phase }) => {
                    let Some(timing) = plan.phase(phase) else {
                        return Err(failure(FailureReason::NotDeep, format!("the plan has no {phase} phase")));
                    };
                    let (start, end) = (timing.start_s, timing.end_s);
                    self.timed(|t| &mut t.execute_ms, |s| s.robot.run_arm(&plan.arm, phase, start, end));
                    mission.handle(Event::Robot(self.robot.snapshot()));
                    mission.handle(Event::MotionDone)
                }
                Some(Command::Confirm { .. }) => mission.handle(Event::Confirm),
                Some(Command::Finish) | None => break,
            };
        }
        match mission.ending() {
            Some(Ending::Hooked) => {
                let verdict = self.timed(|t| &mut t.judge_ms, |s| s.sim.judge.judge(&s.robot.log, &s.world));
                self.outcome.figures = verdict.figures;
                verdict.failure.map_or(Ok(()), Err)
            }
            Some(Ending::Refused(refusal)) => Err(match refusal {
                Refusal::NoRungDetected(d) | Refusal::NotMeasured(d) => failure(FailureReason::NoRungDetected, d),
                Refusal::PlanRefused(e) => failure(FailureReason::PlanRefused, e.to_string()),
                Refusal::RungLost(e) => failure(FailureReason::RungLost, e.to_string()),
                Refusal::MotionFailed { .. } => failure(FailureReason::PlanRefused, refusal.to_string()),
            }),
            Some(Ending::Cancelled) | None => {
                Err(failure(FailureReason::PlanRefused, "the mission stopped unfinished"))
            }
        }
    }

    /// Compares the mission's estimates with the truth as they appear: the start estimate
    /// names the target (a distractor ends the trial), the hook's estimate gives the errors.
    fn check_target(&mut self, mission: &Mission) -> Result<(), Failure> {
        let record = mission.record();
        if self.outcome.target.is_none() {
            if let Some(start) = &record.start {
                let e = &start.estimate;
                // The target is the object the estimate lies nearest: a rung however far off the
                // start estimate is (the harsh faults put it 40 mm off), else not a rung at all.
                let (object, gap) = self.world.nearest_object(&e.centre).expect("a ladder has obstacles");
                let named = self.world.rungs.iter().find(|r| object.name == format!("rung {}", r.index));
                let (rung, miss) = match named {
                    Some(r) => (r, r.distance_to_axis(&e.centre)),
                    None => self.world.nearest_rung(&e.centre).expect("a ladder has rungs"),
                };
                self.outcome.target = Some(TargetTruth::of(&self.world, rung, &self.sim.camera_in_base));
                self.outcome.start_centre_error_mm = Some(miss * 1e3);
                if named.is_none() {
                    return Err(failure(
                        FailureReason::WrongTarget,
                        format!(
                            "the target at {:.3} {:.3} {:.3} m lies nearest the {} ({:.0} mm from it; the nearest rung's axis {:.0} mm): not a rung",
                            e.centre.x,
                            e.centre.y,
                            e.centre.z,
                            object.name,
                            gap * 1e3,
                            miss * 1e3
                        ),
                    ));
                }
            }
        }
        if let (Some(e), Some(target)) = (&record.hook_estimate, &self.outcome.target) {
            // Checked before the robot executes the command that came with it: the robot stands
            // where the hook was planned from.
            if self.outcome.estimate.as_ref() != Some(e) {
                let rung = &self.world.rungs[target.index];
                self.outcome.estimate = Some(e.clone());
                self.outcome.diameter_error_mm = Some((e.diameter_m - rung.diameter_m) * 1e3);
                // The estimate as the robot sees it against the truth as its true pose sees it.
                let believed = self.robot.base_odom.isometry().inverse_transform_point(&e.centre);
                let actual = self.robot.base_true.isometry().inverse_transform_point(&rung.centre);
                let axis = self.robot.base_true.isometry().inverse_transform_vector(&rung.axis);
                let d = believed - actual;
                self.outcome.centre_error_mm = Some((d - axis * axis.dot(&d)).norm() * 1e3);
            }
        }
        Ok(())
    }
}
