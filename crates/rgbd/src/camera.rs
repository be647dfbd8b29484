use nalgebra::{Point3, Vector3};

use crate::RgbdError;

/// A pinhole camera with optional `plumb_bob` lens distortion, as ROS `camera_info` describes it.
///
/// Pixel coordinates follow ROS: `(u, v)` = (column, row), the centre of pixel `(i, j)` is at
/// `(i as f64, j as f64)`, so the image spans `[-0.5, width - 0.5) x [-0.5, height - 0.5)`.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraModel {
    /// The camera's name (`camera_name` of the YAML, `header.frame_id` of a camera_info message).
    pub name: String,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Horizontal focal length, px.
    pub fx: f64,
    /// Vertical focal length, px.
    pub fy: f64,
    /// Principal point's column, px.
    pub cx: f64,
    /// Principal point's row, px.
    pub cy: f64,
    /// `plumb_bob` (k1, k2, p1, p2, k3) or `rational_polynomial` (k1..k6 as well); all zeros is a
    /// rectified image.
    pub distortion_model: String,
    /// The distortion coefficients in that order (ROS `D`); missing trailing ones count as zero.
    pub distortion: Vec<f64>,
    /// Row-major 3x3 rectification matrix (identity for a monocular camera).
    pub rectification: [f64; 9],
    /// Row-major 3x4 projection matrix.
    pub projection: [f64; 12],
}

impl CameraModel {
    /// A distortion-free camera with the given intrinsics in pixels.
    ///
    /// ```
    /// let c = rung_rgbd::CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    /// assert_eq!(c.projection[0], 570.3);
    /// ```
    pub fn pinhole(width: u32, height: u32, fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        CameraModel {
            name: "camera".into(),
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            distortion_model: "plumb_bob".into(),
            distortion: vec![0.0; 5],
            rectification: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            projection: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        }
    }

    /// True when the lens distortion is not all zeros.
    pub fn is_distorted(&self) -> bool {
        self.distortion.iter().any(|&k| k != 0.0)
    }

    /// True when `(u, v)` lies inside the image.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u >= -0.5 && v >= -0.5 && u < self.width as f64 - 0.5 && v < self.height as f64 - 0.5
    }

    /// `Ok` when `(u, v)` lies inside the image, else an error naming the pixel and the bounds.
    pub fn check_pixel(&self, u: f64, v: f64) -> Result<(), RgbdError> {
        if self.contains(u, v) {
            Ok(())
        } else {
            Err(RgbdError::PixelOutside { u, v, width: self.width, height: self.height })
        }
    }

    /// The integer pixel whose area holds `(u, v)`, when inside the image.
    pub fn pixel_index(&self, u: f64, v: f64) -> Option<(u32, u32)> {
        self.contains(u, v).then(|| ((u + 0.5).floor() as u32, (v + 0.5).floor() as u32))
    }

    /// The undistorted normalised image coordinates `(x/z, y/z)` of pixel `(u, v)`.
    pub fn normalized(&self, u: f64, v: f64) -> (f64, f64) {
        let xd = (u - self.cx) / self.fx;
        let yd = (v - self.cy) / self.fy;
        if !self.is_distorted() {
            return (xd, yd);
        }
        // Fixed-point inversion of the distortion (as OpenCV's undistortPoints does).
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let (dx, dy, radial) = self.distortion_terms(x, y);
            let nx = (xd - dx) / radial;
            let ny = (yd - dy) / radial;
            let converged = (nx - x).abs() < 1e-12 && (ny - y).abs() < 1e-12;
            x = nx;
            y = ny;
            if converged {
                break;
            }
        }
        (x, y)
    }

    /// The unit viewing ray through pixel `(u, v)` in the optical frame.
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        let (x, y) = self.normalized(u, v);
        Vector3::new(x, y, 1.0).normalize()
    }

    /// The 3-D point at depth `z` metres (along the optical axis, as depth cameras report it)
    /// behind pixel `(u, v)`.
    ///
    /// ```
    /// let c = rung_rgbd::CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
    /// let p = c.back_project(419.5, 239.5, 2.0);
    /// assert!((p.x - 0.4).abs() < 1e-12 && p.y.abs() < 1e-12 && p.z == 2.0);
    /// ```
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> Point3<f64> {
        let (x, y) = self.normalized(u, v);
        Point3::new(x * z, y * z, z)
    }

    /// The pixel `(u, v)` where point `p` (optical frame) images, or `None` behind the camera.
    ///
    /// ```
    /// let c = rung_rgbd::CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
    /// let (u, v) = c.project(&nalgebra::Point3::new(0.4, 0.0, 2.0)).unwrap();
    /// assert!((u - 419.5).abs() < 1e-12 && (v - 239.5).abs() < 1e-12);
    /// ```
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        if p.z <= 0.0 {
            return None;
        }
        let (mut x, mut y) = (p.x / p.z, p.y / p.z);
        if self.is_distorted() {
            let (dx, dy, radial) = self.distortion_terms(x, y);
            x = x * radial + dx;
            y = y * radial + dy;
        }
        Some((self.fx * x + self.cx, self.fy * y + self.cy))
    }

    /// Tangential offsets and the radial factor of the distortion at normalised `(x, y)`.
    fn distortion_terms(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let k = |i: usize| self.distortion.get(i).copied().unwrap_or(0.0);
        let r2 = x * x + y * y;
        let r4 = r2 * r2;
        let r6 = r4 * r2;
        let mut radial = 1.0 + k(0) * r2 + k(1) * r4 + k(4) * r6;
        if self.distortion_model == "rational_polynomial" {
            radial /= 1.0 + k(5) * r2 + k(6) * r4 + k(7) * r6;
        }
        let (p1, p2) = (k(2), k(3));
        let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        (dx, dy, radial)
    }
}

/// `Ok` for the distortion models [`CameraModel`] applies (none given counts as none).
pub(crate) fn check_distortion_model(model: &str) -> Result<(), String> {
    if matches!(model, "plumb_bob" | "rational_polynomial" | "none" | "") {
        Ok(())
    } else {
        Err(format!(
            "distortion_model {model:?} is not supported; use plumb_bob or rational_polynomial, or rectify the images"
        ))
    }
}

/// The undistorted normalised coordinates `(x/z, y/z)` of every pixel centre, computed once so
/// that back-projecting a window of a distorted image costs a table look-up per pixel.
///
/// ```
/// let c = rung_rgbd::CameraModel::pinhole(4, 3, 2.0, 2.0, 1.5, 1.0);
/// let rays = rung_rgbd::PixelRays::new(&c);
/// assert_eq!(rays.get(3, 2), (0.75, 0.5));
/// ```
#[derive(Debug, Clone)]
pub struct PixelRays {
    width: u32,
    x: Vec<f32>,
    y: Vec<f32>,
}

impl PixelRays {
    /// Tabulates `camera.normalized` at every pixel centre.
    pub fn new(camera: &CameraModel) -> Self {
        let n = (camera.width * camera.height) as usize;
        let (mut xs, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for v in 0..camera.height {
            for u in 0..camera.width {
                let (x, y) = camera.normalized(u as f64, v as f64);
                xs.push(x as f32);
                ys.push(y as f32);
            }
        }
        PixelRays { width: camera.width, x: xs, y: ys }
    }

    /// Normalised coordinates of pixel `(u, v)`. Panics outside the image.
    #[inline]
    pub fn get(&self, u: u32, v: u32) -> (f32, f32) {
        let i = (v * self.width + u) as usize;
        (self.x[i], self.y[i])
    }

    /// Normalised x and y coordinates of the pixels `u0..=u1` of row `v`. Panics outside the
    /// image.
    ///
    /// ```
    /// let c = rung_rgbd::CameraModel::pinhole(8, 6, 4.0, 4.0, 0.0, 0.0);
    /// let rays = rung_rgbd::PixelRays::new(&c);
    /// assert_eq!(rays.row(2, 3, 4), (&[0.75, 1.0][..], &[0.5, 0.5][..]));
    /// ```
    #[inline]
    pub fn row(&self, v: u32, u0: u32, u1: u32) -> (&[f32], &[f32]) {
        let range = (v * self.width + u0) as usize..=(v * self.width + u1) as usize;
        (&self.x[range.clone()], &self.y[range])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn distorted() -> CameraModel {
        let mut c = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
        c.distortion = vec![0.05, -0.12, 0.001, -0.002, 0.03];
        c
    }

    #[test]
    fn pixel_bounds_follow_ros_pixel_centres() {
        let c = CameraModel::pinhole(640, 480, 570.0, 570.0, 319.5, 239.5);
        assert!(c.contains(-0.5, -0.5));
        assert!(!c.contains(639.5, 10.0));
        assert_eq!(c.pixel_index(10.49, 3.5), Some((10, 4)));
        let err = c.check_pixel(700.0, 10.0).unwrap_err().to_string();
        assert!(err.contains("(700, 10)") && err.contains("640x480"), "{err}");
    }

    proptest! {
        #[test]
        fn project_inverts_back_project(u in 0.0f64..639.0, v in 0.0f64..479.0, z in 0.3f64..5.0) {
            for c in [CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5), distorted()] {
                let p = c.back_project(u, v, z);
                prop_assert!((p.z - z).abs() < 1e-12);
                let (pu, pv) = c.project(&p).unwrap();
                prop_assert!((pu - u).abs() < 1e-6 && (pv - v).abs() < 1e-6, "{pu} {pv}");
            }
        }

        #[test]
        fn ray_is_unit_and_through_the_point(u in 0.0f64..639.0, v in 0.0f64..479.0) {
            let c = distorted();
            let r = c.ray(u, v);
            let p = c.back_project(u, v, 2.0);
            prop_assert!((r.norm() - 1.0).abs() < 1e-12);
            prop_assert!((r.cross(&p.coords)).norm() < 1e-9);
        }
    }
}
