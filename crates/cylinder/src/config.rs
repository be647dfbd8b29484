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
    /// The sphere's points must spread at least this many times more along their principal
    /// axis than across it (standard deviations); a wall or a blob is not a cylinder. A 48 mm
    /// pipe in a 160 mm sphere gives about 3.
    pub min_elongation: f64,
    /// Count the pixels without depth that a structured-light matcher left undecided at the
    /// silhouette (half of each, between the cylinder's and the background's readings) and the
    /// holes in the cylinder (whole), looking this far across the axis: half the matcher's
    /// correlation window (a window straddling the edge by more cannot leave the pixel
    /// undecided). 0 counts the readings only (the paper).
    pub undecided_reach_px: u32,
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
            min_elongation: 1.8,
            undecided_reach_px: 4,
        }
    }
}

/// Settings of the image-edge estimator (§IV-B). Gradient thresholds refer to the 8-bit
/// colour channels of the sphere's window; lengths that grow with the cylinder's image are
/// fractions of the strip the sphere cuts (`2 sqrt(R^2 - r^2)` seen at the sphere's depth), so
/// one setting serves every distance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EdgeConfig {
    /// Canny hysteresis thresholds on the L2 Sobel gradient magnitude of the colour channel with
    /// the largest gradient (8-bit levels per pixel times the Sobel gain, 8 for a 3x3 aperture):
    /// below `low` never an edge, above `high` always. The colour noise (2-3 levels) gives
    /// about 10; the outline of a pipe against a wall of similar brightness about 60-150.
    pub canny_low: f64,
    /// The upper hysteresis threshold, as `canny_low`.
    pub canny_high: f64,
    /// Sobel aperture of the Canny detector (3, 5 or 7).
    pub canny_aperture: i32,
    /// Canny edgels whose colour gradient is more than this from the normal of the ellipse's
    /// long axis are dropped before the Hough transform: they cannot lie on an outline parallel
    /// to it (degrees; weak edges in 2-3 levels of noise scatter by about 10).
    pub edgel_max_angle_deg: f64,
    /// Probabilistic Hough (HoughLinesP) accumulator resolution: distance in pixels, angle in
    /// degrees.
    pub hough_rho_px: f64,
    /// The accumulator's angle resolution, degrees.
    pub hough_theta_deg: f64,
    /// Votes a Hough line needs, as a fraction of the expected strip length in pixels.
    pub hough_votes_fraction: f64,
    /// Shortest Hough segment kept, as a fraction of the expected strip length.
    pub min_segment_fraction: f64,
    /// Largest gap bridged within one Hough segment, pixels.
    pub max_gap_px: f64,
    /// A segment (and the final pair of lines) may deviate this much from the long axis of
    /// the ellipse of the sphere's pixels, degrees.
    pub max_angle_deg: f64,
    /// Segments whose line passes farther than the expected silhouette half-width plus this
    /// margin from the cylinder centre point are rejected, pixels (the point count's radius
    /// error and the operator's click error are both a pixel or two).
    pub distance_margin_px: f64,
    /// Segments nearer to the centre point than this fraction of the expected half-width are
    /// rejected: they are texture, print or the specular highlight on the cylinder, not its
    /// outline.
    pub min_distance_fraction: f64,
    /// An edgel lies on a line when it is at most this far from it, pixels.
    pub edgel_distance_px: f64,
    /// The two outlines' separation must lie within this fraction of the expected width (from
    /// the point count) of it.
    pub max_width_error_fraction: f64,
    /// Pairs of outlines with at least this fraction of the most edgels are equally plausible;
    /// of them the pair whose separation is nearest the expected width wins (a shaded cylinder
    /// has edges inside its outline as long as the outline).
    pub edgel_tie_fraction: f64,
    /// The best line of a side needs at least this many edgels, as a fraction of the expected
    /// strip length.
    pub min_edgels_fraction: f64,
    /// Sub-pixel refinement: the gradient maximum is searched this far either side of each of
    /// the chosen line's Canny edgels along the line's normal, pixels.
    pub refine_search_px: f64,
    /// The colour camera's encoding gamma: levels are linearised by `(g / 255)^gamma` before
    /// the gradient maximum is located (an edge blurred in linear light is symmetric only
    /// there). 1 for a linear camera.
    pub color_gamma: f64,
}

impl Default for EdgeConfig {
    fn default() -> Self {
        EdgeConfig {
            canny_low: 20.0,
            canny_high: 50.0,
            canny_aperture: 3,
            edgel_max_angle_deg: 30.0,
            hough_rho_px: 1.0,
            hough_theta_deg: 1.0,
            hough_votes_fraction: 0.2,
            min_segment_fraction: 0.25,
            max_gap_px: 3.0,
            max_angle_deg: 6.0,
            distance_margin_px: 3.0,
            min_distance_fraction: 0.5,
            edgel_distance_px: 1.0,
            max_width_error_fraction: 0.2,
            edgel_tie_fraction: 0.75,
            min_edgels_fraction: 0.25,
            refine_search_px: 1.0,
            color_gamma: 2.2,
        }
    }
}

/// Settings of the fusion over the frames of one approach (§IV-C, eq. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FusionConfig {
    /// Frames fused into one estimate (the paper: 5).
    pub window_frames: usize,
    /// A frame whose sphere holds fewer points than this fraction of the window's median
    /// count is a failed point-count measurement (the depth failed), not a thin cylinder.
    pub min_points_fraction_of_median: f64,
    /// Each method's standard deviation is taken as at least this much in eq. 3, metres, so
    /// that a method with one valid frame (std 0) or identical frames does not take all the
    /// weight: about the spread each method shows on a good window.
    pub point_std_floor_m: f64,
    /// The edge method's floor, as `point_std_floor_m`, metres.
    pub edge_std_floor_m: f64,
    /// The edge estimate's standard deviation is also at least this many pixels at the axis's
    /// range (`edge_std_floor_px * range / fx`, from each frame's `FrameDiameters::edge_pixel_m`): the frames of one approach share the same
    /// pixel phase and the same neighbouring edges, so their spread misses the error of
    /// locating an outline pair, which is fixed in pixels and so grows with distance.
    pub edge_std_floor_px: f64,
    /// The point count's standard deviation is also at least this many pixels of width at the
    /// sphere's range where the calibration measured no [`crate::PlacementScatter`] (0: no
    /// floor, the default). A structured-light sensor shows a still scene the same outline in
    /// every frame, so the frames of one approach share its error; `rung calibrate` measures it.
    pub point_std_floor_px: f64,
}

impl Default for FusionConfig {
    fn default() -> Self {
        FusionConfig {
            window_frames: 5,
            min_points_fraction_of_median: 0.5,
            point_std_floor_m: 0.0003,
            edge_std_floor_m: 0.0003,
            edge_std_floor_px: 0.5,
            point_std_floor_px: 0.0,
        }
    }
}

/// All estimator settings, as `config/estimator.toml` holds them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorConfig {
    /// The point count in the sphere.
    pub point_count: PointCountConfig,
    /// The depth sensor's projector geometry (datasheet values), for the projector's shadow.
    pub projector: crate::ProjectorGeometry,
    /// The sensor's losses the intrinsics-only model accounts for.
    pub intrinsics: crate::SensorLosses,
    /// The image-edge estimator.
    pub edge: EdgeConfig,
    /// The fusion of the two methods over a window of frames.
    pub fusion: FusionConfig,
}

impl EstimatorConfig {
    /// The count-to-diameter model of the camera alone (no calibration): eq. 1-2 over the
    /// visible surface with this config's sphere and sensor losses.
    ///
    /// ```
    /// let config = rung_cylinder::EstimatorConfig::default();
    /// assert_eq!(config.intrinsics_model().name(), rung_cylinder::DiameterModel::Intrinsics(
    ///     rung_cylinder::IntrinsicsModel { sphere_radius_m: 0.08, losses: config.intrinsics }).name());
    /// ```
    pub fn intrinsics_model(&self) -> crate::DiameterModel {
        crate::DiameterModel::Intrinsics(crate::IntrinsicsModel {
            sphere_radius_m: 0.5 * self.point_count.sphere_diameter_m,
            losses: self.intrinsics,
        })
    }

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
            return Err(config_error(format!(
                "sphere_diameter_m is {}; give a diameter in metres such as 0.16",
                p.sphere_diameter_m
            )));
        }
        let valid = p.foreground_band_m > 0.0 && p.max_inclination_deg > 0.0 && p.max_inclination_deg < 90.0;
        if !valid {
            return Err(config_error(
                "foreground_band_m must be positive and max_inclination_deg within (0, 90)".into(),
            ));
        }
        let l = &config.intrinsics;
        let uncertainties =
            [l.depth_noise_at_1m_uncertainty_m, l.grazing_cutoff_uncertainty_deg, l.silhouette_loss_uncertainty_px];
        if !(l.depth_noise_at_1m_m >= 0.0
            && l.silhouette_loss_px.abs() < 10.0
            && l.grazing_cutoff_deg > 0.0
            && l.grazing_cutoff_deg <= 90.0
            && uncertainties.iter().all(|u| *u >= 0.0 && u.is_finite()))
        {
            return Err(config_error("[intrinsics] needs depth_noise_at_1m_m >= 0, silhouette_loss_px within +-10, grazing_cutoff_deg in (0, 90] and uncertainties >= 0".into()));
        }
        let g = &config.projector;
        if !(g.baseline_m > 0.0
            && g.baseline_m < 1.0
            && g.correlation_window_px >= 1.0
            && g.correlation_window_px <= 64.0)
        {
            return Err(config_error(format!(
                "[projector] baseline_m is {} and correlation_window_px {}; give the sensor's baseline in metres (0.075 for an Xtion) and its matcher's window in pixels (9)",
                g.baseline_m, g.correlation_window_px
            )));
        }
        config.edge.validate().map_err(|m| config_error(format!("[edge] {m}")))?;
        config.fusion.validate().map_err(|m| config_error(format!("[fusion] {m}")))?;
        Ok(config)
    }
}

impl EdgeConfig {
    /// `Err` with a one-line message when a setting is out of its range.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("canny_low", self.canny_low),
            ("hough_rho_px", self.hough_rho_px),
            ("hough_theta_deg", self.hough_theta_deg),
            ("edgel_distance_px", self.edgel_distance_px),
            ("refine_search_px", self.refine_search_px),
            ("color_gamma", self.color_gamma),
        ];
        if let Some((name, value)) = positive.iter().find(|(_, v)| !(*v > 0.0 && v.is_finite())) {
            return Err(format!("{name} is {value}; it must be positive"));
        }
        let fractions = [
            ("hough_votes_fraction", self.hough_votes_fraction),
            ("min_segment_fraction", self.min_segment_fraction),
            ("min_distance_fraction", self.min_distance_fraction),
            ("min_edgels_fraction", self.min_edgels_fraction),
            ("edgel_tie_fraction", self.edgel_tie_fraction),
            ("max_width_error_fraction", self.max_width_error_fraction),
        ];
        if let Some((name, value)) = fractions.iter().find(|(_, v)| !(*v >= 0.0 && *v <= 1.0)) {
            return Err(format!("{name} is {value}; give a fraction within [0, 1]"));
        }
        if self.canny_high < self.canny_low {
            return Err(format!("canny_high ({}) is below canny_low ({})", self.canny_high, self.canny_low));
        }
        if ![3, 5, 7].contains(&self.canny_aperture) {
            return Err(format!("canny_aperture is {}; OpenCV accepts 3, 5 or 7", self.canny_aperture));
        }
        if !(self.edgel_max_angle_deg > self.max_angle_deg && self.edgel_max_angle_deg <= 90.0) {
            return Err(format!(
                "edgel_max_angle_deg is {}; give an angle above max_angle_deg, at most 90",
                self.edgel_max_angle_deg
            ));
        }
        let valid = self.max_angle_deg > 0.0
            && self.max_angle_deg < 45.0
            && self.distance_margin_px >= 0.0
            && self.max_gap_px >= 0.0;
        if !valid {
            return Err("max_angle_deg must lie within (0, 45), distance_margin_px and max_gap_px must be >= 0".into());
        }
        Ok(())
    }
}

impl FusionConfig {
    /// `Err` with a one-line message when a setting is out of its range.
    pub fn validate(&self) -> Result<(), String> {
        if self.window_frames == 0 {
            return Err("window_frames is 0; fuse at least 1 frame (the paper: 5)".into());
        }
        if !(self.min_points_fraction_of_median >= 0.0 && self.min_points_fraction_of_median <= 1.0) {
            return Err(format!(
                "min_points_fraction_of_median is {}; give a fraction within [0, 1]",
                self.min_points_fraction_of_median
            ));
        }
        if self.edge_std_floor_px.is_nan() || self.edge_std_floor_px < 0.0 {
            return Err("edge_std_floor_px must be zero or positive (pixels)".into());
        }
        if self.point_std_floor_px.is_nan() || self.point_std_floor_px < 0.0 {
            return Err("point_std_floor_px must be zero or positive (pixels)".into());
        }
        if !(self.point_std_floor_m > 0.0 && self.edge_std_floor_m > 0.0) {
            return Err("point_std_floor_m and edge_std_floor_m must be positive (metres), or a method with one frame takes all the weight".into());
        }
        Ok(())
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
    fn the_shipped_file_holds_the_defaults_of_edge_and_fusion() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/estimator.toml");
        let config = EstimatorConfig::load(&path).unwrap();
        assert_eq!((config.edge, config.fusion), (EdgeConfig::default(), FusionConfig::default()));
        let bad = EdgeConfig { canny_high: 10.0, ..Default::default() }.validate().unwrap_err();
        assert!(bad.contains("canny_high (10) is below canny_low (20)"), "{bad}");
        let bad = FusionConfig { point_std_floor_m: 0.0, ..Default::default() }.validate().unwrap_err();
        assert!(bad.contains("point_std_floor_m"), "{bad}");
    }

    #[test]
    fn bad_config_files_name_the_file() {
        let dir = std::env::temp_dir().join(format!("rung-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("estimator.toml");
        for (text, needle) in [
            ("[point_count]\nsphere_diameter = 0.2\n", "unknown field"),
            ("[point_count]\nsphere_diameter_m = 160\n", "0.16"),
            ("[point_count\n", "estimator.toml"),
            ("[projector]\nbaseline_m = 75\n", "0.075"),
            ("[projector]\nside = \"up\"\n", "up"),
            ("[intrinsics]\nsilhouette_loss_uncertainty_px = -1\n", "uncertainties >= 0"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = EstimatorConfig::load(&path).unwrap_err().to_string();
            assert!(e.contains("estimator.toml") && e.contains(needle) && !e.contains('\n'), "{e}");
        }
        let e = EstimatorConfig::load(&dir.join("none.toml")).unwrap_err().to_string();
        assert!(e.contains("none.toml"), "{e}");
    }
}
