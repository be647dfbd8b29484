//! One whole autonomous hooking trial (render, detect, estimate, plan, execute, judge): the
//! time per trial gives trials per minute (`rung trials` runs them in parallel on every core).

use criterion::{criterion_group, criterion_main, Criterion};
use rung_robot::{RobotConfig, RobotModel};
use rung_sim::TrialRunner;

fn trial(c: &mut Criterion) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let model = RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    let robot = RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    let runner = TrialRunner::with_defaults(&model, &robot).unwrap();
    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    let mut seed = 90_000;
    group.bench_function("one autonomous hooking trial", |b| {
        b.iter(|| {
            seed += 1;
            runner.run(seed, false).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, trial);
criterion_main!(benches);
