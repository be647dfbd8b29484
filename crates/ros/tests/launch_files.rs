//! Every launch file runs `rung node` in a mode the node has, and every topic it remaps (from
//! and to) is one the node knows or one of the camera drivers' names.

use std::path::Path;

use rung_ros::{NodeConfig, RosArgs};

const OPENNI2: [&str; 3] = ["/camera/rgb/image_raw", "/camera/depth_registered/image_raw", "/camera/rgb/camera_info"];

#[test]
fn launch_files_name_known_modes_and_topics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch");
    for mode in ["assist", "auto", "sim"] {
        let path = dir.join(format!("rung_{mode}.launch.xml"));
        let text = std::fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let commands: Vec<&str> =
            doc.descendants().filter(|n| n.has_tag_name("executable")).filter_map(|n| n.attribute("cmd")).collect();
        assert_eq!(commands.len(), 2, "{}: one executable per camera", path.display());
        let mut remapped = Vec::new();
        for cmd in &commands {
            let words: Vec<&str> = cmd.split_whitespace().collect();
            let node = words.iter().position(|w| *w == "node").unwrap_or_else(|| panic!("{cmd}: no `node`"));
            assert_eq!(&words[node..node + 3], ["node", "--mode", mode], "{cmd}");
            let remaps: Vec<&str> = words.windows(2).filter(|w| w[0] == "--remap").map(|w| w[1]).collect();
            let args = RosArgs::parse(&remaps.iter().flat_map(|r| ["-r", r]).collect::<Vec<_>>()).unwrap();
            let mut config = NodeConfig::default();
            config.remap(&args.remaps).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            remapped.push(config);
        }
        let d = NodeConfig::default();
        assert_eq!(remapped[0].topics, d.topics, "RealSense names are the defaults");
        let o = &remapped[1].topics;
        assert_eq!([o.color_image.as_str(), o.depth_image.as_str(), o.camera_info.as_str()], OPENNI2);
        let camera_arg =
            doc.descendants().find(|n| n.has_tag_name("arg") && n.attribute("name") == Some("camera")).unwrap();
        assert_eq!(camera_arg.attribute("default"), Some("realsense"));
    }
}
