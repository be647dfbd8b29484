//! Rays and ray hits.

use nalgebra::{Point3, Vector3};

/// The half-line `origin + t * dir`, `t >= 0`; `dir` need not be unit length (the renderer uses
/// `dir.z = 1` so that `t` is the depth along the optical axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Point3<f64>,
    /// Its direction (any length: `t` is measured in multiples of it).
    pub dir: Vector3<f64>,
}

impl Ray {
    /// The ray from `origin` along `dir`.
    pub fn new(origin: Point3<f64>, dir: Vector3<f64>) -> Self {
        Ray { origin, dir }
    }

    /// The point at parameter `t`.
    ///
    /// ```
    /// use nalgebra::{Point3, Vector3};
    /// let ray = rung_sim::Ray::new(Point3::origin(), Vector3::new(0.5, 0.0, 1.0));
    /// assert_eq!(ray.at(2.0), Point3::new(1.0, 0.0, 2.0));
    /// ```
    pub fn at(&self, t: f64) -> Point3<f64> {
        self.origin + self.dir * t
    }
}

/// Where a ray meets a surface: its parameter and the outward unit normal there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The ray's parameter at the hit.
    pub t: f64,
    /// The surface's outward unit normal there.
    pub normal: Vector3<f64>,
}
