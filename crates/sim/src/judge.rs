//! The judge of "a successful hook" (docs/robot.md), against the true geometry only:
//!
//! 1. the claw enters with the rung inside its throat, between the ladder's rails, and touches
//!    no tine, rail, other rung or the floor;
//! 2. at the end of insertion the rung axis lies inside the throat more than one radius past the
//!    tine tips, and the throat bottom presses into the rung by at most 2 mm;
//! 3. through the lift the claw rises at least 10 mm and the rung, free to rise but not to move
//!    sideways (the ladder stands on the floor against the wall), comes to rest on the lower tine
//!    and stays on it: the robot holds it;
//! 4. every joint within its limits, every link clear of the ladder, the world, the floor and
//!    the robot itself, and the base never touching the ladder.
//!
//! The criteria ([`JudgeCriteria`]) are the facts' own numbers, not the planner's settings:
//! loosening the planner never loosens the judge.
//!
//!
//! Motion is checked at every logged control period where a joint moved at least
//! [`JOINT_CHECK_STEP_RAD`] or the base [`BASE_CHECK_STEP_M`] since the last check, and at the end
//! of each phase; the lift at every logged period.

use nalgebra::{Isometry3, Point3};
use rung_plan::{ClawConfig, ClawGeometry, ClawPart, Phase};
use rung_robot::{Chain, CollisionModel, Obstacle, Pose2, RobotConfig, RobotModel};
use serde::{Deserialize, Serialize};

use crate::{MotionSample, RungGeometry, SimError, TrialWorld};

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
    /// The target chosen is not a true rung: its start estimate lies nearer a distractor, a rail
    /// or the wall than any rung.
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
    /// The claw crossed the rung's axis beyond the ladder's rails, not on the rung.
    OutsideRails,
    /// The throat bottom pressed into the rung more than allowed.
    BottomInterference,
    /// Through the lift the rung did not come to rest on the lower tine, or slipped off it.
    NotHeld,
    /// The trial ran longer than its time budget (`budget.trial_s`).
    OverTimeBudget,
}

impl FailureReason {
    /// Every reason, in report order.
    pub const ALL: [FailureReason; 13] = [
        FailureReason::NoRungDetected,
        FailureReason::RungLost,
        FailureReason::WrongTarget,
        FailureReason::PlanRefused,
        FailureReason::TineContact,
        FailureReason::Collision,
        FailureReason::SelfCollision,
        FailureReason::JointLimit,
        FailureReason::NotDeep,
        FailureReason::OutsideRails,
        FailureReason::BottomInterference,
        FailureReason::NotHeld,
        FailureReason::OverTimeBudget,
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
            FailureReason::OutsideRails => "outside-rails",
            FailureReason::BottomInterference => "bottom-interference",
            FailureReason::NotHeld => "not-held",
            FailureReason::OverTimeBudget => "over-time-budget",
        }
    }
}

/// A failure and what exactly happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The kind of failure, as the trials summary counts them.
    pub reason: FailureReason,
    /// What exactly happened, in one line.
    pub detail: String,
}

/// Where the true rung sat in the claw at the end of insertion (m; TCP frame, at the claw's
/// middle plane), and how the lift carried it.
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
    /// Where the claw's middle plane crosses the rung, from the rung's middle along its axis.
    pub along_rung_m: f64,
    /// How far the claw rose through the lift (world z of the TCP).
    #[serde(default)]
    pub lift_m: f64,
    /// How far the lower tine lifted the rung by the end of the lift (0: it never reached it).
    #[serde(default)]
    pub rung_raised_m: f64,
}

impl HookFigures {
    /// How far the rung's axis sat above the middle of the throat (m; negative: below): the
    /// claw's error across the rung where the tines leave it the least room.
    ///
    /// ```
    /// let f = rung_sim::HookFigures {
    ///     rung: 1, lower_gap_m: 0.006, upper_gap_m: 0.002, axis_past_tips_m: 0.08,
    ///     bottom_interference_m: -0.005, along_rung_m: 0.0, lift_m: 0.02, rung_raised_m: 0.01,
    /// };
    /// assert!((f.seat_offset_m() - 0.002).abs() < 1e-12);
    /// ```
    pub fn seat_offset_m(&self) -> f64 {
        0.5 * (self.lower_gap_m - self.upper_gap_m)
    }
}

/// The verdict on one executed hook.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// `None`: a successful hook.
    pub failure: Option<Failure>,
    /// Present when an insertion was executed with a rung near the throat.
    pub figures: Option<HookFigures>,
}

/// What a hook must achieve: the facts' numbers (docs/robot.md, "A successful hook"), fixed
/// here rather than read from any config the robot's side owns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgeCriteria {
    /// The claw must rise at least this much through the lift (m).
    pub lift_m: f64,
    /// The throat bottom may press into the rung by at most this much (m).
    pub max_bottom_interference_m: f64,
}

impl JudgeCriteria {
    /// The criteria of a successful hook: a 10 mm lift, at most 2 mm of throat-bottom
    /// interference.
    pub const FACTS: JudgeCriteria = JudgeCriteria { lift_m: 0.010, max_bottom_interference_m: 0.002 };
}

/// The judge: the robot's true geometry.
#[derive(Debug, Clone)]
pub struct Judge {
    model: RobotModel,
    chain: Chain,
    arm_slots: Vec<usize>,
    /// Links that move with the arm: what can reach the floor.
    arm_links: Vec<usize>,
    collisions: CollisionModel,
    claw: ClawGeometry,
    claw_link: usize,
    tcp_link: usize,
    criteria: JudgeCriteria,
    floor: Obstacle,
}

fn fail<T>(reason: FailureReason, detail: String) -> Result<T, Failure> {
    Err(Failure { reason, detail })
}

/// The floor as an obstacle: a slab whose top face is z = 0.
fn floor() -> Obstacle {
    Obstacle {
        name: "floor".into(),
        shape: rung_robot::Shape::Box { half_extents: nalgebra::Vector3::new(50.0, 50.0, 0.5) },
        pose: Isometry3::translation(0.0, 0.0, -0.5),
    }
}

impl Judge {
    /// A judge for the true robot `model` with the frames of `robot`, its claw's boxes named as
    /// in `claw`, judging by `criteria`.
    pub fn new(
        model: &RobotModel,
        robot: &RobotConfig,
        claw: &ClawConfig,
        criteria: JudgeCriteria,
    ) -> Result<Self, SimError> {
        let chain = model.chain(&robot.frames.arm_root_link, &robot.frames.tcp_link)?;
        let arm_slots = chain
            .model_joints()
            .iter()
            .map(|&j| {
                model.slot_of(j).ok_or_else(|| SimError::InvalidScene { message: "an arm joint has no slot".into() })
            })
            .collect::<Result<_, _>>()?;
        let arm_links = (0..model.links().len()).filter(|&l| chain.moves(model, l)).collect();
        let claw = ClawGeometry::from_model(model, claw, &robot.frames.tcp_link)?;
        Ok(Judge {
            claw_link: claw.claw_link,
            tcp_link: model.link_index(&robot.frames.tcp_link)?,
            collisions: CollisionModel::new(model),
            model: model.clone(),
            chain,
            arm_slots,
            arm_links,
            claw,
            criteria,
            floor: floor(),
        })
    }

    /// The judge of this arm as built: each arm joint `link_length_m[k]` (m) farther from its
    /// parent than the model says (the k-th joint of the arm's chain).
    pub fn as_built(&self, link_length_m: &[f64]) -> Judge {
        let model = self.model.with_link_length_errors(self.chain.model_joints(), link_length_m);
        Judge { model, ..self.clone() }
    }

    /// The claw's geometry the judge uses.
    pub fn claw(&self) -> &ClawGeometry {
        &self.claw
    }

    /// Every link's true pose (world) for a logged sample.
    pub fn link_poses(&self, sample: &MotionSample) -> Vec<Isometry3<f64>> {
        self.link_poses_at(&sample.base_true, &sample.arm_true)
    }

    /// Every link's pose (world) with the base at `base` and the arm's joints at `arm`.
    pub fn link_poses_at(&self, base: &Pose2, arm: &[f64]) -> Vec<Isometry3<f64>> {
        let mut q = vec![0.0; self.model.dof()];
        for (&s, &v) in self.arm_slots.iter().zip(arm) {
            q[s] = v;
        }
        let base = base.isometry();
        let poses = self.model.link_poses(&q).unwrap_or_default();
        poses.iter().map(|p| base * p).collect()
    }

    /// Whether a rung of `world` lies in the claw's throat, inside the tine tips, with the base
    /// at `base` and the arm's joints at `arm` (true): an insertion's end, which a controller
    /// that receives bare trajectories tells from the moves before it by where the claw ends.
    pub fn holds_a_rung(&self, base: &Pose2, arm: &[f64], world: &TrialWorld) -> bool {
        let Some(tcp) = self.link_poses_at(base, arm).get(self.tcp_link).copied() else { return false };
        world.rungs.iter().any(|r| self.figures(&tcp, r).is_some_and(|f| f.axis_past_tips_m > 0.0))
    }

    /// The links that move with the arm's joints.
    pub fn arm_links(&self) -> &[usize] {
        &self.arm_links
    }

    /// Judges an executed hook (the log of every motion of the trial, in order) in `world`.
    pub fn judge(&self, log: &[MotionSample], world: &TrialWorld) -> Verdict {
        let Some(end) = log.iter().rposition(|s| s.phase == Phase::Insertion) else {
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
        let mut figures = world.nearest_rung(&mouth).and_then(|(rung, _)| self.figures(&tcp, rung));
        let hooked = figures.map(|f| f.rung);
        let failure = self.check_motion(log, world, hooked).err().or_else(|| match &mut figures {
            None => Some(Failure {
                reason: FailureReason::NotDeep,
                detail: "no rung lies across the throat at the end of insertion".into(),
            }),
            Some(f) => self.check_seat(f, world).and_then(|()| self.check_lift(f, world, &log[end..])).err(),
        });
        Verdict { failure, figures }
    }

    /// The claw's middle plane against `rung` with the rung's axis at `centre`, in the TCP
    /// frame: (along the insert axis, along the open axis, along the rung from its middle).
    fn crossing(&self, tcp: &Isometry3<f64>, rung: &RungGeometry, centre: &Point3<f64>) -> Option<(f64, f64, f64)> {
        let c = &self.claw;
        let local = tcp.inverse_transform_point(centre).coords;
        let axis = tcp.inverse_transform_vector(&rung.axis);
        let across = axis.dot(&c.rung_axis);
        if across.abs() < 0.5 {
            return None;
        }
        let t = local.dot(&c.rung_axis) / across;
        let p = local - axis * t;
        Some((p.dot(&c.insert_axis), p.dot(&c.open_axis), -t))
    }

    /// Where `rung` crosses the claw's middle plane, if near the throat.
    fn figures(&self, tcp: &Isometry3<f64>, rung: &RungGeometry) -> Option<HookFigures> {
        let c = &self.claw;
        let (x, z, along) = self.crossing(tcp, rung, &rung.centre)?;
        let r = 0.5 * rung.diameter_m;
        if x < c.bottom_face_m - r || x > c.tips_m + r || z < c.lower_face_m() - r || z > c.upper_face_m() + r {
            return None;
        }
        Some(HookFigures {
            rung: rung.index,
            lower_gap_m: z - r - c.lower_face_m(),
            upper_gap_m: c.upper_face_m() - (z + r),
            axis_past_tips_m: c.tips_m - x,
            bottom_interference_m: c.bottom_face_m + r - x,
            along_rung_m: along,
            lift_m: 0.0,
            rung_raised_m: 0.0,
        })
    }

    /// Criterion 1's rails and criterion 2 from the seat at the end of insertion.
    fn check_seat(&self, f: &HookFigures, world: &TrialWorld) -> Result<(), Failure> {
        let rung = &world.rungs[f.rung];
        let r = 0.5 * rung.diameter_m;
        let free = rung.free_half_length_m - self.claw.half_width_m;
        if f.along_rung_m.abs() > free {
            return fail(
                FailureReason::OutsideRails,
                format!(
                    "the claw crossed rung {} {:.0} mm from its middle; its {:.0} mm wide fork fits only within {:.0} mm between the rails",
                    f.rung,
                    f.along_rung_m.abs() * 1e3,
                    2.0 * self.claw.half_width_m * 1e3,
                    free.max(0.0) * 1e3
                ),
            );
        }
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
        let allowed = self.criteria.max_bottom_interference_m;
        if f.bottom_interference_m > allowed + TOUCH_TOLERANCE_M {
            return fail(
                FailureReason::BottomInterference,
                format!(
                    "the throat bottom pressed {:.1} mm into rung {} (at most {:.1} mm)",
                    f.bottom_interference_m * 1e3,
                    f.rung,
                    allowed * 1e3
                ),
            );
        }
        Ok(())
    }

    /// Criterion 3, the lift simulated: the ladder rests on the floor against the wall, so the
    /// rung can rise (carried by the lower tine) but not move sideways. At each logged period
    /// of the lift the rung sits at its true place raised just enough not to pass through the
    /// lower tine; once carried, its axis must stay over the tine. `log` starts at the end of
    /// insertion.
    fn check_lift(&self, f: &mut HookFigures, world: &TrialWorld, log: &[MotionSample]) -> Result<(), Failure> {
        let rung = &world.rungs[f.rung];
        let r = 0.5 * rung.diameter_m;
        let c = &self.claw;
        let tcp_z = |s: &MotionSample| self.link_poses(s)[self.tcp_link].translation.vector.z;
        let start_z = log.first().map(tcp_z).unwrap_or_default();
        let lift: Vec<&MotionSample> = log.iter().filter(|s| s.phase == Phase::Lift).collect();
        if lift.is_empty() {
            return fail(FailureReason::NotHeld, "no lift was executed".into());
        }
        let mut raised = 0.0_f64;
        let mut carried = false;
        for s in &lift {
            let tcp = self.link_poses(s)[self.tcp_link];
            // The lower gap of the rung at rest, and how fast raising it opens the gap.
            let Some((_, z0, _)) = self.crossing(&tcp, rung, &rung.centre) else {
                return fail(FailureReason::NotHeld, format!("rung {} turned out of the claw during the lift", f.rung));
            };
            let gap = z0 - r - c.lower_face_m();
            let up = tcp.inverse_transform_vector(&nalgebra::Vector3::z()).dot(&c.open_axis);
            raised = if gap >= 0.0 {
                0.0
            } else if up > 0.3 {
                -gap / up
            } else {
                return fail(
                    FailureReason::NotHeld,
                    format!(
                        "the lower tine pressed on rung {} tilted {:.0} deg from level: it cannot carry it",
                        f.rung,
                        up.acos().to_degrees()
                    ),
                );
            };
            if raised <= 0.0 {
                continue;
            }
            carried = true;
            let centre = rung.centre + nalgebra::Vector3::z() * raised;
            let Some((x, _, _)) = self.crossing(&tcp, rung, &centre) else { continue };
            if x > c.tips_m {
                return fail(
                    FailureReason::NotHeld,
                    format!(
                        "rung {} slipped off the lower tine during the lift at t = {:.2} s: its axis {:.1} mm beyond the tine tips",
                        f.rung,
                        s.t_s,
                        (x - c.tips_m) * 1e3
                    ),
                );
            }
        }
        f.lift_m = lift.last().map_or(0.0, |s| tcp_z(s) - start_z);
        f.rung_raised_m = raised;
        if f.lift_m < self.criteria.lift_m - TOUCH_TOLERANCE_M {
            return fail(
                FailureReason::NotHeld,
                format!(
                    "the claw rose {:.1} mm through the lift, less than {:.0} mm",
                    f.lift_m * 1e3,
                    self.criteria.lift_m * 1e3
                ),
            );
        }
        if !carried || raised <= 0.0 {
            return fail(
                FailureReason::NotHeld,
                format!(
                    "rung {} sat {:.1} mm above the lower tine: the {:.1} mm lift does not reach it",
                    f.rung,
                    f.lower_gap_m * 1e3,
                    f.lift_m * 1e3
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
        let floor = self.collisions.distance_to(&poses, &self.arm_links, &self.floor).map_err(touching)?;
        if floor < TOUCH_TOLERANCE_M {
            let lowest = self
                .arm_links
                .iter()
                .map(|&l| (l, self.collisions.distance_to(&poses, &[l], &self.floor).unwrap_or(f64::INFINITY)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or("the arm", |(l, _)| self.model.links()[l].name.as_str());
            return fail(FailureReason::Collision, at(format!("{lowest} touched the floor")));
        }
        let Some(target) = target else { return Ok(()) };
        for contact in self.collisions.obstacle_contacts(&poses, std::slice::from_ref(target)).map_err(touching)? {
            if contact.first != self.model.links()[self.claw_link].name {
                return fail(FailureReason::Collision, at(format!("{} touched {}", contact.first, contact.second)));
            }
        }
        for (part, depth) in self.claw.part_penetrations(&poses[self.claw_link], target) {
            let allowed = match part {
                ClawPart::LowerTine if s.phase == Phase::Lift => f64::INFINITY,
                ClawPart::ThroatBottom => self.criteria.max_bottom_interference_m,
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
