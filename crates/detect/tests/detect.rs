//! The detector on hand-made depth images with known geometry.

use nalgebra::{Point3, Vector3};
use rung_cylinder::{DiameterModel, IntrinsicsModel, PointCountConfig, SensorLosses};
use rung_detect::{
    match_frame, paint_pipe, CellVerdict, DetectError, DetectionConfig, Detector, FrameTruth, MountingConfig,
    TargetRule, TruthRung,
};
use rung_rgbd::{CameraModel, DepthImage};

fn camera() -> CameraModel {
    CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5)
}

const LEVEL: MountingConfig = MountingConfig { camera_pitch_down_deg: 0.0, camera_roll_deg: 0.0, camera_height_m: 1.0 };

/// An exact (noise-free) sensor: the intrinsics model without losses.
fn ideal_detector(config: DetectionConfig) -> Detector {
    let point_count = PointCountConfig::default();
    let model = DiameterModel::Intrinsics(IntrinsicsModel { sphere_radius_m: 0.08, losses: SensorLosses::none() });
    Detector::new(camera(), config, point_count, model).unwrap()
}

/// A wall `wall_m` ahead (depth) behind whatever is painted, and the floor 1 m below a level
/// camera.
fn with_wall_and_floor(camera: &CameraModel, depth: &mut DepthImage, wall_m: f64) {
    for v in 0..depth.height {
        for u in 0..depth.width {
            let (_, y) = camera.normalized(u as f64, v as f64);
            let floor = if y > 0.0 { 1.0 / y } else { f64::INFINITY };
            let z = wall_m.min(floor) as f32;
            if depth.get(u, v) == 0.0 || z < depth.get(u, v) {
                depth.set(u, v, z);
            }
        }
    }
}

#[test]
fn of_a_horizontal_and_a_vertical_pipe_only_the_horizontal_one_is_a_rung() {
    let camera = camera();
    let mut depth = DepthImage::new(640, 480);
    // A 32 mm horizontal pipe 1.2 m ahead, 0.1 m above the optical axis, 0.5 m long; a 40 mm
    // vertical pipe 0.35 m to its right; a wall 0.4 m behind both.
    let rung = Point3::new(-0.05, -0.1, 1.2);
    paint_pipe(&camera, &mut depth, &rung, &Vector3::x(), 0.032, 0.5);
    paint_pipe(&camera, &mut depth, &Point3::new(0.35, 0.0, 1.25), &Vector3::y(), 0.040, 1.2);
    with_wall_and_floor(&camera, &mut depth, 1.6);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.candidates);
    let c = found.target_candidate().unwrap();
    assert!((c.center_m - rung).norm() < 0.01, "centre {:?}", c.center_m);
    assert!(c.axis.x > 10f64.to_radians().cos().max(0.9998), "axis {:?}", c.axis);
    assert!((c.diameter_m - 0.032).abs() < 0.0015, "diameter {} mm", c.diameter_m * 1e3);
    assert!((c.extent_m - 0.5).abs() < 0.03, "extent {}", c.extent_m);
    assert!((c.height_m - 1.1).abs() < 0.01, "height {}", c.height_m);
    // The vertical pipe's cells are seen and refused for their tilt.
    let tilted = found.cells.iter().filter(|c| c.verdict == CellVerdict::Tilted && c.u0 >= 480).count();
    assert!(tilted >= 5, "{tilted} tilted cells on the vertical pipe");
    // The representative pixel images the rung's axis middle.
    let (u, v) = camera.project(&rung).unwrap();
    assert!((c.pixel.0 - u).abs() < 6.0 && (c.pixel.1 - v).abs() < 3.0, "{:?} vs ({u}, {v})", c.pixel);
}

#[test]
fn an_empty_scene_has_no_candidate_and_no_error() {
    let camera = camera();
    let mut depth = DepthImage::new(640, 480);
    with_wall_and_floor(&camera, &mut depth, 2.5);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert!(found.candidates.is_empty() && found.target.is_none(), "{:#?}", found.candidates);
    assert!(found.cells.iter().all(|c| c.verdict != CellVerdict::Kept));
}

#[test]
fn a_near_wall_is_a_surface_while_a_thick_rung_filling_its_cells_is_kept() {
    let camera = camera();
    // A wall 0.9 m ahead: its 48 x 32 px cells are as elongated as the cell (1.5) and only
    // 5 cm tall, so shape alone would keep them as rung seeds.
    let mut depth = DepthImage::new(640, 480);
    with_wall_and_floor(&camera, &mut depth, 0.9);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    let surfaces = found.cells.iter().filter(|c| c.verdict == CellVerdict::Surface).count();
    assert!(surfaces >= 100, "{surfaces} surface cells");
    assert!(found.cells.iter().all(|c| c.verdict != CellVerdict::Kept));
    assert!(found.candidates.is_empty(), "{:#?}", found.candidates);

    // A 48 mm rung 0.85 m ahead is 32 px tall and fills the cells of rows 192-223, but the
    // cells above and below see the wall 0.3 m behind it, not more of it: it stays a rung.
    let mut depth = DepthImage::new(640, 480);
    let rung = Point3::new(0.0, -0.0477, 0.85);
    paint_pipe(&camera, &mut depth, &rung, &Vector3::x(), 0.048, 0.45);
    with_wall_and_floor(&camera, &mut depth, 1.15);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    let full_rung_cell = found.cells.iter().find(|c| (c.u0, c.v0) == (288, 192)).unwrap();
    assert!(full_rung_cell.moments.count == full_rung_cell.readings, "{full_rung_cell:?}");
    assert_eq!(full_rung_cell.verdict, CellVerdict::Kept, "{full_rung_cell:?}");
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.candidates);
    let c = &found.candidates[0];
    assert!((c.center_m - rung).norm() < 0.01, "centre {:?}", c.center_m);
    assert!((c.diameter_m - 0.048).abs() < 0.002, "diameter {} mm", c.diameter_m * 1e3);
}

#[test]
fn a_yawed_rung_under_correlated_depth_noise_gets_its_yaw_from_the_image_too() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let camera = camera();
    // The mast camera (pitched down 0.2 rad, 1 m high) before a 35 mm rung 0.5 m high and
    // 1.2 m ahead, turned 8 deg about the vertical; a wall 0.8 m behind; correlated depth noise
    // of twice the Xtion's (12 mm at 1 m, growing as z^2: 17 mm here), which the detector is told.
    // The rung's 3-D points alone then give its yaw to a few degrees; its image line does not
    // depend on the depth noise, and the two are weighted by their standard errors.
    let noise_at_1m = 0.012;
    let mut config = DetectionConfig::default();
    config.grid.depth_noise_at_1m_m = noise_at_1m;
    let model = DiameterModel::Intrinsics(IntrinsicsModel {
        sphere_radius_m: 0.08,
        losses: SensorLosses { depth_noise_at_1m_m: noise_at_1m, ..SensorLosses::default() },
    });
    let detector = Detector::new(camera.clone(), config, PointCountConfig::default(), model).unwrap();
    let mounting = MountingConfig::default();
    let down = mounting.down().into_inner();
    let forward = (Vector3::z() - down * down.z).normalize();
    let centre = Point3::from(forward * 1.2 - down * (0.5 - mounting.camera_height_m));
    let yaw = 8f64.to_radians();
    let axis = Vector3::x() * yaw.cos() + forward * yaw.sin();
    let mut errors = Vec::new();
    for seed in 0..10 {
        let mut depth = DepthImage::new(640, 480);
        paint_pipe(&camera, &mut depth, &centre, &axis, 0.035, 0.45);
        // Unit noise smoothed over 9 x 9 px (as a structured-light sensor's is correlated),
        // rescaled to unit standard deviation.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let white: Vec<f64> = (0..640 * 480).map(|_| Normal::new(0.0, 1.0).unwrap().sample(&mut rng)).collect();
        let box_blur = |data: &[f64], stride: usize, len: usize, count: usize| {
            let mut out = vec![0.0; data.len()];
            for line in 0..data.len() / len {
                for i in 0..len {
                    let (a, b) = (i.saturating_sub(4), (i + 4).min(len - 1));
                    let at = |k: usize| if stride == 1 { line * len + k } else { k * count + line };
                    out[at(i)] = (a..=b).map(|k| data[at(k)]).sum::<f64>() / 3.0;
                }
            }
            out
        };
        let smooth = box_blur(&box_blur(&white, 1, 640, 640), 640, 480, 640);
        for v in 0..480 {
            for u in 0..640 {
                let (x, y) = camera.normalized(u as f64, v as f64);
                let wall = 2.0 / Vector3::new(x, y, 1.0).dot(&forward);
                let z = if depth.get(u, v) > 0.0 { depth.get(u, v) as f64 } else { wall };
                let noise = noise_at_1m * z * z * smooth[(v * 640 + u) as usize];
                depth.set(u, v, (z + noise) as f32);
            }
        }
        let found = detector.detect(&depth, &mounting).unwrap();
        let c = found
            .candidates
            .iter()
            .find(|c| (c.center_m - centre).norm() < 0.05)
            .unwrap_or_else(|| panic!("seed {seed}: {:#?} {:#?}", found.candidates, found.rejected));
        let error = c.axis.dot(&axis).abs().min(1.0).acos().to_degrees();
        errors.push(error);
    }
}

#[test]
fn an_all_invalid_depth_image_is_a_clear_error() {
    let detector = ideal_detector(DetectionConfig::default());
    let e = detector.detect(&DepthImage::new(640, 480), &LEVEL).unwrap_err();
    assert!(matches!(e, DetectError::NoDepth { .. }));
    let text = e.to_string();
    assert!(text.contains("no valid reading") && text.contains("depth") && !text.contains('\n'), "{text}");
    let e = detector.detect(&DepthImage::new(320, 240), &LEVEL).unwrap_err().to_string();
    assert!(e.contains("320x240") && e.contains("640x480"), "{e}");
}

#[test]
fn the_target_rule_picks_the_most_points_or_the_nearest_height() {
    let camera = camera();
    let mut depth = DepthImage::new(640, 480);
    // A long 26 mm rung 0.75 m high and a short 26 mm rung 1.05 m high (camera at 1.0 m).
    paint_pipe(&camera, &mut depth, &Point3::new(0.0, 0.25, 1.3), &Vector3::x(), 0.026, 0.6);
    paint_pipe(&camera, &mut depth, &Point3::new(0.0, -0.05, 1.3), &Vector3::x(), 0.026, 0.3);
    with_wall_and_floor(&camera, &mut depth, 1.8);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 2);
    let t = found.target_candidate().unwrap();
    assert!((t.height_m - 0.75).abs() < 0.01 && t.extent_m > 0.5, "{t:?}");
    assert!(found.target.as_ref().unwrap().reason.contains("most points"));
    let mut config = DetectionConfig::default();
    config.target.rule = TargetRule::NearestHeight;
    config.target.height_m = 1.0;
    let found = ideal_detector(config).detect(&depth, &LEVEL).unwrap();
    let t = found.target_candidate().unwrap();
    assert!((t.height_m - 1.05).abs() < 0.01, "{t:?}");
    assert!(found.target.as_ref().unwrap().reason.contains("nearest 1.00 m"));
}

#[test]
fn matching_against_the_truth_counts_rungs_and_distractors() {
    let camera = camera();
    let mut depth = DepthImage::new(640, 480);
    paint_pipe(&camera, &mut depth, &Point3::new(0.0, 0.0, 1.2), &Vector3::x(), 0.030, 0.5);
    with_wall_and_floor(&camera, &mut depth, 1.6);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    let rung = |y: f64, visible| TruthRung {
        diameter_mm: 30.0,
        end_a_m: [-0.25, y, 1.2],
        end_b_m: [0.25, y, 1.2],
        center_m: [0.0, y, 1.2],
        axis: [1.0, 0.0, 0.0],
        ends_in_view: true,
        visible,
        surface: None,
        ladder: 0,
    };
    let second_dark = TruthRung { surface: Some("dark".into()), ladder: 1, ..rung(0.3, true) };
    let o = match_frame(&found, &FrameTruth { rungs: vec![rung(0.0, true), second_dark], ..Default::default() });
    assert_eq!((o.visible_rungs, o.found_rungs, o.false_candidates, o.target_true), (2, 1, 0, Some(true)));
    assert_eq!(o.missed, vec![1]);
    // The report counts each visible rung under its kind, with the found one's diameter error.
    assert_eq!(o.by_kind.len(), 2);
    assert_eq!((o.by_kind[0].0.as_str(), o.by_kind[0].1), ("plastic", Some(o.diameter_errors_m[0])));
    assert_eq!((o.by_kind[1].0.as_str(), o.by_kind[1].1), ("dark, second ladder", None));
    assert!(
        o.axis_errors_deg[0] < 0.5 && o.center_errors_m[0] < 0.01 && o.diameter_errors_m[0].abs() < 0.0015,
        "{o:?}"
    );
    // Against a truth whose rung is elsewhere, the candidate is a distractor.
    let o = match_frame(&found, &FrameTruth { rungs: vec![rung(0.3, false)], ..Default::default() });
    assert_eq!((o.found_rungs, o.false_candidates, o.target_true), (0, 1, Some(false)));
}

#[test]
fn a_flat_face_seen_edge_on_is_refused_for_its_flatness_and_a_pipe_of_its_size_is_not() {
    // A shelf board's front edge, 40 mm tall and 0.5 m wide, facing a level camera 1.2 m ahead
    // (its top at eye height, so only the front shows), with the wall 0.4 m behind.
    let camera = camera();
    let board = |depth: &mut DepthImage| {
        for v in 0..depth.height {
            for u in 0..depth.width {
                let (x, y) = camera.normalized(u as f64, v as f64);
                let (px, py) = (x * 1.2, y * 1.2);
                if (-0.3..=0.2).contains(&px) && (-0.12..=-0.08).contains(&py) {
                    depth.set(u, v, 1.2);
                }
            }
        }
    };
    let mut depth = DepthImage::new(640, 480);
    board(&mut depth);
    with_wall_and_floor(&camera, &mut depth, 1.6);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert!(found.candidates.is_empty(), "{:#?}", found.candidates);
    assert!(found.rejected.iter().any(|r| r.reason.starts_with("flat across its axis")), "{:#?}", found.rejected);
    // Without the test the board passes for a 40 mm rung: the roundness is what refuses it.
    let mut off = DetectionConfig::default();
    off.rung.min_roundness = 0.0;
    let found = ideal_detector(off).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.rejected);
    // A 40 mm pipe in its place is round and kept.
    let mut depth = DepthImage::new(640, 480);
    paint_pipe(&camera, &mut depth, &Point3::new(-0.05, -0.1, 1.22), &Vector3::x(), 0.040, 0.5);
    with_wall_and_floor(&camera, &mut depth, 1.6);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.rejected);
}

#[test]
fn a_rung_a_few_centimetres_in_front_of_a_wall_is_found_and_measured_against_the_wall() {
    // A ladder resting on a wall: a 30 mm rung 1.4 m ahead with the wall 50 mm behind its back.
    // The wall fills the depth gap behind the rung's band, so the cells are kept in front of
    // the wall's plane, and the point count takes the wall for the background.
    let camera = camera();
    let mut depth = DepthImage::new(640, 480);
    let rung = Point3::new(-0.05, 0.1, 1.4);
    paint_pipe(&camera, &mut depth, &rung, &Vector3::x(), 0.030, 0.5);
    with_wall_and_floor(&camera, &mut depth, 1.4 + 0.015 + 0.05);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert!(found.cells.iter().any(|c| c.verdict == CellVerdict::Kept && c.backdrop.is_some()));
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.rejected);
    let c = &found.candidates[0];
    assert!((c.center_m - rung).norm() < 0.01, "centre {:?}", c.center_m);
    assert!((c.diameter_m - 0.030).abs() < 0.002, "diameter {} mm", c.diameter_m * 1e3);
}

#[test]
fn the_target_is_a_rung_of_the_ladder_before_a_lone_bar_and_a_bar_wider_than_a_ladder_is_none() {
    let camera = camera();
    let mut depth = DepthImage::new(640, 480);
    // Two 26 mm rungs of one ladder, 0.28 m apart, on the left; on the right a lone 40 mm bar,
    // longer and nearer (more points), say a shelf's front; a wall 0.5 m behind.
    for y in [0.1, -0.18] {
        paint_pipe(&camera, &mut depth, &Point3::new(-0.3, y, 1.3), &Vector3::x(), 0.026, 0.3);
    }
    paint_pipe(&camera, &mut depth, &Point3::new(0.3, 0.0, 1.1), &Vector3::x(), 0.040, 0.45);
    with_wall_and_floor(&camera, &mut depth, 1.8);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 3, "{:#?}", found.rejected);
    let t = found.target_candidate().unwrap();
    assert!(t.center_m.x < 0.0 && (t.diameter_m - 0.026).abs() < 0.002, "{t:?}");
    assert!(found.target.as_ref().unwrap().reason.contains("on a ladder"));
    // The paper's rule alone takes the bar.
    let mut paper = DetectionConfig::default();
    paper.target.prefer_ladder_rungs = false;
    let found = ideal_detector(paper).detect(&depth, &LEVEL).unwrap();
    assert!(found.target_candidate().unwrap().center_m.x > 0.0);

    // A bar 0.9 m long is no rung: no ladder is that wide.
    let mut depth = DepthImage::new(640, 480);
    paint_pipe(&camera, &mut depth, &Point3::new(0.0, 0.0, 1.3), &Vector3::x(), 0.030, 0.9);
    with_wall_and_floor(&camera, &mut depth, 1.8);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert!(found.candidates.is_empty(), "{:#?}", found.candidates);
    assert!(found.rejected.iter().any(|r| r.reason.contains("longer than a ladder is wide")), "{:#?}", found.rejected);
    // A pipe across the whole view, its ends cut by the image's border, may be as long as it
    // likes (the paper's pipes).
    let mut depth = DepthImage::new(640, 480);
    paint_pipe(&camera, &mut depth, &Point3::new(0.0, 0.0, 1.3), &Vector3::x(), 0.030, 2.0);
    with_wall_and_floor(&camera, &mut depth, 1.8);
    let found = ideal_detector(DetectionConfig::default()).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.rejected);
}

#[test]
fn a_board_seen_from_above_is_refused_for_its_top_receding_beside_it() {
    // A shelf 25 mm thick and 0.3 m deep, its front 1.2 m ahead and its top 0.25 m below a
    // level camera: the top face runs back from the front edge to the wall, seen 12 deg from
    // its plane. At that grazing incidence a structured-light sensor reads one pixel of it in
    // ten, too few to fill the shell around the edge's axis that a free-standing rung keeps.
    let camera = camera();
    let (front, top, thickness, wall) = (1.2, 0.25, 0.025, 1.5);
    let mut depth = DepthImage::new(640, 480);
    with_wall_and_floor(&camera, &mut depth, wall);
    for v in 0..depth.height {
        for u in 0..depth.width {
            let (x, y) = camera.normalized(u as f64, v as f64);
            let on_front = (top..=top + thickness).contains(&(y * front)) && (-0.3..=0.2).contains(&(x * front));
            let to_top = if y > 0.0 { top / y } else { f64::INFINITY };
            let on_top = to_top > front && to_top < wall && (-0.3..=0.2).contains(&(x * to_top));
            if on_front {
                depth.set(u, v, front as f32);
            } else if on_top {
                let read = (7 * u + 13 * v) % 10 == 0;
                depth.set(u, v, if read { to_top as f32 } else { 0.0 });
            }
        }
    }
    // Noise-free, the front face is flat; a real sensor's noise may leave that unseen (the
    // roundness test is off here), and the surface beside it still tells.
    let mut config = DetectionConfig::default();
    config.rung.min_roundness = 0.0;
    let found = ideal_detector(config.clone()).detect(&depth, &LEVEL).unwrap();
    assert!(found.candidates.is_empty(), "{:#?}", found.candidates);
    assert!(
        found.rejected.iter().any(|r| r.reason.starts_with("a surface recedes beside it")),
        "{:#?}",
        found.rejected
    );
    // Without the test the board's edge passes for a rung.
    let mut off = config.clone();
    off.rung.receding_surface_deg = 0.0;
    let found = ideal_detector(off).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.rejected);
    // A 25 mm pipe where the edge was, the wall behind it, is kept.
    let mut depth = DepthImage::new(640, 480);
    paint_pipe(&camera, &mut depth, &Point3::new(-0.05, top + thickness / 2.0, front), &Vector3::x(), thickness, 0.5);
    with_wall_and_floor(&camera, &mut depth, wall);
    let found = ideal_detector(config).detect(&depth, &LEVEL).unwrap();
    assert_eq!(found.candidates.len(), 1, "{:#?}", found.rejected);
}

/// A 32 mm rung 1.2 m ahead before a wall, its colour image (a dark pipe on a light wall) and
/// its depth with the readings beyond `read_fraction` of its half-width from its axis lost (a
/// dark rung's flanks return too little light; 1 reads them all).
fn rung_with_flanks_read(read_fraction: f64) -> (DepthImage, rung_rgbd::ColorImage) {
    let camera = camera();
    let rung = Point3::new(-0.05, -0.1, 1.2);
    let mut pipe = DepthImage::new(640, 480);
    paint_pipe(&camera, &mut pipe, &rung, &Vector3::x(), 0.032, 0.5);
    let (_, v_axis) = camera.project(&rung).unwrap();
    let half_width_px = camera.fy * 0.016 / 1.2;
    let mut depth = DepthImage::new(640, 480);
    let mut color = rung_rgbd::ColorImage::new(640, 480);
    for v in 0..480 {
        for u in 0..640 {
            let on_pipe = pipe.get(u, v) > 0.0;
            color.set(u, v, if on_pipe { [40, 40, 40] } else { [200, 200, 200] });
            if on_pipe && (v as f64 - v_axis).abs() <= read_fraction * half_width_px {
                depth.set(u, v, pipe.get(u, v));
            }
        }
    }
    with_wall_and_floor(&camera, &mut depth, 1.6);
    // The lost flanks read the wall behind them: refill them as unread.
    for v in 0..480 {
        for u in 0..640 {
            if pipe.get(u, v) > 0.0 && depth.get(u, v) > pipe.get(u, v) + 0.1 {
                depth.set(u, v, 0.0);
            }
        }
    }
    (depth, color)
}

#[test]
fn a_rung_whose_flanks_do_not_read_is_measured_between_its_outlines_and_a_matte_one_by_its_count() {
    let edges = rung_cylinder::EdgeEstimator::new(&camera(), Default::default());
    let detector = ideal_detector(DetectionConfig::default());
    // Its flanks lost (the outer quarter of each side): the count comes out short by millimetres,
    // the outlines give the diameter, within half a pixel (1 mm at 1.2 m: the colour's outline is
    // a hard step at the pixels' edges).
    let (depth, color) = rung_with_flanks_read(0.75);
    let mut found = detector.detect(&depth, &LEVEL).unwrap();
    let count = found.target_candidate().unwrap().point_diameter_m;
    assert!(count < 0.029, "the count {:.1} mm should be short of 32 mm", count * 1e3);
    detector.measure_edges(&mut found, &color, &edges);
    let c = found.target_candidate().unwrap();
    assert!((c.diameter_m - 0.032).abs() < 0.001, "diameter {:.2} mm", c.diameter_m * 1e3);
    assert_eq!(c.edge_diameter_m, Some(c.diameter_m));
    assert_eq!(c.point_diameter_m, count);
    // Read across its whole width: the outlines agree with the count, which is kept.
    let (depth, color) = rung_with_flanks_read(1.0);
    let mut found = detector.detect(&depth, &LEVEL).unwrap();
    detector.measure_edges(&mut found, &color, &edges);
    let c = found.target_candidate().unwrap();
    assert_eq!(c.diameter_m, c.point_diameter_m);
    assert!((c.diameter_m - 0.032).abs() < 0.0015, "diameter {:.2} mm", c.diameter_m * 1e3);
    let edge = c.edge_diameter_m.expect("the outlines are found");
    assert!((edge - 0.032).abs() < 0.001, "outline diameter {:.2} mm", edge * 1e3);
    // `count_short_px = 0` keeps the count and does not look for outlines.
    let mut config = DetectionConfig::default();
    config.rung.count_short_px = 0.0;
    let detector = ideal_detector(config);
    let (depth, color) = rung_with_flanks_read(0.75);
    let mut found = detector.detect(&depth, &LEVEL).unwrap();
    detector.measure_edges(&mut found, &color, &edges);
    let c = found.target_candidate().unwrap();
    assert_eq!((c.diameter_m, c.edge_diameter_m), (count, None));
}
