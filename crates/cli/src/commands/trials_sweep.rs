//! `rung trials --sweep GROUP`: success against the size of one group of faults, from none to
//! twice the realistic size, the other faults at zero, with the robot's answers and without;
//! each group's tolerance (the smallest size at which success falls below 99 %).

use std::time::Instant;

use anyhow::bail;
use rung_sim::{wilson_interval, ErrorStats, FaultGroup, FaultPreset, FaultSizes, TrialRunner, TrialSummary};
use serde::Serialize;

use super::trials::{run_batch, without_answers, TrialsArgs};

/// Success below this is a failure of the tolerance.
const TOLERATED_SUCCESS: f64 = 0.99;

/// One point of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    pub group: FaultGroup,
    /// The size as a multiple of the realistic one.
    pub scale: f64,
    /// The size in words.
    pub size: String,
    /// Whether the robot's answers were on.
    pub answers: bool,
    pub trials: usize,
    pub successes: usize,
    pub success_interval_95: (f64, f64),
    /// Failures by reason.
    pub failures: Vec<(String, usize)>,
    /// The true rung's axis above the throat's middle at the insert pose (mm): what the faults
    /// cost before they cost a hook.
    pub seat_offset_mm: ErrorStats,
}

/// The groups `name` names (`all`: every one).
fn groups(name: &str) -> anyhow::Result<Vec<FaultGroup>> {
    if name == "all" {
        return Ok(FaultGroup::ALL.to_vec());
    }
    name.split(',')
        .map(|g| g.trim().parse::<FaultGroup>().map_err(|e| anyhow::anyhow!("--sweep: {e} (or all)")))
        .collect()
}

pub fn run(args: &TrialsArgs) -> anyhow::Result<()> {
    let groups = groups(args.sweep.as_deref().unwrap_or("all"))?;
    if args.over_dds {
        bail!("--sweep runs in process: drop --over-dds");
    }
    if args.sweep_steps.is_empty() || !args.sweep_steps.iter().all(|k| k.is_finite() && (0.0..=10.0).contains(k)) {
        bail!("--sweep-steps {:?}: give multiples of the realistic size from 0 to 10", args.sweep_steps);
    }
    let (config, sensor) = args.sim.simulator_parts(&args.stack.config_dir)?;
    let with = args.stack.load()?;
    let mut bare = with.clone();
    without_answers(&mut bare);
    let realistic = config.faults.realistic;
    let started = Instant::now();
    let mut points = Vec::new();
    println!(
        "sensitivity sweep: {} trials per point from seed {}, sizes {:?} x realistic, the other faults at zero",
        args.count, args.seed, args.sweep_steps
    );
    println!(
        "{:<11} {:>6}  {:<44} {:>22} {:>22}  {:>23}",
        "group", "scale", "size", "success, answers on", "answers off", "seat offset std, on/off"
    );
    for &group in &groups {
        for &scale in &args.sweep_steps {
            let mut c = config.clone();
            c.faults.preset = FaultPreset::Realistic;
            c.faults.realistic = FaultSizes::ZERO.with_group(&realistic, group, scale);
            let size = c.faults.realistic.describe(group);
            let (mut cells, mut centre) = (Vec::new(), Vec::new());
            for (answers, stack) in [(true, &with), (false, &bare)] {
                let runner = TrialRunner::new(c.clone(), sensor.clone(), stack)?;
                let outcomes = run_batch(&runner, args.seed, args.count, false)?;
                let s = TrialSummary::of(&outcomes);
                cells.push(format!(
                    "{:5.1} % ({:4.1}-{:5.1})",
                    100.0 * s.success_rate,
                    100.0 * s.success_interval_95.0,
                    100.0 * s.success_interval_95.1
                ));
                points.push(SweepPoint {
                    group,
                    scale,
                    size: size.clone(),
                    answers,
                    trials: s.trials,
                    successes: s.successes,
                    success_interval_95: wilson_interval(s.successes, s.trials),
                    failures: s.failures.iter().map(|(r, seeds)| (r.clone(), seeds.len())).collect(),
                    seat_offset_mm: s.seat_offset_mm,
                });
                centre.push(format!("{:.2}", s.seat_offset_mm.std));
            }
            println!(
                "{:<11} {:>6.2}  {:<44} {:>22} {:>22}  {:>20} mm",
                group.name(),
                scale,
                size,
                cells[0],
                cells[1],
                centre.join(" / ")
            );
        }
    }
    println!("\ntolerance (the smallest swept size at which success falls below 99 %):");
    for &group in &groups {
        let line: Vec<String> = [true, false]
            .iter()
            .map(|&answers| {
                let below = points.iter().find(|p| {
                    p.group == group
                        && p.answers == answers
                        && (p.successes as f64) < TOLERATED_SUCCESS * p.trials as f64
                });
                let on = if answers { "answers on" } else { "answers off" };
                match below {
                    Some(p) => format!("{on}: {:.2} x ({})", p.scale, p.size),
                    None => format!("{on}: beyond {:.2} x", args.sweep_steps.iter().cloned().fold(0.0, f64::max)),
                }
            })
            .collect();
        println!("  {:<11} {}", group.name(), line.join("; "));
    }
    println!("{:.0} s wall", started.elapsed().as_secs_f64());
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: cannot create it: {e}", dir.display()))?;
        let json = dir.join("sweep.json");
        let text = serde_json::to_string_pretty(&points)?;
        super::trials_journal::write_file(&json, text.as_bytes())?;
        for &group in &groups {
            let png = dir.join(format!("sweep-{}.png", group.name()));
            let of: Vec<&SweepPoint> = points.iter().filter(|p| p.group == group).collect();
            crate::plots::sweep(&png, group.name(), &of)?;
        }
        println!("sweep in {} with a plot per group (sweep-GROUP.png)", json.display());
    }
    Ok(())
}
