//! The obstacle scene file `rung check` re-validates plans against and `rung trials` writes for
//! each failure: TOML, one `[[obstacle]]` table per primitive, in odom, metres and radians.
//!
//! ```toml
//! [[obstacle]]
//! name = "rung 2"
//! shape = "cylinder"        # cylinder | capsule (along local z) | box | sphere
//! radius_m = 0.016
//! length_m = 0.45           # cylinder and capsule (capsule: between the cap centres)
//! xyz_m = [1.0, 0.0, 0.8]
//! rpy_rad = [1.5708, 0.0, 0.0]
//!
//! [[obstacle]]
//! name = "wall"
//! shape = "box"
//! size_m = [0.1, 10.0, 10.0]
//! xyz_m = [1.6, 0.0, 0.0]
//! rpy_rad = [0.0, 0.0, 0.0]
//! ```

use std::path::Path;

use nalgebra::Vector3;
use rung_robot::{pose_from_xyz_rpy, rpy, Obstacle, Shape};
use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleRecord {
    name: String,
    shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size_m: Option<[f64; 3]>,
    xyz_m: [f64; 3],
    rpy_rad: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneRecord {
    #[serde(default)]
    obstacle: Vec<ObstacleRecord>,
}

fn invalid(what: &str, message: String) -> PlanError {
    PlanError::Io { action: "read", what: what.into(), message }
}

/// Parses a scene file's text; `what` names it in errors.
///
/// ```
/// let text = "[[obstacle]]\nname = \"ball\"\nshape = \"sphere\"\nradius_m = 0.1\nxyz_m = [1, 0, 0.5]\nrpy_rad = [0, 0, 0]\n";
/// let obstacles = rung_plan::parse_scene(text, "scene").unwrap();
/// assert_eq!(obstacles[0].name, "ball");
/// assert!(rung_plan::parse_scene("[[obstacle]]\nname = \"x\"\nshape = \"cone\"\nxyz_m = [0, 0, 0]\nrpy_rad = [0, 0, 0]\n", "scene")
///     .unwrap_err().to_string().contains("cone"));
/// ```
pub fn parse_scene(text: &str, what: &str) -> Result<Vec<Obstacle>> {
    let record: SceneRecord = toml::from_str(text)
        .map_err(|e| invalid(what, e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")))?;
    record
        .obstacle
        .into_iter()
        .map(|o| {
            let need = |v: Option<f64>, field: &str| {
                v.filter(|x| x.is_finite() && *x > 0.0).ok_or_else(|| {
                    invalid(what, format!("obstacle `{}` ({}) needs a positive `{field}`", o.name, o.shape))
                })
            };
            let shape = match o.shape.as_str() {
                "cylinder" => Shape::Cylinder {
                    radius: need(o.radius_m, "radius_m")?,
                    half_length: 0.5 * need(o.length_m, "length_m")?,
                },
                "capsule" => Shape::Capsule {
                    radius: need(o.radius_m, "radius_m")?,
                    half_length: 0.5 * need(o.length_m, "length_m")?,
                },
                "sphere" => Shape::Sphere { radius: need(o.radius_m, "radius_m")? },
                "box" => {
                    let s = o.size_m.filter(|s| s.iter().all(|x| x.is_finite() && *x > 0.0)).ok_or_else(|| {
                        invalid(what, format!("obstacle `{}` (box) needs `size_m` = three positive sizes", o.name))
                    })?;
                    Shape::Box { half_extents: Vector3::from(s) * 0.5 }
                }
                other => {
                    return Err(invalid(
                        what,
                        format!("obstacle `{}` has shape `{other}`; give cylinder, capsule, box or sphere", o.name),
                    ))
                }
            };
            if !o.xyz_m.iter().chain(&o.rpy_rad).all(|v| v.is_finite()) {
                return Err(invalid(what, format!("obstacle `{}` has a non-finite pose", o.name)));
            }
            let [x, y, z] = o.xyz_m;
            let [r, p, yaw] = o.rpy_rad;
            Ok(Obstacle { name: o.name, shape, pose: pose_from_xyz_rpy(x, y, z, r, p, yaw) })
        })
        .collect()
}

/// Reads a scene file.
pub fn read_scene(path: &Path) -> Result<Vec<Obstacle>> {
    let text = std::fs::read_to_string(path).map_err(|e| PlanError::Io {
        action: "read",
        what: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_scene(&text, &path.display().to_string())
}

/// The scene file text for `obstacles`.
///
/// ```
/// use rung_robot::{pose_from_xyz_rpy, Obstacle, Shape};
/// let rung = Obstacle {
///     name: "rung 0".into(),
///     shape: Shape::Cylinder { radius: 0.016, half_length: 0.2 },
///     pose: pose_from_xyz_rpy(1.0, 0.0, 0.8, 1.5, 0.0, 0.1),
/// };
/// let back = rung_plan::parse_scene(&rung_plan::scene_text(&[rung.clone()]), "scene").unwrap();
/// assert_eq!(back[0].shape, rung.shape);
/// assert!((back[0].pose.translation.vector - rung.pose.translation.vector).norm() < 1e-12);
/// assert!(back[0].pose.rotation.angle_to(&rung.pose.rotation) < 1e-9);
/// ```
pub fn scene_text(obstacles: &[Obstacle]) -> String {
    let obstacle = obstacles
        .iter()
        .map(|o| {
            let (r, p, y) = rpy(&o.pose.rotation);
            let t = o.pose.translation.vector;
            let mut rec = ObstacleRecord {
                name: o.name.clone(),
                shape: String::new(),
                radius_m: None,
                length_m: None,
                size_m: None,
                xyz_m: [t.x, t.y, t.z],
                rpy_rad: [r, p, y],
            };
            match o.shape {
                Shape::Cylinder { radius, half_length } | Shape::Capsule { radius, half_length } => {
                    rec.shape = if matches!(o.shape, Shape::Cylinder { .. }) { "cylinder" } else { "capsule" }.into();
                    rec.radius_m = Some(radius);
                    rec.length_m = Some(2.0 * half_length);
                }
                Shape::Sphere { radius } => {
                    rec.shape = "sphere".into();
                    rec.radius_m = Some(radius);
                }
                Shape::Box { half_extents } => {
                    rec.shape = "box".into();
                    rec.size_m = Some((half_extents * 2.0).into());
                }
            }
            rec
        })
        .collect();
    toml::to_string(&SceneRecord { obstacle }).unwrap_or_default()
}
