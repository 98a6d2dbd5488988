//! The closed loop of sections V-VI: the task ([`task`]: reference ellipse, differential
//! IK, computed torque), the simulated plant ([`plant`]), the controller's step
//! ([`controller`]), the loop that runs them ([`closed_loop`]), the paper's dynamic
//! optimisation of y by eq. (32) inside that loop ([`flow`]) and what it records
//! ([`recording`]).

pub mod closed_loop;
pub mod controller;
pub mod flow;
pub mod plant;
pub mod recording;
pub mod task;

pub use closed_loop::{simulate, simulate_with_referee, SimulationOptions};
pub use flow::{YLaw, Zeta};
pub use recording::{ContactEvents, Recording, ReferenceTick, RunSummary, TickRecord, WorstTick, REFERENCE_TIGHTEST};
