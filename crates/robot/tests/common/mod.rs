//! Shared helpers of the integration tests.
#![allow(dead_code)]

use rung_robot::{Chain, RobotModel};

pub const H: f64 = std::f64::consts::FRAC_PI_2;

pub fn urdf_path() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf").to_string()
}

pub fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

pub fn robot() -> RobotModel {
    RobotModel::from_urdf_file(urdf_path()).expect("the project URDF loads")
}

pub fn arm(robot: &RobotModel) -> Chain {
    robot.chain("base_link", "claw_tcp").expect("the arm chain exists")
}

/// A full joint vector with the arm's six values and the wheels at zero.
pub fn full(robot: &RobotModel, arm: &Chain, q: &[f64; 6]) -> Vec<f64> {
    let mut v = vec![0.0; robot.dof()];
    for (i, &j) in arm.model_joints().iter().enumerate() {
        v[robot.slot_of(j).unwrap()] = q[i];
    }
    v
}
