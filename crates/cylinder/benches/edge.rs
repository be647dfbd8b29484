//! Edge estimate per frame: a 640x480 colour image of a 26 mm pipe at 0.9 m, seeded by the
//! point count of its depth image (not timed).

mod common;

use common::pipe_depth;
use criterion::{criterion_group, criterion_main, Criterion};
use rung_cylinder::{DiameterModel, EdgeEstimator, IntrinsicsModel, PointCounter, SensorLosses};
use rung_rgbd::{CameraModel, ColorImage};

/// The rows `(top, bottom)` where the tangent rays of a horizontal pipe of radius `r`, axis
/// at depth `z` on the optical axis, meet the image.
fn outline_rows(camera: &CameraModel, r: f64, z: f64) -> (f64, f64) {
    let h = camera.fy * (r / z).asin().tan();
    (camera.cy - h, camera.cy + h)
}

/// The pipe's colour: each row's coverage of the band between the outlines (box-filtered), a
/// shaded orange pipe on a grey wall with a little texture.
fn pipe_color(camera: &CameraModel, r: f64, z: f64) -> ColorImage {
    let (top, bottom) = outline_rows(camera, r, z);
    let mut color = ColorImage::new(camera.width, camera.height);
    for v in 0..camera.height {
        let (v0, v1) = (v as f64 - 0.5, v as f64 + 0.5);
        let coverage = (v1.min(bottom) - v0.max(top)).clamp(0.0, 1.0);
        let shade = 1.0 - 0.4 * ((v as f64 - top) / (bottom - top)).clamp(0.0, 1.0);
        for u in 0..camera.width {
            let wall = 120.0 + 6.0 * ((u * 7 + v * 13) % 5) as f64;
            let pipe = [230.0 * shade, 140.0 * shade, 60.0 * shade];
            color.set(u, v, std::array::from_fn(|c| (wall + coverage * (pipe[c] - wall)) as u8));
        }
    }
    color
}

fn bench(c: &mut Criterion) {
    let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    let (r, z) = (0.013, 0.9);
    let depth = pipe_depth(&camera, r, z);
    let color = pipe_color(&camera, r, z);
    let counter = PointCounter::new(camera.clone(), Default::default());
    let model = DiameterModel::Intrinsics(IntrinsicsModel {
        sphere_radius_m: counter.radius(),
        losses: SensorLosses::default(),
    });
    let m = counter.measure(&depth, 320.0, 239.5).unwrap();
    let d = model.diameter_m(&m);
    let edge = EdgeEstimator::new(&camera, Default::default());
    let e = edge.estimate(&color, &m, d).unwrap();
    assert!((e.diameter_m - 2.0 * r).abs() < 5e-4, "{} mm", e.diameter_m * 1e3);
    c.bench_function("edge_estimate_26mm_at_0.9m", |b| {
        b.iter(|| edge.estimate(std::hint::black_box(&color), &m, d).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
