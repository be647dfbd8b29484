//! config/robot.toml loads, and bad values are refused with their field named.

use rung_robot::{RobotConfig, RobotError};

fn text() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robot.toml")).unwrap()
}

#[test]
fn project_config_loads() {
    let c = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robot.toml")).unwrap();
    assert_eq!(c.frames.arm_root_link, "base_link");
    assert_eq!(c.base.max_wheel_speed_rad_per_s, 6.9);
    assert_eq!(c.arm.velocity_fraction, 0.3);
    assert_eq!(c.ik.position_tolerance_m, 1e-6);
}

#[test]
fn bad_values_are_refused() {
    let bad = text().replace("velocity_fraction = 0.3", "velocity_fraction = 1.5");
    let e = RobotConfig::from_toml(&bad).unwrap_err();
    assert!(matches!(e, RobotError::InvalidParameter { name: "arm.velocity_fraction", .. }), "{e}");
    let bad = text().replace("max_wheel_speed_rad_per_s = 6.9", "max_wheel_speed_rad_per_s = -1.0");
    assert!(RobotConfig::from_toml(&bad).unwrap_err().to_string().contains("base.max_wheel_speed_rad_per_s"));
    let bad = text().replace("[arm]", "[arm]\nspeed_typo = 1.0");
    let e = RobotConfig::from_toml(&bad).unwrap_err();
    assert!(e.to_string().contains("speed_typo"), "{e}");
    let e = RobotConfig::from_file("/nonexistent/robot.toml").unwrap_err();
    assert!(e.to_string().starts_with("cannot load config /nonexistent/robot.toml"));
}
