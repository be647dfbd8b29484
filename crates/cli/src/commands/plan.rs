//! `rung plan` (one hook plan from a given rung pose or a dataset frame, written as JSON and a
//! trajectory CSV) and `rung check` (a saved plan's limits and collisions against a scene file).

use std::path::{Path, PathBuf};

use anyhow::Context;
use nalgebra::{Point3, Unit, Vector3};
use rung_detect::{frame_mounting, Detector};
use rung_plan::{check_plan, read_scene, HookPlan, HookPlanner, PlanRequest, RungEstimate};
use rung_rgbd::Dataset;
use rung_robot::{Pose2, RobotModel};

use super::stack_args::StackArgs;
use rung_hook::StackConfig;

/// `A,B,C`: three numbers.
fn parse_triple(text: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = text.split(',').filter_map(|s| s.trim().parse::<f64>().ok()).collect();
    match values[..] {
        [a, b, c] if values.iter().all(|v| v.is_finite()) && text.split(',').count() == 3 => Ok([a, b, c]),
        _ => Err(format!("{text:?} is not three numbers; give A,B,C, for example 1.0,0.0,0.6")),
    }
}

/// `Q1,...,Q6`: six joint values (rad).
fn parse_joints(text: &str) -> Result<Vec<f64>, String> {
    let values: Vec<f64> = text.split(',').filter_map(|s| s.trim().parse::<f64>().ok()).collect();
    if values.len() == 6 && text.split(',').count() == 6 && values.iter().all(|v| v.is_finite()) {
        Ok(values)
    } else {
        Err(format!("{text:?} is not six joint values; give Q1,...,Q6 in rad"))
    }
}

#[derive(clap::Args, Clone, Debug)]
#[command(allow_negative_numbers = true)]
pub struct PlanArgs {
    /// The rung's centre in odom (m): X,Y,Z. Or give --dataset.
    #[arg(long, value_parser = parse_triple, value_name = "X,Y,Z", required_unless_present = "dataset", conflicts_with = "dataset")]
    pub rung: Option<[f64; 3]>,
    /// The rung's axis direction in odom (default across: 0,1,0).
    #[arg(long, value_parser = parse_triple, value_name = "AX,AY,AZ", default_value = "0,1,0")]
    pub axis: [f64; 3],
    /// The rung's diameter (mm), with --rung.
    #[arg(long, required_unless_present = "dataset")]
    pub diameter_mm: Option<f64>,
    /// Standard deviation of the diameter estimate (mm).
    #[arg(long, default_value_t = 0.5)]
    pub diameter_std_mm: f64,
    /// Standard deviation of the centre estimate (mm).
    #[arg(long, default_value_t = 1.0)]
    pub centre_std_mm: f64,
    /// A dataset folder: plan for the rung detected in one of its frames (the robot standing at
    /// the odom origin, the camera where the URDF mounts it).
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// The frames.csv row (0-based) of --dataset.
    #[arg(long, default_value_t = 0, requires = "dataset")]
    pub row: usize,
    /// The base's pose in odom: X,Y,THETA (m, m, rad).
    #[arg(long, value_parser = parse_triple, value_name = "X,Y,THETA", default_value = "0,0,0")]
    pub base: [f64; 3],
    /// The arm's joints (rad); default the travel pose of config/trials.toml.
    #[arg(long, value_parser = parse_joints, value_name = "Q1,..,Q6")]
    pub arm: Option<Vec<f64>>,
    /// Obstacles (a scene file: see `rung check --help`).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Output folder for plan.json and trajectory.csv.
    #[arg(short, long, default_value = "out/plan")]
    pub output: PathBuf,
    #[command(flatten)]
    pub stack: StackArgs,
}

#[derive(clap::Args, Clone, Debug)]
pub struct CheckArgs {
    /// A plan.json written by `rung plan` or `rung trials --report`.
    pub plan: PathBuf,
    /// The scene to check against: TOML, one [[obstacle]] per primitive (name, shape =
    /// cylinder|capsule|box|sphere, radius_m, length_m or size_m, xyz_m, rpy_rad) in odom.
    #[arg(long)]
    pub scene: PathBuf,
    /// The robot's URDF.
    #[arg(long, default_value = "urdf/rung_robot.urdf")]
    pub urdf: PathBuf,
}

/// The rung detected in one dataset frame, in base_link of a robot at the odom origin.
fn rung_from_dataset(args: &PlanArgs, dir: &Path, stack: &StackConfig) -> anyhow::Result<RungEstimate> {
    let dataset = Dataset::open(dir)?;
    let row = dataset.rows.get(args.row).ok_or_else(|| {
        anyhow::anyhow!("{}: --row {} but frames.csv has {} rows", dir.display(), args.row, dataset.rows.len())
    })?;
    let detector = Detector::new(
        dataset.camera.clone(),
        stack.detection.clone(),
        stack.estimator.point_count.clone(),
        stack.model.clone(),
    )?;
    let depth = dataset.depth(row).with_context(|| format!("frames.csv line {}", row.line))?;
    let mounting = frame_mounting(&dataset, row, &detector.config.mounting);
    let found = detector.detect(&depth, &mounting)?;
    let target = found
        .target_candidate()
        .ok_or_else(|| anyhow::anyhow!("{}: no rung detected in frames.csv line {}", dir.display(), row.line))?;
    let model = &stack.robot_model;
    let zero = model.link_poses(&vec![0.0; model.dof()])?;
    let camera = zero[model.link_index(&stack.robot.frames.camera_link)?];
    let base = Pose2::new(args.base[0], args.base[1], args.base[2]).isometry() * camera;
    Ok(RungEstimate {
        centre: base * target.center_m,
        axis: Unit::new_normalize(base * target.axis.into_inner()),
        diameter_m: target.diameter_m,
        diameter_std_m: args.diameter_std_mm * 1e-3,
        centre_std_m: args.centre_std_mm * 1e-3,
    })
}

pub fn run_plan(args: PlanArgs) -> anyhow::Result<()> {
    let stack = args.stack.load()?;
    let estimate = match (&args.dataset, args.rung, args.diameter_mm) {
        (Some(dir), _, _) => rung_from_dataset(&args, dir, &stack)?,
        (None, Some(c), Some(d)) => {
            let axis = Vector3::from(args.axis);
            if !(axis.norm() > 1e-9) {
                anyhow::bail!("--axis {:?} is the zero vector; give a direction", args.axis);
            }
            RungEstimate {
                centre: Point3::from(c),
                axis: Unit::new_normalize(axis),
                diameter_m: d * 1e-3,
                diameter_std_m: args.diameter_std_mm * 1e-3,
                centre_std_m: args.centre_std_mm * 1e-3,
            }
        }
        _ => anyhow::bail!("give --rung X,Y,Z with --diameter-mm D, or --dataset DIR"),
    };
    let arm = match &args.arm {
        Some(arm) => arm.clone(),
        None => {
            let trials = args.stack.config_dir.join("trials.toml");
            super::config_or_default(
                None,
                &trials,
                |p| Ok(rung_sim::TrialConfig::from_file(p)?),
                rung_sim::TrialConfig::default,
            )?
            .start
            .arm_rad
        }
    };
    let obstacles = match &args.scene {
        Some(p) => read_scene(p)?,
        None => Vec::new(),
    };
    let planner = HookPlanner::new(&stack.robot_model, &stack.robot, stack.planner.clone())?;
    let request = PlanRequest { estimate, base: Pose2::new(args.base[0], args.base[1], args.base[2]), arm, obstacles };
    let plan = planner.plan(&request)?;
    std::fs::create_dir_all(&args.output).with_context(|| format!("creating {}", args.output.display()))?;
    let json = args.output.join("plan.json");
    std::fs::write(&json, plan.to_json()?).with_context(|| format!("writing {}", json.display()))?;
    let csv = args.output.join("trajectory.csv");
    let file = std::fs::File::create(&csv).with_context(|| format!("writing {}", csv.display()))?;
    plan.arm.write_csv(file)?;
    print_plan(&plan);
    println!("wrote {} and {}", json.display(), csv.display());
    Ok(())
}

fn print_plan(plan: &HookPlan) {
    let e = &plan.estimate;
    let g = &plan.base_goal;
    let c = &plan.clearances;
    println!(
        "rung {:.1} mm at {:.3} {:.3} {:.3} m (odom); base goal {:.3} {:.3} m heading {:.1} deg",
        e.diameter_m * 1e3,
        e.centre.x,
        e.centre.y,
        e.centre.z,
        g.x_m,
        g.y_m,
        g.theta_rad.to_degrees()
    );
    let p = plan.pre_insert_tcp.position_m;
    println!("pre-insert TCP {:.3} {:.3} {:.3} m (base_link at the goal)", p[0], p[1], p[2]);
    println!(
        "clearance {:.1} mm against {:.1} mm uncertainty; axis {:.1} mm past the tips; lower tine {:+.1} mm after the lift",
        c.throat_clearance_m * 1e3,
        c.uncertainty_m * 1e3,
        c.axis_past_tips_m * 1e3,
        c.lower_tine_gap_after_lift_m * 1e3
    );
    for phase in &plan.timings.phases {
        println!("  {:>20}: {:6.2} .. {:6.2} s", phase.phase, phase.start_s, phase.end_s);
    }
    println!(
        "planned in {:.1} ms, {} configurations checked, {} trajectory points",
        plan.timings.planning_ms,
        plan.timings.configurations_checked,
        plan.arm.points.len()
    );
}

pub fn run_check(args: CheckArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.plan).with_context(|| format!("reading {}", args.plan.display()))?;
    let plan = HookPlan::from_json(&text).with_context(|| format!("{}", args.plan.display()))?;
    let obstacles = read_scene(&args.scene)?;
    let model = RobotModel::from_urdf_file(&args.urdf)
        .with_context(|| format!("loading the robot from {}", args.urdf.display()))?;
    let report = check_plan(&plan, &obstacles, &model)
        .with_context(|| format!("{} against {}", args.plan.display(), args.scene.display()))?;
    println!(
        "{}: valid against {} ({} obstacles, {} taken for the target rung)",
        args.plan.display(),
        args.scene.display(),
        obstacles.len(),
        report.target_obstacles
    );
    println!(
        "  {} arm configurations and {} base poses checked; peak velocity {:.0} % and acceleration {:.0} % of the limits",
        report.configurations_checked,
        report.base_poses_checked,
        100.0 * report.max_velocity_fraction,
        100.0 * report.max_acceleration_fraction
    );
    println!(
        "  closest joint to a limit {:.3} rad; largest step {:.4} rad; base clearance {}",
        report.min_limit_distance_rad,
        report.max_joint_step_rad,
        report.base_clearance_m.map_or("-".into(), |d| format!("{:.0} mm", d * 1e3))
    );
    if let Some(c) = &report.arm_clearance {
        println!(
            "  the arm comes nearest `{}`: {:.1} mm at {:.2} s ({})",
            c.obstacle,
            c.distance_m * 1e3,
            c.time_s,
            c.phase
        );
    }
    Ok(())
}
