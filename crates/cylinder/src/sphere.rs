//! The points of a depth image inside a sphere, scanning only the sphere's pixel window.

use nalgebra::{Matrix3, Point3, Vector3};
use rung_rgbd::{CameraModel, DepthImage, PixelRays};

/// The depth points inside a sphere: their number and their first and second moments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereSample {
    /// The sphere's centre (optical frame, m).
    pub center: Point3<f64>,
    /// Its radius, m.
    pub radius: f64,
    /// Points inside.
    pub count: usize,
    /// Mean of the points inside (optical frame, metres).
    pub mean: Point3<f64>,
    /// Covariance of the points inside (m^2).
    pub covariance: Matrix3<f64>,
    /// Moments of the pixel coordinates of the points inside (the ellipse of §IV-B).
    pub pixels: PixelMoments,
}

/// Mean and covariance of pixel coordinates `(u, v)`: an ellipse in the image.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PixelMoments {
    /// Mean column.
    pub mean_u: f64,
    /// Mean row.
    pub mean_v: f64,
    /// Variance of the columns, px^2.
    pub cov_uu: f64,
    /// Covariance of columns and rows, px^2.
    pub cov_uv: f64,
    /// Variance of the rows, px^2.
    pub cov_vv: f64,
}

impl PixelMoments {
    /// The image angle of the ellipse's long axis from the image's x axis, radians in
    /// `[0, pi)`, and the ratio of its axes (standard deviations, >= 1).
    ///
    /// ```
    /// let m = rung_cylinder::PixelMoments { mean_u: 0.0, mean_v: 0.0, cov_uu: 4.0, cov_uv: 0.0, cov_vv: 1.0 };
    /// assert_eq!(m.long_axis(), (0.0, 2.0));
    /// ```
    pub fn long_axis(&self) -> (f64, f64) {
        let angle = (0.5 * (2.0 * self.cov_uv).atan2(self.cov_uu - self.cov_vv)).rem_euclid(std::f64::consts::PI);
        let half_trace = 0.5 * (self.cov_uu + self.cov_vv);
        let spread = (0.25 * (self.cov_uu - self.cov_vv).powi(2) + self.cov_uv * self.cov_uv).sqrt();
        let (long, short) = (half_trace + spread, (half_trace - spread).max(0.0));
        let ratio = if short > 0.0 { (long / short).sqrt() } else { f64::INFINITY };
        (angle, ratio)
    }
}

/// The inclusive pixel window `(u0, v0, u1, v1)` that holds the projection of the sphere, or
/// `None` when the sphere is behind the camera or off the image.
///
/// ```
/// let c = rung_rgbd::CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
/// let (u0, v0, u1, v1) = rung_cylinder::sphere_window(&c, &nalgebra::Point3::new(0.0, 0.0, 1.0), 0.08).unwrap();
/// // 500 px * 0.08 m / 0.92 m = 43.5 px either side of the centre.
/// assert_eq!((u0, u1, v0, v1), (276, 363, 196, 283));
/// ```
pub fn sphere_window(camera: &CameraModel, center: &Point3<f64>, radius: f64) -> Option<(u32, u32, u32, u32)> {
    let near = center.z - radius;
    if near <= 1e-6 {
        return None;
    }
    // x/z is monotonic in x and in z, so its extremes over the sphere's bounding box lie at the
    // box's corners: a conservative bound in normalised coordinates.
    let bound = |c: f64| {
        let values = [
            (c - radius) / near,
            (c + radius) / near,
            (c - radius) / (center.z + radius),
            (c + radius) / (center.z + radius),
        ];
        (values.iter().cloned().fold(f64::INFINITY, f64::min), values.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
    };
    let (x0, x1) = bound(center.x);
    let (y0, y1) = bound(center.y);
    let (mut u0, mut v0, mut u1, mut v1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    let steps = if camera.is_distorted() { 4 } else { 1 };
    for i in 0..=steps {
        for j in 0..=steps {
            let x = x0 + (x1 - x0) * i as f64 / steps as f64;
            let y = y0 + (y1 - y0) * j as f64 / steps as f64;
            if let Some((u, v)) = camera.project(&Point3::new(x, y, 1.0)) {
                u0 = u0.min(u);
                u1 = u1.max(u);
                v0 = v0.min(v);
                v1 = v1.max(v);
            }
        }
    }
    let margin = if camera.is_distorted() { 2.0 } else { 0.0 };
    let clamp = |x: f64, max: u32| x.clamp(0.0, (max - 1) as f64);
    if u1 < -0.5 || v1 < -0.5 || u0 > camera.width as f64 - 0.5 || v0 > camera.height as f64 - 0.5 {
        return None;
    }
    Some((
        clamp((u0 - margin).floor(), camera.width) as u32,
        clamp((v0 - margin).floor(), camera.height) as u32,
        clamp((u1 + margin).ceil(), camera.width) as u32,
        clamp((v1 + margin).ceil(), camera.height) as u32,
    ))
}

/// Counts the depth points within `radius` of `center` and accumulates their moments.
///
/// ```
/// use rung_rgbd::{CameraModel, DepthImage, PixelRays};
/// let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
/// let mut depth = DepthImage::new(64, 48);
/// depth.data.fill(1.0); // a wall at 1 m: pixels 2 cm apart
/// let s = rung_cylinder::sample_sphere(&camera, &PixelRays::new(&camera), &depth, &nalgebra::Point3::new(0.0, 0.0, 1.0), 0.05);
/// assert!(s.count > 15 && s.count < 30); // pi * 2.5^2 = 19.6 pixels
/// ```
pub fn sample_sphere(
    camera: &CameraModel,
    rays: &PixelRays,
    depth: &DepthImage,
    center: &Point3<f64>,
    radius: f64,
) -> SphereSample {
    let mut count = 0usize;
    let mut sum = Vector3::zeros();
    let mut outer = Matrix3::zeros();
    // Pixel sums relative to the window's corner (small numbers, no cancellation).
    let (mut su, mut sv, mut suu, mut suv, mut svv) = (0u64, 0u64, 0u64, 0u64, 0u64);
    let mut corner = (0, 0);
    if let Some((u0, v0, u1, v1)) = sphere_window(camera, center, radius) {
        corner = (u0, v0);
        let r2 = (radius * radius) as f32;
        let c = center.cast::<f32>();
        for v in v0..=v1 {
            for u in u0..=u1 {
                let z = depth.get(u, v);
                if z <= 0.0 {
                    continue;
                }
                let (x, y) = rays.get(u, v);
                let d = Vector3::new(x * z - c.x, y * z - c.y, z - c.z);
                if d.norm_squared() <= r2 {
                    let d = d.cast::<f64>();
                    count += 1;
                    sum += d;
                    outer += d * d.transpose();
                    let (pu, pv) = ((u - u0) as u64, (v - v0) as u64);
                    su += pu;
                    sv += pv;
                    suu += pu * pu;
                    suv += pu * pv;
                    svv += pv * pv;
                }
            }
        }
    }
    let n = count.max(1) as f64;
    let mean_offset = sum / n;
    let covariance = outer / n - mean_offset * mean_offset.transpose();
    let (mu, mv) = (su as f64 / n, sv as f64 / n);
    let pixels = PixelMoments {
        mean_u: corner.0 as f64 + mu,
        mean_v: corner.1 as f64 + mv,
        cov_uu: suu as f64 / n - mu * mu,
        cov_uv: suv as f64 / n - mu * mv,
        cov_vv: svv as f64 / n - mv * mv,
    };
    SphereSample { center: *center, radius, count, mean: center + mean_offset, covariance, pixels }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The window holds every pixel whose ray passes through the sphere.
        #[test]
        fn window_holds_the_whole_sphere(x in -0.6f64..0.6, y in -0.4f64..0.4, z in 0.5f64..3.0, k1 in -0.1f64..0.1) {
            let mut camera = CameraModel::pinhole(640, 480, 570.0, 570.0, 319.5, 239.5);
            camera.distortion = vec![k1, 0.0, 0.0, 0.0, 0.0];
            let center = Point3::new(x, y, z);
            let radius = 0.08;
            let Some((u0, v0, u1, v1)) = sphere_window(&camera, &center, radius) else { return Ok(()) };
            for i in 0..64 {
                let a = i as f64 / 64.0 * std::f64::consts::TAU;
                for b in [-1.2f64, -0.6, 0.0, 0.6, 1.2] {
                    let p = center + radius * Vector3::new(a.cos() * b.cos(), a.sin() * b.cos(), b.sin());
                    let (u, v) = camera.project(&p).unwrap();
                    if camera.contains(u, v) {
                        let (pu, pv) = camera.pixel_index(u, v).unwrap();
                        prop_assert!(pu >= u0 && pu <= u1 && pv >= v0 && pv <= v1, "{pu},{pv} not in {u0}..{u1},{v0}..{v1}");
                    }
                }
            }
        }
    }

    #[test]
    fn counts_and_moments_of_a_plane_patch() {
        let camera = CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
        let mut depth = DepthImage::new(640, 480);
        depth.data.fill(1.0);
        let s = sample_sphere(&camera, &PixelRays::new(&camera), &depth, &Point3::new(0.0, 0.0, 1.0), 0.08);
        // A disc of radius 0.08 m at 1 m seen at 500 px/m: pi * 40^2 = 5026.5 pixels.
        assert!((s.count as f64 - 5026.5).abs() < 30.0, "{}", s.count);
        assert!(s.mean.coords.norm() - 1.0 < 1e-3 && s.mean.x.abs() < 1e-3);
        // A uniform disc has variance r^2/4 along each in-plane axis and none along z.
        assert!((s.covariance[(0, 0)] - 0.0016).abs() < 2e-5 && s.covariance[(2, 2)] < 1e-9);
        // The same disc in pixels: radius 40 px centred on (319.5, 239.5), variance 40^2 / 4.
        let p = s.pixels;
        assert!((p.mean_u - 319.5).abs() < 0.05 && (p.mean_v - 239.5).abs() < 0.05, "{p:?}");
        assert!((p.cov_uu - 400.0).abs() < 4.0 && (p.cov_vv - 400.0).abs() < 4.0 && p.cov_uv.abs() < 1.0, "{p:?}");
    }
}
