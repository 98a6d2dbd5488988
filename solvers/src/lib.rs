//! # handforce-solvers
//!
//! Implementations of [`handforce_problems::ForceSolver`]: the Newton family that minimises
//! the barrier cost V directly (the paper's flow of eq. (32), line-search and trust-region
//! Newton), the exact conic form of min V and the max-margin SOCP in Clarabel, and (feature
//! `osqp`) a classical QP baseline in OSQP. [`registry`] finds them by name.
//! [`alloc_count`] counts heap allocations (install its allocator in a binary) to show that
//! the Newton solves allocate nothing.

pub use handforce_problems::alloc_count;
pub mod clarabel;
pub mod newton;
pub mod qp;
pub mod registry;
pub mod settings;

/// The table of built-in solvers, [`BUILTIN`]: the solver families of the folders above
/// (`families`, in listing order), then the one-file solvers (`files`): a line
/// `module::Type` there declares `pub mod module;` (the file `solvers/src/module.rs`) and
/// adds the row [`registry::entry::<module::Type>()`](registry::entry). Adding a solver is
/// its file and its line.
macro_rules! builtin_solvers {
    (
        families: [$($(#[$fattr:meta])* $family:path),* $(,)?],
        files: [$($(#[$attr:meta])* $module:ident :: $ty:ident),* $(,)?] $(,)?
    ) => {
        $($(#[$attr])* pub mod $module;)*

        /// Every solver compiled into this build, in listing order.
        pub const BUILTIN: &[registry::SolverEntry] = &[
            $($(#[$fattr])* registry::entry::<$family>(),)*
            $($(#[$attr])* registry::entry::<$module::$ty>(),)*
        ];
    };
}

builtin_solvers! {
    families: [
        newton::NewtonFlow,
        newton::NewtonLineSearch,
        newton::NewtonTrustRegion,
        clarabel::ClarabelSocp,
        clarabel::ClarabelMargin,
        clarabel::ClarabelQp,
        #[cfg(feature = "osqp")]
        qp::osqp::OsqpQp,
    ],
    files: [
        bfgs::Bfgs,
    ],
}

pub use clarabel::{ClarabelMargin, ClarabelSocp};
pub use newton::{NewtonFlow, NewtonLineSearch, NewtonTrustRegion};
#[cfg(feature = "osqp")]
pub use qp::osqp::OsqpQp;
