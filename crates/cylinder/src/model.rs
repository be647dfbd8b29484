use crate::{Calibration, IntrinsicsModel, PointCountMeasurement};

/// How a count becomes a diameter: a calibration, or the camera model alone.
#[derive(Debug, Clone, PartialEq)]
pub enum DiameterModel {
    Calibrated(Calibration),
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

    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            DiameterModel::Calibrated(_) => "calibrated",
            DiameterModel::Intrinsics(_) => "intrinsics-only",
        }
    }
}
