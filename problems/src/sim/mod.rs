//! The closed loop of sections V-VI: the task ([`task`]: reference ellipse, differential
//! IK, computed torque) and the simulated hand under the controller ([`closed_loop`]).

pub mod closed_loop;
pub mod task;

pub use closed_loop::*;
