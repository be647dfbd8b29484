//! One whole autonomous hooking trial (render, detect, estimate, plan, execute, judge): the
//! time per trial gives trials per minute (`rung trials` runs them in parallel on every core).

use criterion::{criterion_group, criterion_main, Criterion};
use rung_hook::{StackConfig, StackPaths};
use rung_sim::TrialRunner;

fn trial(c: &mut Criterion) {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let paths =
        StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    let stack = StackConfig::load(&paths).unwrap();
    let runner = TrialRunner::new(Default::default(), Default::default(), &stack).unwrap();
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
