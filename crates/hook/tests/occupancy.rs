//! The occupancy map the planner gets from one depth image: a wall 1.5 m ahead, a block of the
//! robot's own arm 0.5 m ahead with flying pixels trailing behind its outline, the floor.

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use rung_hook::{occupancy_obstacles, ClawPart, HookConfig};
use rung_rgbd::{CameraModel, DepthImage};
use rung_robot::{Obstacle, Shape};

/// The camera 1 m above the odom origin looking along +x (REP-103 optical frame: z ahead, x
/// right, y down).
fn camera_odom() -> Isometry3<f64> {
    let optical_to_odom = Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(optical_to_odom));
    Isometry3::from_parts(Vector3::new(0.0, 0.0, 1.0).into(), rotation)
}

const ARM_PIXELS: std::ops::Range<u32> = 28..36;

/// The wall at 1.5 m everywhere, but for a block of the arm 0.5 m ahead in the middle of the
/// image, ringed by one pixel of flying readings at 0.9 m, halfway to the wall.
fn scene() -> (CameraModel, DepthImage) {
    let camera = CameraModel::pinhole(64, 48, 57.0, 57.0, 31.5, 23.5);
    let mut depth = DepthImage::new(64, 48);
    for v in 0..48 {
        for u in 0..64 {
            let block = ARM_PIXELS.contains(&u) && (20..28).contains(&v);
            let ring = (27..37).contains(&u) && (19..29).contains(&v);
            depth.set(
                u,
                v,
                if block {
                    0.5
                } else if ring {
                    0.9
                } else {
                    1.5
                },
            );
        }
    }
    (camera, depth)
}

fn nearest_x(cubes: &[Obstacle]) -> f64 {
    cubes.iter().map(|o| o.pose.translation.vector.x).fold(f64::INFINITY, f64::min)
}

/// The arm's block where its model puts it: `offset_m` from where the camera sees it.
fn arm_part(offset_m: Vector3<f64>) -> ClawPart {
    let (camera, _) = scene();
    let centre = camera_odom() * camera.back_project(31.5, 23.5, 0.5);
    let at = centre.coords + Vector3::new(0.02, 0.0, 0.0) + offset_m;
    ClawPart {
        pose: Isometry3::translation(at.x, at.y, at.z),
        shape: Shape::Box { half_extents: Vector3::new(0.02, 0.035, 0.035) },
        fitted: true,
    }
}

fn settings() -> rung_hook::OccupancySettings {
    let mut s = HookConfig::default().occupancy;
    s.pixel_step = 1;
    s.min_points = 1;
    s
}

#[test]
fn the_arm_and_its_flying_pixels_are_obstacles_unless_the_arm_is_known() {
    let (camera, depth) = scene();
    let s = settings();
    let all = occupancy_obstacles(&depth, &camera, &camera_odom(), &[], &[], &s);
    // The block at 0.5 m and the flying pixels at 0.9 m come out as cubes in front of the wall.
    assert!(nearest_x(&all) < 0.55, "nearest cube at {:.3} m", nearest_x(&all));
    assert!(all.iter().any(|o| (0.85..0.95).contains(&o.pose.translation.vector.x)));
    // Told where the arm is, 25 mm off where it is seen (within the 40 mm margin): only the
    // wall is left, all of it away from the arm's outline.
    let part = arm_part(Vector3::new(0.0, 0.015, -0.02));
    let own = occupancy_obstacles(&depth, &camera, &camera_odom(), &[], &[part], &s);
    assert!(nearest_x(&own) > 1.45, "nearest cube at {:.3} m", nearest_x(&own));
    let beside = |cubes: &[Obstacle]| {
        let mut wall: Vec<String> = cubes
            .iter()
            .filter(|o| o.pose.translation.vector.x > 1.45 && o.pose.translation.vector.y.abs() > 0.3)
            .map(|o| format!("{:?} {:?}", o.pose.translation.vector.as_slice(), o.shape))
            .collect();
        wall.sort();
        wall
    };
    assert!(beside(&all).len() > 10);
    assert_eq!(beside(&own), beside(&all));
}

#[test]
fn an_arm_model_far_from_what_is_seen_leaves_the_readings() {
    let (camera, depth) = scene();
    let s = settings();
    // The model 0.3 m to the side: the block is something else, and stays an obstacle.
    let part = arm_part(Vector3::new(0.0, 0.3, 0.0));
    let cubes = occupancy_obstacles(&depth, &camera, &camera_odom(), &[], &[part], &s);
    assert!(nearest_x(&cubes) < 0.55, "nearest cube at {:.3} m", nearest_x(&cubes));
}

#[test]
fn the_floor_and_far_readings_are_not_obstacles() {
    let camera = CameraModel::pinhole(64, 48, 57.0, 57.0, 31.5, 23.5);
    let mut depth = DepthImage::new(64, 48);
    let s = settings();
    // Every pixel on the floor plane z = 0 (rays below the horizon), or farther than the range.
    let pose = camera_odom();
    for v in 0..48 {
        for u in 0..64 {
            let ray = pose.rotation * camera.back_project(u as f64, v as f64, 1.0).coords;
            let z = if ray.z < -1e-3 { -1.0 / ray.z } else { s.range_m + 1.0 };
            depth.set(u, v, z.min(s.range_m + 1.0) as f32);
        }
    }
    let cubes = occupancy_obstacles(&depth, &camera, &pose, &[], &[], &s);
    assert!(cubes.is_empty(), "{} cubes, the first at {:?}", cubes.len(), cubes.first().map(|o| o.pose.translation));
}

#[test]
fn the_obstacles_hug_the_surface_they_were_seen_on() {
    // A wall 1.49 m ahead: in the cubes from 1.45 to 1.50 m, 4 cm of whose depth lie in front of it.
    let camera = CameraModel::pinhole(64, 48, 57.0, 57.0, 31.5, 23.5);
    let mut depth = DepthImage::new(64, 48);
    let wall_x = 1.49;
    // The camera looks along +x: the wall's depth is its distance at every pixel.
    for v in 0..48 {
        for u in 0..64 {
            depth.set(u, v, wall_x as f32);
        }
    }
    let s = settings();
    let boxes = occupancy_obstacles(&depth, &camera, &camera_odom(), &[], &[], &s);
    assert!(boxes.len() > 10);
    let pad = s.box_padding_m;
    for o in &boxes {
        let Shape::Box { half_extents } = o.shape else { panic!("{o:?} is not a box") };
        let x = o.pose.translation.vector.x;
        // Each box spans the wall's readings grown by the padding, not its whole cube.
        assert!((x - half_extents.x - (wall_x - pad)).abs() < 1e-4, "front at {:.4} m", x - half_extents.x);
        assert!((x + half_extents.x - (wall_x + pad)).abs() < 1e-4, "back at {:.4} m", x + half_extents.x);
        assert!(half_extents.y <= 0.5 * s.voxel_m + pad + 1e-9, "{half_extents:?}");
    }
    // Every reading lies inside a box.
    let pose = camera_odom();
    for v in (0..48).step_by(s.pixel_step) {
        for u in (0..64).step_by(s.pixel_step) {
            let p = pose * camera.back_project(u as f64, v as f64, depth.get(u, v) as f64);
            let inside = boxes.iter().any(|o| {
                let Shape::Box { half_extents } = o.shape else { return false };
                let d = p.coords - o.pose.translation.vector;
                d.iter().zip(half_extents.iter()).all(|(a, h)| a.abs() <= h + 1e-9)
            });
            assert!(inside, "reading at {p:?} outside every box");
        }
    }
}
