//! The speckle depth model against the geometry it must reproduce: depth within the disparity
//! quantisation, the projector's shadow where and as wide as the baseline predicts, no depth on
//! black or grazing surfaces or in a frame without the pattern, noise growing as z^2.

use nalgebra::{Isometry3, Point3, Vector3};
use rung_sim::{noise_report, trace, DepthModel, Material, ProjectorSide, Scene, SensorConfig, Shape};

fn speckle() -> SensorConfig {
    let mut sensor = SensorConfig::default();
    sensor.depth.model = DepthModel::Speckle;
    sensor
}

/// A wall facing the camera at depth `z` (optical frame), of albedo `albedo`.
fn wall(z: f64, albedo: f64) -> Scene {
    let mut scene = Scene::new(Isometry3::identity());
    scene.add(Shape::plane(Point3::new(0.0, 0.0, z), -Vector3::z()).unwrap(), Material::matte([albedo; 3]));
    scene
}

/// The valid share and the readings of the central 200 x 160 pixels.
fn centre(depth: &rung_rgbd::DepthImage) -> (f64, Vec<f64>) {
    let values: Vec<f64> =
        (160..320).flat_map(|v| (220..420).map(move |u| (u, v))).map(|(u, v)| depth.get(u, v) as f64).collect();
    let valid: Vec<f64> = values.iter().cloned().filter(|&z| z > 0.0).collect();
    (valid.len() as f64 / values.len() as f64, valid)
}

#[test]
fn a_plane_reads_its_depth_within_the_quantisation() {
    let sensor = speckle();
    let fb = sensor.camera.fx_px * sensor.depth.baseline_m;
    let step = sensor.depth.disparity_step_px;
    for z in [0.8, 1.3, 2.2] {
        let traced = trace(&wall(z, 0.7), &sensor).unwrap();
        let (valid, readings) = centre(&traced.sense_depth(1, 0));
        assert!(valid > 0.99, "{z} m: {valid} valid");
        let mean = readings.iter().sum::<f64>() / readings.len() as f64;
        // Every reading is the depth of a multiple of the disparity step.
        for r in readings.iter().step_by(97) {
            let d = fb / r / step;
            assert!((d - d.round()).abs() < 1e-3, "{z} m: {r} is no quantised depth");
        }
        // Their mean within half a step of the truth, most within one step, nearly all within
        // three (the noise is a fraction of a step).
        let step = sensor.depth_step_m(z);
        assert!((mean - z).abs() < 0.5 * step, "{z} m: mean {mean}, step {step}");
        let within = |k: f64| readings.iter().filter(|r| (*r - z).abs() <= k * step + 1e-9).count() as f64;
        let n = readings.len() as f64;
        assert!(within(1.0) > 0.8 * n && within(3.0) > 0.995 * n, "{z} m: {} and {} of {n}", within(1.0), within(3.0));
    }
    // A slanted plane: each pixel against its own analytic depth.
    let normal = Vector3::new(0.25, -0.2, -1.0);
    let p0 = Point3::new(0.0, 0.0, 1.2);
    let mut scene = Scene::new(Isometry3::identity());
    scene.add(Shape::plane(p0, normal).unwrap(), Material::matte([0.6; 3]));
    let traced = trace(&scene, &sensor).unwrap();
    let depth = traced.sense_depth(2, 0);
    let camera = sensor.camera_model();
    let mut errors = Vec::new();
    for v in (40..440).step_by(7) {
        for u in (40..600).step_by(7) {
            let z = depth.get(u, v) as f64;
            if z > 0.0 {
                let (x, y) = camera.normalized(u as f64, v as f64);
                let truth = normal.dot(&p0.coords) / normal.dot(&Vector3::new(x, y, 1.0));
                errors.push((z - truth) / sensor.depth_step_m(truth));
            }
        }
    }
    assert!(errors.len() > 4000, "{} readings", errors.len());
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let within = errors.iter().filter(|e| e.abs() <= 1.0).count() as f64 / errors.len() as f64;
    assert!(mean.abs() < 0.25 && within > 0.9, "mean {mean} steps, {within} within a step");
}

/// Pixels without depth left and right of a box 1 m away on a wall 2 m away, on the row through
/// the box's middle, and the width the baseline predicts.
fn shadow(side: ProjectorSide) -> (usize, usize, f64) {
    let mut sensor = speckle();
    sensor.depth.projector_side = side;
    let (zp, zw) = (1.0, 2.0);
    let mut scene = wall(zw, 0.7);
    let pose = Isometry3::translation(0.0, 0.0, zp + 0.05);
    scene.add(Shape::cuboid(pose, Vector3::new(0.12, 0.2, 0.1)).unwrap(), Material::matte([0.6; 3]));
    let traced = trace(&scene, &sensor).unwrap();
    let depth = traced.sense_depth(4, 0);
    let v = 240;
    let on_box: Vec<u32> = (0..640).filter(|&u| traced.primitive_at(u, v) == Some(1)).collect();
    let (first, last) = (on_box[0], *on_box.last().unwrap());
    let left = (0..first).rev().take_while(|&u| depth.get(u, v) == 0.0).count();
    let right = (last + 1..640).take_while(|&u| depth.get(u, v) == 0.0).count();
    let predicted = sensor.camera.fx_px * sensor.depth.baseline_m * (1.0 / zp - 1.0 / zw);
    (left, right, predicted)
}

#[test]
fn the_shadow_falls_away_from_the_projector_as_wide_as_the_baseline_predicts() {
    for (side, away) in [(ProjectorSide::Right, 0), (ProjectorSide::Left, 1)] {
        let (left, right, predicted) = shadow(side);
        let (shadowed, other) = if away == 0 { (left, right) } else { (right, left) };
        // The box's own depth reaches into its shadow by up to half the correlation window,
        // and the wall's by up to as much from the shadow's far end.
        assert!((shadowed as f64 - predicted).abs() <= 5.0, "{side:?}: {shadowed} px vs {predicted:.1}");
        assert!(other <= 2, "{side:?}: {other} px without depth on the projector's side");
    }
}

#[test]
fn black_surfaces_give_no_depth_and_grey_ones_do() {
    let sensor = speckle();
    let valid = |z: f64, albedo: f64| centre(&trace(&wall(z, albedo), &sensor).unwrap().sense_depth(3, 0)).0;
    assert!(valid(1.5, 0.5) > 0.99);
    assert!(valid(1.5, 0.05) > 0.9);
    assert!(valid(2.5, 0.01) < 0.05, "{}", valid(2.5, 0.01));
    assert!(valid(3.0, 0.005) < 0.01);
}

#[test]
fn the_parametric_model_loses_dark_surfaces_where_the_speckle_model_does() {
    // The parametric model's `dark_return_half` is the speckle model's threshold: on matte walls
    // about it (half read or less) and away from it, both read the same share of pixels.
    let parametric = SensorConfig::default();
    let speckle = speckle();
    let valid = |sensor: &SensorConfig, z: f64, albedo: f64| {
        centre(&trace(&wall(z, albedo), sensor).unwrap().sense_depth(5, 0)).0
    };
    // On the threshold a pixel's share read moves by 2.25 per unit of log return, so 0.2 is a
    // return 9 % off (the distance 4.5 %); away from it both read all or nothing.
    for (z, albedo) in [(0.8, 0.005), (1.2, 0.01), (1.6, 0.02), (2.0, 0.04), (2.5, 0.04)] {
        let (p, s) = (valid(&parametric, z, albedo), valid(&speckle, z, albedo));
        assert!((p - s).abs() < 0.2, "albedo {albedo} at {z} m: parametric {p:.2}, speckle {s:.2}");
    }
    for (z, albedo, share) in [(1.6, 0.16, 1.0), (2.5, 0.01, 0.0)] {
        let (p, s) = (valid(&parametric, z, albedo), valid(&speckle, z, albedo));
        assert!((p - share).abs() < 0.02 && (s - share).abs() < 0.02, "albedo {albedo} at {z} m: {p:.2}, {s:.2}");
    }
    // The half point moves with the square of the distance: a wall 4 times darker at half the
    // distance reads as much.
    let (far, near) = (valid(&parametric, 1.6, 0.02), valid(&parametric, 0.8, 0.005));
    assert!((far - near).abs() < 0.1 && far > 0.3 && far < 0.6, "{far} {near}");
}

#[test]
fn grazing_surfaces_lose_depth() {
    let sensor = speckle();
    let tilted = |deg: f64| {
        let a = deg.to_radians();
        let mut scene = Scene::new(Isometry3::identity());
        scene.add(
            Shape::plane(Point3::new(0.0, 0.0, 1.5), Vector3::new(a.sin(), 0.0, -a.cos())).unwrap(),
            Material::matte([0.7; 3]),
        );
        centre(&trace(&scene, &sensor).unwrap().sense_depth(5, 0)).0
    };
    assert!(tilted(40.0) > 0.95, "{}", tilted(40.0));
    assert!(tilted(84.0) < 0.2, "{}", tilted(84.0));
}

#[test]
fn a_frame_without_the_pattern_has_almost_no_depth() {
    let traced = trace(&wall(1.2, 0.7), &speckle()).unwrap();
    let failed = traced.sense_failed_depth(1, 0);
    assert!(failed.depth.valid_count() < 640 * 480 / 1000, "{}", failed.depth.valid_count());
    assert!(traced.sense(1, 0).depth.valid_count() > 640 * 480 * 9 / 10);
}

#[test]
fn the_noise_grows_as_the_square_of_the_distance() {
    let rows = noise_report(&speckle(), &[1.0, 2.0], 6, 9).unwrap();
    let growth = rows[1].std_m / rows[0].std_m;
    assert!((2.8..=6.0).contains(&growth), "{growth}: {rows:?}");
    assert!(rows.iter().all(|r| r.valid_fraction > 0.95), "{rows:?}");
}

#[test]
fn the_infrared_image_falls_off_with_distance_and_albedo() {
    let sensor = speckle();
    let mean = |z: f64, albedo: f64| {
        let ir = trace(&wall(z, albedo), &sensor).unwrap().sense_infrared(1, 0).unwrap();
        ir.iter().map(|&x| x as f64).sum::<f64>() / ir.len() as f64
    };
    let (near, far, dark) = (mean(1.0, 0.6), mean(2.0, 0.6), mean(1.0, 0.3));
    let ambient = sensor.speckle.ambient_electrons;
    // The pattern's light as 1 / r^2 (the pixels off the axis are a little farther: the same
    // share at both distances), the ambient light not; both as the albedo.
    assert!(((near - 0.6 * ambient) / (far - 0.6 * ambient) - 4.0).abs() < 0.1, "{near} {far}");
    assert!((near / dark - 2.0).abs() < 0.05, "{near} {dark}");
}

#[test]
fn the_same_seed_gives_the_same_depth_on_one_thread_or_two() {
    let mut scene = wall(1.6, 0.7);
    scene.add(
        Shape::pipe(Point3::new(0.05, 0.0, 0.9), Vector3::new(1.0, 0.1, 0.2), 0.026, 0.8).unwrap(),
        Material::pvc([0.5; 3]),
    );
    let sensor = speckle();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| trace(&scene, &sensor).unwrap().sense(7, 3))
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_ne!(one.depth, trace(&scene, &sensor).unwrap().sense(7, 4).depth);
}
