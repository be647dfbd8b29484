//! Detections against the ground truth the simulator writes beside each ladder frame.
//!
//! The truth sidecar (`truth` column of `frames.csv`, a TOML file) holds `[[rungs]]` with
//! `diameter_mm`, `end_a_m`, `end_b_m`, `center_m`, `axis` (optical frame, metres),
//! `ends_in_view` and `visible` (at least 150 pixels seen and the axis' middle imaged on the
//! rung itself); other keys are ignored. A candidate **matches** a rung when its centre lies
//! within the rung's radius plus 30 mm of the rung's axis segment and its axis within 10 deg of
//! the rung's; a candidate matching no rung (visible or not) is a distractor reported as a rung.

use std::fmt;
use std::path::Path;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use rung_cylinder::EdgeEstimator;
use rung_rgbd::{Dataset, DepthImage, FrameRow};
use serde::Deserialize;

use crate::{DetectError, Detection, Detector, MountingConfig};

/// Centre within the rung's radius plus this of its axis segment.
const MATCH_DISTANCE_M: f64 = 0.03;
/// Axis within this angle of the rung's.
const MATCH_ANGLE_DEG: f64 = 10.0;

/// One rung of a truth sidecar.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct TruthRung {
    /// The rung's diameter, mm.
    pub diameter_mm: f64,
    /// One end of the rung's axis between the rails' inner faces (optical frame, m).
    pub end_a_m: [f64; 3],
    /// The other end of the axis (optical frame, m).
    pub end_b_m: [f64; 3],
    /// The middle of the axis (optical frame, m).
    pub center_m: [f64; 3],
    /// Unit axis direction (optical frame).
    pub axis: [f64; 3],
    /// Both ends image inside the frame (only such rungs enter the centre error).
    pub ends_in_view: bool,
    /// The rung is to be found: enough pixels of it seen, its axis' middle imaged on the rung
    /// itself and away from the image's top and bottom, its point-count strip in view.
    pub visible: bool,
    /// What the rung is made of (`plastic`, `dark`, `shiny`), when the truth says.
    #[serde(default)]
    pub surface: Option<String>,
    /// Which ladder it belongs to (0 the first, 1 a second beside it), when the truth says.
    #[serde(default)]
    pub ladder: usize,
}

impl TruthRung {
    /// The kind the report counts it under: its surface, and `second ladder` for the second's.
    pub fn kind(&self) -> String {
        let surface = self.surface.as_deref().unwrap_or("plastic");
        if self.ladder > 0 {
            format!("{surface}, second ladder")
        } else {
            surface.to_string()
        }
    }
}

/// A truth sidecar.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct FrameTruth {
    /// The ladder's rungs (indexed by [`FrameOutcome::missed`]).
    pub rungs: Vec<TruthRung>,
    /// The camera's height above the floor (m), when the truth gives it.
    #[serde(default)]
    pub camera_height_m: Option<f64>,
    /// The camera's pitch below the horizontal (deg), when given.
    #[serde(default)]
    pub camera_pitch_down_deg: Option<f64>,
    /// How far the ladder leans from upright (deg), when given.
    #[serde(default)]
    pub lean_deg: Option<f64>,
    /// The distractors in the scene, when given.
    #[serde(default)]
    pub distractors: Vec<TruthDistractor>,
    /// A second ladder stands beside the first.
    #[serde(default)]
    pub second_ladder: bool,
}

/// A distractor of a truth sidecar.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct TruthDistractor {
    /// What it is (`box`, `table`, `cable`, `shelf`, ...).
    pub kind: String,
}

/// What the evaluated frames hold: the report says which scenes its figures cover.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Coverage {
    /// The cameras' heights, min and max (m).
    pub camera_height_m: Option<(f64, f64)>,
    /// The cameras' pitches below the horizontal, min and max (deg).
    pub camera_pitch_down_deg: Option<(f64, f64)>,
    /// Frames whose ladder stands upright, and leaning (with the lean's range, deg).
    pub upright: usize,
    /// Frames whose ladder leans.
    pub leaning: usize,
    /// The leans' range (deg).
    pub lean_deg: Option<(f64, f64)>,
    /// The rungs' diameters, min and max (mm).
    pub rung_diameter_mm: Option<(f64, f64)>,
    /// Frames holding each kind of distractor.
    pub distractors: std::collections::BTreeMap<String, usize>,
    /// Frames with a second ladder beside the first.
    pub second_ladder: usize,
}

fn widen(range: &mut Option<(f64, f64)>, v: f64) {
    *range = Some(range.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))));
}

impl Coverage {
    fn add(&mut self, t: &FrameTruth) {
        if let Some(h) = t.camera_height_m {
            widen(&mut self.camera_height_m, h);
        }
        if let Some(p) = t.camera_pitch_down_deg {
            widen(&mut self.camera_pitch_down_deg, p);
        }
        match t.lean_deg {
            Some(l) if l > 0.0 => {
                self.leaning += 1;
                widen(&mut self.lean_deg, l);
            }
            Some(_) => self.upright += 1,
            None => {}
        }
        for r in &t.rungs {
            widen(&mut self.rung_diameter_mm, r.diameter_mm);
        }
        self.second_ladder += usize::from(t.second_ladder);
        let kinds: std::collections::BTreeSet<&str> = t.distractors.iter().map(|d| d.kind.as_str()).collect();
        for k in kinds {
            *self.distractors.entry(k.to_string()).or_default() += 1;
        }
    }
}

impl fmt::Display for Coverage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let range = |r: Option<(f64, f64)>, digits: usize| {
            r.map_or("not given".to_string(), |(lo, hi)| format!("{lo:.digits$} to {hi:.digits$}"))
        };
        write!(
            f,
            "scenes covered: cameras {} m high, pitched {} deg down; ladders upright {}, leaning {} ({} deg); rungs {} mm",
            range(self.camera_height_m, 2),
            range(self.camera_pitch_down_deg, 1),
            self.upright,
            self.leaning,
            range(self.lean_deg, 1),
            range(self.rung_diameter_mm, 0)
        )?;
        if self.second_ladder > 0 {
            write!(f, "; a second ladder in {} frames", self.second_ladder)?;
        }
        if !self.distractors.is_empty() {
            let kinds: Vec<String> = self.distractors.iter().map(|(k, n)| format!("{k} {n}")).collect();
            write!(f, "; frames with each distractor: {}", kinds.join(", "))?;
        }
        Ok(())
    }
}

/// Reads a truth sidecar.
pub fn read_truth(path: &Path) -> Result<FrameTruth, DetectError> {
    let what = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| DetectError::Truth {
        what: what.clone(),
        message: format!("{e} (the `truth` column names a missing file)"),
    })?;
    toml::from_str(&text).map_err(|e| DetectError::Truth {
        what,
        message: format!("malformed truth: {}", e.message().replace('\n', " ")),
    })
}

/// The camera mounting of `row`: `default` with the row's `camera_pitch_down_deg`,
/// `camera_roll_deg` and `camera_height_m` columns where present and numeric.
pub fn frame_mounting(dataset: &Dataset, row: &FrameRow, default: &MountingConfig) -> MountingConfig {
    let get = |name: &str| dataset.column(row, name).and_then(|t| t.parse::<f64>().ok()).filter(|x| x.is_finite());
    MountingConfig {
        camera_pitch_down_deg: get("camera_pitch_down_deg").unwrap_or(default.camera_pitch_down_deg),
        camera_roll_deg: get("camera_roll_deg").unwrap_or(default.camera_roll_deg),
        camera_height_m: get("camera_height_m").unwrap_or(default.camera_height_m),
    }
}

/// How one frame's detection compares with its truth.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameOutcome {
    /// Rungs of the truth marked visible.
    pub visible_rungs: usize,
    /// Visible rungs that a candidate matches.
    pub found_rungs: usize,
    /// Candidates matching no rung.
    pub false_candidates: usize,
    /// `Some(true)`: the target is a true rung; `None`: no target.
    pub target_true: Option<bool>,
    /// Per found visible rung (against its matching candidate nearest its centre): the angle
    /// between the axes, deg.
    pub axis_errors_deg: Vec<f64>,
    /// Per found visible rung with both ends in view: the distance between the centres, m.
    pub center_errors_m: Vec<f64>,
    /// Per found visible rung: the distance of the candidate's centre from the true axis line, m.
    pub center_off_axis_m: Vec<f64>,
    /// Per found visible rung: the candidate's diameter minus the true one, m.
    pub diameter_errors_m: Vec<f64>,
    /// Indices (into the truth's rungs) of the visible rungs not found.
    pub missed: Vec<usize>,
    /// Per visible rung: its [`TruthRung::kind`], and its diameter error (m) when found.
    pub by_kind: Vec<(String, Option<f64>)>,
}

fn segment_distance(p: &Point3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let s = ((p.coords - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
    (p.coords - (a + ab * s)).norm()
}

fn axis_angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a.dot(b).abs() / (a.norm() * b.norm())).clamp(0.0, 1.0).acos().to_degrees()
}

/// Compares one frame's detection with its truth.
pub fn match_frame(detection: &Detection, truth: &FrameTruth) -> FrameOutcome {
    let matches = |c: &crate::Candidate, r: &TruthRung| {
        let (a, b) = (Vector3::from(r.end_a_m), Vector3::from(r.end_b_m));
        segment_distance(&c.center_m, &a, &b) <= 0.5e-3 * r.diameter_mm + MATCH_DISTANCE_M
            && axis_angle_deg(&c.axis, &Vector3::from(r.axis)) <= MATCH_ANGLE_DEG
    };
    let mut out = FrameOutcome {
        visible_rungs: truth.rungs.iter().filter(|r| r.visible).count(),
        false_candidates: detection.candidates.iter().filter(|c| !truth.rungs.iter().any(|r| matches(c, r))).count(),
        target_true: detection.target_candidate().map(|c| truth.rungs.iter().any(|r| matches(c, r))),
        ..Default::default()
    };
    for (index, r) in truth.rungs.iter().enumerate().filter(|(_, r)| r.visible) {
        let centre = Point3::from(r.center_m);
        let best = detection
            .candidates
            .iter()
            .filter(|c| matches(c, r))
            .min_by(|a, b| (a.center_m - centre).norm().total_cmp(&(b.center_m - centre).norm()));
        let Some(c) = best else {
            out.missed.push(index);
            out.by_kind.push((r.kind(), None));
            continue;
        };
        out.by_kind.push((r.kind(), Some(c.diameter_m - 1e-3 * r.diameter_mm)));
        out.found_rungs += 1;
        let axis = Vector3::from(r.axis).normalize();
        out.axis_errors_deg.push(axis_angle_deg(&c.axis, &axis));
        let offset = c.center_m - centre;
        out.center_off_axis_m.push((offset - axis * offset.dot(&axis)).norm());
        if r.ends_in_view {
            out.center_errors_m.push(offset.norm());
        }
        out.diameter_errors_m.push(c.diameter_m - 1e-3 * r.diameter_mm);
    }
    out
}

/// The figures over a dataset.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DetectionReport {
    /// Frames evaluated.
    pub frames: usize,
    /// Frames whose truth has a visible rung.
    pub frames_with_visible_rung: usize,
    /// Frames (with a visible rung) whose target is a true rung.
    pub target_true_frames: usize,
    /// Visible rungs over all frames.
    pub visible_rungs: usize,
    /// Visible rungs found, over all frames.
    pub found_rungs: usize,
    /// Frames where no candidate is a distractor.
    pub distractor_free_frames: usize,
    /// Candidates matching no rung, over all frames.
    pub false_candidates: usize,
    /// Every frame's [`FrameOutcome::axis_errors_deg`], deg.
    pub axis_errors_deg: Vec<f64>,
    /// Every frame's [`FrameOutcome::center_errors_m`], m.
    pub center_errors_m: Vec<f64>,
    /// Every frame's [`FrameOutcome::center_off_axis_m`], m.
    pub center_off_axis_m: Vec<f64>,
    /// Every frame's [`FrameOutcome::diameter_errors_m`], m.
    pub diameter_errors_m: Vec<f64>,
    /// Detection time per frame (ms), one thread per frame.
    pub detect_ms: Vec<f64>,
    /// `frames.csv` lines of the frames with a distractor reported.
    pub distractor_lines: Vec<u64>,
    /// `frames.csv` lines of the frames with a visible rung whose target is not a true rung.
    pub wrong_target_lines: Vec<u64>,
    /// `(frames.csv line, rung index)` of the visible rungs not found.
    pub missed_rungs: Vec<(u64, usize)>,
    /// The scenes the frames hold.
    pub coverage: Coverage,
    /// Per rung kind ([`TruthRung::kind`]): visible rungs, and the diameter errors (m) of those
    /// found.
    pub by_kind: std::collections::BTreeMap<String, (usize, Vec<f64>)>,
}

/// Mean, 95th percentile and maximum.
fn summary(values: &[f64]) -> (f64, f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let p95 = v[((v.len() as f64 * 0.95).ceil() as usize).clamp(1, v.len()) - 1];
    (v.iter().sum::<f64>() / v.len() as f64, p95, v[v.len() - 1])
}

impl DetectionReport {
    fn add(&mut self, line: u64, o: FrameOutcome, ms: f64) {
        self.frames += 1;
        if o.visible_rungs > 0 {
            self.frames_with_visible_rung += 1;
            self.target_true_frames += usize::from(o.target_true == Some(true));
            if o.target_true != Some(true) {
                self.wrong_target_lines.push(line);
            }
        }
        self.missed_rungs.extend(o.missed.iter().map(|&i| (line, i)));
        for (kind, error) in o.by_kind {
            let entry = self.by_kind.entry(kind).or_default();
            entry.0 += 1;
            entry.1.extend(error);
        }
        if o.false_candidates > 0 {
            self.distractor_lines.push(line);
        }
        self.visible_rungs += o.visible_rungs;
        self.found_rungs += o.found_rungs;
        self.distractor_free_frames += usize::from(o.false_candidates == 0);
        self.false_candidates += o.false_candidates;
        self.axis_errors_deg.extend(o.axis_errors_deg);
        self.center_errors_m.extend(o.center_errors_m);
        self.center_off_axis_m.extend(o.center_off_axis_m);
        self.diameter_errors_m.extend(o.diameter_errors_m);
        self.detect_ms.push(ms);
    }

    /// Share of frames with a visible rung whose target is a true rung.
    pub fn target_precision(&self) -> f64 {
        self.target_true_frames as f64 / self.frames_with_visible_rung.max(1) as f64
    }

    /// Share of visible rungs found.
    pub fn recall(&self) -> f64 {
        self.found_rungs as f64 / self.visible_rungs.max(1) as f64
    }

    /// Share of frames where no distractor is reported as a rung.
    pub fn distractor_free_rate(&self) -> f64 {
        self.distractor_free_frames as f64 / self.frames.max(1) as f64
    }

    /// Mean absolute diameter error (m).
    pub fn diameter_mae_m(&self) -> f64 {
        self.diameter_errors_m.iter().map(|e| e.abs()).sum::<f64>() / self.diameter_errors_m.len().max(1) as f64
    }
}

impl fmt::Display for DetectionReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pct = |x: f64| 100.0 * x;
        writeln!(
            f,
            "target is a true rung:      {:6.2}% ({} of {} frames with a visible rung)",
            pct(self.target_precision()),
            self.target_true_frames,
            self.frames_with_visible_rung
        )?;
        writeln!(
            f,
            "visible rungs found:        {:6.2}% ({} of {})",
            pct(self.recall()),
            self.found_rungs,
            self.visible_rungs
        )?;
        writeln!(
            f,
            "frames without a distractor: {:5.2}% ({} of {}; {} false candidates in all)",
            pct(self.distractor_free_rate()),
            self.distractor_free_frames,
            self.frames,
            self.false_candidates
        )?;
        let within = |values: &[f64], limit: f64| {
            pct(values.iter().filter(|&&v| v <= limit).count() as f64 / values.len().max(1) as f64)
        };
        let (m, p, x) = summary(&self.axis_errors_deg);
        writeln!(
            f,
            "axis error, deg:            mean {m:.2}  p95 {p:.2}  max {x:.2}  within 2 deg {:.1}%  ({} rungs)",
            within(&self.axis_errors_deg, 2.0),
            self.axis_errors_deg.len()
        )?;
        let (m, p, x) = summary(&self.center_errors_m);
        writeln!(
            f,
            "centre error, mm:           mean {:.1}  p95 {:.1}  max {:.1}  within 10 mm {:.1}%  ({} rungs with both ends in view)",
            m * 1e3,
            p * 1e3,
            x * 1e3,
            within(&self.center_errors_m, 0.010),
            self.center_errors_m.len()
        )?;
        let (m, p, x) = summary(&self.center_off_axis_m);
        writeln!(f, "centre off the axis, mm:    mean {:.1}  p95 {:.1}  max {:.1}", m * 1e3, p * 1e3, x * 1e3)?;
        let abs: Vec<f64> = self.diameter_errors_m.iter().map(|e| e.abs()).collect();
        let (_, p, x) = summary(&abs);
        let bias = self.diameter_errors_m.iter().sum::<f64>() / self.diameter_errors_m.len().max(1) as f64;
        writeln!(
            f,
            "diameter error, mm:         MAE {:.2}  bias {:+.2}  p95 |e| {:.2}  max |e| {:.2}",
            self.diameter_mae_m() * 1e3,
            bias * 1e3,
            p * 1e3,
            x * 1e3
        )?;
        let mut t = self.detect_ms.clone();
        t.sort_by(f64::total_cmp);
        let median = if t.is_empty() { f64::NAN } else { t[t.len() / 2] };
        writeln!(f, "detection time per frame:   median {median:.2} ms")?;
        writeln!(f, "{}", self.coverage)?;
        if self.by_kind.len() > 1 {
            writeln!(f, "by rung kind:")?;
            for (kind, (visible, errors)) in &self.by_kind {
                let n = errors.len().max(1) as f64;
                let mae = errors.iter().map(|e| e.abs()).sum::<f64>() / n;
                writeln!(
                    f,
                    "  {kind:<24} found {:6.2}% ({} of {}), diameter MAE {:.2} mm, bias {:+.2} mm",
                    100.0 * errors.len() as f64 / (*visible).max(1) as f64,
                    errors.len(),
                    visible,
                    mae * 1e3,
                    errors.iter().sum::<f64>() / n * 1e3
                )?;
            }
        }
        let lines = |v: &[u64]| v.iter().take(20).map(|l| l.to_string()).collect::<Vec<_>>().join(" ");
        writeln!(f, "frames.csv lines with a distractor reported: {}", lines(&self.distractor_lines))?;
        writeln!(f, "frames.csv lines whose target is not a rung: {}", lines(&self.wrong_target_lines))?;
        let missed: Vec<String> = self.missed_rungs.iter().take(20).map(|(l, i)| format!("{l}:{i}")).collect();
        write!(f, "visible rungs missed (line:rung): {}", missed.join(" "))
    }
}

/// Detects rungs in every frame of `dataset` (frames in parallel) and compares them with the
/// truth sidecars; frames are seen with the mounting of [`frame_mounting`]. With `edges`, each
/// candidate is measured between its outlines in the frame's colour image too
/// ([`Detector::measure_edges`]).
pub fn evaluate(
    dataset: &Dataset,
    detector: &Detector,
    mounting_of: &(dyn Fn(&FrameRow, &DepthImage) -> MountingConfig + Sync),
    edges: Option<&EdgeEstimator>,
) -> Result<DetectionReport, DetectError> {
    let outcomes = dataset
        .rows
        .par_iter()
        .map(|row| {
            let truth_name =
                dataset.column(row, "truth").filter(|t| !t.is_empty()).ok_or_else(|| DetectError::Truth {
                    what: format!("frames.csv line {}", row.line),
                    message: "no `truth` column; --report needs a dataset from `rung simulate --preset ladder`".into(),
                })?;
            let truth = read_truth(&dataset.root.join(truth_name))?;
            let depth = dataset.depth(row)?;
            let color = edges.map(|_| dataset.color(row)).transpose()?;
            let start = Instant::now();
            let mounting = mounting_of(row, &depth);
            let mut detection = detector.detect(&depth, &mounting);
            if let (Some(edges), Some(color), Ok(found)) = (edges, &color, detection.as_mut()) {
                detector.measure_edges(found, color, edges);
            }
            let ms = start.elapsed().as_secs_f64() * 1e3;
            let outcome = match detection {
                Ok(d) => match_frame(&d, &truth),
                Err(DetectError::NoDepth { .. }) => FrameOutcome {
                    visible_rungs: truth.rungs.iter().filter(|r| r.visible).count(),
                    ..Default::default()
                },
                Err(e) => return Err(e),
            };
            Ok((row.line, outcome, ms, truth))
        })
        .collect::<Result<Vec<_>, DetectError>>()?;
    let mut report = DetectionReport::default();
    for (line, o, ms, truth) in outcomes {
        report.add(line, o, ms);
        report.coverage.add(&truth);
    }
    Ok(report)
}
