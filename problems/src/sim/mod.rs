//! The closed loop of sections V-VI: the task ([`task`]: reference ellipse, differential
//! IK, computed torque), the simulated plant ([`plant`]), the controller's step
//! ([`controller`]), the loop that runs them ([`closed_loop`]) and what it records
//! ([`recording`]).

pub mod closed_loop;
pub mod controller;
pub mod plant;
pub mod recording;
pub mod task;

pub use closed_loop::{simulate, SimulationOptions};
pub use recording::{ContactEvents, Recording, ReferenceTick, RunSummary, TickRecord, WorstTick, REFERENCE_TIGHTEST};
