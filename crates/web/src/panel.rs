//! What the page shows of a mission, made from the mission itself and the frames: the phase
//! and its progress, the estimate (while the frames at rest come in, the estimate over those
//! so far), the plan waiting for confirmation, the robot and the rung from above, and what is
//! drawn on each frame. The robot's loop, whichever it is (the simulator, the ROS node), owns
//! the mission and asks the panel for these views.

use std::sync::Arc;
use std::time::Duration;

use nalgebra::Point3;
use rung_cylinder::MethodStats;
use rung_hook::{Ending, Look, Measured, Mission, Motion, RgbdFrame, RobotStack, TargetChoice};
use rung_plan::{HookPlan, Phase, RungEstimate};
use rung_robot::Pose2;

use crate::detections::DetectionWorker;
use crate::overlay::{claw_poses, claw_segments, estimate_segment, FrameOverlay};
use crate::status::{EstimateView, MethodView, MissionStatus, PlanPreview, RobotView, TopView, Verdict};

/// Points of the base path sent for the top view, at most.
const PATH_POINTS: usize = 120;
/// Points of the trail kept, at most; a new one every this many metres.
const TRAIL_POINTS: usize = 2000;
const TRAIL_STEP_M: f64 = 0.01;
/// Half the rung's length drawn from above (m).
const RUNG_HALF_M: f64 = 0.2;

/// The estimate over the frames at rest so far, and which frames those were.
struct Running {
    first: Arc<RgbdFrame>,
    frames: usize,
    measured: Measured,
}

/// The views of one robot's missions.
pub struct AssistPanel<'a> {
    stack: &'a RobotStack,
    detections: DetectionWorker,
    running: Option<Running>,
    trail: Vec<[f64; 2]>,
}

fn method(stats: &Option<MethodStats>) -> Option<MethodView> {
    stats.as_ref().map(|m| MethodView { mean_mm: m.mean_m * 1e3, std_mm: m.std_m * 1e3, frames: m.frames })
}

fn estimate_view(estimate: &RungEstimate, measured: &Measured, wanted: usize, complete: bool) -> EstimateView {
    let f = &measured.fusion;
    EstimateView {
        diameter_mm: estimate.diameter_m * 1e3,
        diameter_std_mm: estimate.diameter_std_m * 1e3,
        centre: estimate.centre.coords.into(),
        centre_std_mm: estimate.centre_std_m * 1e3,
        range_m: (estimate.centre.coords - measured.camera_odom.translation.vector).norm(),
        frames: measured.frames,
        frames_wanted: wanted,
        point: method(&f.point),
        edge: method(&f.edge),
        weight_point: f.weight_point,
        weight_edge: f.weight_edge,
        complete,
    }
}

fn motion_name(motion: Motion) -> &'static str {
    match motion {
        Motion::Approach => "approach",
        Motion::Hook => "hook",
    }
}

fn preview(plan: &HookPlan, motion: Motion) -> PlanPreview {
    let step = plan.base_path.len().div_ceil(PATH_POINTS).max(1);
    let mut base_path: Vec<[f64; 2]> = plan.base_path.iter().step_by(step).map(|p| [p.pose.x_m, p.pose.y_m]).collect();
    if let Some(last) = plan.base_path.last() {
        base_path.push([last.pose.x_m, last.pose.y_m]);
    }
    PlanPreview {
        motion: motion_name(motion),
        total_s: plan.timings.total_s,
        base_path,
        goal: [plan.base_goal.x_m, plan.base_goal.y_m, plan.base_goal.theta_rad],
        claw: claw_poses(plan).iter().map(|(_, p)| [p.translation.vector.x, p.translation.vector.y]).collect(),
        lateral_margin_mm: plan.clearances.lateral_margin_m * 1e3,
    }
}

/// The motion a mission's current plan is for: the hook once it has been planned.
fn current_motion(mission: &Mission) -> Motion {
    if mission.record().hook_estimate.is_some() {
        Motion::Hook
    } else {
        Motion::Approach
    }
}

impl<'a> AssistPanel<'a> {
    /// The panel of `stack`'s robot; the live image's rungs detected at most once per
    /// `detect_period`.
    pub fn new(stack: &'a RobotStack, detect_period: Duration) -> Self {
        AssistPanel {
            stack,
            detections: DetectionWorker::start(stack.perception.detector.clone(), detect_period),
            running: None,
            trail: Vec::new(),
        }
    }

    /// A new frame, after the mission has seen it: offered to the live detection; while the
    /// mission measures at the operator's pixel, the estimate over the frames so far.
    pub fn on_frame(&mut self, frame: &Arc<RgbdFrame>, mission: Option<&Mission>) {
        self.detections.offer(frame);
        let Some(mission) = mission else { return };
        let (TargetChoice::Pixel(u, v), Some((frames, _, Look::Start))) = (mission.target(), mission.measuring())
        else {
            return;
        };
        let Some(first) = frames.first() else { return };
        let known = self.running.as_ref().filter(|r| Arc::ptr_eq(&r.first, first)).map_or(0, |r| r.frames);
        if frames.len() <= known {
            return;
        }
        let refs: Vec<&RgbdFrame> = frames.iter().map(|f| &**f).collect();
        match self.stack.perception.at_pixels(&refs, &vec![(u, v); refs.len()]) {
            Ok(measured) => self.running = Some(Running { first: first.clone(), frames: frames.len(), measured }),
            Err(e) => tracing::debug!("web: no estimate over {} frames yet: {e}", frames.len()),
        }
    }

    /// What to draw on `frame`: the detected rungs, the estimate's axis, the planned claw.
    pub fn overlay(&self, frame: &RgbdFrame, mission: Option<&Mission>) -> FrameOverlay {
        let camera = self.stack.perception.camera();
        let at = &frame.camera_odom;
        let mut overlay = FrameOverlay { rungs: self.detections.segments(camera, at), ..Default::default() };
        let Some(mission) = mission else { return overlay };
        let estimate = mission.estimate().or_else(|| self.running_for(mission).map(|r| &r.measured.estimate));
        overlay.estimate = estimate.and_then(|e| estimate_segment(camera, at, e));
        if !mission.is_finished() {
            if let Some(plan) = &mission.record().plan {
                overlay.claw = claw_segments(camera, at, plan);
            }
        }
        overlay
    }

    /// The running estimate, when it belongs to the frames `mission` is measuring.
    fn running_for(&self, mission: &Mission) -> Option<&Running> {
        let (frames, _, _) = mission.measuring()?;
        let first = frames.first()?;
        self.running.as_ref().filter(|r| Arc::ptr_eq(&r.first, first))
    }

    /// The mission's status for the page. `motion`: the phase the robot executes and the
    /// fraction done; `base` the robot's odometry; `twist` the base's (v, omega) now;
    /// `message` what the loop last said (why it stopped); `verdict` an outside judge's.
    pub fn status(
        &mut self,
        mission: Option<&Mission>,
        motion: Option<(Phase, f64)>,
        base: &Pose2,
        twist: (f64, f64),
        message: &str,
        verdict: Option<Verdict>,
    ) -> MissionStatus {
        let xy = [base.x, base.y];
        if self.trail.last().is_none_or(|p| (p[0] - xy[0]).hypot(p[1] - xy[1]) >= TRAIL_STEP_M) {
            if self.trail.len() == TRAIL_POINTS {
                self.trail.remove(0);
            }
            self.trail.push(xy);
        }
        let top = TopView {
            robot: [base.x, base.y, base.theta],
            rung: mission.and_then(|m| m.estimate()).map(|e| {
                let end = |s: f64| -> [f64; 2] {
                    let p: Point3<f64> = e.centre + e.axis.into_inner() * (s * RUNG_HALF_M);
                    [p.x, p.y]
                };
                [end(-1.0), end(1.0)]
            }),
            trail: self.trail.clone(),
        };
        let robot = RobotView { v_m_per_s: twist.0, omega_rad_per_s: twist.1, moving: motion.is_some() };
        let mut status = MissionStatus {
            phase: "idle".into(),
            motion: None,
            progress: 0.0,
            message: message.into(),
            estimate: None,
            plan: None,
            top,
            robot,
            verdict,
        };
        let Some(mission) = mission else { return status };
        let wanted = self.stack.config.perception.frames_at_start;
        status.estimate = match (mission.estimate(), &mission.record().start) {
            (Some(e), Some(start)) => Some(estimate_view(e, start, wanted, true)),
            _ => self.running_for(mission).map(|r| estimate_view(&r.measured.estimate, &r.measured, wanted, false)),
        };
        if let Some(plan) = &mission.record().plan {
            if !mission.is_finished() {
                status.plan = Some(preview(plan, current_motion(mission)));
            }
        }
        if let Some(ending) = mission.ending() {
            let (phase, why) = match ending {
                Ending::Hooked => {
                    ("hooked", "the lift is done: the claw holds the rung, as far as the robot can tell".into())
                }
                Ending::Refused(r) => ("refused", r.to_string()),
                Ending::Cancelled => ("stopped", String::new()),
            };
            status.phase = phase.into();
            if !why.is_empty() {
                status.message = why;
            }
            return status;
        }
        if let Some((frames, wanted, look)) = mission.measuring() {
            status.phase = match look {
                Look::Start => "measuring",
                Look::Again => "measuring again",
                Look::Claw => "looking at the claw",
            }
            .into();
            status.progress = frames.len() as f64 / wanted.max(1) as f64;
        } else if let Some((_, motion)) = mission.awaiting_confirmation() {
            status.phase = "waiting for confirmation".into();
            status.motion = Some(motion_name(motion));
        } else if let Some((phase, done)) = motion {
            status.phase = phase.name().into();
            status.motion = Some(motion_name(current_motion(mission)));
            status.progress = done;
        } else {
            status.phase = "planning".into();
        }
        status
    }
}
