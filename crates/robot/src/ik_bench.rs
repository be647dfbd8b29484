//! The IK harness: random configurations within the limits, FK, IK from a random seed;
//! success rate, median and p99 time, worst pose error.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::chain::Chain;
use crate::ik::{joint_distance, IkSolver};
use crate::pose::PoseError;

/// What [`run_ik_bench`] measured.
#[derive(Clone, Debug, PartialEq)]
pub struct IkBenchReport {
    /// Targets tried.
    pub count: usize,
    /// Targets whose best solution was within the tolerances.
    pub successes: usize,
    /// Targets for which some returned solution equals the generating configuration
    /// (within 1e-6 rad per joint): how often the solver finds *that* branch too.
    pub found_original: usize,
    /// Median wall time of one `solve` call (s).
    pub median_s: f64,
    /// Mean wall time of one `solve` call (s).
    pub mean_s: f64,
    /// 99th percentile of the wall time (s).
    pub p99_s: f64,
    /// Slowest call (s).
    pub max_s: f64,
    /// Largest position error over every returned solution (m).
    pub worst_position_error_m: f64,
    /// Largest orientation error over every returned solution (rad).
    pub worst_orientation_error_rad: f64,
    /// Mean number of solutions returned per successful call.
    pub mean_solutions: f64,
}

impl IkBenchReport {
    /// `successes / count`.
    pub fn success_rate(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.successes as f64 / self.count as f64
        }
    }
}

/// Runs `count` round trips of `solver` on `chain`: a random configuration within the limits,
/// its FK pose as the target, a random seed; a call succeeds when its best solution is within
/// the tolerances (m, rad). `rng_seed` makes the run reproducible.
///
/// ```
/// use rung_robot::{run_ik_bench, ClosedFormIk, RobotModel};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/rung_robot.urdf");
/// let robot = RobotModel::from_urdf_file(path).unwrap();
/// let arm = robot.chain("base_link", "claw_tcp").unwrap();
/// let ik = ClosedFormIk::new(&arm).unwrap();
/// let report = run_ik_bench(&arm, &ik, 100, 1e-9, 1e-9, 3);
/// assert_eq!(report.successes, 100);
/// ```
pub fn run_ik_bench(
    chain: &Chain,
    solver: &dyn IkSolver,
    count: usize,
    position_tolerance_m: f64,
    orientation_tolerance_rad: f64,
    rng_seed: u64,
) -> IkBenchReport {
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let mut times = Vec::with_capacity(count);
    let mut successes = 0;
    let mut found_original = 0;
    let mut solutions = 0usize;
    let mut worst = PoseError { position: 0.0, orientation: 0.0 };
    for _ in 0..count {
        let q = chain.random_positions(&mut rng);
        let seed = chain.random_positions(&mut rng);
        let target = chain.fk_unchecked(&q);
        let start = Instant::now();
        let result = solver.solve(&target, &seed);
        times.push(start.elapsed().as_secs_f64());
        let Ok(sols) = result else {
            continue;
        };
        for s in &sols {
            worst.position = worst.position.max(s.error.position);
            worst.orientation = worst.orientation.max(s.error.orientation);
        }
        if sols.first().is_some_and(|s| s.error.within(position_tolerance_m, orientation_tolerance_rad)) {
            successes += 1;
            solutions += sols.len();
        }
        if sols.iter().any(|s| joint_distance(&s.positions, &q) < 1e-6) {
            found_original += 1;
        }
    }
    times.sort_by(f64::total_cmp);
    let pick = |f: f64| {
        if times.is_empty() {
            0.0
        } else {
            times[((times.len() - 1) as f64 * f).round() as usize]
        }
    };
    IkBenchReport {
        count,
        successes,
        found_original,
        median_s: pick(0.5),
        mean_s: if times.is_empty() { 0.0 } else { times.iter().sum::<f64>() / times.len() as f64 },
        p99_s: pick(0.99),
        max_s: times.last().copied().unwrap_or(0.0),
        worst_position_error_m: worst.position,
        worst_orientation_error_rad: worst.orientation,
        mean_solutions: if successes > 0 { solutions as f64 / successes as f64 } else { 0.0 },
    }
}
