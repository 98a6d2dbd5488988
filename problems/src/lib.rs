//! # handforce-problems
//!
//! The mechanics and the problem layer of handforce (Gabiccini, Branchetti, Bicchi,
//! "Dynamic Optimization of Tendon Tensions in Biomorphically Designed Hands with Rolling
//! Constraints"): rigid-body geometry, connections and tendons, the assembled grasp map,
//! the force distribution (G_K^R, E), the barrier of eqs. (28)-(29), the internal-force
//! problem of section IV with its cost evaluator, its exact conic form, the instance file
//! format, the built-in problem sets, and the solver trait.

pub mod barrier;
pub mod conic;
pub mod connection;
pub mod distribution;
pub mod dynamics;
pub mod error;
pub mod geometry;
pub mod hand;
pub mod instance;
pub mod mechanism;
pub mod problem;
pub mod rolling;
pub mod sets;
pub mod simulation;
pub mod solver;
pub mod surface;
pub mod synthetic;
pub mod task;
pub mod tendon;

pub use error::ProblemError;
pub use problem::{ContactLimits, InternalForceProblem, ProblemData, Provenance, Stiffness, TendonLimits};
pub use solver::{ForceSolver, Outcome, Solution, Status};
