//! A scene: primitives and lights in a world frame, and the camera's pose in it.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::shading::{Lighting, Material};
use crate::{Primitive, Shape};

/// Primitives and lighting in the world frame, seen by a camera at `camera_pose`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The camera's optical frame in the world (REP-103 optical axes: x right, y down,
    /// z forward): it maps optical-frame coordinates to world coordinates.
    pub camera_pose: Isometry3<f64>,
    /// What the scene holds.
    pub primitives: Vec<Primitive>,
    /// How it is lit.
    pub lighting: Lighting,
    /// Linear radiance of rays that hit nothing.
    pub background: [f64; 3],
}

impl Scene {
    /// An empty scene seen from `camera_pose`, with the default lighting.
    pub fn new(camera_pose: Isometry3<f64>) -> Self {
        Scene { camera_pose, primitives: Vec::new(), lighting: Lighting::default(), background: [0.05, 0.05, 0.05] }
    }

    /// The pose of a level camera at `height_m` above the world origin, looking along world +x
    /// (world z up): optical x = world -y, optical y = world -z, optical z = world +x.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// let pose = rung_sim::Scene::level_camera_pose(1.0);
    /// // A point 2 m ahead of the camera, 0.5 m below it.
    /// let world = pose * Point3::new(0.0, 0.5, 2.0);
    /// assert!((world - Point3::new(2.0, 0.0, 0.5)).norm() < 1e-12);
    /// ```
    pub fn level_camera_pose(height_m: f64) -> Isometry3<f64> {
        #[rustfmt::skip]
        let axes = Matrix3::new(
            0.0, 0.0, 1.0,
            -1.0, 0.0, 0.0,
            0.0, -1.0, 0.0,
        );
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
        Isometry3::from_parts(Translation3::new(0.0, 0.0, height_m), rotation)
    }

    /// Adds a primitive; returns its index (the id the renderer reports).
    pub fn add(&mut self, shape: Shape, material: Material) -> usize {
        self.primitives.push(Primitive { shape, material });
        self.primitives.len() - 1
    }

    /// The camera's position in the world.
    pub fn camera_position(&self) -> Point3<f64> {
        Point3::from(self.camera_pose.translation.vector)
    }

    /// A direction given in the optical frame, in the world frame.
    pub fn optical_to_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.camera_pose * v
    }
}
