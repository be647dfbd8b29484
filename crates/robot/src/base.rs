//! The differential base: the unicycle model with wheel radius and tread from the URDF,
//! wheel limits from the config, turn-drive-turn and smooth paths between two poses, and
//! odometry integration.

use std::f64::consts::PI;

use crate::config::BaseLimits;
use crate::errors::{Result, RobotError};
use crate::joint::JointKind;
use crate::link::Shape;
use crate::model::RobotModel;

/// A planar pose on the floor (REP-105 `odom` or `map`): metres and radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose2 {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad), counter-clockwise from x.
    pub theta: f64,
}

impl Pose2 {
    /// A pose.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// The pose as a 3-D isometry on the floor (z = 0, yaw `theta`).
    ///
    /// ```
    /// let p = rung_robot::Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2).isometry();
    /// let ahead = p * nalgebra::Point3::new(1.0, 0.0, 0.0);
    /// assert!((ahead - nalgebra::Point3::new(1.0, 3.0, 0.0)).norm() < 1e-12);
    /// ```
    pub fn isometry(&self) -> nalgebra::Isometry3<f64> {
        nalgebra::Isometry3::new(nalgebra::Vector3::new(self.x, self.y, 0.0), nalgebra::Vector3::z() * self.theta)
    }

    /// `other` seen from this pose (this pose's inverse composed with `other`).
    ///
    /// ```
    /// use rung_robot::Pose2;
    /// let a = Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2);
    /// let d = a.relative(&Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2));
    /// assert!((d.x - 1.0).abs() < 1e-12 && d.y.abs() < 1e-12 && d.theta.abs() < 1e-12);
    /// ```
    pub fn relative(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (other.x - self.x, other.y - self.y);
        Pose2::new(c * dx + s * dy, -s * dx + c * dy, wrap(other.theta - self.theta))
    }

    /// The pose a share `k` (0 to 1) of the way from this one to `other` (heading along the
    /// shorter turn).
    ///
    /// ```
    /// use rung_robot::Pose2;
    /// let a = Pose2::new(0.0, 0.0, 3.0);
    /// let m = a.lerp(&Pose2::new(2.0, 0.0, -3.0), 0.5);
    /// assert!((m.x - 1.0).abs() < 1e-12 && (m.theta.abs() - std::f64::consts::PI).abs() < 1e-9);
    /// ```
    pub fn lerp(&self, other: &Pose2, k: f64) -> Pose2 {
        let turn = wrap(other.theta - self.theta);
        Pose2::new(self.x + k * (other.x - self.x), self.y + k * (other.y - self.y), wrap(self.theta + k * turn))
    }
}

/// `a` wrapped into (-pi, pi].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

/// Wheel radius and tread, read from the URDF's two continuous wheel joints.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffDriveGeometry {
    /// Drive wheel radius (m): the radius of the wheel link's cylinder.
    pub wheel_radius_m: f64,
    /// Distance between the wheels' contact points (m): between the joint origins.
    pub tread_m: f64,
    /// The left (+y) wheel joint.
    pub left_wheel_joint: String,
    /// The right (-y) wheel joint.
    pub right_wheel_joint: String,
}

impl DiffDriveGeometry {
    /// Finds the two continuous joints whose child links carry a cylinder (the drive wheels).
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let g = rung_robot::DiffDriveGeometry::from_model(&robot).unwrap();
    /// assert_eq!((g.wheel_radius_m, g.tread_m), (0.0725, 0.30));
    /// ```
    pub fn from_model(model: &RobotModel) -> Result<Self> {
        let poses = model.link_poses(&vec![0.0; model.dof()])?;
        let mut wheels = Vec::new();
        for j in model.joints().iter().filter(|j| j.kind == JointKind::Continuous) {
            let radius = model.links()[j.child].collisions.iter().find_map(|c| match c.shape {
                Shape::Cylinder { radius, .. } => Some(radius),
                _ => None,
            });
            if let Some(r) = radius {
                wheels.push((j, r, poses[j.child].translation.vector));
            }
        }
        let invalid = |reason: String| RobotError::UrdfInvalid { path: model.source().to_path_buf(), reason };
        if wheels.len() != 2 {
            return Err(invalid(format!(
                "a differential base needs exactly two continuous joints with cylinder wheels, found {}",
                wheels.len()
            )));
        }
        wheels.sort_by(|a, b| b.2.y.total_cmp(&a.2.y));
        let (left, right) = (&wheels[0], &wheels[1]);
        if (left.1 - right.1).abs() > 1e-9 {
            return Err(invalid(format!("wheels `{}` and `{}` have different radii", left.0.name, right.0.name)));
        }
        let tread = (left.2 - right.2).norm();
        if tread <= 0.0 {
            return Err(invalid("the two wheel joints are at the same place".into()));
        }
        Ok(Self {
            wheel_radius_m: left.1,
            tread_m: tread,
            left_wheel_joint: left.0.name.clone(),
            right_wheel_joint: right.0.name.clone(),
        })
    }
}

/// The unicycle model of the base with its wheel limits.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffDrive {
    /// Wheel radius and tread.
    pub geometry: DiffDriveGeometry,
    /// Wheel speed and acceleration limits.
    pub limits: BaseLimits,
}

/// One sample of a base trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseSample {
    /// Time since the start (s).
    pub t: f64,
    /// The pose at that time.
    pub pose: Pose2,
    /// Forward speed (m/s).
    pub v: f64,
    /// Turn rate (rad/s).
    pub omega: f64,
}

/// A timed base motion, sampled densely enough to interpolate linearly.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseTrajectory {
    /// Samples in time order; the first at t = 0 with zero speed, the last at rest at the goal.
    pub samples: Vec<BaseSample>,
}

impl BaseTrajectory {
    /// The total duration (s).
    pub fn duration(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t)
    }

    /// The sample at time `t` (clamped to the trajectory), linearly interpolated; `None` for
    /// a trajectory without samples.
    pub fn at(&self, t: f64) -> Option<BaseSample> {
        let s = &self.samples;
        let i = s.partition_point(|x| x.t <= t);
        let last = s.last()?;
        if i == 0 {
            return Some(s[0]);
        }
        if i >= s.len() {
            return Some(*last);
        }
        let (a, b) = (&s[i - 1], &s[i]);
        let u = if b.t > a.t { (t - a.t) / (b.t - a.t) } else { 0.0 };
        let lerp = |x: f64, y: f64| x + (y - x) * u;
        Some(BaseSample {
            t,
            pose: Pose2::new(
                lerp(a.pose.x, b.pose.x),
                lerp(a.pose.y, b.pose.y),
                a.pose.theta + wrap(b.pose.theta - a.pose.theta) * u,
            ),
            v: lerp(a.v, b.v),
            omega: lerp(a.omega, b.omega),
        })
    }
}

/// A trapezoidal (or triangular) profile covering `distance` from rest to rest.
#[derive(Clone, Copy, Debug)]
struct Trapezoid {
    distance: f64,
    v_peak: f64,
    accel: f64,
    t_accel: f64,
    t_total: f64,
}

impl Trapezoid {
    fn new(distance: f64, v_max: f64, accel: f64) -> Self {
        let d = distance.abs();
        let v_peak = v_max.min((d * accel).sqrt());
        let t_accel = v_peak / accel;
        let cruise = if v_peak > 0.0 { (d - v_peak * t_accel) / v_peak } else { 0.0 };
        Self { distance: d, v_peak, accel, t_accel, t_total: 2.0 * t_accel + cruise.max(0.0) }
    }

    /// Distance covered and speed at time `t`.
    fn at(&self, t: f64) -> (f64, f64) {
        let t = t.clamp(0.0, self.t_total);
        if t < self.t_accel {
            (0.5 * self.accel * t * t, self.accel * t)
        } else if t > self.t_total - self.t_accel {
            let r = self.t_total - t;
            (self.distance - 0.5 * self.accel * r * r, self.accel * r)
        } else {
            (0.5 * self.accel * self.t_accel * self.t_accel + self.v_peak * (t - self.t_accel), self.v_peak)
        }
    }
}

/// Time step of the samples of a trajectory (s).
const SAMPLE_PERIOD_S: f64 = 0.01;
/// Most samples in one leg of a turn-drive-turn trajectory (10^6: about 2.8 hours).
const MAX_SAMPLES_PER_LEG: f64 = 1e6;
/// Points along a smooth path used for its time parameterisation.
const SMOOTH_PATH_POINTS: usize = 400;

impl DiffDrive {
    /// The base of `model` with `limits`; refuses non-positive limits.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let limits = rung_robot::BaseLimits { max_wheel_speed_rad_per_s: 10.0, max_wheel_acceleration_rad_per_s2: 5.0 };
    /// let base = rung_robot::DiffDrive::from_model(&robot, limits).unwrap();
    /// assert!((base.max_speed_m_per_s() - 0.725).abs() < 1e-12);
    /// ```
    pub fn from_model(model: &RobotModel, limits: BaseLimits) -> Result<Self> {
        Self::new(DiffDriveGeometry::from_model(model)?, limits)
    }

    /// A base from its geometry and limits; refuses non-positive values.
    pub fn new(geometry: DiffDriveGeometry, limits: BaseLimits) -> Result<Self> {
        let check = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RobotError::InvalidParameter { name, value: v, reason: "must be a positive number".into() })
            }
        };
        check("base.max_wheel_speed_rad_per_s", limits.max_wheel_speed_rad_per_s)?;
        check("base.max_wheel_acceleration_rad_per_s2", limits.max_wheel_acceleration_rad_per_s2)?;
        check("wheel_radius_m", geometry.wheel_radius_m)?;
        check("tread_m", geometry.tread_m)?;
        Ok(Self { geometry, limits })
    }

    /// Wheel speeds (left, right) in rad/s for a forward speed (m/s) and a turn rate (rad/s).
    ///
    /// ```
    /// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// # let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// # let limits = rung_robot::BaseLimits { max_wheel_speed_rad_per_s: 10.0, max_wheel_acceleration_rad_per_s2: 5.0 };
    /// let base = rung_robot::DiffDrive::from_model(&robot, limits).unwrap();
    /// let (l, r) = base.wheel_speeds(0.0, 1.0); // turning in place at 1 rad/s
    /// assert!((r - 0.15 / 0.0725).abs() < 1e-12 && (l + r).abs() < 1e-12);
    /// ```
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> (f64, f64) {
        let g = &self.geometry;
        let half = 0.5 * g.tread_m * omega;
        ((v - half) / g.wheel_radius_m, (v + half) / g.wheel_radius_m)
    }

    /// Forward speed (m/s) and turn rate (rad/s) for wheel speeds (rad/s).
    pub fn twist(&self, left: f64, right: f64) -> (f64, f64) {
        let g = &self.geometry;
        (0.5 * g.wheel_radius_m * (left + right), g.wheel_radius_m * (right - left) / g.tread_m)
    }

    /// Top forward speed (m/s) driving straight.
    pub fn max_speed_m_per_s(&self) -> f64 {
        self.limits.max_wheel_speed_rad_per_s * self.geometry.wheel_radius_m
    }

    /// Top turn rate in place (rad/s).
    pub fn max_turn_rate_rad_per_s(&self) -> f64 {
        2.0 * self.max_speed_m_per_s() / self.geometry.tread_m
    }

    /// Turn in place toward the goal, drive straight, turn to the goal's heading; each leg from
    /// rest to rest with trapezoidal wheel speeds within the limits.
    ///
    /// ```
    /// use rung_robot::{BaseLimits, DiffDrive, Pose2, RobotModel};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = RobotModel::from_urdf_file(path).unwrap();
    /// let limits = BaseLimits { max_wheel_speed_rad_per_s: 6.9, max_wheel_acceleration_rad_per_s2: 6.9 };
    /// let base = DiffDrive::from_model(&robot, limits).unwrap();
    /// let traj = base.turn_drive_turn(Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 1.0, 0.0)).unwrap();
    /// let end = traj.samples.last().unwrap().pose;
    /// assert!((end.x - 1.0).abs() < 1e-9 && (end.y - 1.0).abs() < 1e-9 && end.theta.abs() < 1e-9);
    /// ```
    pub fn turn_drive_turn(&self, start: Pose2, goal: Pose2) -> Result<BaseTrajectory> {
        check_poses(start, goal)?;
        let (dx, dy) = (goal.x - start.x, goal.y - start.y);
        let dist = dx.hypot(dy);
        let heading = if dist > 1e-9 { dy.atan2(dx) } else { start.theta };
        let r = self.geometry.wheel_radius_m;
        let half_tread = 0.5 * self.geometry.tread_m;
        let (ws, wa) = (self.limits.max_wheel_speed_rad_per_s, self.limits.max_wheel_acceleration_rad_per_s2);
        let mut samples = vec![BaseSample { t: 0.0, pose: start, v: 0.0, omega: 0.0 }];
        let mut pose = start;
        let mut t0 = 0.0;
        let legs = [(wrap(heading - start.theta), false), (dist, true), (wrap(goal.theta - heading), false)];
        for (amount, straight) in legs {
            if amount.abs() < 1e-12 {
                continue;
            }
            // Wheel angle each wheel turns through (rad), and its profile.
            let wheel_angle = if straight { amount / r } else { amount.abs() * half_tread / r };
            let profile = Trapezoid::new(wheel_angle, ws, wa);
            let sign = amount.signum();
            let from = pose;
            let steps = (profile.t_total / SAMPLE_PERIOD_S).ceil().max(1.0);
            if steps > MAX_SAMPLES_PER_LEG {
                return Err(RobotError::InvalidParameter {
                    name: "base goal",
                    value: dist,
                    reason: format!(
                        "a leg of {:.0} s is too long for one trajectory; plan shorter moves",
                        profile.t_total
                    ),
                });
            }
            let steps = steps as usize;
            for k in 1..=steps {
                let t = profile.t_total * k as f64 / steps as f64;
                let (s, w) = profile.at(t);
                let (p, v, omega) = if straight {
                    let d = s * r;
                    (Pose2::new(from.x + d * from.theta.cos(), from.y + d * from.theta.sin(), from.theta), w * r, 0.0)
                } else {
                    let a = sign * s * r / half_tread;
                    (Pose2::new(from.x, from.y, wrap(from.theta + a)), 0.0, sign * w * r / half_tread)
                };
                samples.push(BaseSample { t: t0 + t, pose: p, v, omega });
            }
            t0 += profile.t_total;
            pose = samples.last().map_or(pose, |s| s.pose);
        }
        if let Some(last) = samples.last_mut() {
            last.pose = Pose2::new(goal.x, goal.y, wrap(goal.theta));
        }
        Ok(BaseTrajectory { samples })
    }

    /// A smooth forward path (a cubic Hermite curve leaving along the start heading and
    /// arriving along the goal heading), timed so that both wheels stay within the speed
    /// and acceleration limits. The wheel acceleration bound neglects the change of curvature
    /// along the path. Refuses goals that would need a cusp (use turn-drive-turn there).
    ///
    /// ```
    /// use rung_robot::{BaseLimits, DiffDrive, Pose2, RobotModel};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = RobotModel::from_urdf_file(path).unwrap();
    /// let limits = BaseLimits { max_wheel_speed_rad_per_s: 6.9, max_wheel_acceleration_rad_per_s2: 6.9 };
    /// let base = DiffDrive::from_model(&robot, limits).unwrap();
    /// let traj = base.smooth_path(Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.3, 0.0)).unwrap();
    /// let end = traj.samples.last().unwrap();
    /// assert!((end.pose.x - 1.0).abs() < 1e-9 && (end.pose.y - 0.3).abs() < 1e-9 && end.v == 0.0);
    /// ```
    pub fn smooth_path(&self, start: Pose2, goal: Pose2) -> Result<BaseTrajectory> {
        check_poses(start, goal)?;
        let (dx, dy) = (goal.x - start.x, goal.y - start.y);
        let l = dx.hypot(dy);
        let refuse = |why: &str| {
            RobotError::Unreachable {
            reason: format!("no smooth forward path from ({:.3}, {:.3}, {:.3}) to ({:.3}, {:.3}, {:.3}): {why}; use turn-drive-turn", start.x, start.y, start.theta, goal.x, goal.y, goal.theta),
        }
        };
        if l < 1e-6 {
            return Err(refuse("the two positions coincide"));
        }
        let (m0x, m0y) = (l * start.theta.cos(), l * start.theta.sin());
        let (m1x, m1y) = (l * goal.theta.cos(), l * goal.theta.sin());
        let n = SMOOTH_PATH_POINTS;
        // Points, headings and curvatures along the curve.
        let mut pts = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let u = i as f64 / n as f64;
            let (u2, u3) = (u * u, u * u * u);
            let (h00, h10, h01, h11) = (2.0 * u3 - 3.0 * u2 + 1.0, u3 - 2.0 * u2 + u, -2.0 * u3 + 3.0 * u2, u3 - u2);
            let (d00, d10, d01, d11) =
                (6.0 * u2 - 6.0 * u, 3.0 * u2 - 4.0 * u + 1.0, -6.0 * u2 + 6.0 * u, 3.0 * u2 - 2.0 * u);
            let (s00, s10, s01, s11) = (12.0 * u - 6.0, 6.0 * u - 4.0, -12.0 * u + 6.0, 6.0 * u - 2.0);
            let x = h00 * start.x + h10 * m0x + h01 * goal.x + h11 * m1x;
            let y = h00 * start.y + h10 * m0y + h01 * goal.y + h11 * m1y;
            let xd = d00 * start.x + d10 * m0x + d01 * goal.x + d11 * m1x;
            let yd = d00 * start.y + d10 * m0y + d01 * goal.y + d11 * m1y;
            let xdd = s00 * start.x + s10 * m0x + s01 * goal.x + s11 * m1x;
            let ydd = s00 * start.y + s10 * m0y + s01 * goal.y + s11 * m1y;
            let speed = xd.hypot(yd);
            if speed < 1e-3 * l {
                return Err(refuse("the curve would stop and reverse"));
            }
            let kappa = (xd * ydd - yd * xdd) / (speed * speed * speed);
            pts.push((x, y, yd.atan2(xd), kappa));
        }
        let r = self.geometry.wheel_radius_m;
        let half_tread = 0.5 * self.geometry.tread_m;
        let (ws, wa) = (self.limits.max_wheel_speed_rad_per_s, self.limits.max_wheel_acceleration_rad_per_s2);
        // Speed and acceleration caps from the outer wheel at each point.
        let cap = |k: f64| 1.0 + k.abs() * half_tread;
        let seg: Vec<f64> = pts.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).collect();
        let mut v: Vec<f64> = pts.iter().map(|p| ws * r / cap(p.3)).collect();
        v[0] = 0.0;
        v[n] = 0.0;
        for i in 0..n {
            let a = wa * r / cap(pts[i].3).max(cap(pts[i + 1].3));
            v[i + 1] = v[i + 1].min((v[i] * v[i] + 2.0 * a * seg[i]).sqrt());
        }
        for i in (0..n).rev() {
            let a = wa * r / cap(pts[i].3).max(cap(pts[i + 1].3));
            v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * a * seg[i]).sqrt());
        }
        let mut samples = Vec::with_capacity(n + 1);
        let mut t = 0.0;
        for i in 0..=n {
            if i > 0 {
                t += 2.0 * seg[i - 1] / (v[i - 1] + v[i]);
            }
            samples.push(BaseSample {
                t,
                pose: Pose2::new(pts[i].0, pts[i].1, pts[i].2),
                v: v[i],
                omega: v[i] * pts[i].3,
            });
        }
        Ok(BaseTrajectory { samples })
    }
}

fn check_poses(start: Pose2, goal: Pose2) -> Result<()> {
    if start.is_finite() && goal.is_finite() {
        Ok(())
    } else {
        Err(RobotError::InvalidParameter {
            name: "base pose",
            value: f64::NAN,
            reason: "start and goal must be finite metres and radians".into(),
        })
    }
}

/// Dead reckoning from wheel rotations.
#[derive(Clone, Debug, PartialEq)]
pub struct Odometry {
    /// The current pose estimate.
    pub pose: Pose2,
    geometry: DiffDriveGeometry,
}

impl Odometry {
    /// Odometry starting at `pose`.
    pub fn new(geometry: DiffDriveGeometry, pose: Pose2) -> Self {
        Self { pose, geometry }
    }

    /// Integrates wheel rotations (rad, left and right, since the last update), exactly for
    /// constant wheel speeds over the interval (a circular arc).
    ///
    /// ```
    /// use rung_robot::{DiffDriveGeometry, Odometry, Pose2};
    /// let g = DiffDriveGeometry { wheel_radius_m: 0.1, tread_m: 0.5, left_wheel_joint: "l".into(), right_wheel_joint: "r".into() };
    /// let mut odo = Odometry::new(g, Pose2::new(0.0, 0.0, 0.0));
    /// // the right wheel rolls 0.25 pi m, the left stands: a quarter circle of radius 0.25 m
    /// odo.update(0.0, 2.5 * std::f64::consts::PI);
    /// assert!((odo.pose.theta - std::f64::consts::PI / 2.0).abs() < 1e-12);
    /// assert!((odo.pose.x - 0.25).abs() < 1e-12 && (odo.pose.y - 0.25).abs() < 1e-12);
    /// ```
    pub fn update(&mut self, d_left_rad: f64, d_right_rad: f64) {
        let g = &self.geometry;
        let ds = 0.5 * g.wheel_radius_m * (d_left_rad + d_right_rad);
        let dth = g.wheel_radius_m * (d_right_rad - d_left_rad) / g.tread_m;
        let th = self.pose.theta;
        if dth.abs() < 1e-9 {
            let mid = th + 0.5 * dth;
            self.pose.x += ds * mid.cos();
            self.pose.y += ds * mid.sin();
        } else {
            let radius = ds / dth;
            self.pose.x += radius * ((th + dth).sin() - th.sin());
            self.pose.y -= radius * ((th + dth).cos() - th.cos());
        }
        self.pose.theta = wrap(th + dth);
    }

    /// Integrates a twist (m/s, rad/s) held for `dt_s` seconds.
    pub fn update_twist(&mut self, v: f64, omega: f64, dt_s: f64) {
        let g = &self.geometry;
        let half = 0.5 * g.tread_m * omega;
        self.update((v - half) / g.wheel_radius_m * dt_s, (v + half) / g.wheel_radius_m * dt_s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_the_distance_within_limits() {
        let p = Trapezoid::new(10.0, 2.0, 1.0);
        assert!((p.t_total - 7.0).abs() < 1e-12); // 2 s up, 3 s cruise, 2 s down
        assert!((p.at(p.t_total).0 - 10.0).abs() < 1e-12);
        let tri = Trapezoid::new(1.0, 2.0, 1.0);
        assert!((tri.v_peak - 1.0).abs() < 1e-12 && (tri.t_total - 2.0).abs() < 1e-12);
    }

    #[test]
    fn wrap_stays_in_range() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
    }
}
