//! `rung estimate DIR [--calibration FILE] [--method point|edge|fused] [-o results.csv]`: a
//! diameter per frame and per sequence, and the paper's accuracy table when the folder knows
//! the truth. `rung estimate --bag PATH --pixel U,V` replays a rosbag2 recording instead, fused
//! in windows of the estimator's `window_frames`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use rung_cylinder::{
    AccuracyTable, DiameterEstimator, DiameterModel, EdgeEstimator, IntrinsicsModel, Measured, Method, PointCounter,
    WindowEstimate, WindowFrame,
};
use rung_rgbd::Dataset;

use super::input::{parse_pixel, BagArgs, Input};

/// Columns `rung estimate` appends to the input's.
const OUTPUT_COLUMNS: [&str; 12] = [
    "distance_m",
    "points",
    "point_mm",
    "edge_mm",
    "weight_point",
    "weight_edge",
    "estimate_mm",
    "sequence_mm",
    "axis_image_deg",
    "axis_toward_deg",
    "failure",
    "sequence_failure",
];

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    /// The point count in the sphere (§IV-A).
    Point,
    /// The image edges (§IV-B), seeded by the point count.
    Edge,
    /// Both, weighted by their variances over each sequence (§IV-C, eq. 3).
    Fused,
}

#[derive(clap::Args)]
pub struct EstimateArgs {
    /// Dataset folder (camera.yaml + frames.csv + PNGs); or give --bag.
    #[arg(required_unless_present = "bag", conflicts_with = "bag")]
    pub dataset: Option<PathBuf>,
    #[command(flatten)]
    pub bag: BagArgs,
    /// With --bag: the rung's representative pixel U,V (column, row) in every frame.
    #[arg(long, value_parser = parse_pixel, requires = "bag", value_name = "U,V")]
    pub pixel: Option<(f64, f64)>,
    /// A calibration from `rung calibrate`; without one, the camera model alone is used.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Which estimate: point, edge or fused.
    #[arg(long, value_enum, default_value = "fused")]
    pub method: MethodArg,
    /// Write one row per input frame: its columns, then distance_m (sphere centre depth), points,
    /// point_mm and edge_mm (each method on this frame), weight_point and weight_edge (eq. 3's
    /// weights with the sequence's frames up to this one), estimate_mm (this frame's estimate
    /// by the method, fused with its sequence's weights), sequence_mm (the sequence's estimate
    /// from all its frames), axis_image_deg and axis_toward_deg (the PCA axis), failure and
    /// sequence_failure (why there is no estimate).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Draw the weights of each sequence frame by frame (the paper's Figs. 7-9) as PNGs here.
    #[arg(long)]
    pub plot_weights: Option<PathBuf>,
    /// Estimator settings (default: config/estimator.toml, else built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sequences whose depths differ by less than this are one distance in the table, m.
    #[arg(long, default_value_t = 0.06)]
    pub distance_gap_m: f64,
}

pub fn run(args: EstimateArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let mut config = super::estimator_config(args.config.as_deref())?;
    let input = match (&args.dataset, &args.bag.bag) {
        (_, Some(bag)) => {
            let pixel =
                args.pixel.context("--bag needs --pixel U,V: the rung's representative pixel in every frame")?;
            Input::bag(&args.bag, bag, Some(pixel), config.fusion.window_frames)?
        }
        (Some(folder), None) => Input::folder(folder)?,
        (None, None) => anyhow::bail!("give a dataset folder or --bag PATH"),
    };
    let dataset = &input.dataset;
    let model = super::diameter_model(args.calibration.as_deref(), &mut config)?;
    let method = match args.method {
        MethodArg::Point => Method::Point,
        MethodArg::Edge => Method::Edge,
        MethodArg::Fused => Method::Fused,
    };
    let estimator = DiameterEstimator {
        counter: PointCounter::new(dataset.camera.clone(), config.point_count.clone()).with_geometry(config.projector),
        model,
        edges: EdgeEstimator::new(&dataset.camera, config.edge.clone()),
        fusion: config.fusion.clone(),
        method,
    };

    let sequences = dataset.sequences();
    let bar = crate::progress::bar(dataset.rows.len(), "estimating");
    let windows = sequences
        .par_iter()
        .map(|rows| {
            let depths = rows.iter().map(|&i| input.depth(i)).collect::<anyhow::Result<Vec<_>>>()?;
            let colors = match method {
                Method::Point => None,
                _ => Some(rows.iter().map(|&i| input.color(i)).collect::<anyhow::Result<Vec<_>>>()?),
            };
            let frames: Vec<WindowFrame> = rows
                .iter()
                .enumerate()
                .map(|(k, &i)| WindowFrame {
                    depth: &depths[k],
                    color: colors.as_ref().map(|c| &*c[k]),
                    u: dataset.rows[i].u,
                    v: dataset.rows[i].v,
                })
                .collect();
            let start = Instant::now();
            let window = estimator.estimate_window(&frames);
            bar.inc(rows.len() as u64);
            Ok((window, start.elapsed().as_secs_f64() / rows.len() as f64))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();

    let mut measured = Vec::new();
    for (rows, (window, _)) in sequences.iter().zip(&windows) {
        let (Ok(fusion), Some(truth)) = (&window.fusion, dataset.rows[rows[0]].diameter_mm) else { continue };
        let distances: Vec<f64> =
            window.frames.iter().filter_map(|f| f.measurement.as_ref().ok().map(|m| m.distance_m)).collect();
        let distance_m =
            if distances.is_empty() { f64::NAN } else { distances.iter().sum::<f64>() / distances.len() as f64 };
        let true_distance_m = dataset.column(&dataset.rows[rows[0]], "true_distance_m").and_then(|t| t.parse().ok());
        measured.push(Measured {
            true_diameter_mm: truth,
            distance_m: true_distance_m.filter(|_| distance_m.is_nan()).unwrap_or(distance_m),
            true_distance_m,
            estimate_mm: fusion.diameter_m * 1e3,
        });
    }

    if let Some(path) = &args.output {
        write_results(path, dataset, &sequences, &windows)?;
    }
    if let Some(dir) = &args.plot_weights {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (rows, (window, _)) in sequences.iter().zip(&windows) {
            if let Ok(fusion) = &window.fusion {
                let name = dataset.rows[rows[0]]
                    .sequence
                    .clone()
                    .unwrap_or_else(|| format!("line{}", dataset.rows[rows[0]].line));
                crate::plots::weights(&dir.join(format!("weights_{}.png", sanitize(&name))), &name, fusion)?;
            }
        }
    }

    let frames = dataset.rows.len();
    let point_failed = windows.iter().flat_map(|(w, _)| &w.frames).filter(|f| f.point_m.is_none()).count();
    let edge_failed =
        windows.iter().flat_map(|(w, _)| &w.frames).filter(|f| f.edge.as_ref().is_some_and(|e| e.is_err())).count();
    let sequence_failed = windows.iter().filter(|(w, _)| w.fusion.is_err()).count();
    let mut times: Vec<f64> = windows.iter().map(|(_, t)| t * 1e3).collect();
    times.sort_by(f64::total_cmp);
    println!(
        "{}: {frames} frames in {} sequences, method {}, model {}; {point_failed} point-count failures, {edge_failed} edge failures, {sequence_failed} sequences without an estimate; median estimate time {:.3} ms per frame, total {:.1} s",
        input.label,
        sequences.len(),
        method_name(method),
        estimator.model.name(),
        rung_cylinder::median(&times),
        started.elapsed().as_secs_f64()
    );
    if let Some((row, reason)) = first_failure(&sequences, &windows) {
        println!("first failure: {}: {reason}", input.locate(row));
    }
    if input.is_bag() {
        for (rows, (window, _)) in sequences.iter().zip(&windows) {
            println!("{}", describe_window(&input, rows, window, method));
        }
    }
    if !measured.is_empty() {
        let table = AccuracyTable::new(&measured, args.distance_gap_m);
        println!(
            "\n{} diameter per true diameter and distance ({} measurements), mm:\n{table}",
            method_name(method),
            measured.len()
        );
    }
    if let (DiameterModel::Intrinsics(model), false) = (&estimator.model, method == Method::Edge) {
        print_intrinsics_uncertainty(model, &sequences, &windows, dataset, args.distance_gap_m);
    }
    Ok(())
}

/// The intrinsics-only model's sensor-loss terms with their uncertainties, and how far they move
/// the point-count estimates: per true diameter and distance (when the folder knows them), else
/// over all frames.
fn print_intrinsics_uncertainty(
    model: &IntrinsicsModel,
    sequences: &[Vec<usize>],
    windows: &[(WindowEstimate, f64)],
    dataset: &Dataset,
    distance_gap_m: f64,
) {
    let l = &model.losses;
    println!(
        "\nintrinsics-only model, sensor-loss terms (config [intrinsics]): depth noise {:.1} +- {:.1} mm at 1 m, grazing cutoff {:.0} +- {:.0} deg, silhouette loss {:.2} +- {:.2} px",
        l.depth_noise_at_1m_m * 1e3,
        l.depth_noise_at_1m_uncertainty_m * 1e3,
        l.grazing_cutoff_deg,
        l.grazing_cutoff_uncertainty_deg,
        l.silhouette_loss_px,
        l.silhouette_loss_uncertainty_px
    );
    // (true diameter, distance, uncertainty) of each frame's point count.
    let mut rows = Vec::new();
    for (rs, (window, _)) in sequences.iter().zip(windows) {
        for (&i, frame) in rs.iter().zip(&window.frames) {
            if let Ok(m) = &frame.measurement {
                let s = model.diameter_uncertainty_m(m.equivalent_points, m.distance_m, m.focal_px.0, m.focal_px.1);
                rows.push((dataset.rows[i].diameter_mm, m.distance_m, s * 1e3));
            }
        }
    }
    if rows.is_empty() {
        return;
    }
    let all: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let worst = all.iter().cloned().fold(0.0, f64::max);
    println!(
        "their uncertainty moves a frame's point-count diameter by +-{:.2} mm (median), up to +-{worst:.2} mm",
        rung_cylinder::median(&all)
    );
    if rows.iter().all(|r| r.0.is_some()) {
        let depths: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let labels = rung_cylinder::group_by_gaps(&depths, distance_gap_m);
        let groups = labels.iter().max().map_or(0, |m| m + 1);
        let mut diameters: Vec<f64> = rows.iter().filter_map(|r| r.0).collect();
        diameters.sort_by(f64::total_cmp);
        diameters.dedup();
        let zs: Vec<f64> = (0..groups)
            .map(|g| {
                let v: Vec<f64> = rows.iter().zip(&labels).filter(|(_, &l)| l == g).map(|(r, _)| r.1).collect();
                v.iter().sum::<f64>() / v.len() as f64
            })
            .collect();
        print!("{:>13}", "uncertainty");
        for z in &zs {
            print!(" | {:>8}", format!("{:.2} m", z));
        }
        println!();
        for d in diameters {
            print!("{:>10.1} mm", d);
            for g in 0..groups {
                let v: Vec<f64> =
                    rows.iter().zip(&labels).filter(|(r, &l)| l == g && r.0 == Some(d)).map(|(r, _)| r.2).collect();
                match v.is_empty() {
                    true => print!(" | {:>8}", "-"),
                    false => print!(" | {:>8}", format!("+-{:.2}", rung_cylinder::median(&v))),
                }
            }
            println!();
        }
    }
}

fn method_name(method: Method) -> &'static str {
    match method {
        Method::Point => "point",
        Method::Edge => "edge",
        Method::Fused => "fused",
    }
}

fn sanitize(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// One window's fused estimate (or why there is none), one line.
fn describe_window(input: &Input, rows: &[usize], window: &WindowEstimate, method: Method) -> String {
    let first = &input.dataset.rows[rows[0]];
    let name = first.sequence.clone().unwrap_or_default();
    let span = format!("frames {}-{}", rows[0], rows[rows.len() - 1]);
    match &window.fusion {
        Ok(f) => {
            let stats = |s: Option<&rung_cylinder::MethodStats>| {
                s.map_or("none".to_string(), |s| {
                    format!("{:.2} ± {:.2} mm over {} frames", s.mean_m * 1e3, s.std_m * 1e3, s.frames)
                })
            };
            format!(
                "{name} ({span}): {} diameter {:.2} mm (point {}, edge {}, weights {:.2} point / {:.2} edge)",
                method_name(method),
                f.diameter_m * 1e3,
                stats(f.point.as_ref()),
                stats(f.edge.as_ref()),
                f.weight_point,
                f.weight_edge
            )
        }
        Err(e) => format!("{name} ({span}): no estimate: {e}"),
    }
}

/// The first frame (row index) without a point-count or edge estimate, and why.
fn first_failure(sequences: &[Vec<usize>], windows: &[(WindowEstimate, f64)]) -> Option<(usize, String)> {
    sequences.iter().zip(windows).find_map(|(rows, (w, _))| {
        rows.iter().zip(&w.frames).find_map(|(&i, f)| {
            let reason = match (&f.measurement, &f.edge) {
                (Err(e), _) => e.to_string(),
                (_, Some(Err(e))) => e.to_string(),
                _ => return None,
            };
            Some((i, reason))
        })
    })
}

fn write_results(
    path: &Path,
    dataset: &Dataset,
    sequences: &[Vec<usize>],
    windows: &[(WindowEstimate, f64)],
) -> anyhow::Result<()> {
    let mut records = vec![Vec::new(); dataset.rows.len()];
    let number = |x: Option<f64>, digits: usize| x.map_or(String::new(), |x| format!("{x:.digits$}"));
    for (rows, (window, _)) in sequences.iter().zip(windows) {
        let fusion = window.fusion.as_ref().ok();
        for (k, (&i, frame)) in rows.iter().zip(&window.frames).enumerate() {
            let m = frame.measurement.as_ref().ok();
            let edge_m = frame.edge.as_ref().and_then(|e| e.as_ref().ok()).map(|e| e.diameter_m);
            let point_m = frame.point_m.filter(|_| frame.verdict == rung_cylinder::PointVerdict::Valid);
            let running = fusion.and_then(|f| f.frames[k].running_weights);
            // This frame's values under the sequence's weights: the other method alone where one failed.
            let estimate_m = fusion.and_then(|f| match (point_m, edge_m) {
                (Some(p), Some(e)) if f.weight_point > 0.0 && f.weight_edge > 0.0 => {
                    Some(f.weight_point * p + f.weight_edge * e)
                }
                (Some(p), _) if f.weight_point > 0.0 => Some(p),
                (_, Some(e)) if f.weight_edge > 0.0 => Some(e),
                _ => None,
            });
            let axis = m.and_then(|m| m.axis.map(|a| (a.image_angle().to_degrees(), m.inclination().to_degrees())));
            let mut failure = Vec::new();
            if let Err(e) = &frame.measurement {
                failure.push(format!("point count: {e}"));
            } else if frame.verdict != rung_cylinder::PointVerdict::Valid {
                failure.push(format!("point count: {:?} (depth failed in part)", frame.verdict));
            }
            if let Some(Err(e)) = &frame.edge {
                failure.push(format!("edge: {e}"));
            }
            let record = &mut records[i];
            record.extend(dataset.rows[i].fields.iter().cloned());
            record.push(number(m.map(|m| m.distance_m), 4));
            record.push(m.map_or(String::new(), |m| m.points.to_string()));
            record.push(number(frame.point_m.map(|d| d * 1e3), 3));
            record.push(number(edge_m.map(|d| d * 1e3), 3));
            record.push(number(running.map(|w| w.0), 4));
            record.push(number(running.map(|w| w.1), 4));
            record.push(number(estimate_m.map(|d| d * 1e3), 3));
            record.push(number(fusion.map(|f| f.diameter_m * 1e3), 3));
            record.push(number(axis.map(|a| a.0), 2));
            record.push(number(axis.map(|a| a.1), 2));
            record.push(failure.join("; "));
            record.push(window.fusion.as_ref().err().map(|e| e.to_string()).unwrap_or_default());
        }
    }
    let mut writer = csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    let headers: Vec<String> = dataset
        .headers
        .iter()
        .map(|h| if OUTPUT_COLUMNS.contains(&h.as_str()) { format!("{h}_input") } else { h.clone() })
        .chain(OUTPUT_COLUMNS.iter().map(|s| s.to_string()))
        .collect();
    writer.write_record(&headers)?;
    for record in records {
        writer.write_record(&record)?;
    }
    writer.flush().with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
