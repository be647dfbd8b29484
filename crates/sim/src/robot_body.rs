//! The robot's own arm in the camera's view: its links' collision primitives (the URDF's boxes
//! and cylinders) placed by the arm's true joints on the base's true pose and added to the
//! scene the camera traces. Stowed for travel the arm is out of view; raised beside the rung
//! the claw is what the robot's last look registers.

use nalgebra::{Isometry3, Point3, Vector3};
use rung_robot::{RobotModel, Shape as LinkShape};

use crate::{Material, Primitive, Scene, Shape};

/// The arm's links as the renderer draws them.
#[derive(Debug, Clone)]
pub struct RobotBody {
    /// Per arm link: its index in the model and its primitives in the link frame.
    links: Vec<(usize, Vec<(Isometry3<f64>, LinkShape)>)>,
}

/// Painted aluminium and the claw's orange printed plastic are alike to the depth camera: a
/// light matte surface with a little sheen.
const BODY: Material = Material { albedo: [0.75, 0.45, 0.15], specular: 0.1, shininess: 16.0 };

impl RobotBody {
    /// The links `arm_links` of `model` (the ones that move with the arm's joints).
    pub fn new(model: &RobotModel, arm_links: &[usize]) -> Self {
        let links = arm_links
            .iter()
            .map(|&l| (l, model.links()[l].collisions.iter().map(|c| (c.origin, c.shape)).collect::<Vec<_>>()))
            .filter(|(_, shapes)| !shapes.is_empty())
            .collect();
        RobotBody { links }
    }

    /// `scene` with the arm drawn where `link_poses` (world, every link of the model) put it.
    /// Spheres and capsules, which the URDF does not use for the arm, are drawn as their
    /// bounding boxes.
    ///
    /// ```
    /// # let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    /// let model = rung_robot::RobotModel::from_urdf_file(root.join("urdf/rung_robot.urdf")).unwrap();
    /// let claw = model.link_index("claw_link").unwrap();
    /// let body = rung_sim::RobotBody::new(&model, &[claw]);
    /// let poses = model.link_poses(&vec![0.0; model.dof()]).unwrap();
    /// let scene = body.drawn_into(&rung_sim::Scene::new(nalgebra::Isometry3::identity()), &poses);
    /// // The claw's plate and two tines.
    /// assert_eq!(scene.primitives.len(), 3);
    /// ```
    pub fn drawn_into(&self, scene: &Scene, link_poses: &[Isometry3<f64>]) -> Scene {
        let mut scene = scene.clone();
        for (link, shapes) in &self.links {
            let Some(pose) = link_poses.get(*link) else { continue };
            for (origin, shape) in shapes {
                let at = pose * origin;
                let shape = match *shape {
                    LinkShape::Box { half_extents } => Shape::Cuboid { pose: at, half_extents },
                    LinkShape::Cylinder { radius, half_length } => Shape::Cylinder {
                        center: at * Point3::origin(),
                        axis: nalgebra::Unit::new_normalize(at * Vector3::z()),
                        radius,
                        half_length,
                    },
                    LinkShape::Sphere { radius } => Shape::Cuboid { pose: at, half_extents: Vector3::repeat(radius) },
                    LinkShape::Capsule { radius, half_length } => {
                        Shape::Cuboid { pose: at, half_extents: Vector3::new(radius, radius, half_length + radius) }
                    }
                };
                scene.primitives.push(Primitive { shape, material: BODY });
            }
        }
        scene
    }
}
