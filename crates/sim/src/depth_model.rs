//! The structured-light depth model: which pixels read, and what they read.
//!
//! Per pixel and frame, in this order: a depth-edge pixel reads nothing, a mixed depth, the
//! foreground or the background (config `edge_*`); a point the projector does not light reads
//! nothing (occlusion shadow); grazing incidence and random dropouts remove readings, and so
//! does too little or too much of the projector's light returned (dark surfaces, far ones,
//! oblique ones; a mirror highlight: `dark_return_half`, `saturated_return_half`); the depth
//! is turned into disparity `fx * baseline / z`, the frame's spatially correlated disparity
//! noise is added, the disparity is quantised to `disparity_step_px` and turned back into depth;
//! depths outside `[min_range_m, max_range_m]` read nothing. In a frame whose depth fails, only
//! a random `failed_frame_survival_fraction` of the pixels goes through this at all.

use rand::Rng;
use rayon::prelude::*;
use rung_rgbd::DepthImage;

use crate::config::DepthConfig;
use crate::filter::{gaussian_kernel, Blur, BAND_ROWS};
use crate::render::{Layer, Trace, NO_EDGE};
use crate::seed::{row_rng, Normals, Stream};
use crate::shading::power;

/// The depth image of frame `frame`; `failed`: the projector's pattern is not decoded this
/// frame and only `failed_frame_survival_fraction` of the pixels, at random, read.
pub(crate) fn sense_depth(trace: &Trace, seed: u64, frame: u64, failed: bool) -> DepthImage {
    let (width, height) = (trace.width, trace.height);
    let config = &trace.sensor.depth;
    let fb = trace.sensor.camera.fx_px * config.baseline_m;
    let noise =
        (config.disparity_noise_px > 0.0).then(|| NoiseField::new(width, config.noise_correlation_px, seed, frame));
    let sigma = config.disparity_noise_px;
    let step = config.disparity_step_px;
    let cos_start = config.grazing_dropout_start_deg.to_radians().cos() as f32;
    let mut data = vec![0f32; width * height];
    // In bands of rows, so that the noise field is only ever held a band at a time.
    data.par_chunks_mut(width * BAND_ROWS).enumerate().for_each(|(b, band)| {
        let band_noise = noise.as_ref().map(|field| {
            let mut values = vec![0f32; band.len()];
            field.fill_band(b, &mut values);
            values
        });
        for (k, row) in band.chunks_exact_mut(width).enumerate() {
            let v = b * BAND_ROWS + k;
            let mut rng = row_rng(seed, frame, Stream::DepthEvents, v as u64);
            let mut returns = row_rng(seed, frame, Stream::DepthReturn, v as u64);
            let mut failure = failed.then(|| row_rng(seed, frame, Stream::DepthFailure, v as u64));
            for (u, out) in row.iter_mut().enumerate() {
                if let Some(failure) = &mut failure {
                    if failure.random::<f64>() >= config.failed_frame_survival_fraction {
                        continue;
                    }
                }
                let Some(z) = reading(trace, v * width + u, config, cos_start, &mut rng, &mut returns) else {
                    continue;
                };
                let mut disparity = fb / z;
                if let Some(noise) = &band_noise {
                    disparity += sigma * noise[k * width + u] as f64;
                }
                let quantised = (disparity / step).round() * step;
                if quantised <= 0.0 {
                    continue;
                }
                let measured = fb / quantised;
                if measured >= config.min_range_m && measured <= config.max_range_m {
                    *out = measured as f32;
                }
            }
        }
    });
    DepthImage { width: width as u32, height: height as u32, data }
}

/// The noise-free depth pixel `i` reads this frame, or `None`; `returns` draws whether its light
/// returned is enough.
fn reading(
    trace: &Trace,
    i: usize,
    config: &DepthConfig,
    cos_start: f32,
    rng: &mut impl Rng,
    returns: &mut impl Rng,
) -> Option<f64> {
    let g = &trace.pixels[i];
    let layer = if g.edge != NO_EDGE {
        let edge = &trace.edges[g.edge as usize];
        let r: f64 = rng.random();
        if r < config.edge_dropout_probability {
            return None;
        } else if r < config.edge_dropout_probability + config.edge_mixed_probability {
            (edge.mixed_z > 0.0).then_some(Layer { z: edge.mixed_z, cos: 1.0, ret: edge.mixed_ret })?
        } else if rng.random::<f32>() < edge.foreground_share {
            edge.foreground?
        } else {
            edge.background?
        }
    } else if g.z > 0.0 && g.lit {
        Layer { z: g.z, cos: g.cos, ret: g.ret }
    } else {
        return None;
    };
    if layer.cos < cos_start {
        let p_grazing = grazing_dropout_probability(layer.cos as f64, config);
        if rng.random::<f64>() < p_grazing {
            return None;
        }
    }
    if config.dropout_probability > 0.0 && rng.random::<f64>() < config.dropout_probability {
        return None;
    }
    // Last, from a stream of its own: a surface's reflectance never moves the other events.
    let p_return = return_read_probability(layer.ret as f64, config);
    if p_return < 1.0 && returns.random::<f64>() >= p_return {
        return None;
    }
    Some(layer.z as f64)
}

/// Probability of no reading at incidence cosine `cos` (ray to surface normal).
///
/// ```
/// use rung_sim::{grazing_dropout_probability, SensorConfig};
/// let depth = SensorConfig::default().depth; // starts at 60 deg, exponent 2
/// assert_eq!(grazing_dropout_probability(1.0, &depth), 0.0);
/// let p = grazing_dropout_probability(75f64.to_radians().cos(), &depth);
/// assert!((p - 0.25).abs() < 1e-9);
/// ```
pub fn grazing_dropout_probability(cos: f64, config: &DepthConfig) -> f64 {
    let start = config.grazing_dropout_start_deg;
    let angle = cos.clamp(0.0, 1.0).acos().to_degrees();
    ((angle - start) / (90.0 - start)).clamp(0.0, 1.0).powf(config.grazing_dropout_exponent)
}

/// Probability that a pixel reads, from the projector's light `ret` it returns (see
/// `DepthConfig::dark_return_half`): the dots sink into the noise on a dark, far or oblique
/// surface and wash out in a mirror highlight. The defaults are the speckle model's own
/// thresholds (a matte wall rendered by it: half its pixels read at albedo 0.005 at 0.8 m and
/// 0.02 at 1.6 m, and again at a return of about 50, where the dark gaps between the dots fill).
///
/// ```
/// use rung_sim::{return_read_probability, SensorConfig};
/// let depth = SensorConfig::default().depth;
/// assert!(return_read_probability(0.37, &depth) > 0.999_999); // blue PVC facing at 1 m
/// assert!((return_read_probability(0.008, &depth) - 0.5).abs() < 1e-9);
/// assert!(return_read_probability(0.04 * 0.5 / 2.0f64.powi(2), &depth) < 0.1); // black rubber, 2 m, 60 deg
/// assert!(return_read_probability(200.0, &depth) < 0.01);
/// ```
pub fn return_read_probability(ret: f64, config: &DepthConfig) -> f64 {
    let k = config.return_steepness;
    let dark = if config.dark_return_half > 0.0 {
        if ret <= 0.0 {
            return 0.0;
        }
        1.0 / (1.0 + power(config.dark_return_half / ret, k))
    } else {
        1.0
    };
    let saturated = if config.saturated_return_half > 0.0 {
        1.0 / (1.0 + power(ret / config.saturated_return_half, k))
    } else {
        1.0
    };
    dark * saturated
}

/// A zero-mean, unit-variance noise field: white Gaussian noise smoothed by a Gaussian of
/// `correlation_px` and renormalised (exactly, from the kernel) to unit standard deviation.
/// Each band of [`BAND_ROWS`] rows is computed on its own, from the random streams of its rows
/// and of the kernel's reach above and below.
struct NoiseField {
    width: usize,
    seed: u64,
    frame: u64,
    /// The smoothing kernel and `1 / its white-noise gain` (`None`: white noise).
    blur: Option<(Blur, f32)>,
}

impl NoiseField {
    fn new(width: usize, correlation_px: f64, seed: u64, frame: u64) -> Self {
        let blur = (correlation_px > 0.0).then(|| {
            let blur = Blur::new(gaussian_kernel(correlation_px));
            let gain = 1.0 / blur.white_noise_gain();
            (blur, gain)
        });
        NoiseField { width, seed, frame, blur }
    }

    /// Row `y` of the (padded) white field: its own random stream, whichever band asks for it.
    fn white_row(&self, y: usize, row: &mut [f32]) {
        let mut normals = Normals::new(row_rng(self.seed, self.frame, Stream::DepthNoise, y as u64));
        row.iter_mut().for_each(|x| *x = normals.next());
    }

    /// Band `b` of the field (rows from `b * BAND_ROWS`, `band.len() / width` of them).
    fn fill_band(&self, b: usize, band: &mut [f32]) {
        let width = self.width;
        let rows = band.len() / width;
        let Some((blur, gain)) = &self.blur else {
            for (k, row) in band.chunks_exact_mut(width).enumerate() {
                self.white_row(b * BAND_ROWS + k, row);
            }
            return;
        };
        let r = blur.radius();
        let pw = width + 2 * r;
        let mut white = vec![0f32; pw * (rows + 2 * r)];
        for (k, row) in white.chunks_exact_mut(pw).enumerate() {
            self.white_row(b * BAND_ROWS + k, row);
        }
        blur.apply_padded_into(&white, width, rows, band);
        band.iter_mut().for_each(|x| *x *= gain);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole field of `width` x `height` pixels.
    fn unit_noise_field(width: usize, height: usize, correlation_px: f64, seed: u64, frame: u64) -> Vec<f32> {
        let field = NoiseField::new(width, correlation_px, seed, frame);
        let mut values = vec![0f32; width * height];
        values.par_chunks_mut(width * BAND_ROWS).enumerate().for_each(|(b, band)| field.fill_band(b, band));
        values
    }

    #[test]
    fn noise_field_has_unit_std_and_correlation_of_its_kernel() {
        let (w, h) = (200, 150);
        let field = unit_noise_field(w, h, 1.5, 3, 0);
        let n = field.len() as f64;
        let mean = field.iter().map(|&x| x as f64).sum::<f64>() / n;
        let var = field.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / n;
        assert!(mean.abs() < 0.15 && (var.sqrt() - 1.0).abs() < 0.05, "mean {mean} std {}", var.sqrt());
        // Neighbour correlation of white noise smoothed by a Gaussian of sigma: exp(-1 / (4 sigma^2)).
        let mut c = 0.0;
        for y in 0..h {
            for x in 0..w - 1 {
                c += field[y * w + x] as f64 * field[y * w + x + 1] as f64;
            }
        }
        let rho = c / (h * (w - 1)) as f64 / var;
        let expected = (-1.0f64 / (4.0 * 1.5 * 1.5)).exp();
        assert!((rho - expected).abs() < 0.03, "rho {rho} expected {expected}");
        let white = unit_noise_field(w, h, 0.0, 3, 0);
        let c0: f64 = (0..w - 1).map(|x| white[x] as f64 * white[x + 1] as f64).sum::<f64>() / (w - 1) as f64;
        assert!(c0.abs() < 0.25);
        assert_ne!(unit_noise_field(w, h, 1.5, 3, 1), field, "fresh per frame");
    }
}
