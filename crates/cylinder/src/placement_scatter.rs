//! The point count's error from one placement to the next, which the frames of one placement
//! cannot show.
//!
//! A still scene gives a structured-light sensor the same outline in every frame: which pixels
//! at the cylinder's edge read is decided by the edge's sub-pixel position and the projector's
//! dots there, and neither changes while nothing moves. So the frames of one approach agree
//! with each other much better than with the truth, and eq. 3, which weighs each method by its
//! spread over the frames, trusts the count too much. The calibration measures that scatter:
//! the mean square of each placement's mean residual about the model, less the part the frames'
//! own spread explains, in pixels of width at the placement's range (the outline's error is
//! fixed in pixels), separately along and across the sensor's baseline.

use serde::{Deserialize, Serialize};

use crate::{mean_std, ALONG_BASELINE_BELOW};

/// The placement scatter of the point count, in pixels of the cylinder's width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementScatter {
    /// Axes along the baseline (horizontal pipes), px.
    pub along_baseline_px: f64,
    /// Axes across it (vertical pipes), px; the along value when the calibration saw none.
    pub across_baseline_px: f64,
}

/// One calibration placement: its frames' residuals (model minus truth) and where it was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementResiduals<'a> {
    /// Each frame's model diameter minus the truth, mm.
    pub residuals_mm: &'a [f64],
    /// The sphere centre's mean depth, m.
    pub distance_m: f64,
    /// The mean shadow-border fraction of its frames (0 along the baseline, 1 across).
    pub shadow_border: f64,
    /// The camera's horizontal focal length, px.
    pub fx_px: f64,
}

impl PlacementScatter {
    /// Measures the scatter from calibration placements of two or more frames each; `None`
    /// when no orientation has two such placements.
    ///
    /// ```
    /// use rung_cylinder::{PlacementResiduals, PlacementScatter};
    /// // At 1 m with fx = 500 px a pixel is 2 mm: placements 1 mm off either way are 0.5 px.
    /// let (high, low) = ([1.0; 3], [-1.0; 3]);
    /// let placement = |r| PlacementResiduals { residuals_mm: r, distance_m: 1.0, shadow_border: 0.0, fx_px: 500.0 };
    /// let s = PlacementScatter::measure(&[placement(&high[..]), placement(&low[..])]).unwrap();
    /// assert!((s.along_baseline_px - 0.5).abs() < 1e-12 && s.across_baseline_px == s.along_baseline_px);
    /// ```
    pub fn measure(placements: &[PlacementResiduals]) -> Option<Self> {
        let scatter = |member: fn(f64) -> bool| -> Option<f64> {
            let excess: Vec<f64> = placements
                .iter()
                .filter(|p| member(p.shadow_border) && p.residuals_mm.len() >= 2)
                .filter(|p| p.distance_m > 0.0 && p.fx_px > 0.0)
                .map(|p| {
                    let (mean, std) = mean_std(p.residuals_mm);
                    let pixel_mm = p.distance_m * 1e3 / p.fx_px;
                    (mean * mean - std * std / p.residuals_mm.len() as f64) / (pixel_mm * pixel_mm)
                })
                .collect();
            (excess.len() >= 2).then(|| (excess.iter().sum::<f64>() / excess.len() as f64).max(0.0).sqrt())
        };
        let along = scatter(|b| b < ALONG_BASELINE_BELOW);
        let across = scatter(|b| b > 1.0 - ALONG_BASELINE_BELOW);
        match (along, across) {
            (Some(a), Some(c)) => Some(PlacementScatter { along_baseline_px: a, across_baseline_px: c }),
            (Some(s), None) | (None, Some(s)) => Some(PlacementScatter { along_baseline_px: s, across_baseline_px: s }),
            (None, None) => None,
        }
    }

    /// The scatter (px) of a cylinder whose edge borders the projector's shadow by the fraction
    /// `shadow_border`: the two orientations' variances mixed by it.
    ///
    /// ```
    /// let s = rung_cylinder::PlacementScatter { along_baseline_px: 0.3, across_baseline_px: 0.4 };
    /// assert!((s.at(0.5) - (0.5f64 * 0.09 + 0.5 * 0.16).sqrt()).abs() < 1e-12);
    /// ```
    pub fn at(&self, shadow_border: f64) -> f64 {
        let f = shadow_border.clamp(0.0, 1.0);
        ((1.0 - f) * self.along_baseline_px.powi(2) + f * self.across_baseline_px.powi(2)).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placement(residuals_mm: &[f64], distance_m: f64, shadow_border: f64) -> PlacementResiduals<'_> {
        PlacementResiduals { residuals_mm, distance_m, shadow_border, fx_px: 570.0 }
    }

    #[test]
    fn frame_noise_is_not_counted_as_placement_scatter() {
        // Four frames of sample std s about means of +-s/2 = +-s/sqrt(4): the placements are as
        // far apart as their frames' spread predicts, so they have no scatter of their own.
        let s = 0.6f64;
        let (e, d) = (s / 2.0, s * (3.0f64 / 4.0).sqrt());
        let up = [e + d, e - d, e + d, e - d];
        let down = [-e + d, -e - d, -e + d, -e - d];
        let scatter = PlacementScatter::measure(&[placement(&up, 1.2, 0.0), placement(&down, 1.2, 0.0)]).unwrap();
        assert!(scatter.along_baseline_px < 1e-6, "{scatter:?}");
    }

    #[test]
    fn scatter_is_in_pixels_at_each_range_and_per_orientation() {
        // Along: +-1 mm at 0.57 m (1 px = 1 mm) is 1 px; across: +-3 mm at 1.14 m (1 px = 2 mm) is 1.5 px.
        let units = [
            placement(&[1.0, 1.0], 0.57, 0.0),
            placement(&[-1.0, -1.0], 0.57, 0.0),
            placement(&[3.0, 3.0], 1.14, 1.0),
            placement(&[-3.0, -3.0], 1.14, 1.0),
            // One frame only: no spread to subtract, left out.
            placement(&[50.0], 1.0, 0.5),
        ];
        let s = PlacementScatter::measure(&units).unwrap();
        assert!((s.along_baseline_px - 1.0).abs() < 1e-9, "{s:?}");
        assert!((s.across_baseline_px - 1.5).abs() < 1e-9, "{s:?}");
        assert!((s.at(0.0) - 1.0).abs() < 1e-12 && (s.at(1.0) - 1.5).abs() < 1e-12 && (s.at(7.0) - 1.5).abs() < 1e-12);
        assert!(PlacementScatter::measure(&units[..1]).is_none());
    }
}
