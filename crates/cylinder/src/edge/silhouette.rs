//! The diameter from a cylinder's two outline lines, with the perspective of its silhouette.
//!
//! Each outline line and the camera centre span a plane tangent to the cylinder. The tangent
//! rays touch the cylinder at its limbs, behind the front surface, so the outline's width is
//! neither the chord at the front nor `2 L tan` of the half-angle: in the cross-section through
//! the camera centre perpendicular to the axis, the two planes are two lines tangent to a
//! circle of radius `r` whose centre lies `D` from the camera, and `r = D sin(alpha / 2)` with
//! `alpha` the angle between them measured across the axis.

use nalgebra::Vector3;
use rung_rgbd::CameraModel;

/// A line in the image: a point on it and its unit direction, in pixels (ROS convention:
/// pixel centres at integer coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageLine {
    /// A point on it `(u, v)`, px.
    pub point: (f64, f64),
    /// Its unit direction `(du, dv)`.
    pub direction: (f64, f64),
}

impl ImageLine {
    /// The line through `a` and `b` (distinct points), directed from `a` to `b`.
    ///
    /// ```
    /// let l = rung_cylinder::ImageLine::through((0.0, 1.0), (4.0, 1.0));
    /// assert_eq!((l.direction, l.signed_distance((2.0, 3.5))), ((1.0, 0.0), 2.5));
    /// ```
    pub fn through(a: (f64, f64), b: (f64, f64)) -> Self {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let n = dx.hypot(dy);
        ImageLine { point: a, direction: (dx / n, dy / n) }
    }

    /// The unit normal, the direction turned by +90 degrees (toward +v for a line along +u).
    pub fn normal(&self) -> (f64, f64) {
        (-self.direction.1, self.direction.0)
    }

    /// Distance of `p` from the line, positive on the side of [`ImageLine::normal`].
    pub fn signed_distance(&self, p: (f64, f64)) -> f64 {
        let n = self.normal();
        (p.0 - self.point.0) * n.0 + (p.1 - self.point.1) * n.1
    }

    /// Coordinate of `p`'s projection along the line, from `point`.
    pub fn along(&self, p: (f64, f64)) -> f64 {
        (p.0 - self.point.0) * self.direction.0 + (p.1 - self.point.1) * self.direction.1
    }

    /// The point at coordinate `s` along the line.
    pub fn at(&self, s: f64) -> (f64, f64) {
        (self.point.0 + s * self.direction.0, self.point.1 + s * self.direction.1)
    }

    /// The angle between the two lines' directions regardless of their sense, radians in
    /// `[0, pi/2]`.
    pub fn angle_to(&self, other: &ImageLine) -> f64 {
        let dot = self.direction.0 * other.direction.0 + self.direction.1 * other.direction.1;
        dot.abs().clamp(0.0, 1.0).acos()
    }

    /// The unit normal of the plane through the camera centre and this line (optical frame).
    fn tangent_plane(&self, camera: &CameraModel) -> Vector3<f64> {
        // Two points 10 px either side: the plane of a distorted image's (curved) outline
        // near the measurement.
        let ray = |s: f64| {
            let (u, v) = self.at(s);
            let (x, y) = camera.normalized(u, v);
            Vector3::new(x, y, 1.0)
        };
        ray(-10.0).cross(&ray(10.0)).normalize()
    }
}

/// The radius (m) of the cylinder whose outline lines are `lines`, seen along the unit ray
/// `ray` (optical frame) that meets the axis at range `L = range_m + range_per_radius_m * r`
/// (the range to the axis depends on the radius when it comes from a surface measurement;
/// pass 0 for a known range). `None` when the lines' planes are parallel or the ray does not
/// pass between them.
///
/// The axis direction `a` lies in both tangent planes, so `a = n1 x n2`; the axis lies
/// `D = L |ray x a|` from the camera centre; `r = D sin(alpha / 2)`, solved in closed form
/// for `L` depending on `r`.
///
/// ```
/// use rung_cylinder::{silhouette_radius, ImageLine};
/// let camera = rung_rgbd::CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
/// // A 100 mm pipe across the view, its axis 1 m straight ahead: the tangent rays leave at
/// // asin(0.05) from the axis, so the outlines lie 500 tan(asin(0.05)) = 25.0313 px either
/// // side of the centre row (500 * 0.05 = 25 px would be the chord at the axis's depth).
/// let h = 500.0 * 0.05f64.asin().tan();
/// let lines = [ImageLine::through((0.0, 239.5 - h), (639.0, 239.5 - h)), ImageLine::through((0.0, 239.5 + h), (639.0, 239.5 + h))];
/// let r = silhouette_radius(&camera, &lines, &nalgebra::Vector3::z(), 1.0, 0.0).unwrap();
/// assert!((r - 0.05).abs() < 1e-12);
/// ```
pub fn silhouette_radius(
    camera: &CameraModel,
    lines: &[ImageLine; 2],
    ray: &Vector3<f64>,
    range_m: f64,
    range_per_radius_m: f64,
) -> Option<f64> {
    let n = [lines[0].tangent_plane(camera), lines[1].tangent_plane(camera)];
    let axis = n[0].cross(&n[1]);
    if axis.norm() < 1e-12 {
        return None;
    }
    let axis = axis.normalize();
    let ray = ray.normalize();
    // The direction from the camera centre toward the axis in the cross-section.
    let across = ray - axis * ray.dot(&axis);
    let s = across.norm();
    let across = across / s;
    // Each plane's direction in the cross-section, pointing toward the axis's side.
    let toward = |n: &Vector3<f64>| {
        let t = axis.cross(n);
        if t.dot(&across) < 0.0 {
            -t
        } else {
            t
        }
    };
    let (t0, t1) = (toward(&n[0]), toward(&n[1]));
    // The ray must lie between the two tangent directions.
    if t0.cross(&across).dot(&axis) * t1.cross(&across).dot(&axis) >= 0.0 {
        return None;
    }
    let half_sin = (0.5 * t0.dot(&t1).clamp(-1.0, 1.0).acos()).sin();
    // r = (range + k r) s sin(alpha / 2).
    let denominator = 1.0 - range_per_radius_m * s * half_sin;
    (denominator > 0.0).then(|| range_m * s * half_sin / denominator)
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: f64 = 570.0;

    fn camera() -> CameraModel {
        CameraModel::pinhole(640, 480, F, F, 319.5, 239.5)
    }

    #[test]
    fn perspective_of_the_silhouette_by_hand() {
        // An 18 mm pipe at 1.5 m straight ahead: sin(alpha/2) = 0.009 / 1.5 = 0.006, the
        // outlines 570 * tan(asin(0.006)) = 3.420062 px from the centre row.
        let h = F * (0.006f64).asin().tan();
        assert!((h - 3.420062).abs() < 1e-6);
        let lines = [
            ImageLine::through((0.0, 239.5 - h), (639.0, 239.5 - h)),
            ImageLine::through((639.0, 239.5 + h), (0.0, 239.5 + h)),
        ];
        let r = silhouette_radius(&camera(), &lines, &Vector3::z(), 1.5, 0.0).unwrap();
        assert!((r - 0.009).abs() < 1e-12, "{r}");
        // The range measured to a surface point k r in front of the axis: L = 1.5 - 0.5 r + 0.5 r.
        let r = silhouette_radius(&camera(), &lines, &Vector3::z(), 1.5 - 0.5 * 0.009, 0.5).unwrap();
        assert!((r - 0.009).abs() < 1e-12, "{r}");
    }

    #[test]
    fn a_vertical_pipe_off_centre_and_a_ray_outside_the_lines() {
        // A vertical 48 mm pipe whose axis passes through (0.3, y, 1.2): in the horizontal
        // cross-section the centre lies D = hypot(0.3, 1.2) from the camera, the tangent
        // directions at +-asin(r / D) from it.
        let (r, x, z) = (0.024f64, 0.3f64, 1.2f64);
        let d = x.hypot(z);
        let (centre, half) = (x.atan2(z), (r / d).asin());
        let column = |a: f64| 319.5 + F * a.tan();
        let (u0, u1) = (column(centre - half), column(centre + half));
        let lines = [ImageLine::through((u0, 0.0), (u0, 479.0)), ImageLine::through((u1, 0.0), (u1, 479.0))];
        // The click's ray meets the axis 0.25 m below the optical axis, at range hypot(d, 0.25).
        let ray = Vector3::new(x, 0.25, z);
        let found = silhouette_radius(&camera(), &lines, &ray.normalize(), ray.norm(), 0.0).unwrap();
        assert!((found - r).abs() < 1e-9, "{found}");
        let outside = Vector3::new(0.0, 0.0, 1.0);
        assert_eq!(silhouette_radius(&camera(), &lines, &outside, 1.2, 0.0), None);
    }
}
