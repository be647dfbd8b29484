//! The analytic geometric Jacobian against central finite differences of FK.

mod common;

use common::{arm, robot};
use nalgebra::UnitQuaternion;
use proptest::prelude::*;

fn rotation_vector(q: &UnitQuaternion<f64>) -> nalgebra::Vector3<f64> {
    q.scaled_axis()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn jacobian_matches_finite_differences(
        q1 in -2.3f64..2.3, q2 in -1.5f64..1.5, q3 in -1.5f64..1.5,
        q4 in -1.8f64..1.8, q5 in -1.5f64..1.5, q6 in -2.7f64..2.7,
    ) {
        let r = robot();
        let a = arm(&r);
        let q = [q1, q2, q3, q4, q5, q6];
        let j = a.jacobian(&q).unwrap();
        let h = 1e-6;
        for i in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (a.fk(&qp).unwrap(), a.fk(&qm).unwrap());
            let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let dr = rotation_vector(&(tp.rotation * tm.rotation.inverse())) / (2.0 * h);
            for k in 0..3 {
                prop_assert!((dp[k] - j[(k, i)]).abs() < 1e-8, "linear row {k} col {i}: {} vs {}", dp[k], j[(k, i)]);
                prop_assert!((dr[k] - j[(k + 3, i)]).abs() < 1e-8, "angular row {k} col {i}: {} vs {}", dr[k], j[(k + 3, i)]);
            }
        }
    }
}

#[test]
fn jacobian_at_zero_by_hand() {
    let r = robot();
    let a = arm(&r);
    let j = a.jacobian(&[0.0; 6]).unwrap();
    // TCP at (0.621, 0, 0.628). joint2: axis y through (0.15, 0.069, 0.334):
    // v = y x (0.471, -0.069, 0.294) = (0.294, 0, -0.471)
    let expect2 = [0.294, 0.0, -0.471, 0.0, 1.0, 0.0];
    // joint4: axis x through the TCP's line: no linear velocity
    let expect4 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    for k in 0..6 {
        assert!((j[(k, 1)] - expect2[k]).abs() < 1e-12, "row {k}: {}", j[(k, 1)]);
        assert!((j[(k, 3)] - expect4[k]).abs() < 1e-12);
    }
}
