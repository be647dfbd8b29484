//! The structured-light depth sensor built from its principle (`depth.model = "speckle"`).
//!
//! The projector, `baseline_m` from the camera along its x axis (`projector_side`), casts a
//! fixed pseudo-random dot pattern ([`pattern`]). Tracing puts, for every pixel, the pattern's
//! light that reaches the camera from the surface it sees: the dot under the point's projector
//! coordinates, the projector's irradiance there (`cos / r^2` from the projector, zero in its
//! shadow) and the surface's reflectance (the material's albedo, the mean of its colour
//! channels, with its sheen), and the ambient infrared; where surfaces meet, averaged over
//! sub-rays of the pixel. Each frame the camera exposes that light with speckle, shot and read
//! noise ([`infrared`]), and the matcher finds the disparity by block correlation against the
//! reference pattern ([`correlation`]). Occlusion shadows, edge fattening, holes on dark or
//! grazing surfaces, and the noise and its growth with distance all follow from the geometry
//! and the exposure; nothing is drawn from a probability of its own.

mod correlation;
mod infrared;
mod pattern;

use std::sync::{Arc, Mutex};

use rung_rgbd::DepthImage;

use crate::config::SensorConfig;
use correlation::{MatchSettings, Matcher};
pub(crate) use pattern::DotPattern;

/// The sensor's fixed parts: the projector's pattern and the matcher with its reference.
pub(crate) struct Projector {
    pub(crate) pattern: DotPattern,
    matcher: Matcher,
}

impl std::fmt::Debug for Projector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Projector")
    }
}

/// The integer disparities the matcher searches: those of depths from `max_range_m` to
/// `min_range_m`, with a pixel to spare at each end (a peak at an end is not refined).
fn disparity_range(sensor: &SensorConfig) -> (i64, i64) {
    let fb = sensor.camera.fx_px * sensor.depth.baseline_m;
    let d_min = (fb / sensor.depth.max_range_m).floor() as i64 - 1;
    let d_max = (fb / sensor.depth.min_range_m).ceil() as i64 + 1;
    (d_min.max(1), d_max.max(d_min.max(1) + 2))
}

impl Projector {
    fn new(sensor: &SensorConfig) -> Self {
        let s = &sensor.speckle;
        let (width, height) = (sensor.camera.width_px as usize, sensor.camera.height_px as usize);
        let side = sensor.depth.projector_side.sign() as i64;
        let (d_min, d_max) = disparity_range(sensor);
        let radius = (s.window_px / 2) as usize;
        // Every projector column a point the camera sees within range can fall on, and more.
        let reach = (d_max + radius as i64 + 4) as f64;
        let x_range = if side > 0 { (-reach, width as f64 + 4.0) } else { (-4.0, width as f64 + reach) };
        let pattern = DotPattern::new(s, x_range, (-4.0, height as f64 + 4.0));
        let (read_variance, speckle_variance) = infrared::noise_model(s);
        let settings = MatchSettings {
            radius,
            normalization_radius: (s.normalization_window_px / 2) as usize,
            min_correlation: s.min_correlation as f32,
            uniqueness_ratio: s.uniqueness_ratio as f32,
            max_left_right_px: s.max_left_right_px as f32,
            min_snr: s.min_snr as f32,
            read_variance,
            speckle_variance,
            disparity_step_px: sensor.depth.disparity_step_px as f32,
        };
        let matcher = Matcher::new(&pattern, width, height, side, (d_min, d_max), settings);
        Projector { pattern, matcher }
    }

    /// The projector of `sensor`, built once per distinct configuration (the pattern and the
    /// reference take tens of milliseconds) and shared.
    pub(crate) fn of(sensor: &SensorConfig) -> Arc<Projector> {
        static CACHE: Mutex<Vec<(String, Arc<Projector>)>> = Mutex::new(Vec::new());
        let key = format!("{:?} {:?} {:?}", sensor.camera, sensor.speckle, sensor.depth);
        let mut cache = CACHE.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, p)) = cache.iter().find(|(k, _)| *k == key) {
            return p.clone();
        }
        let projector = Arc::new(Projector::new(sensor));
        if cache.len() >= 4 {
            cache.remove(0);
        }
        cache.push((key, projector.clone()));
        projector
    }
}

/// The traced infrared light of a scene, noise-free, electrons per pixel.
#[derive(Debug, Clone)]
pub(crate) struct InfraredTrace {
    pub(crate) projector: Arc<Projector>,
    /// The pattern's light.
    pub(crate) projected: Vec<f32>,
    /// The ambient light.
    pub(crate) ambient: Vec<f32>,
}

/// One frame's infrared image (electrons), as the camera exposes it.
pub(crate) fn sense_infrared(
    ir: &InfraredTrace,
    sensor: &SensorConfig,
    seed: u64,
    frame: u64,
    failed: bool,
) -> Vec<f32> {
    let width = sensor.camera.width_px as usize;
    infrared::expose(&ir.projected, &ir.ambient, width, &sensor.speckle, seed, frame, !failed)
}

/// One frame's depth: the infrared image exposed, matched, and the disparity turned into depth
/// (`fx * baseline / d`) within the sensor's range. `failed`: the projector's pattern is absent
/// this frame (the paper's failed depth, Fig. 9): only ambient light reaches the camera.
pub(crate) fn sense_depth(
    ir: &InfraredTrace,
    sensor: &SensorConfig,
    seed: u64,
    frame: u64,
    failed: bool,
) -> DepthImage {
    let image = sense_infrared(ir, sensor, seed, frame, failed);
    let disparity = ir.projector.matcher.disparities(&image);
    let fb = sensor.camera.fx_px * sensor.depth.baseline_m;
    let (near, far) = (sensor.depth.min_range_m, sensor.depth.max_range_m);
    let data = disparity
        .iter()
        .map(|&d| {
            if d <= 0.0 {
                return 0.0;
            }
            let z = fb / d as f64;
            if (near..=far).contains(&z) {
                z as f32
            } else {
                0.0
            }
        })
        .collect();
    DepthImage { width: sensor.camera.width_px, height: sensor.camera.height_px, data }
}
