//! The per-start access token, as Jupyter's: 128 random bits from the operating system, in
//! hex, printed in the URL and required on every request.

use crate::WebError;

/// A secret that the URL carries as `?token=...`.
#[derive(Clone, PartialEq, Eq)]
pub struct AccessToken(String);

impl std::fmt::Debug for AccessToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("AccessToken(..)")
    }
}

impl AccessToken {
    /// A fresh token from the operating system's random source.
    ///
    /// ```
    /// let a = rung_web::AccessToken::generate().unwrap();
    /// let b = rung_web::AccessToken::generate().unwrap();
    /// assert_eq!(a.as_str().len(), 32);
    /// assert_ne!(a, b);
    /// assert!(a.matches(a.as_str()) && !a.matches(b.as_str()) && !a.matches(""));
    /// ```
    pub fn generate() -> Result<Self, WebError> {
        let mut bytes = [0u8; 16];
        getrandom::fill(&mut bytes).map_err(|e| WebError::Random(e.to_string()))?;
        Ok(AccessToken(bytes.iter().map(|b| format!("{b:02x}")).collect()))
    }

    /// The token's text.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether `given` is the token, compared in time independent of where they differ.
    pub fn matches(&self, given: &str) -> bool {
        let (a, b) = (self.0.as_bytes(), given.as_bytes());
        a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
    }
}
