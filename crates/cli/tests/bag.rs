//! `rung estimate --bag` and `rung detect --bag` through the binary, on the rosbag2 sample bag
//! written by the independent `rosbags` library (five frames of a 22 mm pipe at 0.9 m).

use std::path::PathBuf;
use std::process::Command;

/// The sample bag kept in the repository (`tests/data/sample_bag`, see `tests/data/README.md`).
fn sample_bag() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/sample_bag"))
}

fn rung(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rung")).args(args).output().expect("the rung binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn ok(args: &[&str]) -> String {
    let (success, stdout, stderr) = rung(args);
    assert!(success, "rung {args:?} failed:\n{stdout}\n{stderr}");
    stdout
}

/// The stderr of a failing run, checked to be one `error:` line (clap's usage hint aside).
fn fails(args: &[&str]) -> String {
    let (success, stdout, stderr) = rung(args);
    assert!(!success, "rung {args:?} succeeded:\n{stdout}");
    let first = stderr.lines().next().unwrap_or_default().to_string();
    assert!(first.starts_with("error:"), "{stderr}");
    first
}

/// The number before `mm` after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let at = text.find(key).unwrap_or_else(|| panic!("no {key:?} in:\n{text}")) + key.len();
    text[at..].split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn estimate_replays_the_sample_bag_to_22_mm() {
    let bag = sample_bag();
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results.csv");
    let out = ok(&["estimate", "--bag", bag.to_str().unwrap(), "--pixel", "344,171", "-o", results.to_str().unwrap()]);
    assert!(out.contains("5 frames in 1 sequences, method fused") && out.contains("0 point-count failures"), "{out}");
    let fused = number_after(&out, "fused diameter ");
    assert!((fused - 22.0).abs() < 1.5, "fused {fused} mm, truth 22 mm:\n{out}");
    // Both methods measured every frame, each within 2 mm of the truth.
    let point = number_after(&out, "(point ");
    let edge = number_after(&out, ", edge ");
    assert!((point - 22.0).abs() < 2.0 && (edge - 22.0).abs() < 2.0, "{out}");
    assert_eq!(out.matches("over 5 frames").count(), 2, "{out}");

    // The results CSV has a row per bag frame, with the window's estimate.
    let mut reader = csv::Reader::from_path(&results).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 5);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(&row[col("frame")], i.to_string().as_str());
        assert_eq!(&row[col("sequence")], "window0");
        let sequence_mm: f64 = row[col("sequence_mm")].parse().unwrap();
        assert!((sequence_mm - fused).abs() < 0.01, "{sequence_mm} vs {fused}");
    }
}

#[test]
fn a_zstd_compressed_bag_replays_as_its_uncompressed_twin() {
    let plain = sample_bag();
    let zstd = plain.with_file_name("sample_bag_zstd");
    let run = |bag: &std::path::Path| ok(&["estimate", "--bag", bag.to_str().unwrap(), "--pixel", "344,171"]);
    let (a, b) = (run(&plain), run(&zstd));
    let fused = |t: &str| number_after(t, "fused diameter ");
    assert_eq!(fused(&a), fused(&b), "{a}\n{b}");
    // Every line but the timings is the same.
    let lines = |t: &str| t.lines().filter(|l| !l.contains(" ms")).map(str::to_string).collect::<Vec<_>>();
    assert_eq!(
        lines(&a).iter().filter(|l| !l.contains("bag")).collect::<Vec<_>>(),
        lines(&b).iter().filter(|l| !l.contains("bag")).collect::<Vec<_>>()
    );
}

#[test]
fn detect_finds_the_pipe_in_every_bag_frame() {
    let bag = sample_bag();
    let dir = tempfile::tempdir().unwrap();
    let overlays = dir.path().join("overlays");
    let out = ok(&["detect", "--bag", bag.to_str().unwrap(), "-o", overlays.to_str().unwrap()]);
    for i in 0..5 {
        let line = out.lines().find(|l| l.starts_with(&format!("frame{i:04}: "))).unwrap_or_else(|| panic!("{out}"));
        assert!(line.contains("1 candidate(s)") && line.contains("target #0"), "{line}");
        assert!(overlays.join(format!("frame{i:04}_detect.png")).is_file());
    }
    let diameters: Vec<f64> =
        out.lines().filter(|l| l.contains("diameter ")).map(|l| number_after(l, "diameter ")).collect();
    assert_eq!(diameters.len(), 5, "{out}");
    assert!(diameters.iter().all(|d| (d - 22.0).abs() < 2.5), "{diameters:?}");
}

#[test]
fn bad_bag_flags_give_one_line_errors() {
    let bag = sample_bag();
    let bag = bag.to_str().unwrap();
    let missing = fails(&["estimate", "--bag", "/nonexistent/bag", "--pixel", "344,171"]);
    assert!(missing.contains("/nonexistent/bag") && missing.contains("no such file or folder"), "{missing}");
    let missing = fails(&["detect", "--bag", "/nonexistent/bag"]);
    assert!(missing.contains("no such file or folder"), "{missing}");

    for pixel in ["344", "344;171", "a,b", "1,2,3"] {
        let e = fails(&["estimate", "--bag", bag, "--pixel", pixel]);
        assert!(e.contains("--pixel") && e.contains("give U,V"), "{e}");
    }
    let e = fails(&["estimate", "--bag", bag, "--pixel", "700,171"]);
    assert!(e.contains("(700, 171) is outside the 640x480 image"), "{e}");
    let e = fails(&["estimate", "--bag", bag]);
    assert!(e.contains("--bag needs --pixel"), "{e}");
    let e = fails(&["estimate", "--pixel", "344,171"]);
    assert!(e.contains("required"), "{e}");
    let e = fails(&["estimate", "--bag", bag, "--pixel", "344,171", "--depth-topic", "/camera/depth/image_rect_raw"]);
    assert!(e.contains("no topic /camera/depth/image_rect_raw") && e.contains("/camera/color/camera_info"), "{e}");
    let e = fails(&["estimate", "--bag", bag, "--pixel", "344,171", "--camera-info-topic", "/camera/color/image_raw"]);
    assert!(e.contains("is sensor_msgs/msg/Image, not sensor_msgs/msg/CameraInfo"), "{e}");
    let e = fails(&["estimate", "--bag", bag, "--pixel", "344,171", "--color-topic", "/nope"]);
    assert!(e.contains("no topic /nope"), "{e}");
    let e = fails(&["detect", "--bag", bag, "--report"]);
    assert!(e.contains("--report") && e.contains("--bag"), "{e}");
    let e = fails(&["estimate", "some_folder", "--bag", bag, "--pixel", "344,171"]);
    assert!(e.contains("cannot be used with"), "{e}");
    let e = fails(&["estimate", "--bag", bag, "--pixel", "344,171", "--sync-tolerance-s=-1"]);
    assert!(e.contains("--sync-tolerance-s") && e.contains("seconds >= 0"), "{e}");
}

#[test]
fn estimate_replays_a_bag_cut_short_up_to_the_damage_and_says_where() {
    // The sample bag's MCAP cut at 7,000,000 of its 7,688,848 bytes: a recording stopped short.
    let whole = std::fs::read(sample_bag().join("sample_bag.mcap")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &whole[..7_000_000]).unwrap();
    let (success, stdout, stderr) = rung(&["estimate", "--bag", cut.to_str().unwrap(), "--pixel", "344,171"]);
    assert!(success, "{stdout}\n{stderr}");
    let warning = stderr.lines().find(|l| l.starts_with("warning: ")).unwrap_or_else(|| panic!("{stderr}"));
    assert!(
        warning.contains("cut.mcap: cut short or damaged after byte ")
            && warning.contains(" of 7000000 ")
            && warning.contains("replayed the 13 messages before it, 4 RGB-D frames"),
        "{warning}"
    );
    assert!(stdout.contains("4 frames in 1 sequences"), "{stdout}");
    let fused = number_after(&stdout, "fused diameter ");
    assert!((fused - 22.0).abs() < 2.5, "fused {fused} mm, truth 22 mm:\n{stdout}");
}
