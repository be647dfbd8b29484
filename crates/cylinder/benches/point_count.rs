//! Point-count estimate per frame: a 640x480 depth image of a 26 mm pipe at 0.9 m, and the
//! intrinsics-only inversion.

mod common;

use common::pipe_depth;
use criterion::{criterion_group, criterion_main, Criterion};
use rung_cylinder::{DiameterModel, IntrinsicsModel, PointCounter, SensorLosses};
use rung_rgbd::CameraModel;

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
