//! Planning time per hook (target: at most 20 ms): the paper's trial, the robot 1.0 m from a
//! ladder (two rails, five rungs, a wall behind), 0.1 m to the side, a 32 mm rung at 0.6 m.
//! Also a rung at 0.9 m, planned after the level approach fails: the slow path.
//! `cargo bench -p rung-plan`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rung_plan::{HookPlanner, PlanRequest, PlannerConfig, RungEstimate};
use rung_robot::{pose_from_xyz_rpy, Obstacle, Pose2, RobotConfig, RobotModel, Shape};

fn ladder(x: f64, rung_heights: &[f64], diameter: f64) -> Vec<Obstacle> {
    let half_pi = std::f64::consts::FRAC_PI_2;
    let mut out = Vec::new();
    for (i, &z) in rung_heights.iter().enumerate() {
        out.push(Obstacle {
            name: format!("rung {i}"),
            shape: Shape::Cylinder { radius: 0.5 * diameter, half_length: 0.2 },
            pose: pose_from_xyz_rpy(x, 0.0, z, half_pi, 0.0, 0.0),
        });
    }
    for (name, y) in [("left rail", 0.22), ("right rail", -0.22)] {
        out.push(Obstacle {
            name: name.into(),
            shape: Shape::Box { half_extents: nalgebra::Vector3::new(0.02, 0.02, 0.9) },
            pose: pose_from_xyz_rpy(x, y, 0.9, 0.0, 0.0, 0.0),
        });
    }
    out.push(Obstacle {
        name: "wall".into(),
        shape: Shape::Box { half_extents: nalgebra::Vector3::new(0.01, 1.5, 1.5) },
        pose: pose_from_xyz_rpy(x + 0.25, 0.0, 1.5, 0.0, 0.0, 0.0),
    });
    out
}

fn benches(c: &mut Criterion) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let model = RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).expect("URDF");
    let robot = RobotConfig::from_file(format!("{root}/config/robot.toml")).expect("robot.toml");
    let planner = HookPlanner::new(&model, &robot, PlannerConfig::default()).expect("planner");
    let request = PlanRequest {
        estimate: RungEstimate::horizontal_across([1.0, 0.0, 0.6], 0.032, 0.0005, 0.002),
        base: Pose2::new(0.0, 0.1, 0.0),
        arm: vec![0.0, -1.05, 1.05, 0.0, -1.5, 0.0], // stowed: config/trials.toml
        obstacles: ladder(1.0, &[0.3, 0.6, 0.9, 1.2, 1.5], 0.032),
    };
    planner.plan(&request).expect("the benchmark's hook plans");
    c.bench_function("plan_hook", |b| b.iter(|| black_box(planner.plan(black_box(&request)).expect("plan"))));
    // A rung at 0.9 m: the level approach fails for every candidate first, then a pitched one plans.
    let mut high = request.clone();
    high.estimate.centre.z = 0.9;
    high.obstacles = ladder(1.0, &[0.3, 0.6, 0.9, 1.2, 1.5], 0.032);
    planner.plan(&high).expect("the high rung plans");
    c.bench_function("plan_hook_high_rung", |b| b.iter(|| black_box(planner.plan(black_box(&high)).expect("plan"))));
}

criterion_group!(benches_group, benches);
criterion_main!(benches_group);
