//! rosbag2 input: a bag folder (`metadata.yaml` and the `.mcap` files it lists) or a bare `.mcap`
//! file, read with the `mcap` crate; its topics, its messages in log-time order, and RGB-D frames
//! paired from colour, depth and `camera_info` topics.
//!
//! Chunks may be uncompressed or compressed with zstd or lz4 (as rosbag2's storage presets
//! write them); the bag's files themselves must not be (`compression_format` empty in
//! `metadata.yaml`: rosbag2's whole-file compression is refused with a line that says how to
//! undo it).

use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use mcap::sans_io::indexed_reader::ReadOrder;
use mcap::sans_io::{
    IndexedReadEvent, IndexedReader, IndexedReaderOptions, LinearReaderOptions, SummaryReadEvent, SummaryReader,
    SummaryReaderOptions,
};
use mcap::{McapError, Summary};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_msgs::{from_cdr, RosMessage};
use serde::Deserialize;

use crate::{CameraModel, ColorImage, DepthImage, RgbdError};

/// The metadata file of a rosbag2 folder.
pub const METADATA_FILE: &str = "metadata.yaml";

/// The colour topic of the RealSense ROS 2 driver.
pub const REALSENSE_COLOR_TOPIC: &str = "/camera/color/image_raw";
/// The depth-aligned-to-colour topic of the RealSense ROS 2 driver.
pub const REALSENSE_DEPTH_TOPIC: &str = "/camera/aligned_depth_to_color/image_raw";
/// The colour camera_info topic of the RealSense ROS 2 driver.
pub const REALSENSE_CAMERA_INFO_TOPIC: &str = "/camera/color/camera_info";

/// One topic of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The topic's name, `/camera/color/image_raw`.
    pub name: String,
    /// The ROS type, `sensor_msgs/msg/Image`.
    pub type_name: String,
    /// `cdr` for ROS 2 bags.
    pub serialization_format: String,
    /// How many messages the bag holds on the topic.
    pub message_count: u64,
}

/// One message as recorded: its topic, when it was logged, and its serialized (CDR) bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    /// The topic it was recorded on.
    pub topic: Arc<str>,
    /// When the recorder received it, ns since the epoch.
    pub log_time_ns: u64,
    /// The serialized message: CDR with its encapsulation header, for [`rung_msgs::from_cdr`].
    pub data: Vec<u8>,
}

/// An opened rosbag2 (MCAP) bag.
///
/// ```no_run
/// let bag = rung_rgbd::Bag::open(std::path::Path::new("my_bag"))?;
/// for topic in bag.topics() {
///     println!("{} {} x{}", topic.name, topic.type_name, topic.message_count);
/// }
/// for message in bag.messages(&["/camera/color/camera_info"])? {
///     let info: rung_msgs::sensor_msgs::CameraInfo = rung_msgs::from_cdr(&message?.data).unwrap();
/// }
/// # Ok::<(), rung_rgbd::RgbdError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Bag {
    path: PathBuf,
    files: Vec<PathBuf>,
    topics: Vec<TopicInfo>,
}

#[derive(Deserialize)]
struct Metadata {
    rosbag2_bagfile_information: BagInformation,
}

#[derive(Deserialize)]
struct BagInformation {
    #[serde(default)]
    storage_identifier: String,
    #[serde(default)]
    relative_file_paths: Vec<String>,
    #[serde(default)]
    compression_format: String,
    #[serde(default)]
    topics_with_message_count: Vec<TopicCount>,
}

#[derive(Deserialize)]
struct TopicCount {
    message_count: u64,
    topic_metadata: TopicMetadata,
}

#[derive(Deserialize)]
struct TopicMetadata {
    name: String,
    #[serde(rename = "type")]
    type_name: String,
    #[serde(default)]
    serialization_format: String,
}

/// An error about the bag at `path`. The message may quote the file's own strings (topic names,
/// schema names), which may hold line breaks: they are shown escaped, so it stays one line.
fn bag_error(path: &Path, message: impl Into<String>) -> RgbdError {
    let message = message.into().replace('\n', "\\n").replace('\r', "\\r");
    RgbdError::Bag { path: path.to_path_buf(), message }
}

fn mcap_error(path: &Path, e: McapError) -> RgbdError {
    let message = match e {
        McapError::UnsupportedCompression(c) => format!(
            "chunks are compressed with {c}, neither zstd nor lz4; rewrite the bag with one of them or none (for example `mcap compress --compression zstd`)"
        ),
        McapError::Io(e) => format!("read failed: {e}"),
        other => format!("not a readable MCAP file: {other}"),
    };
    bag_error(path, message)
}

impl Bag {
    /// Opens a rosbag2 folder (reading `metadata.yaml`) or a bare `.mcap` file (reading its
    /// summary, or scanning it when it has none).
    pub fn open(path: &Path) -> Result<Self, RgbdError> {
        if path.is_dir() {
            Self::open_folder(path)
        } else if path.is_file() {
            let topics = mcap_topics(path)?;
            Ok(Bag { path: path.to_path_buf(), files: vec![path.to_path_buf()], topics })
        } else {
            Err(bag_error(
                path,
                "no such file or folder; give a rosbag2 folder (metadata.yaml + .mcap) or an .mcap file",
            ))
        }
    }

    fn open_folder(path: &Path) -> Result<Self, RgbdError> {
        let meta_path = path.join(METADATA_FILE);
        if !meta_path.is_file() {
            return Err(bag_error(
                path,
                format!("no {METADATA_FILE}; a rosbag2 folder has one (or give the .mcap file itself)"),
            ));
        }
        let text = std::fs::read_to_string(&meta_path).map_err(|e| RgbdError::io(&meta_path, e))?;
        let meta: Metadata = serde_yaml_ng::from_str(&text).map_err(|e| {
            bag_error(&meta_path, format!("not rosbag2 metadata: {}", e.to_string().replace('\n', " ")))
        })?;
        let info = meta.rosbag2_bagfile_information;
        if info.storage_identifier != "mcap" {
            return Err(bag_error(
                &meta_path,
                format!(
                    "storage {:?} is not supported; convert the bag to MCAP (`ros2 bag convert`)",
                    info.storage_identifier
                ),
            ));
        }
        if !info.compression_format.is_empty() {
            return Err(bag_error(
                &meta_path,
                format!(
                    "the bag's files are compressed with {}; rewrite it uncompressed (`ros2 bag convert`)",
                    info.compression_format
                ),
            ));
        }
        if info.relative_file_paths.is_empty() {
            return Err(bag_error(&meta_path, "relative_file_paths lists no .mcap file"));
        }
        let files: Vec<PathBuf> = info.relative_file_paths.iter().map(|f| path.join(f)).collect();
        if let Some(missing) = files.iter().find(|f| !f.is_file()) {
            return Err(bag_error(missing, format!("listed in {METADATA_FILE} but missing")));
        }
        let topics = info
            .topics_with_message_count
            .into_iter()
            .map(|t| TopicInfo {
                name: t.topic_metadata.name,
                type_name: t.topic_metadata.type_name,
                serialization_format: t.topic_metadata.serialization_format,
                message_count: t.message_count,
            })
            .collect();
        Ok(Bag { path: path.to_path_buf(), files, topics })
    }

    /// The path the bag was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every topic with its type and message count.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// The topic called `name`, or an error that lists the topics the bag has.
    pub fn topic(&self, name: &str) -> Result<&TopicInfo, RgbdError> {
        self.topics.iter().find(|t| t.name == name).ok_or_else(|| {
            let names: Vec<String> = self.topics.iter().map(|t| format!("{} ({})", t.name, t.type_name)).collect();
            bag_error(&self.path, format!("no topic {name}; the bag has {}", names.join(", ")))
        })
    }

    /// The messages of `topics` in log-time order (file by file, as rosbag2 splits files in time).
    pub fn messages(&self, topics: &[&str]) -> Result<Messages, RgbdError> {
        for topic in topics {
            self.topic(topic)?;
        }
        Ok(Messages {
            files: self.files.iter().cloned().collect(),
            topics: topics.iter().map(|t| t.to_string()).collect(),
            current: None,
            damage: Vec::new(),
        })
    }

    /// RGB-D frames from the topics `topics`, each depth image paired with the colour image and
    /// camera_info nearest to it in stamp, when within `tolerance_s` seconds.
    pub fn frames(&self, topics: &FrameTopics, tolerance_s: f64) -> Result<BagFrames, RgbdError> {
        for (name, type_name) in [
            (&topics.color, Image::ROS_TYPE),
            (&topics.depth, Image::ROS_TYPE),
            (&topics.camera_info, CameraInfo::ROS_TYPE),
        ] {
            let topic = self.topic(name)?;
            if topic.type_name != type_name {
                return Err(bag_error(&self.path, format!("topic {name} is {}, not {type_name}", topic.type_name)));
            }
            if !topic.serialization_format.is_empty() && topic.serialization_format != "cdr" {
                return Err(bag_error(
                    &self.path,
                    format!("topic {name} is serialized as {:?}; only cdr is supported", topic.serialization_format),
                ));
            }
        }
        let messages = self.messages(&[&topics.color, &topics.depth, &topics.camera_info])?;
        Ok(BagFrames {
            messages,
            topics: topics.clone(),
            tolerance_ns: (tolerance_s * 1e9).round() as i64,
            colors: VecDeque::new(),
            infos: VecDeque::new(),
            pending: VecDeque::new(),
            ready: VecDeque::new(),
            skipped: Vec::new(),
            done: false,
            next_index: 0,
        })
    }
}

/// Reads the summary section of an MCAP file (`None` when it has none).
/// The file's length: no record in it can be longer, whatever its length field says.
fn file_len(path: &Path, file: &File) -> Result<u64, RgbdError> {
    file.metadata().map(|m| m.len()).map_err(|e| RgbdError::io(path, e))
}

/// A reader that counts the bytes taken from it: where in the file a linear read stands.
struct Counted<R> {
    inner: R,
    at: Arc<AtomicU64>,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.at.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
}

/// Every message of an MCAP file in file order, and the bytes read so far (a record is read
/// whole before its messages come). A record longer than the file is refused (a corrupt length
/// would otherwise be allocated as it stands).
type LinearMessages = mcap::io::MessageReader<Counted<std::io::Take<BufReader<File>>>>;

/// Every message of an MCAP file up to its sound part ([`sound_prefix`]), the bytes read so
/// far, and why the rest is not read (when a chunk is unsound).
fn linear_messages(path: &Path, mut file: File) -> Result<(LinearMessages, Arc<AtomicU64>, Option<String>), RgbdError> {
    let len = file_len(path, &file)?;
    let limit = usize::try_from(len).unwrap_or(usize::MAX);
    let (prefix, unsound) = sound_prefix(&mut file, len);
    file.seek(SeekFrom::Start(0)).map_err(|e| RgbdError::io(path, e))?;
    let options = LinearReaderOptions::default().with_record_length_limit(limit);
    let at = Arc::new(AtomicU64::new(0));
    let counted = Counted { inner: BufReader::new(file).take(prefix), at: at.clone() };
    Ok((mcap::io::MessageReader::new_with_options(counted, options), at, unsound))
}

/// How much of an MCAP file a linear read may take: all of it, or up to the first chunk whose
/// records do not fit inside it (the mcap crate's linear reader takes such a chunk's remaining
/// length below zero), with the reason. Only uncompressed chunks are looked into; a record cut
/// short by the file's end is left to the reader, which says so.
fn sound_prefix(file: &mut File, len: u64) -> (u64, Option<String>) {
    const CHUNK: u8 = 0x06;
    const DATA_END: u8 = 0x0f;
    let mut read_at =
        |at: u64, buf: &mut [u8]| file.seek(SeekFrom::Start(at)).and_then(|_| file.read_exact(buf)).is_ok();
    let u64_at = |b: &[u8], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
    let mut at = 8u64;
    let mut head = [0u8; 9];
    while at + 9 <= len && read_at(at, &mut head) {
        let (opcode, record_len) = (head[0], u64_at(&head, 1));
        let Some(end) = (at + 9).checked_add(record_len).filter(|&e| e <= len) else { break };
        if opcode == DATA_END {
            break;
        }
        if opcode == CHUNK {
            // message_start_time, message_end_time, uncompressed_size (u64 each), crc (u32),
            // compression (u32 length + bytes), then the records (u64 length + bytes).
            let mut fixed = [0u8; 32];
            let body = at + 9;
            if record_len >= 32 && read_at(body, &mut fixed) {
                let name_len = u32::from_le_bytes(fixed[28..32].try_into().expect("4 bytes")) as u64;
                let mut records_len = [0u8; 8];
                let records_at = body + 32 + name_len;
                if name_len == 0 && records_at + 8 <= end && read_at(records_at, &mut records_len) {
                    let records_end = records_at + 8 + u64::from_le_bytes(records_len);
                    let mut inner = records_at + 8;
                    let mut bad = records_end > end;
                    while !bad && inner < records_end {
                        let fits = inner + 9 <= records_end && read_at(inner, &mut head);
                        let inner_end = (inner + 9).checked_add(u64_at(&head, 1));
                        match inner_end {
                            Some(e) if fits && e <= records_end => inner = e,
                            _ => bad = true,
                        }
                    }
                    if bad {
                        return (at, Some(format!("the chunk at byte {at} holds a record longer than the chunk")));
                    }
                }
            }
        }
        at = end;
    }
    (len, None)
}

/// What a linear read says of a file it could not read to its end: where the damage is and
/// what came before it.
fn damage_note(path: &Path, len: u64, good_to: u64, messages: usize, why: String) -> String {
    format!(
        "{}: cut short or damaged after byte {good_to} of {len} ({}): replayed the {messages} messages before it",
        path.display(),
        why.replace('\n', "\\n").replace('\r', "\\r")
    )
}

/// Whether the file ends with the MCAP magic: a recording cut short (a crash, a full disk, a
/// copy stopped) has no footer and no summary, and is read through up to its damage.
fn ends_with_magic(file: &mut File, len: u64) -> bool {
    let mut tail = [0u8; 8];
    len >= 16
        && file.seek(SeekFrom::Start(len - 8)).is_ok()
        && file.read_exact(&mut tail).is_ok()
        && tail == mcap::MAGIC
}

fn read_summary(path: &Path, file: &mut File) -> Result<Option<Summary>, RgbdError> {
    let len = file_len(path, file)?;
    if !ends_with_magic(file, len) {
        return Ok(None);
    }
    let options = SummaryReaderOptions::default().with_file_size(len);
    let mut reader = SummaryReader::new_with_options(options);
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| mcap_error(path, e))? {
            SummaryReadEvent::SeekRequest(to) => {
                let at = file.seek(to).map_err(|e| RgbdError::io(path, e))?;
                reader.notify_seeked(at);
            }
            SummaryReadEvent::ReadRequest(need) => {
                let read = file.read(reader.insert(need)).map_err(|e| RgbdError::io(path, e))?;
                reader.notify_read(read);
            }
        }
    }
    Ok(reader.finish())
}

fn open_mcap(path: &Path) -> Result<File, RgbdError> {
    let mut file = File::open(path).map_err(|e| RgbdError::io(path, e))?;
    let mut magic = [0u8; 8];
    if file.read_exact(&mut magic).is_err() || magic != mcap::MAGIC {
        return Err(bag_error(
            path,
            "not an MCAP file (no MCAP magic at the start); give a rosbag2 folder or an .mcap file",
        ));
    }
    file.seek(SeekFrom::Start(0)).map_err(|e| RgbdError::io(path, e))?;
    Ok(file)
}

/// The topics of a bare MCAP file: from its summary, else by reading it through.
fn mcap_topics(path: &Path) -> Result<Vec<TopicInfo>, RgbdError> {
    let mut file = open_mcap(path)?;
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let mut add = |channel: &mcap::Channel, count: u64| {
        let entry = topics.entry(channel.topic.clone()).or_insert_with(|| TopicInfo {
            name: channel.topic.clone(),
            type_name: channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
            serialization_format: channel.message_encoding.clone(),
            message_count: 0,
        });
        entry.message_count += count;
    };
    match read_summary(path, &mut file)? {
        Some(summary) if summary.stats.is_some() => {
            let counts = &summary.stats.as_ref().expect("checked").channel_message_counts;
            for (id, channel) in &summary.channels {
                add(channel, counts.get(id).copied().unwrap_or(0));
            }
        }
        _ => {
            file.seek(SeekFrom::Start(0)).map_err(|e| RgbdError::io(path, e))?;
            let (messages, _, _) = linear_messages(path, file)?;
            // Up to any damage: reading the messages says where it is.
            for message in messages {
                match message {
                    Ok(m) => add(&m.channel, 1),
                    Err(_) => break,
                }
            }
        }
    }
    Ok(topics.into_values().collect())
}

/// The messages of some topics of a bag in log-time order; see [`Bag::messages`].
pub struct Messages {
    files: VecDeque<PathBuf>,
    topics: BTreeSet<String>,
    current: Option<FileMessages>,
    damage: Vec<String>,
}

impl Messages {
    /// For each file cut short or damaged, where and how many messages came before it: those
    /// are replayed, the rest of the file is not.
    pub fn damage(&self) -> &[String] {
        &self.damage
    }
}

/// The selected messages of one file.
enum FileMessages {
    /// Through the summary's chunk indexes, in log-time order.
    Indexed {
        path: PathBuf,
        file: File,
        len: u64,
        reader: Box<IndexedReader>,
        channels: HashMap<u16, Arc<str>>,
        buffer: Vec<u8>,
    },
    /// A file without chunk indexes, read through and sorted by log time.
    Sorted(std::vec::IntoIter<BagMessage>),
}

impl FileMessages {
    fn open(path: &Path, topics: &BTreeSet<String>, damage: &mut Vec<String>) -> Result<Self, RgbdError> {
        let mut file = open_mcap(path)?;
        if let Some(summary) = read_summary(path, &mut file)?.filter(|s| !s.chunk_indexes.is_empty()) {
            let channels = summary
                .channels
                .iter()
                .filter(|(_, c)| topics.contains(&c.topic))
                .map(|(id, c)| (*id, Arc::from(c.topic.as_str())))
                .collect();
            let options =
                IndexedReaderOptions::new().with_order(ReadOrder::LogTime).include_topics(topics.iter().cloned());
            let reader = IndexedReader::new_with_options(&summary, options).map_err(|e| mcap_error(path, e))?;
            return Ok(FileMessages::Indexed {
                path: path.to_path_buf(),
                len: file_len(path, &file)?,
                file,
                reader: Box::new(reader),
                channels,
                buffer: Vec::new(),
            });
        }
        file.seek(SeekFrom::Start(0)).map_err(|e| RgbdError::io(path, e))?;
        let len = file_len(path, &file)?;
        let mut names: HashMap<String, Arc<str>> = HashMap::new();
        let mut messages = Vec::new();
        let (reader, at, mut unsound) = linear_messages(path, file)?;
        let (mut read, mut good_to) = (0usize, 0u64);
        for message in reader {
            let message = match message {
                Ok(m) => m,
                Err(e) if read == 0 && good_to == 0 && unsound.is_none() && !matches!(e, McapError::Io(_)) => {
                    // Nothing readable at all: not a damaged bag but no bag.
                    return Err(mcap_error(path, e));
                }
                Err(e) => {
                    let why = unsound.take().unwrap_or_else(|| e.to_string());
                    damage.push(damage_note(path, len, good_to, read, why));
                    break;
                }
            };
            read += 1;
            good_to = at.load(Ordering::Relaxed);
            if topics.contains(&message.channel.topic) {
                let topic = names.entry(message.channel.topic.clone()).or_insert_with_key(|t| Arc::from(t.as_str()));
                messages.push(BagMessage {
                    topic: topic.clone(),
                    log_time_ns: message.log_time,
                    data: message.data.into_owned(),
                });
            }
        }
        if let Some(why) = unsound {
            // The reader ended cleanly at the unsound chunk: the damage is still said.
            damage.push(damage_note(path, len, good_to, read, why));
        }
        messages.sort_by_key(|m| m.log_time_ns);
        Ok(FileMessages::Sorted(messages.into_iter()))
    }

    fn next(&mut self) -> Option<Result<BagMessage, RgbdError>> {
        let (path, file, len, reader, channels, buffer) = match self {
            FileMessages::Sorted(messages) => return messages.next().map(Ok),
            FileMessages::Indexed { path, file, len, reader, channels, buffer } => {
                (path, file, *len, reader, channels, buffer)
            }
        };
        loop {
            let event = match reader.next_event()? {
                Ok(event) => event,
                Err(e) => return Some(Err(mcap_error(path, e))),
            };
            match event {
                IndexedReadEvent::ReadChunkRequest { offset, length } => {
                    if offset.checked_add(length as u64).is_none_or(|end| end > len) {
                        return Some(Err(bag_error(
                            path,
                            format!(
                                "its chunk index names {length} bytes at byte {offset}, past the file's end ({len} bytes); the file is truncated or corrupt (re-record it or rewrite it with `mcap recover`)"
                            ),
                        )));
                    }
                    buffer.resize(length, 0);
                    if let Err(e) = file.seek(SeekFrom::Start(offset)).and_then(|_| file.read_exact(buffer)) {
                        return Some(Err(bag_error(path, format!("reading a chunk at byte {offset}: {e}"))));
                    }
                    if let Err(e) = reader.insert_chunk_record_data(offset, buffer) {
                        return Some(Err(mcap_error(path, e)));
                    }
                }
                IndexedReadEvent::Message { header, data } => {
                    // The reader does not filter when no channel of this file has a chosen topic.
                    if let Some(topic) = channels.get(&header.channel_id) {
                        return Some(Ok(BagMessage {
                            topic: topic.clone(),
                            log_time_ns: header.log_time,
                            data: data.to_vec(),
                        }));
                    }
                }
            }
        }
    }
}

impl Iterator for Messages {
    type Item = Result<BagMessage, RgbdError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(current) = &mut self.current {
                match current.next() {
                    Some(Err(e)) => {
                        self.files.clear();
                        self.current = None;
                        return Some(Err(e));
                    }
                    Some(ok) => return Some(ok),
                    None => self.current = None,
                }
            }
            let path = self.files.pop_front()?;
            match FileMessages::open(&path, &self.topics, &mut self.damage) {
                Ok(file) => self.current = Some(file),
                Err(e) => {
                    self.files.clear();
                    return Some(Err(e));
                }
            }
        }
    }
}

/// The topics an RGB-D frame is made of (by default the RealSense driver's names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameTopics {
    /// The colour image (`sensor_msgs/msg/Image`, rgb8 or bgr8).
    pub color: String,
    /// Depth aligned to the colour camera (same size and intrinsics).
    pub depth: String,
    /// The colour camera's calibration.
    pub camera_info: String,
}

impl Default for FrameTopics {
    fn default() -> Self {
        FrameTopics {
            color: REALSENSE_COLOR_TOPIC.into(),
            depth: REALSENSE_DEPTH_TOPIC.into(),
            camera_info: REALSENSE_CAMERA_INFO_TOPIC.into(),
        }
    }
}

/// One RGB-D frame of a bag.
#[derive(Debug, Clone)]
pub struct BagFrame {
    /// Position among the frames of the bag, from 0.
    pub index: usize,
    /// The depth image's header stamp.
    pub stamp: Time,
    /// The optical frame (`header.frame_id` of the depth image).
    pub frame_id: String,
    /// The camera of the `camera_info` paired with the depth image.
    pub camera: CameraModel,
    /// The depth image, m.
    pub depth: DepthImage,
    /// The colour image paired with the depth image.
    pub color: ColorImage,
}

/// Depth images waiting this long (in messages) for a later colour image or camera_info are
/// paired with what has arrived.
const MAX_PENDING: usize = 32;
/// Colour images and camera_infos kept for pairing.
const MAX_KEPT: usize = 64;

/// RGB-D frames paired from a bag's messages; see [`Bag::frames`]. Depth images without a colour
/// image or camera_info within the tolerance are skipped and listed in [`BagFrames::skipped`].
pub struct BagFrames {
    messages: Messages,
    topics: FrameTopics,
    tolerance_ns: i64,
    colors: VecDeque<(i64, Image)>,
    infos: VecDeque<(i64, CameraInfo)>,
    pending: VecDeque<(i64, Image)>,
    ready: VecDeque<Result<BagFrame, RgbdError>>,
    skipped: Vec<String>,
    done: bool,
    next_index: usize,
}

/// The entry of `kept` nearest to `t` in stamp, and its distance in ns.
fn nearest<T>(kept: &VecDeque<(i64, T)>, t: i64) -> Option<(&T, i64)> {
    kept.iter().map(|(s, m)| (m, (s - t).abs())).min_by_key(|&(_, d)| d)
}

impl BagFrames {
    /// Why depth images were skipped so far (no colour or camera_info near their stamp).
    pub fn skipped(&self) -> &[String] {
        &self.skipped
    }

    /// The files found cut short or damaged so far, each with where and how many messages came
    /// before it ([`Messages::damage`]).
    pub fn damage(&self) -> &[String] {
        self.messages.damage()
    }

    fn decode<T: RosMessage>(message: &BagMessage) -> Result<T, RgbdError> {
        from_cdr(&message.data).map_err(|error| RgbdError::Message {
            what: format!("{} message logged at {:.3} s", message.topic, message.log_time_ns as f64 * 1e-9),
            error,
        })
    }

    fn take(&mut self, message: BagMessage) -> Result<(), RgbdError> {
        let topic = &*message.topic;
        if topic == self.topics.camera_info {
            let info: CameraInfo = Self::decode(&message)?;
            self.infos.push_back((info.header.stamp.as_nanos(), info));
        }
        // A topic may serve as both colour and depth only in a broken setup; test each role.
        if topic == self.topics.color {
            let image: Image = Self::decode(&message)?;
            self.colors.push_back((image.header.stamp.as_nanos(), image));
        }
        if topic == self.topics.depth {
            let image: Image = Self::decode(&message)?;
            self.pending.push_back((image.header.stamp.as_nanos(), image));
        }
        Ok(())
    }

    /// Pairs the pending depth images whose partners have arrived (or will never arrive).
    fn resolve(&mut self) {
        while let Some(&(t, _)) = self.pending.front() {
            let settled = |newest: Option<i64>| newest.is_some_and(|s| s >= t);
            let wait = !self.done
                && self.pending.len() < MAX_PENDING
                && !(settled(self.colors.back().map(|c| c.0)) && settled(self.infos.back().map(|c| c.0)));
            if wait {
                return;
            }
            let (t, depth) = self.pending.pop_front().expect("front exists");
            let tol = self.tolerance_ns;
            let ms = |ns: i64| ns as f64 * 1e-6;
            let color = nearest(&self.colors, t);
            let info = nearest(&self.infos, t);
            let gap = |d: Option<i64>| d.map_or("none".into(), |d| format!("{:.1} ms off", ms(d)));
            match (color, info) {
                (Some((color, dc)), Some((info, di))) if dc <= tol && di <= tol => {
                    let index = self.next_index;
                    self.next_index += 1;
                    let frame = make_frame(index, &self.topics, &depth, color, info);
                    self.ready.push_back(frame);
                }
                (color, info) => {
                    self.skipped.push(format!(
                        "depth image stamped {:.3} s: no colour image and camera_info within {:.1} ms (colour {}, camera_info {})",
                        t as f64 * 1e-9,
                        ms(tol),
                        gap(color.map(|c| c.1)),
                        gap(info.map(|c| c.1))
                    ));
                }
            }
            prune(&mut self.colors, t - tol);
            prune(&mut self.infos, t - tol);
        }
    }
}

/// Drops colour images or camera_infos too old to pair with any later depth image.
fn prune<T>(kept: &mut VecDeque<(i64, T)>, before: i64) {
    while kept.len() > MAX_KEPT || (kept.len() > 1 && kept[0].0 < before) {
        kept.pop_front();
    }
}

fn make_frame(
    index: usize,
    topics: &FrameTopics,
    depth: &Image,
    color: &Image,
    info: &CameraInfo,
) -> Result<BagFrame, RgbdError> {
    let camera = CameraModel::from_camera_info(info)?;
    let stamp = depth.header.stamp;
    let at = |topic: &str| format!("{topic} at {:.3} s", stamp.as_secs_f64());
    let depth_image = DepthImage::from_msg(depth).map_err(|e| prefix(e, &at(&topics.depth)))?;
    let color_image = ColorImage::from_msg(color).map_err(|e| prefix(e, &at(&topics.color)))?;
    for (topic, w, h) in [(&topics.depth, depth.width, depth.height), (&topics.color, color.width, color.height)] {
        if (w, h) != (camera.width, camera.height) {
            return Err(RgbdError::SizeMismatch {
                what: at(topic),
                found_width: w,
                found_height: h,
                against: topics.camera_info.clone(),
                width: camera.width,
                height: camera.height,
            });
        }
    }
    Ok(BagFrame {
        index,
        stamp,
        frame_id: depth.header.frame_id.clone(),
        camera,
        depth: depth_image,
        color: color_image,
    })
}

/// `e` with `what` naming where the offending message came from.
fn prefix(e: RgbdError, what: &str) -> RgbdError {
    match e {
        RgbdError::Invalid { what: inner, message } => RgbdError::Invalid { what: format!("{what}: {inner}"), message },
        other => other,
    }
}

impl Iterator for BagFrames {
    type Item = Result<BagFrame, RgbdError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(frame) = self.ready.pop_front() {
                return Some(frame);
            }
            if self.done {
                return None;
            }
            match self.messages.next() {
                Some(Ok(message)) => {
                    if let Err(e) = self.take(message) {
                        return Some(Err(e));
                    }
                }
                Some(Err(e)) => {
                    self.done = true;
                    self.pending.clear();
                    return Some(Err(e));
                }
                None => self.done = true,
            }
            self.resolve();
        }
    }
}
