//! URDF to model conversion: the only module that knows `urdf_rs`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::errors::{Result, RobotError};
use crate::joint::{Joint, JointKind, Limits};
use crate::link::{Collision, Link, Shape};

/// The links and joints read from a URDF, checked to form one tree.
pub(crate) struct Parsed {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub root: usize,
}

/// Reads and converts a URDF file.
pub(crate) fn read_file(path: &Path) -> Result<Parsed> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RobotError::UrdfRead { path: path.to_path_buf(), message: e.to_string() })?;
    read_str(&text, path)
}

/// Parses and converts URDF text; `path` only names the input in errors.
pub(crate) fn read_str(text: &str, path: &Path) -> Result<Parsed> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| RobotError::UrdfRead { path: path.to_path_buf(), message: one_line(&e.to_string()) })?;
    convert(&robot, path)
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The reason quotes the URDF's own names, which may hold line breaks: they are shown escaped, so
/// the message stays one line.
fn invalid(path: &Path, reason: String) -> RobotError {
    RobotError::UrdfInvalid { path: path.to_path_buf(), reason: reason.replace('\n', "\\n").replace('\r', "\\r") }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn finite_pose(p: &urdf_rs::Pose) -> bool {
    p.xyz.iter().chain(p.rpy.iter()).all(|v| v.is_finite())
}

fn shape(g: &urdf_rs::Geometry, link: &str, path: &Path) -> Result<Shape> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let bad =
        |what: &str| invalid(path, format!("link `{link}` has a {what} with a size that is not positive and finite"));
    match g {
        urdf_rs::Geometry::Box { size } => {
            if size.iter().all(|&v| positive(v)) {
                Ok(Shape::Box {
                    half_extents: Vector3::new(size[0], size[1], size[2]) * 0.5,
                })
            } else {
                Err(bad("box"))
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            if positive(*radius) && positive(*length) {
                Ok(Shape::Cylinder {
                    radius: *radius,
                    half_length: length * 0.5,
                })
            } else {
                Err(bad("cylinder"))
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            if positive(*radius) && positive(*length) {
                Ok(Shape::Capsule {
                    radius: *radius,
                    half_length: length * 0.5,
                })
            } else {
                Err(bad("capsule"))
            }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            if positive(*radius) {
                Ok(Shape::Sphere { radius: *radius })
            } else {
                Err(bad("sphere"))
            }
        }
        urdf_rs::Geometry::Mesh { filename, .. } => Err(invalid(
            path,
            format!("link `{link}` has mesh collision geometry `{filename}`; only box, cylinder, sphere and capsule are supported"),
        )),
    }
}

fn convert(robot: &urdf_rs::Robot, path: &Path) -> Result<Parsed> {
    if robot.links.is_empty() {
        return Err(invalid(path, "the robot has no <link>".into()));
    }
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut links = Vec::with_capacity(robot.links.len());
    for (i, l) in robot.links.iter().enumerate() {
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(invalid(path, format!("link `{}` is defined twice", l.name)));
        }
        let mut collisions = Vec::with_capacity(l.collision.len());
        for c in &l.collision {
            if !finite_pose(&c.origin) {
                return Err(invalid(path, format!("link `{}` has a collision origin that is not finite", l.name)));
            }
            collisions.push(Collision {
                name: c.name.clone(),
                origin: pose(&c.origin),
                shape: shape(&c.geometry, &l.name, path)?,
            });
        }
        links.push(Link { name: l.name.clone(), collisions, parent_joint: None, child_joints: Vec::new() });
    }

    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut joints = Vec::with_capacity(robot.joints.len());
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(invalid(path, format!("joint `{}` is defined twice", j.name)));
        }
        let find = |name: &str| {
            index
                .get(name)
                .copied()
                .ok_or_else(|| invalid(path, format!("joint `{}` names link `{name}`, which is not defined", j.name)))
        };
        let parent = find(&j.parent.link)?;
        let child = find(&j.child.link)?;
        if parent == child {
            return Err(invalid(path, format!("joint `{}` joins link `{}` to itself", j.name, j.parent.link)));
        }
        if j.mimic.is_some() {
            return Err(invalid(path, format!("joint `{}` is a mimic joint; mimic joints are not supported", j.name)));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(invalid(
                    path,
                    format!(
                        "joint `{}` has type {other:?}; only fixed, revolute, continuous and prismatic are supported",
                        j.name
                    ),
                ))
            }
        };
        if !finite_pose(&j.origin) {
            return Err(invalid(path, format!("joint `{}` has an origin that is not finite", j.name)));
        }
        let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
        let axis = if kind == JointKind::Fixed {
            Vector3::x_axis()
        } else {
            let n = a.norm();
            if !n.is_finite() || n < 1e-12 {
                return Err(invalid(path, format!("joint `{}` has a zero or non-finite axis", j.name)));
            }
            Unit::new_normalize(a)
        };
        let velocity = if j.limit.velocity > 0.0 { j.limit.velocity } else { f64::INFINITY };
        let limits = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                let l = &j.limit;
                if l.lower == 0.0 && l.upper == 0.0 && l.velocity == 0.0 {
                    return Err(invalid(path, format!("joint `{}` is {kind:?} but has no <limit>", j.name)));
                }
                if !(l.lower.is_finite() && l.upper.is_finite() && l.lower <= l.upper) {
                    return Err(invalid(
                        path,
                        format!(
                            "joint `{}` has limits [{}, {}]; lower must be finite and not above upper",
                            j.name, l.lower, l.upper
                        ),
                    ));
                }
                Limits { lower: l.lower, upper: l.upper, velocity }
            }
            JointKind::Continuous | JointKind::Fixed => {
                Limits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity }
            }
        };
        if links[child].parent_joint.is_some() {
            return Err(invalid(path, format!("link `{}` is the child of more than one joint", j.child.link)));
        }
        links[child].parent_joint = Some(ji);
        links[parent].child_joints.push(ji);
        joints.push(Joint { name: j.name.clone(), kind, origin: pose(&j.origin), axis, limits, parent, child });
    }

    let roots: Vec<usize> = (0..links.len()).filter(|&i| links[i].parent_joint.is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(invalid(path, "every link has a parent: the joints form a cycle".into())),
        many => {
            let names: Vec<&str> = many.iter().map(|&i| links[i].name.as_str()).collect();
            return Err(invalid(
                path,
                format!("the tree has {} roots ({}); join them with joints", many.len(), names.join(", ")),
            ));
        }
    };
    // Every link must hang below the root (a cycle elsewhere would leave some unreached).
    let mut seen = vec![false; links.len()];
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        seen[l] = true;
        stack.extend(links[l].child_joints.iter().map(|&j| joints[j].child));
    }
    if let Some(l) = seen.iter().position(|s| !s) {
        return Err(invalid(path, format!("link `{}` is on a cycle of joints", links[l].name)));
    }
    Ok(Parsed { name: robot.name.clone(), links, joints, root })
}

/// The name used in errors for URDF text parsed from memory.
pub(crate) fn memory_path() -> PathBuf {
    PathBuf::from("<string>")
}
