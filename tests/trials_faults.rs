//! `rung trials` under faults: killed mid-run (no report that looks complete; `--resume`
//! finishes the same report), a full disk (one line), a trial over its time budget (fails with
//! the reason, the run goes on).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rung-trials-faults-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `rung trials` with the repository's config and robot, and `extra`.
fn trials_command(extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rung"));
    c.arg("trials").args(extra).args([
        "--config-dir",
        &format!("{ROOT}/config"),
        "--urdf",
        &format!("{ROOT}/urdf/rung_robot.urdf"),
    ]);
    c
}

fn run(mut c: Command) -> (bool, String, String) {
    let out = c.output().expect("the rung binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Whether two JSON values agree, numbers to 1e-9 relative (a number read back from the journal
/// may differ from the one written in its last bit).
fn same(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Result<(), String> {
    use serde_json::Value::*;
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300) {
                Ok(())
            } else {
                Err(format!("{at}: {x} != {y}"))
            }
        }
        (Array(x), Array(y)) if x.len() == y.len() => {
            x.iter().zip(y).enumerate().try_for_each(|(i, (x, y))| same(x, y, &format!("{at}[{i}]")))
        }
        (Object(x), Object(y)) if x.len() == y.len() => {
            x.iter().try_for_each(|(k, v)| same(v, y.get(k).unwrap_or(&Null), &format!("{at}.{k}")))
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{at}: {a} != {b}")),
    }
}

/// The per-trial results, without the wall times of their stages.
fn results(report: &Path) -> serde_json::Value {
    let mut all = json(&report.join("trials.json"));
    for t in all.as_array_mut().unwrap() {
        t.as_object_mut().unwrap().remove("times");
    }
    all
}

#[test]
fn a_run_killed_midway_leaves_no_complete_looking_report_and_resume_completes_the_same_one() {
    let dir = scratch("resume");
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let flags = ["--count", "3", "--seed", "4242"];
    let (ok, stdout, stderr) = run({
        let mut c = trials_command(&flags);
        c.args(["--report", whole.to_str().unwrap()]);
        c
    });
    assert!(ok, "{stdout}\n{stderr}");

    // The same run, one trial at a time, killed (SIGKILL) once its journal holds a trial.
    let mut c = trials_command(&flags);
    c.args(["--report", cut.to_str().unwrap()]).env("RAYON_NUM_THREADS", "1").stdout(Stdio::null());
    let mut child = c.stderr(Stdio::null()).spawn().unwrap();
    let journal = cut.join("trials.partial.jsonl");
    let started = Instant::now();
    while std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count()) < 2 {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        assert!(started.elapsed() < Duration::from_secs(600), "no trial finished within 600 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    for file in ["index.html", "summary.json"] {
        assert!(!cut.join(file).exists(), "a killed run left {file}");
    }
    assert!(journal.is_file());

    // Resumed with other flags: refused, naming the run the journal holds.
    let (ok, _, stderr) = run({
        let mut c = trials_command(&["--count", "4", "--seed", "4242"]);
        c.args(["--report", cut.to_str().unwrap(), "--resume"]);
        c
    });
    assert!(!ok && stderr.lines().count() == 1 && stderr.contains("is the journal of another run"), "{stderr}");

    let (ok, stdout, stderr) = run({
        let mut c = trials_command(&flags);
        c.args(["--report", cut.to_str().unwrap(), "--resume"]);
        c
    });
    assert!(ok, "{stdout}\n{stderr}");
    let kept: usize = stdout
        .lines()
        .find_map(|l| l.strip_prefix("resuming: ")?.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no resuming line: {stdout}"));
    assert!((1..3).contains(&kept), "{stdout}");
    assert!(cut.join("index.html").is_file() && !journal.exists());
    same(&results(&whole), &results(&cut), "trials").unwrap();
    let (a, b) = (json(&whole.join("summary.json")), json(&cut.join("summary.json")));
    same(&a["summary"]["diameter_error_mm"], &b["summary"]["diameter_error_mm"], "summary").unwrap();
    assert_eq!(a["summary"]["successes"], b["summary"]["successes"]);
    assert_eq!(b["resumed_trials"], kept);

    // Nothing to resume: one line that says so.
    let (ok, _, stderr) = run({
        let mut c = trials_command(&flags);
        c.args(["--report", cut.to_str().unwrap(), "--resume"]);
        c
    });
    assert!(!ok && stderr.lines().count() == 1 && stderr.contains("has no unfinished run"), "{stderr}");
}

#[test]
fn a_full_disk_gives_one_line_naming_the_file() {
    // A 64 KB tmpfs, filled, in a mount namespace of this test's own.
    if !Command::new("unshare").args(["-m", "true"]).status().is_ok_and(|s| s.success()) {
        eprintln!("skipped: `unshare -m` is not available here (needs root or user namespaces)");
        return;
    }
    let dir = scratch("full");
    let mut c = Command::new("unshare");
    c.args([
        "-m",
        "sh",
        "-c",
        r#"mount -t tmpfs -o size=64k tmpfs "$1" && { dd if=/dev/zero of="$1/fill" bs=4k 2>/dev/null; shift; exec "$@"; }"#,
        "sh",
        dir.to_str().unwrap(),
        env!("CARGO_BIN_EXE_rung"),
        "trials",
        "--count",
        "1",
        "--report",
        &dir.join("report").display().to_string(),
        "--config-dir",
        &format!("{ROOT}/config"),
        "--urdf",
        &format!("{ROOT}/urdf/rung_robot.urdf"),
    ]);
    let (ok, stdout, stderr) = run(c);
    assert!(!ok, "{stdout}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: writing ")
            && stderr.contains("report/trials.partial.jsonl: No space left on device")
            && stderr.contains("free some space there or give --report a folder on another disk"),
        "{stderr}"
    );
}

#[test]
fn a_trial_over_its_time_budget_fails_with_the_reason() {
    let (ok, stdout, stderr) = run(trials_command(&["--count", "1", "--seed", "4242", "--trial-budget-s", "0.001"]));
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("success: 0/1"), "{stdout}");
    assert!(
        stdout.contains("seed 4242: over-time-budget: still running after ")
            && stdout.contains("over its budget of 0.001 s"),
        "{stdout}"
    );
    let (ok, _, stderr) = run(trials_command(&["--count", "1", "--trial-budget-s", "0"]));
    assert!(!ok && stderr.contains("--trial-budget-s 0: give more than 0 and at most 86400 s"), "{stderr}");
}
