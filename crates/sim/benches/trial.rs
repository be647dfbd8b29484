//! One whole autonomous hooking trial (render, detect, estimate, plan, execute, judge): the
//! time per trial gives trials per minute (`rung trials` runs them in parallel on every core).

use criterion::{criterion_group, criterion_main, Criterion};
use rung_cylinder::EstimatorConfig;
use rung_detect::DetectionConfig;
use rung_plan::PlannerConfig;
use rung_robot::{RobotConfig, RobotModel};
use rung_sim::{Perception, SensorConfig, TrialConfig, TrialRunner};

fn trial(c: &mut Criterion) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let model = RobotModel::from_urdf_file(format!("{root}/urdf/rung_robot.urdf")).unwrap();
    let robot = RobotConfig::from_file(format!("{root}/config/robot.toml")).unwrap();
    let config = TrialConfig::default();
    let sensor = SensorConfig::default();
    let estimator = EstimatorConfig::default();
    let perception = Perception::new(
        &sensor.camera_model(),
        DetectionConfig::default(),
        &estimator,
        estimator.intrinsics_model(),
        config.perception,
    )
    .unwrap();
    let runner = TrialRunner::new(config, sensor, perception, &model, &robot, PlannerConfig::default()).unwrap();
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
