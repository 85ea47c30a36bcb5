//! Errors of the engine. Each variant maps to one stable C status code in `ffi::status`.

use std::fmt;

/// Everything that can go wrong in the engine, with a human-readable message.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// A configuration or input value is NaN, infinite, out of range or inconsistent.
    InvalidArgument(String),
    /// A particle would be placed outside the box (inside a wall or touching the bottom).
    OutsideBox(String),
    /// A particle would overlap a particle that is already there.
    Overlap(String),
    /// The integration went numerically unstable; the world refuses further steps.
    Unstable(String),
    /// A previous call panicked in the middle of an update; the world refuses further steps.
    Poisoned,
}

impl Error {
    /// The message without the category.
    pub fn message(&self) -> &str {
        match self {
            Error::InvalidArgument(m)
            | Error::OutsideBox(m)
            | Error::Overlap(m)
            | Error::Unstable(m) => m,
            Error::Poisoned => "the simulation panicked earlier and is poisoned",
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = match self {
            Error::InvalidArgument(_) => "invalid argument",
            Error::OutsideBox(_) => "particle outside the box",
            Error::Overlap(_) => "particles overlap",
            Error::Unstable(_) => "numerically unstable",
            Error::Poisoned => "poisoned",
        };
        write!(f, "{kind}: {}", self.message())
    }
}

impl std::error::Error for Error {}

/// Result type of the engine.
pub type Result<T> = std::result::Result<T, Error>;

/// Fails with `InvalidArgument` unless `value` is finite.
pub(crate) fn require_finite(name: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} must be finite, got {value}"
        )))
    }
}

/// Fails unless `value` is finite and strictly positive.
pub(crate) fn require_positive(name: &str, value: f64) -> Result<()> {
    require_finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} must be > 0, got {value}"
        )))
    }
}

/// Fails unless `value` is finite and not negative.
pub(crate) fn require_non_negative(name: &str, value: f64) -> Result<()> {
    require_finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} must be >= 0, got {value}"
        )))
    }
}

/// Fails unless `lo <= value <= hi` (and finite).
pub(crate) fn require_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    require_finite(name, value)?;
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} must lie in [{lo}, {hi}], got {value}"
        )))
    }
}
