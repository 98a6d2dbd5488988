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

impl NewtonReport {
    /// A numerical failure after `iterations` iterations.
    pub(crate) fn failed(iterations: usize) -> Self {
        Self { outcome: Outcome::NumericalError, iterations, value: f64::NAN, lambda2: f64::NAN }
    }
}

/// What a step rule did with the Newton direction `ws.d` at the current point.
pub(crate) enum Step {
    /// `y` was moved; evaluate again.
    Taken,
    /// Stop here with this outcome.
    Stop(Outcome),
}

/// The loop shared by the step-size variants: evaluate V, g, H and the Newton direction,
/// stop on the decrement test or the iteration limit, otherwise let `step` move `y`.
pub(crate) fn iterate(
    tolerance: f64,
    max_iterations: usize,
    ws: &mut NewtonWorkspace,
    problem: &InternalForceProblem,
    y: &mut DVector<f64>,
    mut step: impl FnMut(&mut NewtonWorkspace, &mut DVector<f64>, workspace::NewtonPoint) -> Step,
) -> NewtonReport {
    let mut k = 0;
    loop {
        let Some(p) = ws.newton_point(problem, y) else {
            return NewtonReport::failed(k);
        };
        let report = |outcome| NewtonReport { outcome, iterations: k, value: p.value, lambda2: p.lambda2 };
        if decrement_small(p.lambda2, p.value, tolerance) {
            return report(Outcome::Converged);
        }
        if k == max_iterations {
            return report(Outcome::MaxIterations);
        }
        if let Step::Stop(outcome) = step(ws, y, p) {
            return report(outcome);
        }
        k += 1;
    }
}

/// The [`handforce_problems::ForceSolver`] impl of a Newton variant `$ty` with a `settings`
/// field, a `workspace: Option<NewtonWorkspace>` field, `NAME` and `solve_in_place`.
macro_rules! impl_force_solver {
    ($ty:ty) => {
        impl handforce_problems::ForceSolver for $ty {
            fn name(&self) -> &str {
                Self::NAME
            }
            fn solve(
                &mut self,
                problem: &handforce_problems::InternalForceProblem,
                start: Option<&nalgebra::DVector<f64>>,
            ) -> handforce_problems::Solution {
                let settings = self.settings;
                super::solve_with(Self::NAME, &mut self.workspace, problem, start, |ws, p, y| {
                    Self::solve_in_place(&settings, ws, p, y)
                })
            }
        }
    };
}
pub(crate) use impl_force_solver;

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
