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
