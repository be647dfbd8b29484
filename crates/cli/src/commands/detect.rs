//! `rung detect DIR [--report]`: the rungs found in each frame of a dataset folder (printed, and
//! drawn over the colour image as `<stem>_detect.png`), and with `--report` the figures of
//! issue 5 against the simulator's truth. `rung detect --bag PATH` detects in the frames of a
//! rosbag2 recording instead.

use std::path::{Path, PathBuf};

use anyhow::Context;
use rayon::prelude::*;
use rung_cylinder::EdgeEstimator;
use rung_detect::{
    evaluate, frame_mounting, CellVerdict, Detection, DetectionConfig, Detector, MountingConfig, TargetRule,
};
use rung_rgbd::{CameraModel, ColorImage, Dataset, DepthImage, FrameRow};

use super::input::{BagArgs, Input};

#[derive(clap::Args)]
pub struct DetectArgs {
    /// Dataset folder (camera.yaml + frames.csv + PNGs); u,v are not used. Or give --bag.
    #[arg(required_unless_present = "bag", conflicts_with = "bag")]
    pub dataset: Option<PathBuf>,
    #[command(flatten)]
    pub bag: BagArgs,
    /// Detection settings (default: config/detection.toml, else built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Estimator settings for the point count (default: config/estimator.toml, else defaults).
    #[arg(long)]
    pub estimator_config: Option<PathBuf>,
    /// A calibration from `rung calibrate`; without one, the camera model alone gives diameters.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// How the target is chosen: most-points (the paper) or nearest-height.
    #[arg(long)]
    pub target: Option<TargetRule>,
    /// With --target nearest-height: the height above the floor to aim for, m.
    #[arg(long)]
    pub height_m: Option<f64>,
    /// Folder for the overlay PNGs (default: DIR/detections; with --bag, ./detections).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write no overlays.
    #[arg(long)]
    pub no_overlay: bool,
    /// Compare with the truth sidecars of `rung simulate --preset ladder` and print the figures
    /// (target precision, recall of visible rungs, distractor-free frames, axis, centre and
    /// diameter errors) instead of the candidates.
    #[arg(long, conflicts_with = "bag")]
    pub report: bool,
    /// Also print every cell that has a foreground: its pixels, nearest depth, points, tilt,
    /// elongation, thickness and verdict.
    #[arg(long)]
    pub cells: bool,
    /// A frame whose frames.csv row gives no mounting (camera_pitch_down_deg, camera_roll_deg,
    /// camera_height_m) is detected under the mounting its own depth shows (walls, floor and
    /// rungs), from the detection config's mounting, which the camera may be this far from
    /// (deg). 0: take the config's mounting as it is.
    #[arg(long, default_value_t = 20.0)]
    pub mounting_prior_deg: f64,
    /// ... and this far in roll (deg, at most --mounting-prior-deg): a camera is aimed by
    /// pitching it, and levelled in roll by eye or with a bubble.
    #[arg(long, default_value_t = 5.0)]
    pub mounting_roll_prior_deg: f64,
}

/// The columns of a frame's true mounting in frames.csv.
const MOUNTING_COLUMNS: [&str; 3] = ["camera_pitch_down_deg", "camera_roll_deg", "camera_height_m"];

/// The mounting of each frame: frames.csv's when its row gives it, else the one its depth
/// shows (or the config's with `--mounting-prior-deg 0`).
fn frame_mountings<'a>(
    dataset: &'a Dataset,
    detector: &'a Detector,
    prior_deg: f64,
    roll_prior_deg: f64,
) -> impl Fn(&FrameRow, &DepthImage) -> MountingConfig + Sync + 'a {
    let mut settings = rung_hook::HookConfig::default().mounting;
    settings.prior_deg = prior_deg.max(1e-3);
    settings.roll_prior_deg = Some(roll_prior_deg.clamp(1e-3, settings.prior_deg));
    // A folder of frames has no robot on a floor: its mounting is the camera's against gravity.
    settings.floor_slope_deg = 0.0;
    settings.class_tolerance_deg = (1.5 * prior_deg).clamp(settings.class_tolerance_deg, 40.0);
    move |row, depth| {
        let given = MOUNTING_COLUMNS.iter().all(|c| dataset.column(row, c).is_some_and(|t| !t.trim().is_empty()));
        if given || prior_deg <= 0.0 {
            frame_mounting(dataset, row, &detector.config.mounting)
        } else {
            rung_hook::mounting_from_scene(depth, detector, &detector.config.mounting, &settings)
        }
    }
}

pub(crate) fn detection_config(path: Option<&Path>) -> anyhow::Result<DetectionConfig> {
    super::config_or_default(path, "config/detection.toml", |p| Ok(DetectionConfig::load(p)?), DetectionConfig::default)
}

pub fn run(args: DetectArgs) -> anyhow::Result<()> {
    let mut config = detection_config(args.config.as_deref())?;
    let input = match (&args.dataset, &args.bag.bag) {
        (_, Some(bag)) => Input::bag(&args.bag, bag, None, 1)?,
        (Some(folder), None) => Input::folder(folder)?,
        (None, None) => anyhow::bail!("give a dataset folder or --bag PATH"),
    };
    let dataset = &input.dataset;
    if let Some(rule) = args.target {
        config.target.rule = rule;
    }
    if let Some(h) = args.height_m {
        config.target.height_m = h;
    }
    let mut estimator = super::estimator_config(args.estimator_config.as_deref())?;
    let model = super::diameter_model(args.calibration.as_deref(), &mut estimator)?;
    let detector = Detector::new(dataset.camera.clone(), config, estimator.point_count.clone(), model)?;
    if !(args.mounting_prior_deg.is_finite() && (0.0..=45.0).contains(&args.mounting_prior_deg)) {
        anyhow::bail!("--mounting-prior-deg {}: give 0 to 45 deg", args.mounting_prior_deg);
    }
    if !(args.mounting_roll_prior_deg.is_finite() && (0.0..=45.0).contains(&args.mounting_roll_prior_deg)) {
        anyhow::bail!("--mounting-roll-prior-deg {}: give 0 to 45 deg", args.mounting_roll_prior_deg);
    }
    let mounting_of = frame_mountings(dataset, &detector, args.mounting_prior_deg, args.mounting_roll_prior_deg);
    // The colour image's outlines measure the rungs whose point count falls short of them.
    let edges = EdgeEstimator::new(&dataset.camera, estimator.edge.clone());
    let outlines = (detector.config.rung.count_short_px > 0.0).then_some(&edges);
    if args.report {
        let report = evaluate(dataset, &detector, &mounting_of, outlines)
            .with_context(|| format!("evaluating {}", input.label))?;
        println!(
            "{}: {} frames, diameters {}{}, target rule {:?}",
            input.label,
            report.frames,
            detector.model.name(),
            outlines.map_or(String::new(), |_| format!(
                " (the colour image's outlines where the point count is more than {} px short of them)",
                detector.config.rung.count_short_px
            )),
            detector.config.target.rule
        );
        println!("{report}");
        return Ok(());
    }
    let out_dir = match (&args.output, &args.dataset) {
        (Some(dir), _) => dir.clone(),
        (None, Some(folder)) if !input.is_bag() => folder.join("detections"),
        _ => PathBuf::from("detections"),
    };
    if !args.no_overlay {
        std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    }
    let bar = crate::progress::bar(dataset.rows.len(), "detecting");
    let lines = (0..dataset.rows.len())
        .into_par_iter()
        .map(|i| {
            let row = &dataset.rows[i];
            let depth = input.depth(i)?;
            let mounting = mounting_of(row, &depth);
            let name = input.name(i);
            let text = match detector.detect(&depth, &mounting) {
                Ok(mut found) => {
                    let color = if outlines.is_some() || !args.no_overlay {
                        Some(input.color(i).context(
                            "the colour image draws the overlay and measures the rungs' outlines (`--no-overlay` and `[rung] count_short_px = 0` go without it)",
                        )?)
                    } else {
                        None
                    };
                    if let (Some(edges), Some(color)) = (outlines, &color) {
                        detector.measure_edges(&mut found, color, edges);
                    }
                    if let Some(color) = color.filter(|_| !args.no_overlay) {
                        let stem =
                            Path::new(&name).file_stem().map_or("frame".into(), |s| s.to_string_lossy().to_string());
                        let path = out_dir.join(format!("{stem}_detect.png"));
                        overlay(&detector.camera, &color, &found).write_png(&path)?;
                    }
                    describe(&name, &found, args.cells)
                }
                Err(e) => format!("{name}: {e}"),
            };
            bar.inc(1);
            Ok(text)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    for line in lines {
        println!("{line}");
    }
    if !args.no_overlay {
        println!("overlays in {}", out_dir.display());
    }
    Ok(())
}

fn describe(name: &str, found: &Detection, cells: bool) -> String {
    let kept = found.cells.iter().filter(|c| c.verdict == CellVerdict::Kept).count();
    let mut text = format!("{name}: {} candidate(s), {kept} kept cell(s)", found.candidates.len());
    match &found.target {
        Some(t) => text += &format!(", target #{} ({})", t.index, t.reason),
        None => text += ", no target",
    }
    for (i, c) in found.candidates.iter().enumerate() {
        text += &format!(
            "\n  #{i} centre ({:+.3}, {:+.3}, {:.3}) m, axis ({:+.3}, {:+.3}, {:+.3}), {:.0} mm long, {} points, pixel ({:.1}, {:.1}), diameter {:.1} mm (point count {:.1}, outlines {}), {:.2} m high",
            c.center_m.x, c.center_m.y, c.center_m.z, c.axis.x, c.axis.y, c.axis.z, c.extent_m * 1e3, c.points,
            c.pixel.0, c.pixel.1, c.diameter_m * 1e3, c.point_diameter_m * 1e3,
            c.edge_diameter_m.map_or("not found".to_string(), |d| format!("{:.1}", d * 1e3)), c.height_m
        );
    }
    for cell in found.cells.iter().filter(|c| cells && c.verdict != CellVerdict::Empty) {
        text += &format!(
            "\n  cell u {}-{} v {}-{}: nearest {:.3} m, {} points, {} behind, tilt {:.1} deg, elongation {:.2}, thickness {:.0} mm: {:?}",
            cell.u0, cell.u1, cell.v0, cell.v1, cell.nearest_m, cell.moments.count, cell.gap_points,
            cell.tilt_rad.to_degrees(), cell.elongation, cell.thickness_m * 1e3, cell.verdict
        );
    }
    for r in &found.rejected {
        text += &format!(
            "\n  rejected cluster at ({:+.3}, {:+.3}, {:.3}) m, {} points: {}",
            r.centroid_m.x, r.centroid_m.y, r.centroid_m.z, r.points, r.reason
        );
    }
    text
}

const PALETTE: [[u8; 3]; 6] =
    [[60, 200, 255], [255, 200, 40], [200, 80, 255], [80, 255, 120], [255, 120, 200], [160, 255, 255]];

/// The colour image, darkened, with the kept cells outlined (grey; tinted by their cluster's
/// colour), each candidate's axis, and the target in red with its diameter in millimetres.
pub(crate) fn overlay(camera: &CameraModel, color: &ColorImage, found: &Detection) -> ColorImage {
    let mut img = color.clone();
    img.data.iter_mut().for_each(|b| *b = (*b as u16 * 3 / 5) as u8);
    for (cell, cluster) in found.cells.iter().zip(&found.cell_cluster) {
        if cell.verdict != CellVerdict::Kept {
            continue;
        }
        let rgb = cluster.map_or([150, 150, 150], |k| PALETTE[k % PALETTE.len()]);
        for u in cell.u0..=cell.u1 {
            img.set(u, cell.v0, rgb);
            img.set(u, cell.v1, rgb);
        }
        for v in cell.v0..=cell.v1 {
            img.set(cell.u0, v, rgb);
            img.set(cell.u1, v, rgb);
        }
    }
    let target = found.target.as_ref().map(|t| t.index);
    for (i, c) in found.candidates.iter().enumerate() {
        let rgb = if Some(i) == target { [255, 40, 40] } else { PALETTE[i % PALETTE.len()] };
        let half = c.axis.as_ref() * (0.5 * c.extent_m);
        if let (Some(a), Some(b)) = (camera.project(&(c.center_m - half)), camera.project(&(c.center_m + half))) {
            line(&mut img, a, b, rgb, if Some(i) == target { 2 } else { 1 });
        }
        let (u, v) = c.pixel;
        line(&mut img, (u - 6.0, v), (u + 6.0, v), rgb, 1);
        line(&mut img, (u, v - 6.0), (u, v + 6.0), rgb, 1);
        if Some(i) == target {
            let label = format!("{:.1}mm", c.diameter_m * 1e3);
            text(&mut img, (u + 8.0) as i64, (v - 20.0) as i64, &label, rgb, 3);
        }
    }
    img
}

fn put(img: &mut ColorImage, u: i64, v: i64, rgb: [u8; 3]) {
    if u >= 0 && v >= 0 && (u as u32) < img.width && (v as u32) < img.height {
        img.set(u as u32, v as u32, rgb);
    }
}

pub(crate) fn line(img: &mut ColorImage, a: (f64, f64), b: (f64, f64), rgb: [u8; 3], thickness: i64) {
    let steps = (b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil().clamp(1.0, 4000.0) as usize;
    for k in 0..=steps {
        let s = k as f64 / steps as f64;
        let (u, v) = ((a.0 + (b.0 - a.0) * s).round() as i64, (a.1 + (b.1 - a.1) * s).round() as i64);
        for d in 0..thickness {
            put(img, u, v + d, rgb);
        }
    }
}

/// Digits, '.', 'm' and '-' in a 3x5 bitmap font, each pixel drawn `scale` x `scale`.
fn text(img: &mut ColorImage, u: i64, v: i64, s: &str, rgb: [u8; 3], scale: i64) {
    let glyph = |c: char| -> [u8; 5] {
        match c {
            '0' => [7, 5, 5, 5, 7],
            '1' => [2, 6, 2, 2, 7],
            '2' => [7, 1, 7, 4, 7],
            '3' => [7, 1, 7, 1, 7],
            '4' => [5, 5, 7, 1, 1],
            '5' => [7, 4, 7, 1, 7],
            '6' => [7, 4, 7, 5, 7],
            '7' => [7, 1, 1, 1, 1],
            '8' => [7, 5, 7, 5, 7],
            '9' => [7, 5, 7, 1, 7],
            '.' => [0, 0, 0, 0, 2],
            'm' => [0, 0, 7, 7, 5],
            '-' => [0, 0, 7, 0, 0],
            _ => [0; 5],
        }
    };
    for (i, c) in s.chars().enumerate() {
        let rows = glyph(c);
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(img, u + (i as i64 * 4 + col) * scale + dx, v + r as i64 * scale + dy, rgb);
                        }
                    }
                }
            }
        }
    }
}
