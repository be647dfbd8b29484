//! The detector's settings, as `config/detection.toml` holds them.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::DetectError;

/// The grid of seed cells and each cell's foreground (§V-E: "the pixel with the smallest depth
/// value ... pixels having close depth value").
///
/// **How "48x32" is read**: as the cell's size, 48 pixels wide by 32 tall (a 640x480 image has
/// 14 x 15 cells, the last column 16 px wide), not as 48 x 32 cells (13.3 x 15 px each). A
/// cell's principal axis follows a rung only when the rung's image is longer inside the cell
/// than it is tall: a 48 mm rung at 1 m is 27 px tall, so a 13 px wide cell would see a blob,
/// while a 48 px wide one sees a strip 48 px long.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// A cell's width, px (the paper's 48).
    pub cell_width_px: u32,
    /// A cell's height, px (the paper's 32).
    pub cell_height_px: u32,
    /// Foreground band: `band_base_m + band_noise_sigmas * depth_noise_at_1m_m * z^2` behind
    /// the cell's nearest reading `z`.
    pub band_base_m: f64,
    /// How many depth-noise standard deviations the band adds to `band_base_m`.
    pub band_noise_sigmas: f64,
    /// The depth noise's standard deviation at 1 m, m; it grows as `z^2` (also sets the shell
    /// around a cluster's axis, see [`ClusterConfig::max_shell_fraction`]).
    pub depth_noise_at_1m_m: f64,
    /// A cell with fewer foreground readings (on the rows read; at least 3 in any case) is
    /// [`CellVerdict::Empty`](crate::CellVerdict::Empty).
    pub min_cell_points: usize,
    /// A cell's foreground statistics (moments, counts, the gap) read every this many rows:
    /// 2 halves the cost; `points` then count the rows read.
    pub row_step_px: u32,
    /// The depth gap behind the band that must be (nearly) empty, and how nearly: readings in
    /// it at most `max_gap_fraction` of the foreground's.
    pub gap_m: f64,
    /// More readings in the gap than this fraction of the foreground's: the cell is
    /// [`CellVerdict::NotFree`](crate::CellVerdict::NotFree).
    pub max_gap_fraction: f64,
    /// A surface, not a rung: a cell whose readings are at least this fraction foreground, with
    /// the cell above or below as full at its depth, so that the foreground is taller than
    /// `rung.max_diameter_mm` (two cells: 64 px, 9 cm at 0.8 m). A frontal wall's or box's cell
    /// is as elongated as the 48 x 32 cell itself and would otherwise pass for a rung seed.
    pub surface_fill_fraction: f64,
}

impl Default for GridConfig {
    fn default() -> Self {
        GridConfig {
            cell_width_px: 48,
            cell_height_px: 32,
            band_base_m: 0.03,
            band_noise_sigmas: 3.0,
            depth_noise_at_1m_m: 0.0063,
            min_cell_points: 12,
            row_step_px: 2,
            gap_m: 0.06,
            max_gap_fraction: 0.3,
            surface_fill_fraction: 0.8,
        }
    }
}

impl GridConfig {
    /// The foreground band behind a nearest reading at depth `z` (m).
    ///
    /// ```
    /// let g = rung_detect::GridConfig::default();
    /// assert!((g.band_m(1.0) - (0.03 + 3.0 * 0.0063)).abs() < 1e-12);
    /// ```
    pub fn band_m(&self, z: f64) -> f64 {
        self.band_base_m + self.band_noise_sigmas * self.depth_noise_at_1m_m * z * z
    }
}

/// Which cells are kept: PCA horizontality and shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HorizontalityConfig {
    /// A cell's principal axis, and a cluster's fitted axes, at most this far from the
    /// horizontal plane, deg (a cell beyond is [`CellVerdict::Tilted`](crate::CellVerdict::Tilted)).
    pub max_tilt_deg: f64,
    /// Report a candidate's axis laid level (its fitted direction without the component along
    /// gravity): rungs are level, and the fit's tilt is mostly depth noise. Its yaw then also comes
    /// from the rung's image line (a level line in the plane through it and the camera centre),
    /// weighted against the 3-D points' yaw by their standard errors.
    pub level_axis: bool,
    /// A cell's foreground has at least this ratio of principal to second standard deviation
    /// (below: [`CellVerdict::Blob`](crate::CellVerdict::Blob)).
    pub min_elongation: f64,
    /// A cell's foreground is at most this wide across its axis (`sqrt(12 * second
    /// eigenvalue)`; a rung's: its diameter), m (wider:
    /// [`CellVerdict::Thick`](crate::CellVerdict::Thick)).
    pub max_thickness_m: f64,
}

impl Default for HorizontalityConfig {
    fn default() -> Self {
        HorizontalityConfig { max_tilt_deg: 10.0, level_axis: true, min_elongation: 1.3, max_thickness_m: 0.07 }
    }
}

/// Euclidean clustering of the kept cells' points and each cluster's extension along its axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClusterConfig {
    /// Points nearer than this are one cluster, m
    /// ([`euclidean_clusters`](crate::euclidean_clusters)).
    pub radius_m: f64,
    /// The clustering takes a kept cell's foreground points on a grid of this step (and its last
    /// row read and last column); the cell's moments use every pixel read.
    pub sample_step_px: u32,
    /// A cluster needs at least this many kept cells.
    pub min_cells: usize,
    /// A cluster needs at least this length along its axis once extended to the rung's ends, m.
    pub min_extent_m: f64,
    /// ... and at most this length when both its ends are in view, m: a rung spans a ladder's
    /// width between its rails (280 mm at least by EN 131-1, about 0.3-0.5 m on common ladders,
    /// 0.6 m on the widest); a shelf's or a table's edge runs on.
    pub max_extent_m: f64,
    /// Pixels whose points lie within this distance of a cluster's axis line extend it pixel by
    /// pixel to the rung's ends, and the axis is refitted to them, m.
    pub axis_inlier_m: f64,
    /// Gaps along the axis up to this long are bridged while extending a cluster, m.
    pub max_gap_m: f64,
    /// Free-standing: over the middle half of a cluster, readings in the shell around its
    /// axis (beyond a rung's radius plus 3 depth-noise sigmas, `grid.gap_m` deep) at most this
    /// fraction of the readings on it. A table's or a box's edge has its top face there.
    pub max_shell_fraction: f64,
    /// A shell that is all straight behind the axis, with the readings above and below it
    /// within this ratio of each other, is a wall behind the rung (a ladder leaning on it, its
    /// top rungs centimetres in front), not an edge's continuing face: the rung stands free of
    /// it.
    pub min_backdrop_balance: f64,
}

impl Default for ClusterConfig {
    fn default() -> Self {
        ClusterConfig {
            radius_m: 0.04,
            sample_step_px: 4,
            min_cells: 1,
            min_extent_m: 0.12,
            max_extent_m: 0.6,
            axis_inlier_m: 0.03,
            max_gap_m: 0.03,
            max_shell_fraction: 0.1,
            min_backdrop_balance: 0.3,
        }
    }
}

/// What a rung's diameter may be (the cylinder-ness check of a cluster).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RungConfig {
    /// A cluster whose point-count diameter is smaller is not a rung, mm.
    pub min_diameter_mm: f64,
    /// A cluster whose point-count diameter is larger is not a rung, mm; also the tallest
    /// foreground a rung makes (the surface test, [`GridConfig::surface_fill_fraction`]) and,
    /// halved, the inner radius of the shell around a cluster's axis.
    pub max_diameter_mm: f64,
    /// A candidate's representative pixel lies at least this far from the image's top and
    /// bottom (and the point-count sphere's strip along its axis inside the image): nearer, the
    /// sphere is cut and edges cut by the border look like rungs.
    pub border_px: f64,
    /// The axis at most this far from the plane across the line of sight (the robot faces the
    /// ladder: heading within 10 deg, the view within 29 deg either side); a horizontal edge
    /// receding from the camera (a box's top, a table's side) lies farther.
    pub max_inclination_deg: f64,
    /// A rung is round: over the middle half of a candidate, its depth rises from the middle
    /// of its image to both outlines, by `0.736` of its half-width for a cylinder (readings
    /// spread evenly across it, a fit `depth = a + b s^2` on each side of the axis). A face seen
    /// edge-on (a table top or a shelf level with the camera, a box's edge) is flat, or rises to
    /// one side only where another face recedes behind it. A candidate whose rise on either side
    /// lies below this fraction of a cylinder's by more than 3 standard errors is refused; 0
    /// turns it off.
    pub min_roundness: f64,
    /// A rung has nothing beside it but what stands behind it. A board's or a table top's
    /// front edge, seen from above or below, shows its top or underside beside it: a surface
    /// from its outline away from the camera. A candidate with, over its middle half and within
    /// 5 cm beyond its outline on one side, readings whose depth rises across it by more than
    /// this angle from facing the camera (deg; a wall behind a rung faces it) and that reach
    /// within 3 diameters behind its axis at its outline is refused; 0 turns it off.
    pub receding_surface_deg: f64,
    /// With a colour image ([`crate::Detector::measure_edges`]), a candidate's outlines wider
    /// apart than its point count's width by more than this many pixels give its diameter: the
    /// count loses the readings of a dark or polished rung's flanks, the outline does not; a
    /// single frame's count scatters by about half a pixel of width. 0 keeps the point count.
    pub count_short_px: f64,
}

impl Default for RungConfig {
    fn default() -> Self {
        RungConfig {
            min_diameter_mm: 12.0,
            max_diameter_mm: 60.0,
            border_px: 16.0,
            max_inclination_deg: 40.0,
            min_roundness: 0.3,
            receding_surface_deg: 63.0,
            count_short_px: 1.0,
        }
    }
}

/// The camera's mounting on the robot: gravity and the floor, seen from the optical frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MountingConfig {
    /// How far the optical axis (z) points below the horizontal, deg.
    pub camera_pitch_down_deg: f64,
    /// The camera's roll about its optical axis, deg: the angle from the image's +y (down)
    /// toward +x (right) at which gravity appears.
    pub camera_roll_deg: f64,
    /// Height of the optical frame's origin above the floor, m.
    pub camera_height_m: f64,
}

impl Default for MountingConfig {
    /// `urdf/rung_robot.urdf`: 1.0 m above the floor, pitched down 0.2 rad, no roll.
    fn default() -> Self {
        MountingConfig { camera_pitch_down_deg: 0.2f64.to_degrees(), camera_roll_deg: 0.0, camera_height_m: 1.0 }
    }
}

/// How the target is chosen among the candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetRule {
    /// The candidate with the most points (the paper).
    MostPoints,
    /// The reachable candidate whose axis is nearest `height_m` above the floor.
    NearestHeight,
}

impl std::str::FromStr for TargetRule {
    type Err = String;

    /// ```
    /// assert_eq!("nearest-height".parse::<rung_detect::TargetRule>(), Ok(rung_detect::TargetRule::NearestHeight));
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "most-points" => Ok(TargetRule::MostPoints),
            "nearest-height" => Ok(TargetRule::NearestHeight),
            _ => Err(format!("unknown target rule `{s}`; use most-points or nearest-height")),
        }
    }
}

/// The target rule and what is reachable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetConfig {
    /// How the target is chosen.
    pub rule: TargetRule,
    /// [`TargetRule::NearestHeight`]: the height above the floor the target's axis should be
    /// nearest, m.
    pub height_m: f64,
    /// Reachable under [`TargetRule::NearestHeight`]: the axis at least this high above the
    /// floor, m.
    pub min_height_m: f64,
    /// Reachable under [`TargetRule::NearestHeight`]: the axis at most this high, m.
    pub max_height_m: f64,
    /// Reachable under [`TargetRule::NearestHeight`]: the centre at most this far from the
    /// camera horizontally, m.
    pub max_distance_m: f64,
    /// Choose among the candidates on a ladder first, under either rule: those with another
    /// candidate parallel to them, of about their diameter, a rung spacing away across their
    /// axes (a shelf's or a table's edge has none). Without any, among all.
    pub prefer_ladder_rungs: bool,
}

impl Default for TargetConfig {
    fn default() -> Self {
        TargetConfig {
            rule: TargetRule::MostPoints,
            height_m: 0.8,
            min_height_m: 0.15,
            max_height_m: 1.4,
            max_distance_m: 2.0,
            prefer_ladder_rungs: true,
        }
    }
}

/// Every detection setting.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectionConfig {
    /// `[grid]`: the seed cells and their foreground.
    pub grid: GridConfig,
    /// `[horizontality]`: which cells are kept.
    pub horizontality: HorizontalityConfig,
    /// `[cluster]`: the clustering and each cluster's extension.
    pub cluster: ClusterConfig,
    /// `[rung]`: what a rung's diameter and place in the image may be.
    pub rung: RungConfig,
    /// `[mounting]`: the camera's mounting where a frame gives none (see
    /// [`frame_mounting`](crate::frame_mounting)).
    pub mounting: MountingConfig,
    /// `[target]`: the target rule and what is reachable.
    pub target: TargetConfig,
}

impl DetectionConfig {
    /// Reads a TOML file; missing fields keep their defaults, unknown fields are an error.
    ///
    /// ```
    /// let c: rung_detect::DetectionConfig = toml::from_str("[grid]\ncell_width_px = 40").unwrap();
    /// assert_eq!((c.grid.cell_width_px, c.grid.cell_height_px), (40, 32));
    /// ```
    pub fn load(path: &Path) -> Result<Self, DetectError> {
        let fail = |message: String| DetectError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(format!("{e} (check the path)")))?;
        let config: DetectionConfig =
            toml::from_str(&text).map_err(|e| fail(e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")))?;
        config.range_error().map_err(fail)?;
        Ok(config)
    }

    /// The one-line message when a setting is out of its range.
    fn range_error(&self) -> Result<(), String> {
        let g = &self.grid;
        if g.cell_width_px < 4 || g.cell_height_px < 4 {
            return Err(format!(
                "[grid] cells of {}x{} px; give at least 4x4 (the paper: 48x32)",
                g.cell_width_px, g.cell_height_px
            ));
        }
        let positive = [
            ("grid.band_base_m", g.band_base_m),
            ("grid.gap_m", g.gap_m),
            ("horizontality.max_thickness_m", self.horizontality.max_thickness_m),
            ("cluster.radius_m", self.cluster.radius_m),
            ("cluster.axis_inlier_m", self.cluster.axis_inlier_m),
            ("rung.max_diameter_mm", self.rung.max_diameter_mm),
            ("mounting.camera_height_m", self.mounting.camera_height_m),
        ];
        if let Some((name, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(format!("{name} is {v}; it must be positive"));
        }
        let h = &self.horizontality;
        if !(h.max_tilt_deg > 0.0 && h.max_tilt_deg < 45.0 && h.min_elongation >= 1.0) {
            return Err("[horizontality] max_tilt_deg must lie within (0, 45) and min_elongation be >= 1".into());
        }
        let fractions = (0.0..=1.0).contains(&g.max_gap_fraction)
            && g.surface_fill_fraction > 0.0
            && g.surface_fill_fraction <= 1.0;
        if !fractions || g.band_noise_sigmas < 0.0 || g.depth_noise_at_1m_m < 0.0 {
            return Err("[grid] max_gap_fraction must lie within [0, 1], surface_fill_fraction within (0, 1], band_noise_sigmas and depth_noise_at_1m_m be >= 0".into());
        }
        if self.cluster.sample_step_px == 0 || self.cluster.min_cells == 0 {
            return Err("[cluster] sample_step_px and min_cells must be at least 1".into());
        }
        if !(self.cluster.min_extent_m >= 0.0 && self.cluster.min_extent_m < self.cluster.max_extent_m) {
            return Err(format!(
                "[cluster] needs 0 <= min_extent_m < max_extent_m (found {} and {})",
                self.cluster.min_extent_m, self.cluster.max_extent_m
            ));
        }
        if !(self.rung.min_diameter_mm >= 0.0 && self.rung.min_diameter_mm < self.rung.max_diameter_mm) {
            return Err("[rung] needs 0 <= min_diameter_mm < max_diameter_mm".into());
        }
        if !(0.0..1.0).contains(&self.rung.min_roundness) {
            return Err(format!(
                "[rung] min_roundness is {}; give a fraction of a cylinder's rise within [0, 1) (0: off)",
                self.rung.min_roundness
            ));
        }
        if !(self.rung.count_short_px.is_finite() && (0.0..=20.0).contains(&self.rung.count_short_px)) {
            return Err(format!(
                "[rung] count_short_px is {}; give 0 to 20 px (0: keep the point count)",
                self.rung.count_short_px
            ));
        }
        if !(0.0..90.0).contains(&self.rung.receding_surface_deg) {
            return Err(format!(
                "[rung] receding_surface_deg is {}; give an angle from facing the camera within [0, 90) deg (0: off)",
                self.rung.receding_surface_deg
            ));
        }
        let t = &self.target;
        if !(t.min_height_m < t.max_height_m && t.max_distance_m > 0.0) {
            return Err("[target] needs min_height_m < max_height_m and a positive max_distance_m".into());
        }
        Ok(())
    }

    /// Checks every setting; the error names it and its range.
    ///
    /// ```
    /// let mut c = rung_detect::DetectionConfig::default();
    /// c.grid.cell_width_px = 2;
    /// assert!(c.validate().unwrap_err().to_string().contains("[grid] cells of 2x32 px"));
    /// ```
    pub fn validate(&self) -> Result<(), DetectError> {
        self.range_error().map_err(|message| DetectError::Config { path: "detection config".into(), message })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_holds_the_defaults_and_bad_files_name_themselves() {
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/detection.toml");
        let loaded = DetectionConfig::load(&shipped).unwrap();
        let mut defaults = DetectionConfig::default();
        defaults.mounting.camera_pitch_down_deg = loaded.mounting.camera_pitch_down_deg;
        assert!((loaded.mounting.camera_pitch_down_deg - 11.459156).abs() < 1e-6);
        assert_eq!(loaded, defaults);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("detection.toml");
        for (text, needle) in [
            ("[grid]\ncell_width = 3\n", "unknown field"),
            ("[grid]\ncell_width_px = 2\n", "at least 4x4"),
            ("[target]\nrule = \"highest\"\n", "unknown variant"),
            ("[rung]\nmin_roundness = 1.5\n", "min_roundness is 1.5"),
            ("[rung]\nreceding_surface_deg = 90\n", "receding_surface_deg is 90"),
            ("[rung]\ncount_short_px = -1\n", "count_short_px is -1"),
            ("[cluster]\nmax_extent_m = 0.1\n", "min_extent_m < max_extent_m"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = DetectionConfig::load(&path).unwrap_err().to_string();
            assert!(e.contains("detection.toml") && e.contains(needle) && !e.contains('\n'), "{e}");
        }
    }
}
