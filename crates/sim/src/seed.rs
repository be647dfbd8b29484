//! Deterministic random streams: every random draw comes from a ChaCha8 generator seeded from
//! the user's seed plus what it is for (a frame, a row, a measurement), so serial and parallel
//! rendering give the same bytes.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What a random stream is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub(crate) enum Stream {
    DepthNoise = 1,
    DepthEvents = 2,
    ColorNoise = 3,
    Placement = 4,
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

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
