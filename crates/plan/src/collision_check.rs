//! Collision checks of every link's URDF primitives along a motion: self-collision and the
//! obstacles through `rung_robot::CollisionModel` (parry), the claw's boxes against the target
//! rung box by box (this crate's parry bridge), at a stated resolution.
//!
//! The target rung is modelled twice: an **envelope** cylinder of radius
//! `d/2 + sigma_factor (centre std + diameter std / 2)` that no link and no tine may touch (the
//! lower tine may during the lift: the rung is meant to come to rest on it), and the **nominal**
//! cylinder of radius `d/2` that the throat bottom may press into by at most
//! `max_bottom_interference_m`.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rung_robot::{Chain, CollisionModel, Obstacle, Pose2, RobotModel, Shape};

use crate::claw::{ClawGeometry, ClawPart};
use crate::error::{PlanError, Result};
use crate::estimate::RungEstimate;
use crate::phase::Phase;
use rung_robot::parry_bridge::{self, ParryShape};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TargetRole {
    /// No link or tine may touch it (the lower tine may during the lift); the throat bottom is
    /// left to the nominal body.
    Envelope,
    /// Only the throat bottom is checked, with the interference allowance.
    Nominal,
}

#[derive(Clone, Debug)]
pub(crate) struct TargetBody {
    pub(crate) obstacle: Obstacle,
    parry: ParryShape,
    role: TargetRole,
}

/// The world a motion is checked against, in the odom frame.
#[derive(Clone, Debug)]
pub(crate) struct Scene {
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) targets: Vec<TargetBody>,
    bottom_allowance_m: f64,
}

/// The numbers that define the target rung's models and the recognition of caller obstacles.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TargetRules {
    pub(crate) sigma_factor: f64,
    pub(crate) half_length_m: f64,
    pub(crate) match_distance_m: f64,
    pub(crate) match_angle_rad: f64,
    pub(crate) bottom_allowance_m: f64,
}

fn axis_pose(centre: &Vector3<f64>, axis: &Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    Isometry3::from_parts(Translation3::from(*centre), rot)
}

/// Whether `o` is a cylinder or capsule lying where the estimate says the rung is.
fn is_target(o: &Obstacle, estimate: &RungEstimate, rules: &TargetRules) -> bool {
    let radius = match o.shape {
        Shape::Cylinder { radius, .. } | Shape::Capsule { radius, .. } => radius,
        _ => return false,
    };
    let axis = o.pose.rotation * Vector3::z();
    let to_centre = estimate.centre.coords - o.pose.translation.vector;
    let off_axis = (to_centre - axis * axis.dot(&to_centre)).norm();
    let angle = axis.dot(&estimate.axis).abs().clamp(0.0, 1.0).acos();
    off_axis <= radius + rules.match_distance_m && angle <= rules.match_angle_rad
}

impl Scene {
    /// The planner's scene: the target modelled from the estimate; caller obstacles recognised as
    /// the target are dropped (`keep_recognised` false) or checked as target bodies too (true:
    /// `check_plan` against a true scene).
    pub(crate) fn new(
        estimate: &RungEstimate,
        obstacles: &[Obstacle],
        rules: &TargetRules,
        keep_recognised: bool,
    ) -> Self {
        let r = 0.5 * estimate.diameter_m;
        let envelope = r + rules.sigma_factor * (estimate.centre_std_m + 0.5 * estimate.diameter_std_m);
        let pose = axis_pose(&estimate.centre.coords, &estimate.axis);
        let body = |name: &str, radius: f64, role| {
            let shape = Shape::Cylinder { radius, half_length: rules.half_length_m };
            TargetBody { obstacle: Obstacle { name: name.into(), shape, pose }, parry: ParryShape::new(&shape), role }
        };
        let mut targets = vec![
            body("target rung (estimate + uncertainty)", envelope, TargetRole::Envelope),
            body("target rung (estimate)", r, TargetRole::Nominal),
        ];
        let mut others = Vec::new();
        for o in obstacles {
            if is_target(o, estimate, rules) {
                if keep_recognised {
                    for role in [TargetRole::Envelope, TargetRole::Nominal] {
                        targets.push(TargetBody { obstacle: o.clone(), parry: ParryShape::new(&o.shape), role });
                    }
                }
            } else {
                others.push(o.clone());
            }
        }
        Self { obstacles: others, targets, bottom_allowance_m: rules.bottom_allowance_m }
    }

    /// How many caller obstacles are checked as the target.
    pub(crate) fn recognised_targets(&self) -> usize {
        (self.targets.len() - 2) / 2
    }
}

/// The contacts a motion may start in: where the arm already is, having got there, in a
/// model whose obstacles are seen with the camera's errors and whose arm has its own. Each is
/// excused from its motion's first configuration until the first one free of it; after that,
/// or for a contact that was not there at the start, the motion is refused as ever. The
/// default excuses nothing: a check against the world as it is.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct StartContacts {
    pairs: Vec<(String, String)>,
}

/// Checks configurations of the arm at a base pose.
pub(crate) struct Checker<'a> {
    pub(crate) model: &'a RobotModel,
    pub(crate) collisions: &'a CollisionModel,
    pub(crate) claw: &'a ClawGeometry,
    pub(crate) chain: &'a Chain,
    /// For each chain joint, its slot in the model's full joint vector.
    pub(crate) arm_slots: &'a [usize],
    pub(crate) joint_resolution_rad: f64,
    pub(crate) tcp_resolution_m: f64,
}

impl Checker<'_> {
    /// Link poses in the odom frame for arm joints `q` with the base at `base`.
    pub(crate) fn poses(&self, q: &[f64], base: &Isometry3<f64>, out: &mut Vec<Isometry3<f64>>) -> Result<()> {
        let mut full = vec![0.0; self.model.dof()];
        for (&s, &v) in self.arm_slots.iter().zip(q) {
            full[s] = v;
        }
        self.model.link_poses_into(&full, out)?;
        for p in out.iter_mut() {
            *p = base * *p;
        }
        Ok(())
    }

    /// The first contact at one configuration that `start` does not excuse: (robot link,
    /// other), or `None`. The contacts `start` excuses that are over are no longer excused.
    fn contact(
        &self,
        q: &[f64],
        base: &Isometry3<f64>,
        scene: &Scene,
        segment: Phase,
        poses: &mut Vec<Isometry3<f64>>,
        start: &mut StartContacts,
    ) -> Result<Option<(String, String)>> {
        if start.pairs.is_empty() {
            return Ok(self.contacts(q, base, scene, segment, poses, false)?.pop());
        }
        let now = self.contacts(q, base, scene, segment, poses, true)?;
        start.pairs.retain(|p| now.contains(p));
        Ok(now.into_iter().find(|c| !start.pairs.contains(c)))
    }

    /// The contacts at one configuration, (robot link, other): all of them, or only the first.
    fn contacts(
        &self,
        q: &[f64],
        base: &Isometry3<f64>,
        scene: &Scene,
        segment: Phase,
        poses: &mut Vec<Isometry3<f64>>,
        all: bool,
    ) -> Result<Vec<(String, String)>> {
        self.poses(q, base, poses)?;
        let mut found = Vec::new();
        let mut add = |pair: (String, String)| {
            found.push(pair);
            !all
        };
        for c in self.collisions.self_collisions(poses)? {
            if add((c.first, c.second)) {
                return Ok(found);
            }
        }
        for c in self.collisions.obstacle_contacts(poses, &scene.obstacles)? {
            if add((c.first, c.second)) {
                return Ok(found);
            }
        }
        let claw_name = &self.model.links()[self.claw.claw_link].name;
        let claw_pose = poses[self.claw.claw_link];
        for t in &scene.targets {
            if t.role == TargetRole::Envelope {
                let contacts = self.collisions.obstacle_contacts(poses, std::slice::from_ref(&t.obstacle))?;
                for c in contacts.into_iter().filter(|c| &c.first != claw_name) {
                    if add((c.first, c.second)) {
                        return Ok(found);
                    }
                }
            }
            for e in &self.claw.elements {
                let checked = match (t.role, e.part) {
                    (TargetRole::Envelope, ClawPart::ThroatBottom) => false,
                    (TargetRole::Envelope, ClawPart::LowerTine) => segment != Phase::Lift,
                    (TargetRole::Envelope, _) => true,
                    (TargetRole::Nominal, part) => part == ClawPart::ThroatBottom,
                };
                if !checked {
                    continue;
                }
                let pe = claw_pose * e.origin;
                let touching = match t.role {
                    TargetRole::Envelope => parry_bridge::intersects(&e.parry, &pe, &t.parry, &t.obstacle.pose),
                    TargetRole::Nominal => {
                        parry_bridge::penetration(&e.parry, &pe, &t.parry, &t.obstacle.pose) > scene.bottom_allowance_m
                    }
                };
                if touching && add((format!("{claw_name}/{}", e.name), t.obstacle.name.clone())) {
                    return Ok(found);
                }
            }
        }
        Ok(found)
    }

    /// The contacts of the arm held at `q` with the base at `base`, where the robot stands:
    /// excused while a motion from there leaves them ([`StartContacts`]).
    pub(crate) fn start_contacts(
        &self,
        q: &[f64],
        base: &Isometry3<f64>,
        scene: &Scene,
        segment: Phase,
    ) -> Result<StartContacts> {
        Ok(StartContacts { pairs: self.contacts(q, base, scene, segment, &mut Vec::new(), true)? })
    }

    /// Checks a joint path (straight lines in joint space between waypoints) at `base`,
    /// subdivided so that no joint moves more than the joint resolution and the TCP no more than
    /// the TCP resolution between checked configurations; returns how many were checked. The
    /// contacts `start` excuses are allowed until they are over.
    pub(crate) fn check_path(
        &self,
        waypoints: &[Vec<f64>],
        base: &Isometry3<f64>,
        scene: &Scene,
        segment: Phase,
        start: &mut StartContacts,
    ) -> Result<usize> {
        let mut poses = Vec::new();
        let mut checked = 0;
        let last = waypoints.len().saturating_sub(1).max(1) as f64;
        let collide =
            |pct: f64, (link, other): (String, String)| PlanError::Collision { segment, percent: pct, link, other };
        if let Some(first) = waypoints.first() {
            if let Some(hit) = self.contact(first, base, scene, segment, &mut poses, start)? {
                return Err(collide(0.0, hit));
            }
            checked += 1;
        }
        for (k, w) in waypoints.windows(2).enumerate() {
            let (a, b) = (&w[0], &w[1]);
            let dq = a.iter().zip(b).map(|(x, y)| (y - x).abs()).fold(0.0, f64::max);
            let chord = (self.chain.fk(b)?.translation.vector - self.chain.fk(a)?.translation.vector).norm();
            let n =
                ((dq / self.joint_resolution_rad).ceil().max((chord / self.tcp_resolution_m).ceil()) as usize).max(1);
            for i in 1..=n {
                let u = i as f64 / n as f64;
                let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + (y - x) * u).collect();
                if let Some(hit) = self.contact(&q, base, scene, segment, &mut poses, start)? {
                    return Err(collide(100.0 * (k as f64 + u) / last, hit));
                }
                checked += 1;
            }
        }
        Ok(checked)
    }

    /// Checks the base path with the arm held at `q`: at every sample that is `step_m` or
    /// `step_rad` away from the last checked one, and at the last; returns how many were checked.
    /// The contacts `start` excuses are allowed until they are over.
    pub(crate) fn check_base_path(
        &self,
        q: &[f64],
        path: &[Pose2],
        scene: &Scene,
        step_m: f64,
        step_rad: f64,
        start: &mut StartContacts,
    ) -> Result<usize> {
        let mut poses = Vec::new();
        let mut checked = 0;
        let mut last: Option<Pose2> = None;
        let n = path.len().saturating_sub(1).max(1) as f64;
        for (i, p) in path.iter().enumerate() {
            let due = match last {
                None => true,
                Some(l) => {
                    i + 1 == path.len()
                        || (p.x - l.x).hypot(p.y - l.y) >= step_m
                        || angle_diff(p.theta, l.theta).abs() >= step_rad
                }
            };
            if !due {
                continue;
            }
            last = Some(*p);
            if let Some((link, other)) = self.contact(q, &p.isometry(), scene, Phase::BasePath, &mut poses, start)? {
                return Err(PlanError::Collision {
                    segment: Phase::BasePath,
                    percent: 100.0 * i as f64 / n,
                    link,
                    other,
                });
            }
            checked += 1;
        }
        Ok(checked)
    }

    /// The smallest distance (m) from `links` (all when empty) to any obstacle or target body
    /// of the scene, and that obstacle's name.
    pub(crate) fn min_distance(
        &self,
        q: &[f64],
        base: &Isometry3<f64>,
        scene: &Scene,
        links: &[usize],
        with_targets: bool,
    ) -> Result<(f64, String)> {
        let mut poses = Vec::new();
        self.poses(q, base, &mut poses)?;
        let mut best = (f64::INFINITY, String::new());
        let targets = scene.targets.iter().filter(|t| with_targets && t.role == TargetRole::Envelope);
        for o in scene.obstacles.iter().chain(targets.map(|t| &t.obstacle)) {
            let d = self.collisions.distance_below(&poses, links, o, best.0)?;
            if d < best.0 {
                best = (d, o.name.clone());
            }
        }
        Ok(best)
    }
}

/// `a - b` wrapped into (-pi, pi].
pub(crate) fn angle_diff(a: f64, b: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let d = (a - b + pi).rem_euclid(2.0 * pi) - pi;
    if d <= -pi {
        d + 2.0 * pi
    } else {
        d
    }
}
