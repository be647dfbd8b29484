//! `builtin_interfaces`: time stamps and durations.

use serde::{Deserialize, Serialize};

use crate::cdr::ros_message;

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch (or since start, in sim).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
pub struct Time {
    /// The seconds component, valid over all `int32` values.
    pub sec: i32,
    /// The nanoseconds component, in `[0, 1e9)`.
    pub nanosec: u32,
}
ros_message!(Time, "builtin_interfaces", "Time");

impl Time {
    /// The stamp `nanoseconds` after the epoch (negative before it).
    ///
    /// ```
    /// let t = rung_msgs::builtin_interfaces::Time::from_nanos(-1);
    /// assert_eq!((t.sec, t.nanosec, t.as_nanos()), (-1, 999_999_999, -1));
    /// ```
    pub fn from_nanos(nanoseconds: i64) -> Self {
        Time {
            sec: nanoseconds.div_euclid(1_000_000_000) as i32,
            nanosec: nanoseconds.rem_euclid(1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the epoch.
    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }

    /// Seconds since the epoch.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// `builtin_interfaces/msg/Duration`: a signed span of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
pub struct Duration {
    /// The seconds component, valid over all `int32` values (negative for a negative span).
    pub sec: i32,
    /// The nanoseconds component, in `[0, 1e9)`, added to `sec`.
    pub nanosec: u32,
}
ros_message!(Duration, "builtin_interfaces", "Duration");

impl Duration {
    /// The duration of `seconds` (rounded to the nanosecond).
    ///
    /// ```
    /// let d = rung_msgs::builtin_interfaces::Duration::from_secs_f64(1.5);
    /// assert_eq!((d.sec, d.nanosec), (1, 500_000_000));
    /// ```
    pub fn from_secs_f64(seconds: f64) -> Self {
        let nanos = (seconds * 1e9).round() as i64;
        Duration { sec: nanos.div_euclid(1_000_000_000) as i32, nanosec: nanos.rem_euclid(1_000_000_000) as u32 }
    }

    /// The duration in seconds.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}
