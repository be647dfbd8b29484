//! `rung robot info | fk | ik | ik-bench`: the robot's kinematics from its URDF.

use std::path::PathBuf;

use anyhow::Context;
use rung_robot::{
    pose_from_xyz_rpy, rpy, run_ik_bench, Chain, ClosedFormIk, IkBenchReport, IkSolution, IkSolver, IterativeIk,
    RobotConfig, RobotModel,
};

/// Where the robot description and its config live.
#[derive(clap::Args, Clone, Debug)]
pub struct RobotFiles {
    /// The robot's URDF.
    #[arg(long, default_value = "urdf/rung_robot.urdf")]
    pub urdf: PathBuf,
    /// Base limits, arm speed fraction, IK settings and frame names.
    #[arg(long, default_value = "config/robot.toml")]
    pub config: PathBuf,
}

#[derive(clap::Subcommand, Clone, Debug)]
pub enum RobotCommand {
    /// Joints, limits, reach and the TCP of the robot.
    Info {
        #[command(flatten)]
        files: RobotFiles,
    },
    /// The TCP and camera poses (in the arm's root frame) for six arm joint values, rad.
    #[command(allow_negative_numbers = true)]
    Fk {
        /// joint1 .. joint6, rad.
        #[arg(num_args = 6, value_names = ["Q1", "Q2", "Q3", "Q4", "Q5", "Q6"], required = true)]
        q: Vec<f64>,
        #[command(flatten)]
        files: RobotFiles,
    },
    /// Arm joint values that put the TCP at a pose (m, rad; fixed-axis roll, pitch, yaw) in the
    /// arm's root frame.
    #[command(allow_negative_numbers = true)]
    Ik {
        x: f64,
        y: f64,
        z: f64,
        roll: f64,
        pitch: f64,
        yaw: f64,
        /// Print every solution within the limits (closed form), not only the nearest the seed.
        #[arg(long)]
        all: bool,
        /// Use the iterative solver even when the closed form applies.
        #[arg(long)]
        iterative: bool,
        /// Preferred joint values, rad (default all zero).
        #[arg(long, num_args = 6, value_names = ["Q1", "Q2", "Q3", "Q4", "Q5", "Q6"])]
        seed: Option<Vec<f64>>,
        #[command(flatten)]
        files: RobotFiles,
    },
    /// IK harness: random configurations within the limits, FK, IK from a random seed;
    /// success rate, median and p99 time, worst pose error, for both solvers.
    IkBench {
        /// Round trips per solver.
        #[arg(long, default_value_t = 10_000)]
        count: usize,
        /// Seed of the random configurations.
        #[arg(long, default_value_t = 1)]
        rng_seed: u64,
        #[command(flatten)]
        files: RobotFiles,
    },
}

struct Loaded {
    robot: RobotModel,
    config: RobotConfig,
    arm: Chain,
}

fn load(files: &RobotFiles) -> anyhow::Result<Loaded> {
    let robot = RobotModel::from_urdf_file(&files.urdf)?;
    let config = RobotConfig::from_file(&files.config)?;
    let arm = robot
        .chain(&config.frames.arm_root_link, &config.frames.tcp_link)
        .with_context(|| format!("the arm chain named in {}", files.config.display()))?;
    Ok(Loaded { robot, config, arm })
}

fn pose_line(p: &rung_robot::nalgebra::Isometry3<f64>) -> String {
    let t = p.translation.vector;
    let (r, pi, y) = rpy(&p.rotation);
    let q = p.rotation.coords;
    format!(
        "xyz [{:.6}, {:.6}, {:.6}] m  rpy [{:.6}, {:.6}, {:.6}] rad  quaternion xyzw [{:.6}, {:.6}, {:.6}, {:.6}]",
        t.x, t.y, t.z, r, pi, y, q.x, q.y, q.z, q.w
    )
}

pub fn run(command: RobotCommand) -> anyhow::Result<()> {
    match command {
        RobotCommand::Info { files } => info(&files),
        RobotCommand::Fk { q, files } => fk(&files, &q),
        RobotCommand::Ik { x, y, z, roll, pitch, yaw, all, iterative, seed, files } => {
            ik(&files, pose_from_xyz_rpy(x, y, z, roll, pitch, yaw), all, iterative, seed)
        }
        RobotCommand::IkBench { count, rng_seed, files } => ik_bench(&files, count, rng_seed),
    }
}

fn info(files: &RobotFiles) -> anyhow::Result<()> {
    let Loaded { robot, config, arm } = load(files)?;
    println!(
        "robot `{}` from {}: {} links, {} movable joints",
        robot.name(),
        files.urdf.display(),
        robot.links().len(),
        robot.dof()
    );
    println!("{:<20} {:<11} {:>11} {:>11} {:>10}", "joint", "type", "lower rad", "upper rad", "vel rad/s");
    for j in robot.movable_joints() {
        println!(
            "{:<20} {:<11} {:>11.4} {:>11.4} {:>10.2}",
            j.name,
            format!("{:?}", j.kind).to_lowercase(),
            j.limits.lower,
            j.limits.upper,
            j.limits.velocity
        );
    }
    let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
    println!("arm chain {} -> {}: {}", arm.root(), arm.tip(), names.join(", "));
    match ClosedFormIk::new(&arm) {
        Ok(ik) => {
            let w = ik.wrist_centre();
            println!("closed-form IK: yes (spherical wrist, centre at zero [{:.4}, {:.4}, {:.4}] m)", w.x, w.y, w.z);
        }
        Err(e) => println!("closed-form IK: no ({e})"),
    }
    println!("TCP `{}` at zero: {}", arm.tip(), pose_line(&arm.fk(&vec![0.0; arm.dof()])?));
    println!("reach (TCP from joint1's origin, max of 100000 samples): {:.4} m", arm.sampled_reach(100_000, 1));
    let camera = robot.chain(arm.root(), &config.frames.camera_link)?;
    println!("camera `{}`: {}", camera.tip(), pose_line(&camera.fk(&vec![0.0; camera.dof()])?));
    let base = rung_robot::DiffDrive::from_model(&robot, config.base)?;
    println!(
        "base: wheel radius {:.4} m, tread {:.4} m, top speed {:.3} m/s, top turn rate {:.3} rad/s",
        base.geometry.wheel_radius_m,
        base.geometry.tread_m,
        base.max_speed_m_per_s(),
        base.max_turn_rate_rad_per_s()
    );
    let collisions = rung_robot::CollisionModel::new(&robot);
    println!(
        "self-collision: {} primitive pairs checked, {} adjacent link pairs ignored",
        collisions.pair_count(),
        robot.adjacent_link_pairs().len()
    );
    Ok(())
}

fn fk(files: &RobotFiles, q: &[f64]) -> anyhow::Result<()> {
    let Loaded { robot, config, arm } = load(files)?;
    println!("TCP `{}` in `{}`: {}", arm.tip(), arm.root(), pose_line(&arm.fk(q)?));
    let camera = robot.chain(arm.root(), &config.frames.camera_link)?;
    println!("camera `{}` in `{}`: {}", camera.tip(), camera.root(), pose_line(&camera.fk(&vec![0.0; camera.dof()])?));
    Ok(())
}

fn print_solution(i: usize, s: &IkSolution, seed: &[f64]) {
    let q: Vec<String> = s.positions.iter().map(|v| format!("{v:.6}")).collect();
    let d = s.positions.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    println!(
        "solution {i}: q [{}] rad  (error {:.1e} m, {:.1e} rad; {:.3} rad from the seed)",
        q.join(", "),
        s.error.position,
        s.error.orientation,
        d
    );
}

fn ik(
    files: &RobotFiles,
    target: rung_robot::nalgebra::Isometry3<f64>,
    all: bool,
    iterative: bool,
    seed: Option<Vec<f64>>,
) -> anyhow::Result<()> {
    let Loaded { config, arm, .. } = load(files)?;
    let seed = seed.unwrap_or_else(|| vec![0.0; arm.dof()]);
    let closed = if iterative { None } else { ClosedFormIk::new(&arm).ok() };
    let (name, solutions) = match &closed {
        Some(ik) => ("closed form", ik.solve(&target, &seed)?),
        None => ("iterative", IterativeIk::new(&arm, config.ik.clone())?.solve(&target, &seed)?),
    };
    println!("{} solution(s) within the limits ({name}), nearest the seed first:", solutions.len());
    for (i, s) in solutions.iter().enumerate().take(if all { usize::MAX } else { 1 }) {
        print_solution(i, s, &seed);
    }
    Ok(())
}

fn print_report(name: &str, tolerance: f64, r: &IkBenchReport) {
    println!(
        "{name}: {}/{} succeeded ({:.3}%) within {tolerance:.0e} m and {tolerance:.0e} rad; generating configuration found in {}",
        r.successes,
        r.count,
        100.0 * r.success_rate(),
        r.found_original
    );
    println!(
        "  time per solve: median {:.2} us, mean {:.2} us, p99 {:.2} us, max {:.1} us; worst error {:.2e} m, {:.2e} rad; {:.2} solutions per target",
        r.median_s * 1e6,
        r.mean_s * 1e6,
        r.p99_s * 1e6,
        r.max_s * 1e6,
        r.worst_position_error_m,
        r.worst_orientation_error_rad,
        r.mean_solutions
    );
}

fn ik_bench(files: &RobotFiles, count: usize, rng_seed: u64) -> anyhow::Result<()> {
    let Loaded { config, arm, .. } = load(files)?;
    println!(
        "IK harness on {} -> {}: {count} random configurations within the limits, random seeds",
        arm.root(),
        arm.tip()
    );
    match ClosedFormIk::new(&arm) {
        Ok(ik) => print_report("closed form", 1e-9, &run_ik_bench(&arm, &ik, count, 1e-9, 1e-9, rng_seed)),
        Err(e) => println!("closed form: not applicable ({e})"),
    }
    let ik = IterativeIk::new(&arm, config.ik.clone())?;
    let (tp, tr) = (config.ik.position_tolerance_m, config.ik.orientation_tolerance_rad);
    let report = run_ik_bench(&arm, &ik, count, tp, tr, rng_seed);
    print_report("iterative", tp.max(tr), &report);
    Ok(())
}
