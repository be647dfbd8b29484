//! Why a node could not start, stopped, or rejected an input.

use crate::GuardError;

/// A node's errors; each message names what failed and what to do.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// The network namespace has a route out (DDS would reach the machine's network).
    #[error(transparent)]
    Network(#[from] GuardError),
    /// A setting or a ROS argument is unusable.
    #[error("{what}: {message}")]
    Config {
        /// The file, argument or setting.
        what: String,
        /// What is wrong and what to give instead.
        message: String,
    },
    /// DDS could not create a participant, topic, reader or writer.
    #[error("DDS: {what}: {message}")]
    Dds {
        /// What was being created.
        what: String,
        /// The DDS library's error.
        message: String,
    },
    /// The robot's stack could not be built.
    #[error("{0}")]
    Stack(String),
    /// An input message the node does not act on, and why (the node goes on).
    #[error("{what}: {reason}")]
    Rejected {
        /// The input (a click, a trajectory).
        what: String,
        /// Why it was rejected and what would be taken instead.
        reason: String,
    },
}
