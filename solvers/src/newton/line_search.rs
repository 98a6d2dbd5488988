//! `newton-ls`: damped Newton with a backtracking (Armijo) line search.

use nalgebra::DVector;

use handforce_problems::{InternalForceProblem, Outcome};

use super::{decrement_small, impl_force_solver, iterate, NewtonReport, NewtonWorkspace, Step};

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

/// Damped Newton (Nocedal and Wright, the paper's ref. \[20\], alg. 3.1 with Newton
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
        iterate(settings.tolerance, settings.max_iterations, ws, problem, y, |ws, y, p| {
            let mut t = 1.0;
            loop {
                ws.trial.copy_from(y);
                ws.trial.axpy(t, &ws.d, 1.0);
                let v = problem.value(&ws.trial, &mut ws.cost);
                if v.is_finite() && v <= p.value - settings.armijo * t * p.lambda2 {
                    y.copy_from(&ws.trial);
                    return Step::Taken;
                }
                t *= settings.backtrack;
                if t < settings.min_step {
                    // No decrease is measurable any more: the floating-point floor of V.
                    // Converged only if the decrement is already small in a looser sense;
                    // otherwise the direction is bad (numerical trouble).
                    return Step::Stop(if decrement_small(p.lambda2, p.value, 1e-8) {
                        Outcome::Converged
                    } else {
                        Outcome::NumericalError
                    });
                }
            }
        })
    }
}

impl_force_solver!(NewtonLineSearch);
