//! FK of all links, the Jacobian, closed-form and iterative IK, self-collision.
//! `cargo bench -p rung-robot`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rung_robot::{ClosedFormIk, CollisionModel, IkSolver, IterativeIk, IterativeIkConfig, RobotModel};

fn benches(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
    let robot = RobotModel::from_urdf_file(path).expect("URDF");
    let arm = robot.chain("base_link", "claw_tcp").expect("arm");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    // 256 random configurations within the limits, their targets and random seeds.
    let qs: Vec<Vec<f64>> = (0..256).map(|_| arm.random_positions(&mut rng)).collect();
    let seeds: Vec<Vec<f64>> = (0..256).map(|_| arm.random_positions(&mut rng)).collect();
    let targets: Vec<_> = qs.iter().map(|q| arm.fk(q).expect("fk")).collect();
    let full: Vec<Vec<f64>> = qs
        .iter()
        .map(|q| {
            let mut v = vec![0.0; robot.dof()];
            for (i, &j) in arm.model_joints().iter().enumerate() {
                v[robot.slot_of(j).expect("slot")] = q[i];
            }
            v
        })
        .collect();

    let mut poses = Vec::new();
    let mut i = 0;
    c.bench_function("fk_all_links", |b| {
        b.iter(|| {
            i = (i + 1) % full.len();
            robot.link_poses_into(black_box(&full[i]), &mut poses).expect("fk");
            black_box(&poses);
        })
    });
    c.bench_function("fk_tcp", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(arm.fk(black_box(&qs[i])).expect("fk"))
        })
    });
    c.bench_function("jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(arm.jacobian(black_box(&qs[i])).expect("jacobian"))
        })
    });
    let closed = ClosedFormIk::new(&arm).expect("closed form");
    c.bench_function("ik_closed_form_all_solutions", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(closed.solve(black_box(&targets[i]), &seeds[i]).expect("ik"))
        })
    });
    let iterative = IterativeIk::new(&arm, IterativeIkConfig::default()).expect("iterative");
    c.bench_function("ik_iterative_random_seed", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(iterative.solve(black_box(&targets[i]), &seeds[i]).expect("ik"))
        })
    });
    let collisions = CollisionModel::new(&robot);
    let all_poses: Vec<_> = full.iter().map(|q| robot.link_poses(q).expect("fk")).collect();
    c.bench_function("self_collision_check", |b| {
        b.iter(|| {
            i = (i + 1) % all_poses.len();
            black_box(collisions.in_self_collision(black_box(&all_poses[i])).expect("check"))
        })
    });
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
