//! A saved plan as `rung check` reads it: first byte even, the rest is `plan.json`
//! (`HookPlan::from_json`, then `check_plan` against the repository's robot); odd, the rest is
//! `trajectory.csv` (`JointTrajectory::read_csv`, then sampled as the executor samples it).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rung_fuzz::one_line;
use rung_plan::{check_plan, HookPlan, JointTrajectory};
use rung_robot::RobotModel;

fn robot() -> &'static RobotModel {
    static ROBOT: OnceLock<RobotModel> = OnceLock::new();
    ROBOT.get_or_init(|| RobotModel::from_urdf_str(include_str!("../../urdf/rung_robot.urdf")).unwrap())
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    if which % 2 == 0 {
        let plan = HookPlan::from_json(text);
        if let Ok(plan) = &plan {
            one_line(check_plan(plan, &[], robot()));
        }
        one_line(plan);
    } else {
        let trajectory = JointTrajectory::read_csv(rest);
        if let Ok(t) = &trajectory {
            let end = t.duration_s();
            for s in [0.0, 0.5 * end, end, end + 1.0] {
                let _ = t.positions_at(s);
            }
        }
        one_line(trajectory);
    }
});
