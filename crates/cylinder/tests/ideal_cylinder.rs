//! The point counter on exact depth images of a cylinder (ray cast at pixel centres, no noise):
//! with the ideal-sensor model the count gives back the diameter, for any pose the
//! inclination correction covers.

use nalgebra::{Point3, Unit, Vector3};
use rung_cylinder::{CylinderError, IntrinsicsModel, PointCounter, SensorLosses};
use rung_rgbd::{CameraModel, DepthImage};

fn camera() -> CameraModel {
    CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5)
}

/// Depth of an infinite cylinder (axis through `a` along `dir`, radius `r`) in front of a wall
/// at `wall` m; rays cast through pixel centres.
fn render(camera: &CameraModel, a: Point3<f64>, dir: Vector3<f64>, r: f64, wall: f64) -> DepthImage {
    let dir = dir.normalize();
    let mut depth = DepthImage::new(camera.width, camera.height);
    for v in 0..camera.height {
        for u in 0..camera.width {
            let ray = camera.ray(u as f64, v as f64);
            // |(t ray - a) x dir| = r  =>  quadratic in t.
            let rc = ray.cross(&dir);
            let ac = a.coords.cross(&dir);
            let (qa, qb, qc) = (rc.norm_squared(), -2.0 * rc.dot(&ac), ac.norm_squared() - r * r);
            let disc = qb * qb - 4.0 * qa * qc;
            let z = if disc >= 0.0 && qa > 0.0 { ((-qb - disc.sqrt()) / (2.0 * qa)) * ray.z } else { wall };
            depth.set(u, v, z.min(wall) as f32);
        }
    }
    depth
}

fn estimate(d: f64, axis_point: Point3<f64>, dir: Vector3<f64>) -> Result<f64, CylinderError> {
    let camera = camera();
    let depth = render(&camera, axis_point, dir, d / 2.0, axis_point.z + 0.8);
    // Click where the ray through the axis point meets the image.
    let (u, v) = camera.project(&axis_point).unwrap();
    let counter = PointCounter::new(camera, Default::default());
    let m = counter.measure(&depth, u, v)?;
    let model = IntrinsicsModel { sphere_radius_m: counter.radius(), losses: SensorLosses::none() };
    Ok(model.diameter_of(&m))
}

#[test]
fn recovers_the_diameter_of_exact_cylinders() {
    // A 2 deg roll in the image keeps the pixel grid's phase from locking along the strip.
    let roll = Vector3::new(2f64.to_radians().cos(), 2f64.to_radians().sin(), 0.0);
    for (d, z) in [(0.018, 1.5), (0.026, 0.9), (0.048, 0.8), (0.032, 1.3)] {
        let e = estimate(d, Point3::new(0.02, -0.03, z), roll).unwrap();
        assert!((e - d).abs() < 0.01 * d + 0.0002, "{d} m at {z} m: {e}");
    }
}

#[test]
fn corrects_inclination_and_obliquity() {
    let cases = [
        // 30 deg toward the camera.
        (Vector3::new(30f64.to_radians().cos(), 0.01, 30f64.to_radians().sin()), Point3::new(0.0, 0.0, 1.1)),
        // Vertical, well off the optical axis (obliquity).
        (Vector3::new(0.03, 1.0, 0.0), Point3::new(0.35, 0.05, 1.2)),
        // Horizontal, near the top of the image (rows are wider there by 1 / cos).
        (Vector3::new(1.0, 0.03, 0.0), Point3::new(0.0, -0.38, 1.0)),
        // Rolled 30 deg in the image.
        (Vector3::new(30f64.to_radians().cos(), 30f64.to_radians().sin(), 0.0), Point3::new(0.0, 0.0, 1.0)),
    ];
    for (dir, at) in cases {
        let e = estimate(0.032, at, dir).unwrap();
        assert!((e - 0.032).abs() < 0.0006, "{dir:?} at {at:?}: {e}");
    }
    // Without the correction the inclined pipe reads thin by about cos(30 deg).
    let camera = camera();
    let at = Point3::new(0.0, 0.0, 1.1);
    let dir = Vector3::new(30f64.to_radians().cos(), 0.01, 30f64.to_radians().sin());
    let depth = render(&camera, at, dir, 0.016, 1.9);
    let (u, v) = camera.project(&at).unwrap();
    let config = rung_cylinder::PointCountConfig { correct_inclination: false, ..Default::default() };
    let counter = PointCounter::new(camera, config);
    let m = counter.measure(&depth, u, v).unwrap();
    let raw = IntrinsicsModel { sphere_radius_m: 0.08, losses: SensorLosses::none() }.diameter_of(&m);
    assert!((raw / 0.032 - 30f64.to_radians().cos()).abs() < 0.03, "{raw}");
    let axis = m.axis.unwrap();
    assert!((Unit::new_normalize(dir).dot(&axis.direction).abs() - 1.0).abs() < 1e-3);
}

#[test]
fn refuses_a_wall_and_a_cylinder_along_the_ray() {
    let camera = camera();
    let wall = render(&camera, Point3::new(0.0, 5.0, 1.0), Vector3::x(), 0.01, 1.2);
    let counter = PointCounter::new(camera.clone(), Default::default());
    let e = counter.measure(&wall, 320.0, 240.0).unwrap_err().to_string();
    assert!(e.contains("not elongated like a cylinder"), "{e}");
    let e = estimate(0.03, Point3::new(0.0, 0.0, 1.0), Vector3::new(0.1, 0.0, 1.0)).unwrap_err().to_string();
    assert!(e.contains("from the viewing ray") || e.contains("not elongated"), "{e}");
}

#[test]
fn the_placement_scatter_follows_the_axis_to_the_baseline() {
    use rung_cylinder::{Calibration, DiameterModel, PlacementScatter, ProjectorGeometry, ShadowBorderTerms};
    let camera = camera();
    let counter = PointCounter::new(camera.clone(), Default::default());
    let measure = |dir: Vector3<f64>| {
        let a = Point3::new(0.02, -0.03, 1.2);
        let depth = render(&camera, a, dir, 0.016, 2.0);
        let (u, v) = camera.project(&a).unwrap();
        counter.measure(&depth, u, v).unwrap()
    };
    let horizontal = measure(Vector3::new(1.0, 0.0, 0.0));
    let vertical = measure(Vector3::new(0.03, 1.0, 0.0));
    let scatter = PlacementScatter { along_baseline_px: 0.3, across_baseline_px: 0.9 };
    let calibration = Calibration {
        sphere_diameter_m: 0.16,
        focal_px2: 570.3 * 570.3,
        inclination_corrected: true,
        slope_m_per_point: [0.0, 0.0, 2e-5],
        intercept_m: [0.0; 3],
        distance_range_m: [0.8, 1.6],
        shadow_border: Some(ShadowBorderTerms {
            geometry: ProjectorGeometry::default(),
            slope_m_per_point: [0.0; 2],
            intercept_m: [0.0; 2],
        }),
        placement_scatter: Some(scatter),
        lines: vec![],
    };
    let model = DiameterModel::Calibrated(calibration.clone());
    // Along the baseline the along value (the fitted axis may lean a hair); across it, with the
    // wall 0.8 m behind (its shadow wider than half the window), the across value.
    let along = model.placement_scatter_px(&horizontal).unwrap();
    assert!((along - 0.3).abs() < 0.02, "{along}");
    assert!((model.placement_scatter_px(&vertical).unwrap() - 0.9).abs() < 1e-9);
    // Without the orientation term every axis is taken as along the baseline; without a
    // measured scatter, or without a calibration, there is none.
    let plain = DiameterModel::Calibrated(Calibration { shadow_border: None, ..calibration.clone() });
    assert!((plain.placement_scatter_px(&vertical).unwrap() - 0.3).abs() < 1e-12);
    let unmeasured = DiameterModel::Calibrated(Calibration { placement_scatter: None, ..calibration });
    assert_eq!(unmeasured.placement_scatter_px(&vertical), None);
    let intrinsics =
        DiameterModel::Intrinsics(IntrinsicsModel { sphere_radius_m: counter.radius(), losses: SensorLosses::none() });
    assert_eq!(intrinsics.placement_scatter_px(&horizontal), None);
}
