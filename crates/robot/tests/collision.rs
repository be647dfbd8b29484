//! Collision shapes placed by FK: self-collision with adjacent links ignored, obstacles.

mod common;

use common::{arm, full, robot, H};
use rung_robot::{pose_from_xyz_rpy, CollisionModel, Obstacle, RobotError, Shape};

#[test]
fn adjacent_pairs_are_the_joined_links() {
    let r = robot();
    let name = |i: usize| r.links()[i].name.clone();
    let pairs: Vec<(String, String)> = r.adjacent_link_pairs().into_iter().map(|(a, b)| (name(a), name(b))).collect();
    assert_eq!(pairs.len(), 14);
    for (a, b) in [
        ("base_link", "link1"),
        ("link1", "link2"),
        ("link6", "link7"),
        ("link7", "claw_link"),
        ("mast_link", "camera_link"),
        ("base_link", "left_wheel_link"),
    ] {
        assert!(pairs.iter().any(|(x, y)| (x == a && y == b) || (x == b && y == a)), "{a}-{b}");
    }
    // non-adjacent links are checked
    assert!(!pairs.iter().any(|(x, y)| (x == "link5" && y == "claw_link") || (x == "claw_link" && y == "link5")));
}

#[test]
fn self_collision_by_configuration() {
    let r = robot();
    let a = arm(&r);
    let c = CollisionModel::new(&r);
    let at = |q: [f64; 6]| c.self_collisions(&r.link_poses(&full(&r, &a, &q)).unwrap()).unwrap();
    assert!(at([0.0; 6]).is_empty());
    assert!(at([0.0, 0.0, -H, 0.0, -H, 0.0]).is_empty()); // forearm up, claw forward
                                                          // forearm folded down beside the upper arm
    let folded = at([0.0, 0.0, H, 0.0, H, 0.0]);
    assert!(folded.iter().any(|x| x.first == "link3" && x.second == "link5"), "{folded:?}");
    // upper arm swung back into the camera mast
    let back = at([0.0, -H, 0.0, 0.0, 0.0, 0.0]);
    assert!(back.iter().any(|x| x.first == "mast_link" && x.second == "claw_link"), "{back:?}");
    assert!(c.in_self_collision(&r.link_poses(&full(&r, &a, &[0.0, -H, 0.0, 0.0, 0.0, 0.0])).unwrap()).unwrap());
    assert!(matches!(c.self_collisions(&[]), Err(RobotError::WrongLinkPoseCount { .. })));
}

#[test]
fn obstacles_and_distances() {
    let r = robot();
    let c = CollisionModel::new(&r);
    let poses = r.link_poses(&vec![0.0; r.dof()]).unwrap();
    // A ball 0.10 m beyond the tine tips (tips at x = 0.621 + 0.05 = 0.671), on the TCP's line.
    let ball = Obstacle {
        name: "ball".into(),
        shape: Shape::Sphere { radius: 0.02 },
        pose: pose_from_xyz_rpy(0.671 + 0.12, 0.0, 0.628 + 0.0335, 0.0, 0.0, 0.0),
    };
    let claw = r.link_index("claw_link").unwrap();
    let d = c.distance_to(&poses, &[claw], &ball).unwrap();
    assert!((d - 0.10).abs() < 1e-6, "{d}");
    assert!(c.obstacle_contacts(&poses, &[ball]).unwrap().is_empty());
    // The base body's front face is at x = 0.2425, top at z = 0.175.
    let wall = Obstacle {
        name: "wall".into(),
        shape: Shape::Box { half_extents: nalgebra::Vector3::new(0.05, 1.0, 1.0) },
        pose: pose_from_xyz_rpy(0.2425 + 0.05 - 0.001, 0.0, 1.0, 0.0, 0.0, 0.0),
    };
    let hits = c.obstacle_contacts(&poses, &[wall]).unwrap();
    assert!(hits.iter().any(|h| h.first == "base_link" && h.second == "wall"), "{hits:?}");
    let bad =
        Obstacle { name: "flat".into(), shape: Shape::Sphere { radius: -1.0 }, pose: nalgebra::Isometry3::identity() };
    assert!(matches!(c.obstacle_contacts(&poses, &[bad]), Err(RobotError::InvalidObstacle { .. })));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
    /// The pruned distance is the exact one whenever it is below its limit, and never claims a
    /// distance under the limit that the exact one does not have.
    #[test]
    fn a_distance_below_a_limit_is_the_exact_distance(
        q in proptest::array::uniform6(-1.5f64..1.5),
        centre in proptest::array::uniform3(-0.8f64..0.8),
        half in proptest::array::uniform3(0.01f64..0.3),
        limit in 0.0f64..0.6,
        claw_only in proptest::bool::ANY,
    ) {
        let r = robot();
        let c = CollisionModel::new(&r);
        let mut joints = vec![0.0; r.dof()];
        let n = joints.len();
        joints[n - 6..].copy_from_slice(&q);
        let poses = r.link_poses(&joints).unwrap();
        let links = if claw_only { vec![r.link_index("claw_link").unwrap()] } else { Vec::new() };
        let box_ = Obstacle {
            name: "box".into(),
            shape: Shape::Box { half_extents: nalgebra::Vector3::from(half) },
            pose: pose_from_xyz_rpy(0.3 + centre[0], centre[1], 0.6 + centre[2], 0.3, -0.2, 0.1),
        };
        let exact = c.distance_to(&poses, &links, &box_).unwrap();
        let below = c.distance_below(&poses, &links, &box_, limit).unwrap();
        if exact < limit {
            proptest::prop_assert_eq!(below, exact);
        } else {
            proptest::prop_assert!(below >= limit, "{below} under the limit {limit}, exact {exact}");
        }
    }
}
