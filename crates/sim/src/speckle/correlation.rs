//! Disparity by block correlation against the reference pattern, as a PrimeSense chip finds it.
//!
//! The reference is the pattern as the camera would see it on a plane at infinity (projector
//! coordinates): a point at depth `z` that the camera sees at column `u` shows the reference's
//! column `u - side * d` of its row (the pair is rectified along the baseline), with disparity
//! `d = fx * baseline / z`. Per pixel, over every integer disparity of the range:
//!
//! 1. the zero-mean normalised cross-correlation (ZNCC) of the image's square window with the
//!    reference's window at that disparity (box sums, so each disparity costs the same per pixel
//!    whatever the window);
//! 2. the best disparity, the best correlation more than a pixel away from it (uniqueness), and
//!    the reference's own best match back into the image (left-right consistency);
//! 3. the peak refined to sub-pixel by a Gaussian through the three correlations around it,
//!    quantised to the sensor's disparity step (1/8 px).
//!
//! A pixel reads nothing when its window holds no signal above the noise (shadow, a dark or
//! far surface), its best correlation is low (a window straddling two depths, a grazing surface
//! that stretches the dots), its match is ambiguous, the two directions disagree, or the peak
//! lies at the end of the range.

use rayon::prelude::*;

use super::pattern::DotPattern;

/// Output rows per band of the parallel search.
const BAND_ROWS: usize = 24;

/// The checks and the noise model of the matcher.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MatchSettings {
    /// Half the correlation window's side, pixels.
    pub radius: usize,
    /// Half the side of the local contrast normalisation's window, pixels.
    pub normalization_radius: usize,
    pub min_correlation: f32,
    pub uniqueness_ratio: f32,
    pub max_left_right_px: f32,
    pub min_snr: f32,
    /// Noise variance of a pixel, electrons^2: `shot * mean + read + speckle * mean(I^2)`.
    pub read_variance: f32,
    pub speckle_variance: f32,
    /// Quantisation of the output disparity, pixels.
    pub disparity_step_px: f32,
}

/// Window statistics of an image: per pixel whose window lies inside it, the window's sum and
/// `1 / sqrt(sum of squared deviations)` (0 for a flat window).
struct WindowStats {
    sum: Vec<f32>,
    inv_norm: Vec<f32>,
    /// The window's mean and variance of the raw values (for the noise check).
    mean: Vec<f32>,
    variance: Vec<f32>,
}

fn window_stats(values: &[f32], width: usize, height: usize, radius: usize) -> WindowStats {
    let n = ((2 * radius + 1) * (2 * radius + 1)) as f64;
    let mut horizontal = vec![[0f64; 2]; width * height];
    for (row, out) in values.chunks_exact(width).zip(horizontal.chunks_exact_mut(width)) {
        let (mut s, mut q) = (0f64, 0f64);
        for (u, &x) in row.iter().enumerate() {
            let x = x as f64;
            s += x;
            q += x * x;
            if u > 2 * radius {
                let y = row[u - 2 * radius - 1] as f64;
                s -= y;
                q -= y * y;
            }
            if u >= 2 * radius {
                out[u - radius] = [s, q];
            }
        }
    }
    let mut stats = WindowStats {
        sum: vec![0.0; width * height],
        inv_norm: vec![0.0; width * height],
        mean: vec![0.0; width * height],
        variance: vec![0.0; width * height],
    };
    // Vertical running sums, a row at a time (all columns together).
    let mut running = vec![[0f64; 2]; width];
    for v in 0..height {
        for (acc, h) in running.iter_mut().zip(&horizontal[v * width..(v + 1) * width]) {
            acc[0] += h[0];
            acc[1] += h[1];
        }
        if v > 2 * radius {
            for (acc, h) in running.iter_mut().zip(&horizontal[(v - 2 * radius - 1) * width..(v - 2 * radius) * width])
            {
                acc[0] -= h[0];
                acc[1] -= h[1];
            }
        }
        if v < 2 * radius {
            continue;
        }
        let row = (v - radius) * width;
        for (u, &[s, q]) in running.iter().enumerate().take(width.saturating_sub(radius)).skip(radius) {
            let i = row + u;
            let mean = s / n;
            let squares = (q - s * mean).max(0.0);
            stats.sum[i] = s as f32;
            stats.inv_norm[i] =
                if squares > 1e-9 * n * (1.0 + mean * mean) { (1.0 / squares.sqrt()) as f32 } else { 0.0 };
            stats.mean[i] = mean as f32;
            stats.variance[i] = (squares / n) as f32;
        }
    }
    stats
}

/// Local contrast normalisation: each value less the mean of its `(2 radius + 1)^2` window
/// (clipped at the image's border), over the window's standard deviation floored by
/// `floor_variance(mean)` (the expected noise), so that every part of a correlation window
/// weighs by its area rather than by its brightness (reflectance, `1 / r^2` falloff).
fn normalize(
    values: &[f32],
    width: usize,
    height: usize,
    radius: usize,
    floor_variance: impl Fn(f64) -> f64,
) -> Vec<f32> {
    let stride = width + 1;
    let mut integral = vec![[0f64; 2]; stride * (height + 1)];
    for v in 0..height {
        let mut row = [0f64; 2];
        for u in 0..width {
            let x = values[v * width + u] as f64;
            row[0] += x;
            row[1] += x * x;
            let above = integral[v * stride + u + 1];
            integral[(v + 1) * stride + u + 1] = [above[0] + row[0], above[1] + row[1]];
        }
    }
    let mut out = vec![0f32; values.len()];
    for v in 0..height {
        let (y0, y1) = (v.saturating_sub(radius), (v + radius + 1).min(height));
        for u in 0..width {
            let (x0, x1) = (u.saturating_sub(radius), (u + radius + 1).min(width));
            let corner = |y: usize, x: usize| integral[y * stride + x];
            let (a, b, c, d) = (corner(y1, x1), corner(y0, x1), corner(y1, x0), corner(y0, x0));
            let n = ((y1 - y0) * (x1 - x0)) as f64;
            let mean = (a[0] - b[0] - c[0] + d[0]) / n;
            let variance = ((a[1] - b[1] - c[1] + d[1]) / n - mean * mean).max(0.0);
            out[v * width + u] =
                ((values[v * width + u] as f64 - mean) / (variance + floor_variance(mean)).sqrt()) as f32;
        }
    }
    out
}

/// The reference pattern over the columns the search reaches, with its window statistics.
struct Reference {
    /// Column (projector x) of index 0.
    x0: i64,
    width: usize,
    /// Contrast-normalised as the image is (see [`normalize`]).
    values: Vec<f32>,
    /// Window means of `values`, and `1 / sqrt(sum of squared deviations)`.
    mean: Vec<f32>,
    inv_norm: Vec<f32>,
}

/// The block matcher of one camera and disparity range.
pub(crate) struct Matcher {
    width: usize,
    height: usize,
    /// +1: reference column `u - d` (projector at +x); -1: `u + d`.
    side: i64,
    d_min: i64,
    d_max: i64,
    reference: Reference,
    settings: MatchSettings,
}

impl Matcher {
    /// A matcher for `width` x `height` images against `pattern`, searching integer
    /// disparities `d_min..=d_max` (positive: `fx * baseline / z`).
    pub(crate) fn new(
        pattern: &DotPattern,
        width: usize,
        height: usize,
        side: i64,
        (d_min, d_max): (i64, i64),
        settings: MatchSettings,
    ) -> Self {
        let r = settings.radius as i64;
        let columns = [
            r - side * d_min,
            r - side * d_max,
            width as i64 - 1 - r - side * d_min,
            width as i64 - 1 - r - side * d_max,
        ];
        let x0 = columns.iter().min().unwrap() - r;
        let x1 = columns.iter().max().unwrap() + r;
        let ref_width = (x1 - x0 + 1) as usize;
        let mut values = vec![0f32; ref_width * height];
        for v in 0..height {
            for (k, out) in values[v * ref_width..(v + 1) * ref_width].iter_mut().enumerate() {
                *out = pattern.at((x0 + k as i64) as f64, v as f64);
            }
        }
        let peak = values.iter().cloned().fold(0f32, f32::max) as f64;
        let values = normalize(&values, ref_width, height, settings.normalization_radius, |_| 1e-6 * peak * peak);
        let stats = window_stats(&values, ref_width, height, settings.radius);
        let n = ((2 * r + 1) * (2 * r + 1)) as f32;
        let mean = stats.sum.iter().map(|s| s / n).collect();
        Matcher {
            width,
            height,
            side,
            d_min,
            d_max,
            reference: Reference { x0, width: ref_width, values, mean, inv_norm: stats.inv_norm },
            settings,
        }
    }

    /// The disparity of every pixel of `image` (electrons, row-major), quantised to the
    /// disparity step; 0 where the checks drop the pixel.
    pub(crate) fn disparities(&self, image: &[f32]) -> Vec<f32> {
        let (w, h, r) = (self.width, self.height, self.settings.radius);
        let s = &self.settings;
        let noise = |mean: f64| mean.max(0.0) + s.read_variance as f64 + s.speckle_variance as f64 * mean * mean;
        let normalized = normalize(image, w, h, s.normalization_radius, noise);
        // The raw image's windows (for the signal check) and the normalised one's (for the
        // correlation).
        let raw = window_stats(image, w, h, r);
        let mut stats = window_stats(&normalized, w, h, r);
        stats.mean = raw.mean;
        stats.variance = raw.variance;
        let mut out = vec![0f32; w * h];
        if h <= 2 * r || w <= 2 * r {
            return out;
        }
        out[r * w..(h - r) * w].par_chunks_mut(BAND_ROWS * w).enumerate().for_each(|(b, band)| {
            let v0 = r + b * BAND_ROWS;
            self.match_band(&normalized, &stats, v0, band);
        });
        out
    }

    /// Matches output rows `v0..v0 + band.len() / width` into `band`.
    fn match_band(&self, image: &[f32], stats: &WindowStats, v0: usize, band: &mut [f32]) {
        let (w, r) = (self.width, self.settings.radius);
        let rows = band.len() / w;
        let halo_rows = rows + 2 * r;
        let reference = &self.reference;
        let rw = reference.width;
        let neg = f32::NEG_INFINITY;
        let mut products = vec![0f32; w];
        let mut scratch = BoxScratch::new(w);
        let mut horizontal = vec![0f32; halo_rows * w];
        let mut window = vec![0f32; w];
        let mut best = vec![neg; rows * w];
        let mut best_d = vec![0f32; rows * w];
        let mut second = vec![neg; rows * w];
        let mut left = vec![neg; rows * w];
        let mut right = vec![neg; rows * w];
        let mut previous = vec![neg; rows * w];
        let mut back = vec![neg; rows * rw];
        let mut back_d = vec![0f32; rows * rw];
        let (u0, u1) = (r, w - r);
        let columns = u1 - u0;
        for d in self.d_min..=self.d_max {
            let df = d as f32;
            // Reference index of column u: u + start.
            let start = (-self.side * d - reference.x0) as usize;
            for hr in 0..halo_rows {
                let v = v0 + hr - r;
                let image_row = &image[v * w..(v + 1) * w];
                let reference_row = &reference.values[v * rw + start..v * rw + start + w];
                for ((p, a), b) in products.iter_mut().zip(image_row).zip(reference_row) {
                    *p = a * b;
                }
                scratch.sliding_sums(&products, 2 * r + 1, &mut horizontal[hr * w + u0..hr * w + u1]);
            }
            // Vertical sums of the horizontal ones, running down the band.
            window[..columns].fill(0.0);
            for k in 0..=2 * r {
                for (s, p) in window[..columns].iter_mut().zip(&horizontal[k * w + u0..k * w + u1]) {
                    *s += p;
                }
            }
            for b in 0..rows {
                if b > 0 {
                    let (enter, leave) = ((b + 2 * r) * w, (b - 1) * w);
                    let (enter, leave) = (&horizontal[enter + u0..enter + u1], &horizontal[leave + u0..leave + u1]);
                    for ((s, e), l) in window[..columns].iter_mut().zip(enter).zip(leave) {
                        *s += e - l;
                    }
                }
                let v = v0 + b;
                let image_sum = &stats.sum[v * w + u0..v * w + u1];
                let image_inv = &stats.inv_norm[v * w + u0..v * w + u1];
                let ref_mean = &reference.mean[v * rw + start + u0..v * rw + start + u1];
                let ref_inv = &reference.inv_norm[v * rw + start + u0..v * rw + start + u1];
                let state = b * w + u0..b * w + u1;
                let back_range = b * rw + start + u0..b * rw + start + u1;
                let (best, best_d) = (&mut best[state.clone()], &mut best_d[state.clone()]);
                let (second, left) = (&mut second[state.clone()], &mut left[state.clone()]);
                let (right, previous) = (&mut right[state.clone()], &mut previous[state]);
                let (back, back_d) = (&mut back[back_range.clone()], &mut back_d[back_range]);
                let lanes = Lanes { df, window: &window[..columns], image_sum, image_inv, ref_mean, ref_inv };
                let mut state = State { best, best_d, second, left, right, previous, back, back_d };
                update(&lanes, &mut state);
            }
        }
        let s = &self.settings;
        let (d_min, d_max) = (self.d_min as f32, self.d_max as f32);
        for b in 0..rows {
            let v = v0 + b;
            for u in u0..u1 {
                let i = b * w + u;
                let (peak, bd) = (best[i], best_d[i]);
                if peak < s.min_correlation || bd <= d_min || bd >= d_max || second[i] > s.uniqueness_ratio * peak {
                    continue;
                }
                let j = v * w + u;
                let (mean, variance) = (stats.mean[j], stats.variance[j]);
                let noise = mean.max(0.0) + s.read_variance + s.speckle_variance * (variance + mean * mean);
                if variance < (1.0 + s.min_snr * s.min_snr) * noise {
                    continue;
                }
                let x = (u as i64 - self.side * bd as i64 - reference.x0) as usize;
                if (back_d[b * rw + x] - bd).abs() > s.max_left_right_px {
                    continue;
                }
                let d = bd + peak_offset(left[i], peak, right[i]);
                band[b * w + u] = (d / s.disparity_step_px).round() * s.disparity_step_px;
            }
        }
    }
}

/// One disparity's inputs for one output row: the window sums of products and the windows'
/// statistics, per column.
struct Lanes<'a> {
    df: f32,
    window: &'a [f32],
    image_sum: &'a [f32],
    image_inv: &'a [f32],
    ref_mean: &'a [f32],
    ref_inv: &'a [f32],
}

/// The search's state for one output row, per column (see [`update`]).
struct State<'a> {
    best: &'a mut [f32],
    best_d: &'a mut [f32],
    second: &'a mut [f32],
    left: &'a mut [f32],
    right: &'a mut [f32],
    previous: &'a mut [f32],
    back: &'a mut [f32],
    back_d: &'a mut [f32],
}

/// Folds one disparity's correlations into the state: the peak and its disparity, the
/// correlations either side of it, the best one more than a pixel from it (the old peak when a
/// new one is far from it, else this one when it is far from the peak), and per reference
/// column its best match back into the image. Eight columns at a time.
fn update(lanes: &Lanes, state: &mut State) {
    use wide::f32x8;
    let n = lanes.window.len();
    let chunks = n / 8;
    let load = |s: &[f32], k: usize| f32x8::from(<[f32; 8]>::try_from(&s[8 * k..8 * k + 8]).expect("8 lanes"));
    let store = |s: &mut [f32], k: usize, x: f32x8| s[8 * k..8 * k + 8].copy_from_slice(&x.to_array());
    let (neg, df) = (f32x8::splat(f32::NEG_INFINITY), f32x8::splat(lanes.df));
    let (one, far) = (f32x8::splat(1.0), f32x8::splat(1.5));
    for k in 0..chunks {
        let window = load(lanes.window, k);
        let score = (window - load(lanes.image_sum, k) * load(lanes.ref_mean, k))
            * load(lanes.image_inv, k)
            * load(lanes.ref_inv, k);
        let (best, best_d) = (load(state.best, k), load(state.best_d, k));
        let better = score.simd_gt(best);
        let gap = df - best_d;
        let candidate = better.select(best, score);
        let second = load(state.second, k);
        store(state.second, k, gap.simd_gt(far).select(second.max(candidate), second));
        let right = gap.simd_eq(one).select(score, load(state.right, k));
        store(state.right, k, better.select(neg, right));
        store(state.left, k, better.select(load(state.previous, k), load(state.left, k)));
        store(state.best_d, k, better.select(df, best_d));
        store(state.best, k, best.max(score));
        store(state.previous, k, score);
        let back = load(state.back, k);
        store(state.back_d, k, score.simd_gt(back).select(df, load(state.back_d, k)));
        store(state.back, k, back.max(score));
    }
    for k in 8 * chunks..n {
        let score = (lanes.window[k] - lanes.image_sum[k] * lanes.ref_mean[k]) * lanes.image_inv[k] * lanes.ref_inv[k];
        let best = state.best[k];
        let better = score > best;
        let gap = lanes.df - state.best_d[k];
        let candidate = if better { best } else { score };
        if gap > 1.5 {
            state.second[k] = state.second[k].max(candidate);
        }
        if better {
            state.right[k] = f32::NEG_INFINITY;
            state.left[k] = state.previous[k];
            state.best_d[k] = lanes.df;
            state.best[k] = score;
        } else if gap == 1.0 {
            state.right[k] = score;
        }
        state.previous[k] = score;
        if score > state.back[k] {
            state.back[k] = score;
            state.back_d[k] = lanes.df;
        }
    }
}

/// Buffers for sliding-window sums by doubling: sums over 1, 2, 4, ... consecutive values,
/// combined by the window's binary digits (4 additions per value for a 9-wide window).
struct BoxScratch {
    levels: Vec<Vec<f32>>,
}

impl BoxScratch {
    fn new(len: usize) -> Self {
        BoxScratch { levels: (0..6).map(|_| vec![0f32; len]).collect() }
    }

    /// `out[j] = values[j] + ... + values[j + width - 1]` for `j < out.len()`
    /// (`out.len() + width - 1 <= values.len()`).
    fn sliding_sums(&mut self, values: &[f32], width: usize, out: &mut [f32]) {
        let n = values.len();
        debug_assert!(out.len() + width - 1 <= n && (1..64).contains(&width));
        let top = usize::BITS - 1 - width.leading_zeros();
        self.levels[0].copy_from_slice(values);
        for level in 1..=top as usize {
            let half = 1 << (level - 1);
            let (lower, upper) = self.levels.split_at_mut(level);
            let (below, this) = (&lower[level - 1], &mut upper[0]);
            let len = n + 1 - 2 * half;
            for (t, (a, b)) in this[..len].iter_mut().zip(below[..len].iter().zip(&below[half..half + len])) {
                *t = a + b;
            }
        }
        let mut offset = 0;
        let mut first = true;
        for level in (0..=top as usize).rev() {
            if width & (1 << level) == 0 {
                continue;
            }
            let block = &self.levels[level][offset..offset + out.len()];
            if first {
                out.copy_from_slice(block);
                first = false;
            } else {
                for (o, b) in out.iter_mut().zip(block) {
                    *o += b;
                }
            }
            offset += 1 << level;
        }
    }
}

/// Sub-pixel offset of a correlation peak from the three samples around it: a Gaussian through
/// them where all three are positive (a dot pattern's correlation peak is Gaussian), else a
/// parabola; within half a pixel.
pub(crate) fn peak_offset(left: f32, centre: f32, right: f32) -> f32 {
    let offset = if left > 0.0 && right > 0.0 && centre > 0.0 {
        let (l, c, r) = (left.ln(), centre.ln(), right.ln());
        let curvature = l - 2.0 * c + r;
        if curvature < 0.0 {
            0.5 * (l - r) / curvature
        } else {
            0.0
        }
    } else {
        let curvature = left - 2.0 * centre + right;
        if curvature < 0.0 && left.is_finite() && right.is_finite() {
            0.5 * (left - right) / curvature
        } else {
            0.0
        }
    };
    offset.clamp(-0.5, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_peaks_are_located_exactly() {
        for true_offset in [-0.45f32, -0.2, 0.0, 0.125, 0.3] {
            let g = |x: f32| (-(x - true_offset).powi(2) / (2.0 * 0.9f32.powi(2))).exp();
            let found = peak_offset(g(-1.0), g(0.0), g(1.0));
            assert!((found - true_offset).abs() < 1e-4, "{found} vs {true_offset}");
        }
        // A parabola where the samples are not all positive.
        let p = |x: f32| 0.2 - (x - 0.25).powi(2);
        assert!((peak_offset(p(-1.0), p(0.0), p(1.0)) - 0.25).abs() < 1e-5);
        assert_eq!(peak_offset(f32::NEG_INFINITY, 0.9, 0.5), 0.0);
    }

    #[test]
    fn sliding_sums_equal_direct_sums_for_every_window() {
        let values: Vec<f32> = (0..40).map(|i| ((i * 13) % 7) as f32 - 2.5).collect();
        let mut scratch = BoxScratch::new(values.len());
        for width in [1, 3, 5, 7, 9, 11, 15, 21] {
            let mut out = vec![0f32; values.len() + 1 - width];
            scratch.sliding_sums(&values, width, &mut out);
            for (j, o) in out.iter().enumerate() {
                let direct: f32 = values[j..j + width].iter().sum();
                assert!((o - direct).abs() < 1e-4, "width {width} at {j}: {o} vs {direct}");
            }
        }
    }

    #[test]
    fn window_statistics_match_a_direct_sum() {
        let (w, h, r) = (13, 11, 2);
        let values: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 17) as f32 * 0.5).collect();
        let stats = window_stats(&values, w, h, r);
        let (u, v) = (6, 5);
        let window: Vec<f64> = (v - r..=v + r)
            .flat_map(|y| (u - r..=u + r).map(move |x| (x, y)))
            .map(|(x, y)| values[y * w + x] as f64)
            .collect();
        let n = window.len() as f64;
        let mean = window.iter().sum::<f64>() / n;
        let squares: f64 = window.iter().map(|x| (x - mean).powi(2)).sum();
        let i = v * w + u;
        assert!((stats.sum[i] as f64 - mean * n).abs() < 1e-4);
        assert!((stats.mean[i] as f64 - mean).abs() < 1e-5);
        assert!((stats.variance[i] as f64 - squares / n).abs() < 1e-4);
        assert!((stats.inv_norm[i] as f64 - 1.0 / squares.sqrt()).abs() < 1e-6);
        assert_eq!(stats.sum[0], 0.0, "no full window at the corner");
    }
}
