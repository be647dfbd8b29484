//! The hooking mission as a state machine: events in (frames with their camera pose, the
//! robot's state, a finished motion, the operator's target, confirmation or cancel), commands
//! out (measure N frames at rest, show a plan for confirmation, drive, run an arm phase,
//! finish). The same mission runs in the simulated trials and on the robot over ROS.
//!
//! The course of a hook, as the paper's robot trial with what the trials showed it needs:
//!
//! 1. **Measure at rest**: `frames_at_start` frames; the rung is the detector's target (auto)
//!    or the one the operator pointed at (assist); the diameter is fused over the frames
//!    (eq. 3), the centre averaged; the depth of the first frame becomes the planner's
//!    obstacles.
//! 2. **Plan the approach**. A plan refused as too uncertain makes the robot **look again**:
//!    `frames_on_refusal` more frames at rest, fused in (never below the accuracy floors),
//!    then it plans once more.
//! 3. **Drive** to the base goal with the arm stowed; at the plan's observation poses the
//!    camera **measures the rung again**.
//! 4. **Re-plan** from where odometry says the robot stands, with the approach measurements
//!    fused with the start estimate carried over the drive (odometry's drift added); a second
//!    look again if too uncertain.
//! 5. **Hook**: any base correction; the last look, with the claw held above its insert pose
//!    where the camera sees it over the rung (`[claw_look]`); then the arm to pre-insert,
//!    insertion, lift.
//!
//! In assist mode the operator's confirmation gates each motion: the approach and the hook.
//!
//! ```
//! use rung_hook::{Command, Event, Mission, MissionMode, RobotStack, StackConfig, StackPaths, TargetChoice};
//! let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
//! let paths = StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
//! let camera = rung_rgbd::CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
//! let stack = RobotStack::new(&camera, &StackConfig::load(&paths).unwrap()).unwrap();
//! let mut mission = Mission::new(&stack, MissionMode::Auto);
//! // Told to hook the detected rung, the mission asks for frames at rest.
//! let command = mission.handle(Event::Target(TargetChoice::Detected));
//! assert!(matches!(command, Some(Command::Measure { frames: 5, .. })));
//! mission.handle(Event::Cancel);
//! assert!(mission.is_finished());
//! ```

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use rung_detect::Detection;
use rung_plan::{HookPlan, Phase, PlanError, PlanRequest, RungEstimate};
use rung_robot::Obstacle;

use crate::{
    estimate_mounting, register_claw, ClawPart, Measured, MountingEstimate, RgbdFrame, RobotSnapshot, RobotStack,
    Sighting,
};

/// Who chooses the rung and whether each motion waits for a confirmation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionMode {
    /// The robot detects, measures and hooks on its own.
    Auto,
    /// An operator points at the rung and confirms each motion (the approach, the hook).
    Assist,
}

/// Which rung to hook.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TargetChoice {
    /// The detector's target (the reachable rung nearest `target_height_m`).
    Detected,
    /// The rung at this pixel (column, row) of the frames at rest: the operator's click.
    Pixel(f64, f64),
}

/// What the mission is told.
#[derive(Debug, Clone)]
pub enum Event {
    /// The robot's state (odometry, arm encoders, wheel travel).
    Robot(RobotSnapshot),
    /// A camera frame, with the camera's pose in odom at its stamp.
    Frame(Arc<RgbdFrame>),
    /// Hook this rung: starts the mission (or, before any motion, starts it again).
    Target(TargetChoice),
    /// The motion commanded last (a drive or an arm phase) is complete.
    MotionDone,
    /// The robot could not complete the motion commanded last.
    MotionFailed(String),
    /// The operator confirms the plan shown (assist mode).
    Confirm,
    /// Stop now.
    Cancel,
}

/// Why the mission measures at rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Look {
    /// The first measurement of the rung.
    Start,
    /// The planner found the estimate too uncertain: a second look before planning again.
    Again,
    /// The claw held above the rung, both in view: the last look before the hook.
    Claw,
}

/// Which motion a plan is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// The drive to the base goal, measuring the rung on the way.
    Approach,
    /// The hook from where the robot stands: any base correction, pre-insert, insertion, lift.
    Hook,
}

/// What the mission asks of the robot. A new command replaces the previous one.
#[derive(Debug, Clone)]
pub enum Command {
    /// Hold still and send `frames` frames (more are ignored).
    Measure {
        /// How many.
        frames: usize,
        /// Why.
        look: Look,
    },
    /// Show `plan` (assist mode) and wait for [`Event::Confirm`] before `motion`.
    Confirm {
        /// The plan to show.
        plan: Arc<HookPlan>,
        /// What it moves.
        motion: Motion,
    },
    /// Drive `plan`'s base path with the arm held, then report [`Event::MotionDone`]; on the
    /// approach keep sending frames (the mission keeps those at the plan's observation poses).
    Drive {
        /// The plan whose base path to follow.
        plan: Arc<HookPlan>,
        /// Which motion this drive is.
        motion: Motion,
    },
    /// Run `phase` of `plan`'s arm trajectory, then report [`Event::MotionDone`].
    Arm {
        /// The plan.
        plan: Arc<HookPlan>,
        /// The arm phase.
        phase: Phase,
    },
    /// Stop the base and cancel any arm goal: the mission has ended ([`Mission::ending`]).
    Finish,
}

/// Why the robot gave up.
#[derive(Debug)]
pub enum Refusal {
    /// No rung was found in the frames at rest.
    NoRungDetected(String),
    /// The rung was found but its diameter could not be measured.
    NotMeasured(String),
    /// The planner refused the estimate.
    PlanRefused(PlanError),
    /// The rung was not seen on the approach and the estimate carried over the drive is too
    /// uncertain to hook.
    RungLost(PlanError),
    /// The robot could not execute a motion.
    MotionFailed {
        /// What it was doing.
        doing: String,
        /// What the robot reported.
        detail: String,
    },
}

impl Refusal {
    /// A short kebab-case name of the kind of refusal, for reports and logs.
    pub fn name(&self) -> &'static str {
        match self {
            Refusal::NoRungDetected(_) => "no-rung-detected",
            Refusal::NotMeasured(_) => "not-measured",
            Refusal::PlanRefused(_) => "plan-refused",
            Refusal::RungLost(_) => "rung-lost",
            Refusal::MotionFailed { .. } => "motion-failed",
        }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::NoRungDetected(d) | Refusal::NotMeasured(d) => f.write_str(d),
            Refusal::PlanRefused(e) => write!(f, "no hook plan: {e}"),
            Refusal::RungLost(e) => write!(f, "the rung was not seen on the approach: {e}"),
            Refusal::MotionFailed { doing, detail } => write!(f, "{doing} failed: {detail}"),
        }
    }
}

/// How a mission ended.
#[derive(Debug)]
pub enum Ending {
    /// The lift was executed: the claw holds the rung, as far as the robot can tell.
    Hooked,
    /// The robot gave up, and why.
    Refused(Refusal),
    /// Cancelled by the operator or the robot.
    Cancelled,
}

/// Wall time the mission spent on each of its stages (ms).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MissionTimes {
    /// Rung detection in every frame it looked at.
    pub detect_ms: f64,
    /// Diameter fusion.
    pub estimate_ms: f64,
    /// Planning.
    pub plan_ms: f64,
}

/// What the mission saw and decided, for reports and logs.
#[derive(Debug, Clone, Default)]
pub struct MissionRecord {
    /// The detection in the first frame at rest.
    pub first_detection: Option<Detection>,
    /// The first measurement of the rung, at rest.
    pub start: Option<Measured>,
    /// The estimate the hook was planned with (after the approach).
    pub hook_estimate: Option<RungEstimate>,
    /// Frames in which the rung was seen at the start.
    pub sightings_at_start: usize,
    /// Frames taken on the approach, and those in which the rung was seen.
    pub approach_frames: usize,
    /// Of those, the ones that saw the rung.
    pub sightings_on_approach: usize,
    /// Times the planner found the estimate too uncertain and the robot looked again at rest.
    pub second_looks: usize,
    /// The last plan made.
    pub plan: Option<Arc<HookPlan>>,
    /// The camera's mounting as estimated from the first frames at rest.
    pub mounting: Option<MountingEstimate>,
    /// The last look at the claw beside the rung, when it was taken.
    pub claw_look: Option<ClawLook>,
    /// Time per stage.
    pub times: MissionTimes,
}

/// One view of the claw held above the rung, in the last look.
#[derive(Debug, Clone, PartialEq)]
pub struct ClawView {
    /// How high above its pre-insert pose the claw was held (m).
    pub rise_m: f64,
    /// The claw's mean offset from where the arm's model puts it (odom, m), at the rung beside
    /// it, when registered.
    pub offset: Option<Vector3<f64>>,
    /// The claw's mean rotation from where the arm's model puts it (odom, axis times angle,
    /// rad), when registered.
    pub rotation: Option<Vector3<f64>>,
    /// Frames in which the claw was registered.
    pub claw_frames: usize,
    /// Frames in which the rung was seen beside it.
    pub rung_frames: usize,
}

/// What the last look at the claw beside the rung found.
#[derive(Debug, Clone, PartialEq)]
pub struct ClawLook {
    /// The views taken, lowest first: the claw is raised to the next height up when it is not
    /// registered.
    pub views: Vec<ClawView>,
    /// How far the look moved the rung across its axis (m).
    pub correction_m: f64,
    /// Why the claw was not registered, when no view registered it (the last frame's reason).
    pub failure: Option<String>,
}

impl ClawLook {
    /// The claw's offset from where the arm's model puts it (odom, m), at the rung beside it,
    /// from the view that registered it; `None` when none did.
    pub fn claw_offset(&self) -> Option<Vector3<f64>> {
        self.views.iter().find_map(|v| v.offset)
    }

    /// Frames in which the claw was registered, over every view.
    pub fn claw_frames(&self) -> usize {
        self.views.iter().map(|v| v.claw_frames).sum()
    }

    /// Frames in which the rung was seen beside it, over every view.
    pub fn rung_frames(&self) -> usize {
        self.views.iter().map(|v| v.rung_frames).sum()
    }
}

/// The last look while it is being taken: the views so far and the rung seen in them.
#[derive(Debug, Clone, Default)]
struct ClawLookProgress {
    /// The height of the view being moved to or measured (m).
    rise_m: f64,
    views: Vec<ClawView>,
    rungs: Vec<Point3<f64>>,
    failure: Option<String>,
}

/// The mission's stage.
#[derive(Debug)]
enum Stage {
    /// Waiting for a target.
    Idle,
    /// Measuring at rest.
    Measuring { look: Look, wanted: usize, frames: Vec<Arc<RgbdFrame>> },
    /// The measurement is done; planning waits for the robot's state.
    AwaitingState,
    /// A plan shown, waiting for the operator.
    Confirming { plan: Arc<HookPlan>, motion: Motion },
    /// Driving a plan's base path.
    Driving { plan: Arc<HookPlan>, motion: Motion, taken: Vec<bool> },
    /// Running an arm phase.
    Arm { plan: Arc<HookPlan>, phase: Phase },
    /// Raising the claw above the rung for a view of the last look: up in front of the rung
    /// (`ToPreInsert`), then level over it (`Insertion`).
    ToView { plan: Arc<HookPlan>, phase: Phase },
    /// Over.
    Finished(Ending),
}

/// A frame of the approach in which the rung was seen, and the wheel travel when it was taken.
#[derive(Debug, Clone)]
struct ApproachSighting {
    frame: Arc<RgbdFrame>,
    sighting: Sighting,
    travelled_m: f64,
}

/// One hooking mission of the robot.
#[derive(Debug)]
pub struct Mission<'a> {
    stack: &'a RobotStack,
    mode: MissionMode,
    target: TargetChoice,
    stage: Stage,
    robot: Option<RobotSnapshot>,
    /// The current estimate (odom) and the motion it is to be planned for next.
    estimate: Option<RungEstimate>,
    next: Motion,
    obstacles: Vec<Obstacle>,
    looked_again: [bool; 2],
    approach: Vec<ApproachSighting>,
    /// The camera's mounting as the robot knows it: applied to every frame's camera pose.
    mount: MountingEstimate,
    claw_look: ClawLookProgress,
    record: MissionRecord,
}

fn leg(motion: Motion) -> usize {
    match motion {
        Motion::Approach => 0,
        Motion::Hook => 1,
    }
}

impl<'a> Mission<'a> {
    /// A mission of `stack`'s robot, idle until [`Event::Target`].
    pub fn new(stack: &'a RobotStack, mode: MissionMode) -> Self {
        Mission {
            stack,
            mode,
            target: TargetChoice::Detected,
            stage: Stage::Idle,
            robot: None,
            estimate: None,
            next: Motion::Approach,
            obstacles: Vec::new(),
            looked_again: [false; 2],
            approach: Vec::new(),
            mount: MountingEstimate::NONE,
            claw_look: ClawLookProgress::default(),
            record: MissionRecord::default(),
        }
    }

    /// What the mission saw and decided so far.
    pub fn record(&self) -> &MissionRecord {
        &self.record
    }

    /// The current estimate of the rung (odom), once measured.
    pub fn estimate(&self) -> Option<&RungEstimate> {
        self.estimate.as_ref()
    }

    /// The obstacles seen around the rung (odom), as the next plan avoids them: moved with the
    /// rung by the last look at the claw.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Whether the mission has ended.
    pub fn is_finished(&self) -> bool {
        matches!(self.stage, Stage::Finished(_))
    }

    /// How it ended, once it has.
    pub fn ending(&self) -> Option<&Ending> {
        match &self.stage {
            Stage::Finished(e) => Some(e),
            _ => None,
        }
    }

    /// The rung it was told to hook.
    pub fn target(&self) -> TargetChoice {
        self.target
    }

    /// While measuring at rest: the frames taken so far, how many are wanted, and why.
    pub fn measuring(&self) -> Option<(&[Arc<RgbdFrame>], usize, Look)> {
        match &self.stage {
            Stage::Measuring { look, wanted, frames } => Some((frames, *wanted, *look)),
            _ => None,
        }
    }

    /// The plan shown for confirmation and the motion it is for, while the mission waits for
    /// the operator (assist mode).
    pub fn awaiting_confirmation(&self) -> Option<(&Arc<HookPlan>, Motion)> {
        match &self.stage {
            Stage::Confirming { plan, motion } => Some((plan, *motion)),
            _ => None,
        }
    }

    /// Whether the robot is moving on the mission's command (a drive or an arm phase).
    pub fn is_moving(&self) -> bool {
        matches!(self.stage, Stage::Driving { .. } | Stage::Arm { .. } | Stage::ToView { .. })
    }

    /// Takes one event; returns the new command when the mission wants something new.
    pub fn handle(&mut self, event: Event) -> Option<Command> {
        if self.is_finished() {
            return None;
        }
        match event {
            Event::Robot(snapshot) => {
                self.robot = Some(snapshot);
                if matches!(self.stage, Stage::AwaitingState) {
                    return self.plan_next();
                }
                None
            }
            Event::Target(choice) => {
                if self.is_moving() {
                    tracing::warn!("mission: a new target while the robot moves is ignored; cancel first");
                    return None;
                }
                self.start(choice)
            }
            Event::Frame(frame) => self.on_frame(frame),
            Event::MotionDone => self.on_motion_done(),
            Event::MotionFailed(detail) => {
                let doing = match &self.stage {
                    Stage::Driving { motion, .. } => format!("the base path of the {motion:?} plan").to_lowercase(),
                    Stage::Arm { phase, .. } => format!("the arm's {phase}"),
                    Stage::ToView { .. } => "the arm's move to view the claw".into(),
                    _ => "the last motion".into(),
                };
                Some(self.finish(Ending::Refused(Refusal::MotionFailed { doing, detail })))
            }
            Event::Confirm => match std::mem::replace(&mut self.stage, Stage::Idle) {
                Stage::Confirming { plan, motion } => {
                    tracing::info!("mission: {motion:?} confirmed");
                    Some(self.start_motion(plan, motion))
                }
                other => {
                    self.stage = other;
                    tracing::warn!("mission: a confirmation with no plan shown is ignored");
                    None
                }
            },
            Event::Cancel => {
                tracing::info!("mission: cancelled");
                Some(self.finish(Ending::Cancelled))
            }
        }
    }

    fn start(&mut self, choice: TargetChoice) -> Option<Command> {
        let frames = self.stack.config.perception.frames_at_start;
        // The robot keeps what it knows of itself: its state and its camera's mounting.
        let mounting = self.record.mounting;
        *self = Mission { robot: self.robot.take(), mount: self.mount, ..Mission::new(self.stack, self.mode) };
        self.record.mounting = mounting;
        self.target = choice;
        self.stage = Stage::Measuring { look: Look::Start, wanted: frames, frames: Vec::new() };
        tracing::info!("mission: measuring {choice:?} in {frames} frames at rest");
        Some(Command::Measure { frames, look: Look::Start })
    }

    fn finish(&mut self, ending: Ending) -> Command {
        match &ending {
            Ending::Hooked => tracing::info!("mission: hooked"),
            Ending::Refused(r) => tracing::info!("mission: refused: {r}"),
            Ending::Cancelled => {}
        }
        self.stage = Stage::Finished(ending);
        Command::Finish
    }

    fn timed<T>(stage: fn(&mut MissionTimes) -> &mut f64, times: &mut MissionTimes, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        *stage(times) += t.elapsed().as_secs_f64() * 1e3;
        out
    }

    /// `frame` with its camera pose corrected by the mounting the robot knows.
    fn corrected(&self, mut frame: Arc<RgbdFrame>) -> Arc<RgbdFrame> {
        if self.mount != MountingEstimate::NONE {
            let f = Arc::make_mut(&mut frame);
            f.camera_odom = self.mount.apply(&f.camera_odom);
        }
        frame
    }

    /// Learns the camera's mounting from a frame at rest (once per robot), and
    /// returns the frames with their poses corrected by it.
    fn learn_mounting(&mut self, frames: &[Arc<RgbdFrame>]) -> Vec<Arc<RgbdFrame>> {
        let settings = self.stack.config.mounting;
        if settings.estimate && self.record.mounting.is_none() {
            let perception = &self.stack.perception;
            // The frame with the most depth readings (a failed depth frame has almost none).
            let first = frames.iter().max_by_key(|f| f.depth.valid_count()).unwrap_or(&frames[0]);
            let times = &mut self.record.times;
            let estimate = Self::timed(
                |t| &mut t.detect_ms,
                times,
                || {
                    let believed = rung_detect::MountingConfig::from_camera_pose(&first.camera_odom);
                    let detection = perception.detector.detect(&first.depth, &believed).ok();
                    estimate_mounting(first, perception.camera(), detection.as_ref(), &settings)
                },
            );
            if let Some(m) = estimate {
                tracing::info!(
                    "mission: camera mounting corrected by {:.2} deg (std {:.2} deg) from {} vertical and {} horizontal planes and {} rungs",
                    m.angle_deg(),
                    m.std_rad.to_degrees(),
                    m.vertical_planes,
                    m.horizontal_planes,
                    m.rung_axes
                );
                self.mount = m;
                self.record.mounting = Some(m);
                return frames.iter().map(|f| self.corrected(f.clone())).collect();
            }
            tracing::warn!("mission: nothing in view tells the camera's mounting; the URDF's is used");
        }
        frames.to_vec()
    }

    fn on_frame(&mut self, frame: Arc<RgbdFrame>) -> Option<Command> {
        let frame = self.corrected(frame);
        match &mut self.stage {
            Stage::Measuring { wanted, frames, look } => {
                frames.push(frame);
                if frames.len() < *wanted {
                    return None;
                }
                let (look, frames) = (*look, std::mem::take(frames));
                match look {
                    Look::Start => self.measure_start(&frames),
                    Look::Again => self.measure_again(&frames),
                    Look::Claw => self.measure_claw(&frames),
                }
            }
            Stage::Driving { plan, motion: Motion::Approach, taken } => {
                let base = self.stack.base_of(&self.mount.undo(&frame.camera_odom));
                let gate = self.stack.config.mission.observation_gate_m;
                let due = plan
                    .observation_poses
                    .iter()
                    .zip(taken.iter_mut())
                    .find(|(o, taken)| !**taken && (o.base.x_m - base.x).hypot(o.base.y_m - base.y) <= gate);
                let Some((_, taken)) = due else { return None };
                *taken = true;
                self.record.approach_frames += 1;
                let known = self.estimate.as_ref().map(|e| e.centre);
                let seen = Self::timed(
                    |t| &mut t.detect_ms,
                    &mut self.record.times,
                    || self.stack.perception.sight(&frame, known.as_ref()),
                );
                match seen {
                    Ok((_, Some(sighting))) => {
                        let travelled_m = self.robot.as_ref().map_or(0.0, |r| r.travelled_m);
                        tracing::info!(
                            "mission: approach frame {}: rung seen {:.0} mm away",
                            self.record.approach_frames,
                            (sighting.centre_odom.coords - frame.camera_odom.translation.vector).norm() * 1e3
                        );
                        self.approach.push(ApproachSighting { frame, sighting, travelled_m });
                        self.record.sightings_on_approach = self.approach.len();
                    }
                    Ok((_, None)) => tracing::info!(
                        "mission: approach frame {}: the rung is not in view",
                        self.record.approach_frames
                    ),
                    Err(e) => tracing::warn!("mission: approach frame {}: {e}", self.record.approach_frames),
                }
                None
            }
            _ => None,
        }
    }

    fn measure_start(&mut self, frames: &[Arc<RgbdFrame>]) -> Option<Command> {
        let corrected = self.learn_mounting(frames);
        let frames = &corrected[..];
        let perception = &self.stack.perception;
        let times = &mut self.record.times;
        let mut known: Option<Point3<f64>> = None;
        let mut sightings: Vec<(usize, Sighting)> = Vec::new();
        let mut first_detection = None;
        for (k, frame) in frames.iter().enumerate() {
            match Self::timed(|t| &mut t.detect_ms, times, || perception.sight(frame, known.as_ref())) {
                Ok((found, sighting)) => {
                    if let Some(s) = sighting {
                        known.get_or_insert(s.centre_odom);
                        sightings.push((k, s));
                    }
                    first_detection.get_or_insert(found);
                }
                Err(e) => tracing::warn!("mission: frame {k} at rest: {e}"),
            }
        }
        let candidates = first_detection.as_ref().map(|d| d.candidates.clone()).unwrap_or_default();
        self.record.first_detection = first_detection;
        let measured = match self.target {
            TargetChoice::Detected => {
                if sightings.is_empty() {
                    return Some(self.finish(Ending::Refused(Refusal::NoRungDetected(format!(
                        "no rung found in {} frames from the start pose",
                        frames.len()
                    )))));
                }
                self.record.sightings_at_start = sightings.len();
                let pairs: Vec<(&RgbdFrame, &Sighting)> = sightings.iter().map(|(k, s)| (&*frames[*k], s)).collect();
                Self::timed(|t| &mut t.estimate_ms, times, || perception.estimate(&pairs))
                    .ok_or_else(|| "the diameter could not be measured in any frame at rest".to_string())
            }
            TargetChoice::Pixel(u, v) => {
                let refs: Vec<&RgbdFrame> = frames.iter().map(|f| &**f).collect();
                let pixels = vec![(u, v); refs.len()];
                let m = Self::timed(|t| &mut t.estimate_ms, times, || perception.at_pixels(&refs, &pixels));
                self.record.sightings_at_start = m.as_ref().map_or(0, |m| m.frames);
                m.map_err(|e| format!("no measurement at pixel ({u:.1}, {v:.1}): {e}"))
            }
        };
        let measured = match measured {
            Ok(m) => m,
            Err(detail) => return Some(self.finish(Ending::Refused(Refusal::NotMeasured(detail)))),
        };
        let e = &measured.estimate;
        tracing::info!(
            "mission: measured at rest: {:.1} mm (std {:.2} mm) at {:.3} {:.3} {:.3} m in odom from {} frames",
            e.diameter_m * 1e3,
            e.diameter_std_m * 1e3,
            e.centre.x,
            e.centre.y,
            e.centre.z,
            measured.frames
        );
        let arm = self.robot.as_ref().map_or(&[][..], |r| &r.arm[..]);
        self.obstacles = self.stack.planner_obstacles(&frames[0], &candidates, &e.centre, arm);
        self.estimate = Some(e.clone());
        self.record.start = Some(measured);
        self.next = Motion::Approach;
        self.plan_next()
    }

    fn measure_again(&mut self, frames: &[Arc<RgbdFrame>]) -> Option<Command> {
        let perception = &self.stack.perception;
        let Some(estimate) = self.estimate.clone() else { return self.plan_next() };
        let times = &mut self.record.times;
        let sightings: Vec<(usize, Sighting)> = frames
            .iter()
            .enumerate()
            .filter_map(|(k, f)| {
                match Self::timed(|t| &mut t.detect_ms, times, || perception.sight(f, Some(&estimate.centre))) {
                    Ok((_, Some(s))) => Some((k, s)),
                    _ => None,
                }
            })
            .collect();
        let pairs: Vec<(&RgbdFrame, &Sighting)> = sightings.iter().map(|(k, s)| (&*frames[*k], s)).collect();
        let fresh = Self::timed(|t| &mut t.estimate_ms, times, || perception.estimate(&pairs));
        tracing::info!("mission: second look at rest: the rung seen in {} of {} frames", sightings.len(), frames.len());
        if let Some(fresh) = fresh {
            // The floors are accuracies that looking again does not average away (the
            // detector's centre error shared by the frames of one pose, the estimator's).
            let floors = &self.stack.config.perception;
            match RungEstimate::fuse(&[estimate, fresh.estimate]) {
                Ok(mut fused) => {
                    fused.centre_std_m = fused.centre_std_m.max(floors.centre_std_floor_m);
                    fused.diameter_std_m = fused.diameter_std_m.max(floors.diameter_std_floor_m);
                    self.estimate = Some(fused);
                }
                Err(e) => tracing::warn!("mission: the second look does not fuse: {e}"),
            }
        }
        self.plan_next()
    }

    /// Plans the next motion from the current estimate and the robot's state.
    /// `None` while the robot's state has not come yet.
    fn plan_next(&mut self) -> Option<Command> {
        let (Some(robot), Some(estimate)) = (self.robot.clone(), self.estimate.clone()) else {
            tracing::info!("mission: waiting for the robot's state to plan");
            self.stage = Stage::AwaitingState;
            return None;
        };
        let motion = self.next;
        if motion == Motion::Hook {
            self.record.hook_estimate = Some(estimate.clone());
        }
        let request = self.request_here(&robot, estimate);
        let planned = Self::timed(|t| &mut t.plan_ms, &mut self.record.times, || self.stack.planner.plan(&request));
        Some(match planned {
            Ok(plan) => {
                tracing::info!(
                    "mission: {motion:?} planned: base goal {:.3} {:.3} m, {:.1} s of motion, lateral margin {:.1} mm",
                    plan.base_goal.x_m,
                    plan.base_goal.y_m,
                    plan.timings.total_s,
                    plan.clearances.lateral_margin_m * 1e3
                );
                let plan = Arc::new(plan);
                self.record.plan = Some(plan.clone());
                match self.mode {
                    MissionMode::Assist => {
                        self.stage = Stage::Confirming { plan: plan.clone(), motion };
                        Command::Confirm { plan, motion }
                    }
                    MissionMode::Auto => self.start_motion(plan, motion),
                }
            }
            Err(e @ PlanError::TooUncertain { .. })
                if self.stack.config.perception.frames_on_refusal > 0 && !self.looked_again[leg(motion)] =>
            {
                self.looked_again[leg(motion)] = true;
                self.record.second_looks += 1;
                let frames = self.stack.config.perception.frames_on_refusal;
                tracing::info!("mission: {e}; looking again in {frames} frames at rest");
                self.stage = Stage::Measuring { look: Look::Again, wanted: frames, frames: Vec::new() };
                Command::Measure { frames, look: Look::Again }
            }
            Err(e @ PlanError::TooUncertain { .. }) if motion == Motion::Hook && self.approach.is_empty() => {
                self.finish(Ending::Refused(Refusal::RungLost(e)))
            }
            Err(e) => self.finish(Ending::Refused(Refusal::PlanRefused(e))),
        })
    }

    fn start_motion(&mut self, plan: Arc<HookPlan>, motion: Motion) -> Command {
        if motion == Motion::Approach || plan.base_path.len() >= 2 {
            let taken = vec![false; plan.observation_poses.len()];
            self.stage = Stage::Driving { plan: plan.clone(), motion, taken };
            return Command::Drive { plan, motion };
        }
        self.start_arm(plan)
    }

    /// The arm's part of the hook from where the base stands: first the claw raised above the
    /// rung for the last look (once, when `[claw_look]` is enabled and a view is reachable),
    /// else straight to pre-insert.
    fn start_arm(&mut self, plan: Arc<HookPlan>) -> Command {
        if self.stack.config.claw_look.enabled && self.record.claw_look.is_none() {
            self.claw_look = ClawLookProgress::default();
            if let Some(command) = self.to_claw_view(|_| true) {
                return command;
            }
        }
        self.stage = Stage::Arm { plan: plan.clone(), phase: Phase::ToPreInsert };
        Command::Arm { plan, phase: Phase::ToPreInsert }
    }

    /// The arm to the lowest view height that `allowed` lets through: the claw held that far
    /// straight above its insert pose, reached from where the arm is with the base kept still,
    /// with at least `claw_look.min_share_in_view` of the claw's outline inside the camera's
    /// image, and the hook plannable from there (a claw held too low over the rung would sweep
    /// through it on its way back to pre-insert). Both are checked against the rung
    /// `claw_look.clearance_m` higher than estimated, as far as the look may move it. `None`
    /// when there is none.
    fn to_claw_view(&mut self, allowed: impl Fn(f64) -> bool) -> Option<Command> {
        let stack = self.stack;
        let (robot, estimate) = (self.robot.clone()?, self.estimate.clone()?);
        let base_to_camera = stack.camera_in_base.inverse();
        let clearance = stack.config.claw_look.clearance_m;
        let mut higher = estimate.clone();
        higher.centre.z += clearance;
        let along = stack.config.claw_look.along_rung_m;
        let mut refused = None;
        let rises = stack.config.claw_look.rise_candidates_m.iter().filter(|&&r| allowed(r) && r > clearance);
        for (rise, side) in rises.flat_map(|&r| [(r, 1.0), (r, -1.0)]) {
            let view = match self.plan_view(&robot, higher.clone(), rise - clearance, side * along) {
                Ok(view) => view,
                Err(e) => {
                    refused = Some(e.to_string());
                    continue;
                }
            };
            let held = view.arm.positions_at(view.phase(Phase::Insertion).map_or(0.0, |p| p.end_s));
            let share = stack.claw.share_in_view(&held, &base_to_camera, stack.perception.camera());
            if share < stack.config.claw_look.min_share_in_view {
                refused = Some(format!(
                    "{:.0} % of the claw {:.0} mm up is inside the camera's image, less than claw_look.min_share_in_view {:.0} %",
                    share * 1e2,
                    rise * 1e3,
                    stack.config.claw_look.min_share_in_view * 1e2
                ));
                continue;
            }
            let from_view = RobotSnapshot { arm: held, ..robot.clone() };
            if let Err(e) = self.plan_from_view(&from_view, higher.clone()) {
                refused = Some(format!("the hook from the claw {:.0} mm up: {e}", rise * 1e3));
                continue;
            }
            tracing::info!("mission: raising the claw {:.0} mm above the rung to look at both", rise * 1e3);
            self.claw_look.rise_m = rise;
            let plan = Arc::new(view);
            self.stage = Stage::ToView { plan: plan.clone(), phase: Phase::ToPreInsert };
            return Some(Command::Arm { plan, phase: Phase::ToPreInsert });
        }
        if let (Some(e), true) = (refused, self.claw_look.views.is_empty()) {
            tracing::warn!("mission: no view of the claw above the rung ({e}); hooking without the last look");
        }
        None
    }

    /// A view of the last look: the claw registered in each frame (its offset from where the
    /// arm's model puts it), the rung sighted beside it. Then the hook, or the next height up
    /// when the claw was not registered.
    fn measure_claw(&mut self, frames: &[Arc<RgbdFrame>]) -> Option<Command> {
        let (Some(robot), Some(estimate)) = (self.robot.clone(), self.estimate.clone()) else {
            return self.plan_next();
        };
        let stack = self.stack;
        let settings = &stack.config.claw_look;
        let perception = &stack.perception;
        let camera = perception.camera();
        let base = robot.base_odom.isometry();
        let parts = stack.claw.parts_in_base(&robot.arm);
        let axis = estimate.axis.into_inner();
        let keep_out = 0.5 * estimate.diameter_m + settings.search_m;
        let mut offsets = Vec::new();
        let mut rotations = Vec::new();
        let mut rung_frames = 0;
        for frame in frames {
            let to_camera = frame.camera_odom.inverse() * base;
            let expected: Vec<ClawPart> = parts.iter().map(|p| ClawPart { pose: to_camera * p.pose, ..*p }).collect();
            let rung_centre = frame.camera_odom.inverse_transform_point(&estimate.centre);
            let rung_axis = frame.camera_odom.inverse_transform_vector(&axis);
            let on_rung = |p: &Point3<f64>| {
                let d = p - rung_centre;
                (d - rung_axis * rung_axis.dot(&d)).norm() < keep_out
            };
            let times = &mut self.record.times;
            // Where the claw will cross the rung at the hook, on the rung as this frame sees it
            // (else as it was known): the claw's offset is taken there, since a turn of the claw
            // against its model moves what is beside it by its lever.
            let mut crossing = rung_centre;
            if let Ok((_, Some(s))) =
                Self::timed(|t| &mut t.detect_ms, times, || perception.sight(frame, Some(&estimate.centre)))
            {
                self.claw_look.rungs.push(s.centre_odom);
                let seen = frame.camera_odom.inverse_transform_point(&s.centre_odom);
                crossing = seen + rung_axis * rung_axis.dot(&(rung_centre - seen));
                rung_frames += 1;
            }
            let seen = Self::timed(
                |t| &mut t.detect_ms,
                times,
                || register_claw(&frame.depth, camera, &expected, on_rung, settings),
            );
            match seen {
                Ok(s) => {
                    tracing::debug!(
                        "mission: claw registered {:.1} {:.1} {:.1} mm off and {:.2} deg turned (camera) on {} readings, rms {:.1} mm",
                        s.offset.x * 1e3,
                        s.offset.y * 1e3,
                        s.offset.z * 1e3,
                        s.rotation.angle().to_degrees(),
                        s.points,
                        s.rms_m * 1e3
                    );
                    offsets.push(frame.camera_odom.rotation * (crossing - s.as_expected(&crossing)));
                    rotations.push(frame.camera_odom.rotation * s.rotation.scaled_axis());
                }
                Err(e) => self.claw_look.failure = Some(e),
            }
        }
        let rise = self.claw_look.rise_m;
        let mean = |v: &[Vector3<f64>]| (!v.is_empty()).then(|| v.iter().sum::<Vector3<f64>>() / v.len() as f64);
        let (offset, rotation) = (mean(&offsets), mean(&rotations));
        self.claw_look.views.push(ClawView { rise_m: rise, offset, rotation, claw_frames: offsets.len(), rung_frames });
        if offset.is_none() {
            // Not registered here (the claw cut off by the image's edge, say): the next height up.
            if let Some(command) = self.to_claw_view(|r| r > rise) {
                return Some(command);
            }
        }
        Some(self.hook_after_claw_look(robot, estimate))
    }

    /// The end of the last look: the rung where it was seen beside the claw (else where it was
    /// known), moved across its axis by the claw's offset with the obstacles seen around it,
    /// and the hook planned again from where the arm holds the claw.
    fn hook_after_claw_look(&mut self, robot: RobotSnapshot, estimate: RungEstimate) -> Command {
        let progress = std::mem::take(&mut self.claw_look);
        let axis = estimate.axis.into_inner();
        let mut look = ClawLook { views: progress.views, correction_m: 0.0, failure: None };
        let offset = look.claw_offset();
        if offset.is_none() {
            look.failure = progress.failure;
        }
        let mut corrected = estimate.clone();
        if let Some(offset) = offset {
            let rungs = &progress.rungs;
            let seen = if rungs.is_empty() {
                estimate.centre
            } else {
                Point3::from(rungs.iter().map(|p| p.coords).sum::<Vector3<f64>>() / rungs.len() as f64)
            };
            let moved = (seen - offset) - estimate.centre;
            let across = moved - axis * axis.dot(&moved);
            corrected.centre = estimate.centre + across;
            look.correction_m = across.norm();
            // What the camera saw around the rung shares the rung's error against the arm (the
            // same camera, the same frames, the same drive): moved with it, and along the rung
            // by the claw's offset too, which the rung's own place along its axis cannot tell
            // but a rail's is (the claw meets the rails there).
            let along = -axis * axis.dot(&offset);
            for o in &mut self.obstacles {
                o.pose.translation.vector += across + along;
            }
            tracing::info!(
                "mission: claw seen {:.1} mm off the arm's model in {} frames of {} views, the rung in {} frames; the rung moved {:.1} mm",
                offset.norm() * 1e3,
                look.claw_frames(),
                look.views.len(),
                look.rung_frames(),
                look.correction_m * 1e3
            );
        } else {
            tracing::warn!(
                "mission: the claw was not registered ({}); hooking from the estimate as it was",
                look.failure.as_deref().unwrap_or("no frame")
            );
        }
        self.record.claw_look = Some(look);
        self.record.hook_estimate = Some(corrected.clone());
        self.estimate = Some(corrected.clone());
        match self.plan_from_view(&robot, corrected) {
            Ok(plan) => {
                let plan = Arc::new(plan);
                self.record.plan = Some(plan.clone());
                self.stage = Stage::Arm { plan: plan.clone(), phase: Phase::ToPreInsert };
                Command::Arm { plan, phase: Phase::ToPreInsert }
            }
            Err(e) => self.finish(Ending::Refused(Refusal::PlanRefused(e))),
        }
    }

    /// The hook of `estimate` from the claw held above the rung, where `robot` stands: backed
    /// out level first, then down to pre-insert.
    fn plan_from_view(&mut self, robot: &RobotSnapshot, estimate: RungEstimate) -> Result<HookPlan, PlanError> {
        let request = self.request_here(robot, estimate);
        Self::timed(|t| &mut t.plan_ms, &mut self.record.times, || self.stack.planner.plan_from_view(&request))
    }

    /// The claw held `rise_m` above its insert pose for `estimate` and `along_m` along the rung,
    /// from where `robot` stands.
    fn plan_view(
        &mut self,
        robot: &RobotSnapshot,
        estimate: RungEstimate,
        rise_m: f64,
        along_m: f64,
    ) -> Result<HookPlan, PlanError> {
        let request = self.request_here(robot, estimate);
        Self::timed(
            |t| &mut t.plan_ms,
            &mut self.record.times,
            || self.stack.planner.plan_view_in_place(&request, rise_m, along_m),
        )
    }

    fn request_here(&self, robot: &RobotSnapshot, estimate: RungEstimate) -> PlanRequest {
        PlanRequest { estimate, base: robot.base_odom, arm: robot.arm.clone(), obstacles: self.obstacles.clone() }
    }

    fn on_motion_done(&mut self) -> Option<Command> {
        match std::mem::replace(&mut self.stage, Stage::Idle) {
            Stage::Driving { motion: Motion::Approach, .. } => {
                self.fuse_approach();
                self.next = Motion::Hook;
                self.plan_next()
            }
            Stage::Driving { plan, motion: Motion::Hook, .. } => Some(self.start_arm(plan)),
            // Level over the rung when the view was reached from in front of it (a view reached
            // straight has no such move: none is sent).
            Stage::ToView { plan, phase: Phase::ToPreInsert }
                if plan.phase(Phase::Insertion).is_some_and(|p| p.end_s > p.start_s) =>
            {
                self.stage = Stage::ToView { plan: plan.clone(), phase: Phase::Insertion };
                Some(Command::Arm { plan, phase: Phase::Insertion })
            }
            Stage::ToView { .. } => {
                let frames = self.stack.config.claw_look.frames;
                self.stage = Stage::Measuring { look: Look::Claw, wanted: frames, frames: Vec::new() };
                Some(Command::Measure { frames, look: Look::Claw })
            }
            Stage::Arm { plan, phase } => match phase.next_arm() {
                Some(next) => {
                    tracing::info!("mission: {phase} done");
                    self.stage = Stage::Arm { plan: plan.clone(), phase: next };
                    Some(Command::Arm { plan, phase: next })
                }
                None => Some(self.finish(Ending::Hooked)),
            },
            other => {
                self.stage = other;
                None
            }
        }
    }

    /// The estimate after the approach: the start estimate carried over the whole drive, fused
    /// with the approach's sightings carried from where they were last seen.
    fn fuse_approach(&mut self) {
        let Some(start) = self.estimate.clone() else { return };
        let perception = &self.stack.perception;
        let travelled = self.robot.as_ref().map_or(0.0, |r| r.travelled_m);
        let carried = perception.carried(&start, travelled);
        let pairs: Vec<(&RgbdFrame, &Sighting)> = self.approach.iter().map(|a| (&*a.frame, &a.sighting)).collect();
        let fresh = Self::timed(|t| &mut t.estimate_ms, &mut self.record.times, || perception.estimate(&pairs));
        let last_seen_at = self.approach.iter().map(|a| a.travelled_m).fold(0.0, f64::max);
        self.estimate = Some(match fresh {
            Some(m) => {
                tracing::info!(
                    "mission: approach: the rung seen in {} of {} frames, {:.1} mm; re-planning",
                    self.approach.len(),
                    self.record.approach_frames,
                    m.estimate.diameter_m * 1e3
                );
                let fresh = perception.carried(&m.estimate, travelled - last_seen_at);
                RungEstimate::fuse(&[carried.clone(), fresh]).unwrap_or(carried)
            }
            None => {
                tracing::info!(
                    "mission: approach: the rung was not seen in {} frames; re-planning with the start estimate carried {:.2} m",
                    self.record.approach_frames,
                    travelled
                );
                carried
            }
        });
    }
}
