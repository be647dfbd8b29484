//! What many trials add up to: the success rate with its 95 % interval, the failures by reason
//! (each with the seeds that reproduce it), the estimate's errors, success per rung diameter
//! and the time per stage.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::{FailureReason, StageTimes, TrialOutcome};

/// Mean, standard deviation, mean absolute value and 95th percentile of the absolute value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Values summed up.
    pub count: usize,
    /// Their mean.
    pub mean: f64,
    /// Their sample standard deviation.
    pub std: f64,
    /// The mean of their absolute values.
    pub mean_abs: f64,
    /// The 95th percentile of their absolute values.
    pub p95_abs: f64,
}

impl ErrorStats {
    /// The statistics of `values` (all zero for none).
    ///
    /// ```
    /// let s = rung_sim::ErrorStats::of(&[1.0, -1.0, 3.0]);
    /// assert_eq!((s.count, s.mean, s.std), (3, 1.0, 2.0));
    /// assert!((s.mean_abs - 5.0 / 3.0).abs() < 1e-12 && s.p95_abs == 3.0);
    /// ```
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self::default();
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = if n > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64 } else { 0.0 };
        let mut abs: Vec<f64> = values.iter().map(|v| v.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let p95 = abs[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1];
        ErrorStats { count: n, mean, std: var.sqrt(), mean_abs: abs.iter().sum::<f64>() / n as f64, p95_abs: p95 }
    }
}

/// The Wilson score interval (95 %) of `successes` out of `trials`.
///
/// ```
/// let (lo, hi) = rung_sim::wilson_interval(990, 1000);
/// assert!((lo - 0.98171).abs() < 1e-4 && (hi - 0.99457).abs() < 1e-4);
/// ```
pub fn wilson_interval(successes: usize, trials: usize) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 1.0);
    }
    let (n, z) = (trials as f64, 1.959_963_984_540_054);
    let p = successes as f64 / n;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Success among the trials whose target lies in one diameter bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiameterBin {
    /// The bin's smallest diameter (mm).
    pub from_mm: f64,
    /// Its largest diameter (mm).
    pub to_mm: f64,
    /// Trials whose target's diameter lies in it.
    pub trials: usize,
    /// Those that hooked it.
    pub successes: usize,
}

/// Success and diameter error among the trials whose target is of one surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceStats {
    /// Trials whose target is of this surface.
    pub trials: usize,
    /// Those that hooked it.
    pub successes: usize,
    /// Final diameter estimate minus truth (mm).
    pub diameter_error_mm: ErrorStats,
}

/// The summary of a batch of trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSummary {
    /// Trials run.
    pub trials: usize,
    /// Trials that hooked their target.
    pub successes: usize,
    /// `successes / trials`.
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate.
    pub success_interval_95: (f64, f64),
    /// Seeds of the failed trials, by reason (kebab-case names).
    pub failures: BTreeMap<String, Vec<u64>>,
    /// Trials in which a link touched something it must not (collision, self-collision, tine).
    pub collisions: usize,
    /// Trials whose plan was refused as too uncertain, so that the robot measured again at
    /// rest.
    pub remeasured: usize,
    /// How many of those then hooked.
    pub remeasured_successes: usize,
    /// Final diameter estimate minus truth (mm).
    pub diameter_error_mm: ErrorStats,
    /// The start estimate's centre error across the axis, perception alone (mm).
    pub start_centre_error_mm: ErrorStats,
    /// Final centre error across the axis, as the robot sees it (mm).
    pub centre_error_mm: ErrorStats,
    /// Odometry's position error at the end (mm).
    pub odometry_error_mm: ErrorStats,
    /// The true rung's axis above the throat's middle at the end of insertion, in the trials
    /// that got that far (mm, [`crate::HookFigures::seat_offset_m`]).
    #[serde(default)]
    pub seat_offset_mm: ErrorStats,
    /// Success per 6 mm of target diameter.
    pub by_diameter: Vec<DiameterBin>,
    /// Success and diameter error per target surface (`plastic`, `dark`, `shiny`).
    #[serde(default)]
    pub by_surface: BTreeMap<String, SurfaceStats>,
    /// Mean wall time per stage (ms per trial).
    pub mean_times: StageTimes,
}

impl TrialSummary {
    /// Sums up `outcomes`.
    pub fn of(outcomes: &[TrialOutcome]) -> Self {
        let trials = outcomes.len();
        let successes = outcomes.iter().filter(|o| o.success).count();
        let mut failures: BTreeMap<String, Vec<u64>> = BTreeMap::new();
        for o in outcomes {
            if let Some(f) = &o.failure {
                failures.entry(f.reason.name().into()).or_default().push(o.seed);
            }
        }
        let collisions = outcomes
            .iter()
            .filter(|o| {
                o.failure.as_ref().is_some_and(|f| {
                    matches!(
                        f.reason,
                        FailureReason::Collision | FailureReason::SelfCollision | FailureReason::TineContact
                    )
                })
            })
            .count();
        let remeasured = outcomes.iter().filter(|o| o.remeasured_at_rest > 0).count();
        let remeasured_successes = outcomes.iter().filter(|o| o.remeasured_at_rest > 0 && o.success).count();
        let values = |f: fn(&TrialOutcome) -> Option<f64>| outcomes.iter().filter_map(f).collect::<Vec<f64>>();
        let mut by_diameter: Vec<DiameterBin> = (0..5)
            .map(|k| DiameterBin {
                from_mm: 18.0 + 6.0 * k as f64,
                to_mm: 24.0 + 6.0 * k as f64,
                trials: 0,
                successes: 0,
            })
            .collect();
        for o in outcomes {
            if let Some(t) = &o.target {
                let k = (((t.diameter_mm - 18.0) / 6.0).floor().max(0.0) as usize).min(by_diameter.len() - 1);
                by_diameter[k].trials += 1;
                by_diameter[k].successes += usize::from(o.success);
            }
        }
        let mut surfaces: BTreeMap<String, Vec<&TrialOutcome>> = BTreeMap::new();
        for o in outcomes {
            if let Some(surface) = o.target.as_ref().and_then(|t| t.surface.clone()) {
                surfaces.entry(surface).or_default().push(o);
            }
        }
        let by_surface = surfaces
            .into_iter()
            .map(|(surface, of)| {
                let errors: Vec<f64> = of.iter().filter_map(|o| o.diameter_error_mm).collect();
                let stats = SurfaceStats {
                    trials: of.len(),
                    successes: of.iter().filter(|o| o.success).count(),
                    diameter_error_mm: ErrorStats::of(&errors),
                };
                (surface, stats)
            })
            .collect();
        let mut mean_times = StageTimes::default();
        for o in outcomes {
            let t = &o.times;
            mean_times.render_ms += t.render_ms;
            mean_times.detect_ms += t.detect_ms;
            mean_times.estimate_ms += t.estimate_ms;
            mean_times.plan_ms += t.plan_ms;
            mean_times.execute_ms += t.execute_ms;
            mean_times.judge_ms += t.judge_ms;
        }
        let n = trials.max(1) as f64;
        for v in [
            &mut mean_times.render_ms,
            &mut mean_times.detect_ms,
            &mut mean_times.estimate_ms,
            &mut mean_times.plan_ms,
            &mut mean_times.execute_ms,
            &mut mean_times.judge_ms,
        ] {
            *v /= n;
        }
        TrialSummary {
            trials,
            successes,
            success_rate: successes as f64 / n,
            success_interval_95: wilson_interval(successes, trials),
            failures,
            collisions,
            remeasured,
            remeasured_successes,
            diameter_error_mm: ErrorStats::of(&values(|o| o.diameter_error_mm)),
            start_centre_error_mm: ErrorStats::of(&values(|o| o.start_centre_error_mm)),
            centre_error_mm: ErrorStats::of(&values(|o| o.centre_error_mm)),
            odometry_error_mm: ErrorStats::of(&values(|o| o.estimate.as_ref().map(|_| o.odometry_error_m * 1e3))),
            seat_offset_mm: ErrorStats::of(&values(|o| o.figures.map(|f| f.seat_offset_m() * 1e3))),
            by_diameter,
            by_surface,
            mean_times,
        }
    }
}

impl std::fmt::Display for TrialSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (lo, hi) = self.success_interval_95;
        writeln!(
            f,
            "success: {}/{} = {:.1} % (95 % interval {:.1} - {:.1} %)",
            self.successes,
            self.trials,
            100.0 * self.success_rate,
            100.0 * lo,
            100.0 * hi
        )?;
        writeln!(f, "collisions in executed plans: {}", self.collisions)?;
        writeln!(
            f,
            "measured again at rest after a too-uncertain refusal: {} trials, {} of them then hooked",
            self.remeasured, self.remeasured_successes
        )?;
        for reason in FailureReason::ALL {
            if let Some(seeds) = self.failures.get(reason.name()) {
                let shown: Vec<String> = seeds.iter().take(8).map(|s| s.to_string()).collect();
                let more = if seeds.len() > 8 { format!(" and {} more", seeds.len() - 8) } else { String::new() };
                writeln!(f, "  {:>20}: {:>4}  seeds {}{more}", reason.name(), seeds.len(), shown.join(" "))?;
            }
        }
        let e = |s: &ErrorStats| {
            format!("mean {:+.2}, std {:.2}, |mean| {:.2}, p95 {:.2}", s.mean, s.std, s.mean_abs, s.p95_abs)
        };
        writeln!(f, "diameter error (mm): {}", e(&self.diameter_error_mm))?;
        writeln!(
            f,
            "centre error across the axis at the start, perception alone (mm): {}",
            e(&self.start_centre_error_mm)
        )?;
        writeln!(
            f,
            "centre error across the axis at the hook, as the robot sees it (mm): {}",
            e(&self.centre_error_mm)
        )?;
        writeln!(f, "odometry error at the end (mm): {}", e(&self.odometry_error_mm))?;
        writeln!(
            f,
            "the true rung's axis above the throat's middle at the insert pose (mm): {}",
            e(&self.seat_offset_mm)
        )?;
        write!(f, "success by diameter:")?;
        for b in &self.by_diameter {
            if b.trials > 0 {
                write!(f, "  {:.0}-{:.0} mm {}/{}", b.from_mm, b.to_mm, b.successes, b.trials)?;
            }
        }
        writeln!(f)?;
        if self.by_surface.keys().any(|s| s != "plastic") {
            for (surface, s) in &self.by_surface {
                writeln!(
                    f,
                    "  {surface:>7}: {}/{} hooked, diameter error (mm) {}",
                    s.successes,
                    s.trials,
                    e(&s.diameter_error_mm)
                )?;
            }
        }
        let t = &self.mean_times;
        write!(
            f,
            "time per trial (ms): render {:.0}, detect {:.1}, estimate {:.1}, plan {:.1}, execute {:.1}, judge {:.1}",
            t.render_ms, t.detect_ms, t.estimate_ms, t.plan_ms, t.execute_ms, t.judge_ms
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TargetTruth;

    fn outcome(seed: u64, surface: &str, success: bool, diameter_error_mm: f64) -> TrialOutcome {
        let target = TargetTruth {
            index: 0,
            diameter_mm: 30.0,
            height_m: 0.6,
            start_range_m: 1.2,
            surface: Some(surface.into()),
        };
        TrialOutcome {
            success,
            target: Some(target),
            diameter_error_mm: Some(diameter_error_mm),
            ..TrialOutcome::unfinished(seed)
        }
    }

    #[test]
    fn trials_are_counted_per_target_surface_and_shown_when_not_all_plastic() {
        let outcomes =
            [outcome(1, "plastic", true, 0.2), outcome(2, "dark", true, -1.0), outcome(3, "dark", false, -3.0)];
        let summary = TrialSummary::of(&outcomes);
        let dark = &summary.by_surface["dark"];
        assert_eq!((dark.trials, dark.successes), (2, 1));
        assert!((dark.diameter_error_mm.mean + 2.0).abs() < 1e-9, "{dark:?}");
        assert_eq!(summary.by_surface["plastic"].trials, 1);
        let text = summary.to_string();
        assert!(text.contains("dark: 1/2 hooked") && text.contains("plastic: 1/1 hooked"), "{text}");
        // The robot's own ladders alone: no such lines.
        let plastic = TrialSummary::of(&outcomes[..1]);
        assert!(!plastic.to_string().contains("hooked, diameter error"));
    }
}
