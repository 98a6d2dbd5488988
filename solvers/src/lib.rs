//! # handforce-solvers
//!
//! Implementations of [`handforce_problems::ForceSolver`]: the Newton family that minimises
//! the barrier cost V directly (the paper's flow of eq. (32), line-search and trust-region
//! Newton), the exact conic form of min V and the max-margin SOCP in Clarabel, and (feature
//! `osqp`) a classical QP baseline in OSQP. [`registry`] finds them by name.
//! [`alloc_count`] counts heap allocations (install its allocator in a binary) to show that
//! the Newton solves allocate nothing.

pub mod alloc_count;
pub mod clarabel;
pub mod newton;
pub mod qp;
pub mod registry;
pub mod settings;

pub use clarabel::{ClarabelMargin, ClarabelSocp};
pub use newton::{NewtonFlow, NewtonLineSearch, NewtonTrustRegion};
#[cfg(feature = "osqp")]
pub use qp::osqp::OsqpQp;
