//! The claw's registration in a depth image: a block the size of the claw's plate, 0.5 m ahead
//! and turned so that three of its faces are seen, traced where it truly is, and
//! registered against where the arm's model expects it.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rung_hook::{register_claw, ClawPart, ClawSighting, HookConfig};
use rung_rgbd::{CameraModel, DepthImage};
use rung_robot::Shape;

const HALF: Vector3<f64> = Vector3::new(0.05, 0.04, 0.015);

fn camera() -> CameraModel {
    CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5)
}

/// Where the arm's model puts the block (camera frame): 0.5 m ahead, turned 40 deg toward the
/// camera and 30 deg about its height, so that three of its faces are seen.
fn expected() -> Isometry3<f64> {
    let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 40f64.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 30f64.to_radians());
    Isometry3::from_parts(Translation3::new(0.01, 0.02, 0.5), turn)
}

/// The depth image of the block at `pose`: each pixel's ray against the box's slabs.
fn traced(pose: &Isometry3<f64>) -> DepthImage {
    let camera = camera();
    let mut depth = DepthImage::new(camera.width, camera.height);
    for v in 0..camera.height {
        for u in 0..camera.width {
            let (x, y) = camera.normalized(u as f64, v as f64);
            let (o, d) = (
                pose.inverse_transform_point(&Point3::origin()),
                pose.inverse_transform_vector(&Vector3::new(x, y, 1.0)),
            );
            let (mut enter, mut exit) = (0.0_f64, f64::INFINITY);
            for i in 0..3 {
                let (t0, t1) = ((-HALF[i] - o[i]) / d[i], (HALF[i] - o[i]) / d[i]);
                enter = enter.max(t0.min(t1));
                exit = exit.min(t0.max(t1));
            }
            if enter <= exit && enter > 0.0 {
                // The ray's depth is its parameter: its direction has z = 1.
                depth.set(u, v, enter as f32);
            }
        }
    }
    depth
}

/// The block registered when it truly lies at `truth` (camera frame) against `expected()`.
fn register(truth: &Isometry3<f64>) -> Result<ClawSighting, String> {
    let part = ClawPart { pose: expected(), shape: Shape::Box { half_extents: HALF }, fitted: true };
    register_claw(&traced(truth), &camera(), &[part], |_| false, &HookConfig::default().claw_look)
}

/// `expected()` turned by `angle_deg` about `axis` around its centre, then moved by `shift_m`.
fn moved(axis: Vector3<f64>, angle_deg: f64, shift_m: Vector3<f64>) -> Isometry3<f64> {
    let centre = expected().translation.vector;
    let turn = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle_deg.to_radians());
    let about_centre = Isometry3::from_parts(Translation3::from(centre + shift_m), turn) * Translation3::from(-centre);
    about_centre * expected()
}

#[test]
fn a_claw_turned_a_degree_is_found_turned_and_what_lies_beside_it_is_brought_back() {
    let truth = moved(Vector3::new(1.0, 0.3, 0.0), 1.0, Vector3::new(0.002, -0.003, 0.001));
    let seen = register(&truth).unwrap();
    let (axis, angle) = seen.rotation.axis_angle().unwrap();
    // The turn's prior keeps a few per cent of it.
    assert!((0.9..1.0).contains(&angle.to_degrees()), "turned {:.3} deg", angle.to_degrees());
    assert!(axis.dot(&Vector3::new(1.0, 0.3, 0.0).normalize()) > 0.98, "about {axis:?}");
    // A rung 10 cm below and 6 cm beyond the block, held with it: where the model has to reach
    // it, within a fraction of a millimetre, though the block's turn alone moved it 1.9 mm.
    let rung = expected() * Point3::new(0.0, -0.06, -0.1);
    let seen_at = truth * Point3::new(0.0, -0.06, -0.1);
    let back = seen.as_expected(&seen_at);
    assert!((back - rung).norm() < 3e-4, "{:.2} mm off", (back - rung).norm() * 1e3);
    // The offset at the block's centre alone (the registration before rotations were fitted)
    // misses the rung by the turn's lever.
    let shift_at_pivot = seen.offset;
    assert!((seen_at - shift_at_pivot - rung).norm() > 1.5e-3);
}

#[test]
fn a_claw_only_moved_is_found_not_turned() {
    let shift = Vector3::new(-0.004, 0.002, 0.003);
    let seen = register(&moved(Vector3::x(), 0.0, shift)).unwrap();
    assert!(seen.rotation.angle().to_degrees() < 0.05, "turned {:.3} deg", seen.rotation.angle().to_degrees());
    let centre = Point3::from(expected().translation.vector);
    assert!((seen.as_expected(&(centre + shift)) - centre).norm() < 2e-4);
    assert!(seen.points > 3000 && seen.rms_m < 1e-3, "{} readings, rms {} m", seen.points, seen.rms_m);
}

#[test]
fn a_claw_turned_beyond_what_the_errors_make_is_not_trusted() {
    let limit = HookConfig::default().claw_look.max_rotation_deg;
    let err = register(&moved(Vector3::y(), limit + 2.0, Vector3::zeros())).unwrap_err();
    assert!(err.contains("claw_look.max_rotation_deg"), "{err}");
    // Nothing near where the claw is expected: refused for want of readings.
    let away = Isometry3::translation(0.0, 0.0, 3.0) * expected();
    let err = register(&away).unwrap_err();
    assert!(err.contains("claw_look.min_points"), "{err}");
}
