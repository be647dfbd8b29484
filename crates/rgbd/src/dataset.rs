//! The dataset folder: `camera.yaml` (ROS camera_info), `frames.csv` and the PNGs it names.
//!
//! `frames.csv` has a header row and at least the columns `color,depth,u,v` (paths relative to
//! the folder; `u,v` the representative pixel, column then row, fractional allowed, both empty
//! when a frame has none: detection needs none, the estimators do); optional
//! `diameter_mm` (ground truth) and `sequence` (rows with the same value are frames of one
//! measurement); any other column is kept as it is.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::{read_camera_info, write_camera_info, CameraModel, ColorImage, DepthImage, RgbdError};

/// The camera file's name inside a dataset folder.
pub const CAMERA_FILE: &str = "camera.yaml";
/// The frame table's name inside a dataset folder.
pub const FRAMES_FILE: &str = "frames.csv";
const REQUIRED: [&str; 4] = ["color", "depth", "u", "v"];

/// One row of `frames.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRow {
    /// The row's line in `frames.csv` (the header is line 1).
    pub line: u64,
    /// The colour PNG, relative to the dataset folder (`color` column).
    pub color: PathBuf,
    /// The depth PNG (16-bit millimetres), relative to the dataset folder (`depth` column).
    pub depth: PathBuf,
    /// The representative pixel (column, row; px), when the row gives one.
    pub pixel: Option<(f64, f64)>,
    /// The ground-truth diameter, mm (`diameter_mm` column), when given.
    pub diameter_mm: Option<f64>,
    /// The measurement the frame belongs to (`sequence` column), when given.
    pub sequence: Option<String>,
    /// Every column's text, in the order of [`Dataset::headers`].
    pub fields: Vec<String>,
}

impl FrameRow {
    /// The representative pixel, or an error naming the row when it gives none.
    ///
    /// ```
    /// # let dir = std::env::temp_dir().join(format!("rung-doc-pixel-{}", std::process::id()));
    /// # let camera = rung_rgbd::CameraModel::pinhole(4, 3, 2.0, 2.0, 1.5, 1.0);
    /// let mut d = rung_rgbd::Dataset::create(&dir, camera, &[]).unwrap();
    /// let row = d.push(&[("color", "c.png".into()), ("depth", "d.png".into())]).unwrap();
    /// let err = row.pixel().unwrap_err().to_string();
    /// assert!(err.contains("row 2 has no pixel"), "{err}");
    /// ```
    pub fn pixel(&self) -> Result<(f64, f64), RgbdError> {
        self.pixel.ok_or_else(|| RgbdError::Invalid {
            what: format!("frames.csv row {}", self.line),
            message: format!(
                "row {} has no pixel (`u,v` empty): give the pixel to measure at (only detection reads frames without one)",
                self.line
            ),
        })
    }
}

/// A dataset folder, read or being written.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The dataset folder; the rows' paths are relative to it.
    pub root: PathBuf,
    /// The camera of `camera.yaml`.
    pub camera: CameraModel,
    /// The column names of `frames.csv`, in order.
    pub headers: Vec<String>,
    /// The frames, in file order.
    pub rows: Vec<FrameRow>,
}

impl Dataset {
    /// Reads `camera.yaml` and `frames.csv` of folder `root`, checking every row's fields and
    /// that its pixel lies inside the camera's image (images are read on demand).
    pub fn open(root: &Path) -> Result<Self, RgbdError> {
        if !root.is_dir() {
            return Err(RgbdError::Invalid {
                what: root.display().to_string(),
                message: format!("not a folder; a dataset is a folder with {CAMERA_FILE} and {FRAMES_FILE}"),
            });
        }
        let camera = read_camera_info(&root.join(CAMERA_FILE))?;
        let csv_path = root.join(FRAMES_FILE);
        let file = std::fs::File::open(&csv_path).map_err(|e| RgbdError::io(&csv_path, e))?;
        let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(file);
        let csv_error = |line: u64, message: String| RgbdError::Csv { path: csv_path.clone(), line, message };
        let headers: Vec<String> =
            reader.headers().map_err(|e| csv_error(1, e.to_string()))?.iter().map(str::to_string).collect();
        let mut dataset = Dataset { root: root.to_path_buf(), camera, headers, rows: Vec::new() };
        let index = dataset.column_index().map_err(|m| csv_error(1, m))?;
        for record in reader.records() {
            let record = record.map_err(|e| csv_error(e.position().map_or(0, |p| p.line()), e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            let fields: Vec<String> = record.iter().map(str::to_string).collect();
            let row = parse_row(&index, fields, line).map_err(|m| csv_error(line, m))?;
            if let Some((u, v)) = row.pixel {
                dataset.camera.check_pixel(u, v).map_err(|e| csv_error(line, e.to_string()))?;
            }
            dataset.rows.push(row);
        }
        if dataset.rows.is_empty() {
            return Err(csv_error(1, "no frames; add one row per frame below the header".into()));
        }
        Ok(dataset)
    }

    /// An empty dataset to be filled with [`Dataset::push`] and saved with [`Dataset::write`];
    /// `extra_headers` come after `color,depth,u,v`.
    pub fn create(root: &Path, camera: CameraModel, extra_headers: &[&str]) -> Result<Self, RgbdError> {
        std::fs::create_dir_all(root).map_err(|e| RgbdError::io(root, e))?;
        let headers = REQUIRED.iter().chain(extra_headers).map(|s| s.to_string()).collect();
        Ok(Dataset { root: root.to_path_buf(), camera, headers, rows: Vec::new() })
    }

    /// Adds a row from `(column, text)` pairs; columns not given are left empty.
    pub fn push(&mut self, values: &[(&str, String)]) -> Result<&FrameRow, RgbdError> {
        let mut fields = vec![String::new(); self.headers.len()];
        for (name, text) in values {
            let i = self.headers.iter().position(|h| h == name).ok_or_else(|| RgbdError::Invalid {
                what: format!("column {name}"),
                message: "not among the dataset's columns; name it in Dataset::create".into(),
            })?;
            fields[i] = text.clone();
        }
        let line = self.rows.len() as u64 + 2;
        let index = self.column_index().map_err(|m| RgbdError::Invalid { what: "dataset".into(), message: m })?;
        let row = parse_row(&index, fields, line)
            .map_err(|message| RgbdError::Invalid { what: format!("row {line}"), message })?;
        if let Some((u, v)) = row.pixel {
            self.camera.check_pixel(u, v)?;
        }
        self.rows.push(row);
        Ok(self.rows.last().expect("just pushed"))
    }

    /// Writes `camera.yaml` and `frames.csv` into the folder (images are written by the caller,
    /// for example with [`Dataset::write_frame_images`]).
    pub fn write(&self) -> Result<(), RgbdError> {
        write_camera_info(&self.root.join(CAMERA_FILE), &self.camera)?;
        let path = self.root.join(FRAMES_FILE);
        let mut writer = csv::Writer::from_path(&path).map_err(|e| RgbdError::Csv {
            path: path.clone(),
            line: 0,
            message: e.to_string(),
        })?;
        let io = |e: csv::Error| RgbdError::Csv { path: path.clone(), line: 0, message: e.to_string() };
        writer.write_record(&self.headers).map_err(io)?;
        for row in &self.rows {
            writer.write_record(&row.fields).map_err(io)?;
        }
        writer.flush().map_err(|e| RgbdError::io(&path, e))
    }

    /// Writes `stem.png` (colour) and `stem_depth.png` (16-bit millimetres) into the folder and
    /// returns their paths relative to it, for the `color` and `depth` columns.
    pub fn write_frame_images(
        &self,
        stem: &str,
        color: &ColorImage,
        depth: &DepthImage,
    ) -> Result<(String, String), RgbdError> {
        let color_name = format!("{stem}.png");
        let depth_name = format!("{stem}_depth.png");
        color.write_png(&self.root.join(&color_name))?;
        depth.write_png(&self.root.join(&depth_name))?;
        Ok((color_name, depth_name))
    }

    /// Reads the depth image of `row`, checking its size against the camera.
    pub fn depth(&self, row: &FrameRow) -> Result<DepthImage, RgbdError> {
        let path = self.root.join(&row.depth);
        let depth = DepthImage::read_png(&path)?;
        self.check_size(&path, depth.width, depth.height)?;
        Ok(depth)
    }

    /// Reads the colour image of `row`, checking its size against the camera.
    pub fn color(&self, row: &FrameRow) -> Result<ColorImage, RgbdError> {
        let path = self.root.join(&row.color);
        let color = ColorImage::read_png(&path)?;
        self.check_size(&path, color.width, color.height)?;
        Ok(color)
    }

    /// The text of column `name` in `row`, if the dataset has that column.
    pub fn column<'a>(&self, row: &'a FrameRow, name: &str) -> Option<&'a str> {
        self.headers.iter().position(|h| h == name).map(|i| row.fields[i].as_str())
    }

    /// Row indices grouped into measurements: rows sharing a `sequence` value, in order of first
    /// appearance; every row alone when there is no such column.
    pub fn sequences(&self) -> Vec<Vec<usize>> {
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut by_key: HashMap<&str, usize> = HashMap::new();
        for (i, row) in self.rows.iter().enumerate() {
            match row.sequence.as_deref() {
                Some(key) => {
                    let g = *by_key.entry(key).or_insert_with(|| {
                        groups.push(Vec::new());
                        groups.len() - 1
                    });
                    groups[g].push(i);
                }
                None => groups.push(vec![i]),
            }
        }
        groups
    }

    fn check_size(&self, path: &Path, width: u32, height: u32) -> Result<(), RgbdError> {
        if (width, height) == (self.camera.width, self.camera.height) {
            return Ok(());
        }
        Err(RgbdError::SizeMismatch {
            what: path.display().to_string(),
            found_width: width,
            found_height: height,
            against: self.root.join(CAMERA_FILE).display().to_string(),
            width: self.camera.width,
            height: self.camera.height,
        })
    }

    fn column_index(&self) -> Result<ColumnIndex, String> {
        let find = |name: &str| self.headers.iter().position(|h| h == name);
        let mut required = [0usize; 4];
        for (slot, name) in required.iter_mut().zip(REQUIRED) {
            *slot = find(name).ok_or_else(|| {
                format!(
                    "no `{name}` column; the header must name at least color,depth,u,v (found {:?})",
                    self.headers.join(",")
                )
            })?;
        }
        Ok(ColumnIndex { required, diameter_mm: find("diameter_mm"), sequence: find("sequence") })
    }
}

struct ColumnIndex {
    required: [usize; 4],
    diameter_mm: Option<usize>,
    sequence: Option<usize>,
}

fn parse_row(index: &ColumnIndex, fields: Vec<String>, line: u64) -> Result<FrameRow, String> {
    let text = |i: usize| fields[i].as_str();
    let number = |i: usize, name: &str| -> Result<f64, String> {
        text(i)
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{name}` is {:?}, not a number", text(i)))
    };
    let [color, depth, u, v] = index.required;
    for (i, name) in [(color, "color"), (depth, "depth")] {
        if text(i).is_empty() {
            return Err(format!("`{name}` is empty; give the PNG's path relative to the folder"));
        }
    }
    let diameter_mm = match index.diameter_mm {
        Some(i) if !text(i).is_empty() => {
            let d = number(i, "diameter_mm")?;
            if d <= 0.0 {
                return Err(format!("`diameter_mm` is {d}; a diameter is positive"));
            }
            Some(d)
        }
        _ => None,
    };
    let sequence = index.sequence.map(|i| text(i).to_string()).filter(|s| !s.is_empty());
    let pixel = match (text(u).is_empty(), text(v).is_empty()) {
        (true, true) => None,
        (false, false) => Some((number(u, "u")?, number(v, "v")?)),
        _ => return Err("one of `u`, `v` is empty: give both (the pixel) or neither".into()),
    };
    Ok(FrameRow {
        line,
        color: PathBuf::from(text(color)),
        depth: PathBuf::from(text(depth)),
        pixel,
        diameter_mm,
        sequence,
        fields,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> CameraModel {
        CameraModel::pinhole(8, 6, 5.0, 5.0, 3.5, 2.5)
    }

    fn sample(dir: &Path) -> Dataset {
        let mut d = Dataset::create(dir, camera(), &["diameter_mm", "sequence", "note"]).unwrap();
        let depth = DepthImage::from_millimetres(8, 6, &[900; 48]).unwrap();
        let color = ColorImage::new(8, 6);
        for i in 0..3 {
            let (c, z) = d.write_frame_images(&format!("f{i}"), &color, &depth).unwrap();
            d.push(&[
                ("color", c),
                ("depth", z),
                ("u", format!("{}", 3.25 + i as f64)),
                ("v", "2.5".into()),
                ("diameter_mm", "22".into()),
                ("sequence", if i < 2 { "a".into() } else { "b".into() }),
                ("note", "kept, \"quoted\"".into()),
            ])
            .unwrap();
        }
        d.write().unwrap();
        d
    }

    #[test]
    fn round_trips_rows_camera_and_images() {
        let dir = tempfile::tempdir().unwrap();
        let written = sample(dir.path());
        let read = Dataset::open(dir.path()).unwrap();
        assert_eq!(read.headers, written.headers);
        assert_eq!(read.camera, written.camera);
        assert_eq!(read.rows, written.rows);
        assert_eq!(read.rows[1].pixel.map(|p| p.0), Some(4.25));
        assert_eq!(read.column(&read.rows[0], "note"), Some("kept, \"quoted\""));
        assert_eq!(read.sequences(), vec![vec![0, 1], vec![2]]);
        assert_eq!(read.depth(&read.rows[2]).unwrap().get(7, 5), 0.9);
    }

    #[test]
    fn rows_without_sequence_are_each_their_own() {
        let dir = tempfile::tempdir().unwrap();
        let mut d = sample(dir.path());
        d.rows.iter_mut().for_each(|r| r.sequence = None);
        assert_eq!(d.sequences(), vec![vec![0], vec![1], vec![2]]);
    }

    fn rewrite_csv(dir: &Path, text: &str) -> String {
        std::fs::write(dir.join(FRAMES_FILE), text).unwrap();
        Dataset::open(dir).unwrap_err().to_string()
    }

    #[test]
    fn bad_inputs_give_one_line_naming_the_input() {
        let dir = tempfile::tempdir().unwrap();
        sample(dir.path());
        let e = rewrite_csv(dir.path(), "color,depth,u\nf0.png,f0_depth.png,1\n");
        assert!(e.contains("frames.csv") && e.contains("line 1") && e.contains("no `v` column"), "{e}");
        let e = rewrite_csv(dir.path(), "color,depth,u,v\nf0.png,f0_depth.png,one,2\n");
        assert!(e.contains("line 2") && e.contains("`u` is \"one\""), "{e}");
        let e = rewrite_csv(dir.path(), "color,depth,u,v\nf0.png,f0_depth.png,1,2\nf0.png,1\n");
        assert!(e.contains("line 3"), "{e}");
        let e = rewrite_csv(dir.path(), "color,depth,u,v\nf0.png,f0_depth.png,8.1,2\n");
        assert!(e.contains("line 2") && e.contains("outside the 8x6 image"), "{e}");
        let e = rewrite_csv(dir.path(), "color,depth,u,v\n");
        assert!(e.contains("no frames"), "{e}");
        assert!(!e.contains('\n'));

        let e = Dataset::open(&dir.path().join("missing")).unwrap_err().to_string();
        assert!(e.contains("missing") && e.contains("not a folder"), "{e}");
        std::fs::remove_file(dir.path().join(CAMERA_FILE)).unwrap();
        let e = Dataset::open(dir.path()).unwrap_err().to_string();
        assert!(e.contains("camera.yaml"), "{e}");
    }

    #[test]
    fn image_size_must_match_the_camera() {
        let dir = tempfile::tempdir().unwrap();
        let d = sample(dir.path());
        DepthImage::new(4, 4).write_png(&dir.path().join("f1_depth.png")).unwrap();
        let e = d.depth(&d.rows[1]).unwrap_err().to_string();
        assert!(e.contains("f1_depth.png") && e.contains("4x4") && e.contains("8x6"), "{e}");
        ColorImage::new(9, 6).write_png(&dir.path().join("f2.png")).unwrap();
        assert!(d.color(&d.rows[2]).unwrap_err().to_string().contains("9x6"));
    }
}
