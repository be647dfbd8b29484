//! The robot description: `RobotModel::from_urdf_str`, then what the stack does with a model
//! first (FK at zero, every link's chain from the root, the collision model).
#![no_main]

use libfuzzer_sys::fuzz_target;
use rung_fuzz::one_line;
use rung_robot::{CollisionModel, RobotModel};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let result = RobotModel::from_urdf_str(text);
    if let Ok(model) = &result {
        let zeros = vec![0.0; model.dof()];
        let poses = model.link_poses(&zeros).expect("zero is a valid position of a parsed model");
        let root = model.root_link().name.clone();
        for link in model.links().iter().take(64) {
            let chain = model.chain(&root, &link.name).expect("every link hangs below the root");
            one_line(chain.fk(&vec![0.0; chain.dof()]));
        }
        let collisions = CollisionModel::new(model);
        one_line(collisions.self_collisions(&poses));
        let _ = model.adjacent_link_pairs();
    }
    one_line(result);
});
