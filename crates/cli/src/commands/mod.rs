//! One module per `rung` subcommand, and what they share.

pub mod assist;
pub mod calibrate;
pub mod detect;
pub mod estimate;
pub mod input;
pub mod node;
pub mod plan;
pub mod robot;
pub mod simulate;
pub mod stack_args;
pub mod trials;
mod trials_dds;
mod trials_journal;
mod trials_report;
pub mod trials_sweep;

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use rung_cylinder::{DiameterModel, EstimatorConfig, PointCountMeasurement, PointCounter};
use rung_rgbd::Dataset;

/// Settings: `load(path)` when a path is given, else `load(default)` when that file exists
/// (`config/...` of the repository, run from its root), else the built-in defaults (the same
/// values).
pub fn config_or_default<T>(
    path: Option<&Path>,
    default: impl AsRef<Path>,
    load: impl Fn(&Path) -> anyhow::Result<T>,
    builtin: impl Fn() -> T,
) -> anyhow::Result<T> {
    match path {
        Some(p) => load(p),
        None if default.as_ref().exists() => load(default.as_ref()),
        None => Ok(builtin()),
    }
}

/// The estimator settings (`config/estimator.toml`).
pub fn estimator_config(path: Option<&Path>) -> anyhow::Result<EstimatorConfig> {
    config_or_default(path, "config/estimator.toml", |p| Ok(EstimatorConfig::load(p)?), EstimatorConfig::default)
}

/// The count-to-diameter model: the calibration at `path` (whose sphere and inclination setting
/// then override `config`'s), else the camera model alone.
pub fn diameter_model(path: Option<&Path>, config: &mut EstimatorConfig) -> anyhow::Result<DiameterModel> {
    Ok(rung_hook::diameter_model(path, config)?)
}

/// One frame's point count (or why it failed) and the time the count took.
pub struct FrameCount {
    pub measurement: Result<PointCountMeasurement, String>,
    pub seconds: f64,
}

/// Counts points at every row's pixel, frames in parallel. An unreadable image stops the run
/// (the folder is broken); a failed measurement (no depth at the click, too few points) is a
/// result of its own.
pub fn count_frames(dataset: &Dataset, counter: &PointCounter) -> anyhow::Result<Vec<FrameCount>> {
    let bar = crate::progress::bar(dataset.rows.len(), "counting");
    let counts = dataset
        .rows
        .par_iter()
        .map(|row| {
            let depth = dataset.depth(row).with_context(|| format!("frames.csv line {}", row.line))?;
            let start = Instant::now();
            let (u, v) = row.pixel()?;
            let measurement = counter.measure(&depth, u, v).map_err(|e| e.to_string());
            let seconds = start.elapsed().as_secs_f64();
            bar.inc(1);
            Ok(FrameCount { measurement, seconds })
        })
        .collect::<anyhow::Result<Vec<_>>>();
    bar.finish_and_clear();
    counts
}

/// The median of per-frame times, ms.
pub fn median_ms(counts: &[FrameCount]) -> f64 {
    let times: Vec<f64> = counts.iter().map(|c| c.seconds * 1e3).collect();
    rung_cylinder::median(&times)
}
