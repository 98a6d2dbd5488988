//! # handforce
//!
//! Force distribution of tendon-driven robotic hands with rolling joints (Gabiccini,
//! Branchetti, Bicchi): the verbs of the command line as library functions, the exporters,
//! the benchmark harness and the report, on top of [`handforce_problems`] (mechanics, the
//! internal-force problem, the solver trait) and [`handforce_solvers`] (Newton family,
//! Clarabel, OSQP, the solver table).
//!
//! | module | what |
//! |---|---|
//! | [`sets`] | the one table of built-in problem sets |
//! | [`select`] | what a target on the command line names |
//! | [`solve`], [`export`], [`bench`](mod@bench), [`record`], [`job`], [`score`], [`hand`] | the verbs `solve`, `export`, `bench`, `record`, `report`, `score`, `hand` |
//! | [`report`] | the SVG figures and index pages |
//! | [`output`] | the JSON rows of `solve --json` |
//! | [`error`], [`progress`] | the one error type, progress reporting |
//! | [`cli`] | clap and exit codes, nothing else |

pub mod bench;
pub mod budget;
pub mod cli;
pub mod dynamic;
pub mod error;
pub mod export;
pub mod hand;
pub mod job;
pub mod judge;
pub mod npz;
pub mod output;
pub mod overview;
pub mod peak;
pub mod progress;
pub mod record;
pub mod report;
pub mod score;
pub mod select;
pub mod sets;
pub mod solve;

pub use error::Error;
pub use handforce_problems as problems;
pub use handforce_solvers as solvers;
