//! The cylinder diameter estimator of Kawagoshi and Yamazaki, "Cylinder Detection From RGBD Data
//! Based on Radius Estimation Using Number of Measurement Points" (§IV-A): count the depth
//! points inside a sphere centred on the cylinder's surface; the count grows in proportion to
//! the diameter.
//!
//! The flow: [`PointCounter::measure`] (representative point, sphere, axis, corrected count),
//! then a [`DiameterModel`]: a [`Calibration`] fitted with [`Calibration::fit`] or the
//! [`IntrinsicsModel`] of the camera alone. The colour image gives a second estimate
//! ([`EdgeEstimator`], §IV-B, seeded by the point count), and [`fuse`] combines both over the
//! frames of one approach (§IV-C, eq. 3); [`DiameterEstimator::estimate_window`] runs the whole
//! chain on the frames of one approach.

mod accuracy;
mod axis;
mod calibration;
mod config;
mod edge;
mod error;
mod fusion;
mod gaps;
mod intrinsics;
mod model;
mod placement_scatter;
mod point_count;
mod representative;
mod residuals;
mod shadow;
mod sphere;
mod stats;
mod window;

pub use accuracy::{AccuracyCell, AccuracyTable, Measured};
pub use axis::CylinderAxis;
pub use calibration::{
    shadow_border, Calibration, CalibrationFit, CalibrationOptions, CalibrationSample, DistanceLine, ShadowBorderTerms,
    ALONG_BASELINE_BELOW,
};
pub use config::{EdgeConfig, EstimatorConfig, FusionConfig, PointCountConfig};
pub use edge::{silhouette_radius, EdgeEstimate, EdgeEstimator, EdgeSeed, ImageLine};
pub use error::CylinderError;
pub use fusion::{fuse, point_verdicts, FrameDiameters, FrameVerdict, Fusion, MethodStats, PointVerdict};
pub use gaps::undecided_share;
pub use intrinsics::{IntrinsicsModel, SensorLosses};
pub use model::DiameterModel;
pub use placement_scatter::{PlacementResiduals, PlacementScatter};
pub use point_count::{PointCountMeasurement, PointCounter, CENTROID_DEPTH_FRACTION, MIN_BACKGROUND_READINGS};
pub use representative::{representative_point, RepresentativePoint};
pub use residuals::{
    residual_structure, OutlyingCell, ResidualReport, ResidualUnit, Trend, PRACTICAL_MM, SIGNIFICANCE,
};
pub use shadow::{self_shadow_width_m, ProjectorGeometry, ProjectorOn};
pub use sphere::{sample_sphere, sphere_window, PixelMoments, SphereSample};
pub use stats::{fit_powers, group_by_gaps, least_squares, mean_std, median, PolyFit};
pub use window::{DiameterEstimator, FrameEstimate, Method, WindowEstimate, WindowFrame};
