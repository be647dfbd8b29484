//! The robot's own settings (`config/hook.toml`): perception over frames, the occupancy map and
//! the mission. The simulator's knobs (start poses, slip, injected faults) are not here.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{ClawLookSettings, HookError, MountingSettings};

/// Every setting of the robot's hooking behaviour.
///
/// ```
/// let config = rung_hook::HookConfig::default();
/// assert_eq!(config.perception.frames_at_start, 5); // the paper fuses 5 frames
/// let err = rung_hook::HookConfig::from_toml("[perception]\nframes_at_start = 0").unwrap_err();
/// assert!(err.to_string().contains("perception.frames_at_start"), "{err}");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HookConfig {
    /// How sightings of the rung become an estimate.
    pub perception: PerceptionConfig,
    /// How the depth readings become the planner's obstacles.
    pub occupancy: OccupancySettings,
    /// How the mission runs.
    pub mission: MissionConfig,
    /// How the camera's mounting is estimated from what it sees.
    pub mounting: MountingSettings,
    /// How the robot looks at its claw beside the rung before the hook.
    pub claw_look: ClawLookSettings,
}

/// How sightings become an estimate (`[perception]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerceptionConfig {
    /// Frames measured at rest before planning (the paper fuses 5).
    pub frames_at_start: usize,
    /// When the planner finds an estimate too uncertain, the robot measures the rung again at
    /// rest in this many frames, fuses them in and plans once more (0: it refuses at once).
    pub frames_on_refusal: usize,
    /// The rung to hook when nobody points at one: the reachable one whose axis is nearest this
    /// height above the floor (m; the detector's `nearest-height` rule).
    pub target_height_m: f64,
    /// A later frame's candidate is the rung already known when its axis passes within this
    /// distance (m) of the known centre.
    pub sighting_gate_m: f64,
    /// Smallest standard deviation (m) credited to a fused diameter: what the estimator's
    /// accuracy tables show for the model in use, not its spread within one window.
    pub diameter_std_floor_m: f64,
    /// Smallest standard deviation (m) credited to a fused centre: the detector's centre error
    /// that frames of one pose share (its measured accuracy, the camera's extrinsics).
    pub centre_std_floor_m: f64,
    /// Odometry's error growth (m of position per m travelled) credited to an estimate carried
    /// over while the base moves without seeing the rung.
    pub odometry_drift_fraction: f64,
    /// The camera's images are stamped this long after the instant they show (s): exposure,
    /// readout and the driver's transfer. The robot looks the camera's pose up this much
    /// before each stamp.
    pub image_delay_s: f64,
}

/// How the depth readings become occupied cubes for the planner (`[occupancy]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OccupancySettings {
    /// Edge of the cubes (m).
    pub voxel_m: f64,
    /// Readings per cube to count it occupied (the sensor's stray readings stay below).
    pub min_points: usize,
    /// Every this many pixels and rows are read.
    pub pixel_step: usize,
    /// Readings farther than this from the camera are ignored (m).
    pub range_m: f64,
    /// Readings lower than this above the floor are the floor (m).
    pub floor_clearance_m: f64,
    /// Readings this close to a rung's surface belong to it (m).
    pub clearance_m: f64,
    /// Each obstacle is the box its readings span, grown by this much on every side (m).
    pub box_padding_m: f64,
    /// Readings this close to the arm's own parts, where its model puts them, are the arm (m):
    /// as far as the camera's mounting and the arm's errors may put it from its model.
    pub own_arm_margin_m: f64,
    /// A reading off both its neighbours on a line, in opposite directions, by more than this
    /// (m) is a mixed pixel between two surfaces and ignored.
    pub mixed_pixel_jump_m: f64,
}

/// How the mission runs (`[mission]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionConfig {
    /// On the approach a frame counts for one of the plan's observation poses when its base
    /// pose lies within this distance (m) of it.
    pub observation_gate_m: f64,
}

/// The repository's `config/hook.toml`: every field a partial file leaves out.
const BUILTIN: &str = include_str!("../../../config/hook.toml");

impl Default for HookConfig {
    /// The repository's `config/hook.toml`.
    fn default() -> Self {
        HookConfig::from_toml(BUILTIN).expect("config/hook.toml is valid")
    }
}

/// A one-line TOML error (the toml crate's message spans several lines).
fn one_line(e: impl std::fmt::Display) -> String {
    e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Refuses `value` of setting `name` unless it is finite and in (0, `max`].
pub(crate) fn positive_up_to(name: &str, value: f64, max: f64) -> Result<(), String> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(format!("`{name}` = {value}: give a value in (0, {max}]"))
    }
}

/// `over`'s values laid over `base`, table by table.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

impl HookConfig {
    /// Parses and checks TOML text; a missing section keeps the repository's defaults.
    pub fn from_toml(text: &str) -> Result<Self, HookError> {
        Self::parse(text).map_err(|message| HookError::Config { path: "<hook config>".into(), message })
    }

    fn parse(text: &str) -> Result<Self, String> {
        let mut table: toml::Table = BUILTIN.parse().map_err(one_line)?;
        merge(&mut table, text.parse().map_err(one_line)?);
        let config: HookConfig = table.try_into().map_err(one_line)?;
        config.range_error()?;
        Ok(config)
    }

    /// Reads and checks a config file; the error names the file.
    pub fn from_file(path: &Path) -> Result<Self, HookError> {
        let fail = |message| HookError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read it: {e}")))?;
        Self::parse(&text).map_err(fail)
    }

    /// Checks every value; the error names the field and its range.
    pub fn validate(&self) -> Result<(), HookError> {
        self.range_error().map_err(|message| HookError::Config { path: "<hook config>".into(), message })
    }

    fn range_error(&self) -> Result<(), String> {
        let p = &self.perception;
        if !(1..=100).contains(&p.frames_at_start) {
            return Err(format!("`perception.frames_at_start` = {}: give 1 to 100", p.frames_at_start));
        }
        if p.frames_on_refusal > 100 {
            return Err(format!("`perception.frames_on_refusal` = {}: give 0 to 100", p.frames_on_refusal));
        }
        if !(p.target_height_m.is_finite() && (0.0..3.0).contains(&p.target_height_m)) {
            return Err(format!("`perception.target_height_m` = {}: give 0 to 3 m", p.target_height_m));
        }
        let o = &self.occupancy;
        for (name, v) in [
            ("perception.sighting_gate_m", p.sighting_gate_m),
            ("perception.diameter_std_floor_m", p.diameter_std_floor_m),
            ("perception.centre_std_floor_m", p.centre_std_floor_m),
            ("perception.odometry_drift_fraction", p.odometry_drift_fraction),
            ("occupancy.floor_clearance_m", o.floor_clearance_m),
            ("occupancy.clearance_m", o.clearance_m),
            ("occupancy.own_arm_margin_m", o.own_arm_margin_m),
            ("occupancy.box_padding_m", o.box_padding_m),
            ("occupancy.mixed_pixel_jump_m", o.mixed_pixel_jump_m),
            ("mission.observation_gate_m", self.mission.observation_gate_m),
        ] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(format!("`{name}` = {v}: give a value in [0, 1)"));
            }
        }
        if !(o.voxel_m.is_finite() && o.voxel_m > 0.005 && o.voxel_m <= 1.0) {
            return Err(format!("`occupancy.voxel_m` = {}: give 0.005 to 1 m", o.voxel_m));
        }
        if !(o.range_m.is_finite() && o.range_m > 0.0 && o.range_m <= 20.0) {
            return Err(format!("`occupancy.range_m` = {}: give 0 to 20 m", o.range_m));
        }
        if !(p.image_delay_s.is_finite() && (0.0..=1.0).contains(&p.image_delay_s)) {
            return Err(format!("`perception.image_delay_s` = {}: give 0 to 1 s", p.image_delay_s));
        }
        let m = &self.mounting;
        for (name, v, max) in [
            ("mounting.prior_deg", m.prior_deg, 10.0),
            ("mounting.roll_prior_deg", m.roll_prior_deg.unwrap_or(m.prior_deg), 10.0),
            ("mounting.max_range_m", m.max_range_m, 20.0),
            ("mounting.inlier_at_1m_m", m.inlier_at_1m_m, 0.2),
            ("mounting.min_plane_share", m.min_plane_share, 1.0),
            ("mounting.class_tolerance_deg", m.class_tolerance_deg, 45.0),
            ("mounting.plane_normal_std_deg", m.plane_normal_std_deg, 10.0),
            ("mounting.rung_axis_std_deg", m.rung_axis_std_deg, 10.0),
        ] {
            positive_up_to(name, v, max)?;
        }
        if !(m.floor_slope_deg.is_finite() && (0.0..=10.0).contains(&m.floor_slope_deg)) {
            return Err(format!("`mounting.floor_slope_deg` = {}: give 0 to 10 deg", m.floor_slope_deg));
        }
        if !(1..=64).contains(&m.pixel_step) {
            return Err(format!("`mounting.pixel_step` = {}: give 1 to 64", m.pixel_step));
        }
        if !(1..=64).contains(&o.pixel_step) {
            return Err(format!("`occupancy.pixel_step` = {}: give 1 to 64", o.pixel_step));
        }
        if o.min_points == 0 {
            return Err("`occupancy.min_points` = 0: give at least 1".into());
        }
        self.claw_look.range_error()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_out_of_range_value_is_named() {
        for (text, field) in [
            ("[perception]\nframes_on_refusal = 101", "perception.frames_on_refusal"),
            ("[occupancy]\nvoxel_m = 0.0", "occupancy.voxel_m"),
            ("[occupancy]\npixel_step = 0", "occupancy.pixel_step"),
            ("[mission]\nobservation_gate_m = -0.1", "mission.observation_gate_m"),
            ("[perception]\ntarget_height_m = nan", "perception.target_height_m"),
            ("[claw_look]\nrise_candidates_m = [0.0, 0.1]", "claw_look.rise_candidates_m"),
            ("[claw_look]\nrise_candidates_m = [0.15, 0.1]", "claw_look.rise_candidates_m"),
            ("[claw_look]\nrise_candidates_m = []", "claw_look.rise_candidates_m"),
            ("[claw_look]\nmin_share_in_view = 1.5", "claw_look.min_share_in_view"),
            ("[claw_look]\nclearance_m = -0.01", "claw_look.clearance_m"),
            ("[claw_look]\nframes = 0", "claw_look.frames"),
            ("[claw_look]\nmin_points = 3", "claw_look.min_points"),
        ] {
            let err = HookConfig::from_toml(text).unwrap_err().to_string();
            assert!(err.contains(field), "{text}: {err}");
        }
    }

    #[test]
    fn unknown_fields_and_bad_files_are_refused_with_the_file_named() {
        let err = HookConfig::from_toml("[perception]\nframes = 3").unwrap_err().to_string();
        assert!(err.contains("frames"), "{err}");
        let err = HookConfig::from_file(Path::new("/nonexistent/hook.toml")).unwrap_err().to_string();
        assert!(err.starts_with("/nonexistent/hook.toml: cannot read it"), "{err}");
    }

    #[test]
    fn a_partial_file_keeps_the_other_sections() {
        let c = HookConfig::from_toml("[mission]\nobservation_gate_m = 0.05").unwrap();
        assert_eq!(c.mission.observation_gate_m, 0.05);
        assert_eq!(c.perception, HookConfig::default().perception);
    }
}
