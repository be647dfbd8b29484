//! The scene's primitives: capped finite cylinders (pipes) of any axis, oriented boxes and
//! planes, with exact ray intersection in f64.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use crate::shading::Material;
use crate::{Hit, Ray, SimError};

/// A solid or surface, in whatever frame its coordinates are given.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A finite cylinder with flat caps: the points within `radius` of the segment
    /// `center +- half_length * axis`.
    Cylinder {
        /// The middle of the axis.
        center: Point3<f64>,
        /// The axis's unit direction.
        axis: Unit<Vector3<f64>>,
        /// The radius (m).
        radius: f64,
        /// Half the length (m).
        half_length: f64,
    },
    /// A box of `half_extents` along the axes of `pose` (box frame to this frame).
    Cuboid {
        /// The box's frame (centred, axes along its edges) in this frame.
        pose: Isometry3<f64>,
        /// Half the box's size along each of its axes (m).
        half_extents: Vector3<f64>,
    },
    /// The infinite plane through `point` with unit `normal` (seen from both sides).
    Plane {
        /// A point on the plane.
        point: Point3<f64>,
        /// The plane's unit normal.
        normal: Unit<Vector3<f64>>,
    },
}

/// A shape with the material it is shaded with.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Its geometry.
    pub shape: Shape,
    /// How it reflects light.
    pub material: Material,
}

impl Shape {
    /// A pipe of `diameter_m` and `length_m` centred on `center` along `axis` (any length).
    ///
    /// ```
    /// use nalgebra::{Point3, Vector3};
    /// use rung_sim::{Ray, Shape};
    /// let pipe = Shape::pipe(Point3::new(0.0, 0.0, 1.0), Vector3::x(), 0.032, 1.0).unwrap();
    /// let hit = pipe.intersect(&Ray::new(Point3::origin(), Vector3::z()), 0.0, f64::INFINITY).unwrap();
    /// assert!((hit.t - 0.984).abs() < 1e-12 && (hit.normal.z + 1.0).abs() < 1e-12);
    /// ```
    pub fn pipe(center: Point3<f64>, axis: Vector3<f64>, diameter_m: f64, length_m: f64) -> Result<Shape, SimError> {
        let finite = center.coords.iter().chain(axis.iter()).all(|x| x.is_finite());
        if !(finite && diameter_m > 0.0 && length_m > 0.0 && diameter_m.is_finite() && length_m.is_finite()) {
            return Err(SimError::InvalidScene {
                message: format!(
                    "pipe of diameter {diameter_m} m and length {length_m} m at {center:?}; give a positive diameter and length"
                ),
            });
        }
        let axis = Unit::try_new(axis, 1e-12).ok_or_else(|| SimError::InvalidScene {
            message: "pipe axis is the zero vector; give a direction".into(),
        })?;
        Ok(Shape::Cylinder { center, axis, radius: diameter_m / 2.0, half_length: length_m / 2.0 })
    }

    /// A box of `size_m` (full edge lengths) placed by `pose`.
    pub fn cuboid(pose: Isometry3<f64>, size_m: Vector3<f64>) -> Result<Shape, SimError> {
        if !size_m.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(SimError::InvalidScene {
                message: format!("box of size {size_m:?} m; give positive edge lengths"),
            });
        }
        Ok(Shape::Cuboid { pose, half_extents: size_m / 2.0 })
    }

    /// The plane through `point` with normal `normal` (any length).
    pub fn plane(point: Point3<f64>, normal: Vector3<f64>) -> Result<Shape, SimError> {
        let normal = Unit::try_new(normal, 1e-12).ok_or_else(|| SimError::InvalidScene {
            message: "plane normal is the zero vector; give a direction".into(),
        })?;
        Ok(Shape::Plane { point, normal })
    }

    /// The nearest hit with `t` in `(t_min, t_max)`, if any.
    pub fn intersect(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        match self {
            Shape::Cylinder { center, axis, radius, half_length } => {
                intersect_cylinder(center, axis, *radius, *half_length, ray, t_min, t_max)
            }
            Shape::Cuboid { pose, half_extents } => intersect_cuboid(pose, half_extents, ray, t_min, t_max),
            Shape::Plane { point, normal } => {
                let denom = normal.dot(&ray.dir);
                if denom.abs() < 1e-300 {
                    return None;
                }
                let t = normal.dot(&(point - ray.origin)) / denom;
                (t > t_min && t < t_max).then_some(Hit { t, normal: normal.into_inner() })
            }
        }
    }

    /// True when `p` is inside the solid (for a plane: on the side opposite its normal).
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        match self {
            Shape::Cylinder { center, axis, radius, half_length } => {
                let w = p - center;
                let s = w.dot(axis);
                s.abs() <= *half_length && (w - axis.as_ref() * s).norm_squared() <= radius * radius
            }
            Shape::Cuboid { pose, half_extents } => {
                let q = pose.inverse_transform_point(p);
                (0..3).all(|i| q[i].abs() <= half_extents[i])
            }
            Shape::Plane { point, normal } => (p - point).dot(normal) <= 0.0,
        }
    }

    /// The shape expressed in another frame: `iso` maps this shape's frame to the new one.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Shape {
        match self {
            Shape::Cylinder { center, axis, radius, half_length } => Shape::Cylinder {
                center: iso * center,
                axis: Unit::new_normalize(iso * axis.into_inner()),
                radius: *radius,
                half_length: *half_length,
            },
            Shape::Cuboid { pose, half_extents } => Shape::Cuboid { pose: iso * pose, half_extents: *half_extents },
            Shape::Plane { point, normal } => {
                Shape::Plane { point: iso * point, normal: Unit::new_normalize(iso * normal.into_inner()) }
            }
        }
    }

    /// The axis-aligned bounding box `(min, max)`; `None` for an unbounded plane.
    pub fn aabb(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let extent = match self {
            Shape::Cylinder { axis, radius, half_length, .. } => {
                axis.map(|a| half_length * a.abs() + radius * (1.0 - a * a).max(0.0).sqrt())
            }
            Shape::Cuboid { pose, half_extents } => pose.rotation.to_rotation_matrix().matrix().abs() * half_extents,
            Shape::Plane { .. } => return None,
        };
        let center = match self {
            Shape::Cylinder { center, .. } => *center,
            Shape::Cuboid { pose, .. } => Point3::from(pose.translation.vector),
            Shape::Plane { .. } => return None,
        };
        Some((center - extent, center + extent))
    }
}

fn intersect_cylinder(
    center: &Point3<f64>,
    axis: &Unit<Vector3<f64>>,
    radius: f64,
    half_length: f64,
    ray: &Ray,
    t_min: f64,
    t_max: f64,
) -> Option<Hit> {
    CylinderFrom::new(center, axis, radius, half_length, &ray.origin).intersect(&ray.dir, t_min, t_max)
}

/// A capped cylinder seen from one ray origin: what its ray intersection needs that does not
/// depend on the ray's direction (the renderer keeps one per pipe for the camera's rays).
#[derive(Debug, Clone, Copy)]
pub(crate) struct CylinderFrom {
    axis: Vector3<f64>,
    radius: f64,
    half_length: f64,
    /// The origin relative to the centre: along the axis and across it.
    wa: f64,
    wp: Vector3<f64>,
    /// `|wp|^2 - radius^2`.
    qc: f64,
}

impl CylinderFrom {
    pub(crate) fn new(
        center: &Point3<f64>,
        axis: &Unit<Vector3<f64>>,
        radius: f64,
        half_length: f64,
        origin: &Point3<f64>,
    ) -> Self {
        let a = axis.into_inner();
        let w = origin - center;
        let wa = w.dot(&a);
        let wp = w - a * wa;
        CylinderFrom { axis: a, radius, half_length, wa, wp, qc: wp.norm_squared() - radius * radius }
    }

    /// The nearest hit along `dir` from the origin with `t` in `(t_min, t_max)`, if any.
    pub(crate) fn intersect(&self, dir: &Vector3<f64>, t_min: f64, t_max: f64) -> Option<Hit> {
        let (a, wa, wp, radius, half_length) = (&self.axis, self.wa, &self.wp, self.radius, self.half_length);
        let da = dir.dot(a);
        let dp = dir - a * da;
        let r2 = radius * radius;
        let mut best: Option<Hit> = None;
        let mut consider = |t: f64, normal: Vector3<f64>| {
            if t > t_min && t < t_max && best.is_none_or(|b| t < b.t) {
                best = Some(Hit { t, normal });
            }
        };
        let qa = dp.norm_squared();
        if qa > 1e-300 {
            let qb = dp.dot(wp);
            let qc = self.qc;
            let disc = qb * qb - qa * qc;
            if disc < 0.0 {
                // The ray misses the infinite cylinder, so it misses the caps inside it too.
                return None;
            }
            let sq = disc.sqrt();
            // Numerically stable roots.
            let q = if qb >= 0.0 { -(qb + sq) } else { -qb + sq };
            let roots = if q != 0.0 { [q / qa, qc / q] } else { [0.0, 0.0] };
            for t in roots {
                if (wa + t * da).abs() <= half_length {
                    consider(t, (wp + dp * t) / radius);
                }
            }
        }
        if da.abs() > 1e-300 {
            for side in [-1.0, 1.0] {
                let t = (side * half_length - wa) / da;
                if (wp + dp * t).norm_squared() <= r2 {
                    consider(t, a * side);
                }
            }
        }
        best
    }
}

fn intersect_cuboid(pose: &Isometry3<f64>, half: &Vector3<f64>, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
    let o = pose.inverse_transform_point(&ray.origin);
    let d = pose.inverse_transform_vector(&ray.dir);
    let (mut t_near, mut t_far) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut near_axis, mut far_axis) = (0usize, 0usize);
    for i in 0..3 {
        if d[i].abs() < 1e-300 {
            if o[i].abs() > half[i] {
                return None;
            }
            continue;
        }
        let mut t1 = (-half[i] - o[i]) / d[i];
        let mut t2 = (half[i] - o[i]) / d[i];
        if t1 > t2 {
            std::mem::swap(&mut t1, &mut t2);
        }
        if t1 > t_near {
            t_near = t1;
            near_axis = i;
        }
        if t2 < t_far {
            t_far = t2;
            far_axis = i;
        }
    }
    if t_near > t_far {
        return None;
    }
    let normal_of = |axis: usize, sign: f64| {
        let mut n = Vector3::zeros();
        n[axis] = sign;
        pose.rotation * n
    };
    if t_near > t_min && t_near < t_max {
        return Some(Hit { t: t_near, normal: normal_of(near_axis, -d[near_axis].signum()) });
    }
    if t_far > t_min && t_far < t_max {
        return Some(Hit { t: t_far, normal: normal_of(far_axis, d[far_axis].signum()) });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;
    use proptest::prelude::*;

    /// Brute force: march along the ray; the analytic hit must lie on the surface, no sample
    /// before it may be inside, and a sample inside means a hit no later than it.
    fn check_against_march(shape: &Shape, ray: &Ray, t_max: f64) -> Result<(), TestCaseError> {
        let hit = shape.intersect(ray, 0.0, t_max);
        let steps = 4000;
        let dt = t_max / steps as f64;
        let first_inside = (1..steps).map(|k| k as f64 * dt).find(|&t| shape.contains(&ray.at(t)));
        match (hit, first_inside) {
            (Some(h), inside) => {
                let p = ray.at(h.t);
                prop_assert!((h.normal.norm() - 1.0).abs() < 1e-9);
                // On the surface: a step outward leaves, a step inward enters.
                let eps = 1e-7;
                prop_assert!(!shape.contains(&(p + h.normal * eps)), "outside the normal's side at {p:?}");
                prop_assert!(shape.contains(&(p - h.normal * eps)), "inside opposite the normal at {p:?}");
                for k in 1..steps {
                    let t = k as f64 * dt;
                    if t >= h.t - 1e-9 {
                        break;
                    }
                    prop_assert!(!shape.contains(&ray.at(t)), "inside at t={t} before the hit at {}", h.t);
                }
                if let Some(t) = inside {
                    prop_assert!(h.t <= t + 1e-9);
                }
            }
            (None, Some(t)) => prop_assert!(false, "missed, but the ray is inside at t={t}"),
            (None, None) => {}
        }
        Ok(())
    }

    fn unit_vector() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
            .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-2)
            .prop_map(|(x, y, z)| Vector3::new(x, y, z).normalize())
    }

    proptest! {
        #[test]
        fn cylinder_hits_agree_with_marching(
            axis in unit_vector(),
            center in (-0.3f64..0.3, -0.3f64..0.3, 0.8f64..1.5),
            radius in 0.005f64..0.1,
            length in 0.02f64..1.2,
            target in (-0.4f64..0.4, -0.4f64..0.4, 0.6f64..1.7),
        ) {
            let c = Point3::new(center.0, center.1, center.2);
            let shape = Shape::pipe(c, axis, 2.0 * radius, length).unwrap();
            let dir = Vector3::new(target.0, target.1, target.2);
            check_against_march(&shape, &Ray::new(Point3::origin(), dir), 3.0)?;
        }

        #[test]
        fn box_hits_agree_with_marching(
            axis in unit_vector(),
            angle in -3.0f64..3.0,
            center in (-0.3f64..0.3, -0.3f64..0.3, 0.8f64..1.5),
            size in (0.01f64..0.5, 0.01f64..0.5, 0.01f64..0.5),
            target in (-0.4f64..0.4, -0.4f64..0.4, 0.6f64..1.7),
        ) {
            let rotation = UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), angle);
            let pose = Isometry3::from_parts(Vector3::new(center.0, center.1, center.2).into(), rotation);
            let shape = Shape::cuboid(pose, Vector3::new(size.0, size.1, size.2)).unwrap();
            let dir = Vector3::new(target.0, target.1, target.2);
            check_against_march(&shape, &Ray::new(Point3::origin(), dir), 3.0)?;
        }

        #[test]
        fn aabb_holds_the_cylinder(
            axis in unit_vector(), radius in 0.005f64..0.1, length in 0.02f64..1.2,
            s in -1.0f64..1.0, phi in 0.0f64..6.3,
        ) {
            let shape = Shape::pipe(Point3::new(0.1, 0.2, 1.0), axis, 2.0 * radius, length).unwrap();
            let (lo, hi) = shape.aabb().unwrap();
            let u = axis.cross(&Vector3::new(0.3, 0.5, 0.7)).normalize();
            let v = axis.cross(&u);
            let p = Point3::new(0.1, 0.2, 1.0) + axis * (s * length / 2.0) + (u * phi.cos() + v * phi.sin()) * radius;
            for i in 0..3 {
                prop_assert!(p[i] >= lo[i] - 1e-12 && p[i] <= hi[i] + 1e-12);
            }
        }
    }

    #[test]
    fn hits_a_pipe_side_and_cap_at_known_distances() {
        let pipe = Shape::pipe(Point3::new(0.0, 0.0, 1.0), Vector3::z(), 0.04, 0.2).unwrap();
        // Along the axis: the near cap at z = 0.9.
        let hit = pipe.intersect(&Ray::new(Point3::origin(), Vector3::z()), 0.0, 10.0).unwrap();
        assert!((hit.t - 0.9).abs() < 1e-12 && (hit.normal + Vector3::z()).norm() < 1e-12);
        // Sideways through the axis: the side at x = -0.02.
        let hit = pipe.intersect(&Ray::new(Point3::new(-1.0, 0.0, 1.0), Vector3::x()), 0.0, 10.0).unwrap();
        assert!((hit.t - 0.98).abs() < 1e-12 && (hit.normal + Vector3::x()).norm() < 1e-12);
        // Just past the end: a miss.
        assert!(pipe.intersect(&Ray::new(Point3::new(-1.0, 0.0, 1.11), Vector3::x()), 0.0, 10.0).is_none());
        let plane = Shape::plane(Point3::new(0.0, 0.0, 2.0), Vector3::new(0.0, 0.0, -1.0)).unwrap();
        let hit = plane.intersect(&Ray::new(Point3::origin(), Vector3::new(0.3, 0.1, 1.0)), 0.0, 10.0).unwrap();
        assert!((hit.t - 2.0).abs() < 1e-12);
        assert!(Shape::pipe(Point3::origin(), Vector3::zeros(), 0.02, 1.0).unwrap_err().to_string().contains("axis"));
        assert!(Shape::pipe(Point3::origin(), Vector3::x(), -0.02, 1.0).unwrap_err().to_string().contains("positive"));
    }
}
