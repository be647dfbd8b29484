//! Pixels at a cylinder's silhouette that the depth sensor could not decide.
//!
//! A structured-light matcher whose correlation window straddles a depth edge matches neither
//! surface well and leaves such pixels without depth, between the cylinder's readings and the
//! background's, in a band no wider than half its window. The silhouette lies within that band, at its middle on average, so half its
//! pixels belong to the cylinder; a pixel without depth with the cylinder on both sides (along
//! the image line across the axis) is a hole in it and belongs to it whole. A band beside only
//! one of them, or toward the side away from the projector (where the projector's shadow on the
//! background lies, however thin), is not undecided and counts nothing.

use nalgebra::Point3;
use rung_rgbd::{CameraModel, DepthImage, PixelRays};

use crate::{sphere_window, ProjectorGeometry, SphereSample};

/// What the nearest reading along one direction is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Side {
    /// A point inside the sphere, at this depth.
    Cylinder(f32),
    /// A reading behind the sphere.
    Background,
    /// Nothing within reach, or a reading that is neither.
    Neither,
}

/// The share of the cylinder in the pixels without depth inside `sphere` (see the module docs):
/// half of each undecided edge pixel, all of each hole, looking `reach_px` pixels either side
/// across the axis, whose image angle (from the image's x axis) is `axis_angle_rad`, for a
/// sensor of projector geometry `geometry`.
///
/// ```
/// use rung_rgbd::{CameraModel, DepthImage, PixelRays};
/// let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
/// let mut depth = DepthImage::new(64, 48);
/// depth.data.fill(2.0); // a wall
/// for u in 0..64 {
///     for v in 21..26 { depth.set(u, v, 1.0); } // a horizontal band at 1 m
///     depth.set(u, 20, 0.0); // an undecided row above it, 7 cm above the sphere's centre
/// }
/// depth.set(30, 23, 0.0); // a hole in it
/// let rays = PixelRays::new(&camera);
/// let sphere = rung_cylinder::sample_sphere(&camera, &rays, &depth, &nalgebra::Point3::new(0.0, 0.0, 1.0), 0.1);
/// let geometry = rung_cylinder::ProjectorGeometry::default();
/// let share = rung_cylinder::undecided_share(&camera, &rays, &depth, &sphere, 0.0, 4, &geometry);
/// // 8 columns of the undecided row lie in the 10 cm sphere (half each), and the hole.
/// assert_eq!(share, 0.5 * 8.0 + 1.0);
/// ```
pub fn undecided_share(
    camera: &CameraModel,
    rays: &PixelRays,
    depth: &DepthImage,
    sphere: &SphereSample,
    axis_angle_rad: f64,
    reach_px: u32,
    geometry: &ProjectorGeometry,
) -> f64 {
    let Some((u0, v0, u1, v1)) = sphere_window(camera, &sphere.center, sphere.radius) else { return 0.0 };
    let c = sphere.center.cast::<f32>();
    let r2 = (sphere.radius * sphere.radius) as f32;
    let behind = c.z + sphere.radius as f32;
    let inside = |u: u32, v: u32, z: f32| {
        let (x, y) = rays.get(u, v);
        let d = Point3::new(x * z, y * z, z) - c;
        d.norm_squared() <= r2
    };
    let (nx, ny) = (-axis_angle_rad.sin(), axis_angle_rad.cos());
    let (w, h) = (depth.width as i64, depth.height as i64);
    // The nearest reading along one direction and how many pixels away it is.
    let look = |u: u32, v: u32, sign: f64| -> (Side, u32) {
        for k in 1..=reach_px as i64 {
            let pu = (u as f64 + sign * nx * k as f64).round() as i64;
            let pv = (v as f64 + sign * ny * k as f64).round() as i64;
            if pu < 0 || pv < 0 || pu >= w || pv >= h {
                return (Side::Neither, 0);
            }
            let z = depth.get(pu as u32, pv as u32);
            if z <= 0.0 {
                continue;
            }
            let side = if inside(pu as u32, pv as u32, z) {
                Side::Cylinder(z)
            } else if z > behind {
                Side::Background
            } else {
                Side::Neither
            };
            return (side, k as u32);
        }
        (Side::Neither, 0)
    };
    let mut share = 0.0;
    for v in v0..=v1 {
        for u in u0..=u1 {
            if depth.get(u, v) > 0.0 {
                continue;
            }
            // A band no wider than the reach (half a window); the background's direction from
            // the cylinder is +n when it lies along +n.
            let ((plus, a), (minus, b)) = (look(u, v, 1.0), look(u, v, -1.0));
            if a + b > reach_px + 1 {
                continue;
            }
            let weight = match (plus, minus) {
                (Side::Cylinder(a), Side::Cylinder(b)) => Some((1.0, 0.5 * (a + b))),
                (Side::Background, Side::Cylinder(z)) if !geometry.points_away(nx, ny) => Some((0.5, z)),
                (Side::Cylinder(z), Side::Background) if !geometry.points_away(-nx, -ny) => Some((0.5, z)),
                _ => None,
            };
            // The pixel belongs to the sphere's strip if its ray at the cylinder's depth does.
            if let Some((weight, z)) = weight {
                if inside(u, v, z) {
                    share += weight;
                }
            }
        }
    }
    share
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{sample_sphere, ProjectorOn};

    /// A vertical band (columns 28..36) at 1 m before a wall at 2 m, with an undecided column
    /// left of it (`left`) or right of it (`right`), each `width` pixels wide.
    fn vertical_band(left: u32, right: u32) -> (CameraModel, DepthImage) {
        let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
        let mut depth = DepthImage::new(64, 48);
        depth.data.fill(2.0);
        for v in 0..48 {
            for u in 28..36 {
                depth.set(u, v, 1.0);
            }
            for k in 0..left {
                depth.set(27 - k, v, 0.0);
            }
            for k in 0..right {
                depth.set(36 + k, v, 0.0);
            }
        }
        (camera, depth)
    }

    fn share(left: u32, right: u32, side: ProjectorOn) -> f64 {
        let (camera, depth) = vertical_band(left, right);
        let rays = PixelRays::new(&camera);
        let sphere = sample_sphere(&camera, &rays, &depth, &Point3::new(0.0, 0.0, 1.0), 0.2);
        let geometry = ProjectorGeometry { side, ..Default::default() };
        undecided_share(&camera, &rays, &depth, &sphere, std::f64::consts::FRAC_PI_2, 4, &geometry)
    }

    #[test]
    fn the_band_on_the_projector_side_counts_half_and_the_shadow_side_nothing() {
        // Projector on the right: the left band is where the shadow falls.
        let right = share(0, 1, ProjectorOn::Right);
        let left = share(1, 0, ProjectorOn::Right);
        assert!(right > 5.0, "{right}");
        assert_eq!(left, 0.0);
        // With the projector on the left, the other way round.
        assert_eq!(share(1, 0, ProjectorOn::Left), right);
        assert_eq!(share(0, 1, ProjectorOn::Left), 0.0);
        // Each undecided pixel counts half: 18 rows of the first column lie in the sphere, 16 of
        // the second.
        assert_eq!(right, 9.0);
        assert_eq!(share(0, 2, ProjectorOn::Right), 17.0);
    }

    #[test]
    fn a_band_wider_than_half_the_window_is_not_undecided() {
        assert_eq!(share(0, 5, ProjectorOn::Right), 0.0);
        assert!(share(0, 3, ProjectorOn::Right) > 0.0);
    }
}
