//! ROS `camera_info` YAML, as `camera_calibration_parsers` reads and writes it.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::camera::check_distortion_model;
use crate::{CameraModel, RgbdError};

#[derive(Debug, Serialize, Deserialize)]
struct YamlMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

#[derive(Debug, Serialize, Deserialize)]
struct CameraInfoYaml {
    image_width: u32,
    image_height: u32,
    #[serde(default)]
    camera_name: Option<String>,
    camera_matrix: YamlMatrix,
    #[serde(default)]
    distortion_model: Option<String>,
    #[serde(default)]
    distortion_coefficients: Option<YamlMatrix>,
    #[serde(default)]
    rectification_matrix: Option<YamlMatrix>,
    #[serde(default)]
    projection_matrix: Option<YamlMatrix>,
}

fn matrix(name: &str, m: Option<YamlMatrix>, rows: usize, cols: usize) -> Result<Option<Vec<f64>>, String> {
    let Some(m) = m else { return Ok(None) };
    if m.rows != rows || m.cols != cols {
        return Err(format!("{name} must be {rows}x{cols}, found {}x{}", m.rows, m.cols));
    }
    if m.data.len() != rows * cols {
        return Err(format!("{name} declares {rows}x{cols} but holds {} values", m.data.len()));
    }
    if m.data.iter().any(|x| !x.is_finite()) {
        return Err(format!("{name} holds a value that is not a finite number"));
    }
    Ok(Some(m.data))
}

/// Parses camera_info YAML text; `source` names the input in errors.
pub(crate) fn parse_camera_info(text: &str, source: &Path) -> Result<CameraModel, RgbdError> {
    let bad = |message: String| RgbdError::CameraYaml { path: source.to_path_buf(), message };
    let yaml: CameraInfoYaml = serde_yaml_ng::from_str(text).map_err(|e| bad(e.to_string()))?;
    if yaml.image_width == 0 || yaml.image_height == 0 {
        return Err(bad("image_width and image_height must be positive".into()));
    }
    let k = matrix("camera_matrix", Some(yaml.camera_matrix), 3, 3).map_err(bad)?.unwrap_or_default();
    let (fx, fy, cx, cy) = (k[0], k[4], k[2], k[5]);
    if fx <= 0.0 || fy <= 0.0 {
        return Err(bad(format!("camera_matrix focal lengths must be positive, found fx={fx} fy={fy}")));
    }
    let mut camera = CameraModel::pinhole(yaml.image_width, yaml.image_height, fx, fy, cx, cy);
    if let Some(name) = yaml.camera_name {
        camera.name = name;
    }
    if let Some(model) = yaml.distortion_model {
        check_distortion_model(&model).map_err(bad)?;
        camera.distortion_model = model;
    }
    if let Some(d) = yaml.distortion_coefficients {
        if d.data.len() != d.rows * d.cols || d.data.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!(
                "distortion_coefficients declares {}x{} but holds {} finite values",
                d.rows,
                d.cols,
                d.data.len()
            )));
        }
        camera.distortion = d.data;
    }
    if let Some(r) = matrix("rectification_matrix", yaml.rectification_matrix, 3, 3).map_err(bad)? {
        camera.rectification.copy_from_slice(&r);
    }
    if let Some(p) = matrix("projection_matrix", yaml.projection_matrix, 3, 4).map_err(bad)? {
        camera.projection.copy_from_slice(&p);
    }
    Ok(camera)
}

/// Reads a ROS camera_info YAML file (`image_width`, `image_height`, `camera_matrix`, ...).
pub fn read_camera_info(path: &Path) -> Result<CameraModel, RgbdError> {
    let text = std::fs::read_to_string(path).map_err(|e| RgbdError::io(path, e))?;
    parse_camera_info(&text, path)
}

/// Writes `camera` as ROS camera_info YAML that `camera_calibration_parsers` reads back.
pub fn write_camera_info(path: &Path, camera: &CameraModel) -> Result<(), RgbdError> {
    std::fs::write(path, camera_info_text(camera)).map_err(|e| RgbdError::io(path, e))
}

pub(crate) fn camera_info_text(camera: &CameraModel) -> String {
    let yaml = CameraInfoYaml {
        image_width: camera.width,
        image_height: camera.height,
        camera_name: Some(camera.name.clone()),
        camera_matrix: YamlMatrix {
            rows: 3,
            cols: 3,
            data: vec![camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0],
        },
        distortion_model: Some(camera.distortion_model.clone()),
        distortion_coefficients: Some(YamlMatrix {
            rows: 1,
            cols: camera.distortion.len(),
            data: camera.distortion.clone(),
        }),
        rectification_matrix: Some(YamlMatrix { rows: 3, cols: 3, data: camera.rectification.to_vec() }),
        projection_matrix: Some(YamlMatrix { rows: 3, cols: 4, data: camera.projection.to_vec() }),
    };
    serde_yaml_ng::to_string(&yaml).expect("camera_info always serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROS_YAML: &str = "image_width: 640
image_height: 480
camera_name: xtion_rgb
camera_matrix:
  rows: 3
  cols: 3
  data: [570.3422, 0, 319.5, 0, 570.3422, 239.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.01, -0.02, 0, 0, 0.003]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [570.3422, 0, 319.5, 0, 0, 570.3422, 239.5, 0, 0, 0, 1, 0]
";

    #[test]
    fn reads_the_ros_layout() {
        let c = parse_camera_info(ROS_YAML, Path::new("camera.yaml")).unwrap();
        assert_eq!((c.width, c.height), (640, 480));
        assert_eq!((c.fx, c.fy, c.cx, c.cy), (570.3422, 570.3422, 319.5, 239.5));
        assert_eq!(c.name, "xtion_rgb");
        assert_eq!(c.distortion, vec![0.01, -0.02, 0.0, 0.0, 0.003]);
        assert_eq!(c.projection[5], 570.3422);
    }

    #[test]
    fn round_trips_through_text() {
        let c = parse_camera_info(ROS_YAML, Path::new("a")).unwrap();
        let again = parse_camera_info(&camera_info_text(&c), Path::new("b")).unwrap();
        assert_eq!(c, again);
    }

    #[test]
    fn rejects_malformed_yaml_with_the_file_name() {
        for (text, needle) in [
            ("image_width: 640\n", "missing field `image_height`"),
            ("image_width: [1\n", "camera.yaml"),
            (&ROS_YAML.replace("rows: 3\n  cols: 4", "rows: 3\n  cols: 3"), "projection_matrix must be 3x4"),
            (&ROS_YAML.replace("570.3422, 0, 319.5, 0, 570.3422, 239.5, 0, 0, 1]", "1, 2]"), "holds 2 values"),
            (&ROS_YAML.replace("[570.3422, 0, 319.5, 0, 570.3422,", "[0, 0, 319.5, 0, 570.3422,"), "focal lengths"),
            (&ROS_YAML.replace("plumb_bob", "fisheye"), "not supported"),
        ] {
            let err = parse_camera_info(text, Path::new("camera.yaml")).unwrap_err().to_string();
            assert!(err.contains("camera.yaml") && err.contains(needle), "{err}");
        }
    }
}
