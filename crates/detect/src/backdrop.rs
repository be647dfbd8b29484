//! A wall close behind a rung (a ladder leaning on it, its top rungs centimetres in front): the
//! plane of the readings behind the foreground, so that a rung is told from the wall by how far
//! in front of that plane its readings lie, not by a depth gap behind it that the wall fills.
//!
//! The plane is fitted in inverse depth `w = 1 / z` over the normalised image coordinates
//! `(x, y)` of the readings: a plane `n . p = d` through `p = z (x, y, 1)` is `w = (n_x x + n_y y
//! + n_z) / d`, linear in the image; and a structured-light sensor's depth noise, growing as
//! `z^2` (`depth_noise_at_1m_m` at 1 m), is the same everywhere in inverse depth, so plain least
//! squares weighs every reading alike and one threshold in `w` serves every depth.

use nalgebra::{Matrix3, Vector3};

/// The normal equations of `w = a x + b y + c` over a set of readings (sums, so that the
/// cells of one cluster merge by addition).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlaneSums {
    /// `sum [x y 1]^T [x y 1]`.
    normal: [f64; 6],
    /// `sum w [x y 1]`.
    right: [f64; 3],
    /// `sum w^2`.
    squares: f64,
    /// Readings added.
    count: usize,
}

impl PlaneSums {
    /// Adds the reading at normalised image coordinates `(x, y)` with inverse depth `w` (1/m).
    pub fn add(&mut self, x: f64, y: f64, w: f64) {
        for (s, t) in self.normal.iter_mut().zip([x * x, x * y, x, y * y, y, 1.0]) {
            *s += t;
        }
        for (s, t) in self.right.iter_mut().zip([x * w, y * w, w]) {
            *s += t;
        }
        self.squares += w * w;
        self.count += 1;
    }

    /// Adds the readings of `other`.
    pub fn merge(&mut self, other: &PlaneSums) {
        self.normal.iter_mut().zip(other.normal).for_each(|(s, t)| *s += t);
        self.right.iter_mut().zip(other.right).for_each(|(s, t)| *s += t);
        self.squares += other.squares;
        self.count += other.count;
    }

    /// Readings added.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The root mean square of the readings' inverse depths about `plane` (1/m).
    pub fn rms_about(&self, plane: &Backdrop) -> f64 {
        let [xx, xy, x, yy, y, n] = self.normal;
        let (a, b, c) = (plane.a, plane.b, plane.c);
        let fitted = a * a * xx + b * b * yy + c * c * n + 2.0 * (a * b * xy + a * c * x + b * c * y);
        let cross = a * self.right[0] + b * self.right[1] + c * self.right[2];
        ((self.squares - 2.0 * cross + fitted).max(0.0) / self.count.max(1) as f64).sqrt()
    }

    /// The plane of these readings if it is one: the least-squares plane, when the readings
    /// lie about it within `max_rms_w` (1/m); readings of two planes merged are not one.
    pub fn single_plane(&self, max_rms_w: f64) -> Option<Backdrop> {
        self.solve().filter(|plane| self.rms_about(plane) <= max_rms_w)
    }

    /// The least-squares plane; `None` with fewer than 3 readings or readings on a line.
    ///
    /// ```
    /// let mut sums = rung_detect::PlaneSums::default();
    /// // A wall 2 m ahead facing the camera: w = 0.5 everywhere.
    /// for (x, y) in [(-0.1, -0.1), (0.1, -0.1), (0.0, 0.1), (0.05, 0.0)] {
    ///     sums.add(x, y, 0.5);
    /// }
    /// let plane = sums.solve().unwrap();
    /// assert!((plane.depth_at(0.02, 0.03) - 2.0).abs() < 1e-9);
    /// ```
    pub fn solve(&self) -> Option<Backdrop> {
        if self.count < 3 {
            return None;
        }
        let [xx, xy, x, yy, y, n] = self.normal;
        let m = Matrix3::new(xx, xy, x, xy, yy, y, x, y, n);
        let abc = m.try_inverse()? * Vector3::from(self.right);
        abc.iter().all(|v| v.is_finite()).then(|| Backdrop { a: abc.x, b: abc.y, c: abc.z })
    }
}

/// A plane behind the foreground, as inverse depth over the normalised image coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backdrop {
    a: f64,
    b: f64,
    c: f64,
}

impl Backdrop {
    /// The plane's inverse depth (1/m) on the ray through normalised image coordinates `(x, y)`.
    pub fn inverse_depth_at(&self, x: f64, y: f64) -> f64 {
        self.a * x + self.b * y + self.c
    }

    /// The plane's depth (m) on that ray (infinite where the ray does not meet it in front).
    pub fn depth_at(&self, x: f64, y: f64) -> f64 {
        let w = self.inverse_depth_at(x, y);
        if w > 0.0 {
            1.0 / w
        } else {
            f64::INFINITY
        }
    }

    /// Whether the reading of depth `z` on the ray `(x, y)` lies in front of the plane by more
    /// than `margin_w` in inverse depth (1/m; three noise sigmas make a reading the wall's).
    pub fn in_front(&self, x: f32, y: f32, z: f32, margin_w: f32) -> bool {
        z > 0.0 && 1.0 / z > self.inverse_depth_f32(x, y) + margin_w
    }

    fn inverse_depth_f32(&self, x: f32, y: f32) -> f32 {
        (self.a as f32) * x + (self.b as f32) * y + self.c as f32
    }
}

/// A cell split into the foreground in front of a backdrop plane and the plane's readings.
pub(crate) struct BackdropSplit {
    /// The plane's inlier sums.
    pub sums: PlaneSums,
    /// The readings in front of the plane by more than the margin: `(x z, y z, z)` and whether
    /// it is on the clustering's sample grid.
    pub foreground: Vec<([f32; 3], bool)>,
}

/// The plane's inliers lie within this many noise sigmas of it while it is fitted.
const INLIER_SIGMAS: f64 = 2.5;

/// A reading in front of the plane by more than this many noise sigmas is not the plane's.
pub(crate) const FRONT_SIGMAS: f64 = 3.0;

/// The mean of a half normal distribution of unit sigma, `sqrt(2 / pi)`.
const HALF_NORMAL_MEAN: f64 = 0.798;

/// Of a cell's readings, the plane must hold at least this share: it is what fills the cell.
const MIN_PLANE_SHARE: f64 = 0.4;

/// The fit is repeated on its inliers this many times.
const ROUNDS: usize = 3;

/// Fits a backdrop plane to `readings` (`(x, y, w, on the sample grid)`: `x` and `y` the
/// normalised image coordinates, `w` the inverse depth) and splits off what stands in front of
/// it: `None` when no plane holds [`MIN_PLANE_SHARE`] of them within the noise (`noise_w`, the
/// depth noise in inverse depth, 1/m), or when fewer than `min_foreground` stand in front.
pub(crate) fn split(readings: &[(f32, f32, f32, bool)], noise_w: f64, min_foreground: usize) -> Option<BackdropSplit> {
    if readings.len() < 8 {
        return None;
    }
    let in_front = |plane: Backdrop, margin: f64| {
        let margin = (margin * noise_w) as f32;
        readings.iter().filter(move |&&(x, y, w, _)| w > plane.inverse_depth_f32(x, y) + margin)
    };
    // Start from the readings farther than their mean, which a rung in front of a wall does not
    // reach. Of a wall alone, that plane lies behind the wall's own by the mean of a half
    // normal, 0.8 sigma: too few readings in front of it by that much more than the margin, and
    // there is nothing to split off.
    let mean = readings.iter().map(|r| r.2 as f64).sum::<f64>() / readings.len() as f64;
    let mut sums = PlaneSums::default();
    for &(x, y, w, _) in readings.iter().filter(|r| (r.2 as f64) <= mean) {
        sums.add(x as f64, y as f64, w as f64);
    }
    if in_front(sums.solve()?, FRONT_SIGMAS + HALF_NORMAL_MEAN).count() < min_foreground {
        return None;
    }
    // Refined on its inliers, every second reading (a plane of a few hundred readings is known
    // far better than the noise), then on all of them.
    let window = (INLIER_SIGMAS * noise_w) as f32;
    for round in 0..ROUNDS {
        let plane = sums.solve()?;
        let step = if round + 1 < ROUNDS { 2 } else { 1 };
        sums = PlaneSums::default();
        for &(x, y, w, _) in readings.iter().step_by(step) {
            if (w - plane.inverse_depth_f32(x, y)).abs() <= window {
                sums.add(x as f64, y as f64, w as f64);
            }
        }
    }
    if (sums.count as f64) < MIN_PLANE_SHARE * readings.len() as f64 {
        return None;
    }
    let plane = sums.solve()?;
    let foreground: Vec<([f32; 3], bool)> =
        in_front(plane, FRONT_SIGMAS).map(|&(x, y, w, sample)| ([x / w, y / w, 1.0 / w], sample)).collect();
    (foreground.len() >= min_foreground).then_some(BackdropSplit { sums, foreground })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A cell's readings (inverse depth): a tilted wall at `wall_m` with a rung's stripe
    /// `front_m` in front of it over rows 12-19, with a deterministic ripple of `ripple_w`.
    fn cell(wall_m: f32, front_m: f32, ripple_w: f32) -> Vec<(f32, f32, f32, bool)> {
        let mut out = Vec::new();
        for v in 0..32 {
            for u in 0..48 {
                let (x, y) = (0.1 + u as f32 / 570.0, -0.05 + v as f32 / 570.0);
                let wall = wall_m * (1.0 + 0.3 * x);
                let z = if (12..20).contains(&v) { wall - front_m } else { wall };
                let ripple = ripple_w * (((u * 7 + v * 13) % 11) as f32 / 5.0 - 1.0);
                out.push((x, y, 1.0 / z + ripple, u % 4 == 0));
            }
        }
        out
    }

    #[test]
    fn a_stripe_in_front_of_a_wall_is_split_off_and_the_wall_is_not() {
        let split = split(&cell(1.6, 0.08, 0.004), 0.0063, 12).unwrap();
        // The stripe's 8 rows of 48, the wall's rows none.
        assert_eq!(split.foreground.len(), 8 * 48);
        let plane = split.sums.solve().unwrap();
        let (x, y) = (0.15, 0.0);
        assert!((plane.depth_at(x, y) - 1.6 * (1.0 + 0.3 * x)).abs() < 2e-3);
        // Its inliers are one plane; merged with another wall's, they are not.
        assert!(split.sums.single_plane(0.01).is_some());
        let mut two = split.sums;
        two.merge(&self::split(&cell(1.2, 0.08, 0.004), 0.0063, 12).unwrap().sums);
        assert!(two.single_plane(0.01).is_none());
        // A stripe within the noise of the wall is the wall.
        assert!(split_foreground(&cell(1.6, 0.02, 0.004)) < 10);
    }

    fn split_foreground(readings: &[(f32, f32, f32, bool)]) -> usize {
        split(readings, 0.0063, 1).map_or(0, |s| s.foreground.len())
    }

    #[test]
    fn no_plane_when_the_readings_scatter_beyond_the_noise() {
        let scattered: Vec<_> = (0..400)
            .map(|i| {
                (
                    0.001 * (i % 20) as f32,
                    0.001 * (i / 20) as f32,
                    1.0 / (1.0 + 0.5 * ((i * 37 % 17) as f32 / 17.0)),
                    true,
                )
            })
            .collect();
        assert!(split(&scattered, 0.0063, 1).is_none());
        assert!(split(&scattered[..5], 0.0063, 1).is_none());
    }

    proptest! {
        /// Any plane in front of the camera is found from its readings in inverse depth, to
        /// well under a millimetre.
        #[test]
        fn plane_sums_recover_any_plane(nx in -0.5f64..0.5, ny in -0.5f64..0.5, d in 0.5f64..3.0) {
            let normal = Vector3::new(nx, ny, 1.0).normalize();
            let mut sums = PlaneSums::default();
            let mut halves = [PlaneSums::default(), PlaneSums::default()];
            for i in 0..30 {
                let (x, y) = (-0.3 + 0.02 * i as f64, 0.2 - 0.013 * (i * 7 % 30) as f64);
                let z = d / normal.dot(&Vector3::new(x, y, 1.0));
                sums.add(x, y, 1.0 / z);
                halves[i % 2].add(x, y, 1.0 / z);
            }
            let [mut merged, other] = halves;
            merged.merge(&other);
            prop_assert_eq!(merged.count, sums.count);
            let plane = merged.solve().unwrap();
            prop_assert!(merged.rms_about(&plane) < 1e-6);
            let (x, y) = (0.05, -0.04);
            let z = d / normal.dot(&Vector3::new(x, y, 1.0));
            prop_assert!((plane.depth_at(x, y) - z).abs() < 1e-6 * z);
        }
    }
}
