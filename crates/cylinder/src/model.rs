use crate::{shadow_border, Calibration, IntrinsicsModel, PointCountMeasurement};

/// How a count becomes a diameter: a calibration, or the camera model alone.
#[derive(Debug, Clone, PartialEq)]
pub enum DiameterModel {
    /// Fitted to frames of known diameters (`rung calibrate`).
    Calibrated(Calibration),
    /// From the camera's intrinsics and the sensor's losses alone.
    Intrinsics(IntrinsicsModel),
}

impl DiameterModel {
    /// The diameter (m) of a measurement.
    pub fn diameter_m(&self, m: &PointCountMeasurement) -> f64 {
        match self {
            DiameterModel::Calibrated(c) => c.diameter_of(m),
            DiameterModel::Intrinsics(i) => i.diameter_of(m),
        }
    }

    /// The count's placement scatter (px of width) the calibration measured for a measurement
    /// like `m` (its orientation to the baseline); `None` without one.
    pub fn placement_scatter_px(&self, m: &PointCountMeasurement) -> Option<f64> {
        let DiameterModel::Calibrated(c) = self else { return None };
        let border = c.shadow_border.as_ref().map_or(0.0, |t| shadow_border(m, &t.geometry));
        c.placement_scatter.map(|s| s.at(border))
    }

    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            DiameterModel::Calibrated(_) => "calibrated",
            DiameterModel::Intrinsics(_) => "intrinsics-only",
        }
    }
}
