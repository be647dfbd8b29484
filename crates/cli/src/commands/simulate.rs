//! `rung simulate --preset paper-calibration --seed 1 -o DIR`: the paper's protocol rendered by
//! the simulated Xtion into a dataset folder; `rung simulate --noise-report`: the simulated
//! depth repeatability against the paper's. `--lighting`, `--depth-failure-every K` and
//! `--no-clutter` vary the room, the sensor's failures and the background edges.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use rung_sim::{
    noise_report, write_dataset, write_ladder_dataset, DepthModel, LadderProtocol, LightingPreset, Orientation, Preset,
    Protocol, SensorConfig, PAPER_REPEATABILITY,
};

#[derive(clap::Args)]
pub struct SimulateArgs {
    /// The protocol: paper-calibration (0.8-1.6 m), paper-evaluation (0.9-1.5 m), or ladder
    /// (ladders among distractors seen by the mast camera, --count frames, truth per frame).
    #[arg(long, required_unless_present = "noise_report")]
    pub preset: Option<PresetChoice>,
    /// Frames of the ladder preset (one fresh scene each).
    #[arg(long, default_value_t = 100)]
    pub count: usize,
    /// Seed of every random choice (placements, sensor noise); the same seed writes the same bytes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The dataset folder to write.
    #[arg(short, long, required_unless_present = "noise_report")]
    pub output: Option<PathBuf>,
    /// horizontal (axis along the camera's x) or vertical (along its y).
    #[arg(long, default_value = "horizontal")]
    pub orientation: Orientation,
    /// Tilt of the pipe in the image plane, counter-clockwise, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub tilt_deg: f64,
    /// Tilt of the pipe toward the camera (right or top end nearer), degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub tilt_toward_deg: f64,
    /// Pipe diameters instead of the preset's 18,26,32,48, mm.
    #[arg(long, value_delimiter = ',')]
    pub diameters_mm: Option<Vec<f64>>,
    /// Distances (depth of the pipe's axis at its middle) instead of the preset's, m; with
    /// --noise-report, the distances of the report.
    #[arg(long, value_delimiter = ',')]
    pub distances_m: Option<Vec<f64>>,
    /// Measurements (fresh placements) per diameter and distance (preset: 10).
    #[arg(long)]
    pub measurements: Option<usize>,
    /// Frames of sensor noise per measurement (preset: 5).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Sensor settings (default: config/sensor.toml, else built-in defaults, the same values).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The depth model: parametric (the sensor's effects drawn from the `[depth]` parameters)
    /// or speckle (the projector's dot pattern, the infrared image and block correlation, with
    /// the `[speckle]` parameters). Default: the config's `depth.model`, parametric.
    #[arg(long, value_name = "MODEL")]
    pub depth_model: Option<DepthModel>,
    /// Print the depth repeatability on a flat wall (0.8 and 1.5 m unless --distances-m) next
    /// to the paper's, instead of writing a dataset.
    #[arg(long)]
    pub noise_report: bool,
    /// Every K-th frame of the dataset (counted over all frames in order: the 15th, 30th, ...
    /// for 15, as the paper's sensor failed once every 15 frames) has failed depth: the pattern
    /// not decoded, only stray speckle reads; frames.csv marks it in `depth_failed`.
    #[arg(long, value_name = "K")]
    pub depth_failure_every: Option<usize>,
    /// The room's lighting: room (the default: ambient plus a light from above-behind-left),
    /// bright (overhead, short exposure), dim (auto-exposure gain 2.5, so 2.5x the colour
    /// noise) or side (a low light from the camera's left, long shadows). Lights cast shadows.
    #[arg(long, default_value = "room")]
    pub lighting: LightingPreset,
    /// Leave out the background edges: the wall corner and the second pipe (parallel to the
    /// measured one, 0.15 m or more from it, near it in the image).
    #[arg(long)]
    pub no_clutter: bool,
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let mut sensor = sensor_config(args.config.as_deref())?;
    if let Some(model) = args.depth_model {
        sensor.depth.model = model;
    }
    if args.noise_report {
        return print_noise_report(&sensor, &args);
    }
    let (Some(choice), Some(output)) = (args.preset, args.output.as_ref()) else {
        bail!("give --preset and -o/--output DIR to write a dataset, or --noise-report");
    };
    let preset = match choice {
        PresetChoice::Paper(preset) => preset,
        PresetChoice::Ladder => return run_ladder(&sensor, &args, output),
    };
    let mut protocol = Protocol::preset(preset);
    if let Some(d) = &args.diameters_mm {
        protocol.diameters_m = d.iter().map(|mm| mm * 1e-3).collect();
    }
    if let Some(z) = &args.distances_m {
        protocol.distances_m = z.clone();
    }
    if let Some(m) = args.measurements {
        protocol.measurements_per_cell = m;
    }
    if let Some(f) = args.frames {
        protocol.frames_per_measurement = f;
    }
    protocol.orientation = args.orientation;
    protocol.tilt_image_deg = args.tilt_deg;
    protocol.tilt_toward_deg = args.tilt_toward_deg;
    protocol.depth_failure_every = args.depth_failure_every;
    protocol.lighting = args.lighting;
    protocol.clutter = !args.no_clutter;
    protocol.validate().context("simulate")?;

    let total = protocol.frame_count();
    let bar = crate::progress::bar(total, "rendering");
    let summary = write_dataset(&protocol, &sensor, args.seed, output, &|done, _| bar.set_position(done as u64))
        .with_context(|| format!("writing the {preset} dataset to {}", output.display()))?;
    bar.finish_and_clear();
    println!(
        "{}: {} frames ({} cells x {} measurements x {} frames, {}, tilt {} deg in the image, {} deg toward the camera, {} lighting, {}{}, {} depth model, seed {})",
        summary.root.display(),
        summary.frames,
        summary.cells,
        protocol.measurements_per_cell,
        protocol.frames_per_measurement,
        protocol.orientation,
        protocol.tilt_image_deg,
        protocol.tilt_toward_deg,
        protocol.lighting,
        if protocol.clutter { "clutter" } else { "no clutter" },
        protocol.depth_failure_every.map_or(String::new(), |k| format!(", depth fails every {k} frames")),
        sensor.depth.model,
        args.seed
    );
    Ok(())
}

fn print_noise_report(sensor: &SensorConfig, args: &SimulateArgs) -> anyhow::Result<()> {
    let distances: Vec<f64> =
        args.distances_m.clone().unwrap_or_else(|| PAPER_REPEATABILITY.iter().map(|p| p.0).collect());
    let frames = args.frames.unwrap_or(30).max(2);
    let rows = noise_report(sensor, &distances, frames, args.seed)?;
    println!(
        "depth repeatability of the {} depth model on a flat wall facing the camera ({frames} frames, std over frames per pixel, mean over pixels)",
        sensor.depth.model
    );
    println!(
        "{:>10} {:>10} {:>12} {:>10} {:>8} {:>8}",
        "distance_m", "std_mm", "paper_mm", "step_mm", "ratio", "valid"
    );
    for r in &rows {
        let (paper, ratio) = match r.paper_std_m {
            Some(p) => (format!("{:.1}", p * 1e3), format!("{:.2}", r.std_m / p)),
            None => ("-".into(), "-".into()),
        };
        println!(
            "{:>10.3} {:>10.2} {:>12} {:>10.2} {:>8} {:>7.1}%",
            r.distance_m,
            r.std_m * 1e3,
            paper,
            r.depth_step_m * 1e3,
            ratio,
            r.valid_fraction * 100.0
        );
    }
    Ok(())
}

/// The sensor settings: `path` when given, else `config/sensor.toml` when it exists, else the
/// built-in defaults (the same values).
pub(crate) fn sensor_config(path: Option<&Path>) -> anyhow::Result<SensorConfig> {
    super::config_or_default(path, "config/sensor.toml", |p| Ok(SensorConfig::load(p)?), SensorConfig::default)
}

/// A `--preset` value: one of the paper's protocols, or the ladder scenes of issue 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PresetChoice {
    Paper(Preset),
    Ladder,
}

impl std::str::FromStr for PresetChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ladder" => Ok(PresetChoice::Ladder),
            other => other
                .parse::<Preset>()
                .map(PresetChoice::Paper)
                .map_err(|_| format!("unknown preset `{other}`; use paper-calibration, paper-evaluation or ladder")),
        }
    }
}

/// `--preset ladder --count N`: N ladder scenes with their truth sidecars.
fn run_ladder(sensor: &SensorConfig, args: &SimulateArgs, output: &Path) -> anyhow::Result<()> {
    let protocol = LadderProtocol { frames: args.count, ..Default::default() };
    protocol.validate().context("simulate --preset ladder")?;
    let bar = crate::progress::bar(protocol.frames, "rendering");
    let summary = write_ladder_dataset(&protocol, sensor, args.seed, output, &|done, _| bar.set_position(done as u64))
        .with_context(|| format!("writing the ladder dataset to {}", output.display()))?;
    bar.finish_and_clear();
    println!(
        "{}: {} ladder frames, {} rungs of which {} visible, {} frames without a visible rung (seed {})",
        summary.root.display(),
        summary.frames,
        summary.rungs,
        summary.visible_rungs,
        summary.frames_without_rung,
        args.seed
    );
    Ok(())
}
