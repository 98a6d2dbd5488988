//! Typed errors of the problem layer. Every message is one line and names the field.
//! Errors of the mechanics (rigid-body dynamics, rolling contact, surfaces) keep their own
//! types inside [`ProblemError`]; [`ProblemError::in_field`] and
//! [`ProblemError::in_context`] say where they happened.

use std::sync::Arc;

use thiserror::Error;

use crate::mechanics::dynamics::DynamicsError;
use crate::mechanics::rolling::RollingError;
use crate::mechanics::surface::SurfaceError;

/// What can be wrong with a problem, an instance file or a mechanism.
#[derive(Debug, Error, Clone)]
pub enum ProblemError {
    /// The text is not JSON (or TOML) of the expected shape (`path` is the path of the
    /// offending value in the document, e.g. `contacts[2].mu` or `fingers[1].base`, or
    /// empty when the text does not parse at all).
    #[error("malformed{}: {message}", if path.is_empty() { String::new() } else { format!(" at `{path}`") })]
    Malformed {
        /// Path of the offending value in the document.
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
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error (shared, so that the error stays `Clone`).
        #[source]
        source: Arc<std::io::Error>,
    },
    /// Rigid-body dynamics failed (an inertia that is not positive definite, a non-finite
    /// state, a bad step size).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Rolling-contact kinematics failed (no contact point, non-finite coordinates).
    #[error(transparent)]
    Rolling(#[from] RollingError),
    /// A surface is invalid or singular where it was evaluated.
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    /// An error about the field `field` (of a hand file, say), e.g. a contact of
    /// `connections[3] (finger1/mcp)` that cannot be found.
    #[error("field `{field}`: {source}")]
    InField {
        /// The field.
        field: String,
        /// What went wrong there.
        source: Box<ProblemError>,
    },
    /// An error in the file `path` (at line `line` of a JSON-lines file): a malformed or
    /// invalid instance among many names its file.
    #[error("{path}{}: {source}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    InFile {
        /// The file.
        path: String,
        /// The 1-based line, for JSON-lines files.
        line: Option<usize>,
        /// What is wrong there.
        source: Box<ProblemError>,
    },
    /// An error deep in a run, with where it happened (`closed loop, tick 12, t = 0.0240 s`).
    #[error("{source} ({context})")]
    InContext {
        /// Where.
        context: String,
        /// What went wrong there.
        source: Box<ProblemError>,
    },
}

impl ProblemError {
    /// Shorthand for [`ProblemError::Invalid`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid { field: field.into(), reason: reason.into() }
    }

    /// Shorthand for [`ProblemError::Io`]: `source` happened on `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io { path: path.display().to_string(), source: Arc::new(source) }
    }

    /// The same error about the field `field` (the error itself kept, with its type).
    pub fn in_field(self, field: impl Into<String>) -> Self {
        Self::InField { field: field.into(), source: Box::new(self) }
    }

    /// The same error in the file `path` (at `line`, 1-based, of a JSON-lines file). An
    /// I/O error, which names its file already, is returned as it is.
    pub fn in_file(self, path: &std::path::Path, line: Option<usize>) -> Self {
        match self {
            io @ Self::Io { .. } => io,
            other => Self::InFile { path: path.display().to_string(), line, source: Box::new(other) },
        }
    }

    /// The same error with `context` (e.g. `closed loop, tick 12, t = 0.0240 s`) appended:
    /// geometry, rank and dynamics failures deep in a run then say where they happened. The
    /// error itself is kept, with its type.
    pub fn in_context(self, context: &str) -> Self {
        Self::InContext { context: context.to_string(), source: Box::new(self) }
    }

    /// The error under every [`ProblemError::InContext`] wrapper (itself when there is none):
    /// the typed reason, for callers that match on it.
    pub fn innermost(&self) -> &ProblemError {
        match self {
            Self::InContext { source, .. } => source.innermost(),
            other => other,
        }
    }
}
