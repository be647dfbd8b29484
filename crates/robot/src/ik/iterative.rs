//! Iterative IK for any chain: damped Gauss-Newton steps, each the solution of a small QP
//! (joint limits as constraints) solved with clarabel, and restarts from random seeds.
//!
//! Each step minimises `|J dq - e|^2 + (damping_rad2 + mu) |dq|^2` subject to
//! `lower <= q + dq <= upper`, where `e` is the pose error (position in m, rotation vector in
//! rad). `mu` is Levenberg-Marquardt's adaptive damping: divided by 3 after a step that lowers
//! the error, multiplied by 4 and retried after one that does not, so steps stay short near
//! singularities and become Gauss-Newton steps near the solution. The QP is first tried with
//! a few active-set guesses, each accepted only if it meets the KKT conditions (which proves it
//! optimal for this convex QP); clarabel solves it otherwise. A start whose error does not
//! halve in 10 steps is abandoned for a random seed within the limits.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
#[cfg(test)]
use nalgebra::DVector;
use nalgebra::{Isometry3, Matrix6xX, UnitQuaternion, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use crate::chain::Chain;
use crate::errors::{Result, RobotError};
use crate::ik::{check_seed, check_target, IkSolution, IkSolver};
use crate::joint::Limits;
use crate::pose::PoseError;

/// Settings of the iterative solver (the `[ik]` table of `config/robot.toml`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IterativeIkConfig {
    /// Success when the tip is this close to the target (m).
    pub position_tolerance_m: f64,
    /// Success when the tip's orientation is this close to the target's (rad).
    pub orientation_tolerance_rad: f64,
    /// Steps per start before giving up on it.
    pub max_iterations_per_start: usize,
    /// Starts in all: the seed, then random configurations within the limits.
    pub max_starts: usize,
    /// A start is abandoned when its squared error has not halved over this many steps.
    pub stall_window_iterations: usize,
    /// Smallest damping added to `J^T J` (rad^-2 scale; keeps steps finite at singularities).
    pub damping_rad2: f64,
    /// Seed of the random restarts (a fixed seed makes every call reproducible).
    pub random_seed: u64,
}

impl Default for IterativeIkConfig {
    fn default() -> Self {
        Self {
            position_tolerance_m: 1e-6,
            orientation_tolerance_rad: 1e-6,
            max_iterations_per_start: 200,
            max_starts: 100,
            stall_window_iterations: 20,
            damping_rad2: 1e-9,
            random_seed: 1,
        }
    }
}

/// The iterative solver for one chain.
#[derive(Clone, Debug)]
pub struct IterativeIk {
    chain: Chain,
    limits: Vec<Limits>,
    config: IterativeIkConfig,
}

/// The error twist from `current` to `target`: position (m) then rotation vector (rad), in
/// the root frame.
fn error_twist(current: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = rotation_vector(&(target.rotation * current.rotation.inverse()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Rotation vector (axis times angle) accurate for tiny angles.
fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.scalar() < 0.0 { (-q.scalar(), -q.imag()) } else { (q.scalar(), q.imag()) };
    let s = v.norm();
    if s < 1e-150 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(w) / s)
}

impl IterativeIk {
    /// A solver for `chain` with `config`; refuses non-positive tolerances or zero starts.
    ///
    /// ```
    /// use rung_robot::{IkSolver, IterativeIk, IterativeIkConfig, RobotModel};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// let ik = IterativeIk::new(&arm, IterativeIkConfig::default()).unwrap();
    /// let target = arm.fk(&[0.3, -0.4, 0.9, 0.5, -0.7, 1.1]).unwrap();
    /// let best = &ik.solve(&target, &[0.0; 6]).unwrap()[0];
    /// assert!(best.error.within(1e-6, 1e-6));
    /// ```
    pub fn new(chain: &Chain, config: IterativeIkConfig) -> Result<Self> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RobotError::InvalidParameter { name, value: v, reason: "must be a positive number".into() })
            }
        };
        positive("ik.position_tolerance_m", config.position_tolerance_m)?;
        positive("ik.orientation_tolerance_rad", config.orientation_tolerance_rad)?;
        positive("ik.damping_rad2", config.damping_rad2)?;
        positive("ik.max_iterations_per_start", config.max_iterations_per_start as f64)?;
        positive("ik.max_starts", config.max_starts as f64)?;
        positive("ik.stall_window_iterations", config.stall_window_iterations as f64)?;
        Ok(Self { chain: chain.clone(), limits: chain.limits(), config })
    }

    /// The chain this solver was built for.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The solver's settings.
    pub fn config(&self) -> &IterativeIkConfig {
        &self.config
    }

    /// Runs one start from `q` (within the limits) and leaves the final joint values in `q`.
    fn descend(&self, target: &Isometry3<f64>, q: &mut [f64], w: &mut Work) -> PoseError {
        let n = q.len();
        let cfg = &self.config;
        let mut tip = self.chain.jacobian_into(q, &mut w.jac);
        let mut e = error_twist(&tip, target);
        let mut cost = e.norm_squared();
        let mut lambda = 1e-3;
        let mut checkpoint = cost;
        for iteration in 0..cfg.max_iterations_per_start {
            let err = PoseError::between(&tip, target);
            if err.within(cfg.position_tolerance_m, cfg.orientation_tolerance_rad) {
                return err;
            }
            // A start that does not halve its error every 10 steps is in a local minimum
            // (usually against a limit): give it up for a fresh seed.
            if iteration > 0 && iteration % cfg.stall_window_iterations == 0 {
                if cost > 0.5 * checkpoint {
                    break;
                }
                checkpoint = cost;
            }
            // Normal equations: J^T J and J^T e.
            for i in 0..n {
                let ci = w.jac.column(i);
                w.g[i] = ci.dot(&e);
                for k in 0..=i {
                    let v = ci.dot(&w.jac.column(k));
                    w.jtj[i * n + k] = v;
                    w.jtj[k * n + i] = v;
                }
            }
            let mut improved = false;
            for _ in 0..8 {
                let damping = cfg.damping_rad2 + lambda;
                w.h.copy_from_slice(&w.jtj);
                for i in 0..n {
                    w.h[i * n + i] += damping;
                }
                if !self.qp_step(q, w) {
                    lambda *= 4.0;
                    continue;
                }
                // Clamp: q + (upper - q) can round one ulp past the limit.
                for (i, c) in w.candidate.iter_mut().enumerate() {
                    *c = (q[i] + w.dq[i]).clamp(self.limits[i].lower, self.limits[i].upper);
                }
                let new_tip = self.chain.jacobian_into(&w.candidate, &mut w.jac_new);
                let new_e = error_twist(&new_tip, target);
                let new_cost = new_e.norm_squared();
                if new_cost < cost {
                    q.copy_from_slice(&w.candidate);
                    tip = new_tip;
                    e = new_e;
                    cost = new_cost;
                    std::mem::swap(&mut w.jac, &mut w.jac_new);
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = true;
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        PoseError::between(&tip, target)
    }

    /// The step minimising `1/2 dq' H dq - g' dq` with `lower <= q + dq <= upper`, into `w.dq`.
    ///
    /// A few active-set guesses are tried first; one is accepted only when it satisfies the
    /// KKT conditions, which for this convex QP proves it optimal. Otherwise clarabel solves
    /// the QP. Returns false when no step could be computed.
    fn qp_step(&self, q: &[f64], w: &mut Work) -> bool {
        let n = q.len();
        let limits = &self.limits;
        for i in 0..n {
            w.lo[i] = limits[i].lower - q[i];
            w.hi[i] = limits[i].upper - q[i];
            w.fixed[i] = 0;
        }
        for _ in 0..=n {
            if !w.solve_reduced(n) {
                return false;
            }
            let mut changed = false;
            for i in 0..n {
                match w.fixed[i] {
                    0 if w.dq[i] > w.hi[i] => {
                        w.fixed[i] = 1;
                        changed = true;
                    }
                    0 if w.dq[i] < w.lo[i] => {
                        w.fixed[i] = -1;
                        changed = true;
                    }
                    _ => {}
                }
            }
            if changed {
                continue;
            }
            // Multipliers of the fixed bounds: the gradient H dq - g must push outward.
            let mut release = false;
            for i in 0..n {
                if w.fixed[i] == 0 {
                    continue;
                }
                let grad: f64 = (0..n).map(|k| w.h[i * n + k] * w.dq[k]).sum::<f64>() - w.g[i];
                let wrong_sign = (w.fixed[i] == 1 && grad > 1e-12) || (w.fixed[i] == -1 && grad < -1e-12);
                if wrong_sign {
                    w.fixed[i] = 0;
                    release = true;
                }
            }
            if !release {
                return true;
            }
        }
        self.clarabel_step(q, w)
    }

    fn clarabel_step(&self, q: &[f64], w: &mut Work) -> bool {
        let n = q.len();
        let limits = &self.limits;
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for c in 0..n {
            for r in 0..=c {
                rowval.push(r);
                nzval.push(w.h[r * n + c]);
            }
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(n, n, colptr, rowval, nzval);
        let lin: Vec<f64> = w.g.iter().map(|v| -v).collect();
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut vals = Vec::new();
        let mut b = Vec::new();
        for i in 0..n {
            if limits[i].upper.is_finite() {
                rows.push(b.len());
                cols.push(i);
                vals.push(1.0);
                b.push(limits[i].upper - q[i]);
            }
            if limits[i].lower.is_finite() {
                rows.push(b.len());
                cols.push(i);
                vals.push(-1.0);
                b.push(q[i] - limits[i].lower);
            }
        }
        let a = CscMatrix::new_from_triplets(b.len(), n, rows, cols, vals);
        let cones = [SupportedConeT::NonnegativeConeT(b.len())];
        let settings = DefaultSettings { verbose: false, presolve_enable: false, ..DefaultSettings::default() };
        let Ok(mut solver) = DefaultSolver::new(&p, &lin, &a, &b, &cones, settings) else {
            return false;
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                // Interior-point answers sit a hair inside or outside the bounds: clamp.
                for i in 0..n {
                    w.dq[i] = (q[i] + solver.solution.x[i]).clamp(limits[i].lower, limits[i].upper) - q[i];
                }
                true
            }
            _ => false,
        }
    }
}

/// Scratch space of one solve (no allocation inside the iterations).
struct Work {
    jac: Matrix6xX<f64>,
    jac_new: Matrix6xX<f64>,
    jtj: Vec<f64>,
    h: Vec<f64>,
    g: Vec<f64>,
    dq: Vec<f64>,
    candidate: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// 0 free, 1 at the upper bound, -1 at the lower bound.
    fixed: Vec<i8>,
    chol: Vec<f64>,
    rhs: Vec<f64>,
}

impl Work {
    fn new(n: usize) -> Self {
        Self {
            jac: Matrix6xX::zeros(n),
            jac_new: Matrix6xX::zeros(n),
            jtj: vec![0.0; n * n],
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            dq: vec![0.0; n],
            candidate: vec![0.0; n],
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            fixed: vec![0; n],
            chol: vec![0.0; n * n],
            rhs: vec![0.0; n],
        }
    }

    /// Solves `H dq = g` over the free variables with the fixed ones at their bounds
    /// (Cholesky of the free block); false if that block is not positive definite.
    fn solve_reduced(&mut self, n: usize) -> bool {
        let free: Vec<usize> = (0..n).filter(|&i| self.fixed[i] == 0).collect();
        for i in 0..n {
            self.dq[i] = match self.fixed[i] {
                1 => self.hi[i],
                -1 => self.lo[i],
                _ => 0.0,
            };
        }
        let m = free.len();
        for (a, &i) in free.iter().enumerate() {
            let fixed_part: f64 = (0..n).filter(|&k| self.fixed[k] != 0).map(|k| self.h[i * n + k] * self.dq[k]).sum();
            self.rhs[a] = self.g[i] - fixed_part;
            for (b, &k) in free.iter().enumerate() {
                self.chol[a * m + b] = self.h[i * n + k];
            }
        }
        // In-place Cholesky L L^T of the m x m block.
        for j in 0..m {
            let mut d = self.chol[j * m + j];
            for k in 0..j {
                d -= self.chol[j * m + k] * self.chol[j * m + k];
            }
            if d <= 0.0 || !d.is_finite() {
                return false;
            }
            let d = d.sqrt();
            self.chol[j * m + j] = d;
            for i in j + 1..m {
                let mut v = self.chol[i * m + j];
                for k in 0..j {
                    v -= self.chol[i * m + k] * self.chol[j * m + k];
                }
                self.chol[i * m + j] = v / d;
            }
        }
        for i in 0..m {
            let mut v = self.rhs[i];
            for k in 0..i {
                v -= self.chol[i * m + k] * self.rhs[k];
            }
            self.rhs[i] = v / self.chol[i * m + i];
        }
        for i in (0..m).rev() {
            let mut v = self.rhs[i];
            for k in i + 1..m {
                v -= self.chol[k * m + i] * self.rhs[k];
            }
            self.rhs[i] = v / self.chol[i * m + i];
        }
        for (a, &i) in free.iter().enumerate() {
            self.dq[i] = self.rhs[a];
        }
        true
    }
}

impl IkSolver for IterativeIk {
    /// One solution (the first start that converges), within the limits and the tolerances.
    fn solve(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<IkSolution>> {
        check_target(target)?;
        check_seed(&self.chain, seed)?;
        let n = self.chain.dof();
        let mut rng = ChaCha8Rng::seed_from_u64(self.config.random_seed);
        let mut work = Work::new(n);
        let mut best = PoseError { position: f64::INFINITY, orientation: f64::INFINITY };
        let mut q: Vec<f64> = seed.iter().zip(&self.limits).map(|(v, l)| v.clamp(l.lower, l.upper)).collect();
        for start in 0..self.config.max_starts {
            if start > 0 {
                q = self.chain.random_positions(&mut rng);
            }
            let err = self.descend(target, &mut q, &mut work);
            if err.within(self.config.position_tolerance_m, self.config.orientation_tolerance_rad) {
                return Ok(vec![IkSolution { positions: q, error: err }]);
            }
            if err.position + err.orientation < best.position + best.orientation {
                best = err;
            }
        }
        Err(RobotError::NoConvergence {
            attempts: self.config.max_starts,
            position_error: best.position,
            orientation_error: best.orientation,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotModel;
    use rand::Rng;

    fn solver() -> IterativeIk {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
        let robot = RobotModel::from_urdf_file(path).unwrap();
        IterativeIk::new(&robot.chain("base_link", "claw_tcp").unwrap(), IterativeIkConfig::default()).unwrap()
    }

    #[test]
    fn box_qp_with_identity_hessian_clamps_the_gradient() {
        let ik = solver();
        let mut w = Work::new(6);
        let q = [0.0, 1.0, -1.0, 0.0, 0.0, 0.0];
        w.h = (0..36).map(|k| if k % 7 == 0 { 1.0 } else { 0.0 }).collect();
        w.g = vec![5.0, 1.0, -1.0, 0.1, -0.2, 0.3];
        // limits: joint1 +-2.356, joint2 and joint3 +-pi/2 (0.571 of room from q), the rest wide
        let expect = [2.356194490192345, 0.5707963267948966, -0.5707963267948966, 0.1, -0.2, 0.3];
        assert!(ik.clarabel_step(&q, &mut w));
        assert!(w.dq.iter().zip(&expect).all(|(a, b)| (a - b).abs() < 1e-6), "{:?}", w.dq);
        assert!(ik.qp_step(&q, &mut w));
        assert!(w.dq.iter().zip(&expect).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", w.dq);
    }

    #[test]
    fn active_set_answers_agree_with_clarabel() {
        let ik = solver();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let q = ik.chain.random_positions(&mut rng);
            let a = nalgebra::DMatrix::<f64>::from_fn(6, 6, |_, _| rng.random_range(-1.0..1.0));
            let h = a.transpose() * &a + nalgebra::DMatrix::identity(6, 6) * 1e-3;
            let mut w = Work::new(6);
            w.h = (0..36).map(|k| h[(k / 6, k % 6)]).collect();
            w.g = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            assert!(ik.clarabel_step(&q, &mut w));
            let reference = w.dq.clone();
            assert!(ik.qp_step(&q, &mut w));
            let objective = |x: &[f64]| {
                let hx = &h * DVector::from_column_slice(x);
                0.5 * x.iter().zip(hx.iter()).map(|(a, b)| a * b).sum::<f64>()
                    - x.iter().zip(&w.g).map(|(a, b)| a * b).sum::<f64>()
            };
            let (f_ref, f_ours) = (objective(&reference), objective(&w.dq));
            assert!(f_ours <= f_ref + 1e-6 * (1.0 + f_ref.abs()), "{f_ours} vs clarabel {f_ref}");
            let l = ik.chain.limits();
            assert!((0..6).all(|i| q[i] + w.dq[i] >= l[i].lower - 1e-12 && q[i] + w.dq[i] <= l[i].upper + 1e-12));
        }
    }

    #[test]
    fn rotation_vector_is_exact_for_small_and_large_angles() {
        for angle in [1e-12, 1e-6, 0.5, 3.0] {
            let axis = Vector3::new(1.0, 2.0, -2.0) / 3.0;
            let q = UnitQuaternion::from_scaled_axis(axis * angle);
            let v = rotation_vector(&q);
            assert!((v - axis * angle).norm() <= 1e-15 * angle.max(1.0), "{angle}");
        }
    }
}
