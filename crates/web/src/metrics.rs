//! What the page's latency and frame rate were, as measured through it: each frame's time from
//! being handed to the front to the page's report that it is on screen (the server's clock at
//! both ends, so the report's trip back over the WebSocket is included, well under a
//! millisecond on loopback), the page's own click-to-first-estimate times and its frame rate.

use std::collections::VecDeque;
use std::time::Instant;

use serde::Serialize;

/// Frames remembered for matching the page's reports.
const REMEMBERED: usize = 256;
/// Samples kept per figure.
const KEPT: usize = 100_000;

/// The median and 95th percentile (nearest rank) of a figure's samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LatencyStats {
    /// Samples.
    pub count: usize,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
}

impl LatencyStats {
    /// The statistics of `samples`; NaN figures when there are none.
    ///
    /// ```
    /// let s = rung_web::LatencyStats::of(&(1..=100).map(f64::from).collect::<Vec<_>>());
    /// assert_eq!((s.count, s.median, s.p95), (100, 50.0, 95.0));
    /// ```
    pub fn of(samples: &[f64]) -> Self {
        let mut sorted: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let rank = |q: f64| {
            if sorted.is_empty() {
                f64::NAN
            } else {
                sorted[((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1]
            }
        };
        LatencyStats { count: sorted.len(), median: rank(0.5), p95: rank(0.95) }
    }
}

/// The figures measured so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MetricsReport {
    /// A frame handed to the front to the page's report that it is drawn (ms).
    pub frame_to_display_ms: LatencyStats,
    /// The operator's click to the first estimate drawn on the page, by the page's clock (ms).
    pub click_to_estimate_ms: LatencyStats,
    /// The page's frames drawn per second, as it reports every two seconds.
    pub page_fps: LatencyStats,
}

/// The samples behind a [`MetricsReport`].
#[derive(Debug, Default)]
pub struct Metrics {
    published: VecDeque<(u64, Instant)>,
    frame_to_display_ms: Vec<f64>,
    click_to_estimate_ms: Vec<f64>,
    page_fps: Vec<f64>,
}

fn keep(samples: &mut Vec<f64>, value: f64) {
    if samples.len() < KEPT && value.is_finite() {
        samples.push(value);
    }
}

impl Metrics {
    /// Frame `seq` was handed to the front at `at`.
    pub fn published(&mut self, seq: u64, at: Instant) {
        if self.published.len() == REMEMBERED {
            self.published.pop_front();
        }
        self.published.push_back((seq, at));
    }

    /// A page reports frame `seq` drawn; the report came at `now`.
    pub fn shown(&mut self, seq: u64, now: Instant) {
        if let Some((_, at)) = self.published.iter().find(|(s, _)| *s == seq) {
            keep(&mut self.frame_to_display_ms, now.saturating_duration_since(*at).as_secs_f64() * 1e3);
        }
    }

    /// A page reports the time from a click to the first estimate drawn (ms).
    pub fn click_to_estimate(&mut self, ms: f64) {
        keep(&mut self.click_to_estimate_ms, ms);
    }

    /// A page reports its frame rate (frames drawn per second).
    pub fn page_fps(&mut self, fps: f64) {
        keep(&mut self.page_fps, fps);
    }

    /// The figures so far.
    pub fn report(&self) -> MetricsReport {
        MetricsReport {
            frame_to_display_ms: LatencyStats::of(&self.frame_to_display_ms),
            click_to_estimate_ms: LatencyStats::of(&self.click_to_estimate_ms),
            page_fps: LatencyStats::of(&self.page_fps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_report_matches_the_frame_it_names() {
        let mut m = Metrics::default();
        let t = Instant::now();
        m.published(1, t);
        m.published(2, t + Duration::from_millis(50));
        m.shown(2, t + Duration::from_millis(80));
        m.shown(9, t + Duration::from_millis(80));
        let r = m.report();
        assert_eq!(r.frame_to_display_ms.count, 1);
        assert!((r.frame_to_display_ms.median - 30.0).abs() < 1e-9);
        assert!(r.click_to_estimate_ms.median.is_nan());
    }
}
