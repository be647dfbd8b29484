//! The command-line arguments every command that runs the robot's stack shares (`trials`,
//! `node`, `plan`), and the simulator's own (`trials`, `node --mode sim`).

use std::path::PathBuf;

use anyhow::Context;
use rung_hook::{StackConfig, StackPaths};

/// The robot's stack: the files the real robot runs with.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct StackArgs {
    /// Folder of the default settings files (hook.toml, detection.toml, estimator.toml,
    /// planner.toml, robot.toml); a file missing there falls back to the built-in defaults.
    #[arg(long, default_value = "config")]
    pub config_dir: PathBuf,
    /// The robot's perception and mission settings (default CONFIG_DIR/hook.toml).
    #[arg(long)]
    pub hook_config: Option<PathBuf>,
    /// Detection settings (default CONFIG_DIR/detection.toml).
    #[arg(long)]
    pub detection_config: Option<PathBuf>,
    /// Estimator settings (default CONFIG_DIR/estimator.toml).
    #[arg(long)]
    pub estimator_config: Option<PathBuf>,
    /// Planner settings (default CONFIG_DIR/planner.toml).
    #[arg(long)]
    pub planner_config: Option<PathBuf>,
    /// Base limits, arm speed fraction and frame names (default CONFIG_DIR/robot.toml).
    #[arg(long)]
    pub robot_config: Option<PathBuf>,
    /// The robot's URDF.
    #[arg(long, default_value = "urdf/rung_robot.urdf")]
    pub urdf: PathBuf,
    /// A calibration from `rung calibrate` (default: the camera model alone).
    #[arg(long)]
    pub calibration: Option<PathBuf>,
}

impl StackArgs {
    /// Where the stack's files are.
    pub fn paths(&self) -> StackPaths {
        StackPaths {
            config_dir: self.config_dir.clone(),
            hook: self.hook_config.clone(),
            detection: self.detection_config.clone(),
            estimator: self.estimator_config.clone(),
            planner: self.planner_config.clone(),
            robot: self.robot_config.clone(),
            urdf: self.urdf.clone(),
            calibration: self.calibration.clone(),
        }
    }

    /// Reads every file.
    pub fn load(&self) -> anyhow::Result<StackConfig> {
        StackConfig::load(&self.paths()).context("loading the robot's stack (see --config-dir, --urdf)")
    }

    /// The flags that give these arguments again (those that differ from the defaults).
    pub fn replay_flags(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.config_dir != PathBuf::from("config") {
            out.extend(["--config-dir".to_string(), self.config_dir.display().to_string()]);
        }
        if self.urdf != PathBuf::from("urdf/rung_robot.urdf") {
            out.extend(["--urdf".to_string(), self.urdf.display().to_string()]);
        }
        for (flag, value) in [
            ("--hook-config", &self.hook_config),
            ("--detection-config", &self.detection_config),
            ("--estimator-config", &self.estimator_config),
            ("--planner-config", &self.planner_config),
            ("--robot-config", &self.robot_config),
            ("--calibration", &self.calibration),
        ] {
            if let Some(v) = value {
                out.extend([flag.to_string(), v.display().to_string()]);
            }
        }
        out
    }
}

/// What only the simulator has: its world, sensor and injected faults.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct SimArgs {
    /// Start poses, motion errors and faults (default CONFIG_DIR/trials.toml, else the
    /// built-in defaults).
    #[arg(long)]
    pub trials_config: Option<PathBuf>,
    /// The simulated sensor (default CONFIG_DIR/sensor.toml).
    #[arg(long)]
    pub sensor_config: Option<PathBuf>,
    /// Add this much (mm) to every diameter the robot measures: the judge must notice.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub diameter_bias_mm: f64,
    /// The faults each trial draws, hidden from the robot: none, realistic or harsh (twice
    /// realistic); default the trials config's `faults.preset`.
    #[arg(long, value_name = "PRESET")]
    pub faults: Option<rung_sim::FaultPreset>,
    /// Wall time one trial may take (s) before it fails as over-time-budget (default the
    /// trials config's `budget.trial_s`).
    #[arg(long)]
    pub trial_budget_s: Option<f64>,
}

impl SimArgs {
    /// The flags that give these arguments again (those that differ from the defaults).
    pub fn replay_flags(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (flag, value) in [("--trials-config", &self.trials_config), ("--sensor-config", &self.sensor_config)] {
            if let Some(v) = value {
                out.extend([flag.to_string(), v.display().to_string()]);
            }
        }
        if self.diameter_bias_mm != 0.0 {
            out.extend(["--diameter-bias-mm".to_string(), self.diameter_bias_mm.to_string()]);
        }
        if let Some(preset) = self.faults {
            out.extend(["--faults".to_string(), preset.to_string()]);
        }
        if let Some(budget) = self.trial_budget_s {
            out.extend(["--trial-budget-s".to_string(), budget.to_string()]);
        }
        out
    }

    /// The simulator for the robot `stack` describes: trials and sensor settings, with the
    /// diameter bias of these arguments.
    pub fn simulator_parts(
        &self,
        config_dir: &std::path::Path,
    ) -> anyhow::Result<(rung_sim::TrialConfig, rung_sim::SensorConfig)> {
        if !self.diameter_bias_mm.is_finite() || self.diameter_bias_mm.abs() >= 50.0 {
            anyhow::bail!("--diameter-bias-mm {}: give a bias under 50 mm", self.diameter_bias_mm);
        }
        let trials_default = config_dir.join("trials.toml");
        let mut config = super::config_or_default(
            self.trials_config.as_deref(),
            &trials_default,
            |p| Ok(rung_sim::TrialConfig::from_file(p)?),
            rung_sim::TrialConfig::default,
        )?;
        config.faults.diameter_bias_m += self.diameter_bias_mm * 1e-3;
        if let Some(preset) = self.faults {
            config.faults.preset = preset;
        }
        if let Some(budget) = self.trial_budget_s {
            if !(budget.is_finite() && budget > 0.0 && budget <= 86_400.0) {
                anyhow::bail!("--trial-budget-s {budget}: give more than 0 and at most 86400 s");
            }
            config.budget.trial_s = budget;
        }
        config.validate()?;
        let sensor_default = config_dir.join("sensor.toml");
        let sensor = super::config_or_default(
            self.sensor_config.as_deref(),
            &sensor_default,
            |p| Ok(rung_sim::SensorConfig::load(p)?),
            rung_sim::SensorConfig::default,
        )?;
        Ok((config, sensor))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Both {
        #[command(flatten)]
        stack: StackArgs,
        #[command(flatten)]
        sim: SimArgs,
    }

    #[test]
    fn replay_flags_give_the_same_arguments_back() {
        let given = [
            "x",
            "--planner-config",
            "p.toml",
            "--calibration",
            "c.toml",
            "--trials-config",
            "t.toml",
            "--diameter-bias-mm",
            "-2.5",
            "--faults",
            "harsh",
            "--trial-budget-s",
            "7.5",
            "--config-dir",
            "conf",
        ];
        let first = Both::parse_from(given);
        let mut again = vec!["x".to_string()];
        again.extend(first.stack.replay_flags());
        again.extend(first.sim.replay_flags());
        let second = Both::parse_from(&again);
        assert_eq!(first.stack, second.stack);
        assert_eq!(first.sim, second.sim);
        assert!(again.contains(&"--calibration".to_string()) && again.contains(&"-2.5".to_string()));
        assert_eq!(second.sim.faults, Some(rung_sim::FaultPreset::Harsh));
        assert_eq!(second.sim.trial_budget_s, Some(7.5));
        // Defaults give no flags.
        let plain = Both::parse_from(["x"]);
        assert!(plain.stack.replay_flags().is_empty() && plain.sim.replay_flags().is_empty());
    }
}
