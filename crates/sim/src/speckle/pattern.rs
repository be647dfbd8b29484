//! The projector's pseudo-random dot pattern, as the infrared camera images it.
//!
//! The dots lie on a jittered grid (one dot per cell of `1 / sqrt(dots_per_px2)` projector
//! pixels, placed at random in its cell, of random brightness), so that every correlation
//! window holds several dots and no two windows along a row look alike, as a PrimeSense pattern
//! is designed to. The pattern is a pure function of the projector coordinates and the seed:
//! each cell draws its dot from a hash of its indices. A dot's image is a Gaussian of
//! `dot_sigma_px` (the optics) integrated over a pixel's square footprint (the sensor), held in a
//! table oversampled [`OVERSAMPLING`] times per pixel and read bilinearly.

use crate::config::SpeckleConfig;

/// Table samples per projector pixel and axis.
pub(crate) const OVERSAMPLING: usize = 4;

/// The pattern's irradiance over a rectangle of projector coordinates (pixels at the camera's
/// focal length, the projector's principal point at the camera's), as the share of a dot's
/// light that falls on the pixel there: each dot's image sums to its brightness (at most 1).
#[derive(Debug, Clone)]
pub(crate) struct DotPattern {
    /// Projector coordinates of the table's first sample.
    x0: f64,
    y0: f64,
    width: usize,
    height: usize,
    table: Vec<f32>,
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26 for erf, absolute
/// error below 1.5e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// Three uniform numbers in [0, 1) for cell `(i, j)` of the pattern of `seed`.
fn cell_uniforms(seed: u64, i: i64, j: i64) -> [f64; 3] {
    let mut x = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    let mut next = || {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    [next(), next(), next()]
}

impl DotPattern {
    /// The pattern over projector x in `x_range` and y in `y_range` (pixels, inclusive); outside
    /// it the projector casts nothing.
    pub(crate) fn new(config: &SpeckleConfig, x_range: (f64, f64), y_range: (f64, f64)) -> Self {
        let s = OVERSAMPLING as f64;
        let (x0, y0) = (x_range.0.floor(), y_range.0.floor());
        let width = ((x_range.1.ceil() - x0) * s) as usize + 1;
        let height = ((y_range.1.ceil() - y0) * s) as usize + 1;
        let mut table = vec![0f32; width * height];
        let cell = 1.0 / config.dots_per_px2.sqrt();
        let sigma = config.dot_sigma_px;
        // A dot reaches this far (pixel footprint plus 4 sigma).
        let reach = 0.5 + 4.0 * sigma;
        let taps = (2.0 * reach * s).ceil() as usize + 1;
        let (i0, i1) = (((x0 - reach) / cell).floor() as i64, ((x_range.1 + reach) / cell).ceil() as i64);
        let (j0, j1) = (((y0 - reach) / cell).floor() as i64, ((y_range.1 + reach) / cell).ceil() as i64);
        let mut gx = vec![0f64; taps];
        let mut gy = vec![0f64; taps];
        let profile = |t: f64| normal_cdf((t + 0.5) / sigma) - normal_cdf((t - 0.5) / sigma);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let [a, b, c] = cell_uniforms(config.pattern_seed, i, j);
                let (xd, yd) = ((i as f64 + a) * cell, (j as f64 + b) * cell);
                let brightness = 1.0 - config.dot_brightness_spread * c;
                // The first table sample at or after the dot's reach, per axis.
                let first_x = ((xd - reach - x0) * s).ceil() as i64;
                let first_y = ((yd - reach - y0) * s).ceil() as i64;
                for (k, g) in gx.iter_mut().enumerate() {
                    *g = profile(x0 + (first_x + k as i64) as f64 / s - xd);
                }
                for (k, g) in gy.iter_mut().enumerate() {
                    *g = profile(y0 + (first_y + k as i64) as f64 / s - yd);
                }
                for (ky, wy) in gy.iter().enumerate() {
                    let row = first_y + ky as i64;
                    if row < 0 || row >= height as i64 {
                        continue;
                    }
                    let line = &mut table[row as usize * width..(row as usize + 1) * width];
                    for (kx, wx) in gx.iter().enumerate() {
                        let col = first_x + kx as i64;
                        if col >= 0 && col < width as i64 {
                            line[col as usize] += (brightness * wx * wy) as f32;
                        }
                    }
                }
            }
        }
        DotPattern { x0, y0, width, height, table }
    }

    /// The pattern at projector coordinates `(x, y)` (bilinear in the table), 0 outside.
    #[inline]
    pub(crate) fn at(&self, x: f64, y: f64) -> f32 {
        let s = OVERSAMPLING as f64;
        let (fx, fy) = ((x - self.x0) * s, (y - self.y0) * s);
        if !(fx >= 0.0 && fy >= 0.0) {
            return 0.0;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        if ix + 1 >= self.width || iy + 1 >= self.height {
            return 0.0;
        }
        let (tx, ty) = ((fx - ix as f64) as f32, (fy - iy as f64) as f32);
        let i = iy * self.width + ix;
        let (a, b) = (self.table[i], self.table[i + 1]);
        let (c, d) = (self.table[i + self.width], self.table[i + self.width + 1]);
        let top = a + (b - a) * tx;
        let bottom = c + (d - c) * tx;
        top + (bottom - top) * ty
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_cdf_matches_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.959_964) - 0.975).abs() < 1e-6);
        assert!((normal_cdf(-1.0) - 0.158_655_25).abs() < 1e-6);
    }

    #[test]
    fn dots_have_the_configured_density_and_energy() {
        let config = SpeckleConfig::default();
        let pattern = DotPattern::new(&config, (0.0, 200.0), (0.0, 150.0));
        // Each dot integrates (over the plane, per unit pixel area) to its brightness, whose
        // mean is 1 - spread / 2: the mean irradiance is density x mean brightness.
        let mut sum = 0.0;
        let mut peaks = 0;
        let n = 160 * 110;
        for y in 20..130 {
            for x in 20..180 {
                let v = pattern.at(x as f64, y as f64) as f64;
                sum += v;
                let around = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
                if v > 0.05 && around.iter().all(|(dx, dy)| pattern.at(x as f64 + dx, y as f64 + dy) as f64 <= v) {
                    peaks += 1;
                }
            }
        }
        let mean = sum / n as f64;
        let expected = config.dots_per_px2 * (1.0 - config.dot_brightness_spread / 2.0);
        assert!((mean / expected - 1.0).abs() < 0.05, "{mean} vs {expected}");
        // Local maxima on the pixel grid: about one per dot (neighbouring dots merge now and then).
        let dots = config.dots_per_px2 * n as f64;
        assert!((peaks as f64 / dots - 0.9).abs() < 0.15, "{peaks} peaks for {dots} dots");
    }

    #[test]
    fn the_pattern_depends_only_on_position_and_seed() {
        let config = SpeckleConfig::default();
        let a = DotPattern::new(&config, (0.0, 100.0), (0.0, 50.0));
        let b = DotPattern::new(&config, (-40.0, 130.0), (-10.0, 60.0));
        for (x, y) in [(10.25, 7.5), (55.0, 33.75), (99.0, 49.0)] {
            assert!((a.at(x, y) - b.at(x, y)).abs() < 1e-6, "({x}, {y})");
        }
        let other = DotPattern::new(&SpeckleConfig { pattern_seed: 2, ..config }, (0.0, 100.0), (0.0, 50.0));
        let differ = (0..100).filter(|&x| (a.at(x as f64, 20.0) - other.at(x as f64, 20.0)).abs() > 0.05).count();
        assert!(differ > 30, "{differ}");
        assert_eq!(a.at(-5.0, 10.0), 0.0);
        assert_eq!(a.at(10.0, 51.0), 0.0);
    }
}
