//! The simulated robot: what its wheels and servos truly do with the commands it gets, and what
//! its own sensors report. The wheels slip, so the true pose drifts from what odometry
//! integrates; the servos follow their command with a first-order lag, on joints whose zero is
//! calibrated only to a small offset. Every control period of motion is logged (true and
//! believed base pose, true joints) for the judge.
//!
//! One model for both ways the robot is commanded: in process, the trials' runner hands it a
//! plan's base path and arm phases; on ROS topics, the simulated node steps it by `/cmd_vel`
//! and a joint trajectory each control period.

use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rung_hook::RobotSnapshot;
use rung_plan::{BasePathPoint, JointTrajectory, Phase};
use rung_robot::{DiffDriveGeometry, Odometry, Pose2};
use serde::{Deserialize, Serialize};

use crate::{SimError, TrialFaults};

/// How the simulated robot deviates from its commands (`[motion]` in config/trials.toml).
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
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |message: String| Err(SimError::Config { what: "trials config".into(), message });
        for (name, v) in [
            ("motion.wheel_slip_std_fraction", self.wheel_slip_std_fraction),
            ("motion.wheel_slip_noise_std_per_sqrt_m", self.wheel_slip_noise_std_per_sqrt_m),
            ("motion.joint_offset_std_rad", self.joint_offset_std_rad),
            ("motion.servo_time_constant_s", self.servo_time_constant_s),
        ] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return bad(format!("`{name}` = {v}: give a value in [0, 1)"));
            }
        }
        for (name, v) in [
            ("motion.control_period_s", self.control_period_s),
            ("motion.settle_tolerance_rad", self.settle_tolerance_rad),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return bad(format!("`{name}` = {v}: give a value in (0, 1)"));
            }
        }
        Ok(())
    }
}

/// One control period of the robot's motion.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionSample {
    /// Time (s) on the robot's clock.
    pub t_s: f64,
    /// The phase the motion belongs to.
    pub phase: Phase,
    /// Where base_link truly is (world).
    pub base_true: Pose2,
    /// Where odometry believes it is (odom).
    pub base_odom: Pose2,
    /// The arm's true joint positions (rad).
    pub arm_true: Vec<f64>,
}

/// The simulated robot.
#[derive(Debug, Clone)]
pub struct SimRobot {
    /// Where base_link truly is (world).
    pub base_true: Pose2,
    /// Where odometry believes it is (odom; the world at the start).
    pub base_odom: Pose2,
    /// What the servos' encoders read (rad).
    pub arm_encoders: Vec<f64>,
    /// True joint angle minus encoder reading (rad), per joint.
    pub joint_offsets: Vec<f64>,
    /// Per-wheel slip of this robot (fraction), left and right.
    pub slip: (f64, f64),
    /// The wheels' true radius over the nominal, minus 1 (both wheels).
    pub wheel_radius_error: f64,
    /// Each joint's backlash (rad): the link stays put until the motor has taken it up.
    pub backlash_rad: f64,
    /// Link minus motor position within the backlash, per joint (rad).
    pub backlash_lag: Vec<f64>,
    /// Metres the wheels have rolled in all, (|left| + |right|) / 2.
    pub travelled_m: f64,
    /// The robot's clock (s).
    pub clock_s: f64,
    /// Every control period of motion so far.
    pub log: Vec<MotionSample>,
    /// Where base_link was at the start, truly and by odometry.
    start: (Pose2, Pose2),
    motion: MotionConfig,
    wheels: DiffDriveGeometry,
    rng: ChaCha8Rng,
}

impl SimRobot {
    /// A robot at rest at `start` (true = odom), arm encoders at `arm`; its slip and joint
    /// offsets drawn from a generator seeded with `seed`.
    pub fn new(start: Pose2, arm: Vec<f64>, motion: MotionConfig, wheels: DiffDriveGeometry, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_7a1a);
        let mut normal =
            |std: f64| if std > 0.0 { Normal::new(0.0, std).map_or(0.0, |n| n.sample(&mut rng)) } else { 0.0 };
        let slip = (normal(motion.wheel_slip_std_fraction), normal(motion.wheel_slip_std_fraction));
        let joint_offsets = arm.iter().map(|_| normal(motion.joint_offset_std_rad)).collect();
        let joints = arm.len();
        SimRobot {
            base_true: start,
            base_odom: start,
            arm_encoders: arm,
            joint_offsets,
            slip,
            wheel_radius_error: 0.0,
            backlash_rad: 0.0,
            backlash_lag: vec![0.0; joints],
            travelled_m: 0.0,
            clock_s: 0.0,
            log: Vec::new(),
            start: (start, start),
            motion,
            wheels,
            rng,
        }
    }

    /// This robot with a trial's faults on top of its motion errors: joint zeros, backlash,
    /// wheel slip and radius.
    pub fn with_faults(mut self, faults: &TrialFaults) -> Self {
        for (o, f) in self.joint_offsets.iter_mut().zip(&faults.joint_zero_rad) {
            *o += f;
        }
        self.slip.0 += faults.wheel_slip.0;
        self.slip.1 += faults.wheel_slip.1;
        self.wheel_radius_error = faults.wheel_radius_error;
        self.backlash_rad = faults.backlash_rad;
        self
    }

    /// The arm's true joint positions.
    pub fn arm_true(&self) -> Vec<f64> {
        self.arm_encoders.iter().zip(&self.joint_offsets).zip(&self.backlash_lag).map(|((q, o), b)| q + o + b).collect()
    }

    /// Where base_link was at time `t_s` on the robot's clock, truly and by odometry: the log
    /// interpolated (the clock runs only while the robot moves).
    pub fn pose_at(&self, t_s: f64) -> (Pose2, Pose2) {
        let after = self.log.partition_point(|s| s.t_s <= t_s);
        let before =
            if after == 0 { self.start } else { (self.log[after - 1].base_true, self.log[after - 1].base_odom) };
        let t0 = if after == 0 { 0.0 } else { self.log[after - 1].t_s };
        match self.log.get(after) {
            Some(next) if next.t_s > t0 => {
                let k = ((t_s - t0) / (next.t_s - t0)).clamp(0.0, 1.0);
                (before.0.lerp(&next.base_true, k), before.1.lerp(&next.base_odom, k))
            }
            _ => before,
        }
    }

    /// What the robot's own sensors report: odometry, the encoders, the wheel travel.
    pub fn snapshot(&self) -> RobotSnapshot {
        RobotSnapshot { base_odom: self.base_odom, arm: self.arm_encoders.clone(), travelled_m: self.travelled_m }
    }

    /// Odometry's error: believed minus true position (m).
    pub fn odometry_error_m(&self) -> f64 {
        (self.base_odom.x - self.base_true.x).hypot(self.base_odom.y - self.base_true.y)
    }

    /// The motion settings.
    pub fn motion(&self) -> &MotionConfig {
        &self.motion
    }

    fn push(&mut self, phase: Phase) {
        self.log.push(MotionSample {
            t_s: self.clock_s,
            phase,
            base_true: self.base_true,
            base_odom: self.base_odom,
            arm_true: self.arm_true(),
        });
    }

    /// The wheels roll `left` and `right` metres: the encoders read that and odometry
    /// integrates it; the ground takes the slipped distances.
    fn roll(&mut self, left: f64, right: f64) {
        let noise = Normal::new(0.0, 1.0).expect("unit normal");
        let walk = self.motion.wheel_slip_noise_std_per_sqrt_m;
        let scale = 1.0 + self.wheel_radius_error;
        let left_true = left * scale * (1.0 + self.slip.0) + walk * left.abs().sqrt() * noise.sample(&mut self.rng);
        let right_true = right * scale * (1.0 + self.slip.1) + walk * right.abs().sqrt() * noise.sample(&mut self.rng);
        let r = self.wheels.wheel_radius_m;
        let mut truth = Odometry::new(self.wheels.clone(), self.base_true);
        truth.update(left_true / r, right_true / r);
        self.base_true = truth.pose;
        let mut odometry = Odometry::new(self.wheels.clone(), self.base_odom);
        odometry.update(left / r, right / r);
        self.base_odom = odometry.pose;
        self.travelled_m += 0.5 * (left.abs() + right.abs());
    }

    /// Drives a planned base path: for each planned step the wheels roll what it needs as an
    /// arc, so odometry follows the plan and the truth drifts by the slip. `observe` is called
    /// with the robot at each of `observe_at_s` (times on the path's clock, ascending) once the
    /// base has passed it, and at the end for those beyond the path.
    pub fn drive(&mut self, path: &[BasePathPoint], observe_at_s: &[f64], mut observe: impl FnMut(&SimRobot)) {
        let mut observations = observe_at_s.iter().peekable();
        for pair in path.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let from = Pose2::from(a.pose);
            let step = from.relative(&Pose2::from(b.pose));
            let ds = step.x.hypot(step.y) * if step.x < 0.0 { -1.0 } else { 1.0 };
            let half = 0.5 * self.wheels.tread_m * step.theta;
            self.roll(ds - half, ds + half);
            self.clock_s += b.time_from_start_s - a.time_from_start_s;
            self.push(Phase::BasePath);
            while observations.next_if(|&&t| t <= b.time_from_start_s + 1e-9).is_some() {
                observe(self);
            }
        }
        for _ in observations {
            observe(self);
        }
    }

    /// One control period along a planned base path: the wheels roll the arc from the path's
    /// pose at `from_s` to its pose at `to_s` (times on the path's clock, the poses interpolated
    /// between its points), as [`SimRobot::drive`] rolls each planned step, and the clock
    /// advances by the difference. Returns the twist of that arc, (v m/s, omega rad/s).
    pub fn drive_period(&mut self, path: &[BasePathPoint], from_s: f64, to_s: f64) -> (f64, f64) {
        let dt = to_s - from_s;
        let (Some(from), Some(to)) = (path_pose_at(path, from_s), path_pose_at(path, to_s)) else {
            return (0.0, 0.0);
        };
        let step = from.relative(&to);
        let ds = step.x.hypot(step.y) * if step.x < 0.0 { -1.0 } else { 1.0 };
        let half = 0.5 * self.wheels.tread_m * step.theta;
        self.roll(ds - half, ds + half);
        self.clock_s += dt;
        self.push(Phase::BasePath);
        if dt > 0.0 {
            (ds / dt, step.theta / dt)
        } else {
            (0.0, 0.0)
        }
    }

    /// Runs `phase` of `arm` (its points between `start_s` and `end_s` on the plan's clock):
    /// the servos follow the command each control period until they settle at its end.
    pub fn run_arm(&mut self, arm: &JointTrajectory, phase: Phase, start_s: f64, end_s: f64) {
        let dt = self.motion.control_period_s;
        let end = arm.positions_at(end_s);
        let mut t = start_s;
        loop {
            t += dt;
            self.clock_s += dt;
            self.servo_step(&arm.positions_at(t.min(end_s)), dt);
            self.push(phase);
            let settled = DVector::from_row_slice(&self.arm_encoders) - DVector::from_row_slice(&end);
            if t >= end_s && settled.amax() <= self.motion.settle_tolerance_rad {
                break;
            }
            if t > end_s + 100.0 * self.motion.servo_time_constant_s.max(dt) {
                break;
            }
        }
    }

    /// The servos one control period of `dt` toward `target`.
    fn servo_step(&mut self, target: &[f64], dt: f64) {
        let tau = self.motion.servo_time_constant_s;
        let alpha = if tau > 0.0 { 1.0 - (-dt / tau).exp() } else { 1.0 };
        let half = 0.5 * self.backlash_rad;
        for ((q, r), lag) in self.arm_encoders.iter_mut().zip(target).zip(&mut self.backlash_lag) {
            let step = alpha * (r - *q);
            *q += step;
            // The link stays where it is until the motor's travel has taken up the play.
            *lag = (*lag - step).clamp(-half, half);
        }
    }

    /// Whether the servos are within the settle tolerance of `target` (rad).
    pub fn arm_settled_at(&self, target: &[f64]) -> bool {
        self.arm_encoders.iter().zip(target).all(|(q, r)| (q - r).abs() <= self.motion.settle_tolerance_rad)
    }

    /// One control period of `dt` commanded as a controller would: the base by the twist
    /// `(v, omega)`, the servos toward `arm_target` (the arm `phase`). Logged when anything
    /// moved, under the arm's phase or else [`Phase::BasePath`].
    pub fn step(&mut self, dt: f64, twist: (f64, f64), arm: Option<(&[f64], Phase)>) {
        self.clock_s += dt;
        let (v, omega) = twist;
        let mut phase = None;
        if v != 0.0 || omega != 0.0 {
            let half = 0.5 * self.wheels.tread_m * omega * dt;
            self.roll(v * dt - half, v * dt + half);
            phase = Some(Phase::BasePath);
        }
        if let Some((target, arm_phase)) = arm {
            self.servo_step(target, dt);
            phase = Some(arm_phase);
        }
        if let Some(phase) = phase {
            self.push(phase);
        }
    }
}

/// The pose of a timed base path at `t_s` (s on its clock): interpolated between its points,
/// held at its ends; `None` for an empty path.
pub fn path_pose_at(path: &[BasePathPoint], t_s: f64) -> Option<Pose2> {
    let (first, last) = (path.first()?, path.last()?);
    if t_s <= first.time_from_start_s {
        return Some(first.pose.into());
    }
    if t_s >= last.time_from_start_s {
        return Some(last.pose.into());
    }
    let i = path.partition_point(|p| p.time_from_start_s <= t_s).max(1);
    let (a, b) = (&path[i - 1], &path[i]);
    let s = ((t_s - a.time_from_start_s) / (b.time_from_start_s - a.time_from_start_s).max(1e-12)).clamp(0.0, 1.0);
    let (pa, pb): (Pose2, Pose2) = (a.pose.into(), b.pose.into());
    let turn = pa.relative(&pb).theta;
    Some(Pose2::new(pa.x + s * (pb.x - pa.x), pa.y + s * (pb.y - pa.y), pa.theta + s * turn))
}
