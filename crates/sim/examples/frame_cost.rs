//! The render bench's 20-primitive scene (the same as `benches/render.rs`), N frames on one
//! thread, for load-independent cost measures:
//!
//! ```text
//! cargo build --release -p rung-sim --example frame_cost
//! valgrind --tool=callgrind target/release/examples/frame_cost MODE N   # instructions
//! /usr/bin/time -f "%U %S %R" target/release/examples/frame_cost MODE N # CPU s, page faults
//! ```
//!
//! MODE: `trace` (N traces), `sense` (N frames sensed from one trace), `full` (N renders),
//! `setup` (only the one trace every mode makes first; subtract it, or difference two N), and
//! `check` (N renders, printing a digest of their bytes to compare versions).
use nalgebra::{Isometry3, Point3, Vector3};
use rung_sim::{render, trace, Frame, Material, Scene, SensorConfig, Shape};
use std::hash::{Hash, Hasher};

fn digest(frame: &Frame, hash: &mut impl Hasher) {
    frame.color.data.hash(hash);
    frame.depth.data.iter().for_each(|z| z.to_bits().hash(hash));
}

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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("full", String::as_str).to_string();
    let n: u64 = args.get(2).map_or(1, |s| s.parse().unwrap());
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().unwrap();
    let scene = ladder_scene();
    let sensor = SensorConfig::default();
    let traced = trace(&scene, &sensor).unwrap();
    // `check` digests the full frames' bytes (a before/after comparison); the others only render.
    let mut hash = std::collections::hash_map::DefaultHasher::new();
    for k in 0..n {
        match mode.as_str() {
            "trace" => drop(std::hint::black_box(trace(&scene, &sensor).unwrap())),
            "sense" => drop(std::hint::black_box(traced.sense(1, k))),
            "check" => digest(&render(&scene, &sensor, 1, k).unwrap(), &mut hash),
            "setup" => {}
            _ => drop(std::hint::black_box(render(&scene, &sensor, 1, k).unwrap())),
        }
    }
    println!("{mode} {n} frames, digest {:016x}", hash.finish());
}
