//! # handforce
//!
//! Force distribution of tendon-driven robotic hands with rolling joints (Gabiccini,
//! Branchetti, Bicchi): the command line, exporters and the benchmark harness on top of
//! [`handforce_problems`] (mechanics, the internal-force problem, the solver trait) and
//! [`handforce_solvers`] (Newton family, Clarabel, OSQP).

pub mod bench;
pub mod cli;
pub mod export;
pub mod job;
pub mod output;
pub mod record;
pub mod report;
pub mod select;

pub use handforce_problems as problems;
pub use handforce_solvers as solvers;
