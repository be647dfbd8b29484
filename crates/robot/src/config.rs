//! `config/robot.toml`: the numbers the URDF does not hold (base limits, arm speed fraction,
//! IK settings, frame names).

use std::path::Path;

use serde::Deserialize;

use crate::chain::Chain;
use crate::errors::{Result, RobotError};
use crate::ik::iterative::IterativeIkConfig;

/// Wheel limits of the differential base.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BaseLimits {
    /// Largest wheel angular speed (rad/s).
    pub max_wheel_speed_rad_per_s: f64,
    /// Largest wheel angular acceleration (rad/s^2).
    pub max_wheel_acceleration_rad_per_s2: f64,
}

/// Arm settings used by plans.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Fraction (0, 1] of each joint's URDF velocity limit that plans may use.
    pub velocity_fraction: f64,
}

impl ArmConfig {
    /// The speed each joint of `chain` may use in plans: `velocity_fraction` of its URDF limit
    /// (rad/s or m/s).
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// let limits = rung_robot::ArmConfig { velocity_fraction: 0.3 }.joint_speed_limits(&arm);
    /// assert!(limits.iter().all(|v| (v - 0.3 * 6.5).abs() < 1e-12));
    /// ```
    pub fn joint_speed_limits(&self, chain: &Chain) -> Vec<f64> {
        chain.joints().iter().map(|j| self.velocity_fraction * j.limits.velocity).collect()
    }
}

/// Which URDF frames play which role.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FramesConfig {
    /// The frame IK targets are expressed in (REP-105 robot body frame).
    pub arm_root_link: String,
    /// The tool frame IK places (the claw's throat centre).
    pub tcp_link: String,
    /// The camera's optical frame.
    pub camera_link: String,
}

/// Everything in `config/robot.toml`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Frame roles.
    pub frames: FramesConfig,
    /// Base wheel limits.
    pub base: BaseLimits,
    /// Arm settings.
    pub arm: ArmConfig,
    /// Iterative IK settings.
    pub ik: IterativeIkConfig,
}

impl RobotConfig {
    /// Reads and checks a config file.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robot.toml");
    /// let config = rung_robot::RobotConfig::from_file(path).unwrap();
    /// assert_eq!(config.frames.tcp_link, "claw_tcp");
    /// ```
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| RobotError::Config { path: path.to_path_buf(), message: e.to_string() })?;
        Self::from_toml(&text).map_err(|e| match e {
            RobotError::Config { message, .. } => RobotError::Config { path: path.to_path_buf(), message },
            other => other,
        })
    }

    /// Parses and checks TOML text.
    pub fn from_toml(text: &str) -> Result<Self> {
        let config: Self = toml::from_str(text).map_err(|e| RobotError::Config {
            path: "<string>".into(),
            message: e.to_string().split_whitespace().collect::<Vec<_>>().join(" "),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks that every number is in its valid range.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RobotError::InvalidParameter { name, value: v, reason: "must be a positive number".into() })
            }
        };
        positive("base.max_wheel_speed_rad_per_s", self.base.max_wheel_speed_rad_per_s)?;
        positive("base.max_wheel_acceleration_rad_per_s2", self.base.max_wheel_acceleration_rad_per_s2)?;
        let f = self.arm.velocity_fraction;
        if !(f > 0.0 && f <= 1.0) {
            return Err(RobotError::InvalidParameter {
                name: "arm.velocity_fraction",
                value: f,
                reason: "must be in (0, 1]".into(),
            });
        }
        positive("ik.position_tolerance_m", self.ik.position_tolerance_m)?;
        positive("ik.orientation_tolerance_rad", self.ik.orientation_tolerance_rad)?;
        positive("ik.damping_rad2", self.ik.damping_rad2)?;
        positive("ik.max_iterations_per_start", self.ik.max_iterations_per_start as f64)?;
        positive("ik.max_starts", self.ik.max_starts as f64)?;
        positive("ik.stall_window_iterations", self.ik.stall_window_iterations as f64)
    }
}
