//! Separable Gaussian smoothing, for the depth noise field and the colour blur.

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

    /// Blurs a padded field of `(width + 2r) x (height + 2r)` values into `out`, `width x height`
    /// and zeroed (no border effects: every output sees a full kernel), on the calling thread.
    pub(crate) fn apply_padded_into(&self, padded: &[f32], width: usize, height: usize, out: &mut [f32]) {
        let r = self.radius();
        let pw = width + 2 * r;
        let k = &self.kernel;
        let mut horizontal = vec![0f32; width * (height + 2 * r)];
        for (row, out) in padded.chunks_exact(pw).zip(horizontal.chunks_exact_mut(width)) {
            // Tap by tap over the whole row, so that the inner loop vectorises.
            for (j, w) in k.iter().enumerate() {
                for (o, v) in out.iter_mut().zip(&row[j..j + width]) {
                    *o += w * v;
                }
            }
        }
        for (y, out) in out.chunks_exact_mut(width).enumerate() {
            for (j, w) in k.iter().enumerate() {
                for (o, v) in out.iter_mut().zip(&horizontal[(y + j) * width..(y + j + 1) * width]) {
                    *o += w * v;
                }
            }
        }
    }

    /// Rows `y0..` of an RGB image blurred with clamping at the borders (as many rows as `out`
    /// holds; zeroed), on the calling thread.
    pub(crate) fn apply_rgb_rows(
        &self,
        image: &[[f32; 3]],
        width: usize,
        height: usize,
        y0: usize,
        out: &mut [[f32; 3]],
    ) {
        let r = self.radius();
        let k = &self.kernel;
        let rows = out.len() / width;
        // The source rows the band needs, blurred horizontally (the row clamped at its ends).
        let (s0, s1) = (y0.saturating_sub(r), (y0 + rows + r).min(height));
        let mut horizontal = vec![[0f32; 3]; width * (s1 - s0)];
        let mut padded = vec![0f32; 3 * (width + 2 * r)];
        for (src, out) in (s0..s1).zip(horizontal.chunks_exact_mut(width)) {
            let row = &image[src * width..(src + 1) * width];
            for (x, p) in padded.chunks_exact_mut(3).enumerate() {
                p.copy_from_slice(&row[x.saturating_sub(r).min(width - 1)]);
            }
            let out = out.as_flattened_mut();
            for (j, w) in k.iter().enumerate() {
                for (o, v) in out.iter_mut().zip(&padded[3 * j..3 * (j + width)]) {
                    *o += w * v;
                }
            }
        }
        for (y, out) in (y0..).zip(out.chunks_exact_mut(width)) {
            let out = out.as_flattened_mut();
            for (j, w) in k.iter().enumerate() {
                let src = (y + j).saturating_sub(r).min(height - 1) - s0;
                for (o, p) in out.iter_mut().zip(horizontal[src * width..(src + 1) * width].as_flattened()) {
                    *o += w * p;
                }
            }
        }
    }
}

/// Rows per band when images are filtered band by band in parallel (small temporaries that stay
/// in cache and are not returned to the system between frames).
pub(crate) const BAND_ROWS: usize = 8;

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
        let mut out = [[0f32; 3]; 8];
        blur.apply_rgb_rows(&[[0.25, 0.5, 1.0]; 12], 4, 3, 1, &mut out);
        assert!(out.iter().all(|p| (p[0] - 0.25).abs() < 1e-6 && (p[2] - 1.0).abs() < 1e-6));
        let r = blur.radius();
        let padded = vec![2.0f32; (4 + 2 * r) * (3 + 2 * r)];
        let mut out = [0f32; 12];
        blur.apply_padded_into(&padded, 4, 3, &mut out);
        assert!(out.iter().all(|v| (v - 2.0).abs() < 1e-5));
    }

    #[test]
    fn blur_moves_an_impulse_by_the_kernel_and_clamps_at_the_borders() {
        let blur = Blur::new(gaussian_kernel(1.0));
        let k = gaussian_kernel(1.0);
        let r = blur.radius();
        let (w, h) = (9, 7);
        let mut image = vec![[0f32; 3]; w * h];
        image[3 * w + 4] = [1.0, 2.0, 0.0];
        let mut out = vec![[0f32; 3]; w * h];
        blur.apply_rgb_rows(&image, w, h, 0, &mut out);
        for y in 0..h {
            for x in 0..w {
                let (dx, dy) = (x as i64 - 4 + r as i64, y as i64 - 3 + r as i64);
                let expected = if (0..k.len() as i64).contains(&dx) && (0..k.len() as i64).contains(&dy) {
                    k[dx as usize] * k[dy as usize]
                } else {
                    0.0
                };
                assert!(
                    (out[y * w + x][0] - expected).abs() < 1e-6 && (out[y * w + x][1] - 2.0 * expected).abs() < 1e-6
                );
            }
        }
        // A band of rows equals the same rows of the whole image.
        let mut band = vec![[0f32; 3]; 2 * w];
        blur.apply_rgb_rows(&image, w, h, 5, &mut band);
        assert_eq!(&band[..], &out[5 * w..7 * w]);
        // At the border the edge value is repeated: a constant left column stays constant.
        let mut edge = vec![[0f32; 3]; w * h];
        (0..h).for_each(|y| edge[y * w] = [1.0; 3]);
        let mut out = vec![[0f32; 3]; w * h];
        blur.apply_rgb_rows(&edge, w, h, 0, &mut out);
        let expected: f32 = k[..=r].iter().sum();
        assert!((out[3 * w][0] - expected).abs() < 1e-6, "{} vs {expected}", out[3 * w][0]);
    }
}
