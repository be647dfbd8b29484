//! Rendering one frame (trace + sensor models) of a 20-primitive scene: a wall, a floor, a
//! ladder of 2 rails and 8 rungs, 4 boxes and 4 loose pipes. Target: >= 30 frames/s on 2 cores
//! for the parametric depth model; the speckle model (infrared image, block correlation) is
//! timed too: its trace (with the infrared light) and one frame's depth from it.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Point3, Vector3};
use rung_sim::{render, trace, DepthModel, Material, Scene, SensorConfig, Shape};

fn ladder_scene() -> Scene {
    let mut scene = Scene::new(Scene::level_camera_pose(1.0));
    let grey = Material::pvc([0.45, 0.47, 0.5]);
    scene.add(Shape::plane(Point3::new(2.4, 0.0, 0.0), -Vector3::x()).unwrap(), Material::matte([0.8, 0.78, 0.72]));
    scene.add(Shape::plane(Point3::origin(), Vector3::z()).unwrap(), Material::matte([0.35, 0.33, 0.3]));
    for y in [-0.25, 0.25] {
        scene.add(Shape::pipe(Point3::new(1.4, y, 1.0), Vector3::new(0.05, 0.0, 1.0), 0.04, 2.0).unwrap(), grey);
    }
    for k in 0..8 {
        let z = 0.2 + 0.22 * k as f64;
        scene.add(Shape::pipe(Point3::new(1.4, 0.0, z), Vector3::y(), 0.018 + 0.004 * k as f64, 0.5).unwrap(), grey);
    }
    for k in 0..4 {
        let pose =
            Isometry3::new(Vector3::new(1.8, -0.7 + 0.45 * k as f64, 0.15), Vector3::new(0.0, 0.0, 0.3 * k as f64));
        scene.add(Shape::cuboid(pose, Vector3::new(0.3, 0.25, 0.3)).unwrap(), Material::matte([0.6, 0.4, 0.2]));
    }
    for k in 0..4 {
        let axis = Vector3::new(0.3, 1.0, 0.2 * k as f64 - 0.3);
        let center = Point3::new(1.0 + 0.15 * k as f64, -0.5 + 0.3 * k as f64, 0.6 + 0.1 * k as f64);
        scene.add(Shape::pipe(center, axis, 0.03, 0.6).unwrap(), Material::pvc([0.78, 0.36, 0.1]));
    }
    assert_eq!(scene.primitives.len(), 20);
    scene
}

fn bench(c: &mut Criterion) {
    let scene = ladder_scene();
    let sensor = SensorConfig::default();
    let mut frame = 0u64;
    c.bench_function("render_frame_20_primitives", |b| {
        b.iter(|| {
            frame += 1;
            render(&scene, &sensor, 1, frame).unwrap()
        })
    });
    let traced = trace(&scene, &sensor).unwrap();
    c.bench_function("trace_20_primitives", |b| b.iter(|| trace(&scene, &sensor).unwrap()));
    c.bench_function("sense_frame", |b| {
        b.iter(|| {
            frame += 1;
            traced.sense(1, frame)
        })
    });
    let mut speckle = SensorConfig::default();
    speckle.depth.model = DepthModel::Speckle;
    let traced = trace(&scene, &speckle).unwrap();
    c.bench_function("speckle_trace_20_primitives", |b| b.iter(|| trace(&scene, &speckle).unwrap()));
    c.bench_function("speckle_sense_depth", |b| {
        b.iter(|| {
            frame += 1;
            traced.sense_depth(1, frame)
        })
    });
    c.bench_function("speckle_render_frame_20_primitives", |b| {
        b.iter(|| {
            frame += 1;
            render(&scene, &speckle, 1, frame).unwrap()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
