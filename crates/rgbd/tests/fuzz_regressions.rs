//! Inputs the fuzz targets (`fuzz/`) found crashing the readers, each now a one-line error.
//! The bag inputs are the fuzzer's own (`tests/data/fuzz/*.bin`, the `bag` target's layout: a
//! little-endian u16 length, that many bytes of `metadata.yaml`, the rest the `.mcap` file).

use std::path::{Path, PathBuf};

use rung_msgs::sensor_msgs::Image;
use rung_rgbd::{Bag, ColorImage, Dataset, DepthImage, FrameTopics, RgbdError};

/// Writes a `bag` target input as a bag folder and opens it.
fn bag_input(name: &str, dir: &Path) -> Bag {
    let data = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz").join(name)).unwrap();
    let n = u16::from_le_bytes([data[0], data[1]]) as usize;
    let (meta, mcap) = data[2..].split_at(n);
    let root: PathBuf = dir.join(name);
    std::fs::create_dir_all(&root).unwrap();
    std::fs::write(root.join("metadata.yaml"), meta).unwrap();
    std::fs::write(root.join("rec_0.mcap"), mcap).unwrap();
    Bag::open(&root).unwrap()
}

/// Reads a `bag` target input as the target does: every topic's messages, then frames on the
/// RealSense topics. Returns the first error.
fn first_bag_error(name: &str, dir: &Path) -> RgbdError {
    let bag = bag_input(name, dir);
    let names: Vec<&str> = bag.topics().iter().map(|t| t.name.as_str()).collect();
    if let Some(Err(e)) = bag.messages(&names).unwrap().find(Result::is_err) {
        return e;
    }
    bag.frames(&FrameTopics::default(), 0.02).unwrap().find_map(Result::err).expect("an error")
}

fn one_line(e: &RgbdError) -> String {
    let text = e.to_string();
    assert!(!text.contains('\n'), "{text}");
    text
}

#[test]
fn a_record_longer_than_its_file_is_refused_before_it_is_allocated() {
    // The unchunked reader took a record's length field as it stood: 6.9e18 bytes, an abort.
    // After the messages before it, such a record is where the file is damaged: they are
    // replayed and the damage named, on one line.
    let dir = tempfile::tempdir().unwrap();
    let bag = bag_input("record_longer_than_file.bin", dir.path());
    let names: Vec<&str> = bag.topics().iter().map(|t| t.name.as_str()).collect();
    let mut messages = bag.messages(&names).unwrap();
    let read = messages.by_ref().collect::<Result<Vec<_>, _>>().unwrap();
    let damage = messages.damage().to_vec();
    assert_eq!(damage.len(), 1, "{damage:?}");
    assert!(
        !damage[0].contains('\n') && damage[0].contains("rec_0.mcap: cut short or damaged after byte"),
        "{damage:?}"
    );
    assert!(damage[0].contains(&format!("replayed the {} messages before it", read.len())), "{damage:?}");
}

#[test]
fn a_chunk_index_past_the_end_of_the_file_is_refused() {
    // The indexed reader sized its chunk buffer from the summary's chunk index: 6.9e13 bytes.
    let dir = tempfile::tempdir().unwrap();
    let e = one_line(&first_bag_error("chunk_past_end.bin", dir.path()));
    assert!(e.contains("rec_0.mcap") && e.contains("past the file's end"), "{e}");
    let e = one_line(&first_bag_error("oom.bin", dir.path()));
    assert!(e.contains("rec_0.mcap"), "{e}");
}

#[test]
fn an_image_whose_size_fields_lie_is_refused_before_it_is_allocated() {
    // ColorImage::from_msg reserved width x height x 3 bytes before checking them against the
    // data: 65536 x 65536 asked for 12.9 GB for 3 bytes (a bag's colour image, a ROS topic).
    let image = Image {
        width: 65536,
        height: 65536,
        encoding: "rgb8".into(),
        step: 3 * 65536,
        data: vec![1, 2, 3],
        ..Default::default()
    };
    let e = ColorImage::from_msg(&image).unwrap_err().to_string();
    assert!(!e.contains('\n') && e.contains("data holds 3 bytes but height x step is 12884901888"), "{e}");
    let e = DepthImage::from_msg(&Image { encoding: "16UC1".into(), ..image }).unwrap_err().to_string();
    assert!(!e.contains('\n') && e.contains("data holds 3 bytes"), "{e}");
    // The fuzzer's bag: a colour image of 50331900x4294967293 px, whose capacity overflowed.
    let dir = tempfile::tempdir().unwrap();
    let e = one_line(&first_bag_error("colour_size.bin", dir.path()));
    assert!(
        e.contains("/camera/color/image_raw") && e.contains("50331900x4294967293") && e.contains("shorter than a row"),
        "{e}"
    );
}

#[test]
fn a_frames_header_with_a_line_break_gives_a_one_line_error() {
    // The header was quoted into the message as it stood, line breaks and all.
    let dir = tempfile::tempdir().unwrap();
    rung_rgbd::write_camera_info(
        &dir.path().join("camera.yaml"),
        &rung_rgbd::CameraModel::pinhole(8, 6, 5.0, 5.0, 3.5, 2.5),
    )
    .unwrap();
    std::fs::write(dir.path().join("frames.csv"), "\"col\nor\",depth,u,v\na,b,1,1\n").unwrap();
    let e = Dataset::open(dir.path()).unwrap_err().to_string();
    assert!(
        !e.contains('\n') && e.contains("no `color` column") && e.contains(r#"(found "col\nor,depth,u,v")"#),
        "{e}"
    );
}

#[test]
fn an_mcap_error_quoting_a_topic_with_a_line_break_gives_one_line() {
    // The `bag` target: a channel whose topic name holds a line break names a schema the file
    // lacks; the mcap crate's message quotes the topic as it stands.
    let dir = tempfile::tempdir().unwrap();
    let e = one_line(&first_bag_error("topic_with_line_break.bin", dir.path()));
    assert!(e.contains("rec_0.mcap") && e.contains("referenced unknown schema 1") && e.contains("\\n"), "{e}");
}

#[test]
fn an_uncompressed_chunk_holding_a_record_longer_than_itself_is_damage_not_a_panic() {
    // The `bag` target, once bags cut short were read through: the mcap crate's linear reader
    // took such a chunk's remaining length below zero (an overflow panic in a debug build). The
    // chunk is now found first, and the file read up to it.
    let dir = tempfile::tempdir().unwrap();
    let bag = bag_input("chunk_record_past_chunk.bin", dir.path());
    let names: Vec<&str> = bag.topics().iter().map(|t| t.name.as_str()).collect();
    let mut messages = bag.messages(&names).unwrap();
    let read: Vec<_> = messages.by_ref().collect();
    let damage = messages.damage().to_vec();
    assert!(read.iter().all(Result::is_ok), "{read:?}");
    assert_eq!(damage.len(), 1, "{damage:?}");
    assert!(damage[0].contains("holds a record longer than the chunk") && !damage[0].contains('\n'), "{damage:?}");
    assert!(damage[0].contains(&format!("replayed the {} messages before it", read.len())), "{damage:?}");
}
