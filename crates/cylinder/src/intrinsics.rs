//! The diameter from the camera model alone: eqs. 1-2 of the paper, integrated exactly over
//! the visible surface of a cylinder seen across the optical axis, with the depth sensor's
//! known losses.

use serde::{Deserialize, Serialize};

use crate::PointCountMeasurement;

/// What a depth sensor loses on a cylinder, relative to an ideal pinhole ray caster; each a
/// property of the sensor, not of the cylinder (`config/estimator.toml`, `[intrinsics]`), with
/// its uncertainty: what a user can know about the sensor, not what a simulator draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorLosses {
    /// Depth noise standard deviation at 1 m; it grows with `z^2` (disparity noise). Noise
    /// along the ray pushes points near the sphere's surface outside: the strip inside
    /// shortens as if the sphere's radius^2 were `R^2 - sigma^2`. Measured as the
    /// repeatability on a wall (`rung simulate --noise-report` does it in simulation).
    pub depth_noise_at_1m_m: f64,
    /// Its uncertainty (one standard deviation).
    pub depth_noise_at_1m_uncertainty_m: f64,
    /// Surfaces seen at a larger angle of incidence return no depth (structured light and
    /// time of flight lose grazing returns); 90 disables the cutoff.
    pub grazing_cutoff_deg: f64,
    /// Its uncertainty (one standard deviation).
    pub grazing_cutoff_uncertainty_deg: f64,
    /// Pixels lost on each side of the silhouette beyond those the counter takes back as
    /// undecided ([`crate::undecided_share`]): the matcher's bias at a depth edge.
    pub silhouette_loss_px: f64,
    /// Its uncertainty (one standard deviation).
    pub silhouette_loss_uncertainty_px: f64,
}

impl SensorLosses {
    /// An ideal sensor: every ray that meets the surface measures it exactly.
    pub fn none() -> Self {
        SensorLosses {
            depth_noise_at_1m_m: 0.0,
            depth_noise_at_1m_uncertainty_m: 0.0,
            grazing_cutoff_deg: 90.0,
            grazing_cutoff_uncertainty_deg: 0.0,
            silhouette_loss_px: 0.0,
            silhouette_loss_uncertainty_px: 0.0,
        }
    }
}

impl Default for SensorLosses {
    /// A PrimeSense (Xtion PRO Live) sensor, from what its user can know:
    ///
    /// - depth noise: the paper's repeatability, 5 mm at 0.8 m and 12 mm at 1.5 m, fitted by
    ///   `k z^2` in least squares: `k = 5.5 mm`; the two figures alone give 7.8 and 5.3 mm, so
    ///   +-1.3 mm. (Its effect on a count is `sigma^2 / 2 R^2`, a few tenths of a per cent.)
    /// - grazing cutoff: structured-light depth is lost beyond 70-85 deg of incidence (the
    ///   projected dots stretch and dim until the window no longer matches; a user measures it
    ///   by turning a board until its depth drops out): 78 +- 8 deg.
    /// - silhouette: with the undecided pixels taken back, a correlation matcher assigns a
    ///   window straddling an edge to the surface that fills more of it, so the silhouette is
    ///   unbiased to within a quarter pixel either way: 0 +- 0.25 px.
    fn default() -> Self {
        SensorLosses {
            depth_noise_at_1m_m: 0.0055,
            depth_noise_at_1m_uncertainty_m: 0.0013,
            grazing_cutoff_deg: 78.0,
            grazing_cutoff_uncertainty_deg: 8.0,
            silhouette_loss_px: 0.0,
            silhouette_loss_uncertainty_px: 0.25,
        }
    }
}

/// The pinhole count of a cylinder of a given diameter, and its inverse, for users with no
/// calibration.
///
/// A cylinder of radius `r` whose axis lies at depth `L`, across the optical axis, is seen
/// between the tangent rays at `+-asin(r / L)`. A ray at angle `psi` meets the front surface at
/// range `s = L cos(psi) - sqrt(r^2 - L^2 sin^2(psi))`. The sphere (radius `R`) is centred
/// where [`crate::PointCounter`] centres it: on the central ray at depth `z`, a fraction
/// [`crate::CENTROID_DEPTH_FRACTION`] of `r` behind the front, so `L = z + r pi / 4`. It keeps
/// a strip of length `2 sqrt(R^2 - delta^2)` of each line along the axis, `delta` the hit's
/// distance from the centre in the cross-section. Rows fall at `fy d(tan psi)` and columns along
/// the axis at `fx / depth`, so
/// `n = fx fy integral w(psi) sec^2(psi) 2 sqrt(R^2 - sigma^2 - delta^2) / (s cos psi) dpsi`
/// with `w` the sensor's [`SensorLosses`] (grazing cutoff, silhouette loss). For thin
/// cylinders and an ideal sensor it is the paper's `n = d h fx fy / z^2` (eq. 2, `h` of eq. 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntrinsicsModel {
    /// The counting sphere's radius `R`, m.
    pub sphere_radius_m: f64,
    /// What the sensor loses of the surface.
    pub losses: SensorLosses,
}

const SAMPLES: usize = 256;

impl IntrinsicsModel {
    /// Expected points for radius `r` (m) with the sphere's centre at depth `z` (m), seen with
    /// focal lengths `fx`, `fy` (px).
    ///
    /// ```
    /// use rung_cylinder::{IntrinsicsModel, SensorLosses};
    /// let m = IntrinsicsModel { sphere_radius_m: 0.08, losses: SensorLosses::none() };
    /// // A thin pipe: eq. 2, n = d h fx fy / z^2 with h = 0.16 m.
    /// let n = m.expected_points(0.001, 1.0, 570.0, 570.0);
    /// assert!((n / (0.002 * 0.16 * 570.0 * 570.0) - 1.0).abs() < 0.01);
    /// ```
    pub fn expected_points(&self, r: f64, z: f64, fx: f64, fy: f64) -> f64 {
        let sigma = self.losses.depth_noise_at_1m_m * z * z;
        let big_r2 = self.sphere_radius_m * self.sphere_radius_m - sigma * sigma;
        let axis = z + r * (1.0 - crate::CENTROID_DEPTH_FRACTION);
        let psi_max = (r / axis).clamp(0.0, 1.0).asin();
        // The ray at psi meets the surface at incidence theta with axis sin(psi) = r sin(theta),
        // so the grazing cutoff keeps |psi| <= asin(r sin(cutoff) / axis); the silhouette loss
        // removes `silhouette_loss_px / fy` of tan(psi) at each edge.
        let psi_grazing = (r * self.losses.grazing_cutoff_deg.to_radians().sin() / axis).clamp(0.0, 1.0).asin();
        let psi_edge = (psi_max.tan() - self.losses.silhouette_loss_px / fy).max(0.0).atan();
        let psi_keep = psi_max.min(psi_grazing).min(psi_edge);
        // psi = psi_keep sin(t) removes the square-root behaviour at the silhouette.
        let dt = std::f64::consts::PI / SAMPLES as f64;
        let mut sum = 0.0;
        for i in 0..SAMPLES {
            let t = -std::f64::consts::FRAC_PI_2 + (i as f64 + 0.5) * dt;
            let psi = psi_keep * t.sin();
            let dpsi = psi_keep * t.cos() * dt;
            let (sin, cos) = psi.sin_cos();
            let s = axis * cos - (r * r - axis * axis * sin * sin).max(0.0).sqrt();
            let (hy, hz) = (s * sin, s * cos);
            let delta2 = hy * hy + (hz - z) * (hz - z);
            let half = (big_r2 - delta2).max(0.0).sqrt();
            sum += 2.0 * half / (hz * cos * cos) * dpsi;
        }
        sum * fx * fy
    }

    /// The diameter (m) whose expected count equals `points` at depth `z`, by a bracketed
    /// regula falsi (Illinois) on the radius.
    ///
    /// ```
    /// use rung_cylinder::{IntrinsicsModel, SensorLosses};
    /// let m = IntrinsicsModel { sphere_radius_m: 0.08, losses: SensorLosses::default() };
    /// let n = m.expected_points(0.013, 1.1, 570.0, 570.0);
    /// assert!((m.diameter_m(n, 1.1, 570.0, 570.0) - 0.026).abs() < 1e-9);
    /// ```
    pub fn diameter_m(&self, points: f64, z: f64, fx: f64, fy: f64) -> f64 {
        let f = |r: f64| self.expected_points(r, z, fx, fy) - points;
        let (mut lo, mut hi) = (1e-5, 0.95 * self.sphere_radius_m);
        let (mut f_lo, mut f_hi) = (f(lo), f(hi));
        if f_lo >= 0.0 {
            return 2.0 * lo;
        }
        if f_hi <= 0.0 {
            return 2.0 * hi;
        }
        let mut side = 0;
        for _ in 0..60 {
            let r = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            let fr = f(r);
            if fr.abs() <= 1e-12 * points.abs() || (hi - lo) < 1e-12 {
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
        self.diameter_m(m.equivalent_points, m.distance_m, m.focal_px.0, m.focal_px.1)
    }

    /// The standard deviation (m) that the sensor-loss terms' uncertainties give the diameter
    /// of `points` at depth `z`: each term moved by its uncertainty (within its range), the
    /// changes added in quadrature.
    ///
    /// ```
    /// use rung_cylinder::{IntrinsicsModel, SensorLosses};
    /// let m = IntrinsicsModel { sphere_radius_m: 0.08, losses: SensorLosses::default() };
    /// let n = m.expected_points(0.009, 1.5, 570.0, 570.0);
    /// // A quarter pixel each side of an 18 mm pipe 1.5 m away (6.8 px wide) is 7 %: about 1.3 mm.
    /// let s = m.diameter_uncertainty_m(n, 1.5, 570.0, 570.0);
    /// assert!(s > 0.001 && s < 0.002, "{s}");
    /// ```
    pub fn diameter_uncertainty_m(&self, points: f64, z: f64, fx: f64, fy: f64) -> f64 {
        let d0 = self.diameter_m(points, z, fx, fy);
        let l = self.losses;
        let moved = [
            SensorLosses { depth_noise_at_1m_m: l.depth_noise_at_1m_m + l.depth_noise_at_1m_uncertainty_m, ..l },
            SensorLosses {
                grazing_cutoff_deg: (l.grazing_cutoff_deg - l.grazing_cutoff_uncertainty_deg).clamp(1.0, 90.0),
                ..l
            },
            SensorLosses { silhouette_loss_px: l.silhouette_loss_px + l.silhouette_loss_uncertainty_px, ..l },
        ];
        moved
            .iter()
            .map(|losses| IntrinsicsModel { losses: *losses, ..*self }.diameter_m(points, z, fx, fy) - d0)
            .map(|delta| delta * delta)
            .sum::<f64>()
            .sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: f64 = 570.0;

    fn ideal() -> IntrinsicsModel {
        IntrinsicsModel { sphere_radius_m: 0.08, losses: SensorLosses::none() }
    }

    /// Brute force: rays on a fine grid of rows across the cylinder, each row's run of hits
    /// inside the sphere measured along the axis.
    fn ray_cast_count(r: f64, z: f64, big_r: f64, cutoff_deg: f64) -> f64 {
        let axis = z + r * std::f64::consts::FRAC_PI_4;
        let step = 0.002; // px between rows
        let mut columns = 0.0;
        let half = (F * big_r / (z - big_r) / step).ceil() as i64;
        for j in -half..=half {
            let y = j as f64 * step / F;
            // Ray (x, y, 1) against the cylinder x free, (y, z) circle at (0, axis) radius r.
            let (a, b, c) = (y * y + 1.0, -2.0 * axis, axis * axis - r * r);
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                continue;
            }
            let t = (-b - disc.sqrt()) / (2.0 * a); // depth of the front hit
            let (dy, dz) = (y * t, t - z);
            let normal = (y * t, t - axis);
            let cos_incidence = -(y * normal.0 + normal.1) / (r * (y * y + 1.0).sqrt());
            let along = big_r * big_r - dy * dy - dz * dz;
            if along > 0.0 && cos_incidence >= cutoff_deg.to_radians().cos() {
                columns += 2.0 * along.sqrt() / t * F;
            }
        }
        columns * step
    }

    #[test]
    fn matches_brute_force_ray_casting() {
        for (d, z) in [(0.018, 1.5), (0.048, 0.8), (0.032, 1.1)] {
            let exact = ray_cast_count(d / 2.0, z, 0.08, 90.0);
            let model = ideal().expected_points(d / 2.0, z, F, F);
            assert!((model / exact - 1.0).abs() < 5e-4, "d {d} z {z}: {model} vs {exact}");
            let cut = IntrinsicsModel {
                losses: SensorLosses { grazing_cutoff_deg: 70.0, ..SensorLosses::none() },
                ..ideal()
            };
            let exact = ray_cast_count(d / 2.0, z, 0.08, 70.0);
            let model = cut.expected_points(d / 2.0, z, F, F);
            assert!((model / exact - 1.0).abs() < 5e-4, "cutoff, d {d} z {z}: {model} vs {exact}");
        }
    }

    #[test]
    fn agrees_with_equations_1_and_2_where_they_hold() {
        // For a thin cylinder, n = d * h * fx * fy / z_axis^2 with h = D sqrt(1 - d^2 / D^2) (eq. 1).
        let (d, z): (f64, f64) = (0.004, 1.2);
        let h = 0.16 * (1.0 - d * d / (0.16 * 0.16)).sqrt();
        let axis = z + d / 2.0 * std::f64::consts::FRAC_PI_4;
        let eq2 = d * h * F * F / (axis * axis);
        assert!((ideal().expected_points(d / 2.0, z, F, F) / eq2 - 1.0).abs() < 2e-3);
    }

    #[test]
    fn each_loss_removes_what_its_physics_says() {
        let (r, z) = (0.024, 1.0);
        let n0 = ideal().expected_points(r, z, F, F);
        // A 70 deg cutoff keeps sin(70) of the projected width.
        let cut =
            IntrinsicsModel { losses: SensorLosses { grazing_cutoff_deg: 70.0, ..SensorLosses::none() }, ..ideal() };
        assert!((cut.expected_points(r, z, F, F) / n0 - 70f64.to_radians().sin()).abs() < 0.01);
        // One pixel off each side of a silhouette 2 r f / L px wide.
        let edge =
            IntrinsicsModel { losses: SensorLosses { silhouette_loss_px: 1.0, ..SensorLosses::none() }, ..ideal() };
        let width_px = 2.0 * r * F / (z + r * std::f64::consts::FRAC_PI_4);
        assert!((edge.expected_points(r, z, F, F) / n0 - (1.0 - 2.0 / width_px)).abs() < 0.01);
        // 20 mm of noise shortens a 160 mm strip by about sigma^2 / (2 R^2) = 3.1 %.
        let noisy =
            IntrinsicsModel { losses: SensorLosses { depth_noise_at_1m_m: 0.02, ..SensorLosses::none() }, ..ideal() };
        assert!((noisy.expected_points(r, z, F, F) / n0 - (1.0 - 0.0004 / (2.0 * 0.0064))).abs() < 0.01);
    }

    #[test]
    fn inverse_round_trips_over_the_range() {
        for m in [ideal(), IntrinsicsModel { losses: SensorLosses::default(), ..ideal() }] {
            for d in [0.01, 0.018, 0.026, 0.032, 0.048, 0.06] {
                for z in [0.8, 1.2, 1.6, 2.5] {
                    let n = m.expected_points(d / 2.0, z, F, F);
                    assert!((m.diameter_m(n, z, F, F) - d).abs() < 1e-8, "d {d} z {z}");
                }
            }
        }
    }
}
