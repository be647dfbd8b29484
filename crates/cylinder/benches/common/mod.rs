//! Scenes the benchmarks share.

use rung_rgbd::{CameraModel, DepthImage};

/// A horizontal pipe of radius `r` with its axis at depth `z` on the optical axis, in front of
/// a wall at 2 m.
pub fn pipe_depth(camera: &CameraModel, r: f64, z: f64) -> DepthImage {
    let mut depth = DepthImage::new(camera.width, camera.height);
    for v in 0..camera.height {
        let y = (v as f64 - camera.cy) / camera.fy;
        // Ray (x, y, 1) meets the circle (Y, Z) = (0, z) of radius r at depth t.
        let (a, b, c) = (y * y + 1.0, -2.0 * z, z * z - r * r);
        let disc = b * b - 4.0 * a * c;
        let t = if disc >= 0.0 { (-b - disc.sqrt()) / (2.0 * a) } else { 2.0 };
        for u in 0..camera.width {
            depth.set(u, v, t as f32);
        }
    }
    depth
}
