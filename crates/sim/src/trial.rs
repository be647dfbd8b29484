//! One autonomous ladder hooking trial, as the paper's robot trial: the robot starts about 1 m in
//! front of a ladder, detects the rungs, measures the target from where it stands, plans, drives
//! while the camera measures it again, re-plans from where odometry says it is, inserts and
//! lifts; the judge decides against the true geometry.
//!
//! Trial `k` of `rung trials --seed S` is trial 0 of `--seed S+k`: every failure reproduces
//! alone with `rung trials --seed S+k --count 1`.

use std::path::Path;
use std::time::Instant;

use nalgebra::{Isometry3, Point3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rung_detect::Detection;
use rung_plan::{HookPlan, HookPlanner, PlanRequest, PlannerConfig, RungEstimate};
use rung_rgbd::ColorImage;
use rung_robot::{DiffDriveGeometry, RobotConfig, RobotModel};
use serde::{Deserialize, Serialize};

use crate::execute::{execute, MotionConfig, MotionSample, RobotState, Through};
use crate::judge::{Failure, FailureReason, HookFigures, Judge};
use crate::perception::{
    camera_in_odom, candidate_obstacles, occupancy_obstacles, OccupancySettings, Perception, PerceptionConfig,
    SeenFrame, Sighting,
};
use crate::{trace, Frame, LadderProtocol, SensorConfig, TrialWorld};

/// Where trials start and what varies (`config/trials.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialConfig {
    pub start: StartConfig,
    pub perception: PerceptionConfig,
    pub occupancy: OccupancySettings,
    pub motion: MotionConfig,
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
    /// assert!(err.contains("start"), "{err}");
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let config: TrialConfig =
            toml::from_str(text).map_err(|e| e.to_string().split_whitespace().collect::<Vec<_>>().join(" "))?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and checks a config file; the error names the file.
    pub fn from_file(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Self::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Checks every value; the error names the field.
    ///
    /// ```
    /// let mut config = rung_sim::TrialConfig::default();
    /// config.perception.frames_on_refusal = 500;
    /// assert!(config.validate().unwrap_err().contains("perception.frames_on_refusal"));
    /// ```
    pub fn validate(&self) -> Result<(), String> {
        let s = &self.start;
        if !(s.distance_m.is_finite() && (0.5..=5.0).contains(&s.distance_m)) {
            return Err(format!("`start.distance_m` = {}: give 0.5 to 5 m", s.distance_m));
        }
        if !(s.lateral_m.is_finite() && (0.0..=2.0).contains(&s.lateral_m)) {
            return Err(format!("`start.lateral_m` = {}: give 0 to 2 m", s.lateral_m));
        }
        if !(s.heading_deg.is_finite() && (0.0..=45.0).contains(&s.heading_deg)) {
            return Err(format!("`start.heading_deg` = {}: give 0 to 45 deg", s.heading_deg));
        }
        if !(s.distractor_clearance_m.is_finite() && (0.0..=3.0).contains(&s.distractor_clearance_m)) {
            return Err(format!("`start.distractor_clearance_m` = {}: give 0 to 3 m", s.distractor_clearance_m));
        }
        if s.arm_rad.len() != 6 || !s.arm_rad.iter().all(|q| q.is_finite()) {
            return Err(format!("`start.arm_rad` has {} values: give 6 finite joint angles", s.arm_rad.len()));
        }
        self.perception.validate()?;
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
    /// Both plans.
    pub plan_ms: f64,
    /// Simulated execution.
    pub execute_ms: f64,
    /// The judge.
    pub judge_ms: f64,
}

/// The true rung the robot went for (the one nearest its first estimate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetTruth {
    pub index: usize,
    pub diameter_mm: f64,
    /// Height of its axis above the floor (m).
    pub height_m: f64,
    /// Camera to its centre at the start (m).
    pub start_range_m: f64,
}

/// What a trial gave.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrialOutcome {
    pub seed: u64,
    pub success: bool,
    pub failure: Option<Failure>,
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
    /// Frames in which the rung was seen: at the start and during the approach.
    pub sightings_at_start: usize,
    pub sightings_on_approach: usize,
    /// Times the planner found the estimate too uncertain and the robot measured again at rest.
    pub remeasured_at_rest: usize,
    /// Where the rung sat in the claw at the end of insertion.
    pub figures: Option<HookFigures>,
    /// Odometry's error at the end (m): believed minus true position.
    pub odometry_error_m: f64,
    /// The true and believed base paths (x, y, heading), decimated.
    pub base_true: Vec<[f64; 3]>,
    pub base_odom: Vec<[f64; 3]>,
    pub times: StageTimes,
    /// For failure reports: the start frame, its detection and the last plan.
    #[serde(skip)]
    pub evidence: Option<Evidence>,
}

/// What a failure report shows.
#[derive(Debug, Clone)]
pub struct Evidence {
    pub color: ColorImage,
    pub detection: Option<Detection>,
    pub plan: Option<HookPlan>,
    pub world: TrialWorld,
}

/// Everything a trial needs, built once for many trials.
#[derive(Debug, Clone)]
pub struct TrialRunner {
    pub config: TrialConfig,
    pub sensor: SensorConfig,
    pub perception: Perception,
    pub planner: HookPlanner,
    pub judge: Judge,
    pub wheels: DiffDriveGeometry,
    pub camera_in_base: Isometry3<f64>,
}

/// The outcome while a trial runs, with its stage clock.
struct Record {
    outcome: TrialOutcome,
}

/// The first frame number of the frames measured at rest after a refusal.
const REST_FRAME_BASE: u64 = 1_000_000;

impl Record {
    fn time<T>(&mut self, stage: fn(&mut StageTimes) -> &mut f64, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        *stage(&mut self.outcome.times) += t.elapsed().as_secs_f64() * 1e3;
        out
    }
}

impl TrialRunner {
    /// A runner for the robot `model` with `robot` and the planner's `planner_config`; the
    /// camera is the sensor's at the URDF's optical frame.
    pub fn new(
        config: TrialConfig,
        sensor: SensorConfig,
        perception: Perception,
        model: &RobotModel,
        robot: &RobotConfig,
        planner_config: PlannerConfig,
    ) -> Result<Self, String> {
        config.validate()?;
        let planner = HookPlanner::new(model, robot, planner_config.clone()).map_err(|e| e.to_string())?;
        let judge = Judge::new(model, robot, &planner_config)?;
        let zero = model.link_poses(&vec![0.0; model.dof()]).map_err(|e| e.to_string())?;
        let camera_in_base = zero[model.link_index(&robot.frames.camera_link).map_err(|e| e.to_string())?];
        let wheels = DiffDriveGeometry::from_model(model).map_err(|e| e.to_string())?;
        Ok(TrialRunner { config, sensor, perception, planner, judge, wheels, camera_in_base })
    }

    /// A runner with every setting at the repository config files' built-in defaults (trials,
    /// sensor, estimator with the camera model alone, detection, planner) for the robot `model`
    /// configured as `robot`.
    pub fn with_defaults(model: &RobotModel, robot: &RobotConfig) -> Result<Self, String> {
        let config = TrialConfig::default();
        let sensor = SensorConfig::default();
        let estimator = rung_cylinder::EstimatorConfig::default();
        let perception = Perception::new(
            &sensor.camera_model(),
            rung_detect::DetectionConfig::default(),
            &estimator,
            estimator.intrinsics_model(),
            config.perception,
        )
        .map_err(|e| e.to_string())?;
        TrialRunner::new(config, sensor, perception, model, robot, PlannerConfig::default())
    }

    /// Runs the trial of `seed`; `keep_evidence` keeps the start frame and plan of a failure.
    pub fn run(&self, seed: u64, keep_evidence: bool) -> Result<TrialOutcome, String> {
        let world = TrialWorld::generate(&self.config.ladder_protocol(), &self.camera_in_base, seed, 0)
            .map_err(|e| e.to_string())?;
        let mut record = Record {
            outcome: TrialOutcome {
                seed,
                success: false,
                failure: None,
                target: None,
                estimate: None,
                start_centre_error_mm: None,
                diameter_error_mm: None,
                centre_error_mm: None,
                sightings_at_start: 0,
                sightings_on_approach: 0,
                remeasured_at_rest: 0,
                figures: None,
                odometry_error_m: 0.0,
                base_true: Vec::new(),
                base_odom: Vec::new(),
                times: StageTimes::default(),
                evidence: None,
            },
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_7a1a);
        let mut state = RobotState::new(world.start, self.config.start.arm_rad.clone(), &self.config.motion, &mut rng);
        let mut evidence = Evidence { color: ColorImage::new(1, 1), detection: None, plan: None, world: world.clone() };
        let result = self.attempt(&world, &mut state, &mut rng, &mut record, &mut evidence, seed);
        let mut outcome = record.outcome;
        outcome.odometry_error_m = (state.base_odom.x - state.base_true.x).hypot(state.base_odom.y - state.base_true.y);
        match result {
            Ok(()) => outcome.success = outcome.failure.is_none(),
            Err(failure) => outcome.failure = Some(failure),
        }
        if keep_evidence && !outcome.success {
            outcome.evidence = Some(evidence);
        }
        Ok(outcome)
    }

    /// What the planner knows of the world from one frame seen from `camera_odom`: the
    /// `candidates` other than the one at `target` as cylinders, the rest of the readings as
    /// occupied cubes (those near any candidate left to its cylinder).
    pub fn planner_obstacles(
        &self,
        depth: &rung_rgbd::DepthImage,
        camera_odom: &Isometry3<f64>,
        candidates: &[rung_detect::Candidate],
        target: &Point3<f64>,
    ) -> Vec<rung_robot::Obstacle> {
        let mut out = candidate_obstacles(candidates, camera_odom, Some(target));
        let all = candidate_obstacles(candidates, camera_odom, None);
        out.extend(occupancy_obstacles(
            depth,
            &self.perception.detector.camera,
            camera_odom,
            &all,
            &self.config.occupancy,
        ));
        out
    }

    /// The world traced from `camera` (the optical frame in the world).
    fn trace_at(&self, world: &TrialWorld, camera: Isometry3<f64>) -> Result<crate::Trace, Failure> {
        let mut scene = world.ladder.scene.clone();
        scene.camera_pose = camera;
        trace(&scene, &self.sensor)
            .map_err(|e| Failure { reason: FailureReason::NoRungDetected, detail: format!("render: {e}") })
    }

    fn attempt(
        &self,
        world: &TrialWorld,
        state: &mut RobotState,
        rng: &mut ChaCha8Rng,
        record: &mut Record,
        evidence: &mut Evidence,
        seed: u64,
    ) -> Result<(), Failure> {
        let p = &self.perception;
        let cfg = &self.config.perception;
        // At the start: the robot at rest measures the rung in a few frames.
        let camera_true = world.start.isometry() * self.camera_in_base;
        let camera_odom = camera_in_odom(&state.base_odom, &self.camera_in_base);
        let traced = record.time(|t| &mut t.render_ms, || self.trace_at(world, camera_true))?;
        let frames: Vec<Frame> = record
            .time(|t| &mut t.render_ms, || (0..cfg.frames_at_start as u64).map(|k| traced.sense(seed, k)).collect());
        evidence.color = frames[0].color.clone();
        let mut sightings: Vec<(usize, Sighting)> = Vec::new();
        let mut first_detection = None;
        let mut known: Option<Point3<f64>> = None;
        for (k, frame) in frames.iter().enumerate() {
            let seen = SeenFrame { depth: &frame.depth, color: &frame.color, camera_odom };
            let (found, sighting) =
                record.time(|t| &mut t.detect_ms, || p.sight(&seen, known.as_ref())).map_err(|e| Failure {
                    reason: FailureReason::NoRungDetected,
                    detail: format!("start frame {k}: {e}"),
                })?;
            if let Some(s) = sighting {
                known.get_or_insert(s.centre_odom);
                sightings.push((k, s));
            }
            if first_detection.is_none() {
                first_detection = Some(found);
            }
        }
        evidence.detection = first_detection.clone();
        let Some(first_seen) = known else {
            return Err(Failure {
                reason: FailureReason::NoRungDetected,
                detail: format!("no rung found in {} frames from the start pose", frames.len()),
            });
        };
        record.outcome.sightings_at_start = sightings.len();
        let start_frames: Vec<SeenFrame> =
            frames.iter().map(|f| SeenFrame { depth: &f.depth, color: &f.color, camera_odom }).collect();
        let pairs: Vec<(&SeenFrame, &Sighting)> = sightings.iter().map(|(k, s)| (&start_frames[*k], s)).collect();
        let initial = record.time(|t| &mut t.estimate_ms, || p.estimate(&pairs)).ok_or_else(|| Failure {
            reason: FailureReason::NoRungDetected,
            detail: "the diameter could not be measured in any start frame".into(),
        })?;
        // The truth behind the estimate: the rung nearest it, if it is one.
        let (rung, miss) = world.nearest_rung(&initial.estimate.centre).expect("a ladder has rungs");
        record.outcome.target = Some(TargetTruth {
            index: rung.index,
            diameter_mm: rung.diameter_m * 1e3,
            height_m: rung.centre.z,
            start_range_m: (camera_true.inverse_transform_point(&rung.centre)).coords.norm(),
        });
        record.outcome.start_centre_error_mm = Some(rung.distance_to_axis(&initial.estimate.centre) * 1e3);
        if miss > 0.03 {
            return Err(Failure {
                reason: FailureReason::WrongTarget,
                detail: format!(
                    "the target at {:.3} {:.3} {:.3} m lies {:.0} mm from the nearest rung: a distractor",
                    initial.estimate.centre.x,
                    initial.estimate.centre.y,
                    initial.estimate.centre.z,
                    miss * 1e3
                ),
            });
        }
        let seen_candidates = first_detection.as_ref().map_or(&[][..], |d| &d.candidates[..]);
        let obstacles = self.planner_obstacles(&frames[0].depth, &camera_odom, seen_candidates, &first_seen);
        // The first plan, executed up to the base goal while the camera re-measures.
        let plan_for = |estimate: &RungEstimate, state: &RobotState, record: &mut Record| {
            record.time(
                |t| &mut t.plan_ms,
                || {
                    self.planner.plan(&PlanRequest {
                        estimate: estimate.clone(),
                        base: state.base_odom,
                        arm: state.arm_encoders.clone(),
                        obstacles: obstacles.clone(),
                    })
                },
            )
        };
        let refused = |e: rung_plan::PlanError| Failure { reason: FailureReason::PlanRefused, detail: e.to_string() };
        // A plan refused as too uncertain: the robot, at rest where it stands, measures the rung
        // in more frames, fuses them into `estimate` (never below the floors) and plans once more.
        let plan_or_remeasure = |estimate: &mut RungEstimate, state: &RobotState, record: &mut Record| {
            let refusal = match plan_for(estimate, state, record) {
                Err(e @ rung_plan::PlanError::TooUncertain { .. }) if cfg.frames_on_refusal > 0 => e,
                other => return other,
            };
            let camera_true = state.base_true.isometry() * self.camera_in_base;
            let camera_odom = camera_in_odom(&state.base_odom, &self.camera_in_base);
            let Ok(traced) = record.time(|t| &mut t.render_ms, || self.trace_at(world, camera_true)) else {
                return Err(refusal);
            };
            // Frame numbers of their own (the start's count up from 0, the approach's follow).
            let first = REST_FRAME_BASE + (record.outcome.remeasured_at_rest * cfg.frames_on_refusal) as u64;
            let frames: Vec<Frame> = record.time(
                |t| &mut t.render_ms,
                || (0..cfg.frames_on_refusal as u64).map(|k| traced.sense(seed, first + k)).collect(),
            );
            record.outcome.remeasured_at_rest += 1;
            let seen: Vec<SeenFrame> =
                frames.iter().map(|f| SeenFrame { depth: &f.depth, color: &f.color, camera_odom }).collect();
            let known = estimate.centre;
            let sightings: Vec<(usize, Sighting)> = (0..seen.len())
                .filter_map(|k| match record.time(|t| &mut t.detect_ms, || p.sight(&seen[k], Some(&known))) {
                    Ok((_, Some(s))) => Some((k, s)),
                    _ => None,
                })
                .collect();
            let pairs: Vec<(&SeenFrame, &Sighting)> = sightings.iter().map(|(k, s)| (&seen[*k], s)).collect();
            let Some(fresh) = record.time(|t| &mut t.estimate_ms, || p.estimate(&pairs)) else {
                return Err(refusal);
            };
            // The floors are accuracies that looking again does not average away (the detector's
            // centre error shared by frames of one pose, the estimator's measured accuracy).
            let mut fused = RungEstimate::fuse(&[estimate.clone(), fresh.estimate])?;
            fused.centre_std_m = fused.centre_std_m.max(cfg.centre_std_floor_m);
            fused.diameter_std_m = fused.diameter_std_m.max(cfg.diameter_std_floor_m);
            *estimate = fused;
            plan_for(estimate, state, record)
        };
        let mut start_estimate = initial.estimate.clone();
        let approach_plan = plan_or_remeasure(&mut start_estimate, state, record).map_err(refused)?;
        evidence.plan = Some(approach_plan.clone());
        let mut approach_frames: Vec<(Frame, Isometry3<f64>, f64)> = Vec::new();
        let mut render_error = None;
        let mut render_ms = 0.0;
        let t_exec = Instant::now();
        let mut log: Vec<MotionSample> =
            execute(&approach_plan, Through::BasePath, state, &self.config.motion, &self.wheels, rng, |s| {
                let camera_true = s.base_true.isometry() * self.camera_in_base;
                let camera_odom = camera_in_odom(&s.base_odom, &self.camera_in_base);
                let frame_index = (cfg.frames_at_start + approach_frames.len()) as u64;
                let t = Instant::now();
                let rendered = self.trace_at(world, camera_true).map(|t| t.sense(seed, frame_index));
                render_ms += t.elapsed().as_secs_f64() * 1e3;
                match rendered {
                    Ok(f) => approach_frames.push((f, camera_odom, s.travelled_m)),
                    Err(e) => render_error = Some(e),
                }
            });
        let exec_ms = t_exec.elapsed().as_secs_f64() * 1e3;
        if let Some(e) = render_error {
            return Err(e);
        }
        // The approach frames were rendered inside the execution: book them as rendering.
        record.outcome.times.execute_ms += exec_ms - render_ms;
        record.outcome.times.render_ms += render_ms;
        let mut approach_sightings = Vec::new();
        for (k, (frame, camera_odom, travelled)) in approach_frames.iter().enumerate() {
            let seen = SeenFrame { depth: &frame.depth, color: &frame.color, camera_odom: *camera_odom };
            let known = start_estimate.centre;
            if let Ok((_, Some(s))) = record.time(|t| &mut t.detect_ms, || p.sight(&seen, Some(&known))) {
                approach_sightings.push((k, s, *travelled));
            }
        }
        record.outcome.sightings_on_approach = approach_sightings.len();
        let carried = p.carried(&start_estimate, state.travelled_m);
        let mut final_estimate = if approach_sightings.is_empty() {
            carried
        } else {
            let seen: Vec<SeenFrame> = approach_frames
                .iter()
                .map(|(f, c, _)| SeenFrame { depth: &f.depth, color: &f.color, camera_odom: *c })
                .collect();
            let pairs: Vec<(&SeenFrame, &Sighting)> =
                approach_sightings.iter().map(|(k, s, _)| (&seen[*k], s)).collect();
            let last_seen_at = approach_sightings.iter().map(|(_, _, t)| *t).fold(0.0, f64::max);
            match record.time(|t| &mut t.estimate_ms, || p.estimate(&pairs)) {
                Some(m) => {
                    let fresh = p.carried(&m.estimate, state.travelled_m - last_seen_at);
                    RungEstimate::fuse(&[carried, fresh]).map_err(refused)?
                }
                None => carried,
            }
        };
        // The hook, planned from where odometry says the robot stands.
        let hook_plan = plan_or_remeasure(&mut final_estimate, state, record);
        record.outcome.estimate = Some(final_estimate.clone());
        record.outcome.diameter_error_mm = Some((final_estimate.diameter_m - rung.diameter_m) * 1e3);
        // The estimate as the robot sees it against the truth as its true pose sees it.
        let believed = state.base_odom.isometry().inverse_transform_point(&final_estimate.centre);
        let actual = state.base_true.isometry().inverse_transform_point(&rung.centre);
        let axis = state.base_true.isometry().inverse_transform_vector(&rung.axis);
        let d = believed - actual;
        record.outcome.centre_error_mm = Some((d - axis * axis.dot(&d)).norm() * 1e3);
        let hook_plan = hook_plan.map_err(refused)?;
        evidence.plan = Some(hook_plan.clone());
        let t_exec = Instant::now();
        let offset = log.last().map_or(0.0, |s| s.t_s);
        let hook_log = execute(&hook_plan, Through::Lift, state, &self.config.motion, &self.wheels, rng, |_| {});
        log.extend(hook_log.into_iter().map(|mut s| {
            s.t_s += offset;
            s
        }));
        record.outcome.times.execute_ms += t_exec.elapsed().as_secs_f64() * 1e3;
        let decimate = |f: fn(&MotionSample) -> [f64; 3]| -> Vec<[f64; 3]> {
            let step = (log.len() / 200).max(1);
            log.iter().step_by(step).chain(log.last()).map(f).collect()
        };
        record.outcome.base_true = decimate(|s| [s.base_true.x, s.base_true.y, s.base_true.theta]);
        record.outcome.base_odom = decimate(|s| [s.base_odom.x, s.base_odom.y, s.base_odom.theta]);
        let verdict = record.time(|t| &mut t.judge_ms, || self.judge.judge(&log, world));
        record.outcome.figures = verdict.figures;
        match verdict.failure {
            Some(f) => Err(f),
            None => Ok(()),
        }
    }
}
