//! Settings checked where they are built: a value out of its range is a [`SettingsError`]
//! naming the setting, never a loop that does not end or a panic deep in a solve.

use thiserror::Error;

/// A setting out of its admissible range.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("setting `{field}`: {reason}")]
pub struct SettingsError {
    /// Name of the setting, e.g. `backtrack`.
    pub field: &'static str,
    /// Why it is wrong, with the value found.
    pub reason: String,
}

impl SettingsError {
    /// An error for `field`.
    pub fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self { field, reason: reason.into() }
    }
}

/// `v` finite and `> 0`.
pub fn positive(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SettingsError::new(field, format!("must be finite and > 0, found {v}")))
    }
}

/// `v` finite and `>= 0`.
pub fn nonnegative(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SettingsError::new(field, format!("must be finite and >= 0, found {v}")))
    }
}

/// `v` in the open interval `(lo, hi)`.
pub fn open_interval(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), SettingsError> {
    if v > lo && v < hi {
        Ok(())
    } else {
        Err(SettingsError::new(field, format!("must be in ({lo}, {hi}), found {v}")))
    }
}

/// `n >= 1`.
pub fn at_least_one(field: &'static str, n: usize) -> Result<(), SettingsError> {
    if n >= 1 {
        Ok(())
    } else {
        Err(SettingsError::new(field, "must be >= 1, found 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert!(positive("a", 1e-300).is_ok());
        for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(positive("a", v).is_err(), "{v}");
        }
        assert!(nonnegative("a", 0.0).is_ok());
        assert!(nonnegative("a", f64::NAN).is_err());
        assert!(open_interval("b", 0.5, 0.0, 1.0).is_ok());
        for v in [0.0, 1.0, f64::NAN, 2.0] {
            assert!(open_interval("b", v, 0.0, 1.0).is_err(), "{v}");
        }
        assert_eq!(at_least_one("n", 0).unwrap_err().to_string(), "setting `n`: must be >= 1, found 0");
    }
}
