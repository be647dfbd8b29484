//! `rung trials --over-dds`: each trial as two ROS 2 nodes talking over DDS, the simulated robot
//! (crates/ros-sim) and the autonomous node (crates/ros) running the robot's mission, judged by
//! the same judge as the in-process trials. In real time, one trial after the other, each on
//! its own topics (`/trial<seed>/...`) so that no trial hears another. Only inside a private
//! network namespace (scripts/netns-run.sh): DDS discovery is multicast.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rung_msgs::std_msgs::StringMsg;
use rung_ros::{drain, Bus, MissionOutcome, NodeConfig, RosArgs, TopicKind};
use rung_sim::{Failure, FailureReason, HookFigures, TrialOutcome, TrialRunner};

use super::trials::TrialsArgs;

/// A trial over DDS that neither hooks nor refuses within this long has hung.
const TRIAL_BUDGET: Duration = Duration::from_secs(240);

/// The sim's verdict as it publishes it (JSON on the verdict topic).
#[derive(serde::Deserialize)]
struct Verdict {
    success: bool,
    failure: Option<Failure>,
    figures: Option<HookFigures>,
    odometry_error_m: f64,
}

fn reason_of(refusal: &str) -> FailureReason {
    match refusal {
        "no-rung-detected" | "not-measured" => FailureReason::NoRungDetected,
        "rung-lost" => FailureReason::RungLost,
        _ => FailureReason::PlanRefused,
    }
}

/// Runs every trial of `args` over DDS; `runner` gives the simulator.
pub fn run(args: &TrialsArgs, runner: &TrialRunner) -> anyhow::Result<Vec<TrialOutcome>> {
    rung_ros::ensure_private_network().map_err(|e| {
        anyhow::anyhow!(
            "--over-dds: {e}; run it inside the private namespace: scripts/netns-run.sh rung trials --over-dds ..."
        )
    })?;
    if runner.sim.config.faults.diameter_bias_m != 0.0 {
        anyhow::bail!(
            "--over-dds runs the robot's own node, which takes no injected diameter bias; drop --diameter-bias-mm"
        );
    }
    let stack = args.stack.load()?;
    let bar = crate::progress::bar(args.count, "trials over DDS");
    let mut outcomes = Vec::with_capacity(args.count);
    for k in 0..args.count as u64 {
        let seed = args.seed.wrapping_add(k);
        let started = Instant::now();
        let outcome = trial(seed, runner, &stack)?;
        tracing::info!(
            "trial {seed} over DDS: {} in {:.1} s",
            if outcome.success { "hooked".to_string() } else { format!("{:?}", outcome.failure) },
            started.elapsed().as_secs_f64()
        );
        if !outcome.success {
            bar.set_message(format!("seed {seed} failed"));
        }
        outcomes.push(outcome);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(outcomes)
}

/// One trial: the sim and the auto node on threads until the sim's verdict or the node's
/// refusal.
fn trial(seed: u64, runner: &TrialRunner, stack: &rung_hook::StackConfig) -> anyhow::Result<TrialOutcome> {
    let mut config = NodeConfig::default();
    let remaps: Vec<(String, String)> =
        config.topics.all().iter().map(|(_, t)| (t.to_string(), format!("/trial{seed}{t}"))).collect();
    config.remap(&remaps)?;
    // The simulated robot and its auto node, alone in a private namespace: nothing real moves.
    config.auth.allow_unauthenticated = true;
    let ros = RosArgs::default();
    let stop = AtomicBool::new(false);
    let auto_outcome: Mutex<Option<MissionOutcome>> = Mutex::new(None);
    let mut bus = Bus::new("rung_trials", &config.qos, &ros)?;
    let verdicts = bus.subscription::<StringMsg>(&config.topics.verdict, TopicKind::Command)?;
    let world = runner.sim.world(seed)?;
    let mut outcome = TrialOutcome::unfinished(seed);
    std::thread::scope(|scope| -> anyhow::Result<()> {
        let sim = scope.spawn(|| rung_ros_sim::run(&config, &ros, &runner.sim, seed, &stop));
        let auto = scope.spawn(|| {
            let o = rung_ros::auto::run(&config, &ros, stack, None, &stop);
            if let Ok(o) = &o {
                *auto_outcome.lock().unwrap_or_else(|e| e.into_inner()) = Some(o.clone());
            }
            o
        });
        let started = Instant::now();
        loop {
            if let Some(v) = drain(&verdicts, &config.topics.verdict).pop() {
                let v: Verdict = serde_json::from_str(&v.data)?;
                outcome.success = v.success;
                outcome.failure = v.failure;
                outcome.figures = v.figures;
                outcome.odometry_error_m = v.odometry_error_m;
                break;
            }
            match auto_outcome.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
                Some(MissionOutcome::Refused { reason, detail }) => {
                    outcome.failure = Some(Failure { reason: reason_of(reason), detail: detail.clone() });
                    break;
                }
                Some(MissionOutcome::Stopped) => {
                    outcome.failure =
                        Some(Failure { reason: FailureReason::PlanRefused, detail: "the auto node stopped".into() });
                    break;
                }
                Some(MissionOutcome::Hooked) | None => {}
            }
            if auto.is_finished() && auto_outcome.lock().unwrap_or_else(|e| e.into_inner()).is_none() {
                break;
            }
            if started.elapsed() > TRIAL_BUDGET {
                outcome.failure = Some(Failure {
                    reason: FailureReason::PlanRefused,
                    detail: format!("no verdict within {} s: the trial hung", TRIAL_BUDGET.as_secs()),
                });
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        stop.store(true, Ordering::Relaxed);
        let auto_result = auto.join().map_err(|_| anyhow::anyhow!("the auto node of trial {seed} panicked"))?;
        let sim_result = sim.join().map_err(|_| anyhow::anyhow!("the sim node of trial {seed} panicked"))?;
        auto_result?;
        sim_result?;
        Ok(())
    })?;
    // The rung the claw went for, when it reached one.
    if let Some(f) = &outcome.figures {
        outcome.target = Some(rung_sim::TargetTruth::of(&world, &world.rungs[f.rung], &runner.sim.camera_in_base));
    }
    Ok(outcome)
}
