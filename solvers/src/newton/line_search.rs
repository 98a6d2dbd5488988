//! `newton-ls`: damped Newton with a backtracking (Armijo) line search.

use nalgebra::DVector;

use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Solution};

use super::{decrement_small, solve_with, NewtonReport, NewtonWorkspace};

/// Settings of [`NewtonLineSearch`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearchSettings {
    /// Sufficient-decrease constant c1 of the Armijo condition. Default 1e-4.
    pub armijo: f64,
    /// Backtracking factor in (0, 1). Default 0.5.
    pub backtrack: f64,
    /// Smallest step tried before giving up. Default 1e-10.
    pub min_step: f64,
    /// Stop when `lambda^2 / 2 <= tolerance * max(1, |V|)`. Default 1e-12.
    pub tolerance: f64,
    /// Iteration limit. Default 100.
    pub max_iterations: usize,
}

impl Default for LineSearchSettings {
    fn default() -> Self {
        Self { armijo: 1e-4, backtrack: 0.5, min_step: 1e-10, tolerance: 1e-12, max_iterations: 100 }
    }
}

/// Damped Newton (Nocedal and Wright, the paper's ref. [20], alg. 3.1 with Newton
/// directions): `y+ = y + t d`, `d = -H^-1 g`, t the first of 1, b, b^2, ... with
/// `V(y + t d) <= V(y) - c1 t lambda^2`. V is convex and C2, so this converges globally,
/// and quadratically once full steps are accepted.
#[derive(Debug, Clone, Default)]
pub struct NewtonLineSearch {
    /// Settings.
    pub settings: LineSearchSettings,
    workspace: Option<NewtonWorkspace>,
}

impl NewtonLineSearch {
    /// Registry name.
    pub const NAME: &'static str = "newton-ls";

    /// A solver with the given settings.
    pub fn new(settings: LineSearchSettings) -> Self {
        Self { settings, workspace: None }
    }

    /// Iterate from `y` (overwritten with the result). Allocates nothing.
    pub fn solve_in_place(
        settings: &LineSearchSettings,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
    ) -> NewtonReport {
        let mut last =
            NewtonReport { outcome: Outcome::MaxIterations, iterations: 0, value: f64::NAN, lambda2: f64::NAN };
        for k in 0..=settings.max_iterations {
            let Some(p) = ws.newton_point(problem, y) else {
                return NewtonReport {
                    outcome: Outcome::NumericalError,
                    iterations: k,
                    value: f64::NAN,
                    lambda2: f64::NAN,
                };
            };
            last = NewtonReport { outcome: Outcome::MaxIterations, iterations: k, value: p.value, lambda2: p.lambda2 };
            if decrement_small(p.lambda2, p.value, settings.tolerance) {
                last.outcome = Outcome::Converged;
                return last;
            }
            if k == settings.max_iterations {
                break;
            }
            let mut t = 1.0;
            let accepted = loop {
                ws.trial.copy_from(y);
                ws.trial.axpy(t, &ws.d, 1.0);
                let v = problem.value(&ws.trial, &mut ws.cost);
                if v.is_finite() && v <= p.value - settings.armijo * t * p.lambda2 {
                    break true;
                }
                t *= settings.backtrack;
                if t < settings.min_step {
                    break false;
                }
            };
            if !accepted {
                // No decrease is measurable any more: we are at the floating-point floor of V.
                // Accept the point as converged only if the decrement is already small in a
                // looser sense; otherwise the direction is bad (numerical trouble).
                last.outcome = if decrement_small(p.lambda2, p.value, 1e-8) {
                    Outcome::Converged
                } else {
                    Outcome::NumericalError
                };
                return last;
            }
            y.copy_from(&ws.trial);
        }
        last
    }
}

impl ForceSolver for NewtonLineSearch {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn solve(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Solution {
        let settings = self.settings;
        solve_with(Self::NAME, &mut self.workspace, problem, start, |ws, p, y| {
            Self::solve_in_place(&settings, ws, p, y)
        })
    }
}
