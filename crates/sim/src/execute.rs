//! The simulated robot executing a hook plan: the base rolls its wheels along the planned path
//! while they slip, so the true pose drifts from what odometry integrates; the arm's servos follow
//! the joint trajectory with a first-order lag, on joints whose zero is calibrated only to a
//! small offset. Every control period is logged (true and believed base pose, true joints) for
//! the judge.

use nalgebra::DVector;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rung_plan::HookPlan;
use rung_robot::{DiffDriveGeometry, Odometry, Pose2};
use serde::{Deserialize, Serialize};

/// How the simulated robot deviates from its plan (`[motion]` in config/trials.toml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Each wheel's slip over a trial: its ground travel is its rolled distance times
    /// (1 + s), s drawn per wheel and trial with this standard deviation (fraction).
    pub wheel_slip_std_fraction: f64,
    /// On top, per metre rolled, a random walk of this standard deviation (fraction x sqrt(m)).
    pub wheel_slip_noise_std_per_sqrt_m: f64,
    /// Each arm joint's zero is off by a constant drawn with this standard deviation (rad).
    pub joint_offset_std_rad: f64,
    /// The servos follow their command with this time constant (s).
    pub servo_time_constant_s: f64,
    /// The controllers' period (s).
    pub control_period_s: f64,
    /// After each arm phase the controller waits until the servos are this close (rad).
    pub settle_tolerance_rad: f64,
}

impl MotionConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("motion.wheel_slip_std_fraction", self.wheel_slip_std_fraction),
            ("motion.wheel_slip_noise_std_per_sqrt_m", self.wheel_slip_noise_std_per_sqrt_m),
            ("motion.joint_offset_std_rad", self.joint_offset_std_rad),
            ("motion.servo_time_constant_s", self.servo_time_constant_s),
        ] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(format!("`{name}` = {v}: give a value in [0, 1)"));
            }
        }
        for (name, v) in [
            ("motion.control_period_s", self.control_period_s),
            ("motion.settle_tolerance_rad", self.settle_tolerance_rad),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(format!("`{name}` = {v}: give a value in (0, 1)"));
            }
        }
        Ok(())
    }
}

/// One control period of an execution.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionSample {
    /// Time (s) on the execution's clock.
    pub t_s: f64,
    /// The plan phase (`base path`, `move to pre-insert`, `insertion`, `lift`).
    pub phase: &'static str,
    /// Where base_link truly is (world).
    pub base_true: Pose2,
    /// Where odometry believes it is (odom).
    pub base_odom: Pose2,
    /// The arm's true joint positions (rad).
    pub arm_true: Vec<f64>,
}

/// The robot's state between executions.
#[derive(Debug, Clone)]
pub struct RobotState {
    pub base_true: Pose2,
    pub base_odom: Pose2,
    /// What the servos' encoders read (rad).
    pub arm_encoders: Vec<f64>,
    /// True joint angle minus encoder reading (rad), per joint.
    pub joint_offsets: Vec<f64>,
    /// Per-wheel slip of this trial (fraction), left and right.
    pub slip: (f64, f64),
    /// Metres the wheels have rolled in all (left + right) / 2.
    pub travelled_m: f64,
}

impl RobotState {
    /// A robot at rest at `start` (true = odom), arm encoders at `arm`, its slip and joint offsets
    /// drawn from `rng`.
    pub fn new(start: Pose2, arm: Vec<f64>, motion: &MotionConfig, rng: &mut ChaCha8Rng) -> Self {
        let mut normal = |std: f64| if std > 0.0 { Normal::new(0.0, std).map_or(0.0, |n| n.sample(rng)) } else { 0.0 };
        let slip = (normal(motion.wheel_slip_std_fraction), normal(motion.wheel_slip_std_fraction));
        let joint_offsets = arm.iter().map(|_| normal(motion.joint_offset_std_rad)).collect();
        RobotState { base_true: start, base_odom: start, arm_encoders: arm, joint_offsets, slip, travelled_m: 0.0 }
    }

    /// The arm's true joint positions.
    pub fn arm_true(&self) -> Vec<f64> {
        self.arm_encoders.iter().zip(&self.joint_offsets).map(|(q, o)| q + o).collect()
    }
}

/// Which phases of a plan to execute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Through {
    /// The base path (the arm stowed): the approach, after which the robot re-plans.
    BasePath,
    /// Everything, through the lift.
    Lift,
}

/// Executes `plan` from `state` (which it updates), calling `observe` with the state at each of
/// the plan's observation times during the base path.
pub fn execute(
    plan: &HookPlan,
    through: Through,
    state: &mut RobotState,
    motion: &MotionConfig,
    wheels: &DiffDriveGeometry,
    rng: &mut ChaCha8Rng,
    mut observe: impl FnMut(&RobotState),
) -> Vec<MotionSample> {
    let mut log = Vec::new();
    let dt = motion.control_period_s;
    let alpha = if motion.servo_time_constant_s > 0.0 { 1.0 - (-dt / motion.servo_time_constant_s).exp() } else { 1.0 };
    let mut clock = 0.0;
    let push = |log: &mut Vec<MotionSample>, state: &RobotState, phase: &'static str, clock: f64| {
        log.push(MotionSample {
            t_s: clock,
            phase,
            base_true: state.base_true,
            base_odom: state.base_odom,
            arm_true: state.arm_true(),
        });
    };
    let arm_phase = |name: &'static str, state: &mut RobotState, log: &mut Vec<MotionSample>, clock: &mut f64| {
        let Some(phase) = plan.phase(name) else { return };
        let mut t = phase.start_s;
        let end = plan.arm.positions_at(phase.end_s);
        loop {
            t += dt;
            *clock += dt;
            let target = plan.arm.positions_at(t.min(phase.end_s));
            for (q, r) in state.arm_encoders.iter_mut().zip(&target) {
                *q += alpha * (r - *q);
            }
            push(log, state, name, *clock);
            let settled = DVector::from_row_slice(&state.arm_encoders) - DVector::from_row_slice(&end);
            if t >= phase.end_s && settled.amax() <= motion.settle_tolerance_rad {
                break;
            }
            if t > phase.end_s + 100.0 * motion.servo_time_constant_s.max(dt) {
                break;
            }
        }
    };
    // The base: the wheels roll what each step of the planned path needs, odometry integrates
    // that, and the ground moves the rolled distances times (1 + slip).
    let noise = Normal::new(0.0, 1.0).expect("unit normal");
    let mut observations = plan.observation_poses.iter().peekable();
    for pair in plan.base_path.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let from = Pose2::new(a.pose.x_m, a.pose.y_m, a.pose.theta_rad);
        let to = Pose2::new(b.pose.x_m, b.pose.y_m, b.pose.theta_rad);
        // Each planned step as an arc (ds, dtheta) of the differential drive.
        let step = from.relative(&to);
        let ds = step.x.hypot(step.y) * if step.x < 0.0 { -1.0 } else { 1.0 };
        let half = 0.5 * wheels.tread_m * step.theta;
        let (left, right) = (ds - half, ds + half);
        let walk =
            |d: f64, rng: &mut ChaCha8Rng| motion.wheel_slip_noise_std_per_sqrt_m * d.abs().sqrt() * noise.sample(rng);
        let left_true = left * (1.0 + state.slip.0) + walk(left, rng);
        let right_true = right * (1.0 + state.slip.1) + walk(right, rng);
        // The encoders read the rolled distances; the ground takes the slipped ones.
        let mut truth = Odometry::new(wheels.clone(), state.base_true);
        truth.update(left_true / wheels.wheel_radius_m, right_true / wheels.wheel_radius_m);
        state.base_true = truth.pose;
        let mut odometry = Odometry::new(wheels.clone(), state.base_odom);
        odometry.update(left / wheels.wheel_radius_m, right / wheels.wheel_radius_m);
        state.base_odom = odometry.pose;
        state.travelled_m += 0.5 * (left.abs() + right.abs());
        clock += b.time_from_start_s - a.time_from_start_s;
        push(&mut log, state, "base path", clock);
        while observations.next_if(|o| o.time_from_start_s <= b.time_from_start_s + 1e-9).is_some() {
            observe(state);
        }
    }
    // A plan without base motion still observes where it stands.
    for _ in observations {
        observe(state);
    }
    if through == Through::Lift {
        arm_phase("move to pre-insert", state, &mut log, &mut clock);
        arm_phase("insertion", state, &mut log, &mut clock);
        arm_phase("lift", state, &mut log, &mut clock);
    }
    log
}
