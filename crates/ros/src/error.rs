//! Why a node could not start or stopped.

use crate::GuardError;

/// A node's errors; each message names what failed and what to do.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Network(#[from] GuardError),
    #[error("{what}: {message}")]
    Config { what: String, message: String },
    #[error("DDS: {what}: {message}")]
    Dds { what: String, message: String },
    #[error("{0}")]
    Stack(String),
}
