//! End to end through the `rung` binary: simulate the paper's protocol (small), calibrate on
//! one seed, estimate on another, and check the printed table and the results CSV.

use std::path::{Path, PathBuf};
use std::process::Command;

fn rung(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rung")).args(args).output().expect("the rung binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn ok(args: &[&str]) -> String {
    let (success, stdout, stderr) = rung(args);
    assert!(success, "rung {args:?} failed:\n{stdout}\n{stderr}");
    stdout
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rung-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `(true diameter, true distance, estimate, sequence estimate)` of each row of a results CSV.
fn results(path: &Path) -> Vec<(f64, f64, f64, f64)> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    let (d, z, e, q) = (col("diameter_mm"), col("true_distance_m"), col("estimate_mm"), col("sequence_mm"));
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            // A frame whose method failed has no estimate_mm (NaN here).
            (r[d].parse().unwrap(), r[z].parse().unwrap(), r[e].parse().unwrap_or(f64::NAN), r[q].parse().unwrap())
        })
        .collect()
}

/// Every (diameter, distance) cell's mean sequence estimate within `tolerance_mm` of the truth,
/// and every single frame within `frame_tolerance_mm`.
fn assert_cells(rows: &[(f64, f64, f64, f64)], tolerance_mm: f64, frame_tolerance_mm: f64, table: &str) {
    for truth in [18.0, 40.0] {
        for z in [0.9, 1.5] {
            let cell: Vec<_> = rows.iter().filter(|r| r.0 == truth && r.1 == z).collect();
            assert_eq!(cell.len(), 9, "{truth} mm at {z} m");
            let mean = cell.iter().map(|r| r.3).sum::<f64>() / cell.len() as f64;
            assert!((mean - truth).abs() < tolerance_mm, "{truth} mm at {z} m measured {mean:.2} mm\n{table}");
            let frames: Vec<f64> = cell.iter().map(|r| r.2).filter(|e| !e.is_nan()).collect();
            assert!(frames.len() >= 7, "{truth} mm at {z} m: too many failed frames: {cell:?}");
            assert!(frames.iter().all(|e| (e - truth).abs() < frame_tolerance_mm), "{truth} mm at {z} m: {cell:?}");
        }
    }
}

#[test]
fn calibrate_then_estimate_reproduces_the_diameters() {
    let dir = scratch("paper");
    let (cal, eval) = (dir.join("cal"), dir.join("eval"));
    ok(&[
        "simulate",
        "--preset",
        "paper-calibration",
        "--seed",
        "11",
        "-o",
        s(&cal),
        "--distances-m",
        "0.8,1.2,1.6",
        "--measurements",
        "3",
        "--frames",
        "3",
    ]);
    ok(&[
        "simulate",
        "--preset",
        "paper-evaluation",
        "--seed",
        "12",
        "-o",
        s(&eval),
        "--diameters-mm",
        "18,40",
        "--distances-m",
        "0.9,1.5",
        "--measurements",
        "3",
        "--frames",
        "3",
    ]);
    let calibration = dir.join("calibration.toml");
    let report = ok(&["calibrate", s(&cal), "-o", s(&calibration), "--plots", s(&dir)]);
    assert!(report.contains("Fig. 3") && report.contains("Fig. 4"), "{report}");
    for fig in ["fig3_diameter_vs_points.png", "fig4_slope_vs_distance.png"] {
        assert!(std::fs::metadata(dir.join(fig)).unwrap().len() > 10_000, "{fig} is missing or empty");
    }
    let out = dir.join("results.csv");
    let table = ok(&["estimate", s(&eval), "--calibration", s(&calibration), "--method", "point", "-o", s(&out)]);
    assert!(table.contains("900 mm") && table.contains("1500 mm") && table.contains("worst |error|"), "{table}");

    let rows = results(&out);
    assert_eq!(rows.len(), 2 * 2 * 3 * 3);
    // 40 mm is not among the calibration's diameters; 0.9 and 1.5 m not among its distances.
    assert_cells(&rows, 0.6, 4.0, &table);

    // The image edges alone, and both fused (the default), with the weights drawn.
    let table = ok(&["estimate", s(&eval), "--calibration", s(&calibration), "--method", "edge", "-o", s(&out)]);
    assert_cells(&results(&out), 1.0, 4.0, &table);
    let plots = dir.join("weights");
    let table =
        ok(&["estimate", s(&eval), "--calibration", s(&calibration), "-o", s(&out), "--plot-weights", s(&plots)]);
    assert!(table.contains("method fused"), "{table}");
    assert_cells(&results(&out), 0.6, 4.0, &table);
    assert_eq!(std::fs::read_dir(&plots).unwrap().count(), 2 * 2 * 3, "one weights plot per sequence");

    // Without a calibration, the camera model alone.
    let table = ok(&["estimate", s(&eval), "--method", "point", "-o", s(&out)]);
    assert!(table.contains("intrinsics-only"), "{table}");
    assert_cells(&results(&out), 1.2, 4.0, &table);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `rung simulate --preset paper-calibration` over 3 distances, 2 measurements of 2 frames.
fn small_calibration(dir: &Path, seed: &str, extra: &[&str]) {
    let mut args =
        vec!["simulate", "--preset", "paper-calibration", "--seed", seed, "-o", s(dir), "--distances-m", "0.8,1.2,1.6"];
    args.extend(["--measurements", "2", "--frames", "2"]);
    args.extend(extra);
    ok(&args);
}

#[test]
fn calibrate_across_the_baseline_prints_residuals_and_warns_what_is_missing() {
    let dir = scratch("orient");
    let (horizontal, vertical) = (dir.join("h"), dir.join("v"));
    small_calibration(&horizontal, "21", &[]);
    small_calibration(&vertical, "22", &["--orientation", "vertical"]);
    let both = ok(&["calibrate", s(&horizontal), s(&vertical), "-o", s(&dir.join("hv.toml")), "--plots", s(&dir)]);
    assert!(both.contains("across the baseline, times the shadow-border fraction"), "{both}");
    for table in ["along the baseline (horizontal)", "across the baseline (vertical)"] {
        assert!(both.contains(&format!("the model on its own calibration frames, {table}: 24 measurements")), "{both}");
    }
    assert!(both.contains("change with diameter") && both.contains("change with shadow border"), "{both}");
    assert!(!both.contains("no frames across the sensor's baseline"), "{both}");
    let saved = std::fs::read_to_string(dir.join("hv.toml")).unwrap();
    assert!(saved.contains("[shadow_border]") && saved.contains("correlation_window_px = 9.0"), "{saved}");
    // Two frames per placement: the scatter between placements beyond their frames' spread.
    assert!(both.contains("placement scatter beyond the frames' spread"), "{both}");
    assert!(both.contains("so a cell of 2 placements is known to"), "{both}");
    assert!(saved.contains("[placement_scatter]") && saved.contains("across_baseline_px"), "{saved}");
    // Horizontal frames only: no orientation term, and a warning that says what to record.
    let alone = ok(&["calibrate", s(&horizontal), "-o", s(&dir.join("h.toml")), "--plots", s(&dir)]);
    assert!(alone.contains("warning: no frames across the sensor's baseline"), "{alone}");
    assert!(!std::fs::read_to_string(dir.join("h.toml")).unwrap().contains("[shadow_border]"));
    // The protocol is in the help.
    let help = ok(&["calibrate", "--help"]);
    assert!(
        help.contains("Recommended protocol") && help.contains("vertical") && help.contains("1000 frames"),
        "{help}"
    );
    // Frames of the speckle model: the depth from the dot pattern, measured with the calibration.
    let speckle = dir.join("speckle");
    ok(&[
        "simulate",
        "--preset",
        "paper-evaluation",
        "--seed",
        "23",
        "-o",
        s(&speckle),
        "--depth-model",
        "speckle",
        "--diameters-mm",
        "32",
        "--distances-m",
        "1.1",
        "--measurements",
        "1",
        "--frames",
        "2",
    ]);
    let frames = std::fs::read_to_string(speckle.join("frames.csv")).unwrap();
    assert!(frames.lines().nth(1).unwrap().ends_with(",speckle"), "{frames}");
    let out = dir.join("speckle.csv");
    ok(&["estimate", s(&speckle), "--calibration", s(&dir.join("hv.toml")), "--method", "point", "-o", s(&out)]);
    let rows = results(&out);
    assert!(rows.iter().all(|r| (r.3 - 32.0).abs() < 4.0), "{rows:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_inputs_fail_with_one_line_naming_the_input() {
    let dir = scratch("bad");
    let (success, _, stderr) =
        rung(&["simulate", "--preset", "paper-evaluation", "-o", s(&dir.join("x")), "--depth-model", "tof"]);
    assert!(!success && stderr.contains("tof") && stderr.contains("parametric or speckle"), "{stderr}");
    let (success, _, stderr) = rung(&["simulate", "--noise-report", "--config", s(&dir.join("no-sensor.toml"))]);
    assert!(!success && stderr.contains("no-sensor.toml") && stderr.lines().count() == 1, "{stderr}");
    let (success, _, stderr) = rung(&["estimate", s(&dir.join("nowhere"))]);
    assert!(!success && stderr.contains("nowhere") && stderr.lines().count() == 1, "{stderr}");
    let (success, _, stderr) = rung(&["estimate", s(&dir), "--calibration", s(&dir.join("none.toml"))]);
    assert!(!success && stderr.starts_with("error: ") && stderr.contains("camera.yaml"), "{stderr}");

    // A folder without the truth cannot calibrate.
    let data = dir.join("data");
    ok(&[
        "simulate",
        "--preset",
        "paper-evaluation",
        "--seed",
        "5",
        "-o",
        s(&data),
        "--diameters-mm",
        "26",
        "--distances-m",
        "1.1",
        "--measurements",
        "1",
        "--frames",
        "1",
    ]);
    let csv = std::fs::read_to_string(data.join("frames.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len()).filter(|&i| header[i] != "diameter_mm").collect();
    let strip = |line: &str| keep.iter().map(|&i| line.split(',').nth(i).unwrap()).collect::<Vec<_>>().join(",");
    let stripped: Vec<String> = std::iter::once(strip(&header.join(","))).chain(lines.map(strip)).collect();
    std::fs::write(data.join("frames.csv"), stripped.join("\n") + "\n").unwrap();
    let (success, _, stderr) = rung(&["calibrate", s(&data), "-o", s(&dir.join("c.toml"))]);
    assert!(!success && stderr.contains("no diameter_mm"), "{stderr}");

    // Two folders of two cameras cannot be calibrated together.
    let (a, b) = (dir.join("a"), dir.join("b"));
    let sensor = dir.join("narrow.toml");
    std::fs::write(&sensor, "[camera]\nfx_px = 500.0\nfy_px = 500.0\n").unwrap();
    small_calibration(&a, "31", &["--diameters-mm", "18,48"]);
    small_calibration(&b, "32", &["--diameters-mm", "18,48", "--config", s(&sensor)]);
    let (success, _, stderr) = rung(&["calibrate", s(&a), s(&b), "-o", s(&dir.join("c.toml"))]);
    assert!(!success && stderr.contains("differs") && stderr.lines().count() == 1, "{stderr}");
    let (success, _, stderr) = rung(&["calibrate", s(&a), "--distance-gap-m", "-1", "-o", s(&dir.join("c.toml"))]);
    assert!(!success && stderr.contains("--distance-gap-m is -1"), "{stderr}");

    // A click on the wall is a failed frame, reported in the CSV, not a crash or a diameter.
    let csv = std::fs::read_to_string(data.join("frames.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let (u, v) = (header.iter().position(|h| *h == "u").unwrap(), header.iter().position(|h| *h == "v").unwrap());
    let moved: Vec<String> = csv
        .lines()
        .enumerate()
        .map(|(i, line)| {
            let mut f: Vec<String> = line.split(',').map(String::from).collect();
            if i > 0 {
                f[u] = "2".into();
                f[v] = "2".into();
            }
            f.join(",")
        })
        .collect();
    std::fs::write(data.join("frames.csv"), moved.join("\n") + "\n").unwrap();
    let out = dir.join("r.csv");
    let report = ok(&["estimate", s(&data), "-o", s(&out)]);
    assert!(
        report.contains("1 point-count failures") && report.contains("1 sequences without an estimate"),
        "{report}"
    );
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.contains("not elongated like a cylinder"), "{written}");
    std::fs::remove_dir_all(&dir).unwrap();
}
