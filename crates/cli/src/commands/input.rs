//! Where `estimate` and `detect` get their frames: a dataset folder (images read on demand) or a
//! rosbag2 recording (`--bag`, frames decoded up front and laid out as dataset rows, so both take
//! the same path through the estimator).

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use anyhow::Context;
use rung_rgbd::{
    Bag, CameraModel, ColorImage, Dataset, DepthImage, FrameRow, FrameTopics, REALSENSE_CAMERA_INFO_TOPIC,
    REALSENSE_COLOR_TOPIC, REALSENSE_DEPTH_TOPIC,
};

/// `--bag` and its topic options.
#[derive(clap::Args)]
pub struct BagArgs {
    /// Read the frames from a rosbag2 folder (metadata.yaml + .mcap) or an .mcap file instead of a
    /// dataset folder.
    #[arg(long, value_name = "PATH")]
    pub bag: Option<PathBuf>,
    /// Colour image topic (rgb8 or bgr8) in the bag.
    #[arg(long, default_value = REALSENSE_COLOR_TOPIC, requires = "bag")]
    pub color_topic: String,
    /// Depth image topic (16UC1 mm or 32FC1 m, aligned to the colour camera) in the bag.
    #[arg(long, default_value = REALSENSE_DEPTH_TOPIC, requires = "bag")]
    pub depth_topic: String,
    /// The colour camera's camera_info topic in the bag.
    #[arg(long, default_value = REALSENSE_CAMERA_INFO_TOPIC, requires = "bag")]
    pub camera_info_topic: String,
    /// Pair a depth image with the colour image and camera_info whose stamps are nearest, when
    /// within this many seconds.
    #[arg(long, default_value_t = 0.02, requires = "bag", value_parser = parse_tolerance)]
    pub sync_tolerance_s: f64,
}

/// A pairing tolerance: a non-negative number of seconds.
fn parse_tolerance(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t >= 0.0)
        .ok_or_else(|| format!("{text:?} is not a tolerance; give seconds >= 0, for example 0.02"))
}

/// `U,V`: a pixel, column then row (fractional allowed).
pub fn parse_pixel(text: &str) -> Result<(f64, f64), String> {
    let bad = || format!("{text:?} is not a pixel; give U,V (column, row), for example 344,171");
    let (u, v) = text.split_once(',').ok_or_else(bad)?;
    let number = |s: &str| s.trim().parse::<f64>().ok().filter(|x| x.is_finite());
    Ok((number(u).ok_or_else(bad)?, number(v).ok_or_else(bad)?))
}

/// The frames of one run, as dataset rows.
pub struct Input {
    pub dataset: Dataset,
    /// The folder or bag, for messages.
    pub label: String,
    /// Decoded frames of a bag, in row order; `None` for a dataset folder.
    images: Option<Vec<(DepthImage, ColorImage)>>,
}

impl Input {
    /// A dataset folder.
    pub fn folder(path: &Path) -> anyhow::Result<Self> {
        Ok(Input { dataset: Dataset::open(path)?, label: path.display().to_string(), images: None })
    }

    /// The frames of a bag, `pixel` the representative pixel of every frame (the image centre
    /// when not given), grouped into sequences of `window` frames (the last may be shorter).
    pub fn bag(args: &BagArgs, path: &Path, pixel: Option<(f64, f64)>, window: usize) -> anyhow::Result<Self> {
        let bag = Bag::open(path)?;
        let topics = FrameTopics {
            color: args.color_topic.clone(),
            depth: args.depth_topic.clone(),
            camera_info: args.camera_info_topic.clone(),
        };
        let mut frames = bag.frames(&topics, args.sync_tolerance_s)?;
        let decoded = frames.by_ref().collect::<Result<Vec<_>, _>>()?;
        for reason in frames.skipped() {
            tracing::warn!("{}: skipped a {reason}", path.display());
        }
        for damage in frames.damage() {
            eprintln!(
                "warning: {damage}, {} RGB-D frames; re-record the bag or rewrite it with `mcap recover`",
                decoded.len()
            );
        }
        let Some(first) = decoded.first() else {
            anyhow::bail!(
                "{}: no frame pairs {} with {} and {} within {} s ({} depth images skipped)",
                path.display(),
                topics.depth,
                topics.color,
                topics.camera_info,
                args.sync_tolerance_s,
                frames.skipped().len()
            );
        };
        let camera: CameraModel = first.camera.clone();
        let (u, v) = pixel.unwrap_or((camera.cx, camera.cy));
        camera.check_pixel(u, v).with_context(|| format!("--pixel for {}", path.display()))?;
        let headers = ["frame", "stamp_s", "u", "v", "sequence"].map(String::from).to_vec();
        let mut rows = Vec::with_capacity(decoded.len());
        let mut images = Vec::with_capacity(decoded.len());
        for frame in decoded {
            if frame.camera != camera {
                anyhow::bail!(
                    "{}: {} changes at frame {} ({:.3} s); replay one calibration per run",
                    path.display(),
                    topics.camera_info,
                    frame.index,
                    frame.stamp.as_secs_f64()
                );
            }
            let sequence = format!("window{}", frame.index / window.max(1));
            let fields = vec![
                frame.index.to_string(),
                format!("{:.9}", frame.stamp.as_secs_f64()),
                u.to_string(),
                v.to_string(),
                sequence.clone(),
            ];
            rows.push(FrameRow {
                line: frame.index as u64,
                color: PathBuf::new(),
                depth: PathBuf::new(),
                pixel: Some((u, v)),
                diameter_mm: None,
                sequence: Some(sequence),
                fields,
            });
            images.push((frame.depth, frame.color));
        }
        let dataset = Dataset { root: path.to_path_buf(), camera, headers, rows };
        Ok(Input { dataset, label: path.display().to_string(), images: Some(images) })
    }

    /// True for a bag.
    pub fn is_bag(&self) -> bool {
        self.images.is_some()
    }

    /// The depth image of row `i`.
    pub fn depth(&self, i: usize) -> anyhow::Result<Cow<'_, DepthImage>> {
        match &self.images {
            Some(images) => Ok(Cow::Borrowed(&images[i].0)),
            None => Ok(Cow::Owned(self.dataset.depth(&self.dataset.rows[i]).with_context(|| self.locate(i))?)),
        }
    }

    /// The colour image of row `i`.
    pub fn color(&self, i: usize) -> anyhow::Result<Cow<'_, ColorImage>> {
        match &self.images {
            Some(images) => Ok(Cow::Borrowed(&images[i].1)),
            None => Ok(Cow::Owned(self.dataset.color(&self.dataset.rows[i]).with_context(|| self.locate(i))?)),
        }
    }

    /// Where row `i` comes from: `frames.csv line N`, or the bag frame and its stamp.
    pub fn locate(&self, i: usize) -> String {
        let row = &self.dataset.rows[i];
        match self.images {
            Some(_) => format!("bag frame {} (stamp {} s)", i, row.fields[1]),
            None => format!("frames.csv line {}", row.line),
        }
    }

    /// A short name for row `i`: its colour file, or `frameNNNN` for a bag.
    pub fn name(&self, i: usize) -> String {
        match self.images {
            Some(_) => format!("frame{i:04}"),
            None => self.dataset.rows[i].color.display().to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_parse_as_column_then_row() {
        assert_eq!(parse_pixel("344,171").unwrap(), (344.0, 171.0));
        assert_eq!(parse_pixel(" 1.5 , 2 ").unwrap(), (1.5, 2.0));
        for bad in ["344", "a,b", "1,2,3", ",", "nan,1"] {
            assert!(parse_pixel(bad).unwrap_err().contains("give U,V"), "{bad}");
        }
    }
}
