//! The claw's geometry, derived from the URDF's collision boxes: which TCP axis the throat
//! opens along, how wide and deep it is, where its bottom and tine tips lie.
//!
//! For `urdf/rung_robot.urdf` the boxes give: the tines lie along TCP x from the throat bottom
//! (inner face at x = -0.05 m) to their tips (x = +0.05 m), so the claw inserts along +x; they
//! are separated along TCP z (upper tine on +z), inner faces 57 mm apart; a rung held in the
//! throat runs along TCP y.

use nalgebra::{Isometry3, Vector3};
use rung_robot::{RobotModel, Shape};

use crate::config::ClawConfig;
use crate::error::{PlanError, Result};
use rung_robot::parry_bridge::ParryShape;

/// What a claw box is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClawPart {
    /// The plate at the throat's bottom.
    ThroatBottom,
    /// The tine on the TCP's opening (+z) side.
    UpperTine,
    /// The tine on the other side: the one the rung rests on after the lift.
    LowerTine,
    /// Any other collision box of the claw link.
    Other,
}

/// One collision element of the claw link.
#[derive(Clone, Debug)]
pub(crate) struct ClawElement {
    pub(crate) name: String,
    pub(crate) part: ClawPart,
    /// The element's frame in the claw link's frame.
    pub(crate) origin: Isometry3<f64>,
    pub(crate) parry: ParryShape,
}

/// The claw as the planner sees it, in the TCP frame.
#[derive(Clone, Debug)]
pub struct ClawGeometry {
    /// Index of the claw link in the model.
    pub claw_link: usize,
    /// Unit direction (TCP frame) the claw moves along to insert: from the throat bottom toward
    /// the tine tips.
    pub insert_axis: Vector3<f64>,
    /// Unit direction (TCP frame) from the lower to the upper tine: the throat opens across it.
    pub open_axis: Vector3<f64>,
    /// Unit direction (TCP frame) of a rung held in the throat: `open_axis x insert_axis`.
    pub rung_axis: Vector3<f64>,
    /// Distance between the tines' inner faces (m).
    pub throat_width_m: f64,
    /// Coordinate along `insert_axis` of the throat bottom's inner face (m, TCP frame).
    pub bottom_face_m: f64,
    /// Coordinate along `insert_axis` of the tine tips (m, TCP frame).
    pub tips_m: f64,
    /// Coordinate along `open_axis` midway between the inner faces (m, TCP frame).
    pub open_centre_m: f64,
    /// Half the claw's width along `rung_axis` (m): how far from its middle plane the fork
    /// reaches along a rung it holds.
    pub half_width_m: f64,
    pub(crate) elements: Vec<ClawElement>,
}

/// Half the extent of a box along unit direction `u` of its parent frame.
fn support(origin: &Isometry3<f64>, h: &Vector3<f64>, u: &Vector3<f64>) -> f64 {
    let local = origin.rotation.inverse() * u;
    local.x.abs() * h.x + local.y.abs() * h.y + local.z.abs() * h.z
}

impl ClawGeometry {
    /// Reads the claw from the model: the boxes named in `config` on `config.claw_link`, seen
    /// from `tcp_link`.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// let config = rung_plan::PlannerConfig::default();
    /// let claw = rung_plan::ClawGeometry::from_model(&robot, &config.claw, "claw_tcp").unwrap();
    /// assert!((claw.throat_width_m - 0.057).abs() < 1e-12);
    /// assert!((claw.insert_axis.x - 1.0).abs() < 1e-12 && (claw.open_axis.z - 1.0).abs() < 1e-12);
    /// assert!((claw.tips_m - claw.bottom_face_m - 0.100).abs() < 1e-12);
    /// assert!(claw.half_width_m > 0.005 && claw.half_width_m < 0.05);
    /// ```
    pub fn from_model(model: &RobotModel, config: &ClawConfig, tcp_link: &str) -> Result<Self> {
        let claw_link = model.link_index(&config.claw_link)?;
        let tcp = model.link_index(tcp_link)?;
        let poses = model.link_poses(&vec![0.0; model.dof()])?;
        // The claw link's frame seen from the TCP (both are fixed to the flange).
        let tcp_from_claw = poses[tcp].inverse() * poses[claw_link];
        let fail = |reason: String| PlanError::Claw { reason };
        let mut elements = Vec::new();
        let mut boxes = [None, None, None];
        for c in &model.links()[claw_link].collisions {
            let name = c.name.clone().unwrap_or_default();
            let part = if name == config.throat_bottom_element {
                ClawPart::ThroatBottom
            } else if name == config.upper_tine_element {
                ClawPart::UpperTine
            } else if name == config.lower_tine_element {
                ClawPart::LowerTine
            } else {
                ClawPart::Other
            };
            let slot = match part {
                ClawPart::ThroatBottom => Some(0),
                ClawPart::UpperTine => Some(1),
                ClawPart::LowerTine => Some(2),
                ClawPart::Other => None,
            };
            if let Some(s) = slot {
                let Shape::Box { half_extents } = c.shape else {
                    return Err(fail(format!("element `{name}` of `{}` is not a box", config.claw_link)));
                };
                boxes[s] = Some((tcp_from_claw * c.origin, half_extents));
            }
            elements.push(ClawElement { name, part, origin: c.origin, parry: ParryShape::new(&c.shape) });
        }
        let names = [&config.throat_bottom_element, &config.upper_tine_element, &config.lower_tine_element];
        let mut found = Vec::new();
        for (b, name) in boxes.iter().zip(names) {
            match b {
                Some(b) => found.push(*b),
                None => return Err(fail(format!("no collision box named `{name}` on `{}`", config.claw_link))),
            }
        }
        let (bottom, upper, lower) = (found[0], found[1], found[2]);
        let centre = |b: &(Isometry3<f64>, Vector3<f64>)| b.0.translation.vector;
        let open = centre(&upper) - centre(&lower);
        if open.norm() < 1e-9 {
            return Err(fail("the two tines are at the same place".into()));
        }
        let open_axis = open.normalize();
        let mouth = 0.5 * (centre(&upper) + centre(&lower)) - centre(&bottom);
        let insert = mouth - open_axis * open_axis.dot(&mouth);
        if insert.norm() < 1e-9 {
            return Err(fail("the throat bottom lies between the tines, not behind them".into()));
        }
        let insert_axis = insert.normalize();
        let rung_axis = open_axis.cross(&insert_axis);
        let upper_inner = centre(&upper).dot(&open_axis) - support(&upper.0, &upper.1, &open_axis);
        let lower_inner = centre(&lower).dot(&open_axis) + support(&lower.0, &lower.1, &open_axis);
        let throat_width_m = upper_inner - lower_inner;
        if throat_width_m <= 0.0 {
            return Err(fail(format!("the tines overlap ({:.1} mm opening)", throat_width_m * 1e3)));
        }
        let bottom_face_m = centre(&bottom).dot(&insert_axis) + support(&bottom.0, &bottom.1, &insert_axis);
        let tips_m = [upper, lower]
            .iter()
            .map(|b| centre(b).dot(&insert_axis) + support(&b.0, &b.1, &insert_axis))
            .fold(f64::INFINITY, f64::min);
        if tips_m <= bottom_face_m {
            return Err(fail("the tine tips do not reach past the throat bottom".into()));
        }
        let half_width_m = [bottom, upper, lower]
            .iter()
            .map(|b| centre(b).dot(&rung_axis).abs() + support(&b.0, &b.1, &rung_axis))
            .fold(0.0, f64::max);
        Ok(Self {
            claw_link,
            half_width_m,
            insert_axis,
            open_axis,
            rung_axis,
            throat_width_m,
            bottom_face_m,
            tips_m,
            open_centre_m: 0.5 * (upper_inner + lower_inner),
            elements,
        })
    }

    /// The throat's depth from the bottom's inner face to the tine tips (m).
    pub fn depth_m(&self) -> f64 {
        self.tips_m - self.bottom_face_m
    }

    /// Coordinate along `open_axis` of the lower tine's inner face (m, TCP frame).
    pub fn lower_face_m(&self) -> f64 {
        self.open_centre_m - 0.5 * self.throat_width_m
    }

    /// Coordinate along `open_axis` of the upper tine's inner face (m, TCP frame).
    pub fn upper_face_m(&self) -> f64 {
        self.open_centre_m + 0.5 * self.throat_width_m
    }

    /// The gap (m) between a rung of `diameter_m` centred in the throat and either tine: how
    /// far the claw may be off the rung across the throat before a tine touches it.
    ///
    /// ```
    /// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    /// # let robot = rung_robot::RobotModel::from_urdf_file(path).unwrap();
    /// # let config = rung_plan::PlannerConfig::default();
    /// let claw = rung_plan::ClawGeometry::from_model(&robot, &config.claw, "claw_tcp").unwrap();
    /// assert!((claw.seat_gap_m(0.018) - 0.0195).abs() < 1e-12); // (57 - 18) / 2 mm
    /// assert!((claw.seat_gap_m(0.048) - 0.0045).abs() < 1e-12); // the paper's "less than 5 mm"
    /// ```
    pub fn seat_gap_m(&self, diameter_m: f64) -> f64 {
        0.5 * (self.throat_width_m - diameter_m)
    }

    /// How deep each of the claw's boxes overlaps `obstacle` (m, 0 when apart), with the claw
    /// link at `claw_link_pose` (the obstacle's frame).
    pub fn part_penetrations(
        &self,
        claw_link_pose: &Isometry3<f64>,
        obstacle: &rung_robot::Obstacle,
    ) -> Vec<(ClawPart, f64)> {
        let shape = ParryShape::new(&obstacle.shape);
        self.elements
            .iter()
            .map(|e| {
                let pose = claw_link_pose * e.origin;
                (e.part, rung_robot::parry_bridge::penetration(&e.parry, &pose, &shape, &obstacle.pose))
            })
            .collect()
    }
}
