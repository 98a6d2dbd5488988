//! # handforce-problems
//!
//! The mechanics and the problem layer of handforce (Gabiccini, Branchetti, Bicchi,
//! "Dynamic Optimization of Tendon Tensions in Biomorphically Designed Hands with Rolling
//! Constraints"), in rooms that follow the pipeline:
//!
//! | room | what | paper |
//! |---|---|---|
//! | [`mechanics`] | SE(3), surfaces, rolling contact, connections, tendons, the assembled grasp map, the force distribution (G_K^R, E), rigid-body dynamics | sections II-III |
//! | [`hand`] | the hand file: parse, validate, build a mechanism at any state | section VI |
//! | [`sim`] | the task (ellipse, differential IK, computed torque) and the closed loop | section V |
//! | [`problem`] | the barrier, the internal-force problem and its cost evaluator, its exact conic form, the instance file, the solver trait | section IV |
//! | [`sets`] | built-in problem sets that need no solver | |

pub mod alloc_count;
pub mod bounds;
pub mod error;
pub mod hand;
pub mod io;
pub mod mechanics;
pub mod number;
pub mod problem;
pub mod sets;
pub mod sim;
pub mod stats;

pub use error::ProblemError;
pub use problem::solver::{
    take_start, Deadline, ForceSolver, Harness, LimitsError, Outcome, Run, RunLimits, Solution, SolveLimits, Start,
    Status, WarmChain,
};
pub use problem::{ContactLimits, InternalForceProblem, ProblemData, Provenance, Stiffness, TendonLimits};
