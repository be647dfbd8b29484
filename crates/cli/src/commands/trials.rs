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
    /// failure its overlay image, plan and scene. While the trials run, each finished trial is
    /// appended to DIR/trials.partial.jsonl; the report is complete once index.html is there.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Finish the run that was interrupted in --report DIR (same flags): the trials in its
    /// journal are kept, the others run, and the report is the one an uninterrupted run gives.
    #[arg(long, requires = "report")]
    pub resume: bool,
    /// Run each trial as the simulated robot node and the auto node over DDS (in real time,
    /// one after the other), judged as in process. Only in a private network namespace:
    /// `scripts/netns-run.sh rung trials --over-dds ...`.
    #[arg(long)]
    pub over_dds: bool,
    /// Switch the robot's answers to the world's errors off: no mounting estimate from the
    /// scene, no image-delay compensation, no last look at the claw (to measure what they buy).
    #[arg(long)]
    pub no_answers: bool,
    /// A sensitivity sweep: success against the size of one fault group (mounting, position,
    /// intrinsics, depth, latency, arm, base; `all` for each in turn), the others at zero,
    /// `--count` trials per point, with and without the robot's answers.
    #[arg(long, value_name = "GROUP")]
    pub sweep: Option<String>,
    /// The sweep's sizes, as multiples of the realistic size.
    #[arg(long, value_delimiter = ',', default_value = "0,0.5,1,1.5,2")]
    pub sweep_steps: Vec<f64>,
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
        if self.no_answers {
            words.push("--no-answers".into());
        }
        words.extend(self.stack.replay_flags());
        words.join(" ")
    }
}

/// The trial runner the arguments describe.
pub fn runner(args: &TrialsArgs) -> anyhow::Result<TrialRunner> {
    let (config, sensor) = args.sim.simulator_parts(&args.stack.config_dir)?;
    let mut stack = args.stack.load()?;
    if args.no_answers {
        without_answers(&mut stack);
    }
    Ok(TrialRunner::new(config, sensor, &stack)?)
}

/// The robot's answers to the world's errors switched off.
pub fn without_answers(stack: &mut rung_hook::StackConfig) {
    stack.hook.perception.image_delay_s = 0.0;
    stack.hook.mounting.estimate = false;
    stack.hook.claw_look.enabled = false;
}

/// Runs trials `seed..seed + count` in parallel, with a progress bar.
pub fn run_batch(runner: &TrialRunner, seed: u64, count: usize, keep: bool) -> anyhow::Result<Vec<TrialOutcome>> {
    let bar = crate::progress::bar(count, "trials");
    let failed = AtomicUsize::new(0);
    let outcomes = (0..count as u64)
        .into_par_iter()
        .map(|k| {
            let seed = seed.wrapping_add(k);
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
    Ok(outcomes)
}

/// The mounting estimates' figures: how far gravity as the robot saw it was from the truth.
fn print_mounting(outcomes: &[TrialOutcome]) {
    let errors: Vec<f64> = outcomes.iter().filter_map(|o| o.gravity_error_deg).collect();
    if errors.is_empty() {
        return;
    }
    let drawn: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| o.faults.as_ref())
        .map(|f| f.mounting_rad[0].hypot(f.mounting_rad[2]).to_degrees())
        .collect();
    let (e, d) = (rung_sim::ErrorStats::of(&errors), rung_sim::ErrorStats::of(&drawn));
    println!(
        "camera mounting (pitch and roll): drawn off by |mean| {:.2} deg (p95 {:.2}); after the robot's estimate gravity off by |mean| {:.2} deg (p95 {:.2}) in {} trials",
        d.mean_abs, d.p95_abs, e.mean_abs, e.p95_abs, e.count
    );
}

pub fn run(args: TrialsArgs) -> anyhow::Result<()> {
    if args.count == 0 || args.count > 1_000_000 {
        anyhow::bail!("--count {}: give 1 to 1000000 trials", args.count);
    }
    if args.sweep.is_some() {
        return super::trials_sweep::run(&args);
    }
    if args.resume && args.over_dds {
        anyhow::bail!("--resume: not with --over-dds (a run over DDS writes its report at the end only); run it again");
    }
    let runner = runner(&args)?;
    let started = Instant::now();
    // The run a journal belongs to: its seed, count and every flag that changes a trial.
    let mut identity =
        vec!["rung trials --seed".to_string(), args.seed.to_string(), "--count".into(), args.count.to_string()];
    identity.extend(args.sim.replay_flags());
    identity.extend(args.stack.replay_flags());
    if args.no_answers {
        identity.push("--no-answers".into());
    }
    let identity = identity.join(" ");
    let journal = match &args.report {
        Some(dir) => Some(super::trials_journal::Journal::open(dir, &identity, args.resume)?),
        None => None,
    };
    let (journal, done) = match journal {
        Some((j, done)) => (Some(j), done),
        None => (None, Default::default()),
    };
    let resumed = done.len();
    if args.resume {
        println!("resuming: {resumed} of {} trials done before", args.count);
    }
    let mut outcomes = if args.over_dds {
        super::trials_dds::run(&args, &runner)?
    } else {
        let todo: Vec<u64> =
            (0..args.count as u64).map(|k| args.seed.wrapping_add(k)).filter(|s| !done.contains_key(s)).collect();
        let bar = crate::progress::bar(todo.len(), "trials");
        let failed = AtomicUsize::new(done.values().filter(|o| !o.success).count());
        let keep = args.report.is_some();
        let camera = runner.sim.camera();
        let outcomes = todo
            .into_par_iter()
            .map(|seed| {
                let mut outcome = runner.run(seed, keep).map_err(|e| anyhow::anyhow!("trial of seed {seed}: {e}"))?;
                if !outcome.success {
                    let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(format!("{n} failed"));
                }
                if let (Some(dir), Some(journal)) = (&args.report, &journal) {
                    super::trials_report::write_failure(dir, &args, &camera, &outcome)?;
                    // Written: the evidence (images, the world) need not stay in memory.
                    outcome.evidence = None;
                    journal.record(&outcome)?;
                }
                bar.inc(1);
                Ok(outcome)
            })
            .collect::<anyhow::Result<Vec<TrialOutcome>>>()?;
        bar.finish_and_clear();
        outcomes
    };
    outcomes.extend(done.into_values());
    outcomes.sort_by_key(|o| o.seed.wrapping_sub(args.seed));
    let seconds = started.elapsed().as_secs_f64();
    let summary = TrialSummary::of(&outcomes);
    println!(
        "{} trials{} from seed {} (faults {}{}, diameter bias {:+.1} mm), {:.1} s wall = {:.1} trials/min on {} threads{}",
        args.count,
        if args.over_dds { " over DDS" } else { "" },
        args.seed,
        runner.sim.config.faults.preset,
        if args.no_answers { ", the robot's answers off" } else { "" },
        runner.sim.config.faults.diameter_bias_m * 1e3,
        seconds,
        60.0 * (args.count - resumed) as f64 / seconds,
        rayon::current_num_threads(),
        if resumed > 0 { format!(" ({resumed} trials from the interrupted run)") } else { String::new() }
    );
    println!("{summary}");
    print_mounting(&outcomes);
    for o in outcomes.iter().filter(|o| !o.success).take(10) {
        if let Some(f) = &o.failure {
            println!("  seed {}: {}: {}", o.seed, f.reason.name(), f.detail);
        }
    }
    if let Some(dir) = &args.report {
        if args.over_dds {
            let camera = runner.sim.camera();
            for o in outcomes.iter().filter(|o| !o.success) {
                super::trials_report::write_failure(dir, &args, &camera, o)?;
            }
        }
        super::trials_report::write(dir, &args, &summary, &outcomes, seconds, resumed)?;
        if let Some(journal) = journal {
            journal.finish()?;
        }
        println!("report in {}", dir.join("index.html").display());
    }
    Ok(())
}
