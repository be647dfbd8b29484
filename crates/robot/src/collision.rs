//! Collision shapes placed by FK: self-collision (adjacent links ignored) and checks against
//! obstacles given as primitives.

use nalgebra::Isometry3;

use crate::errors::{Result, RobotError};
use crate::link::Shape;
use crate::model::RobotModel;
use crate::parry_bridge::{self, ParryShape};

/// A primitive obstacle in the robot's root frame (for example a ladder rung or rail).
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// A name for reports.
    pub name: String,
    /// The primitive (cylinders along their local z, like URDF).
    pub shape: Shape,
    /// Its pose in the root frame.
    pub pose: Isometry3<f64>,
}

#[derive(Clone, Debug)]
struct Element {
    link: usize,
    origin: Isometry3<f64>,
    radius: f64,
    parry: ParryShape,
}

/// A contact found by a check: two link names (or a link and an obstacle).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Contact {
    /// The first link.
    pub first: String,
    /// The second link or the obstacle.
    pub second: String,
}

/// The robot's collision primitives and the pairs to test for self-collision.
#[derive(Clone, Debug)]
pub struct CollisionModel {
    elements: Vec<Element>,
    link_names: Vec<String>,
    /// Element pairs that belong to non-adjacent links.
    pairs: Vec<(usize, usize)>,
}

impl CollisionModel {
    /// Collects every link's collision primitives; self-collision ignores the pairs of
    /// [`RobotModel::adjacent_link_pairs`].
    pub fn new(model: &RobotModel) -> Self {
        let mut elements = Vec::new();
        for (l, link) in model.links().iter().enumerate() {
            for c in &link.collisions {
                elements.push(Element {
                    link: l,
                    origin: c.origin,
                    radius: c.shape.bounding_radius(),
                    parry: ParryShape::new(&c.shape),
                });
            }
        }
        let ignored = model.adjacent_link_pairs();
        let mut pairs = Vec::new();
        for a in 0..elements.len() {
            for b in a + 1..elements.len() {
                let (la, lb) = (elements[a].link, elements[b].link);
                if la != lb && ignored.binary_search(&(la.min(lb), la.max(lb))).is_err() {
                    pairs.push((a, b));
                }
            }
        }
        Self { elements, link_names: model.links().iter().map(|l| l.name.clone()).collect(), pairs }
    }

    /// How many primitive pairs a self-collision check tests.
    pub fn pair_count(&self) -> usize {
        self.pairs.len()
    }

    fn placed(&self, e: &Element, link_poses: &[Isometry3<f64>]) -> Isometry3<f64> {
        link_poses[e.link] * e.origin
    }

    /// Every pair of non-adjacent links in contact for these link poses (from
    /// [`RobotModel::link_poses`]).
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let collisions = rung_robot::CollisionModel::new(&robot);
    /// let poses = robot.link_poses(&vec![0.0; robot.dof()]).unwrap();
    /// assert!(collisions.self_collisions(&poses).unwrap().is_empty());
    /// ```
    pub fn self_collisions(&self, link_poses: &[Isometry3<f64>]) -> Result<Vec<Contact>> {
        self.check_poses(link_poses)?;
        let mut out: Vec<Contact> = Vec::new();
        for &(a, b) in &self.pairs {
            let (ea, eb) = (&self.elements[a], &self.elements[b]);
            let (pa, pb) = (self.placed(ea, link_poses), self.placed(eb, link_poses));
            if (pa.translation.vector - pb.translation.vector).norm() > ea.radius + eb.radius {
                continue;
            }
            if parry_bridge::intersects(&ea.parry, &pa, &eb.parry, &pb) {
                let c = Contact { first: self.link_names[ea.link].clone(), second: self.link_names[eb.link].clone() };
                if !out.contains(&c) {
                    out.push(c);
                }
            }
        }
        Ok(out)
    }

    /// Whether any non-adjacent links touch.
    pub fn in_self_collision(&self, link_poses: &[Isometry3<f64>]) -> Result<bool> {
        self.check_poses(link_poses)?;
        Ok(self.pairs.iter().any(|&(a, b)| {
            let (ea, eb) = (&self.elements[a], &self.elements[b]);
            let (pa, pb) = (self.placed(ea, link_poses), self.placed(eb, link_poses));
            (pa.translation.vector - pb.translation.vector).norm() <= ea.radius + eb.radius
                && parry_bridge::intersects(&ea.parry, &pa, &eb.parry, &pb)
        }))
    }

    /// The links touching any obstacle, as (link, obstacle) contacts.
    ///
    /// ```
    /// use rung_robot::{CollisionModel, Obstacle, RobotModel, Shape, pose_from_xyz_rpy};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = RobotModel::from_urdf_file(path).unwrap();
    /// let collisions = CollisionModel::new(&robot);
    /// let poses = robot.link_poses(&vec![0.0; robot.dof()]).unwrap();
    /// // a rung along y through the throat's centre touches nothing; one 5 cm higher hits the upper tine
    /// let rung = |z| Obstacle {
    ///     name: "rung".into(),
    ///     shape: Shape::Cylinder { radius: 0.016, half_length: 0.2 },
    ///     pose: pose_from_xyz_rpy(0.621, 0.0, z, std::f64::consts::FRAC_PI_2, 0.0, 0.0),
    /// };
    /// assert!(collisions.obstacle_contacts(&poses, &[rung(0.628)]).unwrap().is_empty());
    /// assert_eq!(collisions.obstacle_contacts(&poses, &[rung(0.678)]).unwrap()[0].first, "claw_link");
    /// ```
    pub fn obstacle_contacts(&self, link_poses: &[Isometry3<f64>], obstacles: &[Obstacle]) -> Result<Vec<Contact>> {
        self.check_poses(link_poses)?;
        // Each element placed once, and the box around all their bounding spheres: most
        // obstacles of a scanned scene are rejected by it without a parry call.
        let placed: Vec<Isometry3<f64>> = self.elements.iter().map(|e| self.placed(e, link_poses)).collect();
        let (mut lo, mut hi) = (nalgebra::Vector3::repeat(f64::INFINITY), nalgebra::Vector3::repeat(f64::NEG_INFINITY));
        for (e, p) in self.elements.iter().zip(&placed) {
            let c = p.translation.vector;
            lo = lo.inf(&c.add_scalar(-e.radius));
            hi = hi.sup(&c.add_scalar(e.radius));
        }
        let mut out: Vec<Contact> = Vec::new();
        for o in obstacles {
            check_obstacle(o)?;
            let ro = o.shape.bounding_radius();
            let oc = o.pose.translation.vector;
            if (0..3).any(|k| oc[k] + ro < lo[k] || oc[k] - ro > hi[k]) {
                continue;
            }
            let mut po = None;
            for (e, pe) in self.elements.iter().zip(&placed) {
                if (pe.translation.vector - oc).norm() > e.radius + ro {
                    continue;
                }
                let po = po.get_or_insert_with(|| ParryShape::new(&o.shape));
                if parry_bridge::intersects(&e.parry, pe, po, &o.pose) {
                    let c = Contact { first: self.link_names[e.link].clone(), second: o.name.clone() };
                    if !out.contains(&c) {
                        out.push(c);
                    }
                }
            }
        }
        Ok(out)
    }

    /// The smallest distance (m) between the given links' primitives and an obstacle;
    /// `links` empty means every link. Infinite when no primitive is considered.
    pub fn distance_to(&self, link_poses: &[Isometry3<f64>], links: &[usize], obstacle: &Obstacle) -> Result<f64> {
        self.distance_below(link_poses, links, obstacle, f64::INFINITY)
    }

    /// [`CollisionModel::distance_to`] when it is below `limit`, else a distance of at least
    /// `limit`: a primitive whose bounding sphere lies `limit` or more from the obstacle's (or
    /// from the nearest primitive measured so far) is not measured, for the nearest of many
    /// obstacles.
    ///
    /// ```
    /// use rung_robot::{CollisionModel, Obstacle, RobotModel, Shape, pose_from_xyz_rpy};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = RobotModel::from_urdf_file(path).unwrap();
    /// let collisions = CollisionModel::new(&robot);
    /// let poses = robot.link_poses(&vec![0.0; robot.dof()]).unwrap();
    /// let ball = Obstacle { name: "ball".into(), shape: Shape::Sphere { radius: 0.05 }, pose: pose_from_xyz_rpy(3.0, 0.0, 0.5, 0.0, 0.0, 0.0) };
    /// let d = collisions.distance_to(&poses, &[], &ball).unwrap();
    /// assert_eq!(collisions.distance_below(&poses, &[], &ball, d + 1e-9).unwrap(), d);
    /// assert!(collisions.distance_below(&poses, &[], &ball, 0.5).unwrap() >= 0.5);
    /// ```
    pub fn distance_below(
        &self,
        link_poses: &[Isometry3<f64>],
        links: &[usize],
        obstacle: &Obstacle,
        limit: f64,
    ) -> Result<f64> {
        self.check_poses(link_poses)?;
        check_obstacle(obstacle)?;
        let (oc, ro) = (obstacle.pose.translation.vector, obstacle.shape.bounding_radius());
        let mut po = None;
        let mut nearest = f64::INFINITY;
        for e in self.elements.iter().filter(|e| links.is_empty() || links.contains(&e.link)) {
            let pe = self.placed(e, link_poses);
            if (pe.translation.vector - oc).norm() - e.radius - ro >= nearest.min(limit) {
                continue;
            }
            let po = po.get_or_insert_with(|| ParryShape::new(&obstacle.shape));
            nearest = nearest.min(parry_bridge::distance(&e.parry, &pe, po, &obstacle.pose));
        }
        Ok(nearest)
    }

    fn check_poses(&self, link_poses: &[Isometry3<f64>]) -> Result<()> {
        if link_poses.len() == self.link_names.len() {
            Ok(())
        } else {
            Err(RobotError::WrongLinkPoseCount { expected: self.link_names.len(), got: link_poses.len() })
        }
    }
}

fn check_obstacle(o: &Obstacle) -> Result<()> {
    let finite = o.pose.translation.vector.iter().chain(o.pose.rotation.coords.iter()).all(|v| v.is_finite());
    if o.shape.is_valid() && finite {
        Ok(())
    } else {
        Err(RobotError::InvalidObstacle { name: o.name.clone() })
    }
}
