//! The one error type of the `handforce` library and binary. Every variant keeps its
//! source's type; [`Error::exit_code`] is the process exit code the command line uses.

use std::path::PathBuf;

use handforce_problems::io::DirError;
use handforce_problems::ProblemError;
use handforce_solvers::registry::SolverLookupError;
use handforce_solvers::settings::SettingsError;
use thiserror::Error;

use crate::export::ExportError;
use crate::report::ReportError;
use crate::sets::SetError;

/// Exit code of every user error (bad input, unknown name, unwritable output).
pub const EXIT_USAGE: i32 = 2;

/// Exit code when writing the results themselves (standard output) failed.
pub const EXIT_OUTPUT: i32 = 1;

/// Exit code when a verb ran and wrote its output but its results fail the check asked of
/// them: `record --strict` with a tick that is not `optimal`, `score` with no answer that
/// could be judged.
pub const EXIT_BAD_RESULTS: i32 = 3;

/// Why a verb failed. Every message is one line and names the culprit.
#[derive(Debug, Error)]
pub enum Error {
    /// A malformed or invalid instance, hand file, mechanism, or an unknown set.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// An unknown built-in set.
    #[error(transparent)]
    Set(#[from] SetError),
    /// An unknown solver, or a solver list that names none.
    #[error(transparent)]
    Solver(#[from] SolverLookupError),
    /// A solver setting out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// An export failed.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// The report could not be written.
    #[error("report: {0}")]
    Report(#[from] ReportError),
    /// Reading or writing `path` failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An output folder could not be made (or is a file).
    #[error(transparent)]
    Dir(#[from] DirError),
    /// Writing the results to standard output failed (a closed pipe, say).
    #[error("stdout: {0}")]
    Output(std::io::Error),
    /// The output is written but the results are bad ([`EXIT_BAD_RESULTS`]).
    #[error("{0}")]
    BadResults(String),
}

impl Error {
    /// An I/O failure on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }

    /// The process exit code: [`EXIT_OUTPUT`] when standard output failed,
    /// [`EXIT_BAD_RESULTS`] for [`Error::BadResults`], otherwise [`EXIT_USAGE`].
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Output(_) => EXIT_OUTPUT,
            Self::BadResults(_) => EXIT_BAD_RESULTS,
            _ => EXIT_USAGE,
        }
    }
}
