//! The Newton family: three ways to minimise the barrier cost V(y) of eq. (30), all on the
//! same [`NewtonWorkspace`] and the same evaluator (`InternalForceProblem::value_grad_hess`).
//!
//! | name | method | converges to |
//! |---|---|---|
//! | `newton-flow` | the paper's eq. (32) discretised: `y+ = y - zeta H^-1 g`, fixed zeta | a neighbourhood of y* (see [`NewtonFlow`]) |
//! | `newton-ls` | damped Newton, backtracking Armijo line search | y* (quadratically near it) |
//! | `newton-tr` | trust-region Newton with a dogleg step | y* |
//!
//! Every variant stops on the Newton decrement: `lambda^2 / 2 = g^T H^-1 g / 2 <=
//! tolerance * max(1, |V|)`. For a locally quadratic V, `lambda^2 / 2` equals `V(y) - V*`,
//! so the tolerance is a relative optimality gap.
//! Each solver keeps its workspace between calls; a solve on a problem of the same structure
//! as the previous one allocates nothing inside [`NewtonFlow::solve_in_place`] and its siblings.

mod flow;
pub mod linalg;
mod line_search;
mod trust_region;
mod workspace;

use std::time::Instant;

use nalgebra::DVector;

use handforce_problems::{InternalForceProblem, Outcome, Solution};

pub use flow::{FlowSettings, NewtonFlow};
pub use line_search::{LineSearchSettings, NewtonLineSearch};
pub use trust_region::{NewtonTrustRegion, TrustRegionSettings};
pub use workspace::NewtonWorkspace;

/// How an in-place Newton solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonReport {
    /// Converged, MaxIterations or NumericalError.
    pub outcome: Outcome,
    /// Newton iterations taken (Hessian factorisations).
    pub iterations: usize,
    /// V at the returned y.
    pub value: f64,
    /// Newton decrement squared at the last evaluation.
    pub lambda2: f64,
}

/// The decrement stopping test shared by the family.
#[inline]
pub(crate) fn decrement_small(lambda2: f64, value: f64, tolerance: f64) -> bool {
    0.5 * lambda2 <= tolerance * value.abs().max(1.0)
}

/// Run one in-place Newton variant behind the [`handforce_problems::ForceSolver`] interface:
/// (re)build the workspace when the structure changed (timed as setup), start from `start`
/// or y = 0 (fbar = f_p), time the solve, and judge the result with `Solution::assess`.
pub(crate) fn solve_with<F>(
    name: &str,
    slot: &mut Option<NewtonWorkspace>,
    problem: &InternalForceProblem,
    start: Option<&DVector<f64>>,
    run: F,
) -> Solution
where
    F: FnOnce(&mut NewtonWorkspace, &InternalForceProblem, &mut DVector<f64>) -> NewtonReport,
{
    let t0 = Instant::now();
    if !slot.as_ref().is_some_and(|ws| ws.fits(problem)) {
        *slot = Some(NewtonWorkspace::new(problem));
    }
    let ws = slot.as_mut().expect("workspace was just built");
    let mut y = match start {
        Some(s) if s.len() == problem.dim() && s.iter().all(|v| v.is_finite()) => s.clone(),
        _ => DVector::zeros(problem.dim()),
    };
    let setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let report = run(ws, problem, &mut y);
    let solve = t1.elapsed().as_secs_f64();
    Solution::assess(name, problem, report.outcome, y, report.iterations, setup, solve)
}
