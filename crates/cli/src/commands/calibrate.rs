//! `rung calibrate DIR... -o calibration.toml`: the paper's Figs. 3 and 4 fitted and drawn, the
//! term for cylinders across the sensor's baseline, the residuals per diameter and distance,
//! and a warning when they show a pattern the model does not capture.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context};
use rung_cylinder::{
    mean_std, residual_structure, AccuracyTable, Calibration, CalibrationOptions, CalibrationSample, Measured,
    PlacementResiduals, PlacementScatter, PointCounter, ResidualUnit, ALONG_BASELINE_BELOW, PRACTICAL_MM, SIGNIFICANCE,
};
use rung_rgbd::Dataset;

/// The protocol `rung calibrate --help` recommends.
const PROTOCOL: &str = "\
Recommended protocol (what to record with a real sensor; `rung simulate --preset
paper-calibration [--orientation vertical]` writes the same in simulation):
  pipes        4 of known diameter spanning those you will measure (the paper: 18, 26, 32 and
               48 mm), of the material you will measure, matte or as your targets are
  distances    0.8, 1.0, 1.2, 1.4 and 1.6 m (the sphere centre's depth): the range you measure
               over; estimates outside it are extrapolations
  orientations horizontal (along the sensor's baseline) AND vertical (across it), one folder
               each: a structured-light sensor counts a cylinder across its baseline
               differently (its shadow borders one edge); with horizontal frames only, no
               orientation term is fitted and vertical or tilted cylinders are not calibrated
  placements   10 per pipe, distance and orientation, each at another place in the image and
               in front of another part of the background (0.5-1 m behind the pipe), 5 frames
               each: 4 x 5 x 10 x 5 = 1000 frames per orientation, 2000 in all; the
               placements of a still scene differ more than their frames (the sensor shows
               each the same outline), and calibrate prints how many placements per cell hold
               a cell's mean to 0.25 mm for the scatter it measures
  frames.csv   the true diameter_mm of every frame and a sequence value per placement
Then `rung calibrate horizontal/ vertical/ -o calibration.toml`. Trust the calibration when no
warning follows the residual tables: every cell's mean within its noise (3 standard errors or
0.25 mm) and no trend with diameter, distance or orientation beyond the same bounds.";

#[derive(clap::Args)]
#[command(after_help = PROTOCOL)]
pub struct CalibrateArgs {
    /// Dataset folders (camera.yaml + frames.csv with diameter_mm), of one camera: the
    /// horizontal and the vertical pipes, say.
    #[arg(required = true, num_args = 1..)]
    pub datasets: Vec<PathBuf>,
    /// Where to write the calibration.
    #[arg(short, long, default_value = "calibration.toml")]
    pub output: PathBuf,
    /// Estimator settings (default: config/estimator.toml, else built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Folder for fig3_diameter_vs_points.png and fig4_slope_vs_distance.png (default: next to
    /// the output).
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Frames whose depths differ by less than this are one distance, m.
    #[arg(long, default_value_t = 0.06, allow_negative_numbers = true)]
    pub distance_gap_m: f64,
}

/// One counted calibration frame: its sample, its measurement (dataset, sequence) and its true
/// distance when the folder gives it.
struct Counted {
    sample: CalibrationSample,
    measurement: String,
    true_distance_m: Option<f64>,
}

pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let config = super::estimator_config(args.config.as_deref())?;
    if !(args.distance_gap_m.is_finite() && args.distance_gap_m > 0.0) {
        bail!("--distance-gap-m is {}; give a positive gap in metres such as 0.06", args.distance_gap_m);
    }
    let mut counted = Vec::new();
    let mut camera = None;
    for (k, folder) in args.datasets.iter().enumerate() {
        let dataset = Dataset::open(folder)?;
        if dataset.rows.iter().all(|r| r.diameter_mm.is_none()) {
            bail!(
                "{}: frames.csv has no diameter_mm; calibration needs the true diameter of each frame",
                folder.display()
            );
        }
        match &camera {
            None => camera = Some(dataset.camera.clone()),
            Some(first) if *first != dataset.camera => bail!(
                "{}: its camera.yaml differs from {}'s; calibrate each camera on its own",
                folder.display(),
                args.datasets[0].display()
            ),
            Some(_) => {}
        }
        let counter =
            PointCounter::new(dataset.camera.clone(), config.point_count.clone()).with_geometry(config.projector);
        let counts = super::count_frames(&dataset, &counter)?;
        let mut failures = 0;
        let before = counted.len();
        for (row, count) in dataset.rows.iter().zip(&counts) {
            match (&count.measurement, row.diameter_mm) {
                (Ok(m), Some(d)) => counted.push(Counted {
                    sample: CalibrationSample::new(d * 1e-3, m, &config.projector),
                    measurement: format!("{k}/{}", row.sequence.clone().unwrap_or_else(|| row.line.to_string())),
                    true_distance_m: dataset.column(row, "true_distance_m").and_then(|t| t.parse().ok()),
                }),
                (Err(e), _) => {
                    failures += 1;
                    tracing::info!("{} frames.csv line {}: {e}", folder.display(), row.line);
                }
                _ => {}
            }
        }
        let frames = &counted[before..];
        let across = frames.iter().filter(|c| c.sample.shadow_border > 1.0 - ALONG_BASELINE_BELOW).count();
        let along = frames.iter().filter(|c| c.sample.shadow_border < ALONG_BASELINE_BELOW).count();
        println!(
            "{}: {} frames, {} counted ({along} along the baseline, {across} across it), {} failed (median count time {:.3} ms)",
            folder.display(),
            dataset.rows.len(),
            frames.len(),
            failures,
            super::median_ms(&counts)
        );
    }
    let samples: Vec<CalibrationSample> = counted.iter().map(|c| c.sample).collect();
    let options =
        CalibrationOptions { distance_gap_m: args.distance_gap_m, geometry: config.projector, ..Default::default() };
    let mut fit = Calibration::fit(
        &samples,
        config.point_count.sphere_diameter_m,
        config.point_count.correct_inclination,
        options,
    )?;
    let fx = camera.as_ref().map_or(0.0, |c| c.fx);
    let groups = placements(&counted);
    let units = measurement_residuals(&counted, &groups, &fit.residuals_mm);
    fit.calibration.placement_scatter = placement_scatter(&groups, &units, &fit.residuals_mm, fx);
    let c = &fit.calibration;

    println!("\nFig. 3: per distance, effective width w = slope * points + intercept (frames along the baseline)");
    println!("        (w = diameter x mean strip length in the sphere / sphere diameter: eq. 1, exact)");
    println!(
        "{:>10} {:>16} {:>14} {:>8} {:>9} {:>7}",
        "distance", "slope mm/point", "intercept mm", "R^2", "rms mm", "frames"
    );
    for l in &c.lines {
        println!(
            "{:>8.3} m {:>16.6} {:>14.3} {:>8.5} {:>9.3} {:>7}",
            l.distance_m,
            l.slope_m_per_point * 1e3,
            l.intercept_m * 1e3,
            l.r2,
            l.rms_mm,
            l.frames
        );
    }
    let quadratic =
        |q: &[f64; 3], scale: f64| format!("{:+.6e} {:+.6e} z {:+.6e} z^2", q[0] * scale, q[1] * scale, q[2] * scale);
    let poly = |f: &rung_cylinder::PolyFit| [f.coefficients[0], f.coefficients[1], f.coefficients[2]];
    let listed = |r: &[f64], scale: f64| r.iter().map(|r| format!("{:+.2e}", r * scale)).collect::<Vec<_>>().join(" ");
    println!("\nFig. 4: per-distance slope (mm/point) = {}", quadratic(&poly(&fit.slope_fit), 1e3));
    println!("        R^2 {:.6}, residuals (mm/point) {}", fit.slope_fit.r2, listed(&fit.slope_fit.residuals, 1e3));
    match &fit.intercept_fit {
        Some(f) => println!(
            "        per-distance intercept (mm) = {}\n        R^2 {:.6}, residuals (mm) {}",
            quadratic(&poly(f), 1e3),
            f.r2,
            listed(&f.residuals, 1e3)
        ),
        None => println!("        intercept: none (not significant at any distance)"),
    }
    println!("\nmodel (same form, fitted to all {} frames at their own depth):", samples.len());
    println!("        slope (mm/point) = {}", quadratic(&c.slope_m_per_point, 1e3));
    println!("        intercept (mm)   = {}", quadratic(&c.intercept_m, 1e3));
    match &c.shadow_border {
        Some(t) => println!(
            "        across the baseline, times the shadow-border fraction f: slope {:+.6e} {:+.6e} z mm/point, intercept {:+.4} {:+.4} z mm\n        (f = min(1, shadow width x |sin(axis angle)| / half the {:.0} px window), shadow width = fx x {:.0} mm x (1/z - 1/z_background))",
            t.slope_m_per_point[0] * 1e3,
            t.slope_m_per_point[1] * 1e3,
            t.intercept_m[0] * 1e3,
            t.intercept_m[1] * 1e3,
            t.geometry.correlation_window_px,
            t.geometry.baseline_m * 1e3
        ),
        None => println!("        across the baseline: no term (too few frames across the baseline; see the protocol in --help)"),
    }
    let (mean, std) = mean_std(&fit.residuals_mm);
    let worst = fit.residuals_mm.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    println!("        residuals per frame: mean {mean:+.3} mm, std {std:.3} mm, worst {worst:.3} mm");
    match &c.placement_scatter {
        Some(s) => println!(
            "        placement scatter beyond the frames' spread: {:.2} px of width along the baseline, {:.2} px across it\n        (eq. 3 takes the count's std as at least this at the sphere's range: the frames of one placement share its outline)",
            s.along_baseline_px, s.across_baseline_px
        ),
        None => println!(
            "        placement scatter: not measured (no placement with two or more frames); eq. 3 uses [fusion] point_std_floor_px"
        ),
    }

    if let Some(s) = &c.placement_scatter {
        print_placement_precision(s, &units, c.distance_range_m[1], fx, args.distance_gap_m);
    }
    let warnings = print_residuals(&units, args.distance_gap_m, c.shadow_border.is_some());

    c.save(&args.output).with_context(|| format!("writing {}", args.output.display()))?;
    let plots = args.plots.clone().unwrap_or_else(|| args.output.parent().map(PathBuf::from).unwrap_or_default());
    let plots = if plots.as_os_str().is_empty() { PathBuf::from(".") } else { plots };
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let fig3 = plots.join("fig3_diameter_vs_points.png");
    let fig4 = plots.join("fig4_slope_vs_distance.png");
    crate::plots::diameter_vs_points(&fig3, c)?;
    crate::plots::slope_vs_distance(&fig4, c)?;
    println!("\nwrote {}, {}, {}", args.output.display(), fig3.display(), fig4.display());
    if warnings > 0 {
        println!("{warnings} warning(s) above: see `rung calibrate --help` for the protocol");
    }
    Ok(())
}

/// The frames (indices into `counted`) of each placement (measurement).
fn placements(counted: &[Counted]) -> Vec<Vec<usize>> {
    let mut groups: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, c) in counted.iter().enumerate() {
        groups.entry(c.measurement.as_str()).or_default().push(i);
    }
    groups.into_values().collect()
}

/// The count's scatter between placements beyond what their frames' spread explains, from the
/// placements' frames and their units (as [`measurement_residuals`] makes them, in that order).
fn placement_scatter(
    groups: &[Vec<usize>],
    units: &[(ResidualUnit, Option<f64>)],
    residuals_mm: &[f64],
    fx_px: f64,
) -> Option<PlacementScatter> {
    let frames: Vec<Vec<f64>> = groups.iter().map(|g| g.iter().map(|&i| residuals_mm[i]).collect()).collect();
    let placements: Vec<PlacementResiduals> = frames
        .iter()
        .zip(units)
        .map(|(r, (u, _))| PlacementResiduals {
            residuals_mm: r,
            distance_m: u.distance_m,
            shadow_border: u.shadow_border,
            fx_px,
        })
        .collect();
    PlacementScatter::measure(&placements)
}

/// What the placement scatter means for a cell's mean at the calibration's farthest distance:
/// its standard error over the placements recorded per cell, and how many would hold it to
/// [`PRACTICAL_MM`].
fn print_placement_precision(
    scatter: &PlacementScatter,
    units: &[(ResidualUnit, Option<f64>)],
    farthest_m: f64,
    fx_px: f64,
    distance_gap_m: f64,
) {
    // Placements per diameter, distance and orientation to the baseline.
    let mut per_cell: BTreeMap<(i64, i64, bool), usize> = BTreeMap::new();
    for (u, _) in units {
        let cell = (
            (u.diameter_mm * 10.0).round() as i64,
            (u.distance_m / distance_gap_m).round() as i64,
            u.shadow_border > 0.5,
        );
        *per_cell.entry(cell).or_default() += 1;
    }
    let mut counts: Vec<usize> = per_cell.values().copied().collect();
    counts.sort_unstable();
    let (Some(&placements), true) = (counts.get(counts.len() / 2), fx_px > 0.0) else { return };
    let worst_px = scatter.along_baseline_px.max(scatter.across_baseline_px);
    let one_mm = worst_px * farthest_m * 1e3 / fx_px;
    let needed = (one_mm / PRACTICAL_MM).powi(2).ceil().max(1.0);
    println!(
        "        at {farthest_m:.2} m one placement scatters {one_mm:.2} mm, so a cell of {placements} placements is known to +-{:.2} mm (one standard error); {needed:.0} placements per cell would hold it to {PRACTICAL_MM} mm",
        one_mm / (placements as f64).sqrt()
    );
}

/// One residual per measurement: the mean of its frames', with its true distance where known.
fn measurement_residuals(
    counted: &[Counted],
    groups: &[Vec<usize>],
    residuals_mm: &[f64],
) -> Vec<(ResidualUnit, Option<f64>)> {
    groups
        .iter()
        .map(|frames| {
            let k = frames.len() as f64;
            let mean = |f: &dyn Fn(usize) -> f64| frames.iter().map(|&i| f(i)).sum::<f64>() / k;
            let first = &counted[frames[0]];
            let unit = ResidualUnit {
                diameter_mm: first.sample.diameter_m * 1e3,
                distance_m: mean(&|i| counted[i].sample.distance_m),
                shadow_border: mean(&|i| counted[i].sample.shadow_border),
                residual_mm: mean(&|i| residuals_mm[i]),
            };
            (unit, first.true_distance_m)
        })
        .collect()
}

/// Prints the residual tables per orientation and the structure they show; returns the number
/// of warnings printed.
fn print_residuals(units: &[(ResidualUnit, Option<f64>)], distance_gap_m: f64, with_shadow_term: bool) -> usize {
    type Member = fn(f64) -> bool;
    let groups: [(&str, Member); 3] = [
        ("along the baseline (horizontal)", |b| b < ALONG_BASELINE_BELOW),
        ("across the baseline (vertical)", |b| b > 1.0 - ALONG_BASELINE_BELOW),
        ("oblique", |b| (ALONG_BASELINE_BELOW..=1.0 - ALONG_BASELINE_BELOW).contains(&b)),
    ];
    let mut warnings = 0;
    for (name, member) in groups {
        let group: Vec<&(ResidualUnit, Option<f64>)> = units.iter().filter(|(u, _)| member(u.shadow_border)).collect();
        if group.is_empty() {
            continue;
        }
        let measured: Vec<Measured> = group
            .iter()
            .map(|(u, t)| Measured {
                true_diameter_mm: u.diameter_mm,
                distance_m: u.distance_m,
                true_distance_m: *t,
                estimate_mm: u.diameter_mm + u.residual_mm,
            })
            .collect();
        println!(
            "\nthe model on its own calibration frames, {name}: {} measurements (each the mean of its frames), mm:\n{}",
            measured.len(),
            AccuracyTable::new(&measured, distance_gap_m)
        );
    }
    let plain: Vec<ResidualUnit> = units.iter().map(|(u, _)| *u).collect();
    let report = residual_structure(&plain, distance_gap_m);
    println!(
        "\nresiduals per measurement: {:.3} mm about their trends; structure = beyond {SIGNIFICANCE:.0} standard errors and {PRACTICAL_MM} mm",
        report.noise_mm
    );
    for t in &report.trends {
        let flag = if t.is_structure() { "  <- structure" } else { "" };
        println!(
            "  change with {:<24} {:+.3} mm +- {:.3} across the calibrated range{flag}",
            t.variable, t.change_mm, t.standard_error_mm
        );
    }
    for t in report.trends.iter().filter(|t| t.is_structure()) {
        warnings += 1;
        println!(
            "warning: the residuals change by {:+.2} mm with the {} across the calibration (+- {:.2} mm): a pattern the model does not capture; check the frames of the extreme cells, record more diameters or distances, or calibrate over the range you measure only",
            t.change_mm, t.variable, t.standard_error_mm
        );
    }
    for c in &report.outlying_cells {
        warnings += 1;
        println!(
            "warning: {:.0} mm at {:.2} m reads {:+.2} mm +- {:.2} over {} measurements: beyond its noise; look at those frames (clicks, background, failed depth) or record that cell again",
            c.diameter_mm, c.distance_m, c.mean_mm, c.standard_error_mm, c.measurements
        );
    }
    if !with_shadow_term {
        warnings += 1;
        println!(
            "warning: no frames across the sensor's baseline (vertical pipes): cylinders that cross it are not calibrated; record the pipes vertically too (see --help)"
        );
    }
    if warnings == 0 {
        println!("no structure in the residuals: the calibration holds within its noise over its range");
    }
    warnings
}
