//! `rung trials`: autonomous ladder hooking trials in simulation (the main job): the robot's
//! mission against the simulated world, judged against the truth, many times in parallel; a
//! summary and a report folder.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use rung_sim::{TrialOutcome, TrialRunner, TrialSummary};

use super::stack_args::{SimArgs, StackArgs};

#[derive(clap::Args, Clone, Debug)]
pub struct TrialsArgs {
    /// Number of trials.
    #[arg(long, default_value_t = 100)]
    pub count: usize,
    /// Seed of the first trial; trial k uses seed + k, so `--seed S --count 1` replays one.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the report here: summary.json, trials.json, index.html with plots, and for each
    /// failure its overlay image, plan and scene.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Run each trial as the simulated robot node and the auto node over DDS (in real time,
    /// one after the other), judged as in process. Only in a private network namespace:
    /// `scripts/netns-run.sh rung trials --over-dds ...`.
    #[arg(long)]
    pub over_dds: bool,
    #[command(flatten)]
    pub sim: SimArgs,
    #[command(flatten)]
    pub stack: StackArgs,
}

impl TrialsArgs {
    /// The command that replays trial `seed` alone with the same settings.
    pub fn replay_command(&self, seed: u64) -> String {
        let mut words =
            vec!["rung".to_string(), "trials".into(), "--seed".into(), seed.to_string(), "--count".into(), "1".into()];
        words.extend(self.sim.replay_flags());
        words.extend(self.stack.replay_flags());
        words.join(" ")
    }
}

/// The trial runner the arguments describe.
pub fn runner(args: &TrialsArgs) -> anyhow::Result<TrialRunner> {
    let (config, sensor) = args.sim.simulator_parts(&args.stack.config_dir)?;
    let stack = args.stack.load()?;
    Ok(TrialRunner::new(config, sensor, &stack)?)
}

pub fn run(args: TrialsArgs) -> anyhow::Result<()> {
    if args.count == 0 || args.count > 1_000_000 {
        anyhow::bail!("--count {}: give 1 to 1000000 trials", args.count);
    }
    let runner = runner(&args)?;
    let started = Instant::now();
    let outcomes = if args.over_dds {
        super::trials_dds::run(&args, &runner)?
    } else {
        let bar = crate::progress::bar(args.count, "trials");
        let failed = AtomicUsize::new(0);
        let keep = args.report.is_some();
        let outcomes = (0..args.count as u64)
            .into_par_iter()
            .map(|k| {
                let seed = args.seed.wrapping_add(k);
                let outcome = runner.run(seed, keep).map_err(|e| anyhow::anyhow!("trial of seed {seed}: {e}"))?;
                if !outcome.success {
                    let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(format!("{n} failed"));
                }
                bar.inc(1);
                Ok(outcome)
            })
            .collect::<anyhow::Result<Vec<TrialOutcome>>>()?;
        bar.finish_and_clear();
        outcomes
    };
    let seconds = started.elapsed().as_secs_f64();
    let summary = TrialSummary::of(&outcomes);
    println!(
        "{} trials{} from seed {} (diameter bias {:+.1} mm), {:.1} s wall = {:.1} trials/min on {} threads",
        args.count,
        if args.over_dds { " over DDS" } else { "" },
        args.seed,
        runner.sim.config.faults.diameter_bias_m * 1e3,
        seconds,
        60.0 * args.count as f64 / seconds,
        rayon::current_num_threads()
    );
    println!("{summary}");
    for o in outcomes.iter().filter(|o| !o.success).take(10) {
        if let Some(f) = &o.failure {
            println!("  seed {}: {}: {}", o.seed, f.reason.name(), f.detail);
        }
    }
    if let Some(dir) = &args.report {
        super::trials_report::write(dir, &args, &runner.sim.camera(), &summary, &outcomes, seconds)?;
        println!("report in {}", dir.join("index.html").display());
    }
    Ok(())
}
