//! Typed errors of the problem layer. Every message is one line and names the field.

use thiserror::Error;

/// What can be wrong with a problem, an instance file or a mechanism.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ProblemError {
    /// The text is not JSON of the expected shape (`path` is the JSON path, or empty).
    #[error("malformed instance at `{path}`: {message}")]
    Malformed {
        /// JSON path of the offending value.
        path: String,
        /// What the parser said.
        message: String,
    },
    /// `format` is not "handforce.instance".
    #[error("field `format`: expected \"handforce.instance\", found {found:?}")]
    Format {
        /// The format string found.
        found: String,
    },
    /// `version` is not 1.
    #[error("field `version`: expected 1, found {found}")]
    Version {
        /// The version found.
        found: i64,
    },
    /// A number is NaN or infinite.
    #[error("field `{field}`: not a finite number ({value})")]
    NonFinite {
        /// Field path.
        field: String,
        /// The value found.
        value: f64,
    },
    /// An index points outside fbar.
    #[error("field `{field}`: index {index} out of range for fbar of length {len}")]
    IndexOutOfRange {
        /// Field path.
        field: String,
        /// The index found.
        index: usize,
        /// Length of fbar.
        len: usize,
    },
    /// A dimension does not match.
    #[error("field `{field}`: expected {expected}, found {found}")]
    Dimension {
        /// Field path.
        field: String,
        /// What was expected.
        expected: String,
        /// What was found.
        found: String,
    },
    /// A value is out of its admissible range.
    #[error("field `{field}`: {reason}")]
    Invalid {
        /// Field path.
        field: String,
        /// Why it is wrong.
        reason: String,
    },
    /// A matrix that must have full rank does not (within the documented tolerance).
    #[error("field `{field}`: rank {rank} < {expected} (tolerance {tolerance:e})")]
    RankDeficient {
        /// Which matrix.
        field: String,
        /// Numerical rank found.
        rank: usize,
        /// Rank required.
        expected: usize,
        /// Relative singular-value tolerance used.
        tolerance: f64,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
}

impl ProblemError {
    /// Shorthand for [`ProblemError::Invalid`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid { field: field.into(), reason: reason.into() }
    }

    /// The same error with `context` (e.g. `closed loop, tick 12, t = 0.0240 s`) appended to
    /// its reason: geometry and rank failures deep in a run then say where they happened. A
    /// rank deficiency becomes [`ProblemError::Invalid`] (its numbers kept in the text); other
    /// kinds are returned unchanged.
    pub fn in_context(self, context: &str) -> Self {
        match self {
            Self::Invalid { field, reason } => Self::Invalid { field, reason: format!("{reason} ({context})") },
            Self::RankDeficient { field, rank, expected, tolerance } => Self::Invalid {
                field,
                reason: format!("rank {rank} < {expected} (tolerance {tolerance:e}) ({context})"),
            },
            other => other,
        }
    }
}
