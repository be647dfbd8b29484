//! What the planner knows of the world besides the target rung, from the depth the camera
//! sees: the other rungs found as cylinders, everything else as occupied cubes, but for the
//! robot's own arm where the camera sees it (a claw stowed low comes into the image of a
//! camera mounted a degree down) and the flying pixels behind it.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rung_detect::Candidate;
use rung_rgbd::{CameraModel, DepthImage};
use rung_robot::{Obstacle, Shape};

use crate::{ClawPart, OccupancySettings};

/// The planner's obstacles from one frame seen from `camera_odom`: the `candidates` other than
/// the one at `target` as cylinders, the rest of the readings as occupied cubes (those near any
/// candidate left to its cylinder, and those on or behind the arm's parts `own_arm`, in odom).
pub fn planner_obstacles(
    depth: &DepthImage,
    camera: &CameraModel,
    camera_odom: &Isometry3<f64>,
    candidates: &[Candidate],
    target: &Point3<f64>,
    own_arm: &[ClawPart],
    settings: &OccupancySettings,
) -> Vec<Obstacle> {
    let mut out = candidate_obstacles(candidates, camera_odom, Some(target));
    let all = candidate_obstacles(candidates, camera_odom, None);
    out.extend(occupancy_obstacles(depth, camera, camera_odom, &all, own_arm, settings));
    out
}

/// Candidates as cylinder obstacles in odom for the planner, but for any whose centre lies
/// within 50 mm of `except` (the target: the planner models it itself).
pub fn candidate_obstacles(
    candidates: &[Candidate],
    camera_odom: &Isometry3<f64>,
    except: Option<&Point3<f64>>,
) -> Vec<Obstacle> {
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| except.is_none_or(|e| (camera_odom * c.center_m - e).norm() > 0.05))
        .map(|(i, c)| {
            let axis = camera_odom * c.axis.into_inner();
            let rotation =
                UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(UnitQuaternion::identity);
            Obstacle {
                name: format!("seen rung {i}"),
                shape: Shape::Cylinder { radius: 0.5 * c.diameter_m, half_length: 0.5 * c.extent_m },
                pose: Isometry3::from_parts((camera_odom * c.center_m).coords.into(), rotation),
            }
        })
        .collect()
}

/// The readings that fell in one cube: how many, and the box they span (odom).
#[derive(Clone, Copy, Debug)]
struct CubeReadings {
    count: usize,
    min: Vector3<f64>,
    max: Vector3<f64>,
}

impl CubeReadings {
    fn new(p: &Point3<f64>) -> Self {
        Self { count: 1, min: p.coords, max: p.coords }
    }

    fn add(&mut self, p: &Point3<f64>) {
        self.count += 1;
        self.min = self.min.inf(&p.coords);
        self.max = self.max.sup(&p.coords);
    }

    fn merge(&mut self, other: &CubeReadings) {
        self.count += other.count;
        self.min = self.min.inf(&other.min);
        self.max = self.max.sup(&other.max);
    }
}

/// The scene the camera sees, as box obstacles for the planner: the depth readings (every
/// `pixel_step`-th pixel of every `pixel_step`-th row) in odom, above the floor and within
/// `range_m` of the camera, binned in cubes of `voxel_m`; cubes with at least `min_points`
/// readings, merged into columns of consecutive cubes, each obstacle the box its readings span
/// grown by `box_padding_m` (a whole cube would reach up to its edge in front of a surface at
/// the cube's back: a rung's front seen 4 cm nearer than it is). Readings within
/// `clearance_m` of a rung's surface in `rungs` are left out: the rungs are obstacles of their
/// own; so are those whose sight line passes within `own_arm_margin_m` of the arm's parts
/// `own_arm` (odom, where the arm's model puts them): the arm itself and the flying pixels
/// that trail behind its outline, which would otherwise block every motion of the arm.
pub fn occupancy_obstacles(
    depth: &DepthImage,
    camera: &CameraModel,
    camera_odom: &Isometry3<f64>,
    rungs: &[Obstacle],
    own_arm: &[ClawPart],
    settings: &OccupancySettings,
) -> Vec<Obstacle> {
    let s = settings;
    let mut cubes: BTreeMap<(i32, i32, i32), CubeReadings> = BTreeMap::new();
    let step = s.pixel_step.max(1);
    let near_rung = |p: &Point3<f64>| {
        rungs.iter().any(|o| {
            let Shape::Cylinder { radius, half_length } = o.shape else { return false };
            let local = o.pose.inverse_transform_point(p);
            local.z.abs() <= half_length + s.clearance_m && local.coords.xy().norm() <= radius + s.clearance_m
        })
    };
    let eye = Point3::from(camera_odom.translation.vector);
    for v in (0..camera.height).step_by(step) {
        for u in (0..camera.width).step_by(step) {
            let z = depth.get(u, v) as f64;
            if z <= 0.0 || z > s.range_m || is_mixed_pixel(depth, u, v, step as u32, s.mixed_pixel_jump_m) {
                continue;
            }
            let p = camera_odom * camera.back_project(u as f64, v as f64, z);
            let on_arm = || own_arm.iter().any(|a| a.hides(&eye, &p, s.own_arm_margin_m));
            if p.z < s.floor_clearance_m || near_rung(&p) || on_arm() {
                continue;
            }
            let key =
                ((p.x / s.voxel_m).floor() as i32, (p.y / s.voxel_m).floor() as i32, (p.z / s.voxel_m).floor() as i32);
            cubes.entry(key).and_modify(|c| c.add(&p)).or_insert_with(|| CubeReadings::new(&p));
        }
    }
    // Columns: runs of consecutive occupied cubes in z (the map is sorted by x, y, then z).
    let mut out = Vec::new();
    let mut run: Option<((i32, i32, i32), CubeReadings)> = None;
    let flush = |(_, c): ((i32, i32, i32), CubeReadings), out: &mut Vec<Obstacle>| {
        let centre = 0.5 * (c.min + c.max);
        let half = 0.5 * (c.max - c.min) + Vector3::repeat(s.box_padding_m);
        out.push(Obstacle {
            name: format!("seen {:.2} {:.2} {:.2}", centre.x, centre.y, centre.z),
            shape: Shape::Box { half_extents: half },
            pose: Isometry3::translation(centre.x, centre.y, centre.z),
        });
    };
    for (&(i, j, k), c) in &cubes {
        if c.count < s.min_points {
            continue;
        }
        run = match run {
            Some(((ri, rj, rk), mut r)) if ri == i && rj == j && k == rk + 1 => {
                r.merge(c);
                Some(((i, j, k), r))
            }
            Some(r) => {
                flush(r, &mut out);
                Some(((i, j, k), *c))
            }
            None => Some(((i, j, k), *c)),
        };
    }
    if let Some(r) = run {
        flush(r, &mut out);
    }
    out
}

/// Whether the reading at `(u, v)` lies between two surfaces, off both its neighbours `step`
/// pixels away on one line (left and right, or above and below) by more than `jump_m` the same
/// way neither: a mixed (flying) pixel at a depth edge, not a surface.
fn is_mixed_pixel(depth: &DepthImage, u: u32, v: u32, step: u32, jump_m: f64) -> bool {
    let z = depth.get(u, v) as f64;
    let at = |du: i64, dv: i64| {
        let (x, y) = (u as i64 + du, v as i64 + dv);
        (x >= 0 && y >= 0 && (x as u32) < depth.width && (y as u32) < depth.height)
            .then(|| depth.get(x as u32, y as u32) as f64)
            .filter(|&d| d > 0.0)
    };
    let s = step.max(1) as i64;
    [((-s, 0), (s, 0)), ((0, -s), (0, s))].iter().any(|&(a, b)| match (at(a.0, a.1), at(b.0, b.1)) {
        (Some(za), Some(zb)) => {
            let (da, db) = (z - za, z - zb);
            da.abs() > jump_m && db.abs() > jump_m && da.signum() != db.signum()
        }
        _ => false,
    })
}
