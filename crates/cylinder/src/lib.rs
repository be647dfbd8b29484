//! The cylinder diameter estimator of Kawagoshi and Yamazaki, "Cylinder Detection From RGBD Data
//! Based on Radius Estimation Using Number of Measurement Points" (§IV-A): count the depth
//! points inside a sphere centred on the cylinder's surface; the count grows in proportion to
//! the diameter.
//!
//! The flow: [`PointCounter::measure`] (representative point, sphere, axis, corrected count),
//! then a [`DiameterModel`]: a [`Calibration`] fitted with [`Calibration::fit`] or the
//! [`IntrinsicsModel`] of the camera alone.

mod accuracy;
mod axis;
mod calibration;
mod config;
mod error;
mod intrinsics;
mod model;
mod point_count;
mod representative;
mod sphere;
mod stats;

pub use accuracy::{AccuracyCell, AccuracyTable, Measured};
pub use axis::CylinderAxis;
pub use calibration::{Calibration, CalibrationFit, CalibrationOptions, CalibrationSample, DistanceLine};
pub use config::{EstimatorConfig, PointCountConfig};
pub use error::CylinderError;
pub use intrinsics::IntrinsicsModel;
pub use model::DiameterModel;
pub use point_count::{PointCountMeasurement, PointCounter};
pub use representative::{representative_point, RepresentativePoint};
pub use sphere::{sample_sphere, sphere_window, SphereSample};
pub use stats::{fit_powers, group_by_gaps, mean_std, median, PolyFit};
