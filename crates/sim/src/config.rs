//! The sensor's parameters, read from `config/sensor.toml`; [`SensorConfig::default`] holds the
//! file's values.

use std::path::Path;

use rung_rgbd::CameraModel;
use serde::{Deserialize, Serialize};

use crate::SimError;

/// Every parameter of the simulated Xtion-like RGB-D sensor.
///
/// ```
/// let config = rung_sim::SensorConfig::from_toml_str("[depth]\ndisparity_noise_px = 0.1\n", "inline").unwrap();
/// assert_eq!(config.depth.disparity_noise_px, 0.1);
/// assert_eq!(config.depth.baseline_m, 0.075); // the rest keeps its default
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// The camera's image size and intrinsics.
    pub camera: CameraConfig,
    /// The depth image: its model, noise, losses and range.
    pub depth: DepthConfig,
    /// The structured-light sensor built from its principle (`depth.model = "speckle"`).
    pub speckle: SpeckleConfig,
    /// The colour image: its sampling, blur, gain and noise.
    pub color: ColorConfig,
}

/// How depth is made from the traced scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DepthModel {
    /// The sensor's effects drawn from parameters (`[depth]`): shadows from the projector's
    /// visibility test, disparity noise, edge and grazing dropouts by their probabilities.
    #[default]
    Parametric,
    /// The sensor's principle (`[speckle]`): the projector's dot pattern cast onto the scene,
    /// the infrared image rendered with its falloff, reflectance and noise, and the disparity
    /// found by block correlation against the reference pattern; every effect arises from that.
    Speckle,
}

impl DepthModel {
    /// The name used in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DepthModel::Parametric => "parametric",
            DepthModel::Speckle => "speckle",
        }
    }
}

impl std::fmt::Display for DepthModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for DepthModel {
    type Err = SimError;

    /// ```
    /// use rung_sim::DepthModel;
    /// assert_eq!("speckle".parse::<DepthModel>().unwrap(), DepthModel::Speckle);
    /// assert!("kinect".parse::<DepthModel>().unwrap_err().to_string().contains("parametric or speckle"));
    /// ```
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "parametric" => Ok(DepthModel::Parametric),
            "speckle" => Ok(DepthModel::Speckle),
            _ => Err(SimError::UnknownDepthModel { name: s.to_string() }),
        }
    }
}

/// The structured-light sensor from its principle: the projector's pseudo-random dot pattern,
/// the infrared camera's exposure and noise, and the correlation matcher with its checks
/// (see `config/sensor.toml`, `[speckle]`, for the sources of the values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpeckleConfig {
    /// Dots of the projected pattern per projector pixel (at the camera's resolution).
    pub dots_per_px2: f64,
    /// Standard deviation of a dot's image (projector optics and camera lens), pixels; the
    /// camera's pixel integrates it over its own square footprint on top.
    pub dot_sigma_px: f64,
    /// Dots' brightness is uniform in `[1 - spread, 1]` (the diffractive element's unevenness).
    pub dot_brightness_spread: f64,
    /// Seed of the pattern: one fixed pattern per sensor, as the projector's optics are fixed.
    pub pattern_seed: u64,
    /// Electrons the camera collects from one full-brightness dot (over all the pixels its
    /// image covers) on a white Lambertian surface facing the projector 1 m away; it falls off
    /// as `cos(incidence) / r^2`.
    pub dot_electrons_at_1m: f64,
    /// Electrons from ambient infrared (through the band-pass filter) on a white surface.
    pub ambient_electrons: f64,
    /// Read noise of a pixel, electrons (standard deviation).
    pub read_noise_electrons: f64,
    /// Relative standard deviation of the laser speckle on the received light, fresh each frame.
    pub speckle_contrast: f64,
    /// A pixel saturates at this many electrons.
    pub full_well_electrons: f64,
    /// The analogue-to-digital converter's bits over the full well.
    pub adc_bits: u32,
    /// Side of the square correlation window, pixels (odd).
    pub window_px: u32,
    /// Side of the square window of the local contrast normalisation that precedes the
    /// correlation (odd): each pixel less its window's mean, over its window's contrast.
    pub normalization_window_px: u32,
    /// The best zero-mean normalised cross-correlation must reach this, else no reading.
    pub min_correlation: f64,
    /// The best correlation away from the peak (more than a pixel from it) must stay below
    /// this fraction of the peak's, else the match is ambiguous and there is no reading.
    pub uniqueness_ratio: f64,
    /// Matching the reference back to the image (right to left) must land within this many
    /// pixels of the disparity found, else no reading (occlusions, mixed windows).
    pub max_left_right_px: f64,
    /// The window's signal (its variance above the expected noise) must exceed the noise by this
    /// ratio of standard deviations, else there is no pattern to match (shadow, dark surface).
    pub min_snr: f64,
    /// Sub-rays per axis over a pixel where primitives meet, for its infrared value.
    pub edge_samples_per_axis: u32,
}

impl Default for SpeckleConfig {
    fn default() -> Self {
        SpeckleConfig {
            dots_per_px2: 0.11,
            dot_sigma_px: 0.6,
            dot_brightness_spread: 0.5,
            pattern_seed: 1,
            dot_electrons_at_1m: 20000.0,
            ambient_electrons: 30.0,
            read_noise_electrons: 8.0,
            speckle_contrast: 0.2,
            full_well_electrons: 20000.0,
            adc_bits: 10,
            window_px: 9,
            normalization_window_px: 5,
            min_correlation: 0.5,
            uniqueness_ratio: 0.9,
            max_left_right_px: 1.0,
            min_snr: 1.0,
            edge_samples_per_axis: 4,
        }
    }
}

/// The pinhole camera shared by depth and colour (depth is registered to colour).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Image width (pixels).
    pub width_px: u32,
    /// Image height (pixels).
    pub height_px: u32,
    /// Focal length along x (pixels).
    pub fx_px: f64,
    /// Focal length along y (pixels).
    pub fy_px: f64,
    /// Principal point's column (pixels, 0 at the first pixel's centre).
    pub cx_px: f64,
    /// Principal point's row (pixels).
    pub cy_px: f64,
}

/// Which side of the camera the projector sits on, along the optical frame's x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProjectorSide {
    /// At `+baseline_m` along x (the camera's right); shadows fall left of near objects.
    Right,
    /// At `-baseline_m` along x; shadows fall right of near objects.
    Left,
}

impl ProjectorSide {
    /// `+1.0` for [`ProjectorSide::Right`], `-1.0` for [`ProjectorSide::Left`].
    pub fn sign(self) -> f64 {
        match self {
            ProjectorSide::Right => 1.0,
            ProjectorSide::Left => -1.0,
        }
    }
}

/// The structured-light depth model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthConfig {
    /// Which depth model turns the traced scene into depth: `parametric` or `speckle`.
    pub model: DepthModel,
    /// Projector-camera baseline; disparity = fx * baseline / z.
    pub baseline_m: f64,
    /// Which side of the camera the projector sits on, as the image is viewed.
    pub projector_side: ProjectorSide,
    /// Disparity resolution (the Xtion resolves 1/8 px).
    pub disparity_step_px: f64,
    /// Standard deviation of the disparity noise, per pixel and frame.
    pub disparity_noise_px: f64,
    /// Gaussian smoothing (standard deviation) of the white disparity noise field; the smoothed
    /// field is renormalised to `disparity_noise_px`. 0 gives white noise.
    pub noise_correlation_px: f64,
    /// Nearer than this: no reading.
    pub min_range_m: f64,
    /// Farther than this: no reading.
    pub max_range_m: f64,
    /// Probability that any pixel has no reading.
    pub dropout_probability: f64,
    /// Incidence angle (ray to surface normal) above which readings start to drop out.
    pub grazing_dropout_start_deg: f64,
    /// Dropout probability rises as `((angle - start) / (90 - start))^exponent`.
    pub grazing_dropout_exponent: f64,
    /// Depth gap inside a pixel's footprint that makes it a depth-edge pixel.
    pub edge_jump_m: f64,
    /// Side of the square window around a pixel that is sampled at depth edges (1 = the pixel's
    /// own footprint; more models the correlation window bleeding across the edge), at most 2.
    pub edge_window_px: f64,
    /// Sub-rays per axis over the window of a depth-edge pixel.
    pub edge_samples_per_axis: u32,
    /// Probability that a depth-edge pixel has no reading.
    pub edge_dropout_probability: f64,
    /// Probability that a depth-edge pixel reads the coverage-weighted mean of its samples (a
    /// mixed pixel between foreground and background). Otherwise it reads the foreground with a
    /// probability equal to the foreground's share of the window, else the background.
    pub edge_mixed_probability: f64,
    /// In a frame whose depth fails (the projector's pattern not decoded, `rung simulate
    /// --depth-failure-every`), the share of pixels that still read: stray speckle.
    pub failed_frame_survival_fraction: f64,
    /// The projector's light returned (albedo x cos(incidence) / range^2 plus sheen, against a
    /// white matte wall facing the sensor at 1 m) at which half the pixels still read: below
    /// it the dots sink into the noise (dark, far or oblique surfaces). 0: never.
    pub dark_return_half: f64,
    /// The returned light at which half the pixels read no more: above it the pattern is washed
    /// out by saturation (a mirror highlight). 0: never.
    pub saturated_return_half: f64,
    /// How sharply both happen: a pixel reads with probability `1 / (1 + (half / ret)^k)`
    /// (dark) and `1 / (1 + (ret / half)^k)` (saturated).
    pub return_steepness: f64,
}

/// The colour camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColorConfig {
    /// Standard deviation of the additive sensor noise, in 8-bit levels.
    pub noise_std_levels: f64,
    /// Standard deviation of the Gaussian blur (the Xtion's colour is soft); 0 = none.
    pub blur_sigma_px: f64,
    /// Sub-rays per axis over a pixel where primitives meet (anti-aliased silhouettes).
    pub samples_per_axis: u32,
    /// Encoding gamma from linear radiance to 8-bit values.
    pub gamma: f64,
    /// Exposure: linear radiance is multiplied by this before encoding (auto-exposure brightens
    /// a dim scene). The sensor noise is amplified with it: the noise is
    /// `noise_std_levels * exposure_gain`, so a dim scene shown as bright has more relative noise.
    pub exposure_gain: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig { width_px: 640, height_px: 480, fx_px: 570.3, fy_px: 570.3, cx_px: 319.5, cy_px: 239.5 }
    }
}

impl Default for DepthConfig {
    fn default() -> Self {
        DepthConfig {
            model: DepthModel::Parametric,
            baseline_m: 0.075,
            projector_side: ProjectorSide::Right,
            disparity_step_px: 0.125,
            disparity_noise_px: 0.27,
            noise_correlation_px: 1.5,
            min_range_m: 0.5,
            max_range_m: 3.5,
            dropout_probability: 0.002,
            grazing_dropout_start_deg: 60.0,
            grazing_dropout_exponent: 2.0,
            edge_jump_m: 0.02,
            edge_window_px: 1.5,
            edge_samples_per_axis: 3,
            edge_dropout_probability: 0.25,
            edge_mixed_probability: 0.1,
            failed_frame_survival_fraction: 0.003,
            dark_return_half: 0.008,
            saturated_return_half: 50.0,
            return_steepness: 9.0,
        }
    }
}

impl Default for ColorConfig {
    fn default() -> Self {
        ColorConfig { noise_std_levels: 2.0, blur_sigma_px: 0.7, samples_per_axis: 2, gamma: 2.2, exposure_gain: 1.0 }
    }
}

impl SensorConfig {
    /// Reads and checks a sensor TOML file; missing fields keep their defaults.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text =
            std::fs::read_to_string(path).map_err(|error| SimError::ConfigIo { path: path.to_path_buf(), error })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and checks sensor TOML text; `source_name` names the input in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, SimError> {
        let config: SensorConfig = toml::from_str(text).map_err(|e| SimError::ConfigSyntax {
            source_name: source_name.to_string(),
            message: e.message().replace('\n', " "),
        })?;
        config.validate(source_name)?;
        Ok(config)
    }

    /// The camera model (no lens distortion: the simulated images are rectified).
    pub fn camera_model(&self) -> CameraModel {
        let c = &self.camera;
        let mut model = CameraModel::pinhole(c.width_px, c.height_px, c.fx_px, c.fy_px, c.cx_px, c.cy_px);
        model.name = "xtion_sim".into();
        model
    }

    /// The depth step (one disparity step) at depth `z_m`: `z^2 * step / (fx * baseline)`.
    ///
    /// ```
    /// let step = rung_sim::SensorConfig::default().depth_step_m(1.0);
    /// assert!((step - 0.125 / (570.3 * 0.075)).abs() < 1e-12);
    /// ```
    pub fn depth_step_m(&self, z_m: f64) -> f64 {
        z_m * z_m * self.depth.disparity_step_px / (self.camera.fx_px * self.depth.baseline_m)
    }

    /// The depth noise one standard deviation of disparity noise makes at depth `z_m`.
    pub fn depth_noise_m(&self, z_m: f64) -> f64 {
        z_m * z_m * self.depth.disparity_noise_px / (self.camera.fx_px * self.depth.baseline_m)
    }

    /// Checks every value's range; `source_name` names the input in errors.
    pub fn validate(&self, source_name: &str) -> Result<(), SimError> {
        let fail = |field: &str, value: String, expected: &str| {
            Err(SimError::ConfigValue {
                source_name: source_name.to_string(),
                field: field.to_string(),
                value,
                expected: expected.to_string(),
            })
        };
        let c = &self.camera;
        for (field, value) in [("camera.width_px", c.width_px), ("camera.height_px", c.height_px)] {
            if value == 0 || value > 8192 {
                return fail(field, value.to_string(), "give an image size between 1 and 8192 pixels");
            }
        }
        for (field, value) in [("camera.fx_px", c.fx_px), ("camera.fy_px", c.fy_px)] {
            if !(value.is_finite() && value > 0.0) {
                return fail(field, value.to_string(), "give a positive focal length in pixels");
            }
        }
        for (field, value) in [("camera.cx_px", c.cx_px), ("camera.cy_px", c.cy_px)] {
            if !value.is_finite() {
                return fail(field, value.to_string(), "give the principal point in pixels");
            }
        }
        let d = &self.depth;
        let positive = [
            ("depth.baseline_m", d.baseline_m),
            ("depth.disparity_step_px", d.disparity_step_px),
            ("depth.min_range_m", d.min_range_m),
            ("depth.edge_jump_m", d.edge_jump_m),
            ("depth.grazing_dropout_exponent", d.grazing_dropout_exponent),
            ("color.gamma", self.color.gamma),
            ("color.exposure_gain", self.color.exposure_gain),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return fail(field, value.to_string(), "give a positive number");
            }
        }
        let non_negative = [
            ("depth.dark_return_half", d.dark_return_half, 1.0),
            ("depth.saturated_return_half", d.saturated_return_half, 1e6),
            ("depth.return_steepness", d.return_steepness, 100.0),
            ("depth.disparity_noise_px", d.disparity_noise_px, 5.0),
            ("depth.noise_correlation_px", d.noise_correlation_px, 10.0),
            ("color.noise_std_levels", self.color.noise_std_levels, 100.0),
            ("color.blur_sigma_px", self.color.blur_sigma_px, 5.0),
        ];
        for (field, value, max) in non_negative {
            if !(value.is_finite() && (0.0..=max).contains(&value)) {
                return fail(field, value.to_string(), &format!("give a number between 0 and {max}"));
            }
        }
        if !(d.max_range_m.is_finite() && d.max_range_m > d.min_range_m) {
            return fail("depth.max_range_m", d.max_range_m.to_string(), "give a range larger than depth.min_range_m");
        }
        let probabilities = [
            ("depth.dropout_probability", d.dropout_probability),
            ("depth.edge_dropout_probability", d.edge_dropout_probability),
            ("depth.edge_mixed_probability", d.edge_mixed_probability),
            ("depth.failed_frame_survival_fraction", d.failed_frame_survival_fraction),
        ];
        for (field, value) in probabilities {
            if !(0.0..=1.0).contains(&value) {
                return fail(field, value.to_string(), "give a probability between 0 and 1");
            }
        }
        if d.edge_dropout_probability + d.edge_mixed_probability > 1.0 {
            return fail(
                "depth.edge_dropout_probability + depth.edge_mixed_probability",
                (d.edge_dropout_probability + d.edge_mixed_probability).to_string(),
                "keep their sum at most 1",
            );
        }
        if !(0.0..90.0).contains(&d.grazing_dropout_start_deg) {
            return fail(
                "depth.grazing_dropout_start_deg",
                d.grazing_dropout_start_deg.to_string(),
                "give an angle in [0, 90) degrees",
            );
        }
        if !(d.edge_window_px > 0.0 && d.edge_window_px <= 2.0) {
            return fail("depth.edge_window_px", d.edge_window_px.to_string(), "give a window in (0, 2] pixels");
        }
        self.speckle.validate(source_name)?;
        for (field, value) in [
            ("depth.edge_samples_per_axis", d.edge_samples_per_axis),
            ("speckle.edge_samples_per_axis", self.speckle.edge_samples_per_axis),
            ("color.samples_per_axis", self.color.samples_per_axis),
        ] {
            if !(1..=8).contains(&value) {
                return fail(field, value.to_string(), "give between 1 and 8 samples per axis");
            }
        }
        Ok(())
    }
}

impl SpeckleConfig {
    /// Checks every value's range; `source_name` names the input in errors.
    fn validate(&self, source_name: &str) -> Result<(), SimError> {
        let fail = |field: &str, value: String, expected: &str| {
            Err(SimError::ConfigValue {
                source_name: source_name.to_string(),
                field: format!("speckle.{field}"),
                value,
                expected: expected.to_string(),
            })
        };
        let ranges = [
            ("dots_per_px2", self.dots_per_px2, 0.01, 0.5),
            ("dot_sigma_px", self.dot_sigma_px, 0.2, 3.0),
            ("dot_brightness_spread", self.dot_brightness_spread, 0.0, 1.0),
            ("dot_electrons_at_1m", self.dot_electrons_at_1m, 1.0, 1e8),
            ("ambient_electrons", self.ambient_electrons, 0.0, 1e7),
            ("read_noise_electrons", self.read_noise_electrons, 0.0, 1e4),
            ("speckle_contrast", self.speckle_contrast, 0.0, 1.0),
            ("full_well_electrons", self.full_well_electrons, 10.0, 1e8),
            ("min_correlation", self.min_correlation, 0.0, 1.0),
            ("uniqueness_ratio", self.uniqueness_ratio, 0.0, 1.0),
            ("max_left_right_px", self.max_left_right_px, 0.0, 10.0),
            ("min_snr", self.min_snr, 0.0, 100.0),
        ];
        for (field, value, lo, hi) in ranges {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return fail(field, value.to_string(), &format!("give a number between {lo} and {hi}"));
            }
        }
        if !(1..=16).contains(&self.adc_bits) {
            return fail("adc_bits", self.adc_bits.to_string(), "give between 1 and 16 bits");
        }
        for (field, value) in [("window_px", self.window_px), ("normalization_window_px", self.normalization_window_px)]
        {
            if !(3..=21).contains(&value) || value % 2 == 0 {
                return fail(field, value.to_string(), "give an odd window between 3 and 21 pixels");
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = include_str!("../../../config/sensor.toml");

    #[test]
    fn the_file_holds_the_defaults() {
        let config = SensorConfig::from_toml_str(FILE, "config/sensor.toml").unwrap();
        assert_eq!(config, SensorConfig::default());
    }

    #[test]
    fn bad_values_name_the_file_and_field() {
        let e = SensorConfig::from_toml_str("[depth]\ndropout_probability = 1.5\n", "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("s.toml") && e.contains("depth.dropout_probability is 1.5") && e.contains("between 0 and 1"),
            "{e}"
        );
        let e = SensorConfig::from_toml_str("[depth]\nbaseline = 0.07\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("baseline"), "{e}");
        assert!(!e.contains('\n'), "{e}");
        let e = SensorConfig::from_toml_str("[depth]\nmin_range_m = 4.0\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("depth.max_range_m"), "{e}");
        let e = SensorConfig::from_toml_str("[depth]\nprojector_side = \"up\"\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("up"), "{e}");
        let e = SensorConfig::load(Path::new("/nonexistent/sensor.toml")).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/sensor.toml"), "{e}");
        let e = SensorConfig::from_toml_str("[depth]\nmodel = \"tof\"\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("tof") && !e.contains('\n'), "{e}");
        let e = SensorConfig::from_toml_str("[speckle]\nwindow_px = 8\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("speckle.window_px is 8") && e.contains("odd"), "{e}");
        let e = SensorConfig::from_toml_str("[speckle]\nmin_correlation = 1.5\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("speckle.min_correlation is 1.5"), "{e}");
        let e = SensorConfig::from_toml_str("[speckle]\nwindow = 9\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("window"), "{e}");
        let c = SensorConfig::from_toml_str("[depth]\nmodel = \"speckle\"\n", "s.toml").unwrap();
        assert_eq!(c.depth.model, DepthModel::Speckle);
    }

    #[test]
    fn steps_and_noise_grow_with_z_squared() {
        let c = SensorConfig::default();
        assert!((c.depth_step_m(1.6) / c.depth_step_m(0.8) - 4.0).abs() < 1e-12);
        // 1/8 px at 0.8 m with f = 570.3 px and b = 75 mm: 1.87 mm.
        assert!((c.depth_step_m(0.8) - 0.001870).abs() < 2e-6);
    }
}
