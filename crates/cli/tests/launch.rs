//! The launch files as ROS 2 itself loads them, with ROS 2's launch parser (Humble and Jazzy):
//! every file, every camera, both distros expand, and every `rung node` command they expand to
//! runs (`--dry-run`: its arguments, config folder and URDF are checked, no DDS). The parser is
//! the one `RUNG_LAUNCH_CHECK` names (a `check --distro D FILE... -- NAME:=VALUE...` script that
//! prints each process's expanded command, as the project's development machines have); without
//! it the test says so and passes without running.
//!
//! The expanded sim loop itself runs, over DDS, in `launch_dds` (ignored; in the private
//! namespace).

mod launch_parser;

use std::path::{Path, PathBuf};
use std::process::Command;

use launch_parser::{checker, expand};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

#[test]
fn every_launch_file_loads_in_ros_2_and_its_commands_run() {
    let Some(checker) = checker() else {
        eprintln!("skipped: no ROS 2 launch parser (set RUNG_LAUNCH_CHECK to one); the static checks are crates/ros/tests/launch_files.rs");
        return;
    };
    let rung = env!("CARGO_BIN_EXE_rung");
    let mut files: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("launch"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".launch.xml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 5);
    let mut ran = 0;
    for distro in ["humble", "jazzy"] {
        for file in &files {
            for camera in ["realsense", "realsense-legacy", "openni2"] {
                let args = vec![format!("rung:={rung}"), format!("share:={ROOT}"), format!("camera:={camera}")];
                for cmd in expand(&checker, distro, file, &args) {
                    let words: Vec<&str> = cmd.split_whitespace().collect();
                    if words[0] != rung {
                        // robot_state_publisher: it takes the URDF, which must exist.
                        assert!(Path::new(words.last().unwrap()).is_file(), "{cmd}");
                        continue;
                    }
                    // `--dry-run` right after the subcommand: `--ros-args` takes everything after it.
                    let out = Command::new(rung).arg(words[1]).arg("--dry-run").args(&words[2..]).output().unwrap();
                    let stdout = String::from_utf8_lossy(&out.stdout);
                    assert!(out.status.success(), "{cmd}:\n{stdout}{}", String::from_utf8_lossy(&out.stderr));
                    if cmd.contains("--camera-topics") && !cmd.contains("--mode sim") {
                        let expected = match camera {
                            _ if cmd.contains("realsense-legacy") => "/camera/color/image_raw",
                            "realsense" => "/camera/camera/color/image_raw",
                            _ => "/camera/rgb/image_raw",
                        };
                        assert!(stdout.contains(expected), "{cmd}: {stdout}");
                    }
                    ran += 1;
                }
            }
        }
        println!("{distro}: every launch file loads and expands");
    }
    println!("{ran} expanded rung commands checked");
}
