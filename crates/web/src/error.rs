//! The crate's error type: one line naming what failed and what to do.

/// What can go wrong starting or running the web front.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WebError {
    /// The server could not listen on the address.
    #[error("cannot listen on {addr}: {message}; give another address with --web HOST:PORT (port 0 picks a free one)")]
    Bind {
        /// The address asked for.
        addr: String,
        /// What the operating system said.
        message: String,
    },
    /// The operating system gave no random bytes for the token.
    #[error("no random bytes for the access token: {0}")]
    Random(String),
    /// The server's runtime could not start.
    #[error("the web server's runtime did not start: {0}")]
    Runtime(String),
    /// An image could not be encoded.
    #[error("encoding a {what} image: {message}")]
    Encode {
        /// Colour or depth.
        what: &'static str,
        /// The encoder's message.
        message: String,
    },
}
