//! The representative point: the 3-D point of the clicked pixel, whose ray meets the axis.

use nalgebra::Point3;
use rung_rgbd::{CameraModel, DepthImage};

use crate::{CylinderError, PointCountConfig};

/// The clicked pixel and its 3-D point on the cylinder's surface (optical frame, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepresentativePoint {
    /// The pixel's column.
    pub u: f64,
    /// Its row.
    pub v: f64,
    /// Its point on the surface (optical frame, m).
    pub point: Point3<f64>,
    /// Foreground readings the depth was taken from.
    pub readings: usize,
}

/// The representative point of the click `(u, v)`: the median of the foreground readings in the
/// smallest window around the click that has any (so a missing reading at the click itself, or
/// a noisy one, does not move the sphere), placed on the clicked pixel's own ray.
///
/// ```
/// use rung_rgbd::{CameraModel, DepthImage};
/// let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
/// let mut depth = DepthImage::new(64, 48);
/// for u in 30..34 { for v in 22..26 { depth.set(u, v, 1.0); } }
/// depth.set(31, 23, 0.0); // no reading at the click itself
/// let p = rung_cylinder::representative_point(&camera, &depth, 31.0, 23.0, &Default::default()).unwrap();
/// assert_eq!(p.point.z, 1.0);
/// ```
pub fn representative_point(
    camera: &CameraModel,
    depth: &DepthImage,
    u: f64,
    v: f64,
    config: &PointCountConfig,
) -> Result<RepresentativePoint, CylinderError> {
    camera.check_pixel(u, v)?;
    let (cu, cv) = camera.pixel_index(u, v).expect("checked inside");
    let mut values = Vec::new();
    for radius in 1..=config.click_search_radius_px.max(1) as i64 {
        values.clear();
        for dv in -radius..=radius {
            for du in -radius..=radius {
                let (pu, pv) = (cu as i64 + du, cv as i64 + dv);
                if pu < 0 || pv < 0 || pu >= depth.width as i64 || pv >= depth.height as i64 {
                    continue;
                }
                let z = depth.get(pu as u32, pv as u32);
                if z > 0.0 {
                    values.push(z as f64);
                }
            }
        }
        if !values.is_empty() {
            break;
        }
    }
    if values.is_empty() {
        return Err(CylinderError::NoDepthAtClick { u, v, radius_px: config.click_search_radius_px.max(1) });
    }
    values.sort_by(f64::total_cmp);
    let nearest = values[0];
    let foreground: Vec<f64> = values.into_iter().take_while(|z| *z <= nearest + config.foreground_band_m).collect();
    let z = crate::median(&foreground);
    Ok(RepresentativePoint { u, v, point: camera.back_project(u, v, z), readings: foreground.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> (CameraModel, DepthImage) {
        let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
        let mut depth = DepthImage::new(64, 48);
        for v in 0..48 {
            for u in 0..64 {
                // A 3-row "pipe" at 1.0 m (rows 22..25) in front of a wall at 1.8 m.
                depth.set(u, v, if (22..25).contains(&v) { 1.0 + 0.001 * (u % 3) as f32 } else { 1.8 });
            }
        }
        (camera, depth)
    }

    #[test]
    fn takes_the_foreground_median_not_the_background() {
        let (camera, depth) = scene();
        let p = representative_point(&camera, &depth, 40.2, 23.0, &Default::default()).unwrap();
        assert!((p.point.z - 1.001).abs() < 1e-6, "{}", p.point.z);
        // The point lies on the clicked pixel's ray.
        assert!((p.point.x - (40.2 - 31.5) / 50.0 * p.point.z).abs() < 1e-12);
        assert_eq!(p.readings, 9);
    }

    #[test]
    fn a_hole_at_the_click_is_bridged_and_no_depth_is_an_error() {
        let (camera, mut depth) = scene();
        for v in 20..27 {
            for u in 37..44 {
                depth.set(u, v, 0.0);
            }
        }
        let p = representative_point(&camera, &depth, 40.0, 23.0, &Default::default()).unwrap();
        assert!((p.point.z - 1.0).abs() < 0.01);
        let config = PointCountConfig { click_search_radius_px: 3, ..Default::default() };
        let e = representative_point(&camera, &depth, 40.0, 23.0, &config).unwrap_err().to_string();
        assert!(e.contains("no depth reading within 3 px of pixel (40.0, 23.0)"), "{e}");
        let e = representative_point(&camera, &depth, 64.0, 23.0, &config).unwrap_err().to_string();
        assert!(e.contains("outside the 64x48 image"), "{e}");
    }
}
