//! One whole autonomous hooking trial (render, detect, estimate, plan, execute, judge): the
//! time per trial gives trials per minute (`rung trials` runs them in parallel on every core).
//! Measured in a world the robot knows exactly and with the realistic faults drawn per trial
//! (`rung trials --faults realistic`, the default of `make run`).

use criterion::{criterion_group, criterion_main, Criterion};
use rung_hook::{StackConfig, StackPaths};
use rung_sim::{FaultPreset, TrialConfig, TrialRunner};

fn trial(c: &mut Criterion) {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let paths =
        StackPaths { config_dir: root.join("config"), urdf: root.join("urdf/rung_robot.urdf"), ..Default::default() };
    let stack = StackConfig::load(&paths).unwrap();
    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    for (name, preset) in
        [("one autonomous hooking trial", FaultPreset::None), ("one trial, realistic faults", FaultPreset::Realistic)]
    {
        let mut config = TrialConfig::default();
        config.faults.preset = preset;
        let runner = TrialRunner::new(config, Default::default(), &stack).unwrap();
        let mut seed = 90_000;
        group.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                runner.run(seed, false).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, trial);
criterion_main!(benches);
