//! Closed-form IK for 6R arms whose last three axes meet in one point (a spherical wrist) and
//! whose joints 2 and 3 are parallel: every solution within the limits.
//!
//! With the product of exponentials `T(q) = e^(xi1 q1) ... e^(xi6 q6) M` (axes taken from the
//! URDF at the zero configuration), the wrist centre `W0` is fixed by joints 4-6, so the target
//! fixes `W = T M^-1 W0`, which depends on q1-q3 only:
//! - q1: joints 2 and 3 preserve the component of a point along their common axis `w2`, so
//!   `(R1(q1) w2) . (W - p1) = w2 . (W0 - p1)`: `A cos q1 + B sin q1 = e`, two roots (shoulder
//!   left/right). This is where the net lateral offset of the shoulder-elbow plane enters.
//! - q2, q3: a planar two-link problem in the plane normal to `w2` (elbow up/down).
//! - q4-q6: the remaining rotation, split about the three wrist axes (wrist flip).

use std::f64::consts::PI;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector2, Vector3};

use crate::chain::Chain;
use crate::errors::{Result, RobotError};
use crate::ik::{check_seed, check_target, joint_distance, IkSolution, IkSolver};
use crate::joint::{JointKind, Limits};
use crate::pose::PoseError;

/// Geometric tolerance for the structure tests (m, or unitless for directions).
const STRUCTURE_TOLERANCE: f64 = 1e-9;
/// Largest FK error a branch may have and still count as a solution (m, rad).
const ACCEPT_TOLERANCE: f64 = 1e-6;

/// The closed-form solver; built only for chains that have the structure it needs.
#[derive(Clone, Debug)]
pub struct ClosedFormIk {
    chain: Chain,
    limits: Vec<Limits>,
    /// Unit axes at the zero configuration, in the root frame.
    w: [Vector3<f64>; 6],
    /// A point on each axis at the zero configuration.
    p: [Vector3<f64>; 6],
    /// Tip pose at the zero configuration, inverted.
    m_inv: Isometry3<f64>,
    /// Wrist centre at the zero configuration.
    w0: Vector3<f64>,
    /// Sign of `w3 . w2` (+1 parallel, -1 antiparallel).
    s3: f64,
    /// Basis of the plane normal to `w2`.
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    l1: Vector2<f64>,
    l2: Vector2<f64>,
    /// A unit vector normal to `w6`.
    x6: Vector3<f64>,
}

fn decline(chain: &Chain, reason: impl Into<String>) -> RobotError {
    RobotError::ClosedFormUnsupported { root: chain.root().into(), tip: chain.tip().into(), reason: reason.into() }
}

/// The angle that turns `x` into `y` about unit axis `w` (Paden-Kahan subproblem 1);
/// `None` when `x` or `y` lies along the axis.
fn rotation_about(w: &Vector3<f64>, x: &Vector3<f64>, y: &Vector3<f64>) -> Option<f64> {
    let xp = x - w * w.dot(x);
    let yp = y - w * w.dot(y);
    if xp.norm_squared() < 1e-20 || yp.norm_squared() < 1e-20 {
        return None;
    }
    Some(w.dot(&xp.cross(&yp)).atan2(xp.dot(&yp)))
}

fn rot(w: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(w * angle)
}

fn rot2(v: &Vector2<f64>, angle: f64) -> Vector2<f64> {
    let (s, c) = angle.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The two roots of `a cos x + b sin x = e`, or none.
fn sin_cos_roots(a: f64, b: f64, e: f64) -> Option<[f64; 2]> {
    let r = a.hypot(b);
    if r < 1e-14 {
        return None;
    }
    let ratio = e / r;
    if ratio.abs() > 1.0 + 1e-10 {
        return None;
    }
    let phi = b.atan2(a);
    let delta = ratio.clamp(-1.0, 1.0).acos();
    Some([phi + delta, phi - delta])
}

/// At most four values of one joint (limits up to 6 pi wide; wider ones keep the nearest four).
#[derive(Clone, Copy, Debug, Default)]
struct Options {
    values: [f64; 4],
    len: usize,
}

impl Options {
    fn clear(&mut self) {
        self.len = 0;
    }

    fn push(&mut self, v: f64) {
        if self.len < self.values.len() {
            self.values[self.len] = v;
            self.len += 1;
        }
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// The values `v + 2 pi k` within `[lower, upper]` (for a joint without limits: `v` in (-pi, pi]).
fn alternatives(v: f64, lower: f64, upper: f64, out: &mut Options) {
    out.clear();
    // Branch angles come from sums of a few atan2/acos values: a loop wraps them faster
    // than a floating-point remainder.
    let mut wrapped = v;
    while wrapped > PI {
        wrapped -= 2.0 * PI;
    }
    while wrapped <= -PI {
        wrapped += 2.0 * PI;
    }
    if !lower.is_finite() || !upper.is_finite() {
        out.push(wrapped);
        return;
    }
    // Tolerate rounding at the limits: a value within 1e-12 rad of a limit is clamped onto it.
    let eps = 1e-12;
    let mut c = wrapped;
    while c - 2.0 * PI >= lower - eps {
        c -= 2.0 * PI;
    }
    while c < lower - eps {
        c += 2.0 * PI;
    }
    while c <= upper + eps {
        out.push(c.clamp(lower, upper));
        c += 2.0 * PI;
    }
}

impl ClosedFormIk {
    /// Builds the solver, or declines (an error naming the failed condition) when the chain is
    /// not a 6R arm with parallel joints 2-3 and a spherical wrist.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// assert!(rung_robot::ClosedFormIk::new(&arm).is_ok());
    /// // the base's chain to a wheel is not a 6R arm: the closed form declines
    /// let wheel = robot.chain("base_link", "left_wheel_link").unwrap();
    /// assert!(rung_robot::ClosedFormIk::new(&wheel).is_err());
    /// ```
    pub fn new(chain: &Chain) -> Result<Self> {
        if chain.dof() != 6 {
            return Err(decline(chain, format!("it has {} movable joints, not 6", chain.dof())));
        }
        if let Some(j) = chain.joints().iter().find(|j| !matches!(j.kind, JointKind::Revolute | JointKind::Continuous))
        {
            return Err(decline(chain, format!("joint `{}` is not revolute", j.name)));
        }
        let frames = chain.frames_unchecked(&[0.0; 6]);
        let mut w = [Vector3::zeros(); 6];
        let mut p = [Vector3::zeros(); 6];
        for i in 0..6 {
            w[i] = frames[i].rotation * chain.joints()[i].axis.into_inner();
            p[i] = frames[i].translation.vector;
        }
        let tol = STRUCTURE_TOLERANCE;
        if w[1].cross(&w[2]).norm() > tol {
            return Err(decline(chain, "the axes of joints 2 and 3 are not parallel"));
        }
        if w[0].cross(&w[1]).norm() < 1e-6 {
            return Err(decline(chain, "the axes of joints 1 and 2 are parallel"));
        }
        if w[3].cross(&w[4]).norm() < 1e-6 || w[4].cross(&w[5]).norm() < 1e-6 {
            return Err(decline(chain, "two neighbouring wrist axes are parallel"));
        }
        // The point nearest to the three wrist axes, and how far each axis passes from it.
        let mut a = nalgebra::Matrix3::zeros();
        let mut b = Vector3::zeros();
        for i in 3..6 {
            let proj = nalgebra::Matrix3::identity() - w[i] * w[i].transpose();
            a += proj;
            b += proj * p[i];
        }
        let w0 = a.lu().solve(&b).ok_or_else(|| decline(chain, "the wrist axes have no common point"))?;
        for i in 3..6 {
            let d = (w0 - p[i]).cross(&w[i]).norm();
            if d > tol {
                return Err(decline(
                    chain,
                    format!("the axes of joints 4, 5 and 6 do not meet in one point (axis {} passes {d:.3e} m from the nearest point): not a spherical wrist", i + 1),
                ));
            }
        }
        let s3 = w[1].dot(&w[2]).signum();
        let flat = |v: Vector3<f64>| v - w[1] * w[1].dot(&v);
        let mut e1 = flat(p[2] - p[1]);
        if e1.norm() < tol {
            return Err(decline(chain, "the axes of joints 2 and 3 coincide"));
        }
        e1.normalize_mut();
        let e2 = w[1].cross(&e1);
        let planar = |v: Vector3<f64>| Vector2::new(v.dot(&e1), v.dot(&e2));
        let l1 = planar(p[2] - p[1]);
        let l2 = planar(w0 - p[2]);
        if l2.norm() < tol {
            return Err(decline(chain, "the wrist centre lies on the axis of joint 3"));
        }
        let any = if w[5].x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let x6 = w[5].cross(&any).normalize();
        let tip0 = frames[6];
        Ok(Self {
            chain: chain.clone(),
            limits: chain.limits(),
            w,
            p,
            m_inv: tip0.inverse(),
            w0,
            s3,
            e1,
            e2,
            l1,
            l2,
            x6,
        })
    }

    /// The chain this solver was built for.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The wrist centre at the zero configuration, in the chain's root frame.
    pub fn wrist_centre(&self) -> Point3<f64> {
        Point3::from(self.w0)
    }

    /// Every branch (up to 8) as raw angles, before wrapping into the limits; `seed` fills the
    /// free angle at singularities.
    fn branches(&self, target: &Isometry3<f64>, seed: &[f64], out: &mut Vec<[f64; 6]>) {
        out.clear();
        let w = &self.w;
        let p = &self.p;
        let g = target * self.m_inv;
        let wc = g * Point3::from(self.w0);
        let d = wc.coords - p[0];
        let c12 = w[0].dot(&w[1]);
        let a = w[1].dot(&d) - c12 * w[0].dot(&d);
        let b = w[0].cross(&w[1]).dot(&d);
        let c = c12 * w[0].dot(&d);
        let e = w[1].dot(&(self.w0 - p[0])) - c;
        let roots = sin_cos_roots(a, b, e);
        let q1s: &[f64] = match &roots {
            Some(r) => r,
            // The wrist centre on the axis of joint 1: q1 is free, keep the seed's.
            None if a.hypot(b) < 1e-14 && e.abs() < 1e-9 => &seed[..1],
            None => &[],
        };
        let (l1, l2) = (self.l1, self.l2);
        let (n1, n2) = (l1.norm(), l2.norm());
        for &q1 in q1s {
            let r1 = rot(&w[0], q1);
            let u = p[0] + r1.inverse() * d;
            let pv = u - p[1];
            let pp = Vector2::new(pv.dot(&self.e1), pv.dot(&self.e2));
            let cos_alpha = (pp.norm_squared() - n1 * n1 - n2 * n2) / (2.0 * n1 * n2);
            if cos_alpha.abs() > 1.0 + 1e-10 {
                continue;
            }
            let alpha = cos_alpha.clamp(-1.0, 1.0).acos();
            let base = l1.y.atan2(l1.x) - l2.y.atan2(l2.x);
            let alphas: &[f64] = if alpha == 0.0 { &[0.0] } else { &[alpha, -alpha] };
            for &al in alphas {
                let turn3 = al + base; // rotation of L2 in the plane, = s3 * q3
                let q3 = self.s3 * turn3;
                let qv = l1 + rot2(&l2, turn3);
                let q2 = cross2(&qv, &pp).atan2(qv.dot(&pp));
                let r123 = r1 * rot(&w[1], q2) * rot(&w[2], q3);
                let rh = r123.inverse() * g.rotation;
                self.wrist(q1, q2, q3, &rh, seed, out);
            }
        }
    }

    fn wrist(&self, q1: f64, q2: f64, q3: f64, rh: &UnitQuaternion<f64>, seed: &[f64], out: &mut Vec<[f64; 6]>) {
        let (w4, w5, w6) = (&self.w[3], &self.w[4], &self.w[5]);
        let v = rh * w6;
        let c45 = w4.dot(w5);
        let b56 = w5.dot(w6);
        let a4 = w4.dot(&v);
        let denom = c45 * c45 - 1.0;
        let alpha = (c45 * b56 - a4) / denom;
        let beta = (c45 * a4 - b56) / denom;
        let n45 = w4.cross(w5);
        let gamma2 = if c45.abs() < 1e-14 && b56.abs() < 1e-14 {
            // Perpendicular axes: gamma = |w4 x v| without cancellation near the singularity.
            w4.cross(&v).norm_squared()
        } else {
            (1.0 - alpha * alpha - beta * beta - 2.0 * alpha * beta * c45) / n45.norm_squared()
        };
        if gamma2 < -1e-10 {
            return;
        }
        let gamma = gamma2.max(0.0).sqrt();
        let gammas: &[f64] = if gamma == 0.0 { &[0.0] } else { &[gamma, -gamma] };
        for &gm in gammas {
            let z = w4 * alpha + w5 * beta + n45 * gm;
            let Some(q5) = rotation_about(w5, w6, &z) else {
                continue;
            };
            // z along w4 is the wrist singularity: q4 is free, keep the seed's.
            let q4 = rotation_about(w4, &z, &v).unwrap_or(seed[3]);
            let r45 = rot(w4, q4) * rot(w5, q5);
            let y = r45.inverse() * (rh * self.x6);
            let Some(q6) = rotation_about(w6, &self.x6, &y) else {
                continue;
            };
            out.push([q1, q2, q3, q4, q5, q6]);
        }
    }

    /// Every solution within the limits, nearest `seed` first. Also see [`IkSolver::solve`].
    ///
    /// ```
    /// use rung_robot::{IkSolver, RobotModel, ClosedFormIk};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// let ik = ClosedFormIk::new(&arm).unwrap();
    /// let q = [0.3, -0.4, 0.9, 0.5, -0.7, 1.1];
    /// let target = arm.fk(&q).unwrap();
    /// let sols = ik.solve(&target, &q).unwrap();
    /// assert!(sols[0].positions.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
    /// assert!(sols[0].error.within(1e-12, 1e-12));
    /// ```
    pub fn solve_all(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<IkSolution>> {
        check_target(target)?;
        check_seed(&self.chain, seed)?;
        let mut raw = Vec::with_capacity(8);
        self.branches(target, seed, &mut raw);
        if raw.is_empty() {
            return Err(RobotError::Unreachable { reason: "the wrist centre is beyond the arm's reach".into() });
        }
        let limits = &self.limits;
        let mut options = [Options::default(); 6];
        let mut sols: Vec<IkSolution> = Vec::new();
        for branch in &raw {
            for i in 0..6 {
                alternatives(branch[i], limits[i].lower, limits[i].upper, &mut options[i]);
            }
            if options.iter().any(|o| o.is_empty()) {
                continue;
            }
            let mut q = [0.0; 6];
            for &a in options[0].as_slice() {
                q[0] = a;
                for &b in options[1].as_slice() {
                    q[1] = b;
                    for &c in options[2].as_slice() {
                        q[2] = c;
                        for &d in options[3].as_slice() {
                            q[3] = d;
                            for &e in options[4].as_slice() {
                                q[4] = e;
                                for &f in options[5].as_slice() {
                                    q[5] = f;
                                    let error = PoseError::between(&self.chain.fk_unchecked(&q), target);
                                    if error.within(ACCEPT_TOLERANCE, ACCEPT_TOLERANCE)
                                        && !sols.iter().any(|s| joint_distance(&s.positions, &q) < 1e-9)
                                    {
                                        sols.push(IkSolution { positions: q.to_vec(), error });
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        if sols.is_empty() {
            let reason = if raw.iter().any(|b| self.reaches(b, target)) {
                "every arm configuration that reaches it has a joint outside its limits"
            } else {
                "the arm cannot reach it exactly"
            };
            return Err(RobotError::Unreachable { reason: reason.into() });
        }
        sols.sort_by(|a, b| joint_distance(&a.positions, seed).total_cmp(&joint_distance(&b.positions, seed)));
        Ok(sols)
    }

    fn reaches(&self, branch: &[f64; 6], target: &Isometry3<f64>) -> bool {
        PoseError::between(&self.chain.fk_unchecked(branch), target).within(ACCEPT_TOLERANCE, ACCEPT_TOLERANCE)
    }
}

impl IkSolver for ClosedFormIk {
    fn solve(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<IkSolution>> {
        self.solve_all(target, seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alternatives_cover_wide_limits() {
        let mut out = Options::default();
        alternatives(3.0, -4.0, 4.0, &mut out);
        let v = out.as_slice();
        assert_eq!(v.len(), 2);
        assert!((v[0] - (3.0 - 2.0 * PI)).abs() < 1e-12 && (v[1] - 3.0).abs() < 1e-12);
        alternatives(3.0, -2.0, 2.0, &mut out);
        assert!(out.is_empty());
        alternatives(7.0, f64::NEG_INFINITY, f64::INFINITY, &mut out);
        assert!((out.as_slice()[0] - (7.0 - 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn sin_cos_roots_solve_the_equation() {
        let [x1, x2] = sin_cos_roots(0.3, -0.4, 0.2).unwrap();
        for x in [x1, x2] {
            assert!((0.3 * x.cos() - 0.4 * x.sin() - 0.2).abs() < 1e-14);
        }
        assert!(sin_cos_roots(0.3, 0.4, 0.6).is_none());
    }
}
