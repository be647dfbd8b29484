//! `rung calibrate DIR -o calibration.toml`: the paper's Figs. 3 and 4 fitted and drawn.

use std::path::PathBuf;

use anyhow::{bail, Context};
use rung_cylinder::{
    mean_std, AccuracyTable, Calibration, CalibrationOptions, CalibrationSample, Measured, PointCounter,
};
use rung_rgbd::Dataset;

#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// Dataset folder (camera.yaml + frames.csv with diameter_mm).
    pub dataset: PathBuf,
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
    #[arg(long, default_value_t = 0.06)]
    pub distance_gap_m: f64,
}

pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let dataset = Dataset::open(&args.dataset)?;
    let config = super::estimator_config(args.config.as_deref())?;
    if dataset.rows.iter().all(|r| r.diameter_mm.is_none()) {
        bail!(
            "{}: frames.csv has no diameter_mm; calibration needs the true diameter of each frame",
            args.dataset.display()
        );
    }
    let counter = PointCounter::new(dataset.camera.clone(), config.point_count.clone());
    let counts = super::count_frames(&dataset, &counter)?;
    let mut samples = Vec::new();
    let mut true_distances = Vec::new();
    let mut failures = 0;
    for (row, count) in dataset.rows.iter().zip(&counts) {
        match (&count.measurement, row.diameter_mm) {
            (Ok(m), Some(d)) => {
                samples.push(CalibrationSample::new(d * 1e-3, m));
                true_distances.push(dataset.column(row, "true_distance_m").and_then(|t| t.parse().ok()));
            }
            (Err(e), _) => {
                failures += 1;
                tracing::info!("frames.csv line {}: {e}", row.line);
            }
            _ => {}
        }
    }
    println!(
        "{}: {} frames, {} counted, {} failed (median count time {:.3} ms)",
        args.dataset.display(),
        dataset.rows.len(),
        samples.len(),
        failures,
        super::median_ms(&counts)
    );
    let options = CalibrationOptions { distance_gap_m: args.distance_gap_m, ..Default::default() };
    let fit = Calibration::fit(
        &samples,
        config.point_count.sphere_diameter_m,
        config.point_count.correct_inclination,
        options,
    )?;
    let c = &fit.calibration;

    println!("\nFig. 3: per distance, effective width w = slope * points + intercept");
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
    let (mean, std) = mean_std(&fit.residuals_mm);
    let worst = fit.residuals_mm.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    println!("        residuals per frame: mean {mean:+.3} mm, std {std:.3} mm, worst {worst:.3} mm",);
    let measured: Vec<Measured> = samples
        .iter()
        .zip(&fit.residuals_mm)
        .zip(&true_distances)
        .map(|((s, r), t)| Measured {
            true_diameter_mm: s.diameter_m * 1e3,
            distance_m: s.distance_m,
            true_distance_m: *t,
            estimate_mm: s.diameter_m * 1e3 + r,
        })
        .collect();
    println!(
        "\nthe model on its own calibration frames (per frame), mm:\n{}",
        AccuracyTable::new(&measured, args.distance_gap_m)
    );

    c.save(&args.output).with_context(|| format!("writing {}", args.output.display()))?;
    let plots = args.plots.clone().unwrap_or_else(|| args.output.parent().map(PathBuf::from).unwrap_or_default());
    let plots = if plots.as_os_str().is_empty() { PathBuf::from(".") } else { plots };
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let fig3 = plots.join("fig3_diameter_vs_points.png");
    let fig4 = plots.join("fig4_slope_vs_distance.png");
    crate::plots::diameter_vs_points(&fig3, c)?;
    crate::plots::slope_vs_distance(&fig4, c)?;
    println!("\nwrote {}, {}, {}", args.output.display(), fig3.display(), fig4.display());
    Ok(())
}
