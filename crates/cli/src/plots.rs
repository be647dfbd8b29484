//! PNG figures of the calibration: the paper's Fig. 3 and Fig. 4.

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, bail};
use plotters::prelude::*;
use rung_cylinder::Calibration;

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers a system TrueType font for plot labels (once per process).
fn register_font() -> anyhow::Result<()> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = match FONT_PATHS.iter().find_map(|p| std::fs::read(p).ok()) {
            Some(bytes) => {
                plotters::style::register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice()))
                    .map_err(|_| {
                        anyhow!("the DejaVu font could not be loaded for plot labels; reinstall fonts-dejavu-core")
                    })
            }
            None => {
                Err(anyhow!("no DejaVuSans.ttf for plot labels; install Debian's fonts-dejavu-core (make deps does)"))
            }
        };
    });
    result
}

fn plot_error<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> anyhow::Error + '_ {
    move |e| anyhow!("{}: cannot draw the plot: {e}", path.display())
}

/// Fig. 3: diameter against number of points, one line per distance.
pub fn diameter_vs_points(path: &Path, c: &Calibration) -> anyhow::Result<()> {
    register_font()?;
    if c.lines.is_empty() {
        bail!("{}: the calibration has no per-distance lines to draw", path.display());
    }
    let err = plot_error(path);
    let max_points = c.lines.iter().flat_map(|l| l.cells.iter().map(|cell| cell[1])).fold(0.0, f64::max) * 1.05;
    let max_d = c.lines.iter().flat_map(|l| l.cells.iter().map(|cell| cell[0])).fold(0.0, f64::max) * 1.15;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Diameter of cylinder vs. number of points (Fig. 3)", ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..max_points, 0.0..max_d)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("points in the sphere")
        .y_desc("diameter [mm]")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()
        .map_err(&err)?;
    for (i, line) in c.lines.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let label = format!("{:.0} mm", line.distance_m * 1e3);
        let x_end = line.cells.iter().map(|cell| cell[1]).fold(0.0, f64::max) * 1.05;
        let y = |n: f64| c.diameter_on_line(line, n) * 1e3;
        chart
            .draw_series(LineSeries::new(
                (1..=50).map(|k| x_end * k as f64 / 50.0).map(|n| (n, y(n))),
                color.stroke_width(2),
            ))
            .map_err(&err)?
            .label(label)
            .legend(move |(x, yy)| PathElement::new(vec![(x, yy), (x + 20, yy)], color.stroke_width(2)));
        chart
            .draw_series(line.cells.iter().map(|cell| Circle::new((cell[1], cell[0]), 4, color.filled())))
            .map_err(&err)?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// Fig. 4: the lines' slope against distance and the fitted quadratic.
pub fn slope_vs_distance(path: &Path, c: &Calibration) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_error(path);
    let q = |z: f64| (c.slope_m_per_point[0] + c.slope_m_per_point[1] * z + c.slope_m_per_point[2] * z * z) * 1e3;
    let (z0, z1) = (c.distance_range_m[0] - 0.1, c.distance_range_m[1] + 0.1);
    let max_slope = c.lines.iter().map(|l| l.slope_m_per_point * 1e3).fold(q(z1), f64::max) * 1.1;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Distance from the sensor vs. inclination of line (Fig. 4)", ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(z0 * 1e3..z1 * 1e3, 0.0..max_slope)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("distance [mm]")
        .y_desc("slope [mm / point]")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.3}"))
        .draw()
        .map_err(&err)?;
    chart
        .draw_series(LineSeries::new(
            (0..=100).map(|k| z0 + (z1 - z0) * k as f64 / 100.0).map(|z| (z * 1e3, q(z))),
            BLUE.stroke_width(2),
        ))
        .map_err(&err)?
        .label("model: quadratic slope, fitted to all frames")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(
            c.lines.iter().map(|l| Circle::new((l.distance_m * 1e3, l.slope_m_per_point * 1e3), 5, RED.filled())),
        )
        .map_err(&err)?
        .label("per-distance line slope")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// The weights of eq. 3 frame by frame over one sequence (the paper's Figs. 7-9).
pub fn weights(path: &Path, sequence: &str, fusion: &rung_cylinder::Fusion) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_error(path);
    let frames = fusion.frames.len() as f64;
    let root = BitMapBackend::new(path, (700, 450)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Weight values, sequence {sequence} (Figs. 7-9)"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.5..frames + 0.5, 0.0..1.05)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("frame")
        .y_desc("weight")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .draw()
        .map_err(&err)?;
    for (which, color, name) in [(0usize, RED, "point count"), (1, BLUE, "image edges")] {
        let points: Vec<(f64, f64)> = fusion
            .frames
            .iter()
            .enumerate()
            .filter_map(|(k, f)| f.running_weights.map(|w| (k as f64 + 1.0, if which == 0 { w.0 } else { w.1 })))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
            .map_err(&err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(&err)?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// A scatter of the trials' final diameter error (mm) against the camera's range to the rung at
/// the start (m): green successes, red failures.
pub fn trial_diameter_errors(path: &Path, outcomes: &[rung_sim::TrialOutcome]) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_error(path);
    let points: Vec<(f64, f64, bool)> = outcomes
        .iter()
        .filter_map(|o| Some((o.target.as_ref()?.start_range_m, o.diameter_error_mm?, o.success)))
        .collect();
    let span = points.iter().map(|p| p.1.abs()).fold(1.0, f64::max) * 1.1;
    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (lo, hi) = if lo.is_finite() { (lo - 0.05, hi + 0.05) } else { (0.0, 2.0) };
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Final diameter error against range at the start", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, -span..span)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("camera to rung at the start (m)")
        .y_desc("estimate - truth (mm)")
        .draw()
        .map_err(&err)?;
    chart
        .draw_series(
            points
                .iter()
                .map(|&(x, y, ok)| Circle::new((x, y), 3, if ok { GREEN.mix(0.6) } else { RED.mix(0.9) }.filled())),
        )
        .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// Bars of the success rate per 6 mm of rung diameter, with the trial count on each.
pub fn trial_success_by_diameter(path: &Path, summary: &rung_sim::TrialSummary) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_error(path);
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Success against rung diameter", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(18.0..48.0, 0.0..105.0)
        .map_err(&err)?;
    chart.configure_mesh().x_desc("rung diameter (mm)").y_desc("success (%)").draw().map_err(&err)?;
    for b in summary.by_diameter.iter().filter(|b| b.trials > 0) {
        let rate = 100.0 * b.successes as f64 / b.trials as f64;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.from_mm + 0.5, 0.0), (b.to_mm - 0.5, rate)],
                BLUE.mix(0.5).filled(),
            )))
            .map_err(&err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{}/{}", b.successes, b.trials),
                (b.from_mm + 1.0, (rate - 8.0).max(2.0)),
                ("sans-serif", 15),
            )))
            .map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// The base paths from above in the ladder's frame (the start at the origin): true paths
/// green (failures red), believed (odometry) paths grey.
pub fn trial_base_paths(path: &Path, outcomes: &[rung_sim::TrialOutcome]) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_error(path);
    let root = BitMapBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let all = outcomes.iter().flat_map(|o| o.base_true.iter().chain(&o.base_odom));
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.1f64, -0.1f64, 0.1f64);
    for p in all {
        (x0, x1, y0, y1) = (x0.min(p[0]), x1.max(p[0]), y0.min(p[1]), y1.max(p[1]));
    }
    let pad = 0.05;
    let mut chart = ChartBuilder::on(&root)
        .caption("Base paths from above (odom = start; x toward the ladder)", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))
        .map_err(&err)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(&err)?;
    for o in outcomes.iter().take(300) {
        chart.draw_series(LineSeries::new(o.base_odom.iter().map(|p| (p[0], p[1])), BLACK.mix(0.15))).map_err(&err)?;
        let colour = if o.success { GREEN.mix(0.5) } else { RED.mix(0.9) };
        chart.draw_series(LineSeries::new(o.base_true.iter().map(|p| (p[0], p[1])), colour)).map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// A sensitivity sweep of one fault group: success (with its 95 % interval) against the
/// fault's size, with the robot's answers (blue) and without (red), and the 99 % line.
pub fn sweep(path: &Path, group: &str, points: &[&crate::commands::trials_sweep::SweepPoint]) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_error(path);
    let top = points.iter().map(|p| p.scale).fold(1.0, f64::max);
    let low = points.iter().map(|p| 100.0 * p.success_interval_95.0).fold(90.0, f64::min).floor();
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Success against the {group} faults' size"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.05..top + 0.05, low..100.5)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("size (x the realistic size)")
        .y_desc("success (%), 95 % interval")
        .draw()
        .map_err(&err)?;
    chart.draw_series(LineSeries::new([(0.0, 99.0), (top, 99.0)], BLACK.mix(0.4))).map_err(&err)?;
    for (answers, colour, label) in [(true, BLUE, "answers on"), (false, RED, "answers off")] {
        let mut series: Vec<_> = points.iter().filter(|p| p.answers == answers).collect();
        series.sort_by(|a, b| a.scale.total_cmp(&b.scale));
        let shift = if answers { -0.01 } else { 0.01 };
        let rate =
            |p: &&&crate::commands::trials_sweep::SweepPoint| 100.0 * p.successes as f64 / p.trials.max(1) as f64;
        chart
            .draw_series(LineSeries::new(series.iter().map(|p| (p.scale + shift, rate(p))), colour.stroke_width(2)))
            .map_err(&err)?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart
            .draw_series(series.iter().map(|p| {
                let (lo, hi) = p.success_interval_95;
                PathElement::new([(p.scale + shift, 100.0 * lo), (p.scale + shift, 100.0 * hi)], colour.stroke_width(1))
            }))
            .map_err(&err)?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}
