//! The assist node against a ROS 2 it did not write: Eclipse Cyclone DDS's Python binding
//! (`tests/cyclone_peer.py`) plays the camera driver, the base and the operator, with the ROS
//! types as its own IDL structs, and reads the estimate. In the private namespace:
//!
//!     scripts/netns-run.sh cargo test -p rung-ros-sim --test cyclone -- --ignored
//!
//! Without `pip install cyclonedds` the test says so and passes without running.

mod common;

use std::process::Command;
use std::time::Duration;

use common::{config, guard, logs, sim, target, Nodes};

fn has_cyclonedds() -> bool {
    Command::new("python3").args(["-c", "import cyclonedds.domain"]).output().is_ok_and(|o| o.status.success())
}

#[test]
#[ignore = "DDS: run inside scripts/netns-run.sh"]
fn a_cyclone_dds_peer_clicks_and_reads_the_estimate() {
    guard();
    logs();
    if !has_cyclonedds() {
        eprintln!("skipped: python3 has no cyclonedds (pip install cyclonedds) for the independent DDS peer");
        return;
    }
    let c = config("cyclone");
    let seed = 3;
    let s = sim();
    let (world, index, surface) = target(seed);
    let truth = world.rungs[index].diameter_m;
    let frame = s.trace(&world, &s.robot(&world, seed)).unwrap().sense(seed, 0);
    let dir = std::env::temp_dir().join(format!("rung-cyclone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let depth: Vec<u8> = frame.depth.to_millimetres().iter().flat_map(|d| d.to_le_bytes()).collect();
    std::fs::write(dir.join("depth.bin"), depth).unwrap();
    std::fs::write(dir.join("color.bin"), &frame.color.data).unwrap();
    let camera = s.camera();
    let meta = serde_json::json!({
        "width": camera.width, "height": camera.height,
        "fx": camera.fx, "fy": camera.fy, "cx": camera.cx, "cy": camera.cy,
        "base": [world.start.x, world.start.y, world.start.theta],
        "click": [surface.x, surface.y, surface.z],
    });
    std::fs::write(dir.join("frame.json"), meta.to_string()).unwrap();
    let mut nodes = Nodes::new();
    nodes.assist(&c);
    std::thread::sleep(Duration::from_secs(1));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cyclone_peer.py");
    // Cyclone picks one interface by itself; give it the namespace's multicast one, where
    // RustDDS discovers too.
    let uri = "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"veth0\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>";
    let out = Command::new("python3")
        .arg(script)
        .arg(&dir)
        .arg("/cyclone")
        .env("CYCLONEDDS_URI", uri)
        .output()
        .expect("python3 runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the Cyclone DDS peer got no estimate:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let estimate: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let diameter = estimate["diameter_m"].as_f64().unwrap();
    let error_mm = (diameter - truth) * 1e3;
    println!(
        "Cyclone DDS peer: truth {:.2} mm, estimate {:.2} mm ({error_mm:+.2} mm), {} frames, {}",
        truth * 1e3,
        diameter * 1e3,
        estimate["frames_fused"],
        estimate["method"]
    );
    assert_eq!(estimate["frame_id"], "camera_color_optical_frame");
    assert!(error_mm.abs() < 1.0, "error {error_mm:+.2} mm");
    nodes.stop_within(Duration::from_secs(10));
    let _ = std::fs::remove_dir_all(&dir);
}
