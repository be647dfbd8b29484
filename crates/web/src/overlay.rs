//! What is drawn on a frame, in that frame's pixels: the detected rungs' axes, the measured
//! rung's axis, and the planned claw's poses (each as the TCP and an arrow along its x axis).
//! Everything is projected on the server with the camera's model and the frame's pose, so the
//! page only draws lines.

use nalgebra::{Isometry3, Point3, Vector3};
use rung_plan::HookPlan;
use rung_rgbd::CameraModel;
use rung_robot::Pose2;
use serde::Serialize;

/// A labelled segment in image pixels (column, row).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageSegment {
    /// What it shows (`rung`, `target`, `estimate`, or the claw's phase).
    pub label: String,
    /// One end (px).
    pub a: [f64; 2],
    /// The other end (px).
    pub b: [f64; 2],
}

/// Everything drawn on one frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FrameOverlay {
    /// The detected rungs (the detector's target labelled `target`).
    pub rungs: Vec<ImageSegment>,
    /// The measured rung's axis.
    pub estimate: Option<ImageSegment>,
    /// The planned claw at pre-insert, insertion and lift.
    pub claw: Vec<ImageSegment>,
}

/// Half the length of the estimate's axis drawn (m).
const AXIS_HALF_M: f64 = 0.15;
/// The length of a claw pose's arrow along the TCP's x axis (m).
const CLAW_ARROW_M: f64 = 0.1;

/// The segment from `a` to `b` (odom) in the pixels of a camera at `camera_odom`, labelled;
/// `None` when either end lies behind the camera.
///
/// ```
/// use nalgebra::{Isometry3, Point3};
/// let camera = rung_rgbd::CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
/// let s = rung_web::project_segment(&camera, &Isometry3::identity(), &Point3::new(0.0, 0.0, 2.0), &Point3::new(0.4, 0.0, 2.0), "x").unwrap();
/// assert_eq!((s.a, s.b), ([319.5, 239.5], [419.5, 239.5]));
/// assert!(rung_web::project_segment(&camera, &Isometry3::identity(), &Point3::new(0.0, 0.0, -1.0), &Point3::new(0.0, 0.0, 2.0), "x").is_none());
/// ```
pub fn project_segment(
    camera: &CameraModel,
    camera_odom: &Isometry3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    label: &str,
) -> Option<ImageSegment> {
    let (ua, va) = camera.project(&camera_odom.inverse_transform_point(a))?;
    let (ub, vb) = camera.project(&camera_odom.inverse_transform_point(b))?;
    Some(ImageSegment { label: label.into(), a: [ua, va], b: [ub, vb] })
}

/// The measured rung's axis, `AXIS_HALF_M` either side of its centre (odom).
pub(crate) fn estimate_segment(
    camera: &CameraModel,
    camera_odom: &Isometry3<f64>,
    estimate: &rung_plan::RungEstimate,
) -> Option<ImageSegment> {
    let half = estimate.axis.into_inner() * AXIS_HALF_M;
    project_segment(
        camera,
        camera_odom,
        &(estimate.centre - half),
        &(estimate.centre + half),
        &format!("{:.1} mm", estimate.diameter_m * 1e3),
    )
}

/// The planned claw's poses (odom: the TCP poses are in base_link at the base goal).
pub(crate) fn claw_poses(plan: &HookPlan) -> Vec<(&'static str, Isometry3<f64>)> {
    let goal = Pose2::from(plan.base_goal).isometry();
    [("pre-insert", &plan.pre_insert_tcp), ("insertion", &plan.insert_tcp), ("lift", &plan.lift_tcp)]
        .into_iter()
        .map(|(name, tcp)| (name, goal * tcp.isometry()))
        .collect()
}

/// The planned claw's poses as arrows in a camera's pixels.
pub(crate) fn claw_segments(camera: &CameraModel, camera_odom: &Isometry3<f64>, plan: &HookPlan) -> Vec<ImageSegment> {
    claw_poses(plan)
        .into_iter()
        .filter_map(|(name, pose)| {
            let origin = pose * Point3::origin();
            let tip = pose * Point3::from(Vector3::x() * CLAW_ARROW_M);
            project_segment(camera, camera_odom, &origin, &tip, name)
        })
        .collect()
}
