//! The judge of "a successful hook" (docs/robot.md), against the true geometry only:
//!
//! 1. the claw enters with the rung inside its throat and touches no tine, rail or other rung;
//! 2. at the end of insertion the rung axis lies inside the throat more than one radius past the
//!    tine tips, and the throat bottom presses into the rung by at most 2 mm;
//! 3. the 10 mm lift brings the lower tine to the rung: the robot holds it;
//! 4. every joint within its limits, every link clear of the ladder, the world and the robot
//!    itself, and the base never touching the ladder.
//!
//! Motion is checked at every logged control period where a joint moved at least
//! [`JOINT_CHECK_STEP_RAD`] or the base [`BASE_CHECK_STEP_M`] since the last check, and at the end
//! of each phase.

use nalgebra::{Isometry3, Point3};
use rung_plan::{ClawGeometry, ClawPart, PlannerConfig};
use rung_robot::{Chain, CollisionModel, Obstacle, RobotConfig, RobotModel};
use serde::{Deserialize, Serialize};

use crate::{MotionSample, TrialWorld};

/// Joint travel (rad) between two collision checks of executed motion at most.
pub const JOINT_CHECK_STEP_RAD: f64 = 0.01;
/// Base travel (m, and the same in rad of heading) between two checks at most.
pub const BASE_CHECK_STEP_M: f64 = 0.005;
/// Overlaps shallower than this (m) are numerical contact, not a touch.
const TOUCH_TOLERANCE_M: f64 = 1e-4;

/// Why a trial failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureReason {
    /// No rung was detected from the start pose.
    NoRungDetected,
    /// The rung was lost during the approach (too few re-measurements).
    RungLost,
    /// The target chosen is not a true rung (a distractor).
    WrongTarget,
    /// The planner refused (its reason in the detail).
    PlanRefused,
    /// A tine or the throat bottom touched the rung where it must not.
    TineContact,
    /// A link touched an obstacle (rail, another rung, the wall, a distractor).
    Collision,
    /// Two links of the robot touched.
    SelfCollision,
    /// A joint left its limits.
    JointLimit,
    /// At the end of insertion the rung was not deep enough in the throat (or not in it).
    NotDeep,
    /// The throat bottom pressed into the rung more than allowed.
    BottomInterference,
    /// After the lift the rung does not rest on the lower tine.
    NotHeld,
}

impl FailureReason {
    /// Every reason, in report order.
    pub const ALL: [FailureReason; 11] = [
        FailureReason::NoRungDetected,
        FailureReason::RungLost,
        FailureReason::WrongTarget,
        FailureReason::PlanRefused,
        FailureReason::TineContact,
        FailureReason::Collision,
        FailureReason::SelfCollision,
        FailureReason::JointLimit,
        FailureReason::NotDeep,
        FailureReason::BottomInterference,
        FailureReason::NotHeld,
    ];

    /// The kebab-case name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            FailureReason::NoRungDetected => "no-rung-detected",
            FailureReason::RungLost => "rung-lost",
            FailureReason::WrongTarget => "wrong-target",
            FailureReason::PlanRefused => "plan-refused",
            FailureReason::TineContact => "tine-contact",
            FailureReason::Collision => "collision",
            FailureReason::SelfCollision => "self-collision",
            FailureReason::JointLimit => "joint-limit",
            FailureReason::NotDeep => "not-deep",
            FailureReason::BottomInterference => "bottom-interference",
            FailureReason::NotHeld => "not-held",
        }
    }
}

/// A failure and what exactly happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    pub reason: FailureReason,
    pub detail: String,
}

/// Where the true rung sat in the claw at the end of insertion (m; TCP frame, at the claw's
/// middle plane).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HookFigures {
    /// Index of the rung in the throat.
    pub rung: usize,
    /// Rung surface above the lower tine's inner face (negative: overlap).
    pub lower_gap_m: f64,
    /// Upper tine's inner face above the rung surface.
    pub upper_gap_m: f64,
    /// Tine tips ahead of the rung axis.
    pub axis_past_tips_m: f64,
    /// How far the throat bottom's face lies inside the rung (negative: a gap).
    pub bottom_interference_m: f64,
}

/// The verdict on one executed hook.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// `None`: a successful hook.
    pub failure: Option<Failure>,
    /// Present when an insertion was executed with a rung near the throat.
    pub figures: Option<HookFigures>,
}

/// The judge: the robot's true geometry.
#[derive(Debug, Clone)]
pub struct Judge {
    model: RobotModel,
    chain: Chain,
    arm_slots: Vec<usize>,
    collisions: CollisionModel,
    claw: ClawGeometry,
    claw_link: usize,
    tcp_link: usize,
    lift_m: f64,
    max_bottom_interference_m: f64,
}

fn fail<T>(reason: FailureReason, detail: String) -> Result<T, Failure> {
    Err(Failure { reason, detail })
}

impl Judge {
    /// A judge for `model` with the frames of `robot` and the claw and hook rules of `planner`
    /// (the lift and the allowed throat-bottom interference).
    pub fn new(model: &RobotModel, robot: &RobotConfig, planner: &PlannerConfig) -> Result<Self, String> {
        let chain = model.chain(&robot.frames.arm_root_link, &robot.frames.tcp_link).map_err(|e| e.to_string())?;
        let arm_slots = chain
            .model_joints()
            .iter()
            .map(|&j| model.slot_of(j).ok_or_else(|| "an arm joint has no slot".to_string()))
            .collect::<Result<_, _>>()?;
        let claw = ClawGeometry::from_model(model, &planner.claw, &robot.frames.tcp_link).map_err(|e| e.to_string())?;
        Ok(Judge {
            claw_link: claw.claw_link,
            tcp_link: model.link_index(&robot.frames.tcp_link).map_err(|e| e.to_string())?,
            collisions: CollisionModel::new(model),
            model: model.clone(),
            chain,
            arm_slots,
            claw,
            lift_m: planner.hook.lift_m,
            max_bottom_interference_m: planner.uncertainty.max_bottom_interference_m,
        })
    }

    /// The claw's geometry the judge uses.
    pub fn claw(&self) -> &ClawGeometry {
        &self.claw
    }

    /// Every link's true pose (world) for a logged sample.
    pub fn link_poses(&self, sample: &MotionSample) -> Vec<Isometry3<f64>> {
        let mut q = vec![0.0; self.model.dof()];
        for (&s, &v) in self.arm_slots.iter().zip(&sample.arm_true) {
            q[s] = v;
        }
        let base = sample.base_true.isometry();
        let poses = self.model.link_poses(&q).unwrap_or_default();
        poses.iter().map(|p| base * p).collect()
    }

    /// Judges an executed hook (the log of every execution of the trial, in order) in `world`.
    pub fn judge(&self, log: &[MotionSample], world: &TrialWorld) -> Verdict {
        let Some(end) = log.iter().rposition(|s| s.phase == "insertion") else {
            return Verdict {
                failure: Some(Failure { reason: FailureReason::NotDeep, detail: "no insertion was executed".into() }),
                figures: None,
            };
        };
        let poses = self.link_poses(&log[end]);
        let tcp = poses[self.tcp_link];
        let c = &self.claw;
        let mouth =
            tcp * Point3::from(c.insert_axis * (0.5 * (c.bottom_face_m + c.tips_m)) + c.open_axis * c.open_centre_m);
        let figures = world.nearest_rung(&mouth).and_then(|(rung, _)| self.figures(&tcp, rung));
        let hooked = figures.map(|f| f.rung);
        let failure = self.check_motion(log, world, hooked).err().or_else(|| match figures {
            None => Some(Failure {
                reason: FailureReason::NotDeep,
                detail: "no rung lies across the throat at the end of insertion".into(),
            }),
            Some(f) => self.check_seat(&f, world, log).err(),
        });
        Verdict { failure, figures }
    }

    /// Where `rung` crosses the claw's middle plane, in the TCP frame.
    fn figures(&self, tcp: &Isometry3<f64>, rung: &crate::RungGeometry) -> Option<HookFigures> {
        let c = &self.claw;
        let centre = tcp.inverse_transform_point(&rung.centre).coords;
        let axis = tcp.inverse_transform_vector(&rung.axis);
        let across = axis.dot(&c.rung_axis);
        if across.abs() < 0.5 {
            return None;
        }
        let p = centre - axis * (centre.dot(&c.rung_axis) / across);
        let r = 0.5 * rung.diameter_m;
        let (x, z) = (p.dot(&c.insert_axis), p.dot(&c.open_axis));
        if x < c.bottom_face_m - r || x > c.tips_m + r || z < c.lower_face_m() - r || z > c.upper_face_m() + r {
            return None;
        }
        Some(HookFigures {
            rung: rung.index,
            lower_gap_m: z - r - c.lower_face_m(),
            upper_gap_m: c.upper_face_m() - (z + r),
            axis_past_tips_m: c.tips_m - x,
            bottom_interference_m: c.bottom_face_m + r - x,
        })
    }

    /// Criteria 2 and 3 from the seat at the end of insertion.
    fn check_seat(&self, f: &HookFigures, world: &TrialWorld, log: &[MotionSample]) -> Result<(), Failure> {
        let r = 0.5 * world.rungs[f.rung].diameter_m;
        if f.axis_past_tips_m <= r {
            return fail(
                FailureReason::NotDeep,
                format!(
                    "rung {} axis {:.1} mm behind the tine tips (needs more than one radius, {:.1} mm)",
                    f.rung,
                    f.axis_past_tips_m * 1e3,
                    r * 1e3
                ),
            );
        }
        if f.bottom_interference_m > self.max_bottom_interference_m + TOUCH_TOLERANCE_M {
            return fail(
                FailureReason::BottomInterference,
                format!(
                    "the throat bottom pressed {:.1} mm into rung {} (at most {:.1} mm)",
                    f.bottom_interference_m * 1e3,
                    f.rung,
                    self.max_bottom_interference_m * 1e3
                ),
            );
        }
        if !log.iter().any(|s| s.phase == "lift") {
            return fail(FailureReason::NotHeld, "no lift was executed".into());
        }
        if f.lower_gap_m > self.lift_m {
            return fail(
                FailureReason::NotHeld,
                format!(
                    "rung {} sat {:.1} mm above the lower tine: the {:.0} mm lift does not reach it",
                    f.rung,
                    f.lower_gap_m * 1e3,
                    self.lift_m * 1e3
                ),
            );
        }
        Ok(())
    }

    /// Criteria 1 and 4 along the whole motion.
    fn check_motion(&self, log: &[MotionSample], world: &TrialWorld, hooked: Option<usize>) -> Result<(), Failure> {
        let target: Option<&Obstacle> = hooked.and_then(|i| world.rung_obstacle(i));
        let others: Vec<Obstacle> = world
            .obstacles
            .iter()
            .filter(|o| Some(o.name.as_str()) != target.map(|t| t.name.as_str()))
            .cloned()
            .collect();
        let mut last: Option<&MotionSample> = None;
        for (i, s) in log.iter().enumerate() {
            let phase_end = log.get(i + 1).is_none_or(|n| n.phase != s.phase);
            if let Some(l) = last {
                let joint_step = s.arm_true.iter().zip(&l.arm_true).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                let d = l.base_true.relative(&s.base_true);
                let base_step = d.x.hypot(d.y).max(d.theta.abs());
                if !phase_end && joint_step < JOINT_CHECK_STEP_RAD && base_step < BASE_CHECK_STEP_M {
                    continue;
                }
            }
            last = Some(s);
            self.check_sample(s, &others, target)?;
        }
        Ok(())
    }

    fn check_sample(&self, s: &MotionSample, others: &[Obstacle], target: Option<&Obstacle>) -> Result<(), Failure> {
        let at = |what: String| format!("{what} during {} at t = {:.2} s", s.phase, s.t_s);
        for (j, q) in self.chain.joints().iter().zip(&s.arm_true) {
            if !j.limits.contains(*q) {
                return fail(
                    FailureReason::JointLimit,
                    at(format!("{} at {q:.3} rad outside [{:.3}, {:.3}]", j.name, j.limits.lower, j.limits.upper)),
                );
            }
        }
        let poses = self.link_poses(s);
        let touching = |e: rung_robot::RobotError| Failure { reason: FailureReason::Collision, detail: e.to_string() };
        if let Some(contact) = self.collisions.self_collisions(&poses).map_err(touching)?.first() {
            return fail(FailureReason::SelfCollision, at(format!("{} touched {}", contact.first, contact.second)));
        }
        if let Some(contact) = self.collisions.obstacle_contacts(&poses, others).map_err(touching)?.first() {
            return fail(FailureReason::Collision, at(format!("{} touched {}", contact.first, contact.second)));
        }
        let Some(target) = target else { return Ok(()) };
        for contact in self.collisions.obstacle_contacts(&poses, std::slice::from_ref(target)).map_err(touching)? {
            if contact.first != self.model.links()[self.claw_link].name {
                return fail(FailureReason::Collision, at(format!("{} touched {}", contact.first, contact.second)));
            }
        }
        for (part, depth) in self.claw.part_penetrations(&poses[self.claw_link], target) {
            let allowed = match part {
                ClawPart::LowerTine if s.phase == "lift" => f64::INFINITY,
                ClawPart::ThroatBottom => self.max_bottom_interference_m,
                _ => 0.0,
            };
            if depth > allowed + TOUCH_TOLERANCE_M {
                let reason = match part {
                    ClawPart::ThroatBottom => FailureReason::BottomInterference,
                    _ => FailureReason::TineContact,
                };
                return fail(reason, at(format!("{part:?} {:.1} mm into {}", depth * 1e3, target.name)));
            }
        }
        Ok(())
    }
}
