//! Point-count estimate per frame: a 640x480 depth image of a 26 mm pipe at 0.9 m, and the
//! intrinsics-only inversion.

use criterion::{criterion_group, criterion_main, Criterion};
use rung_cylinder::{DiameterModel, IntrinsicsModel, PointCounter, SensorLosses};
use rung_rgbd::{CameraModel, DepthImage};

/// A horizontal pipe of radius `r` with its axis at depth `z`, in front of a wall at 2 m.
fn pipe_depth(camera: &CameraModel, r: f64, z: f64) -> DepthImage {
    let mut depth = DepthImage::new(camera.width, camera.height);
    for v in 0..camera.height {
        let y = (v as f64 - camera.cy) / camera.fy;
        // Ray (x, y, 1) meets the circle (Y, Z) = (0, z) of radius r at depth t.
        let (a, b, c) = (y * y + 1.0, -2.0 * z, z * z - r * r);
        let disc = b * b - 4.0 * a * c;
        let t = if disc >= 0.0 { (-b - disc.sqrt()) / (2.0 * a) } else { 2.0 };
        for u in 0..camera.width {
            depth.set(u, v, t as f32);
        }
    }
    depth
}

fn bench(c: &mut Criterion) {
    let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    let depth = pipe_depth(&camera, 0.013, 0.9);
    let counter = PointCounter::new(camera, Default::default());
    let model = DiameterModel::Intrinsics(IntrinsicsModel {
        sphere_radius_m: counter.radius(),
        losses: SensorLosses::default(),
    });
    c.bench_function("point_count_measure_26mm_at_0.9m", |b| {
        b.iter(|| counter.measure(std::hint::black_box(&depth), 320.0, 239.5).unwrap())
    });
    let m = counter.measure(&depth, 320.0, 239.5).unwrap();
    c.bench_function("intrinsics_model_inversion", |b| b.iter(|| model.diameter_m(std::hint::black_box(&m))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
