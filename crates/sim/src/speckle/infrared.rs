//! The infrared camera's exposure: the traced pattern light and ambient light, with laser
//! speckle, shot noise, read noise, saturation and the converter's quantisation, fresh each
//! frame.

use rayon::prelude::*;

use crate::config::SpeckleConfig;
use crate::seed::{row_rng, Normals, Stream};

/// One frame's infrared image, electrons per pixel (quantised to the converter's step).
/// `projected` and `ambient` are the noise-free electrons of the pattern and of the ambient
/// light; `projector_on` false is a frame whose pattern is not there (the projector's laser
/// dropped out), so nothing can be matched.
pub(crate) fn expose(
    projected: &[f32],
    ambient: &[f32],
    width: usize,
    config: &SpeckleConfig,
    seed: u64,
    frame: u64,
    projector_on: bool,
) -> Vec<f32> {
    let contrast = config.speckle_contrast as f32;
    let read = config.read_noise_electrons as f32;
    let full = config.full_well_electrons as f32;
    let step = full / (1u32 << config.adc_bits) as f32;
    let laser = if projector_on { 1.0 } else { 0.0 };
    let mut image = vec![0f32; projected.len()];
    image.par_chunks_mut(width).enumerate().for_each(|(v, row)| {
        let mut normals = Normals::new(row_rng(seed, frame, Stream::Infrared, v as u64));
        let range = v * width..(v + 1) * width;
        for ((out, &p), &a) in row.iter_mut().zip(&projected[range.clone()]).zip(&ambient[range]) {
            let light = (laser * p * (1.0 + contrast * normals.next())).max(0.0) + a;
            let electrons = light + light.sqrt() * normals.next() + read * normals.next();
            *out = (electrons.clamp(0.0, full) / step).round() * step;
        }
    });
    image
}

/// The variance of a pixel's noise that the matcher's signal check expects, as
/// `(read noise + quantisation, speckle contrast^2)`: the full variance of a pixel of mean `m`
/// and mean square `q` is `m + read + speckle * q` (shot noise is the mean itself).
pub(crate) fn noise_model(config: &SpeckleConfig) -> (f32, f32) {
    let step = config.full_well_electrons / (1u32 << config.adc_bits) as f64;
    let read = config.read_noise_electrons.powi(2) + step * step / 12.0;
    (read as f32, config.speckle_contrast.powi(2) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_variance_of_shot_read_and_speckle() {
        let config = SpeckleConfig::default();
        let (width, height) = (200, 100);
        let projected = vec![1500f32; width * height];
        let ambient = vec![40f32; width * height];
        let image = expose(&projected, &ambient, width, &config, 3, 1, true);
        let n = image.len() as f64;
        let mean = image.iter().map(|&x| x as f64).sum::<f64>() / n;
        let var = image.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / n;
        let (read, speckle) = noise_model(&config);
        let expected = 1540.0 + read as f64 + speckle as f64 * 1500.0f64.powi(2);
        assert!((mean - 1540.0).abs() < 4.0 * (expected / n).sqrt(), "{mean}");
        assert!((var / expected - 1.0).abs() < 0.05, "{var} vs {expected}");
        // Fresh per frame, the same for the same seed and frame.
        assert_eq!(image, expose(&projected, &ambient, width, &config, 3, 1, true));
        assert_ne!(image, expose(&projected, &ambient, width, &config, 3, 2, true));
        // Without the projector only the ambient light remains; saturation clips.
        let dark = expose(&projected, &ambient, width, &config, 3, 1, false);
        let dark_mean = dark.iter().map(|&x| x as f64).sum::<f64>() / n;
        assert!((dark_mean - 40.0).abs() < 2.0, "{dark_mean}");
        let bright = expose(&[1e6f32; 10], &[0f32; 10], 10, &config, 1, 1, true);
        assert!(bright.iter().all(|&x| x == config.full_well_electrons as f32));
    }
}
