//! The rung estimate the planner starts from, and the fusion of re-measurements (the paper's
//! eq. 3, inverse-variance weights).

use nalgebra::{Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result};

/// A rung as the camera estimated it, in the REP-105 `odom` frame (z up, on the floor at
/// z = 0): the frame in which the base moves, so that estimates taken from different base
/// poses can be fused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "EstimateRecord", try_from = "EstimateRecord")]
pub struct RungEstimate {
    /// A point on the rung's axis, in front of the robot (m, odom).
    pub centre: Point3<f64>,
    /// The axis direction (either sign).
    pub axis: Unit<Vector3<f64>>,
    /// Diameter (m).
    pub diameter_m: f64,
    /// Standard deviation of the diameter (m).
    pub diameter_std_m: f64,
    /// Standard deviation of the centre, perpendicular to the axis (m, isotropic).
    pub centre_std_m: f64,
}

/// The serialised form: plain arrays.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct EstimateRecord {
    centre_m: [f64; 3],
    axis: [f64; 3],
    diameter_m: f64,
    diameter_std_m: f64,
    centre_std_m: f64,
}

impl From<RungEstimate> for EstimateRecord {
    fn from(e: RungEstimate) -> Self {
        Self {
            centre_m: e.centre.coords.into(),
            axis: e.axis.into_inner().into(),
            diameter_m: e.diameter_m,
            diameter_std_m: e.diameter_std_m,
            centre_std_m: e.centre_std_m,
        }
    }
}

impl TryFrom<EstimateRecord> for RungEstimate {
    type Error = String;
    fn try_from(r: EstimateRecord) -> std::result::Result<Self, String> {
        let axis = Vector3::from(r.axis);
        if axis.norm().is_nan() || axis.norm() <= 1e-9 {
            return Err("the rung axis must be a non-zero vector".into());
        }
        Ok(Self {
            centre: Point3::from(r.centre_m),
            axis: Unit::new_normalize(axis),
            diameter_m: r.diameter_m,
            diameter_std_m: r.diameter_std_m,
            centre_std_m: r.centre_std_m,
        })
    }
}

impl RungEstimate {
    /// An estimate of a rung across the robot's path (axis along odom y).
    ///
    /// ```
    /// let e = rung_plan::RungEstimate::horizontal_across([0.55, 0.0, 0.6], 0.032, 0.0005, 0.002);
    /// assert_eq!(e.axis.y, 1.0);
    /// ```
    pub fn horizontal_across(centre_m: [f64; 3], diameter_m: f64, diameter_std_m: f64, centre_std_m: f64) -> Self {
        Self { centre: Point3::from(centre_m), axis: Vector3::y_axis(), diameter_m, diameter_std_m, centre_std_m }
    }

    /// Checks finiteness and signs.
    pub fn validate(&self) -> Result<()> {
        let bad = |reason: String| Err(PlanError::InvalidEstimate { reason });
        if !self.centre.coords.iter().chain(self.axis.iter()).all(|v| v.is_finite()) {
            return bad("the centre or axis has a non-finite component".into());
        }
        if !(self.diameter_m.is_finite() && self.diameter_m > 0.0) {
            return bad(format!("diameter {} m is not positive", self.diameter_m));
        }
        let std_ok = |s: f64| s.is_finite() && s >= 0.0;
        if !std_ok(self.diameter_std_m) || !std_ok(self.centre_std_m) {
            return bad(format!(
                "standard deviations {} m (diameter) and {} m (centre) must be >= 0",
                self.diameter_std_m, self.centre_std_m
            ));
        }
        Ok(())
    }

    /// The axis' angle from the horizontal plane (rad).
    ///
    /// ```
    /// let e = rung_plan::RungEstimate::horizontal_across([1.0, 0.0, 0.5], 0.03, 0.0, 0.0);
    /// assert_eq!(e.tilt_rad(), 0.0);
    /// ```
    pub fn tilt_rad(&self) -> f64 {
        self.axis.z.abs().clamp(0.0, 1.0).asin()
    }

    /// Fuses re-measurements of one rung with inverse-variance weights: for two estimates the
    /// diameter is the paper's eq. 3, `s2^2/(s1^2+s2^2) m1 + s1^2/(s1^2+s2^2) m2`, and the fused
    /// standard deviation `sqrt(1 / sum 1/s_i^2)`. The centre is fused the same way with the
    /// centre deviations, and so is the axis (signs aligned with the first estimate). Estimates
    /// with a zero deviation dominate (weights of 1e18 per m^2).
    ///
    /// ```
    /// use rung_plan::RungEstimate;
    /// let a = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.030, 0.001, 0.004);
    /// let b = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.035, 0.002, 0.004);
    /// let f = RungEstimate::fuse(&[a, b]).unwrap();
    /// assert!((f.diameter_m - (4.0 * 0.030 + 1.0 * 0.035) / 5.0).abs() < 1e-12);
    /// assert!((f.diameter_std_m - (1.0_f64 / (1e6 + 0.25e6)).sqrt()).abs() < 1e-12);
    /// ```
    pub fn fuse(estimates: &[RungEstimate]) -> Result<RungEstimate> {
        let Some(first) = estimates.first() else {
            return Err(PlanError::InvalidEstimate { reason: "no estimates to fuse".into() });
        };
        for e in estimates {
            e.validate()?;
        }
        let weight = |s: f64| 1.0 / (s * s).max(1e-18);
        let (mut wd, mut d, mut wc) = (0.0, 0.0, 0.0);
        let mut c = Vector3::zeros();
        let mut axis = Vector3::zeros();
        for e in estimates {
            let w = weight(e.diameter_std_m);
            wd += w;
            d += w * e.diameter_m;
            let w = weight(e.centre_std_m);
            wc += w;
            c += w * e.centre.coords;
            let sign = if e.axis.dot(&first.axis) < 0.0 { -1.0 } else { 1.0 };
            axis += w * sign * e.axis.into_inner();
        }
        let std = |w: f64| if w >= 1e18 * estimates.len() as f64 * 0.999 { 0.0 } else { (1.0 / w).sqrt() };
        Ok(RungEstimate {
            centre: Point3::from(c / wc),
            axis: Unit::try_new(axis, 1e-12).unwrap_or(first.axis),
            diameter_m: d / wd,
            diameter_std_m: std(wd),
            centre_std_m: std(wc),
        })
    }
}
