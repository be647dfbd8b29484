//! The hook planner: from a rung estimate, the robot's state and the obstacles, a [`HookPlan`]
//! (base goal and path, observation poses, the arm's timed trajectory through pre-insert,
//! insertion and lift) or a refusal with its reason.
//!
//! Frames (REP-105): the estimate, the base poses and the obstacles are in `odom` (z up, floor
//! at z = 0); the TCP poses are in `base_link` with the base at its goal. The base stands still
//! while the arm moves: the arm first goes to the pre-insert configuration at the start pose
//! (clear of the ladder), holds it while the base drives to the goal, then inserts and lifts.

use std::time::Instant;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rung_robot::{Chain, ClosedFormIk, CollisionModel, DiffDrive, IkSolver, Obstacle, Pose2, RobotConfig, RobotModel};
use serde::{Deserialize, Serialize};

use crate::approach;
use crate::arm_path::{cartesian_line, joint_line, LineRules};
use crate::claw::ClawGeometry;
use crate::collision_check::{Checker, Scene, StartContacts, TargetRules};
use crate::config::{ClawConfig, PlannerConfig};
use crate::error::{PlanError, Result};
use crate::estimate::RungEstimate;
use crate::goal::{evaluate_branches, hook_axes, key_poses, Candidate, KeyPoses};
use crate::phase::Phase;
use crate::trajectory::{time_path, JointTrajectory};

/// Where a plan starts from, and what it ends with.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Start {
    /// The base driven to the best of the goal candidates: [`HookPlanner::plan`].
    Goals,
    /// The base kept where it stands: [`HookPlanner::plan_in_place`].
    InPlace,
    /// In place, the claw held over the insert pose: [`HookPlanner::plan_view_in_place`].
    View { rise_m: f64, along_m: f64 },
    /// In place, the claw backing out of such a view: [`HookPlanner::plan_from_view`].
    FromView,
}

/// IK branches of pre-insert tried when planning in place: every one a 6-DoF closed form gives.
const IN_PLACE_BRANCHES: usize = 8;

/// A planar pose in odom (m, rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanarPose {
    /// x (m).
    pub x_m: f64,
    /// y (m).
    pub y_m: f64,
    /// Heading (rad, counter-clockwise from x).
    pub theta_rad: f64,
}

impl From<Pose2> for PlanarPose {
    fn from(p: Pose2) -> Self {
        Self { x_m: p.x, y_m: p.y, theta_rad: p.theta }
    }
}

impl From<PlanarPose> for Pose2 {
    fn from(p: PlanarPose) -> Self {
        Pose2::new(p.x_m, p.y_m, p.theta_rad)
    }
}

/// One sample of the base path, timed on the plan's clock.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasePathPoint {
    /// Time from the start of the plan (s).
    pub time_from_start_s: f64,
    /// The base pose in odom.
    pub pose: PlanarPose,
    /// Forward speed (m/s).
    pub v_m_per_s: f64,
    /// Turn rate (rad/s).
    pub omega_rad_per_s: f64,
}

/// A pose of the approach from which the camera measures the rung again.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservationPose {
    /// When the base passes it (s from the start of the plan).
    pub time_from_start_s: f64,
    /// The base pose in odom.
    pub base: PlanarPose,
    /// Camera to rung centre (m).
    pub range_m: f64,
}

/// A TCP pose in base_link at the base goal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TcpPose {
    /// Position (m).
    pub position_m: [f64; 3],
    /// Orientation as a unit quaternion (x, y, z, w).
    pub quaternion_xyzw: [f64; 4],
}

impl TcpPose {
    /// From an isometry.
    pub fn from_isometry(p: &Isometry3<f64>) -> Self {
        let q = p.rotation.coords;
        Self { position_m: p.translation.vector.into(), quaternion_xyzw: [q.x, q.y, q.z, q.w] }
    }

    /// As an isometry.
    ///
    /// ```
    /// let p = rung_robot::pose_from_xyz_rpy(0.4, 0.0, 0.6, 0.0, 0.1, 0.0);
    /// let back = rung_plan::TcpPose::from_isometry(&p).isometry();
    /// assert!((back.translation.vector - p.translation.vector).norm() < 1e-15);
    /// ```
    pub fn isometry(&self) -> Isometry3<f64> {
        let [x, y, z, w] = self.quaternion_xyzw;
        Isometry3::from_parts(
            Vector3::from(self.position_m).into(),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
        )
    }
}

/// The clearances of the plan (m unless stated).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clearances {
    /// The rung's gap to either tine, centred as it is seated: how far off its seat the rung
    /// may be.
    pub throat_clearance_m: f64,
    /// sigma_factor x (centre std + diameter std / 2): what the estimate may be off.
    pub uncertainty_m: f64,
    /// `throat_clearance_m - uncertainty_m`.
    pub lateral_margin_m: f64,
    /// Throat bottom to the estimated rung surface at the end of insertion.
    pub bottom_gap_m: f64,
    /// How far the rung axis lies inside the throat past the tine tips at the end of insertion.
    pub axis_past_tips_m: f64,
    /// Lower tine to the rung after the lift (negative: the tine carries the rung by that much).
    pub lower_tine_gap_after_lift_m: f64,
    /// The base's links to the nearest obstacle (or the target's envelope) at the goal; `None`
    /// without obstacles.
    pub base_clearance_m: Option<f64>,
    /// Every link to the nearest caller obstacle at pre-insert, insert and lift; `None` without.
    pub arm_clearance_m: Option<f64>,
    /// Smallest distance of a joint from a limit over the key poses, as a fraction of its range.
    pub limit_margin_fraction: f64,
    /// `sqrt(det(J J^T))` at the insert configuration (m^3 rad^3 units mixed; for comparison).
    pub manipulability: f64,
}

/// One phase of the plan's timeline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseTiming {
    /// Which phase (saved under the key `name`, as its [`Phase::name`]).
    #[serde(rename = "name")]
    pub phase: Phase,
    /// Start (s from the start of the plan).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
}

/// The plan's timeline and how long planning took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// The phases in order.
    pub phases: Vec<PhaseTiming>,
    /// Duration of the whole motion (s).
    pub total_s: f64,
    /// Wall time spent planning (ms).
    pub planning_ms: f64,
    /// Configurations and base poses the collision checks tested.
    pub configurations_checked: usize,
}

/// What `check_plan` needs to re-validate a saved plan without the planner's config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckSettings {
    /// The arm chain's root link (the TCP poses' frame).
    pub arm_root_link: String,
    /// The TCP link.
    pub tcp_link: String,
    /// The claw's names.
    pub claw: ClawConfig,
    /// Speed limit of each joint (rad/s).
    pub velocity_limits_rad_per_s: Vec<f64>,
    /// Acceleration limit of every joint (rad/s^2).
    pub max_joint_acceleration_rad_per_s2: f64,
    /// Joint resolution of the collision checks (rad).
    pub collision_joint_resolution_rad: f64,
    /// TCP resolution of the collision checks (m).
    pub collision_tcp_resolution_m: f64,
    /// Base path check steps (m, rad).
    pub base_check_step_m: f64,
    /// Base path check step in heading (rad).
    pub base_check_step_rad: f64,
    /// Sigmas of the target's envelope.
    pub sigma_factor: f64,
    /// Allowed throat-bottom interference (m).
    pub max_bottom_interference_m: f64,
    /// Half length of the target's model (m).
    pub target_model_half_length_m: f64,
    /// Target recognition distance (m).
    pub target_match_distance_m: f64,
    /// Target recognition angle (rad).
    pub target_match_angle_rad: f64,
}

impl CheckSettings {
    pub(crate) fn target_rules(&self) -> TargetRules {
        TargetRules {
            sigma_factor: self.sigma_factor,
            half_length_m: self.target_model_half_length_m,
            match_distance_m: self.target_match_distance_m,
            match_angle_rad: self.target_match_angle_rad,
            bottom_allowance_m: self.max_bottom_interference_m,
        }
    }
}

/// A hook plan: everything the base and arm controllers execute, with the figures behind it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HookPlan {
    /// The estimate planned for (odom).
    pub estimate: RungEstimate,
    /// The base's pose at the start (odom).
    pub start: PlanarPose,
    /// The base goal (odom): facing the rung.
    pub base_goal: PlanarPose,
    /// The base path, timed on the plan's clock.
    pub base_path: Vec<BasePathPoint>,
    /// Where the camera measures the rung again during the approach.
    pub observation_poses: Vec<ObservationPose>,
    /// The arm's timed trajectory (holding still while the base drives).
    pub arm: JointTrajectory,
    /// The pre-insert TCP pose (base_link at the goal).
    pub pre_insert_tcp: TcpPose,
    /// The TCP pose at the end of insertion.
    pub insert_tcp: TcpPose,
    /// The TCP pose after the lift.
    pub lift_tcp: TcpPose,
    /// Clearance figures.
    pub clearances: Clearances,
    /// Timeline and planning time.
    pub timings: Timings,
    /// Settings for `check_plan`.
    pub settings: CheckSettings,
}

impl HookPlan {
    /// The plan as pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| PlanError::Io {
            action: "write",
            what: "plan JSON".into(),
            message: e.to_string(),
        })
    }

    /// A plan from JSON written by [`HookPlan::to_json`].
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| PlanError::Io {
            action: "read",
            what: "plan JSON".into(),
            // serde quotes the file's own strings, whose escapes may be line breaks: shown
            // escaped, the message stays one line.
            message: e.to_string().replace('\n', "\\n").replace('\r', "\\r"),
        })
    }

    /// The timing of `phase`, if the plan has it.
    pub fn phase(&self, phase: Phase) -> Option<&PhaseTiming> {
        self.timings.phases.iter().find(|p| p.phase == phase)
    }
}

/// What to plan for.
#[derive(Clone, Debug)]
pub struct PlanRequest {
    /// The rung (odom).
    pub estimate: RungEstimate,
    /// The base's current pose (odom).
    pub base: Pose2,
    /// The arm's current joint positions (rad, chain order joint1..joint6).
    pub arm: Vec<f64>,
    /// Everything to avoid (odom): rails, other rungs, the wall. A cylinder lying where the
    /// estimate puts the target rung is taken for it and replaced by the planner's own model.
    pub obstacles: Vec<Obstacle>,
}

/// The planner: the robot, its solvers and collision model, and the config.
#[derive(Clone, Debug)]
pub struct HookPlanner {
    pub(crate) model: RobotModel,
    pub(crate) chain: Chain,
    pub(crate) ik: ClosedFormIk,
    pub(crate) collisions: CollisionModel,
    pub(crate) claw: ClawGeometry,
    pub(crate) drive: DiffDrive,
    pub(crate) config: PlannerConfig,
    pub(crate) velocity_limits: Vec<f64>,
    pub(crate) arm_slots: Vec<usize>,
    pub(crate) base_links: Vec<usize>,
    pub(crate) camera_in_base: Isometry3<f64>,
    pub(crate) tcp_link: String,
}

/// The model slots of a chain's joints.
pub(crate) fn arm_slots(model: &RobotModel, chain: &Chain) -> Result<Vec<usize>> {
    chain
        .model_joints()
        .iter()
        .map(|&j| {
            model.slot_of(j).ok_or_else(|| PlanError::InvalidRequest { reason: "arm joint without a slot".into() })
        })
        .collect()
}

/// Links whose pose does not depend on the arm's joints (the base, wheels, mast, camera).
pub(crate) fn base_links(model: &RobotModel, chain: &Chain) -> Vec<usize> {
    (0..model.links().len()).filter(|&l| !chain.moves(model, l) && !model.links()[l].collisions.is_empty()).collect()
}

impl HookPlanner {
    /// A planner for `model` with the frames, arm speed fraction and base limits of `robot`
    /// (config/robot.toml) and `config` (config/planner.toml).
    ///
    /// ```
    /// let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
    /// assert!((planner.claw().throat_width_m - 0.057).abs() < 1e-12);
    /// ```
    pub fn new(model: &RobotModel, robot: &RobotConfig, config: PlannerConfig) -> Result<Self> {
        config.validate()?;
        let chain = model.chain(&robot.frames.arm_root_link, &robot.frames.tcp_link)?;
        let zero = model.link_poses(&vec![0.0; model.dof()])?;
        let root = zero[model.link_index(&robot.frames.arm_root_link)?];
        if (root.translation.vector.norm() > 1e-12) || root.rotation.angle() > 1e-12 {
            return Err(PlanError::InvalidRequest {
                reason: format!(
                    "`{}` must coincide with the URDF root link (the base pose's frame)",
                    robot.frames.arm_root_link
                ),
            });
        }
        let camera_in_base = zero[model.link_index(&robot.frames.camera_link)?];
        let claw = ClawGeometry::from_model(model, &config.claw, &robot.frames.tcp_link)?;
        Ok(Self {
            ik: ClosedFormIk::new(&chain)?,
            collisions: CollisionModel::new(model),
            drive: DiffDrive::from_model(model, robot.base)?,
            velocity_limits: robot.arm.joint_speed_limits(&chain),
            arm_slots: arm_slots(model, &chain)?,
            base_links: base_links(model, &chain),
            camera_in_base,
            claw,
            chain,
            model: model.clone(),
            config,
            tcp_link: robot.frames.tcp_link.clone(),
        })
    }

    /// The claw's geometry from the URDF.
    pub fn claw(&self) -> &ClawGeometry {
        &self.claw
    }

    /// The planner's config.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The arm chain (base_link to the TCP).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The settings a saved plan carries for `check_plan`.
    pub fn check_settings(&self) -> CheckSettings {
        let c = &self.config;
        CheckSettings {
            arm_root_link: self.chain.root().into(),
            tcp_link: self.tcp_link.clone(),
            claw: c.claw.clone(),
            velocity_limits_rad_per_s: self.velocity_limits.clone(),
            max_joint_acceleration_rad_per_s2: c.timing.max_joint_acceleration_rad_per_s2,
            collision_joint_resolution_rad: c.arm.collision_joint_resolution_rad,
            collision_tcp_resolution_m: c.arm.collision_tcp_resolution_m,
            base_check_step_m: c.base.check_step_m,
            base_check_step_rad: c.base.check_step_rad,
            sigma_factor: c.uncertainty.sigma_factor,
            max_bottom_interference_m: c.uncertainty.max_bottom_interference_m,
            target_model_half_length_m: c.uncertainty.target_model_half_length_m,
            target_match_distance_m: c.uncertainty.target_match_distance_m,
            target_match_angle_rad: c.uncertainty.target_match_angle_rad,
        }
    }

    pub(crate) fn checker(&self) -> Checker<'_> {
        Checker {
            model: &self.model,
            collisions: &self.collisions,
            claw: &self.claw,
            chain: &self.chain,
            arm_slots: &self.arm_slots,
            joint_resolution_rad: self.config.arm.collision_joint_resolution_rad,
            tcp_resolution_m: self.config.arm.collision_tcp_resolution_m,
        }
    }

    /// The rules that refuse a rung before any geometry: too wide, too tilted, too uncertain.
    ///
    /// ```
    /// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
    /// let wide = rung_plan::RungEstimate::horizontal_across([0.55, 0.0, 0.6], 0.060, 0.0005, 0.001);
    /// assert!(planner.admissible(&wide).unwrap_err().to_string().starts_with("rung too wide: 60.0 mm"));
    /// ```
    pub fn admissible(&self, e: &RungEstimate) -> Result<()> {
        e.validate()?;
        let c = &self.config;
        let w = self.claw.throat_width_m;
        if e.diameter_m > w - c.claw.diameter_margin_m {
            return Err(PlanError::RungTooWide {
                diameter_mm: e.diameter_m * 1e3,
                throat_mm: w * 1e3,
                margin_mm: c.claw.diameter_margin_m * 1e3,
            });
        }
        if e.tilt_rad() > c.hook.max_rung_tilt_rad {
            return Err(PlanError::TiltedRung {
                tilt_deg: e.tilt_rad().to_degrees(),
                max_deg: c.hook.max_rung_tilt_rad.to_degrees(),
            });
        }
        let k = c.uncertainty.sigma_factor;
        let lateral = k * (e.centre_std_m + 0.5 * e.diameter_std_m);
        let clearance = self.claw.seat_gap_m(e.diameter_m);
        if lateral > clearance {
            return Err(PlanError::TooUncertain {
                rule: "lateral",
                needed_mm: lateral * 1e3,
                available_mm: clearance * 1e3,
                detail: format!(
                    "{k} x (centre std {:.2} mm + diameter std / 2 {:.2} mm)",
                    e.centre_std_m * 1e3,
                    0.5 * e.diameter_std_m * 1e3
                ),
            });
        }
        let depth = k * e.centre_std_m;
        let allowed = c.hook.bottom_gap_m + c.uncertainty.max_bottom_interference_m;
        if depth > allowed {
            return Err(PlanError::TooUncertain {
                rule: "depth",
                needed_mm: depth * 1e3,
                available_mm: allowed * 1e3,
                detail: format!(
                    "{k} x centre std {:.2} mm against the bottom gap {:.1} mm + allowed interference {:.1} mm",
                    e.centre_std_m * 1e3,
                    c.hook.bottom_gap_m * 1e3,
                    c.uncertainty.max_bottom_interference_m * 1e3
                ),
            });
        }
        Ok(())
    }

    fn check_request(&self, r: &PlanRequest) -> Result<()> {
        if r.arm.len() != self.chain.dof() {
            return Err(PlanError::InvalidRequest {
                reason: format!("the arm state needs {} joint values, got {}", self.chain.dof(), r.arm.len()),
            });
        }
        self.chain.check(&r.arm)?;
        if ![r.base.x, r.base.y, r.base.theta].iter().all(|v| v.is_finite()) {
            return Err(PlanError::InvalidRequest { reason: "the base pose is not finite".into() });
        }
        Ok(())
    }

    /// Plans a hook, or says why not.
    ///
    /// ```
    /// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
    /// let request = rung_plan::PlanRequest {
    ///     estimate: rung_plan::RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002),
    ///     base: rung_robot::Pose2::new(0.0, 0.0, 0.0),
    ///     arm: vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0], // stowed: config/trials.toml
    ///     obstacles: vec![],
    /// };
    /// let plan = planner.plan(&request).unwrap();
    /// // the lift rises by the 12.5 mm the 32 mm rung leaves to the lower tine, then carries it
    /// // 10 mm (config/planner.toml `hook.lift_m`)
    /// assert!((plan.lift_tcp.position_m[2] - plan.insert_tcp.position_m[2] - 0.0225).abs() < 1e-12);
    /// ```
    pub fn plan(&self, request: &PlanRequest) -> Result<HookPlan> {
        self.plan_from(request, Start::Goals)
    }

    /// The hook from where the base stands, with no base motion: the arm from its current
    /// joints to pre-insert, insertion and lift, for the rung where `request.estimate` puts it
    /// (after a last look at the claw beside the rung, say). The approach pitches are tried in
    /// order as in [`HookPlanner::plan`]; the base's clearance is not required again, since the
    /// base does not move.
    ///
    /// ```
    /// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// # let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
    /// use rung_plan::{PlanRequest, RungEstimate};
    /// let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002);
    /// let arm = vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0];
    /// let at = rung_robot::Pose2::new(0.45, 0.01, 0.02);
    /// let plan = planner.plan_in_place(&PlanRequest { estimate, base: at, arm, obstacles: vec![] }).unwrap();
    /// assert_eq!(plan.base_path.len(), 1);
    /// assert!((plan.base_goal.x_m - 0.45).abs() < 1e-9 && (plan.base_goal.theta_rad - 0.02).abs() < 1e-9);
    /// ```
    pub fn plan_in_place(&self, request: &PlanRequest) -> Result<HookPlan> {
        self.plan_from(request, Start::InPlace)
    }

    /// The claw held `rise_m` straight above (base_link z) its insert pose for the estimate and
    /// `along_m` along the rung's axis, from where the base stands, as
    /// [`HookPlanner::plan_in_place`] checks it: where the camera sees the claw over the rung,
    /// and the rung beside it, for the last look. The plan's `ToPreInsert` phase ends level with
    /// the view as far back as pre-insert, its insertion carries the claw level to the view (its
    /// tines pass over the rung no lower than they are held), its lift stays there; where the
    /// pose behind is out of reach (the base far back, the claw near its own mast), the
    /// `ToPreInsert` phase goes to the view and the insertion stays there.
    ///
    /// ```
    /// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// # let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
    /// use rung_plan::{PlanRequest, RungEstimate};
    /// let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002);
    /// let arm = vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0];
    /// let request = PlanRequest { estimate, base: rung_robot::Pose2::new(0.45, 0.0, 0.0), arm, obstacles: vec![] };
    /// let hook = planner.plan_in_place(&request).unwrap();
    /// let view = planner.plan_view_in_place(&request, 0.12, 0.05).unwrap();
    /// let (above, insert) = (view.insert_tcp.position_m, hook.insert_tcp.position_m);
    /// assert!((above[0] - insert[0]).abs() < 1e-9 && (above[2] - insert[2] - 0.12).abs() < 1e-9);
    /// assert!((above[1] - insert[1]).abs() - 0.05 < 1e-9); // the rung runs along y here
    /// // Reached level from above pre-insert.
    /// let (behind, pre) = (view.pre_insert_tcp.position_m, hook.pre_insert_tcp.position_m);
    /// assert!((behind[0] - pre[0]).abs() < 1e-9 && (behind[2] - above[2]).abs() < 1e-9);
    /// // Held 2 cm above the insert pose, the lower tine would be inside the rung.
    /// assert!(planner.plan_view_in_place(&request, 0.02, 0.0).is_err());
    /// ```
    pub fn plan_view_in_place(&self, request: &PlanRequest, rise_m: f64, along_m: f64) -> Result<HookPlan> {
        self.plan_from(request, Start::View { rise_m, along_m })
    }

    /// The hook from where the base stands, as [`HookPlanner::plan_in_place`], for an arm
    /// holding the claw above the rung (the last look of
    /// [`HookPlanner::plan_view_in_place`]): the claw first moves level until it is straight
    /// above pre-insert, wherever the rung now is, then comes straight down to it, so that no
    /// tine passes over the rung lower than it was held (a straight joint move would bring the
    /// lower tine down across the rung's top). A direct joint move when those lines are out of
    /// reach.
    ///
    /// ```
    /// # let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    /// # let model = rung_robot::RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    /// # let robot = rung_robot::RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    /// # let planner = rung_plan::HookPlanner::new(&model, &robot, rung_plan::PlannerConfig::default()).unwrap();
    /// use rung_plan::{PlanRequest, RungEstimate};
    /// let estimate = RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002);
    /// let arm = vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0];
    /// let mut request = PlanRequest { estimate, base: rung_robot::Pose2::new(0.45, 0.0, 0.0), arm, obstacles: vec![] };
    /// let view = planner.plan_view_in_place(&request, 0.08, 0.05).unwrap();
    /// request.arm = view.arm.points.last().unwrap().positions.clone();
    /// // The look found the rung 20 mm nearer the robot than the claw was held for.
    /// request.estimate.centre.x -= 0.02;
    /// let hook = planner.plan_from_view(&request).unwrap();
    /// // The move to pre-insert ends at the new pre-insert pose.
    /// let to_pre = hook.phase(rung_plan::Phase::ToPreInsert).unwrap();
    /// let end = hook.arm.positions_at(to_pre.end_s);
    /// let tcp = planner.chain().fk(&end).unwrap().translation.vector;
    /// assert!((tcp - nalgebra::Vector3::from(hook.pre_insert_tcp.position_m)).norm() < 1e-6);
    /// ```
    pub fn plan_from_view(&self, request: &PlanRequest) -> Result<HookPlan> {
        self.plan_from(request, Start::FromView)
    }

    /// A hook, or the view of the last look, as `start` says.
    fn plan_from(&self, request: &PlanRequest, start: Start) -> Result<HookPlan> {
        let in_place = start != Start::Goals;
        let started = Instant::now();
        self.check_request(request)?;
        let e = &request.estimate;
        self.admissible(e)?;
        let c = &self.config;
        let settings = self.check_settings();
        let scene = Scene::new(e, &request.obstacles, &settings.target_rules(), false);
        let mut axes = hook_axes(e, &request.base);
        // Standoff x lateral offset of the rung from the goal: the candidates, or where the
        // base stands (its heading kept).
        let goals: Vec<(f64, f64)> = if in_place {
            axes.heading_rad = request.base.theta;
            let at = request.base.isometry().inverse_transform_point(&e.centre);
            vec![(at.x, at.y)]
        } else {
            c.goal
                .standoff_candidates_m
                .iter()
                .flat_map(|&s| c.goal.lateral_candidates_m.iter().map(move |&l| (s, l)))
                .collect()
        };
        let checker = self.checker();
        // In place, the arm is where a motion of its own brought it: contacts the model puts it
        // in there are the model's errors, excused while the arm leaves them.
        let starting = match start {
            Start::Goals => StartContacts::default(),
            _ => checker.start_contacts(&request.arm, &request.base.isometry(), &scene, Phase::BasePath)?,
        };
        let mut first_error = None;
        let mut plan_error = None;
        let mut blocked: Option<(f64, String)> = None;
        // Base clearance per (standoff, lateral): it does not depend on the pitch.
        let mut clearance: Vec<Option<(f64, String)>> = vec![None; goals.len()];
        for &pitch in &c.hook.approach_pitch_candidates_rad {
            let pitched = axes.pitched(pitch);
            let mut candidates: Vec<Candidate> = Vec::new();
            for (slot, &(s, l)) in clearance.iter_mut().zip(&goals) {
                let (goal, poses) = key_poses(e, &self.claw, &c.hook, &pitched, s, l);
                // A view reached level from behind first, else straight (near the robot's body
                // the pose behind may be out of reach).
                let variants = match start {
                    Start::View { rise_m, along_m } => {
                        let along = poses.insert.rotation * self.claw.rung_axis * along_m;
                        vec![
                            poses.held_above_insert(rise_m, along, true),
                            poses.held_above_insert(rise_m, along, false),
                        ]
                    }
                    _ => vec![poses],
                };
                // In place, every branch of pre-insert: the arm starts wherever it looked from.
                let branches = if in_place { IN_PLACE_BRANCHES } else { 1 };
                let margin = c.goal.min_limit_margin_fraction;
                let mut cands = Vec::new();
                for poses in variants {
                    match evaluate_branches(&self.ik, &self.chain, &request.arm, goal, poses, margin, branches) {
                        Ok(mut found) => cands.append(&mut found),
                        Err(err) => {
                            first_error.get_or_insert(err);
                        }
                    }
                }
                if cands.is_empty() {
                    continue;
                }
                if in_place {
                    candidates.append(&mut cands);
                    continue;
                }
                let cand = cands.swap_remove(0);
                if slot.is_none() {
                    *slot = Some(checker.min_distance(&cand.q[0], &goal.isometry(), &scene, &self.base_links, true)?);
                }
                let (d, name) = slot.clone().unwrap_or((f64::INFINITY, String::new()));
                if d < c.goal.base_clearance_m {
                    if blocked.as_ref().is_none_or(|b| d > b.0) {
                        blocked = Some((d, name));
                    }
                } else {
                    candidates.push(cand);
                }
            }
            // In place the branches stay nearest the arm first; base goals, the safest first.
            if !in_place {
                candidates.sort_by(|a, b| {
                    b.limit_margin.total_cmp(&a.limit_margin).then(b.manipulability.total_cmp(&a.manipulability))
                });
            }
            for cand in &candidates {
                match self.plan_candidate(request, cand, &scene, &settings, start, &starting) {
                    Ok(mut plan) => {
                        plan.timings.planning_ms = started.elapsed().as_secs_f64() * 1e3;
                        return Ok(plan);
                    }
                    Err(err) => {
                        plan_error.get_or_insert(err);
                    }
                }
            }
        }
        // The most telling refusal: a motion that failed, else no clear base goal, else IK.
        if let Some(err) = plan_error {
            return Err(err);
        }
        if let Some((d, obstacle)) = blocked {
            return Err(PlanError::BaseBlocked { clearance_m: d, needed_m: c.goal.base_clearance_m, obstacle });
        }
        Err(first_error.unwrap_or(PlanError::InvalidRequest { reason: "no base goal candidates".into() }))
    }

    /// From the arm at `start`, holding the claw above the rung: the TCP at its height to
    /// straight above pre-insert, then straight down to it, each leg a Cartesian line where it
    /// can be ([`HookPlanner::leg`]). `None` when a leg's end is out of reach.
    ///
    /// Above pre-insert, not back by the insertion's length from where the claw is held: after
    /// the last look the rung is where the look put it, centimetres from where the claw was held
    /// over it, and a claw that came down on a slant toward the rung's new place would bring
    /// its lower tine across the rung's top.
    fn backing_out(&self, start: &[f64], poses: &KeyPoses) -> Option<Vec<Vec<f64>>> {
        let held = self.chain.fk(start).ok()?;
        let mut above = held;
        above.translation.vector = poses.pre_insert.translation.vector;
        above.translation.vector.z = held.translation.vector.z;
        let mut path = self.leg(&held, &above, start)?;
        let last = path.last()?.clone();
        path.extend(self.leg(&above, &poses.pre_insert, &last)?.into_iter().skip(1));
        Some(path)
    }

    /// The Cartesian lines' step, continuity and limit margin from `arm` of the config.
    fn line_rules(&self) -> LineRules {
        let arm = &self.config.arm;
        LineRules {
            step_m: arm.cartesian_step_m,
            max_joint_step_rad: arm.max_joint_step_rad,
            limit_margin_rad: arm.limit_margin_rad,
        }
    }

    /// The TCP's straight line from `from` to `to`, the arm starting at `q`; where the line
    /// jumps between IK branches (across the wrist's singularity, where the claw is held level
    /// at the shoulder's height), a joint line to the solution for `to` nearest `q`, whose TCP
    /// strays from the straight line by what the collision checks allow. `None` when `to` is out
    /// of reach.
    fn leg(&self, from: &Isometry3<f64>, to: &Isometry3<f64>, q: &[f64]) -> Option<Vec<Vec<f64>>> {
        let arm = &self.config.arm;
        let line = cartesian_line(&self.ik, &self.chain, from, to, q, self.line_rules(), Phase::ToPreInsert);
        match line {
            Ok(path) => Some(path),
            Err(_) => {
                let end = self.ik.solve(to, q).ok()?.into_iter().next()?.positions;
                Some(joint_line(q, &end, arm.collision_joint_resolution_rad))
            }
        }
    }

    fn plan_candidate(
        &self,
        request: &PlanRequest,
        cand: &Candidate,
        scene: &Scene,
        settings: &CheckSettings,
        start: Start,
        starting: &StartContacts,
    ) -> Result<HookPlan> {
        let c = &self.config;
        let checker = self.checker();
        let goal_iso = cand.goal.isometry();
        let mut checked = 0;
        let mut leaving = starting.clone();
        // The base path with the arm held as it is (stowed for travel), then the arm to
        // pre-insert at the goal: nothing sweeps the arm's reach through the approach.
        let mut base = None;
        let mut first_error = None;
        for path in approach::base_paths(&self.drive, c.base.path, request.base, cand.goal)? {
            let poses: Vec<Pose2> = path.samples.iter().map(|s| s.pose).collect();
            let mut leaving_here = leaving.clone();
            let (step_m, step_rad) = (c.base.check_step_m, c.base.check_step_rad);
            match checker.check_base_path(&request.arm, &poses, scene, step_m, step_rad, &mut leaving_here) {
                Ok(n) => {
                    checked += n;
                    base = Some(path);
                    leaving = leaving_here;
                    break;
                }
                Err(err) => {
                    first_error.get_or_insert(err);
                }
            }
        }
        let Some(base) = base else {
            return Err(first_error.unwrap_or(PlanError::InvalidRequest { reason: "no base path".into() }));
        };
        let backed_out = if start == Start::FromView { self.backing_out(&request.arm, &cand.poses) } else { None };
        let to_pre =
            backed_out.unwrap_or_else(|| joint_line(&request.arm, &cand.q[0], c.arm.collision_joint_resolution_rad));
        checked += checker.check_path(&to_pre, &goal_iso, scene, Phase::ToPreInsert, &mut leaving)?;
        let q_pre = to_pre.last().unwrap_or(&cand.q[0]);
        // Insertion and lift: straight TCP lines.
        let rules = self.line_rules();
        let p = &cand.poses;
        let insertion =
            cartesian_line(&self.ik, &self.chain, &p.pre_insert, &p.insert, q_pre, rules, Phase::Insertion)?;
        // A contact the arm has not left by pre-insert is refused at the insertion's start.
        checked += checker.check_path(&insertion, &goal_iso, scene, Phase::Insertion, &mut StartContacts::default())?;
        let q_insert = insertion.last().unwrap_or(q_pre).clone();
        let lift = cartesian_line(&self.ik, &self.chain, &p.insert, &p.lift, &q_insert, rules, Phase::Lift)?;
        checked += checker.check_path(&lift, &goal_iso, scene, Phase::Lift, &mut StartContacts::default())?;
        // Timing.
        let (v, a) = (&self.velocity_limits, c.timing.max_joint_acceleration_rad_per_s2);
        let mut arm = JointTrajectory {
            joint_names: self.chain.joints().iter().map(|j| j.name.clone()).collect(),
            points: Vec::new(),
        };
        let t_base = base.duration();
        arm.append(time_path(&to_pre, v, a, t_base));
        let t_pre = arm.duration_s();
        arm.append(time_path(&insertion, v, a, t_pre));
        let t_insert = arm.duration_s();
        arm.append(time_path(&lift, v, a, t_insert));
        let t_lift = arm.duration_s();
        let phase = |phase, start_s, end_s| PhaseTiming { phase, start_s, end_s };
        let phases = vec![
            phase(Phase::BasePath, 0.0, t_base),
            phase(Phase::ToPreInsert, t_base, t_pre),
            phase(Phase::Insertion, t_pre, t_insert),
            phase(Phase::Lift, t_insert, t_lift),
        ];
        let base_path: Vec<BasePathPoint> = base
            .samples
            .iter()
            .map(|s| BasePathPoint {
                time_from_start_s: s.t,
                pose: s.pose.into(),
                v_m_per_s: s.v,
                omega_rad_per_s: s.omega,
            })
            .collect();
        let observation_poses =
            approach::observation_samples(&base, &self.camera_in_base, &request.estimate.centre, &c.approach)
                .into_iter()
                .map(|(i, range_m)| ObservationPose {
                    time_from_start_s: base.samples[i].t,
                    base: base.samples[i].pose.into(),
                    range_m,
                })
                .collect();
        // Clearance figures.
        let e = &request.estimate;
        let r = 0.5 * e.diameter_m;
        let throat_clearance_m = self.claw.seat_gap_m(e.diameter_m);
        let uncertainty_m = c.uncertainty.sigma_factor * (e.centre_std_m + 0.5 * e.diameter_std_m);
        let finite = |d: f64| d.is_finite().then_some(d);
        let (base_d, _) = checker.min_distance(q_pre, &goal_iso, scene, &self.base_links, true)?;
        let mut arm_d = f64::INFINITY;
        for q in [q_pre, &q_insert, lift.last().unwrap_or(&q_insert)] {
            arm_d = arm_d.min(checker.min_distance(q, &goal_iso, scene, &[], false)?.0);
        }
        let clearances = Clearances {
            throat_clearance_m,
            uncertainty_m,
            lateral_margin_m: throat_clearance_m - uncertainty_m,
            bottom_gap_m: c.hook.bottom_gap_m,
            axis_past_tips_m: self.claw.tips_m - (self.claw.bottom_face_m + r + c.hook.bottom_gap_m),
            lower_tine_gap_after_lift_m: -c.hook.lift_m,
            base_clearance_m: finite(base_d),
            arm_clearance_m: finite(arm_d),
            limit_margin_fraction: cand.limit_margin,
            manipulability: cand.manipulability,
        };
        Ok(HookPlan {
            estimate: e.clone(),
            start: request.base.into(),
            base_goal: cand.goal.into(),
            base_path,
            observation_poses,
            arm,
            pre_insert_tcp: TcpPose::from_isometry(&p.pre_insert),
            insert_tcp: TcpPose::from_isometry(&p.insert),
            lift_tcp: TcpPose::from_isometry(&p.lift),
            clearances,
            timings: Timings {
                phases,
                total_s: t_lift,
                // Set by the caller, which started the clock.
                planning_ms: 0.0,
                configurations_checked: checked,
            },
            settings: settings.clone(),
        })
    }
}
