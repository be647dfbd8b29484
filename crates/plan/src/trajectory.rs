//! Timed joint trajectories (the shape of `trajectory_msgs/JointTrajectory`) and their time
//! parameterisation within velocity and acceleration limits; CSV input and output.
//!
//! A segment is a piecewise-linear path in joint space through waypoints `q_k`, parameterised by
//! its joint-space arc length `s`. The path speed `ds/dt` follows one trapezoid (rest to rest),
//! synchronised across joints: with `D_j` the largest `|dq_j/ds|` and `C_j` the largest
//! `|d2q_j/ds2|` (finite differences at the waypoints), the peak path speed is
//! `min_j min(v_j / D_j, sqrt(a / (2 C_j)))` and the path acceleration `min_j a / (2 D_j)`, so
//! each joint's velocity stays within `v_j` and its acceleration (path-acceleration and
//! curvature terms, half the budget each) within `a`.

use std::io::{Read, Write};

use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result};

/// One point of a joint trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Joint positions (rad), in `JointTrajectory::joint_names` order.
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s^2).
    pub accelerations: Vec<f64>,
    /// Time from the start of the plan (s).
    pub time_from_start_s: f64,
}

/// A timed joint trajectory: what `trajectory_msgs/JointTrajectory` carries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// The URDF joint names, root first.
    pub joint_names: Vec<String>,
    /// Points with strictly increasing times.
    pub points: Vec<TrajectoryPoint>,
}

/// A rest-to-rest trapezoid in a path parameter.
#[derive(Clone, Copy, Debug)]
struct Trapezoid {
    length: f64,
    v: f64,
    a: f64,
    t_acc: f64,
    total: f64,
}

impl Trapezoid {
    fn new(length: f64, v_max: f64, a_max: f64) -> Self {
        let v = v_max.min((length * a_max).sqrt());
        let t_acc = v / a_max;
        let cruise = if v > 0.0 { (length - v * t_acc) / v } else { 0.0 };
        Self { length, v, a: a_max, t_acc, total: 2.0 * t_acc + cruise.max(0.0) }
    }

    /// The time at which the parameter reaches `s`, and the speed and acceleration then.
    fn at_distance(&self, s: f64) -> (f64, f64, f64) {
        let s = s.clamp(0.0, self.length);
        let s_acc = 0.5 * self.a * self.t_acc * self.t_acc;
        if s <= 0.0 {
            (0.0, 0.0, self.a)
        } else if s >= self.length {
            (self.total, 0.0, -self.a)
        } else if s < s_acc {
            let t = (2.0 * s / self.a).sqrt();
            (t, self.a * t, self.a)
        } else if s > self.length - s_acc {
            let r = (2.0 * (self.length - s) / self.a).sqrt();
            (self.total - r, self.a * r, -self.a)
        } else {
            (self.t_acc + (s - s_acc) / self.v, self.v, 0.0)
        }
    }
}

/// Times a joint path through `waypoints` from rest to rest within `velocity_limits` (rad/s per
/// joint) and `acceleration_limit` (rad/s^2), starting at `t0` (s). Consecutive duplicate
/// waypoints are dropped; a path that does not move gives a single point at rest.
///
/// ```
/// let pts = rung_plan::time_path(&[vec![0.0, 0.0], vec![1.0, 0.5]], &[1.0, 1.0], 2.0, 0.0);
/// // joint 0 leads: 1 rad at up to 1 rad/s with 1 rad/s^2 (half of 2 for the path acceleration)
/// let end = pts.last().unwrap();
/// assert!((end.time_from_start_s - 2.0).abs() < 1e-12 && end.positions == vec![1.0, 0.5]);
/// ```
pub fn time_path(
    waypoints: &[Vec<f64>],
    velocity_limits: &[f64],
    acceleration_limit: f64,
    t0: f64,
) -> Vec<TrajectoryPoint> {
    let mut q: Vec<&Vec<f64>> = Vec::with_capacity(waypoints.len());
    for w in waypoints {
        if q.last().is_none_or(|l| dist(l, w) > 1e-12) {
            q.push(w);
        }
    }
    let Some(first) = q.first() else {
        return Vec::new();
    };
    let n = first.len();
    let rest = |p: &Vec<f64>, t: f64| TrajectoryPoint {
        positions: p.clone(),
        velocities: vec![0.0; n],
        accelerations: vec![0.0; n],
        time_from_start_s: t,
    };
    if q.len() == 1 {
        return vec![rest(first, t0)];
    }
    let ds: Vec<f64> = q.windows(2).map(|w| dist(w[0], w[1])).collect();
    let dirs: Vec<Vec<f64>> =
        q.windows(2).zip(&ds).map(|(w, d)| (0..n).map(|j| (w[1][j] - w[0][j]) / d).collect()).collect();
    let mut s = vec![0.0];
    for d in &ds {
        s.push(s.last().copied().unwrap_or(0.0) + d);
    }
    let mut v_path = f64::INFINITY;
    let mut a_path = f64::INFINITY;
    for j in 0..n {
        let d_j = dirs.iter().map(|m| m[j].abs()).fold(0.0, f64::max);
        let c_j = (1..dirs.len())
            .map(|k| (dirs[k][j] - dirs[k - 1][j]).abs() / (0.5 * (ds[k - 1] + ds[k])))
            .fold(0.0, f64::max);
        if d_j > 0.0 {
            v_path = v_path.min(velocity_limits[j] / d_j);
            a_path = a_path.min(0.5 * acceleration_limit / d_j);
        }
        if c_j > 0.0 {
            v_path = v_path.min((0.5 * acceleration_limit / c_j).sqrt());
        }
    }
    let profile = Trapezoid::new(s[s.len() - 1], v_path, a_path);
    (0..q.len())
        .map(|k| {
            let tangent: Vec<f64> = if k == 0 {
                dirs[0].clone()
            } else if k == dirs.len() {
                dirs[k - 1].clone()
            } else {
                (0..n).map(|j| 0.5 * (dirs[k - 1][j] + dirs[k][j])).collect()
            };
            let (t, sd, sdd) = profile.at_distance(s[k]);
            let at_rest = k == 0 || k == dirs.len();
            TrajectoryPoint {
                positions: q[k].clone(),
                velocities: if at_rest { vec![0.0; n] } else { tangent.iter().map(|m| m * sd).collect() },
                accelerations: tangent.iter().map(|m| m * sdd).collect(),
                time_from_start_s: t0 + t,
            }
        })
        .collect()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

impl JointTrajectory {
    /// The trajectory's duration (s).
    pub fn duration_s(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.time_from_start_s)
    }

    /// The commanded positions at `t_s` (s from the start): cubic Hermite between the two
    /// points around it (their positions and velocities), held before the first point and after
    /// the last. Empty for an empty trajectory.
    ///
    /// ```
    /// let t = rung_plan::JointTrajectory {
    ///     joint_names: vec!["joint1".into()],
    ///     points: rung_plan::time_path(&[vec![0.0], vec![0.3]], &[1.0], 2.0, 0.0),
    /// };
    /// assert_eq!(t.positions_at(-1.0), vec![0.0]);
    /// assert!((t.positions_at(t.duration_s())[0] - 0.3).abs() < 1e-12);
    /// let mid = t.positions_at(0.5 * t.duration_s())[0];
    /// assert!((mid - 0.15).abs() < 1e-9); // a symmetric profile is half way at half time
    /// ```
    pub fn positions_at(&self, t_s: f64) -> Vec<f64> {
        let (Some(first), Some(last)) = (self.points.first(), self.points.last()) else {
            return Vec::new();
        };
        if t_s <= first.time_from_start_s {
            return first.positions.clone();
        }
        if t_s >= last.time_from_start_s {
            return last.positions.clone();
        }
        let k = self.points.partition_point(|p| p.time_from_start_s <= t_s);
        // Times that are not increasing (or not numbers) leave no pair around `t_s`: hold the end.
        let (Some(a), Some(b)) = (k.checked_sub(1).and_then(|i| self.points.get(i)), self.points.get(k)) else {
            return last.positions.clone();
        };
        let h = b.time_from_start_s - a.time_from_start_s;
        let s = (t_s - a.time_from_start_s) / h;
        let (h00, h10, h01, h11) = (
            2.0 * s.powi(3) - 3.0 * s * s + 1.0,
            s.powi(3) - 2.0 * s * s + s,
            -2.0 * s.powi(3) + 3.0 * s * s,
            s.powi(3) - s * s,
        );
        // A trajectory without velocities (a ROS one may carry positions only) starts and ends
        // each segment at rest.
        let velocity = |p: &TrajectoryPoint, j: usize| p.velocities.get(j).copied().unwrap_or(0.0);
        a.positions
            .iter()
            .zip(&b.positions)
            .enumerate()
            .map(|(j, (qa, qb))| h00 * qa + h10 * h * velocity(a, j) + h01 * qb + h11 * h * velocity(b, j))
            .collect()
    }

    /// Appends points, dropping a first point that repeats the last one's time.
    pub fn append(&mut self, points: Vec<TrajectoryPoint>) {
        for p in points {
            match self.points.last() {
                Some(l) if p.time_from_start_s <= l.time_from_start_s + 1e-12 => {}
                _ => self.points.push(p),
            }
        }
    }

    /// Writes the trajectory as CSV: `time_from_start_s`, then `<joint>_position_rad`,
    /// `<joint>_velocity_rad_per_s` and `<joint>_acceleration_rad_per_s2` per joint.
    ///
    /// ```
    /// let t = rung_plan::JointTrajectory {
    ///     joint_names: vec!["joint1".into()],
    ///     points: rung_plan::time_path(&[vec![0.0], vec![0.3]], &[1.0], 2.0, 0.0),
    /// };
    /// let mut csv = Vec::new();
    /// t.write_csv(&mut csv).unwrap();
    /// assert!(String::from_utf8(csv.clone()).unwrap().starts_with("time_from_start_s,joint1_position_rad,"));
    /// assert_eq!(rung_plan::JointTrajectory::read_csv(&csv[..]).unwrap(), t);
    /// ```
    pub fn write_csv<W: Write>(&self, out: W) -> Result<()> {
        let err =
            |e: csv::Error| PlanError::Io { action: "write", what: "trajectory CSV".into(), message: e.to_string() };
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time_from_start_s".to_string()];
        for suffix in COLUMNS {
            header.extend(self.joint_names.iter().map(|j| format!("{j}_{suffix}")));
        }
        w.write_record(&header).map_err(err)?;
        for p in &self.points {
            let mut row = vec![p.time_from_start_s.to_string()];
            for v in [&p.positions, &p.velocities, &p.accelerations] {
                row.extend(v.iter().map(|x| x.to_string()));
            }
            w.write_record(&row).map_err(err)?;
        }
        w.flush().map_err(|e| PlanError::Io { action: "write", what: "trajectory CSV".into(), message: e.to_string() })
    }

    /// Reads a CSV written by [`JointTrajectory::write_csv`].
    pub fn read_csv<R: Read>(input: R) -> Result<Self> {
        let bad = |message: String| PlanError::Io { action: "read", what: "trajectory CSV".into(), message };
        let mut r = csv::Reader::from_reader(input);
        let header = r.headers().map_err(|e| bad(e.to_string()))?.clone();
        let cols: Vec<&str> = header.iter().collect();
        if cols.first() != Some(&"time_from_start_s") || !(cols.len() - 1).is_multiple_of(3) {
            return Err(bad("the header must be time_from_start_s then 3 columns per joint".into()));
        }
        let n = (cols.len() - 1) / 3;
        let suffix = format!("_{}", COLUMNS[0]);
        let joint_names: Vec<String> = cols[1..=n]
            .iter()
            .map(|c| {
                c.strip_suffix(&suffix)
                    .map(str::to_string)
                    .ok_or_else(|| bad(format!("column `{c}` is not a position")))
            })
            .collect::<Result<_>>()?;
        let mut points: Vec<TrajectoryPoint> = Vec::new();
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| bad(e.to_string()))?;
            let v: Vec<f64> = rec
                .iter()
                .map(|x| {
                    x.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(format!("row {}: {x:?} is not a finite number", i + 2)))
                })
                .collect::<Result<_>>()?;
            if v.len() != cols.len() {
                return Err(bad(format!("row {} has {} columns, the header {}", i + 2, v.len(), cols.len())));
            }
            if let Some(last) = points.last().filter(|p| v[0] < p.time_from_start_s) {
                return Err(bad(format!(
                    "row {}: time_from_start_s {} comes before the previous row's {}; rows go forward in time",
                    i + 2,
                    v[0],
                    last.time_from_start_s
                )));
            }
            points.push(TrajectoryPoint {
                time_from_start_s: v[0],
                positions: v[1..=n].to_vec(),
                velocities: v[n + 1..=2 * n].to_vec(),
                accelerations: v[2 * n + 1..].to_vec(),
            });
        }
        Ok(Self { joint_names, points })
    }
}

/// Column suffixes, in order.
const COLUMNS: [&str; 3] = ["position_rad", "velocity_rad_per_s", "acceleration_rad_per_s2"];
