//! Why input was dropped, said at a bounded rate: the first message dropped for a reason on a
//! topic is logged at once with its details; the ones after it within the period are counted and
//! said as one line ("dropped 4999 more ... in the last 1.0 s") when the period has passed. A
//! node fed thousands of malformed messages a second keeps its log readable and says why.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use rung_msgs::builtin_interfaces::Time;

/// At most one line per topic and reason per period.
pub const DROP_LOG_PERIOD: Duration = Duration::from_secs(1);

/// Distinct topic and reason pairs kept apart; beyond, they share one entry (a bounded map).
const MAX_REASONS: usize = 256;

/// Counts of dropped messages by topic and reason, and the lines to log.
#[derive(Debug)]
pub struct DropLog {
    period: Duration,
    entries: HashMap<(String, String), Entry>,
}

#[derive(Debug)]
struct Entry {
    /// When the last line about it was said.
    said: Instant,
    /// Dropped since then, not yet said.
    unsaid: u64,
    /// The newest one's details.
    detail: String,
}

impl DropLog {
    /// A log that says each topic and reason at most once per `period`.
    pub fn new(period: Duration) -> Self {
        DropLog { period, entries: HashMap::new() }
    }

    /// Notes a message on `topic` dropped for `reason` (a short fixed phrase: the key), with
    /// `detail` (its particulars) at `now`; returns the line to log now, if any.
    pub fn note(&mut self, now: Instant, topic: &str, reason: &str, detail: &str) -> Option<String> {
        let mut key = (topic.to_string(), reason.to_string());
        if !self.entries.contains_key(&key) && self.entries.len() >= MAX_REASONS {
            key = ("(other topics)".into(), "(other reasons)".into());
        }
        match self.entries.get_mut(&key) {
            None => {
                self.entries.insert(key, Entry { said: now, unsaid: 0, detail: detail.to_string() });
                Some(format!("{topic}: dropped a message: {reason}: {detail}"))
            }
            Some(e) => {
                e.unsaid += 1;
                e.detail = detail.to_string();
                Self::due(&self.period, &key, e, now)
            }
        }
    }

    /// The lines due at `now` for what was dropped and not yet said (a node calls this on its
    /// loop, so that a burst that stopped is still counted).
    pub fn flush(&mut self, now: Instant) -> Vec<String> {
        let period = self.period;
        let mut lines: Vec<String> =
            self.entries.iter_mut().filter_map(|(k, e)| Self::due(&period, k, e, now)).collect();
        lines.sort();
        lines
    }

    fn due(period: &Duration, (topic, reason): &(String, String), e: &mut Entry, now: Instant) -> Option<String> {
        let since = now.saturating_duration_since(e.said);
        if e.unsaid == 0 || since < *period {
            return None;
        }
        let line = format!(
            "{topic}: dropped {} more in the last {:.1} s: {reason} (the last: {})",
            e.unsaid,
            since.as_secs_f64(),
            e.detail
        );
        e.said = now;
        e.unsaid = 0;
        Some(line)
    }
}

fn global() -> &'static Mutex<DropLog> {
    static LOG: OnceLock<Mutex<DropLog>> = OnceLock::new();
    LOG.get_or_init(|| Mutex::new(DropLog::new(DROP_LOG_PERIOD)))
}

/// Notes (and logs at the bounded rate) a message on `topic` dropped for `reason`.
pub fn dropped(topic: &str, reason: &str, detail: &str) {
    let line = global().lock().unwrap_or_else(|p| p.into_inner()).note(Instant::now(), topic, reason, detail);
    if let Some(line) = line {
        tracing::warn!("{line}");
    }
}

/// Logs the counts of drops not yet said whose period has passed.
pub fn flush_dropped() {
    let lines = global().lock().unwrap_or_else(|p| p.into_inner()).flush(Instant::now());
    for line in lines {
        tracing::warn!("{line}");
    }
}

/// Half a year (ns): a stamp further ahead of the node's clock is not a time.
const FUTURE_LIMIT_NS: i64 = 183 * 86_400 * 1_000_000_000;

/// Why a message's stamp is not a time the node can use, if it is not: a nanosecond field of
/// a second or more, a time before 1970, or one far ahead of the node's clock (`now_ns`).
pub fn absurd_stamp(stamp: &Time, now_ns: i64) -> Option<String> {
    if stamp.nanosec >= 1_000_000_000 {
        return Some(format!("its stamp's nanosec {} is a second or more", stamp.nanosec));
    }
    if stamp.sec < 0 {
        return Some(format!("its stamp {} s lies before 1970", stamp.sec));
    }
    let ns = stamp.sec as i64 * 1_000_000_000 + stamp.nanosec as i64;
    if ns - now_ns > FUTURE_LIMIT_NS {
        return Some(format!(
            "its stamp {} s lies {:.0} days ahead of the node's clock",
            stamp.sec,
            (ns - now_ns) as f64 / 86.4e12
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ten_thousand_drops_in_a_second_say_two_lines_with_the_count() {
        let mut log = DropLog::new(Duration::from_secs(1));
        let t0 = Instant::now();
        let mut lines = Vec::new();
        for k in 0..10_000u64 {
            let now = t0 + Duration::from_micros(k * 50); // 10,000 within 0.5 s
            lines.extend(log.note(now, "/depth", "wrong encoding", &format!("#{k}")));
        }
        assert_eq!(lines, vec!["/depth: dropped a message: wrong encoding: #0".to_string()]);
        // Nothing more until the period has passed, then the count of the rest.
        assert!(log.flush(t0 + Duration::from_millis(900)).is_empty());
        let later = log.flush(t0 + Duration::from_millis(1500));
        assert_eq!(
            later,
            vec!["/depth: dropped 9999 more in the last 1.5 s: wrong encoding (the last: #9999)".to_string()]
        );
        assert!(log.flush(t0 + Duration::from_secs(5)).is_empty(), "said twice");
    }

    #[test]
    fn each_topic_and_reason_is_said_on_its_own() {
        let mut log = DropLog::new(Duration::from_secs(1));
        let t0 = Instant::now();
        assert!(log.note(t0, "/depth", "wrong encoding", "a").is_some());
        assert!(log.note(t0, "/depth", "wrong size", "b").is_some());
        assert!(log.note(t0, "/odom", "wrong encoding", "c").is_some());
        assert!(log.note(t0, "/depth", "wrong size", "d").is_none());
        // A drop after the period says the count at once.
        let line = log.note(t0 + Duration::from_secs(2), "/depth", "wrong size", "e").unwrap();
        assert_eq!(line, "/depth: dropped 2 more in the last 2.0 s: wrong size (the last: e)");
    }

    #[test]
    fn stamps_that_are_not_times_are_named() {
        let now = 1_700_000_000 * 1_000_000_000;
        assert!(absurd_stamp(&Time { sec: 100, nanosec: 5 }, now).is_none());
        assert!(absurd_stamp(&Time { sec: 1_700_000_100, nanosec: 0 }, now).is_none());
        assert!(absurd_stamp(&Time { sec: 1, nanosec: 1_000_000_000 }, now).unwrap().contains("nanosec 1000000000"));
        assert!(absurd_stamp(&Time { sec: -5, nanosec: 0 }, now).unwrap().contains("before 1970"));
        let far = absurd_stamp(&Time { sec: i32::MAX, nanosec: 0 }, now).unwrap();
        assert!(far.contains("days ahead of the node's clock"), "{far}");
    }
}
