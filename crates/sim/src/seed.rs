//! Deterministic random streams: every random draw comes from a ChaCha8 generator seeded from
//! the user's seed plus what it is for (a frame, a row, a measurement), so serial and parallel
//! rendering give the same bytes.
//!
//! Gaussian noise (the depth noise field, the colour noise) is drawn by [`Normals`]: four
//! deviates per 64-bit draw from a table of normal quantiles, several times cheaper than
//! rejection sampling and, at 2^14 levels rescaled to unit variance, indistinguishable from it
//! after the sensor's blurring and 8-bit or 1/8-px quantisation.

use std::sync::OnceLock;

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a random stream is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub(crate) enum Stream {
    DepthNoise = 1,
    DepthEvents = 2,
    ColorNoise = 3,
    Placement = 4,
    DepthFailure = 5,
    Infrared = 6,
    /// Whether a pixel's light returned is enough to read (drawn apart from the other depth
    /// events, so that a surface's reflectance never moves where the others fall).
    DepthReturn = 7,
}

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The generator for row `row` of stream `stream` of frame `frame` under `seed`.
pub(crate) fn row_rng(seed: u64, frame: u64, stream: Stream, row: u64) -> ChaCha8Rng {
    let key = splitmix64(splitmix64(seed) ^ splitmix64(frame.wrapping_mul(8) ^ stream as u64));
    let mut rng = ChaCha8Rng::seed_from_u64(key);
    rng.set_stream(row);
    rng
}

/// log2 of the number of quantiles in the normal table.
const NORMAL_TABLE_BITS: u32 = 14;

/// The standard normal quantiles at `(k + 0.5) / 2^14`, scaled to exactly unit variance.
fn normal_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let n = 1usize << NORMAL_TABLE_BITS;
        let half: Vec<f64> = (0..n / 2).map(|k| inverse_normal_cdf((k as f64 + 0.5) / n as f64)).collect();
        let variance = 2.0 * half.iter().map(|x| x * x).sum::<f64>() / n as f64;
        let scale = 1.0 / variance.sqrt();
        // Mirrored, so that the table's mean is exactly zero.
        half.iter()
            .chain(half.iter().rev())
            .enumerate()
            .map(|(k, &x)| (if k < n / 2 { x } else { -x } * scale) as f32)
            .collect()
    })
}

/// The standard normal quantile of `p` in (0, 1) (Acklam's rational approximation, relative
/// error below 1.2e-9).
fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] =
        [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let tail = |q: f64| {
        let q = (-2.0 * q.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail(p)
    } else if p > 1.0 - 0.02425 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Standard normal deviates from a random stream, four per 64-bit draw (see the module docs).
pub(crate) struct Normals {
    rng: ChaCha8Rng,
    table: &'static [f32],
    bits: u64,
    left: u32,
}

impl Normals {
    pub(crate) fn new(rng: ChaCha8Rng) -> Self {
        Normals { rng, table: normal_table(), bits: 0, left: 0 }
    }

    /// The next deviate.
    pub(crate) fn next(&mut self) -> f32 {
        if self.left == 0 {
            self.bits = self.rng.next_u64();
            self.left = 64 / 16;
        }
        let index = (self.bits & ((1 << NORMAL_TABLE_BITS) - 1)) as usize;
        self.bits >>= 16;
        self.left -= 1;
        self.table[index]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn table_normals_have_the_moments_and_tails_of_a_gaussian() {
        assert!((inverse_normal_cdf(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((inverse_normal_cdf(1e-4) + 3.719_016_485).abs() < 1e-7);
        let mut normals = Normals::new(row_rng(1, 2, Stream::DepthNoise, 3));
        let n = 400_000;
        let x: Vec<f64> = (0..n).map(|_| normals.next() as f64).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let kurtosis = x.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n as f64 / (var * var);
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01 && (kurtosis - 3.0).abs() < 0.05,
            "{mean} {var} {kurtosis}"
        );
        // P(|x| > 2) = 4.55 %, P(|x| > 3) = 0.27 %.
        let beyond = |k: f64| x.iter().filter(|v| v.abs() > k).count() as f64 / n as f64;
        assert!((beyond(2.0) - 0.0455).abs() < 0.002 && (beyond(3.0) - 0.0027).abs() < 0.0004);
    }

    #[test]
    fn streams_differ_and_repeat() {
        let draw = |seed, frame, stream, row| row_rng(seed, frame, stream, row).random::<u64>();
        let a = draw(7, 3, Stream::DepthNoise, 10);
        assert_eq!(a, draw(7, 3, Stream::DepthNoise, 10));
        for other in [
            draw(8, 3, Stream::DepthNoise, 10),
            draw(7, 4, Stream::DepthNoise, 10),
            draw(7, 3, Stream::ColorNoise, 10),
            draw(7, 3, Stream::DepthNoise, 11),
        ] {
            assert_ne!(a, other);
        }
    }
}
