//! Hand-made depth images: exact pipes painted into a depth image, for tests and examples.

use nalgebra::{Point3, Vector3};
use rung_rgbd::{CameraModel, DepthImage};

/// Paints a capped pipe (centre, axis direction, diameter and length in metres, optical frame)
/// into `depth`, keeping whatever is nearer; exact ray casting of the pixel centres, no noise.
///
/// ```
/// use rung_rgbd::{CameraModel, DepthImage};
/// let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
/// let mut depth = DepthImage::new(64, 48);
/// rung_detect::paint_pipe(&camera, &mut depth, &nalgebra::Point3::new(0.0, 0.0, 1.0), &nalgebra::Vector3::x(), 0.04, 0.5);
/// // The front surface: 1 - sqrt(0.02^2 - 0.01^2) for the row 0.01 m above the axis.
/// assert!((depth.get(32, 23) - 0.98268).abs() < 1e-4);
/// assert_eq!(depth.get(32, 10), 0.0);
/// ```
pub fn paint_pipe(
    camera: &CameraModel,
    depth: &mut DepthImage,
    center: &Point3<f64>,
    axis: &Vector3<f64>,
    diameter_m: f64,
    length_m: f64,
) {
    let a = axis.normalize();
    let r2 = 0.25 * diameter_m * diameter_m;
    let w = -center.coords;
    for v in 0..depth.height {
        for u in 0..depth.width {
            let (x, y) = camera.normalized(u as f64, v as f64);
            let d = Vector3::new(x, y, 1.0);
            let (da, wa) = (d.dot(&a), w.dot(&a));
            let (dp, wp) = (d - a * da, w - a * wa);
            let qa = dp.norm_squared();
            if qa < 1e-15 {
                continue;
            }
            let qb = dp.dot(&wp);
            let disc = qb * qb - qa * (wp.norm_squared() - r2);
            if disc < 0.0 {
                continue;
            }
            let t = (-qb - disc.sqrt()) / qa;
            if t <= 0.0 || (wa + t * da).abs() > 0.5 * length_m {
                continue;
            }
            let old = depth.get(u, v);
            if old == 0.0 || (t as f32) < old {
                depth.set(u, v, t as f32);
            }
        }
    }
}
