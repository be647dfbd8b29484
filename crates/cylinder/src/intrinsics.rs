//! The diameter from the camera intrinsics alone: eqs. 1-2 of the paper, integrated exactly
//! over the visible surface of a cylinder seen across the optical axis.

use crate::PointCountMeasurement;

/// The ideal pinhole count of a cylinder, and its inverse, for users with no calibration.
///
/// A cylinder of radius `r` whose axis lies at depth `L`, across the optical axis, is seen
/// between the tangent rays at `+-asin(r / L)`. A ray at angle `psi` meets the front surface at
/// range `s = L cos(psi) - sqrt(r^2 - L^2 sin^2(psi))`; the sphere (radius `R`, centred on the
/// front point at depth `L - r`) keeps a strip of length `2 sqrt(R^2 - delta^2)` of that line
/// along the axis, `delta` the hit's distance from the centre in the cross-section. Rows fall
/// at `fy d(tan psi)` and columns along the axis at `fx / depth`, so
/// `n = fx fy integral sec^2(psi) 2 sqrt(R^2 - delta^2) / (s cos psi) dpsi`, which tends to the
/// paper's `n = d h fx fy / z^2` (eq. 2 with `h` of eq. 1) for thin cylinders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntrinsicsModel {
    pub sphere_radius_m: f64,
}

const SAMPLES: usize = 256;

impl IntrinsicsModel {
    /// Expected points for radius `r` (m) with the representative point at depth `z` (m), per
    /// `fx * fy` = 1 px^2.
    ///
    /// ```
    /// let m = rung_cylinder::IntrinsicsModel { sphere_radius_m: 0.08 };
    /// // A thin pipe: close to eq. 2, d * h / z^2 with h = 0.16 m.
    /// let n = m.count_per_focal2(0.001, 1.0);
    /// assert!((n / (0.002 * 0.16 / 1.0) - 1.0).abs() < 0.01);
    /// ```
    pub fn count_per_focal2(&self, r: f64, z: f64) -> f64 {
        let big_r2 = self.sphere_radius_m * self.sphere_radius_m;
        let axis = z + r;
        let psi_max = (r / axis).clamp(0.0, 1.0).asin();
        // psi = psi_max sin(t) removes the square-root behaviour at the silhouette.
        let dt = std::f64::consts::PI / SAMPLES as f64;
        let mut sum = 0.0;
        for i in 0..SAMPLES {
            let t = -std::f64::consts::FRAC_PI_2 + (i as f64 + 0.5) * dt;
            let psi = psi_max * t.sin();
            let dpsi = psi_max * t.cos() * dt;
            let (sin, cos) = psi.sin_cos();
            let s = axis * cos - (r * r - axis * axis * sin * sin).max(0.0).sqrt();
            let (hy, hz) = (s * sin, s * cos);
            let delta2 = hy * hy + (hz - z) * (hz - z);
            let half = (big_r2 - delta2).max(0.0).sqrt();
            sum += 2.0 * half / (hz * cos * cos) * dpsi;
        }
        sum
    }

    /// The diameter (m) whose expected count equals `points_per_focal2` at depth `z`, by a
    /// safeguarded secant search on the radius.
    ///
    /// ```
    /// let m = rung_cylinder::IntrinsicsModel { sphere_radius_m: 0.08 };
    /// let n = m.count_per_focal2(0.013, 1.1);
    /// assert!((m.diameter_m(n, 1.1) - 0.026).abs() < 1e-9);
    /// ```
    pub fn diameter_m(&self, points_per_focal2: f64, z: f64) -> f64 {
        let f = |r: f64| self.count_per_focal2(r, z) - points_per_focal2;
        let (mut lo, mut hi) = (1e-5, 0.95 * self.sphere_radius_m);
        let (mut f_lo, mut f_hi) = (f(lo), f(hi));
        if f_lo >= 0.0 {
            return 2.0 * lo;
        }
        if f_hi <= 0.0 {
            return 2.0 * hi;
        }
        // Illinois regula falsi: bracketed, superlinear.
        let mut side = 0;
        for _ in 0..60 {
            let r = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            let fr = f(r);
            if fr.abs() < 1e-12 * points_per_focal2.max(1e-12) || (hi - lo) < 1e-10 {
                return 2.0 * r;
            }
            if fr < 0.0 {
                lo = r;
                f_lo = fr;
                if side == -1 {
                    f_hi *= 0.5;
                }
                side = -1;
            } else {
                hi = r;
                f_hi = fr;
                if side == 1 {
                    f_lo *= 0.5;
                }
                side = 1;
            }
        }
        lo + hi
    }

    /// The diameter (m) of a measurement.
    pub fn diameter_of(&self, m: &PointCountMeasurement) -> f64 {
        self.diameter_m(m.equivalent_points / m.focal_px2, m.distance_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: rays on a fine grid of rows across the cylinder, each row's run of hits
    /// inside the sphere measured along the axis.
    fn ray_cast_count(r: f64, z: f64, big_r: f64, f: f64) -> f64 {
        let axis = z + r;
        let step = 0.002; // px between rows
        let mut columns = 0.0;
        let half = (f * big_r / (z - big_r) / step).ceil() as i64;
        for j in -half..=half {
            let y = j as f64 * step / f;
            // Ray (x, y, 1) against the cylinder x free, (y, z) circle at (0, axis) radius r.
            let (a, b, c) = (y * y + 1.0, -2.0 * axis, axis * axis - r * r);
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                continue;
            }
            let t = (-b - disc.sqrt()) / (2.0 * a); // depth of the front hit
            let dy = y * t;
            let dz = t - z;
            let along = big_r * big_r - dy * dy - dz * dz;
            if along > 0.0 {
                // Columns along the axis at this depth, in px.
                columns += 2.0 * along.sqrt() / t * f;
            }
        }
        columns * step / (f * f)
    }

    #[test]
    fn matches_brute_force_ray_casting() {
        let m = IntrinsicsModel { sphere_radius_m: 0.08 };
        for (d, z) in [(0.018, 1.5), (0.048, 0.8), (0.032, 1.1)] {
            let exact = ray_cast_count(d / 2.0, z, 0.08, 570.0);
            let model = m.count_per_focal2(d / 2.0, z);
            assert!((model / exact - 1.0).abs() < 5e-4, "d {d} z {z}: {model} vs {exact}");
        }
    }

    #[test]
    fn agrees_with_equations_1_and_2_where_they_hold() {
        // For a thin cylinder, n = d * h / z_axis^2 with h = D sqrt(1 - d^2 / D^2) (eq. 1).
        let m = IntrinsicsModel { sphere_radius_m: 0.08 };
        let (d, z): (f64, f64) = (0.004, 1.2);
        let h = 0.16 * (1.0 - d * d / (0.16 * 0.16)).sqrt();
        let eq2 = d * h / ((z + d / 2.0) * (z + d / 2.0));
        assert!((m.count_per_focal2(d / 2.0, z) / eq2 - 1.0).abs() < 2e-3);
    }

    #[test]
    fn inverse_round_trips_over_the_range() {
        let m = IntrinsicsModel { sphere_radius_m: 0.08 };
        for d in [0.01, 0.018, 0.026, 0.032, 0.048, 0.06] {
            for z in [0.8, 1.2, 1.6, 2.5] {
                let n = m.count_per_focal2(d / 2.0, z);
                assert!((m.diameter_m(n, z) - d).abs() < 1e-8, "d {d} z {z}");
            }
        }
    }
}
