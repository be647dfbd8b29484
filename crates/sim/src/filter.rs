//! Separable Gaussian smoothing, for the depth noise field and the colour blur.

use rayon::prelude::*;

/// A normalised Gaussian kernel of standard deviation `sigma_px`, radius `ceil(3 sigma)`.
pub(crate) fn gaussian_kernel(sigma_px: f64) -> Vec<f32> {
    let radius = (3.0 * sigma_px).ceil().max(1.0) as i64;
    let weights: Vec<f64> = (-radius..=radius).map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp()).collect();
    let sum: f64 = weights.iter().sum();
    weights.iter().map(|w| (w / sum) as f32).collect()
}

/// A separable blur by one kernel along both axes.
pub(crate) struct Blur {
    kernel: Vec<f32>,
}

impl Blur {
    pub(crate) fn new(kernel: Vec<f32>) -> Self {
        Blur { kernel }
    }

    pub(crate) fn radius(&self) -> usize {
        self.kernel.len() / 2
    }

    /// The standard deviation of white unit noise after this blur along both axes.
    pub(crate) fn white_noise_gain(&self) -> f32 {
        self.kernel.iter().map(|k| k * k).sum::<f32>()
    }

    /// Blurs a padded field of `(width + 2r) x (height + 2r)` values into `width x height`
    /// (no border effects: every output sees a full kernel).
    pub(crate) fn apply_padded(&self, padded: &[f32], width: usize, height: usize) -> Vec<f32> {
        let r = self.radius();
        let pw = width + 2 * r;
        let ph = height + 2 * r;
        let k = &self.kernel;
        let mut horizontal = vec![0f32; width * ph];
        horizontal.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
            let row = &padded[y * pw..(y + 1) * pw];
            for (x, o) in out.iter_mut().enumerate() {
                *o = k.iter().zip(&row[x..x + k.len()]).map(|(a, b)| a * b).sum();
            }
        });
        let mut result = vec![0f32; width * height];
        result.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
            for (j, w) in k.iter().enumerate() {
                let row = &horizontal[(y + j) * width..(y + j + 1) * width];
                for (o, v) in out.iter_mut().zip(row) {
                    *o += w * v;
                }
            }
        });
        result
    }

    /// Blurs an RGB image, clamping at the borders.
    pub(crate) fn apply_rgb(&self, image: &[[f32; 3]], width: usize, height: usize) -> Vec<[f32; 3]> {
        let r = self.radius() as i64;
        let k = &self.kernel;
        let clamp = |i: i64, n: usize| i.clamp(0, n as i64 - 1) as usize;
        let mut horizontal = vec![[0f32; 3]; width * height];
        horizontal.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
            let row = &image[y * width..(y + 1) * width];
            for (x, o) in out.iter_mut().enumerate() {
                let mut acc = [0f32; 3];
                for (j, w) in k.iter().enumerate() {
                    let p = row[clamp(x as i64 + j as i64 - r, width)];
                    for c in 0..3 {
                        acc[c] += w * p[c];
                    }
                }
                *o = acc;
            }
        });
        let mut result = vec![[0f32; 3]; width * height];
        result.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
            for (j, w) in k.iter().enumerate() {
                let src = clamp(y as i64 + j as i64 - r, height);
                let row = &horizontal[src * width..(src + 1) * width];
                for (o, p) in out.iter_mut().zip(row) {
                    for c in 0..3 {
                        o[c] += w * p[c];
                    }
                }
            }
        });
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_sums_to_one_and_gain_matches_theory() {
        let k = gaussian_kernel(1.5);
        assert_eq!(k.len(), 11);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        // For a wide Gaussian, sum k^2 = 1 / (2 sqrt(pi) sigma).
        let gain = Blur::new(k).white_noise_gain();
        assert!((gain - 1.0 / (2.0 * std::f32::consts::PI.sqrt() * 1.5)).abs() < 2e-3, "{gain}");
    }

    #[test]
    fn blur_keeps_a_constant_image() {
        let blur = Blur::new(gaussian_kernel(0.7));
        let out = blur.apply_rgb(&[[0.25, 0.5, 1.0]; 12], 4, 3);
        assert!(out.iter().all(|p| (p[0] - 0.25).abs() < 1e-6 && (p[2] - 1.0).abs() < 1e-6));
        let r = blur.radius();
        let padded = vec![2.0f32; (4 + 2 * r) * (3 + 2 * r)];
        assert!(blur.apply_padded(&padded, 4, 3).iter().all(|v| (v - 2.0).abs() < 1e-5));
    }
}
