//! The whole robot stack from config: perception for the robot's camera, the hook planner on
//! the robot's URDF, the mission's settings. Built the same way for the real robot (the camera
//! from its `camera_info` or a camera file) and for the simulated one (the camera its driver
//! publishes).

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use rung_cylinder::{Calibration, DiameterModel, EstimatorConfig};
use rung_detect::DetectionConfig;
use rung_plan::{HookPlanner, PlannerConfig};
use rung_rgbd::CameraModel;
use rung_robot::{DiffDriveGeometry, Obstacle, Pose2, RobotConfig, RobotModel};

use crate::{occupancy, ClawModel, ClawPart, HookConfig, HookError, Perception, RgbdFrame};

/// Where the stack's settings come from. A file given is read; a file not given is
/// `config_dir/<name>.toml` when that exists, else the built-in defaults (the repository's
/// `config/` files, compiled in).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StackPaths {
    /// The folder of the default files (`config/` of the repository).
    pub config_dir: PathBuf,
    /// The robot's hooking behaviour (`hook.toml`).
    pub hook: Option<PathBuf>,
    /// Detection (`detection.toml`).
    pub detection: Option<PathBuf>,
    /// The estimator (`estimator.toml`).
    pub estimator: Option<PathBuf>,
    /// The planner (`planner.toml`).
    pub planner: Option<PathBuf>,
    /// The robot's frames and speed limits (`robot.toml`).
    pub robot: Option<PathBuf>,
    /// The robot description.
    pub urdf: PathBuf,
    /// A calibration from `rung calibrate`; without one, the camera model alone.
    pub calibration: Option<PathBuf>,
}

impl Default for StackPaths {
    /// The repository's layout, relative to its root: `config/` and `urdf/rung_robot.urdf`.
    fn default() -> Self {
        StackPaths {
            config_dir: "config".into(),
            hook: None,
            detection: None,
            estimator: None,
            planner: None,
            robot: None,
            urdf: "urdf/rung_robot.urdf".into(),
            calibration: None,
        }
    }
}

/// Everything the stack is built from but the camera.
#[derive(Debug, Clone)]
pub struct StackConfig {
    /// The robot's hooking behaviour.
    pub hook: HookConfig,
    /// Detection.
    pub detection: DetectionConfig,
    /// The estimator (its sphere and inclination setting as the calibration's, when there is one).
    pub estimator: EstimatorConfig,
    /// The count-to-diameter model: calibrated, or the camera model alone.
    pub model: DiameterModel,
    /// The planner.
    pub planner: PlannerConfig,
    /// The robot.
    pub robot_model: RobotModel,
    /// The robot's frames and speed limits.
    pub robot: RobotConfig,
}

/// `load(path)` for the file given, else for `dir/name` when it exists, else `builtin()`.
fn file_or_default<T>(
    given: Option<&Path>,
    dir: &Path,
    name: &str,
    load: impl Fn(&Path) -> Result<T, HookError>,
    builtin: impl Fn() -> T,
) -> Result<T, HookError> {
    match given {
        Some(p) => load(p),
        None if dir.join(name).is_file() => load(&dir.join(name)),
        None => Ok(builtin()),
    }
}

/// The count-to-diameter model: the calibration at `path` (whose sphere and inclination
/// setting then replace `config`'s, since its counts were taken with them), else the camera
/// model alone.
pub fn diameter_model(path: Option<&Path>, config: &mut EstimatorConfig) -> Result<DiameterModel, HookError> {
    let Some(path) = path else {
        return Ok(config.intrinsics_model());
    };
    let calibration = Calibration::load(path)?;
    if calibration.sphere_diameter_m != config.point_count.sphere_diameter_m {
        tracing::warn!(
            "{}: calibrated with a {:.0} mm sphere; using it instead of the configured {:.0} mm",
            path.display(),
            calibration.sphere_diameter_m * 1e3,
            config.point_count.sphere_diameter_m * 1e3
        );
        config.point_count.sphere_diameter_m = calibration.sphere_diameter_m;
    }
    config.point_count.correct_inclination = calibration.inclination_corrected;
    Ok(DiameterModel::Calibrated(calibration))
}

impl StackConfig {
    /// Reads every file `paths` names (or its default); each error names its file.
    pub fn load(paths: &StackPaths) -> Result<Self, HookError> {
        let dir = &paths.config_dir;
        let hook =
            file_or_default(paths.hook.as_deref(), dir, "hook.toml", HookConfig::from_file, HookConfig::default)?;
        let detection = file_or_default(
            paths.detection.as_deref(),
            dir,
            "detection.toml",
            |p| Ok(DetectionConfig::load(p)?),
            DetectionConfig::default,
        )?;
        let mut estimator = file_or_default(
            paths.estimator.as_deref(),
            dir,
            "estimator.toml",
            |p| Ok(EstimatorConfig::load(p)?),
            EstimatorConfig::default,
        )?;
        let planner = file_or_default(
            paths.planner.as_deref(),
            dir,
            "planner.toml",
            |p| Ok(PlannerConfig::from_file(p)?),
            PlannerConfig::default,
        )?;
        let robot_file = paths.robot.clone().unwrap_or_else(|| dir.join("robot.toml"));
        let robot = RobotConfig::from_file(&robot_file)?;
        let robot_model = RobotModel::from_urdf_file(&paths.urdf)?;
        let model = diameter_model(paths.calibration.as_deref(), &mut estimator)?;
        Ok(StackConfig { hook, detection, estimator, model, planner, robot_model, robot })
    }
}

/// The robot's stack: what the mission measures and plans with.
#[derive(Debug, Clone)]
pub struct RobotStack {
    /// Perception for the robot's camera.
    pub perception: Perception,
    /// The hook planner on the robot's URDF.
    pub planner: HookPlanner,
    /// The robot's hooking behaviour.
    pub config: HookConfig,
    /// The camera's optical frame in base_link, from the URDF (`frames.camera_link` of
    /// robot.toml).
    pub camera_in_base: Isometry3<f64>,
    /// The wheels as the URDF gives them: what odometry's travel is measured with.
    pub wheels: DiffDriveGeometry,
    /// The claw's shape, for the last look before the hook.
    pub claw: ClawModel,
}

impl RobotStack {
    /// The stack for a robot whose camera is `camera` (its intrinsics as its driver reports
    /// them), set up as `config` says.
    pub fn new(camera: &CameraModel, config: &StackConfig) -> Result<Self, HookError> {
        let perception = Perception::new(
            camera,
            config.detection.clone(),
            &config.estimator,
            config.model.clone(),
            config.hook.perception,
        )?;
        let planner = HookPlanner::new(&config.robot_model, &config.robot, config.planner.clone())?;
        let zero = config.robot_model.link_poses(&vec![0.0; config.robot_model.dof()])?;
        let camera_in_base = zero[config.robot_model.link_index(&config.robot.frames.camera_link)?];
        let wheels = DiffDriveGeometry::from_model(&config.robot_model)?;
        let claw_link = planner.claw().claw_link;
        let claw = ClawModel::new(&config.robot_model, &config.robot, claw_link, config.hook.claw_look.model_radius_m)?;
        Ok(RobotStack { perception, planner, config: config.hook.clone(), camera_in_base, wheels, claw })
    }

    /// The camera's optical frame in odom for the base at `base` (odom).
    pub fn camera_in_odom(&self, base: &Pose2) -> Isometry3<f64> {
        base.isometry() * self.camera_in_base
    }

    /// The instant (ns) an image stamped `stamp_ns` shows: the stamp less the camera's
    /// image delay (`perception.image_delay_s`). The camera's pose is looked up there.
    pub fn image_instant_ns(&self, stamp_ns: i64) -> i64 {
        stamp_ns - (self.config.perception.image_delay_s * 1e9).round() as i64
    }

    /// The base pose (odom) of a frame's camera pose.
    pub fn base_of(&self, camera_odom: &Isometry3<f64>) -> Pose2 {
        let base = camera_odom * self.camera_in_base.inverse();
        let forward = base.rotation * nalgebra::Vector3::x();
        Pose2::new(base.translation.vector.x, base.translation.vector.y, forward.y.atan2(forward.x))
    }

    /// How far the wheels rolled, (|left| + |right|) / 2, for the base to go from `from` to `to`
    /// along an arc (m): the travel odometry's drift grows with.
    ///
    /// ```
    /// # let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    /// # let paths = rung_hook::StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    /// # let camera = rung_rgbd::CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    /// # let stack = rung_hook::RobotStack::new(&camera, &rung_hook::StackConfig::load(&paths).unwrap()).unwrap();
    /// use rung_robot::Pose2;
    /// let straight = stack.wheel_travel(&Pose2::new(0.0, 0.0, 0.0), &Pose2::new(0.5, 0.0, 0.0));
    /// assert!((straight - 0.5).abs() < 1e-12);
    /// // A quarter turn in place rolls each wheel tread / 2 x pi / 2.
    /// let turn = stack.wheel_travel(&Pose2::new(0.0, 0.0, 0.0), &Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
    /// assert!((turn - 0.5 * stack.wheels.tread_m * std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    /// ```
    pub fn wheel_travel(&self, from: &Pose2, to: &Pose2) -> f64 {
        let step = from.relative(to);
        let ds = step.x.hypot(step.y);
        let half = 0.5 * self.wheels.tread_m * step.theta;
        0.5 * ((ds - half).abs() + (ds + half).abs())
    }

    /// The arm's joint names in chain order (joint1..joint6).
    pub fn joint_names(&self) -> Vec<String> {
        self.planner.chain().joints().iter().map(|j| j.name.clone()).collect()
    }

    /// What the planner knows of the world from `frame`: the `candidates` found in it other
    /// than the one at `target` as cylinders, the rest of its readings as occupied cubes but
    /// for those on or behind the arm itself, its joints at `arm` (empty: not known, none left
    /// out).
    pub fn planner_obstacles(
        &self,
        frame: &RgbdFrame,
        candidates: &[rung_detect::Candidate],
        target: &nalgebra::Point3<f64>,
        arm: &[f64],
    ) -> Vec<Obstacle> {
        let base = frame.camera_odom * self.camera_in_base.inverse();
        let own_arm: Vec<ClawPart> = if arm.is_empty() {
            Vec::new()
        } else {
            self.claw.parts_in_base(arm).into_iter().map(|p| ClawPart { pose: base * p.pose, ..p }).collect()
        };
        occupancy::planner_obstacles(
            &frame.depth,
            self.perception.camera(),
            &frame.camera_odom,
            candidates,
            target,
            &own_arm,
            &self.config.occupancy,
        )
    }
}
