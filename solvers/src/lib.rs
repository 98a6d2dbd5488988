//! # handforce-solvers
//!
//! Implementations of [`handforce_problems::ForceSolver`]: the Newton family that minimises
//! the barrier cost V directly (the paper's flow of eq. (32), line-search and trust-region
//! Newton), the exact conic form of min V and the max-margin SOCP in Clarabel, and (feature
//! `osqp`) a classical QP baseline in OSQP. [`registry`] finds them by name.

pub mod clarabel_margin;
pub mod clarabel_socp;
pub mod newton;
#[cfg(feature = "osqp")]
pub mod osqp_qp;
pub mod registry;
