//! `diagnostic_msgs`: a node's health on `/diagnostics`.

use serde::{Deserialize, Serialize};

use crate::cdr::{ros_message, ros_string};
use crate::std_msgs::Header;

/// `diagnostic_msgs/msg/DiagnosticArray`: the status of one or more parts of the system.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// When the statuses were taken.
    pub header: Header,
    /// One status per part.
    pub status: Vec<DiagnosticStatus>,
}
ros_message!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");

/// `diagnostic_msgs/msg/DiagnosticStatus`: one part's level, message and key values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// [`DiagnosticStatus::OK`], `WARN`, `ERROR` or `STALE`.
    pub level: u8,
    /// The part, as `node: part`.
    #[serde(with = "ros_string")]
    pub name: String,
    /// A one-line summary.
    #[serde(with = "ros_string")]
    pub message: String,
    /// The hardware the part runs on (empty for software).
    #[serde(with = "ros_string")]
    pub hardware_id: String,
    /// The figures behind the summary.
    pub values: Vec<KeyValue>,
}
ros_message!(DiagnosticStatus, "diagnostic_msgs", "DiagnosticStatus");

impl DiagnosticStatus {
    /// All is well.
    pub const OK: u8 = 0;
    /// Something is off but the part works.
    pub const WARN: u8 = 1;
    /// The part does not work.
    pub const ERROR: u8 = 2;
    /// No news for too long.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    /// What the value is.
    #[serde(with = "ros_string")]
    pub key: String,
    /// The value, as text.
    #[serde(with = "ros_string")]
    pub value: String,
}
ros_message!(KeyValue, "diagnostic_msgs", "KeyValue");
