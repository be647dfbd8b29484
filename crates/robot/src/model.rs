//! The kinematic tree read from a URDF and the forward kinematics of every link.

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;

use crate::chain::Chain;
use crate::errors::{Result, RobotError};
use crate::joint::Joint;
use crate::link::Link;
use crate::urdf;

/// The robot as a tree of links joined by joints, read from a URDF at run time.
#[derive(Clone, Debug)]
pub struct RobotModel {
    name: String,
    source: PathBuf,
    links: Vec<Link>,
    joints: Vec<Joint>,
    root: usize,
    /// Joints ordered so that every joint comes after the joint of its parent link.
    order: Vec<usize>,
    /// Movable joints in URDF order: the layout of a full joint-position vector.
    movable: Vec<usize>,
    /// For each joint, its slot in a joint-position vector.
    slot: Vec<Option<usize>>,
}

impl RobotModel {
    /// Reads the robot from a URDF file.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// assert_eq!(robot.root_link().name, "base_footprint");
    /// ```
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        Ok(Self::build(urdf::read_file(path)?, path.to_path_buf()))
    }

    /// Reads the robot from URDF text.
    ///
    /// ```
    /// let err = rung_robot::RobotModel::from_urdf_str("<robot name='r'><link name='a'>").unwrap_err();
    /// assert!(err.to_string().starts_with("cannot read URDF <string>"));
    /// ```
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        let path = urdf::memory_path();
        Ok(Self::build(urdf::read_str(text, &path)?, path))
    }

    fn build(p: urdf::Parsed, source: PathBuf) -> Self {
        let mut order = Vec::with_capacity(p.joints.len());
        let mut queue = std::collections::VecDeque::from([p.root]);
        while let Some(l) = queue.pop_front() {
            for &j in &p.links[l].child_joints {
                order.push(j);
                queue.push_back(p.joints[j].child);
            }
        }
        let movable: Vec<usize> = (0..p.joints.len()).filter(|&j| p.joints[j].is_movable()).collect();
        let mut slot = vec![None; p.joints.len()];
        for (s, &j) in movable.iter().enumerate() {
            slot[j] = Some(s);
        }
        Self { name: p.name, source, links: p.links, joints: p.joints, root: p.root, order, movable, slot }
    }

    /// The URDF robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file the model was read from (`<string>` for text).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// All links, in URDF order.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints, in URDF order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The root link (the frame every [`RobotModel::link_poses`] pose is expressed in).
    pub fn root_link(&self) -> &Link {
        &self.links[self.root]
    }

    /// The index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Result<usize> {
        self.links.iter().position(|l| l.name == name).ok_or_else(|| RobotError::UnknownLink { name: name.into() })
    }

    /// The movable joints, in the order of a full joint-position vector.
    pub fn movable_joints(&self) -> impl Iterator<Item = &Joint> {
        self.movable.iter().map(|&j| &self.joints[j])
    }

    /// The number of movable joints (the length of a full joint-position vector).
    pub fn dof(&self) -> usize {
        self.movable.len()
    }

    /// The slot of joint `joint` (a URDF-order index) in a full joint-position vector.
    pub fn slot_of(&self, joint: usize) -> Option<usize> {
        self.slot.get(joint).copied().flatten()
    }

    /// Checks a full joint-position vector: its length, finiteness and the limits.
    pub fn check_positions(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.movable.len() {
            return Err(RobotError::WrongJointCount { what: "the robot", expected: self.movable.len(), got: q.len() });
        }
        self.movable.iter().zip(q).try_for_each(|(&j, &v)| self.joints[j].check(v))
    }

    /// This model with each joint `joints[k]` (a URDF-order index) moved `errors[k]` (m) farther
    /// from its parent along the line between them: the links as built, longer or shorter than
    /// the URDF says. A joint at its parent's origin has no length to err and stays.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let joint1 = robot.joints().iter().position(|j| j.name == "joint1").unwrap();
    /// let built = robot.with_link_length_errors(&[joint1], &[0.001]);
    /// let tcp = |m: &rung_robot::RobotModel| {
    ///     m.link_poses(&vec![0.0; m.dof()]).unwrap()[m.link_index("claw_tcp").unwrap()].translation.vector
    /// };
    /// // joint1 stands 0.126 m straight above its parent: the claw 1 mm higher.
    /// assert!((tcp(&built) - tcp(&robot) - nalgebra::Vector3::new(0.0, 0.0, 0.001)).norm() < 1e-12);
    /// ```
    pub fn with_link_length_errors(&self, joints: &[usize], errors: &[f64]) -> RobotModel {
        let mut built = self.clone();
        for (&j, &e) in joints.iter().zip(errors) {
            if let Some(joint) = built.joints.get_mut(j) {
                let along = joint.origin.translation.vector;
                if along.norm() > 0.0 {
                    joint.origin.translation.vector += along.normalize() * e;
                }
            }
        }
        built
    }

    /// FK of every link: each link's frame in the root frame, indexed like [`RobotModel::links`].
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let poses = robot.link_poses(&vec![0.0; robot.dof()]).unwrap();
    /// let tcp = poses[robot.link_index("claw_tcp").unwrap()].translation.vector;
    /// // 0.15 + 0.030 + 0.195 + 0.063 + 0.123 + 0.06 ahead, 0.175 + 0.126 + 0.033 + 0.264 + 0.030 up
    /// assert!((tcp.x - 0.621).abs() < 1e-12 && tcp.y.abs() < 1e-12 && (tcp.z - 0.628).abs() < 1e-12);
    /// ```
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        let mut out = Vec::new();
        self.link_poses_into(q, &mut out)?;
        Ok(out)
    }

    /// Like [`RobotModel::link_poses`], reusing `out`'s storage.
    pub fn link_poses_into(&self, q: &[f64], out: &mut Vec<Isometry3<f64>>) -> Result<()> {
        self.check_positions(q)?;
        out.clear();
        out.resize(self.links.len(), Isometry3::identity());
        for &j in &self.order {
            let joint = &self.joints[j];
            let value = self.slot[j].map_or(0.0, |s| q[s]);
            out[joint.child] = joint.apply(&out[joint.parent], value);
        }
        Ok(())
    }

    /// The serial chain of joints from link `root` down to link `tip`.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let arm = robot.chain("base_link", "claw_tcp").unwrap();
    /// assert_eq!(arm.dof(), 6);
    /// ```
    pub fn chain(&self, root: &str, tip: &str) -> Result<Chain> {
        let r = self.link_index(root)?;
        let t = self.link_index(tip)?;
        let mut path = Vec::new();
        let mut l = t;
        while l != r {
            match self.links[l].parent_joint {
                Some(j) => {
                    path.push(j);
                    l = self.joints[j].parent;
                }
                None => return Err(RobotError::NotAChain { root: root.into(), tip: tip.into() }),
            }
        }
        path.reverse();
        Ok(Chain::from_path(self, root, tip, &path))
    }

    /// Pairs of links (by index) joined directly by a joint, both carrying collision shapes,
    /// plus pairs joined through links without shapes: the pairs a URDF user expects
    /// self-collision checks to ignore.
    pub fn adjacent_link_pairs(&self) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for (c, link) in self.links.iter().enumerate() {
            if link.collisions.is_empty() {
                continue;
            }
            // Walk up through links without geometry to the first ancestor that has some.
            let mut l = c;
            while let Some(j) = self.links[l].parent_joint {
                l = self.joints[j].parent;
                if !self.links[l].collisions.is_empty() {
                    pairs.push((l.min(c), l.max(c)));
                    break;
                }
            }
        }
        pairs.sort_unstable();
        pairs
    }
}
