//! The estimator's settings (`config/estimator.toml`): every number the method uses.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::CylinderError;

/// Settings of the point-count estimator (§IV-A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PointCountConfig {
    /// Diameter of the search sphere centred on the representative point (the paper: 160 mm).
    pub sphere_diameter_m: f64,
    /// How far from the clicked pixel to look for depth when the click itself has none.
    pub click_search_radius_px: u32,
    /// Readings this far behind the nearest one near the click belong to the background.
    pub foreground_band_m: f64,
    /// Fewer points than this in the sphere is a failed measurement, not a thin cylinder.
    pub min_points: usize,
    /// Correct the count for the cylinder's inclination toward the camera and its obliquity
    /// off the optical axis (the paper's future work); off gives the paper's raw count.
    pub correct_inclination: bool,
    /// Largest angle between the axis and the image plane that the correction accepts.
    pub max_inclination_deg: f64,
}

impl Default for PointCountConfig {
    fn default() -> Self {
        PointCountConfig {
            sphere_diameter_m: 0.16,
            click_search_radius_px: 4,
            foreground_band_m: 0.04,
            min_points: 20,
            correct_inclination: true,
            max_inclination_deg: 70.0,
        }
    }
}

/// All estimator settings, as `config/estimator.toml` holds them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorConfig {
    pub point_count: PointCountConfig,
}

impl EstimatorConfig {
    /// Reads a TOML file; missing fields keep their defaults, unknown fields are an error.
    ///
    /// ```
    /// let c: rung_cylinder::EstimatorConfig = toml::from_str("[point_count]\nmin_points = 5").unwrap();
    /// assert_eq!((c.point_count.min_points, c.point_count.sphere_diameter_m), (5, 0.16));
    /// ```
    pub fn load(path: &Path) -> Result<Self, CylinderError> {
        let config_error = |message: String| CylinderError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| config_error(format!("{e} (check the path)")))?;
        let config: EstimatorConfig = toml::from_str(&text).map_err(|e| config_error(one_line(&e.to_string())))?;
        let p = &config.point_count;
        if !(p.sphere_diameter_m > 0.0 && p.sphere_diameter_m < 2.0) {
            return Err(config_error(format!("sphere_diameter_m is {}; give a diameter in metres such as 0.16", p.sphere_diameter_m)));
        }
        if !(p.foreground_band_m > 0.0) || !(p.max_inclination_deg > 0.0 && p.max_inclination_deg < 90.0) {
            return Err(config_error("foreground_band_m must be positive and max_inclination_deg within (0, 90)".into()));
        }
        Ok(config)
    }
}

/// A multi-line parser message folded onto one line.
pub(crate) fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_config_files_name_the_file() {
        let dir = std::env::temp_dir().join(format!("rung-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("estimator.toml");
        for (text, needle) in [
            ("[point_count]\nsphere_diameter = 0.2\n", "unknown field"),
            ("[point_count]\nsphere_diameter_m = 160\n", "0.16"),
            ("[point_count\n", "estimator.toml"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = EstimatorConfig::load(&path).unwrap_err().to_string();
            assert!(e.contains("estimator.toml") && e.contains(needle) && !e.contains('\n'), "{e}");
        }
        let e = EstimatorConfig::load(&dir.join("none.toml")).unwrap_err().to_string();
        assert!(e.contains("none.toml"), "{e}");
    }
}
