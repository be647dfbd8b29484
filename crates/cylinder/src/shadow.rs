//! Where the projector of a structured-light sensor cannot help the matcher: the geometry of
//! its shadow beside a cylinder, for an axis at any angle to the baseline.
//!
//! The projector sits `baseline_m` from the camera along the camera's x axis (the image rows).
//! A cylinder's surface is seen by the camera over the half facing it and lit by the projector
//! over the half facing the projector; in the cross-section, the two halves differ by the angle
//! the baseline subtends across the axis, `alpha = b_perp / L` (`b_perp = b |sin theta|` for an
//! axis at image angle `theta` to the rows, `L` the axis's range). The camera therefore sees a
//! sliver of the surface the projector does not light, near the silhouette away from the
//! projector, of projected width `r (1 - cos alpha)`: a few hundredths of a millimetre, far less
//! than a pixel ([`self_shadow_width_m`]).
//!
//! What matters for the count is beside the cylinder: its shadow on the background, a strip
//! `W = fx b (1 / z_cylinder - 1 / z_background)` pixels wide along the rows, so
//! `W |sin theta|` pixels wide across the silhouette edge away from the projector. A correlation
//! window straddling that edge sees the cylinder's pattern and no competing background pattern
//! when the strip is at least half a window wide: the edge behaves like a vertical cylinder's,
//! not like a horizontal one's (whose edges both border the lit background). The share of a
//! half window the strip covers, [`shadow_border_fraction`], is 0 for an axis along the
//! baseline and 1 once `W |sin theta|` reaches half the window; how much that changes the count
//! is the sensor's matcher's business and is calibrated (vertical calibration frames).

use serde::{Deserialize, Serialize};

/// Which side of the camera the projector sits on, along the camera's x axis (the image rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProjectorOn {
    /// At `+baseline` along x: the shadow falls left of near objects.
    Right,
    /// At `-baseline` along x: the shadow falls right of near objects.
    Left,
}

/// What the estimator needs to know about a structured-light sensor's geometry: datasheet values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProjectorGeometry {
    /// Projector-camera baseline along the camera's x axis (the Xtion PRO Live: 75 mm).
    pub baseline_m: f64,
    /// Which side of the camera the projector is on.
    pub side: ProjectorOn,
    /// Side of the matcher's square correlation window (PrimeSense: 9 px).
    pub correlation_window_px: f64,
}

impl Default for ProjectorGeometry {
    fn default() -> Self {
        ProjectorGeometry { baseline_m: 0.075, side: ProjectorOn::Right, correlation_window_px: 9.0 }
    }
}

impl ProjectorGeometry {
    /// True when the image direction `(dx, dy)` (unit) points away from the projector by more
    /// than `sin(6 deg)`: from a near object toward where its shadow falls.
    ///
    /// ```
    /// let g = rung_cylinder::ProjectorGeometry::default(); // projector on the right
    /// assert!(g.points_away(-1.0, 0.0) && !g.points_away(1.0, 0.0) && !g.points_away(0.0, 1.0));
    /// ```
    pub fn points_away(&self, dx: f64, _dy: f64) -> bool {
        let toward = match self.side {
            ProjectorOn::Right => dx,
            ProjectorOn::Left => -dx,
        };
        toward < -(6f64.to_radians().sin())
    }

    /// Width (px, along the rows) of the shadow a cylinder at depth `z_m` casts on a background
    /// at depth `background_m` (`None`: nothing behind it, the shadow reaches infinity).
    ///
    /// ```
    /// let g = rung_cylinder::ProjectorGeometry::default();
    /// // 570 px x 75 mm x (1/1 - 1/2) m^-1 = 21.4 px.
    /// assert!((g.shadow_width_px(1.0, Some(2.0), 570.0) - 21.375).abs() < 1e-9);
    /// ```
    pub fn shadow_width_px(&self, z_m: f64, background_m: Option<f64>, fx: f64) -> f64 {
        let inverse_background = background_m.filter(|&zb| zb > z_m).map_or(0.0, |zb| 1.0 / zb);
        (fx * self.baseline_m * (1.0 / z_m - inverse_background)).max(0.0)
    }

    /// The share of a half correlation window that the projector's shadow covers beside the
    /// silhouette edge away from the projector, in `[0, 1]`: `W |sin theta| / (window / 2)`
    /// clamped, for an axis at image angle `image_angle_rad` from the rows (see the module
    /// docs).
    ///
    /// ```
    /// let g = rung_cylinder::ProjectorGeometry::default();
    /// let vertical = std::f64::consts::FRAC_PI_2;
    /// assert_eq!(g.shadow_border_fraction(0.0, 1.2, Some(1.9), 570.0), 0.0);
    /// assert_eq!(g.shadow_border_fraction(vertical, 1.2, Some(1.9), 570.0), 1.0);
    /// // 15 deg with the wall 0.1 m behind: a strip 2.8 px x sin 15 deg = 0.7 px of 4.5.
    /// let f = g.shadow_border_fraction(15f64.to_radians(), 1.2, Some(1.3), 570.0);
    /// assert!((f - 0.16).abs() < 0.01);
    /// ```
    pub fn shadow_border_fraction(&self, image_angle_rad: f64, z_m: f64, background_m: Option<f64>, fx: f64) -> f64 {
        let strip = self.shadow_width_px(z_m, background_m, fx) * image_angle_rad.sin().abs();
        (strip / (0.5 * self.correlation_window_px)).clamp(0.0, 1.0)
    }
}

/// Projected width (m) of the sliver of a cylinder of radius `radius_m`, axis at range `range_m`
/// and image angle `image_angle_rad` from the baseline, that the camera sees and the projector
/// does not light: `r (1 - cos alpha)`, `alpha = b |sin theta| / L`.
///
/// ```
/// // A 48 mm pipe 1 m away, vertical: 0.07 mm, a tenth of a pixel's footprint there.
/// let w = rung_cylinder::self_shadow_width_m(0.024, 1.0, std::f64::consts::FRAC_PI_2, 0.075);
/// assert!((w - 6.7e-5).abs() < 1e-6);
/// ```
pub fn self_shadow_width_m(radius_m: f64, range_m: f64, image_angle_rad: f64, baseline_m: f64) -> f64 {
    let alpha = (baseline_m * image_angle_rad.sin().abs() / range_m).atan();
    radius_m * (1.0 - alpha.cos())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The fraction lies in [0, 1], is the same for theta and pi - theta and -theta, grows
        /// with |sin theta| and with the depth gap to the background.
        #[test]
        fn shadow_border_fraction_is_bounded_symmetric_and_monotone(
            theta in 0.0f64..std::f64::consts::PI, z in 0.5f64..3.0, gap in 0.0f64..3.0, fx in 300.0f64..1200.0,
        ) {
            let g = ProjectorGeometry::default();
            let f = g.shadow_border_fraction(theta, z, Some(z + gap), fx);
            prop_assert!((0.0..=1.0).contains(&f));
            prop_assert!((f - g.shadow_border_fraction(std::f64::consts::PI - theta, z, Some(z + gap), fx)).abs() < 1e-12);
            prop_assert!((f - g.shadow_border_fraction(-theta, z, Some(z + gap), fx)).abs() < 1e-12);
            let steeper = (theta.sin().abs() + 0.1).min(1.0).asin();
            prop_assert!(g.shadow_border_fraction(steeper, z, Some(z + gap), fx) >= f - 1e-12);
            prop_assert!(g.shadow_border_fraction(theta, z, Some(z + gap + 0.5), fx) >= f - 1e-12);
            prop_assert!(g.shadow_border_fraction(theta, z, None, fx) >= f - 1e-12);
        }

        /// The self-shadowed sliver is never wider than alpha^2 r / 2 and vanishes along the baseline.
        #[test]
        fn self_shadow_is_second_order_in_the_baseline(r in 0.005f64..0.05, z in 0.5f64..3.0, theta in 0.0f64..3.2) {
            let w = self_shadow_width_m(r, z, theta, 0.075);
            let alpha = 0.075 * theta.sin().abs() / z;
            prop_assert!(w >= 0.0 && w <= r * alpha * alpha / 2.0 + 1e-15);
            prop_assert!(self_shadow_width_m(r, z, 0.0, 0.075) == 0.0);
        }
    }

    #[test]
    fn a_background_in_front_or_absent_is_handled() {
        let g = ProjectorGeometry::default();
        // No background: the shadow reaches infinity, fx b / z.
        assert!((g.shadow_width_px(1.5, None, 570.0) - 570.0 * 0.075 / 1.5).abs() < 1e-12);
        // A "background" nearer than the cylinder (clutter in front) is no background.
        assert_eq!(g.shadow_width_px(1.5, Some(1.0), 570.0), g.shadow_width_px(1.5, None, 570.0));
    }
}
