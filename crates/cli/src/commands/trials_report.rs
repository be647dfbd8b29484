//! The `rung trials --report DIR` folder: summary.json, trials.json, three plots, index.html, and
//! per failure `failures/<seed>/` with the start frame's detection overlay (the true target rung
//! drawn in green), the last plan (JSON + trajectory CSV), the world as a scene file for
//! `rung check`, and the line that replays it. Each failure's folder is written as the trial
//! ends; the rest once every trial has run, each file under a temporary name renamed into place,
//! `index.html` last (see `trials_journal`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use rung_sim::{TrialOutcome, TrialSummary};

use super::trials::TrialsArgs;
use super::trials_journal::{write_atomically, write_file};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Writes the folder of a failed trial, `failures/<seed>/`: why, the line that replays it, and
/// from its evidence the start frame's overlay, the world as a scene file and the last plan.
pub fn write_failure(
    dir: &Path,
    args: &TrialsArgs,
    model: &rung_rgbd::CameraModel,
    o: &TrialOutcome,
) -> anyhow::Result<()> {
    let Some(failure) = &o.failure else { return Ok(()) };
    let sub = dir.join("failures").join(o.seed.to_string());
    std::fs::create_dir_all(&sub).with_context(|| format!("creating {}", sub.display()))?;
    if let Some(e) = &o.evidence {
        let camera = e.world.ladder.scene.camera_pose;
        let mut img = match &e.detection {
            Some(d) => super::detect::overlay(model, &e.color, d),
            None => e.color.clone(),
        };
        if let Some(t) = &o.target {
            let rung = &e.world.rungs[t.index];
            let half = rung.axis.into_inner() * rung.half_length_m;
            let project = |p: nalgebra::Point3<f64>| model.project(&camera.inverse_transform_point(&p));
            if let (Some(a), Some(b)) = (project(rung.centre - half), project(rung.centre + half)) {
                super::detect::line(&mut img, a, b, [40, 255, 40], 1);
            }
        }
        write_atomically(&sub.join("overlay.png"), |tmp| Ok(img.write_png(tmp)?))?;
        write_file(&sub.join("scene.toml"), rung_plan::scene_text(&e.world.obstacles))?;
        if let Some(plan) = &e.plan {
            write_file(&sub.join("plan.json"), plan.to_json()?)?;
            let mut csv = Vec::new();
            plan.arm.write_csv(&mut csv)?;
            write_file(&sub.join("trajectory.csv"), csv)?;
        }
    }
    // Last: a folder with failure.txt is whole.
    write_file(
        &sub.join("failure.txt"),
        format!("{}: {}\nreplay: {}\n", failure.reason.name(), failure.detail, args.replay_command(o.seed)),
    )
}

/// Writes the report folder (the failures' folders are written as they happen, by
/// [`write_failure`]); `resumed` trials came from an earlier, interrupted run's journal.
pub fn write(
    dir: &Path,
    args: &TrialsArgs,
    summary: &TrialSummary,
    outcomes: &[TrialOutcome],
    seconds: f64,
    resumed: usize,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir.join("failures")).with_context(|| format!("creating {}", dir.display()))?;
    let ran = outcomes.len() - resumed;
    let header = serde_json::json!({
        "first_seed": args.seed,
        "count": args.count,
        "diameter_bias_mm": args.sim.diameter_bias_mm,
        "replay": args.replay_command(args.seed),
        "wall_s": seconds,
        "resumed_trials": resumed,
        "trials_per_minute": 60.0 * ran as f64 / seconds,
        "summary": summary,
    });
    write_file(&dir.join("trials.json"), serde_json::to_string_pretty(outcomes)?)?;
    write_atomically(&dir.join("diameter_error.png"), |p| crate::plots::trial_diameter_errors(p, outcomes))?;
    write_atomically(&dir.join("success_by_diameter.png"), |p| crate::plots::trial_success_by_diameter(p, summary))?;
    write_atomically(&dir.join("base_paths.png"), |p| crate::plots::trial_base_paths(p, outcomes))?;
    let mut rows = String::new();
    for o in outcomes.iter().filter(|o| !o.success) {
        let Some(failure) = &o.failure else { continue };
        let sub = dir.join("failures").join(o.seed.to_string());
        let replay = args.replay_command(o.seed);
        let links: Vec<String> = [("overlay.png", "overlay"), ("scene.toml", "scene"), ("plan.json", "plan")]
            .iter()
            .filter(|(file, _)| sub.join(file).is_file())
            .map(|(file, label)| format!("<a href=\"failures/{}/{file}\">{label}</a>", o.seed))
            .collect();
        let target =
            o.target.as_ref().map_or("-".into(), |t| format!("{:.1} mm at {:.2} m", t.diameter_mm, t.height_m));
        let _ = writeln!(
            rows,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td><code>{}</code></td></tr>",
            o.seed,
            failure.reason.name(),
            escape(&failure.detail),
            target,
            links.join(" "),
            escape(&replay)
        );
    }
    let (lo, hi) = summary.success_interval_95;
    let mut reasons = String::new();
    for (reason, seeds) in &summary.failures {
        let _ = writeln!(reasons, "<tr><td>{reason}</td><td>{}</td></tr>", seeds.len());
    }
    let e = |s: &rung_sim::ErrorStats| {
        format!(
            "<td>{}</td><td>{:+.2}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td>",
            s.count, s.mean, s.std, s.mean_abs, s.p95_abs
        )
    };
    let t = &summary.mean_times;
    let html = format!(
        r#"<!doctype html>
<html><head><meta charset="utf-8"><title>rung trials from seed {seed}</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:70em}}table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:.3em .6em;text-align:left}}img{{max-width:48%;margin:.5%}}</style></head>
<body><h1>Autonomous ladder hooking trials</h1>
<p>{count} trials from seed {seed}, diameter bias {bias:+.1} mm, {seconds:.1} s wall ({tpm:.1} trials/min).</p>
<h2>Success: {succ}/{count} = {rate:.1} % (95 % interval {lo:.1} - {hi:.1} %)</h2>
<p>Collisions in executed plans: {collisions}</p>
<table><tr><th>failure reason</th><th>trials</th></tr>
{reasons}</table>
<table><tr><th>error (mm)</th><th>n</th><th>mean</th><th>std</th><th>mean |e|</th><th>p95 |e|</th></tr>
<tr><td>diameter (estimate - truth)</td>{de}</tr>
<tr><td>centre across the axis at the start (perception alone)</td>{se}</tr>
<tr><td>centre across the axis at the hook, as the robot sees it</td>{ce}</tr>
<tr><td>odometry at the end</td>{oe}</tr>
<tr><td>the true rung's axis above the throat's middle at the insert pose</td>{so}</tr></table>
<p>Time per trial (ms): render {r:.0}, detect {d:.1}, estimate {es:.1}, plan {p:.1}, execute {x:.1}, judge {j:.1}.</p>
<img src="diameter_error.png" alt="diameter error against distance"><img src="success_by_diameter.png" alt="success against diameter">
<img src="base_paths.png" alt="base paths from above">
<h2>Failures</h2>
<table><tr><th>seed</th><th>reason</th><th>detail</th><th>target</th><th>files</th><th>replay</th></tr>
{rows}</table>
</body></html>
"#,
        seed = args.seed,
        count = summary.trials,
        bias = args.sim.diameter_bias_mm,
        tpm = 60.0 * ran as f64 / seconds,
        succ = summary.successes,
        rate = 100.0 * summary.success_rate,
        lo = 100.0 * lo,
        hi = 100.0 * hi,
        collisions = summary.collisions,
        de = e(&summary.diameter_error_mm),
        se = e(&summary.start_centre_error_mm),
        ce = e(&summary.centre_error_mm),
        oe = e(&summary.odometry_error_mm),
        so = e(&summary.seat_offset_mm),
        r = t.render_ms,
        d = t.detect_ms,
        es = t.estimate_ms,
        p = t.plan_ms,
        x = t.execute_ms,
        j = t.judge_ms,
    );
    // The two files that say the report is complete, index.html last.
    write_file(&dir.join("summary.json"), serde_json::to_string_pretty(&header)?)?;
    write_file(&dir.join("index.html"), html)
}
