//! The cylinder's axis from the principal component of the sphere's points, and the angles a
//! user reads it by.

use nalgebra::{Unit, Vector3};

use crate::SphereSample;

/// The axis direction of the points in a sphere and how elongated they are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderAxis {
    /// Unit direction (optical frame), sign chosen with x >= 0 (or y >= 0 when x is 0).
    pub direction: Unit<Vector3<f64>>,
    /// Square root of the ratio of the largest to the second eigenvalue of the covariance.
    pub elongation: f64,
}

impl CylinderAxis {
    /// The principal axis of `sample`'s points, `None` for fewer than 3 points.
    ///
    /// ```
    /// use nalgebra::{Matrix3, Point3};
    /// let sample = rung_cylinder::SphereSample {
    ///     center: Point3::origin(), radius: 0.08, count: 100, mean: Point3::origin(),
    ///     covariance: Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-5, 2e-3, 1e-5)), pixels: Default::default(),
    /// };
    /// let axis = rung_cylinder::CylinderAxis::from_sample(&sample).unwrap();
    /// assert!((axis.direction.y - 1.0).abs() < 1e-12 && (axis.elongation - 200f64.sqrt()).abs() < 1e-9);
    /// ```
    pub fn from_sample(sample: &SphereSample) -> Option<Self> {
        if sample.count < 3 {
            return None;
        }
        let eigen = sample.covariance.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let mut direction: Vector3<f64> = eigen.eigenvectors.column(order[0]).into_owned();
        if direction.x < 0.0 || (direction.x == 0.0 && direction.y < 0.0) {
            direction = -direction;
        }
        let (l0, l1) = (eigen.eigenvalues[order[0]], eigen.eigenvalues[order[1]].max(1e-18));
        Some(CylinderAxis { direction: Unit::new_normalize(direction), elongation: (l0 / l1).max(0.0).sqrt() })
    }

    /// Angle between the axis and the plane perpendicular to the viewing ray `ray` (the
    /// inclination toward the camera), in radians within `[0, pi/2]`.
    pub fn inclination_toward(&self, ray: &Vector3<f64>) -> f64 {
        self.direction.dot(&ray.normalize()).abs().clamp(0.0, 1.0).asin()
    }

    /// The axis's angle in the image from the image's x axis (right), in radians within
    /// `[0, pi)`: 0 for a horizontal cylinder, pi/2 for a vertical one.
    pub fn image_angle(&self) -> f64 {
        let a = self.direction.y.atan2(self.direction.x);
        a.rem_euclid(std::f64::consts::PI)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Point3};

    fn sample(cov: Matrix3<f64>) -> SphereSample {
        SphereSample {
            center: Point3::origin(),
            radius: 0.08,
            count: 50,
            mean: Point3::origin(),
            covariance: cov,
            pixels: Default::default(),
        }
    }

    #[test]
    fn angles_of_a_tilted_axis() {
        // Axis 30 deg toward the camera from horizontal: direction (cos30, 0, sin30).
        let d = Vector3::new(30f64.to_radians().cos(), 0.0, 30f64.to_radians().sin());
        let cov = d * d.transpose() * 2e-3 + Matrix3::identity() * 1e-5;
        let axis = CylinderAxis::from_sample(&sample(cov)).unwrap();
        assert!((axis.inclination_toward(&Vector3::z()).to_degrees() - 30.0).abs() < 1e-9);
        assert!(axis.image_angle().abs() < 1e-9);
        // Rolled 15 deg in the image plane (y is down, so a positive angle goes down-right).
        let d = Vector3::new(15f64.to_radians().cos(), 15f64.to_radians().sin(), 0.0);
        let axis = CylinderAxis::from_sample(&sample(d * d.transpose() * 2e-3)).unwrap();
        assert!((axis.image_angle().to_degrees() - 15.0).abs() < 1e-9);
        assert!(axis.inclination_toward(&Vector3::z()).abs() < 1e-9);
    }
}
