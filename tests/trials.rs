//! End to end through the `rung` binary: autonomous hooking trials with a report, a replayed
//! trial, the +5 mm bias the judge must notice, `rung plan` and `rung check`, and bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn rung(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rung")).args(args).output().expect("the rung binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rung-trials-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository's config folder and robot: the stack and the simulator as `make run` has them.
fn robot_files() -> Vec<String> {
    vec!["--config-dir".into(), format!("{ROOT}/config"), "--urdf".into(), format!("{ROOT}/urdf/rung_robot.urdf")]
}

fn trials(extra: &[&str]) -> (bool, String, String) {
    let mut args: Vec<String> = vec!["trials".into()];
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(robot_files());
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    rung(&refs)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn trials_write_a_report_and_replay_one_by_one() {
    let dir = scratch("report");
    let report = dir.join("report");
    let (ok, stdout, stderr) = trials(&["--count", "2", "--seed", "4242", "--report", report.to_str().unwrap()]);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("success: 2/2 = 100.0 %"), "{stdout}");
    let summary = json(&report.join("summary.json"));
    assert_eq!(summary["summary"]["trials"], 2);
    assert_eq!(summary["summary"]["collisions"], 0);
    for file in ["index.html", "diameter_error.png", "success_by_diameter.png", "base_paths.png"] {
        assert!(report.join(file).is_file(), "no {file}");
    }
    let all = json(&report.join("trials.json"));
    // The diameter is measured to a millimetre, the centre (as the robot sees it) to a few.
    for t in all.as_array().unwrap() {
        assert!(t["diameter_error_mm"].as_f64().unwrap().abs() < 1.0, "{t}");
        assert!(t["centre_error_mm"].as_f64().unwrap() < 5.0, "{t}");
    }
    // Trial 1 of seed 4242 is trial 0 of seed 4243: the same outcome.
    let again = dir.join("again");
    let (ok, stdout, _) = trials(&["--count", "1", "--seed", "4243", "--report", again.to_str().unwrap()]);
    assert!(ok, "{stdout}");
    let one = json(&again.join("trials.json"));
    for key in ["seed", "success", "target", "estimate", "diameter_error_mm", "base_true", "figures"] {
        assert_eq!(one[0][key], all[1][key], "{key}");
    }
}

#[test]
fn a_too_uncertain_estimate_is_measured_again_at_rest_before_refusing() {
    // Seed 9910038 with the realistic faults: the first estimate of its 44 mm rung is too
    // uncertain for the claw (6.42 mm against the 6.12 mm either side of the centred rung, by the
    // lateral rule); ten more frames at rest bring it within, and the hook succeeds.
    let dir = scratch("remeasure");
    let report = dir.join("report");
    let seed = ["--count", "1", "--seed", "9910038", "--faults", "realistic"];
    let (ok, stdout, stderr) = trials(&[&seed[..], &["--report", report.to_str().unwrap()]].concat());
    assert!(ok && stdout.contains("success: 1/1"), "{stdout}\n{stderr}");
    assert!(stdout.contains("measured again at rest after a too-uncertain refusal: 1 trials, 1 of them then hooked"));
    assert_eq!(json(&report.join("trials.json"))[0]["remeasured_at_rest"], 1);
    // Without the second look (the robot's own setting, config/hook.toml), the planner refuses.
    let no_second_look = dir.join("hook.toml");
    std::fs::write(&no_second_look, "[perception]\nframes_on_refusal = 0\n").unwrap();
    let (ok, stdout, _) = trials(&[&seed[..], &["--hook-config", no_second_look.to_str().unwrap()]].concat());
    assert!(ok && stdout.contains("success: 0/1") && stdout.contains("estimate too uncertain"), "{stdout}");
}

#[test]
fn a_5_mm_bias_fails_on_a_48_mm_rung_and_the_report_says_why() {
    // Seed 9400233: a 47.9 mm rung, hooked without the bias. With it the claw's clearance for
    // a 52.9 mm rung is below the uncertainty even after measuring again at rest.
    let dir = scratch("bias");
    let (ok, stdout, _) = trials(&["--count", "1", "--seed", "9400233"]);
    assert!(ok && stdout.contains("success: 1/1"), "{stdout}");
    let report = dir.join("report");
    let (ok, stdout, stderr) =
        trials(&["--count", "1", "--seed", "9400233", "--diameter-bias-mm", "5", "--report", report.to_str().unwrap()]);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("success: 0/1"), "{stdout}");
    let failure = std::fs::read_to_string(report.join("failures/9400233/failure.txt")).unwrap();
    assert!(failure.contains("--seed 9400233 --count 1 --diameter-bias-mm 5"), "{failure}");
    assert!(
        report.join("failures/9400233/overlay.png").is_file() && report.join("failures/9400233/scene.toml").is_file()
    );
    let summary = json(&report.join("summary.json"));
    let bins = summary["summary"]["by_diameter"].as_array().unwrap();
    let last = bins.last().unwrap();
    assert_eq!((last["trials"].as_u64(), last["successes"].as_u64()), (Some(1), Some(0)));
}

#[test]
fn a_plan_checks_against_its_scene_and_fails_against_a_wall_in_the_way() {
    let dir = scratch("plan");
    let out = dir.join("plan");
    let mut args: Vec<String> = ["plan", "--rung", "1.0,0.1,0.6", "--diameter-mm", "32", "-o", out.to_str().unwrap()]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(robot_files());
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let (ok, stdout, stderr) = rung(&refs);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("base goal") && out.join("trajectory.csv").is_file(), "{stdout}");
    let plan = out.join("plan.json");
    let urdf = format!("{ROOT}/urdf/rung_robot.urdf");
    let scene = |name: &str, wall_x: f64| {
        let path = dir.join(name);
        let text = format!(
            "[[obstacle]]\nname = \"rung\"\nshape = \"cylinder\"\nradius_m = 0.016\nlength_m = 0.4\nxyz_m = [1.0, 0.1, 0.6]\nrpy_rad = [1.5707963, 0, 0]\n\n[[obstacle]]\nname = \"wall\"\nshape = \"box\"\nsize_m = [0.1, 4.0, 4.0]\nxyz_m = [{wall_x}, 0.0, 1.0]\nrpy_rad = [0, 0, 0]\n"
        );
        std::fs::write(&path, text).unwrap();
        path
    };
    let clear = scene("clear.toml", 1.30);
    let (ok, stdout, stderr) =
        rung(&["check", plan.to_str().unwrap(), "--scene", clear.to_str().unwrap(), "--urdf", &urdf]);
    assert!(
        ok && stdout.contains("valid against") && stdout.contains("1 taken for the target rung"),
        "{stdout}\n{stderr}"
    );
    // A wall 30 mm behind the rung's axis: the tine tips (79 mm past it) hit it.
    let close = scene("close.toml", 1.08);
    let (ok, _, stderr) = rung(&["check", plan.to_str().unwrap(), "--scene", close.to_str().unwrap(), "--urdf", &urdf]);
    assert!(!ok && stderr.contains("wall") && stderr.contains("insertion"), "{stderr}");
}

#[test]
fn bad_input_gets_one_line_that_says_what_to_do() {
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["trials".into(), "--count".into(), "0".into()], "--count 0: give 1 to 1000000 trials"),
        (vec!["trials".into(), "--diameter-bias-mm".into(), "100".into()], "give a bias under 50 mm"),
        (
            vec!["trials".into(), "--trials-config".into(), "/nonexistent/trials.toml".into()],
            "cannot read /nonexistent/trials.toml",
        ),
        (
            vec!["plan".into(), "--rung".into(), "1,2".into(), "--diameter-mm".into(), "30".into()],
            "is not three numbers",
        ),
        (
            vec![
                "plan".into(),
                "--rung".into(),
                "1,0,0.6".into(),
                "--diameter-mm".into(),
                "60".into(),
                "--urdf".into(),
                format!("{ROOT}/urdf/rung_robot.urdf"),
                "--config-dir".into(),
                format!("{ROOT}/config"),
            ],
            "rung too wide: 60.0 mm",
        ),
        (
            vec!["check".into(), "/nonexistent/plan.json".into(), "--scene".into(), "x.toml".into()],
            "reading /nonexistent/plan.json",
        ),
    ];
    for (args, expected) in cases {
        let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let (ok, _, stderr) = rung(&refs);
        assert!(!ok, "{args:?} succeeded");
        // The first line says it all (clap adds a pointer to --help after it).
        assert!(stderr.lines().next().unwrap_or("").contains(expected), "{args:?}: {stderr}");
    }
    // A scene file with an unknown shape.
    let dir = scratch("bad-scene");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, "[[obstacle]]\nname = \"x\"\nshape = \"cone\"\nxyz_m = [0, 0, 0]\nrpy_rad = [0, 0, 0]\n")
        .unwrap();
    let plan = dir.join("plan.json");
    std::fs::write(&plan, "{}").unwrap();
    let (ok, _, stderr) = rung(&["check", plan.to_str().unwrap(), "--scene", scene.to_str().unwrap()]);
    assert!(!ok && stderr.lines().count() == 1, "{stderr}");
}
