//! rosbag2 recordings: a bare `.mcap` file (input starting with the MCAP magic) or a bag folder,
//! `metadata.yaml` and one `.mcap` file (input: a little-endian u16 length, that many bytes of
//! `metadata.yaml`, the rest the `.mcap` file `rec_0.mcap`). Opened with `Bag::open`, every
//! topic's messages read, the images and camera_info decoded, and RGB-D frames paired on the
//! RealSense topics, as `rung estimate --bag` and `rung detect --bag` do.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rung_fuzz::{one_line, scratch, write};
use rung_msgs::from_cdr;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_rgbd::{Bag, FrameTopics};

/// At most this many messages or frames per run (a long bag is no more interesting).
const MAX_ITEMS: usize = 256;

fuzz_target!(|data: &[u8]| {
    let path = if data.starts_with(b"\x89MCAP0\r\n") {
        write("bare.mcap", data)
    } else {
        if data.len() < 2 {
            return;
        }
        let n = u16::from_le_bytes([data[0], data[1]]) as usize;
        let rest = &data[2..];
        let (meta, mcap) = rest.split_at(n.min(rest.len()));
        let root = scratch().join("bag");
        std::fs::create_dir_all(&root).unwrap();
        std::fs::write(root.join("metadata.yaml"), meta).unwrap();
        std::fs::write(root.join("rec_0.mcap"), mcap).unwrap();
        root
    };
    let bag = match Bag::open(&path) {
        Ok(bag) => bag,
        Err(e) => return one_line::<(), _>(Err(e)),
    };
    let names: Vec<&str> = bag.topics().iter().map(|t| t.name.as_str()).collect();
    match bag.messages(&names) {
        Ok(messages) => {
            for message in messages.take(MAX_ITEMS) {
                let Ok(message) = message else {
                    one_line(message);
                    break;
                };
                let kind = bag.topic(&message.topic).map(|t| t.type_name.clone()).unwrap_or_default();
                if kind == "sensor_msgs/msg/Image" {
                    one_line(from_cdr::<Image>(&message.data));
                } else if kind == "sensor_msgs/msg/CameraInfo" {
                    one_line(from_cdr::<CameraInfo>(&message.data));
                }
            }
        }
        Err(e) => one_line::<(), _>(Err(e)),
    }
    match bag.frames(&FrameTopics::default(), 0.02) {
        Ok(frames) => {
            for frame in frames.take(MAX_ITEMS) {
                one_line(frame);
            }
        }
        Err(e) => one_line::<(), _>(Err(e)),
    }
});
