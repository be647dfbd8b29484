//! Every launch file starts `rung node` in a mode the node has, with the camera, the install
//! folder and the network as launch arguments; the parse as ROS 2 itself does it is
//! `crates/cli/tests/launch.rs` (with ROS 2's launch parser, where one is found).

use std::path::Path;

/// The launch files and the modes their rung processes run (the robot's is a launch argument,
/// `$(var mode)`, of which the first word is seen here).
const FILES: [(&str, &[&str]); 5] = [
    ("rung_assist", &["assist"]),
    ("rung_auto", &["auto"]),
    ("rung_sim", &["sim"]),
    ("rung_sim_loop", &["sim", "auto"]),
    ("rung_robot", &["$(var"]),
];

#[test]
fn launch_files_run_the_node_in_its_modes_with_the_install_folder() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch");
    for (name, modes) in FILES {
        let path = dir.join(format!("{name}.launch.xml"));
        let text = std::fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let commands: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name("executable"))
            .filter_map(|n| n.attribute("cmd"))
            .filter(|c| c.starts_with("$(var rung)"))
            .collect();
        let found: Vec<&str> = commands
            .iter()
            .map(|cmd| {
                let words: Vec<&str> = cmd.trim_start_matches("$(var rung)").split_whitespace().collect();
                assert_eq!(words[0], "node", "{cmd}");
                assert_eq!(words[1], "--mode", "{cmd}");
                for flag in ["--network", "--config-dir", "--urdf"] {
                    assert!(words.contains(&flag), "{}: {cmd} lacks {flag}", path.display());
                }
                words[2]
            })
            .collect();
        assert_eq!(found, modes, "{}", path.display());
        let arg = |n: &str| doc.descendants().find(|a| a.has_tag_name("arg") && a.attribute("name") == Some(n));
        for n in ["rung", "share"] {
            assert!(
                arg(n).is_some_and(|a| a.attribute("description").is_some()),
                "{}: no documented {n}",
                path.display()
            );
        }
        if let Some(camera) = arg("camera") {
            assert_eq!(camera.attribute("default"), Some("realsense"), "{}", path.display());
        }
        // XML comments may not hold two hyphens in a row: ROS 2's parser refuses the file.
        for c in doc.descendants().filter(|n| n.is_comment()) {
            assert!(!c.text().unwrap_or_default().contains("--"), "{}: a comment holds --", path.display());
        }
    }
}
