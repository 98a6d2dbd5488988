//! The step rules of the Newton family: a fixed step ([`FixedStep`], the paper's flow),
//! backtracking on the Armijo condition ([`Armijo`]), and a trust region with the dogleg
//! subproblem ([`Dogleg`]).

mod armijo;
mod dogleg;
mod fixed;

pub use armijo::Armijo;
pub use dogleg::Dogleg;
pub use fixed::FixedStep;
