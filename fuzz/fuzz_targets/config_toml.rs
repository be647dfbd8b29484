//! Every settings file a user edits, and the scene file: the first byte chooses the reader, the
//! rest is the file's text (through the file loaders where a crate reads only from a path).
#![no_main]

use libfuzzer_sys::fuzz_target;
use rung_fuzz::{one_line, write};

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    match which % 10 {
        0 => one_line(rung_cylinder::EstimatorConfig::load(&write("estimator.toml", rest))),
        1 => one_line(rung_detect::DetectionConfig::load(&write("detection.toml", rest))),
        2 => one_line(rung_plan::PlannerConfig::from_toml(text)),
        3 => one_line(rung_robot::RobotConfig::from_toml(text)),
        4 => one_line(rung_hook::HookConfig::from_toml(text)),
        5 => one_line(rung_sim::TrialConfig::from_toml(text)),
        6 => one_line(rung_sim::SensorConfig::from_toml_str(text, "sensor.toml")),
        7 => one_line(rung_ros::NodeConfig::from_toml(text)),
        8 => one_line(rung_cylinder::Calibration::load(&write("calibration.toml", rest))),
        _ => one_line(rung_plan::parse_scene(text, "scene.toml")),
    }
});
