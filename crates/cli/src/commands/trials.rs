//! `rung trials`: autonomous ladder hooking trials in simulation (the main job): detect,
//! estimate, plan, execute, judge, many times in parallel; a summary and a report folder.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use rung_robot::{RobotConfig, RobotModel};
use rung_sim::{Perception, TrialOutcome, TrialRunner, TrialSummary};

use super::robot::RobotFiles;

#[derive(clap::Args, Clone, Debug)]
pub struct TrialsArgs {
    /// Number of trials.
    #[arg(long, default_value_t = 100)]
    pub count: usize,
    /// Seed of the first trial; trial k uses seed + k, so `--seed S --count 1` replays one.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the report here: summary.json, trials.json, index.html with plots, and for each
    /// failure its overlay image, plan and scene.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Add this much (mm) to every diameter estimate: the judge must notice.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub diameter_bias_mm: f64,
    /// Trial settings (default config/trials.toml, else the built-in defaults, the same values).
    #[arg(long)]
    pub trials_config: Option<PathBuf>,
    /// Planner settings (default config/planner.toml, else the built-in defaults).
    #[arg(long)]
    pub planner_config: Option<PathBuf>,
    /// A calibration from `rung calibrate` (default: the camera model alone).
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Sensor settings (default config/sensor.toml).
    #[arg(long)]
    pub sensor_config: Option<PathBuf>,
    /// Estimator settings (default config/estimator.toml).
    #[arg(long)]
    pub estimator_config: Option<PathBuf>,
    /// Detection settings (default config/detection.toml).
    #[arg(long)]
    pub detection_config: Option<PathBuf>,
    #[command(flatten)]
    pub robot: RobotFiles,
}

/// The trial runner the arguments describe.
pub fn runner(args: &TrialsArgs) -> anyhow::Result<TrialRunner> {
    if !args.diameter_bias_mm.is_finite() || args.diameter_bias_mm.abs() >= 50.0 {
        anyhow::bail!("--diameter-bias-mm {}: give a bias under 50 mm", args.diameter_bias_mm);
    }
    let mut config = super::trials_config(args.trials_config.as_deref())?;
    config.perception.diameter_bias_m = args.diameter_bias_mm * 1e-3;
    let planner = super::planner_config(args.planner_config.as_deref())?;
    let sensor = super::simulate::sensor_config(args.sensor_config.as_deref())?;
    let mut estimator = super::estimator_config(args.estimator_config.as_deref())?;
    let model = super::diameter_model(args.calibration.as_deref(), &mut estimator)?;
    let detection = super::detect::detection_config(args.detection_config.as_deref())?;
    let perception = Perception::new(&sensor.camera_model(), detection, &estimator, model, config.perception)?;
    let robot_model = RobotModel::from_urdf_file(&args.robot.urdf)
        .with_context(|| format!("loading the robot from {}", args.robot.urdf.display()))?;
    let robot = RobotConfig::from_file(&args.robot.config)?;
    TrialRunner::new(config, sensor, perception, &robot_model, &robot, planner).map_err(anyhow::Error::msg)
}

pub fn run(args: TrialsArgs) -> anyhow::Result<()> {
    if args.count == 0 || args.count > 1_000_000 {
        anyhow::bail!("--count {}: give 1 to 1000000 trials", args.count);
    }
    let runner = runner(&args)?;
    let started = Instant::now();
    let bar = crate::progress::bar(args.count, "trials");
    let failed = AtomicUsize::new(0);
    let keep = args.report.is_some();
    let outcomes = (0..args.count as u64)
        .into_par_iter()
        .map(|k| {
            let seed = args.seed.wrapping_add(k);
            let outcome = runner.run(seed, keep).map_err(|e| anyhow::anyhow!("trial of seed {seed}: {e}"))?;
            if !outcome.success {
                let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
                bar.set_message(format!("{n} failed"));
            }
            bar.inc(1);
            Ok(outcome)
        })
        .collect::<anyhow::Result<Vec<TrialOutcome>>>()?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let summary = TrialSummary::of(&outcomes);
    println!(
        "{} trials from seed {} (diameter bias {:+.1} mm), {:.1} s wall = {:.1} trials/min on {} threads",
        args.count,
        args.seed,
        args.diameter_bias_mm,
        seconds,
        60.0 * args.count as f64 / seconds,
        rayon::current_num_threads()
    );
    println!("{summary}");
    for o in outcomes.iter().filter(|o| !o.success).take(10) {
        if let Some(f) = &o.failure {
            println!("  seed {}: {}: {}", o.seed, f.reason.name(), f.detail);
        }
    }
    if let Some(dir) = &args.report {
        super::trials_report::write(dir, &args, &runner.sensor.camera_model(), &summary, &outcomes, seconds)?;
        println!("report in {}", dir.join("index.html").display());
    }
    Ok(())
}
