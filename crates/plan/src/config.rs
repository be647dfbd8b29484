//! `config/planner.toml`: every number of the planner, named with its unit.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result};

/// The claw's names in the URDF and the width margin.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ClawConfig {
    /// The link carrying the claw's boxes.
    pub claw_link: String,
    /// The URDF `name` of the throat-bottom box.
    pub throat_bottom_element: String,
    /// The URDF `name` of the upper tine's box (the one on the TCP's +z side).
    pub upper_tine_element: String,
    /// The URDF `name` of the lower tine's box.
    pub lower_tine_element: String,
    /// Rungs wider than the throat minus this are refused (m).
    pub diameter_margin_m: f64,
}

/// How much of the estimate's uncertainty the plan must tolerate.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UncertaintyConfig {
    /// Sigmas of centre and diameter the clearances must hold.
    pub sigma_factor: f64,
    /// How far the throat bottom may press into the rung (m).
    pub max_bottom_interference_m: f64,
    /// Half length of the target rung's model cylinder (m).
    pub target_model_half_length_m: f64,
    /// A caller cylinder is the target when its axis passes within its radius plus this of the
    /// estimated centre (m) ...
    pub target_match_distance_m: f64,
    /// ... and is parallel to the estimated axis within this (rad).
    pub target_match_angle_rad: f64,
}

/// The hook's geometry.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HookConfig {
    /// Tine tips to the rung's near surface at pre-insert (m).
    pub pre_insert_distance_m: f64,
    /// Throat bottom to the rung's surface at the end of insertion (m).
    pub bottom_gap_m: f64,
    /// How far the lower tine raises the rung (m): the lift after insertion rises along the
    /// claw's opening axis by the centred seat's gap to the lower tine and then by this much.
    pub lift_m: f64,
    /// Pitches of the insertion direction about the rung axis (rad, > 0 pointing up), in order
    /// of preference.
    pub approach_pitch_candidates_rad: Vec<f64>,
    /// Largest tilt of the rung axis from horizontal (rad).
    pub max_rung_tilt_rad: f64,
}

/// The base goal's candidates and margins.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoalConfig {
    /// Rung centre ahead of base_link (m), one candidate each.
    pub standoff_candidates_m: Vec<f64>,
    /// Rung centre left of base_link (m), one candidate each.
    pub lateral_candidates_m: Vec<f64>,
    /// Fraction of each joint's range kept from either limit at the key poses.
    pub min_limit_margin_fraction: f64,
    /// Distance of the base's links from every obstacle at the goal (m).
    pub base_clearance_m: f64,
}

/// Cartesian steps, continuity and the collision-check resolution.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmPathConfig {
    /// TCP travel between Cartesian IK waypoints (m).
    pub cartesian_step_m: f64,
    /// Largest joint change between consecutive Cartesian waypoints (rad).
    pub max_joint_step_rad: f64,
    /// Distance every waypoint of the Cartesian lines (the legs to pre-insert, the insertion and
    /// the lift) keeps from each joint's limits (rad): a command that near a limit puts the joint
    /// past it under the arm's joint-zero error and backlash.
    pub limit_margin_rad: f64,
    /// Largest joint change between checked configurations (rad).
    pub collision_joint_resolution_rad: f64,
    /// Largest TCP travel between checked configurations (m).
    pub collision_tcp_resolution_m: f64,
}

/// Trajectory timing.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimingConfig {
    /// Acceleration limit of every arm joint (rad/s^2).
    pub max_joint_acceleration_rad_per_s2: f64,
}

/// How the base path is made.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BasePathKind {
    /// `DiffDrive::smooth_path`, falling back to turn-drive-turn.
    Smooth,
    /// `DiffDrive::turn_drive_turn`.
    TurnDriveTurn,
}

/// The base path and its checks.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BasePathConfig {
    /// Path kind.
    pub path: BasePathKind,
    /// Travel between checked base poses (m).
    pub check_step_m: f64,
    /// Turn between checked base poses (rad).
    pub check_step_rad: f64,
}

/// The camera re-measurements during the approach.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ApproachConfig {
    /// Observation poses planned along the base path.
    pub observation_count: usize,
    /// Nearest usable depth (m).
    pub camera_min_range_m: f64,
    /// Farthest usable depth (m).
    pub camera_max_range_m: f64,
    /// Horizontal field of view (rad).
    pub camera_horizontal_fov_rad: f64,
    /// Vertical field of view (rad).
    pub camera_vertical_fov_rad: f64,
}

/// Everything in `config/planner.toml`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlannerConfig {
    /// Claw names and width margin.
    pub claw: ClawConfig,
    /// Uncertainty rules and the target model.
    pub uncertainty: UncertaintyConfig,
    /// Hook geometry.
    pub hook: HookConfig,
    /// Base goal candidates.
    pub goal: GoalConfig,
    /// Arm paths.
    pub arm: ArmPathConfig,
    /// Timing.
    pub timing: TimingConfig,
    /// Base path.
    pub base: BasePathConfig,
    /// Approach observations.
    pub approach: ApproachConfig,
}

/// The repository's `config/planner.toml`, compiled in.
const DEFAULT_TOML: &str = include_str!("../../../config/planner.toml");

impl Default for PlannerConfig {
    /// The repository's `config/planner.toml` (a test checks that it parses and validates).
    fn default() -> Self {
        Self::from_toml(DEFAULT_TOML).expect("config/planner.toml parses and validates")
    }
}

impl PlannerConfig {
    /// Reads and checks a config file.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/planner.toml");
    /// let config = rung_plan::PlannerConfig::from_file(path).unwrap();
    /// assert_eq!(config.hook.lift_m, 0.010);
    /// ```
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| PlanError::Config { path: path.to_path_buf(), message: e.to_string() })?;
        Self::from_toml(&text).map_err(|e| match e {
            PlanError::Config { message, .. } => PlanError::Config { path: path.to_path_buf(), message },
            other => other,
        })
    }

    /// Parses and checks TOML text.
    ///
    /// ```
    /// let err = rung_plan::PlannerConfig::from_toml("[claw]").unwrap_err();
    /// assert!(err.to_string().starts_with("cannot load planner config <string>"));
    /// ```
    pub fn from_toml(text: &str) -> Result<Self> {
        let config: Self = toml::from_str(text).map_err(|e| PlanError::Config {
            path: "<string>".into(),
            message: e.to_string().split_whitespace().collect::<Vec<_>>().join(" "),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks that every number lies in its valid range.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, v: f64, why: &str| PlanError::Config {
            path: "<string>".into(),
            message: format!("`{name}` = {v}: {why}"),
        };
        let positive =
            |name: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(bad(name, v, "must be positive")) };
        let non_negative =
            |name: &str, v: f64| if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(bad(name, v, "must be >= 0")) };
        non_negative("claw.diameter_margin_m", self.claw.diameter_margin_m)?;
        positive("uncertainty.sigma_factor", self.uncertainty.sigma_factor)?;
        non_negative("uncertainty.max_bottom_interference_m", self.uncertainty.max_bottom_interference_m)?;
        positive("uncertainty.target_model_half_length_m", self.uncertainty.target_model_half_length_m)?;
        non_negative("uncertainty.target_match_distance_m", self.uncertainty.target_match_distance_m)?;
        positive("uncertainty.target_match_angle_rad", self.uncertainty.target_match_angle_rad)?;
        positive("hook.pre_insert_distance_m", self.hook.pre_insert_distance_m)?;
        non_negative("hook.bottom_gap_m", self.hook.bottom_gap_m)?;
        non_negative("hook.lift_m", self.hook.lift_m)?;
        positive("hook.max_rung_tilt_rad", self.hook.max_rung_tilt_rad)?;
        if self.hook.approach_pitch_candidates_rad.is_empty() {
            return Err(bad("hook.approach_pitch_candidates_rad", 0.0, "needs at least one value"));
        }
        for &p in &self.hook.approach_pitch_candidates_rad {
            if !(p.is_finite() && p.abs() < std::f64::consts::FRAC_PI_2) {
                return Err(bad("hook.approach_pitch_candidates_rad", p, "must lie in (-pi/2, pi/2)"));
            }
        }
        if self.goal.standoff_candidates_m.is_empty() || self.goal.lateral_candidates_m.is_empty() {
            return Err(bad("goal.standoff_candidates_m / lateral_candidates_m", 0.0, "need at least one value each"));
        }
        for &s in &self.goal.standoff_candidates_m {
            positive("goal.standoff_candidates_m", s)?;
        }
        for &l in &self.goal.lateral_candidates_m {
            if !l.is_finite() {
                return Err(bad("goal.lateral_candidates_m", l, "must be finite"));
            }
        }
        let m = self.goal.min_limit_margin_fraction;
        if !(0.0..0.5).contains(&m) {
            return Err(bad("goal.min_limit_margin_fraction", m, "must be in [0, 0.5)"));
        }
        non_negative("goal.base_clearance_m", self.goal.base_clearance_m)?;
        positive("arm.cartesian_step_m", self.arm.cartesian_step_m)?;
        positive("arm.max_joint_step_rad", self.arm.max_joint_step_rad)?;
        non_negative("arm.limit_margin_rad", self.arm.limit_margin_rad)?;
        positive("arm.collision_joint_resolution_rad", self.arm.collision_joint_resolution_rad)?;
        positive("arm.collision_tcp_resolution_m", self.arm.collision_tcp_resolution_m)?;
        positive("timing.max_joint_acceleration_rad_per_s2", self.timing.max_joint_acceleration_rad_per_s2)?;
        positive("base.check_step_m", self.base.check_step_m)?;
        positive("base.check_step_rad", self.base.check_step_rad)?;
        positive("approach.camera_min_range_m", self.approach.camera_min_range_m)?;
        if self.approach.camera_max_range_m <= self.approach.camera_min_range_m {
            return Err(bad(
                "approach.camera_max_range_m",
                self.approach.camera_max_range_m,
                "must exceed camera_min_range_m",
            ));
        }
        positive("approach.camera_horizontal_fov_rad", self.approach.camera_horizontal_fov_rad)?;
        positive("approach.camera_vertical_fov_rad", self.approach.camera_vertical_fov_rad)
    }
}
