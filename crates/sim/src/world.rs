//! The world of a hooking trial: a ladder scene of the detection protocol (rails, rungs, wall,
//! floor, distractors) with the robot's start pose, and the same geometry as collision
//! obstacles for the judge.
//!
//! Frames: the world is REP-105 `odom` at the start of the trial (odometry starts at the true
//! start pose, so the two agree until the base moves), z up. The ladder stands in front of the
//! robot: its foot line `start_distance_m` ahead of base_link, offset sideways and turned by the
//! protocol's lateral offset and heading.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rung_robot::parry_bridge::{distance, ParryShape};
use rung_robot::{Obstacle, Pose2};

use crate::{LadderProtocol, LadderScene, Shape, SimError};

/// One rung's true geometry in the world (m).
#[derive(Debug, Clone, PartialEq)]
pub struct RungGeometry {
    /// Index of the rung from the bottom.
    pub index: usize,
    /// The middle of its axis.
    pub centre: Point3<f64>,
    /// Unit axis.
    pub axis: Unit<Vector3<f64>>,
    /// Diameter (m).
    pub diameter_m: f64,
    /// Half its length (rail centre to rail centre).
    pub half_length_m: f64,
    /// Half its free length between the rails' inner faces: where a claw can hold it.
    pub free_half_length_m: f64,
}

impl RungGeometry {
    /// Distance (m) from `p` to the rung's axis line.
    pub fn distance_to_axis(&self, p: &Point3<f64>) -> f64 {
        let d = p - self.centre;
        (d - self.axis.into_inner() * self.axis.dot(&d)).norm()
    }
}

/// What a trial world holds.
#[derive(Debug, Clone)]
pub struct TrialWorld {
    /// The rendered scene; its camera pose is the robot's at the start.
    pub ladder: LadderScene,
    /// The rungs, bottom first.
    pub rungs: Vec<RungGeometry>,
    /// Everything the robot may touch, floor excluded (the wheels stand on it): `rung K`,
    /// `rail`, `wall`, and the distractors by kind.
    pub obstacles: Vec<Obstacle>,
    /// The true start pose of base_link (= odom at the start).
    pub start: Pose2,
}

/// Thickness (m) of the box that stands for the wall plane in collision checks.
const WALL_THICKNESS_M: f64 = 0.1;
/// Half the size (m) of the wall box along the wall.
const WALL_HALF_SIZE_M: f64 = 5.0;

/// An obstacle for a scene primitive; planes (not the floor) become a thick box behind them.
fn obstacle(name: String, shape: &Shape) -> Option<Obstacle> {
    match shape {
        Shape::Cylinder { center, axis, radius, half_length } => Some(Obstacle {
            name,
            shape: rung_robot::Shape::Cylinder { radius: *radius, half_length: *half_length },
            pose: Isometry3::from_parts(
                Translation3::from(center.coords),
                UnitQuaternion::rotation_between(&Vector3::z(), axis)
                    .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)),
            ),
        }),
        Shape::Cuboid { pose, half_extents } => {
            Some(Obstacle { name, shape: rung_robot::Shape::Box { half_extents: *half_extents }, pose: *pose })
        }
        Shape::Plane { point, normal } => {
            if normal.z.abs() > 0.9 {
                return None;
            }
            // The box's +x face is the plane (x and -x have no unique rotation between them).
            let rotation = UnitQuaternion::rotation_between(&Vector3::x(), normal)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
            let centre = point - normal.into_inner() * (0.5 * WALL_THICKNESS_M);
            Some(Obstacle {
                name,
                shape: rung_robot::Shape::Box {
                    half_extents: Vector3::new(0.5 * WALL_THICKNESS_M, WALL_HALF_SIZE_M, WALL_HALF_SIZE_M),
                },
                pose: Isometry3::from_parts(Translation3::from(centre.coords), rotation),
            })
        }
    }
}

impl TrialWorld {
    /// Trial `index` under `seed`: a ladder of `protocol` (whose distance, lateral offset and
    /// heading place the ladder relative to base_link), the camera where the robot carries it
    /// (`camera_in_base`: the optical frame in base_link, from the URDF).
    ///
    /// ```
    /// use rung_sim::{LadderProtocol, TrialWorld};
    /// let camera = rung_sim::mast_camera_pose(nalgebra::Point3::new(0.1, 0.0, 1.0), 0.0, 0.2, 0.0);
    /// let world = TrialWorld::generate(&LadderProtocol::default(), &camera, 3, 0).unwrap();
    /// assert!(world.start.theta.abs() <= 10f64.to_radians());
    /// assert!(world.obstacles.iter().any(|o| o.name == "wall"));
    /// assert_eq!(world.obstacles.iter().filter(|o| o.name.starts_with("rung ")).count(), world.rungs.len());
    /// ```
    pub fn generate(
        protocol: &LadderProtocol,
        camera_in_base: &Isometry3<f64>,
        seed: u64,
        index: usize,
    ) -> Result<TrialWorld, SimError> {
        let mut ladder = LadderScene::generate(protocol, seed, index)?;
        // The protocol turned its camera by the robot's heading; the robot stands at the origin.
        let forward = ladder.scene.camera_pose * Vector3::z();
        let start = Pose2::new(0.0, 0.0, forward.y.atan2(forward.x));
        ladder.scene.camera_pose = start.isometry() * camera_in_base;
        let mut names: Vec<Option<String>> = vec![None; ladder.scene.primitives.len()];
        for (k, &id) in ladder.rung_primitives.iter().enumerate() {
            names[id] = Some(format!("rung {k}"));
        }
        for (truth, ids) in ladder.truth.distractors.iter().zip(&ladder.distractor_primitives) {
            for &id in ids {
                names[id] = Some(truth.kind.clone());
            }
        }
        let mut obstacles = Vec::new();
        for (p, name) in ladder.scene.primitives.iter().zip(names) {
            let name =
                name.unwrap_or_else(|| if matches!(p.shape, Shape::Plane { .. }) { "wall" } else { "thing" }.into());
            obstacles.extend(obstacle(name, &p.shape));
        }
        let rungs = ladder
            .rung_primitives
            .iter()
            .zip(&ladder.truth.rungs)
            .enumerate()
            .filter_map(|(index, (&id, truth))| match ladder.scene.primitives[id].shape {
                Shape::Cylinder { center, axis, radius, half_length } => Some(RungGeometry {
                    index,
                    centre: center,
                    axis,
                    diameter_m: 2.0 * radius,
                    half_length_m: half_length,
                    free_half_length_m: 0.5 * (Vector3::from(truth.end_b_m) - Vector3::from(truth.end_a_m)).norm(),
                }),
                _ => None,
            })
            .collect();
        Ok(TrialWorld { ladder, rungs, obstacles, start })
    }

    /// This world on a floor that is not level: everything built to gravity (the ladder, the
    /// wall, the distractors) turned by `tilt` about the robot's start, the floor kept as the
    /// frame's z = 0: the robot stands on it, and its odometry and its URDF are the floor's.
    ///
    /// ```
    /// use nalgebra::{UnitQuaternion, Vector3};
    /// let camera = rung_sim::mast_camera_pose(nalgebra::Point3::new(0.1, 0.0, 1.0), 0.0, 0.2, 0.0);
    /// let level = rung_sim::TrialWorld::generate(&Default::default(), &camera, 3, 0).unwrap();
    /// let tilt = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 1f64.to_radians());
    /// let tilted = level.clone().on_floor_tilted(tilt);
    /// let (a, b) = (&level.rungs[2], &tilted.rungs[2]);
    /// assert!((tilt * a.centre - b.centre).norm() < 1e-12 && (tilt * a.axis.into_inner() - b.axis.into_inner()).norm() < 1e-12);
    /// // The floor stays where the robot's wheels are.
    /// let floor = |w: &rung_sim::TrialWorld| w.ladder.scene.primitives.iter().filter(|p| matches!(p.shape, rung_sim::Shape::Plane { normal, .. } if normal.z > 0.9)).count();
    /// assert_eq!(floor(&tilted), 1);
    /// assert!(tilted.ladder.scene.primitives.iter().zip(&level.ladder.scene.primitives).any(|(t, l)| t == l));
    /// ```
    pub fn on_floor_tilted(mut self, tilt: UnitQuaternion<f64>) -> TrialWorld {
        if tilt.angle() == 0.0 {
            return self;
        }
        let turn = Isometry3::from_parts(Translation3::identity(), tilt);
        for p in &mut self.ladder.scene.primitives {
            let floor = matches!(p.shape, Shape::Plane { normal, .. } if normal.z > 0.9);
            if !floor {
                p.shape = p.shape.transformed(&turn);
            }
        }
        for o in &mut self.obstacles {
            o.pose = turn * o.pose;
        }
        for r in &mut self.rungs {
            r.centre = tilt * r.centre;
            r.axis = tilt * r.axis;
        }
        self
    }

    /// The rung whose axis passes nearest `p`, and that distance (m).
    pub fn nearest_rung(&self, p: &Point3<f64>) -> Option<(&RungGeometry, f64)> {
        self.rungs
            .iter()
            .map(|r| {
                let along = r.axis.dot(&(p - r.centre)).abs();
                let beyond = (along - r.half_length_m).max(0.0);
                (r, r.distance_to_axis(p).hypot(beyond))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The object nearest `p`, and its distance (m; 0 inside it): a rung (`rung K`), a rail,
    /// the wall or a distractor, the floor left out.
    pub fn nearest_object(&self, p: &Point3<f64>) -> Option<(&Obstacle, f64)> {
        let point = ParryShape::new(&rung_robot::Shape::Sphere { radius: 1e-9 });
        let at = Isometry3::translation(p.x, p.y, p.z);
        self.obstacles
            .iter()
            .map(|o| (o, distance(&point, &at, &ParryShape::new(&o.shape), &o.pose)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The obstacle standing for rung `index`.
    pub fn rung_obstacle(&self, index: usize) -> Option<&Obstacle> {
        let name = format!("rung {index}");
        self.obstacles.iter().find(|o| o.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacles_match_the_rendered_primitives() {
        let camera = crate::mast_camera_pose(Point3::new(0.1, 0.0, 1.0), 0.0, 0.2, 0.0);
        let world = TrialWorld::generate(&LadderProtocol::default(), &camera, 5, 2).unwrap();
        for r in &world.rungs {
            let o = world.rung_obstacle(r.index).unwrap();
            // The obstacle's local z is the rung axis, its origin the centre.
            assert!((o.pose * Vector3::z() - r.axis.into_inner()).norm() < 1e-12);
            assert!((o.pose.translation.vector - r.centre.coords).norm() < 1e-12);
            assert!(
                matches!(o.shape, rung_robot::Shape::Cylinder { radius, .. } if (2.0 * radius - r.diameter_m).abs() < 1e-15)
            );
            let (nearest, d) = world.nearest_rung(&r.centre).unwrap();
            assert_eq!((nearest.index, d), (r.index, 0.0));
            // Between the rails' inner faces: shorter than rail centre to rail centre by a rail.
            assert!(r.free_half_length_m < r.half_length_m && r.free_half_length_m > r.half_length_m - 0.05);
        }
        // The wall box's front face is the rendered plane.
        let wall = world.obstacles.iter().find(|o| o.name == "wall").unwrap();
        let plane = world.ladder.scene.primitives.iter().find_map(|p| match p.shape {
            Shape::Plane { point, normal } if normal.z.abs() < 0.9 => Some((point, normal)),
            _ => None,
        });
        let (point, normal) = plane.unwrap();
        let front = wall.pose * Point3::new(0.5 * WALL_THICKNESS_M, 0.0, 0.0);
        assert!(normal.dot(&(front - point)).abs() < 1e-12);
        // A rung's centre is inside it; 40 mm above its axis, still nearest it; inside a
        // distractor, that one.
        for r in &world.rungs {
            let (inside, d) = world.nearest_object(&r.centre).unwrap();
            assert_eq!((inside.name.as_str(), d), (format!("rung {}", r.index).as_str(), 0.0));
            let above = r.centre + Vector3::new(0.0, 0.0, 0.04);
            let (near, d) = world.nearest_object(&above).unwrap();
            assert_eq!(near.name, format!("rung {}", r.index));
            assert!((d - (0.04 - 0.5 * r.diameter_m)).abs() < 1e-6, "{d}");
        }
        let others: Vec<&Obstacle> =
            world.obstacles.iter().filter(|o| !o.name.starts_with("rung ") && o.name != "wall").collect();
        assert!(!others.is_empty());
        for o in others {
            let (near, d) = world.nearest_object(&Point3::from(o.pose.translation.vector)).unwrap();
            assert_eq!((near.name.as_str(), d), (o.name.as_str(), 0.0));
        }
        // The camera is where the robot carries it.
        let expected = world.start.isometry() * camera;
        assert!((world.ladder.scene.camera_pose.translation.vector - expected.translation.vector).norm() < 1e-12);
    }
}
