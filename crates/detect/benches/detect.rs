//! Detection on a full 640x480 frame (issue 5: at most 3 ms on one core): a noise-free synthetic
//! ladder of five 26 mm rungs between two rails in front of a wall 0.3 m behind, the floor
//! below, seen by the mast camera (pitched down 0.2 rad).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Point3, Vector3};
use rung_detect::{paint_pipe, Detector, MountingConfig};
use rung_rgbd::{CameraModel, DepthImage};

fn ladder_frame(camera: &CameraModel, mounting: &MountingConfig) -> DepthImage {
    let down = mounting.down().into_inner();
    let forward = Vector3::z() - down * down.z;
    let forward = forward.normalize();
    let mut depth = DepthImage::new(camera.width, camera.height);
    let at = |ahead: f64, lateral: f64, height: f64| {
        Point3::from(forward * ahead + Vector3::x() * lateral - down * (height - mounting.camera_height_m))
    };
    for k in 0..5 {
        paint_pipe(camera, &mut depth, &at(1.2, 0.0, 0.3 + 0.28 * k as f64), &Vector3::x(), 0.026, 0.45);
    }
    for side in [-0.22, 0.22] {
        paint_pipe(camera, &mut depth, &at(1.2, side, 1.0), &down, 0.04, 2.0);
    }
    // The wall 0.3 m behind the rungs and the floor: depth of the plane along each ray.
    for v in 0..camera.height {
        for u in 0..camera.width {
            let (x, y) = camera.normalized(u as f64, v as f64);
            let ray = Vector3::new(x, y, 1.0);
            let wall = 1.5 / ray.dot(&forward);
            let floor = if ray.dot(&down) > 0.0 { mounting.camera_height_m / ray.dot(&down) } else { f64::INFINITY };
            let z = wall.min(floor) as f32;
            if depth.get(u, v) == 0.0 || z < depth.get(u, v) {
                depth.set(u, v, z);
            }
        }
    }
    depth
}

fn bench(c: &mut Criterion) {
    let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    let mounting = MountingConfig::default();
    let depth = ladder_frame(&camera, &mounting);
    let detector = Detector::with_defaults(camera).unwrap();
    let found = detector.detect(&depth, &mounting).unwrap();
    assert!(found.candidates.len() >= 3, "{} candidates", found.candidates.len());
    c.bench_function("detect 640x480 ladder frame", |b| b.iter(|| detector.detect(&depth, &mounting).unwrap()));

    // Recorded or simulated frames (sensor noise, distractors): RUNG_BENCH_DATASET=DIR runs
    // the detection over its first 20 frames, each frame one iteration.
    if let Some(dir) = std::env::var_os("RUNG_BENCH_DATASET") {
        let dataset = rung_rgbd::Dataset::open(std::path::Path::new(&dir)).unwrap();
        let detector = Detector::with_defaults(dataset.camera.clone()).unwrap();
        let frames: Vec<_> = dataset
            .rows
            .iter()
            .take(20)
            .map(|row| (dataset.depth(row).unwrap(), rung_detect::frame_mounting(&dataset, row, &mounting)))
            .collect();
        let mut k = 0;
        c.bench_function("detect 640x480 dataset frame", |b| {
            b.iter(|| {
                let (depth, m) = &frames[k % frames.len()];
                k += 1;
                detector.detect(depth, m).unwrap()
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
