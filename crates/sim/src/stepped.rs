//! The simulated robot carrying out the mission's motions one control period at a time, for a
//! loop that decides between periods whether the motion may go on (the teleop assist's
//! deadman): a plan's base path as the arcs between its poses period by period, an arm phase as
//! the servos following its trajectory until they settle. Stopping takes effect at once: the
//! base gets a zero twist and the arm's goal is dropped, the servos holding where they are.

use std::sync::Arc;

use rung_plan::{HookPlan, Phase};

use crate::SimRobot;

/// The motion under way: which plan, which phase, how far along its clock.
#[derive(Debug, Clone)]
struct Running {
    plan: Arc<HookPlan>,
    phase: Phase,
    /// The plan's clock now (s).
    t_s: f64,
    /// Where the phase starts and ends on the plan's clock (s).
    start_s: f64,
    end_s: f64,
}

/// What one control period did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// Nothing was moving; the clock advanced.
    Idle,
    /// The motion goes on.
    Running,
    /// The motion just finished (the base at its path's end, or the servos settled).
    Done,
}

/// One motion at a time, advanced a control period per [`MotionStepper::step`].
#[derive(Debug, Clone, Default)]
pub struct MotionStepper {
    running: Option<Running>,
    twist: (f64, f64),
}

impl MotionStepper {
    /// Nothing under way.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts driving `plan`'s base path from its beginning.
    pub fn drive(&mut self, plan: Arc<HookPlan>) {
        let start_s = plan.base_path.first().map_or(0.0, |p| p.time_from_start_s);
        let end_s = plan.base_path.last().map_or(start_s, |p| p.time_from_start_s);
        self.running = Some(Running { plan, phase: Phase::BasePath, t_s: start_s, start_s, end_s });
    }

    /// Starts the arm's `phase` of `plan`; an error naming the phase when the plan has none.
    pub fn arm(&mut self, plan: Arc<HookPlan>, phase: Phase) -> Result<(), String> {
        let Some(timing) = plan.phase(phase) else {
            return Err(format!("the plan has no {phase} phase"));
        };
        let (start_s, end_s) = (timing.start_s, timing.end_s);
        self.running = Some(Running { plan, phase, t_s: start_s, start_s, end_s });
        self.twist = (0.0, 0.0);
        Ok(())
    }

    /// Stops whatever moves: a zero twist, the arm's goal dropped (the servos hold).
    pub fn stop(&mut self) {
        self.running = None;
        self.twist = (0.0, 0.0);
    }

    /// Whether a motion is under way.
    pub fn is_moving(&self) -> bool {
        self.running.is_some()
    }

    /// The base's twist over the last period, (v m/s, omega rad/s): zero unless it drove.
    pub fn twist(&self) -> (f64, f64) {
        self.twist
    }

    /// The phase under way and the fraction of it done (0 to 1).
    pub fn progress(&self) -> Option<(Phase, f64)> {
        self.running.as_ref().map(|r| {
            let span = (r.end_s - r.start_s).max(1e-9);
            (r.phase, ((r.t_s - r.start_s) / span).clamp(0.0, 1.0))
        })
    }

    /// One control period of `robot` (its motion config's period): the base along the path, or
    /// the servos toward the trajectory, or only the clock when nothing moves.
    pub fn step(&mut self, robot: &mut SimRobot) -> StepOutcome {
        let dt = robot.motion().control_period_s;
        let Some(r) = &mut self.running else {
            robot.step(dt, (0.0, 0.0), None);
            return StepOutcome::Idle;
        };
        if r.phase == Phase::BasePath {
            let to_s = (r.t_s + dt).min(r.end_s);
            self.twist = if to_s > r.t_s { robot.drive_period(&r.plan.base_path, r.t_s, to_s) } else { (0.0, 0.0) };
            if to_s <= r.t_s {
                robot.step(dt, (0.0, 0.0), None);
            }
            r.t_s = to_s;
            if r.t_s >= r.end_s {
                self.stop();
                return StepOutcome::Done;
            }
            return StepOutcome::Running;
        }
        r.t_s += dt;
        let target = r.plan.arm.positions_at(r.t_s.min(r.end_s));
        robot.step(dt, (0.0, 0.0), Some((&target, r.phase)));
        let end = r.plan.arm.positions_at(r.end_s);
        let servo_lag = robot.motion().servo_time_constant_s.max(dt);
        if r.t_s >= r.end_s && (robot.arm_settled_at(&end) || r.t_s > r.end_s + 100.0 * servo_lag) {
            self.stop();
            return StepOutcome::Done;
        }
        StepOutcome::Running
    }
}
