//! Each ROS message as the nodes decode it: the first byte chooses the type, the rest is the
//! serialized message (4-byte encapsulation header and CDR body) given to `rung_msgs::from_cdr`,
//! then what the nodes do with it (images into `DepthImage`/`ColorImage` and the camera input,
//! `camera_info` into a `CameraModel`, clicks into pixels, odometry into a pose, joint states
//! into the arm's positions, trajectories through `trajectory_from_msg`). A message that decodes
//! must encode to bytes that decode to the same encoding again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Isometry3;
use rung_fuzz::one_line;
use rung_hook::RgbdFrame;
use rung_msgs::geometry_msgs::{PointStamped, PoseStamped, Twist};
use rung_msgs::nav_msgs::Odometry;
use rung_msgs::sensor_msgs::{CameraInfo, Image, JointState};
use rung_msgs::std_msgs::{Bool, Header};
use rung_msgs::trajectory_msgs::JointTrajectory;
use rung_msgs::visualization_msgs::Marker;
use rung_msgs::{from_cdr, to_cdr, RosMessage, RungEstimate};
use rung_rgbd::{CameraModel, ColorImage, DepthImage};
use rung_ros::convert;
use rung_ros::perceive::{CameraInput, Pointing};
use rung_ros::NodeConfig;

/// Decodes `bytes` as `M`; a decoded message round-trips through its encoding.
fn decode<M: RosMessage>(bytes: &[u8]) -> Option<M> {
    let result = from_cdr::<M>(bytes);
    let message = match result {
        Ok(m) => m,
        Err(e) => {
            one_line::<(), _>(Err(e));
            return None;
        }
    };
    let once = to_cdr(&message);
    let again: M = from_cdr(&once).expect("an encoded message decodes");
    assert_eq!(once, to_cdr(&again), "{} does not round-trip", M::ROS_TYPE);
    Some(message)
}

fn camera() -> CameraModel {
    CameraModel::pinhole(4, 3, 3.0, 3.0, 1.5, 1.0)
}

fn arm() -> Vec<String> {
    (1..=6).map(|i| format!("joint{i}")).collect()
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, bytes)) = data.split_first() else { return };
    let config = NodeConfig::default();
    match which % 12 {
        0 | 1 => {
            let Some(image) = decode::<Image>(bytes) else { return };
            let depth = DepthImage::from_msg(&image);
            if let Ok(d) = &depth {
                assert_eq!(d.data.len(), d.width as usize * d.height as usize);
            }
            one_line(depth);
            let color = ColorImage::from_msg(&image);
            if let Ok(c) = &color {
                assert_eq!(c.data.len(), c.width as usize * c.height as usize * 3);
            }
            one_line(color);
            let mut input = CameraInput::new(camera(), config.window.clone());
            input.on_color(&image, 0);
            input.on_depth(&image, 0);
        }
        2 => {
            let Some(info) = decode::<CameraInfo>(bytes) else { return };
            let camera = CameraModel::from_camera_info(&info);
            if let Ok(c) = &camera {
                let _ = c.check_pixel(c.cx, c.cy);
                let _ = c.ray(0.0, 0.0);
            }
            one_line(camera);
        }
        3 => {
            let Some(click) = decode::<PointStamped>(bytes) else { return };
            let frame = RgbdFrame {
                depth: DepthImage::new(4, 3),
                color: None,
                camera_odom: Isometry3::identity(),
                stamp_ns: 0,
            };
            for pointing in [Pointing::clicked(&click), Pointing::pixel(&click)] {
                one_line(pointing.pixel_in(&frame, &camera(), &config.frames, &Isometry3::identity()));
            }
        }
        4 => {
            let Some(odom) = decode::<Odometry>(bytes) else { return };
            let _ = convert::odometry_pose(&odom);
        }
        5 => {
            let Some(state) = decode::<JointState>(bytes) else { return };
            let _ = convert::joint_positions(&state, &arm());
        }
        6 => {
            let Some(trajectory) = decode::<JointTrajectory>(bytes) else { return };
            for names in [arm(), trajectory.joint_names.clone()] {
                let t = convert::trajectory_from_msg(&trajectory, &names);
                if let Ok(t) = &t {
                    let end = t.duration_s();
                    for s in [0.0, 0.5 * end, end] {
                        let _ = t.positions_at(s);
                    }
                }
                one_line(t);
            }
        }
        7 => {
            let _ = decode::<Bool>(bytes);
        }
        8 => {
            let _ = decode::<RungEstimate>(bytes);
        }
        9 => {
            let _ = decode::<Twist>(bytes);
            let _ = decode::<PoseStamped>(bytes);
        }
        10 => {
            let _ = decode::<Header>(bytes);
        }
        _ => {
            let _ = decode::<Marker>(bytes);
        }
    }
});
