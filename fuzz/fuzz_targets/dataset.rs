//! The dataset folder a user records: `camera.yaml` (ROS camera_info YAML) and `frames.csv`.
//!
//! First byte even: the rest is `camera.yaml`, read with `read_camera_info`. Odd: the rest is
//! `frames.csv` beside a fixed 8x6 `camera.yaml` and PNGs named `f0.png`, `f0_depth.png`,
//! `big.png` (a 9x6 image), opened with `Dataset::open` and each row's images loaded.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rung_fuzz::{one_line, scratch, write};
use rung_rgbd::{read_camera_info, CameraModel, ColorImage, Dataset, DepthImage};
use std::path::Path;
use std::sync::Once;

fn camera_checks(camera: &CameraModel) {
    // What the stack does with a camera first: pixels, rays, projection.
    let _ = camera.check_pixel(camera.cx, camera.cy);
    let _ = camera.pixel_index(camera.cx, camera.cy);
    let ray = camera.ray(0.0, 0.0);
    let _ = camera.project(&(ray * 1.0).into());
}

fn fixed_dataset(root: &Path) {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let camera = CameraModel::pinhole(8, 6, 5.0, 5.0, 3.5, 2.5);
        rung_rgbd::write_camera_info(&root.join("camera.yaml"), &camera).unwrap();
        let depth = DepthImage::from_millimetres(8, 6, &[900; 48]).unwrap();
        depth.write_png(&root.join("f0_depth.png")).unwrap();
        ColorImage::new(8, 6).write_png(&root.join("f0.png")).unwrap();
        ColorImage::new(9, 6).write_png(&root.join("big.png")).unwrap();
    });
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    if mode % 2 == 0 {
        let path = write("camera.yaml", rest);
        let result = read_camera_info(&path);
        if let Ok(camera) = &result {
            camera_checks(camera);
        }
        one_line(result);
        return;
    }
    let root = scratch().join("dataset");
    std::fs::create_dir_all(&root).unwrap();
    fixed_dataset(&root);
    std::fs::write(root.join("frames.csv"), rest).unwrap();
    let result = Dataset::open(&root);
    if let Ok(dataset) = &result {
        let _ = dataset.sequences();
        for row in &dataset.rows {
            let _ = dataset.column(row, "diameter_mm");
            camera_checks(&dataset.camera);
            // Only the fixed images: a fuzzed path could name a device that never ends.
            let fixed = |p: &Path| ["f0.png", "f0_depth.png", "big.png"].iter().any(|f| p == Path::new(f));
            if fixed(&row.depth) {
                one_line(dataset.depth(row));
            }
            if fixed(&row.color) {
                one_line(dataset.color(row));
            }
        }
    }
    one_line(result);
});
