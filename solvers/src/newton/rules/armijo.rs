//! `newton-ls`: damped Newton with a backtracking (Armijo) line search.

use nalgebra::DVector;

use handforce_problems::{InternalForceProblem, Outcome};

use super::super::{decrement_small, NewtonPoint, NewtonWorkspace, Step, StepRule, FLOOR_TOLERANCE};
use crate::settings::{open_interval, positive, SettingsError};

/// Damped Newton (Nocedal and Wright, the paper's ref. \[20\], alg. 3.1 with Newton
/// directions): `y+ = y + t d`, `d = -H^-1 g`, t the first of 1, b, b^2, ... with
/// `V(y + t d) <= V(y) - c1 t lambda^2` (the Armijo condition). V is convex and C2, so this
/// converges globally, and quadratically once full steps are accepted. Defaults: decrement
/// tolerance 1e-12, 100 iterations.
///
/// When no step down to `min_step` decreases V measurably (the floating-point floor of V),
/// the solve ends: converged if the decrement is already small in a looser sense
/// (`lambda^2/2 <= 1e-8 max(1, |V|)`), otherwise a numerical error (a bad direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Armijo {
    /// Sufficient-decrease constant c1 of the Armijo condition, in (0, 1). Default 1e-4.
    pub armijo: f64,
    /// Backtracking factor b in (0, 1). Default 0.5.
    pub backtrack: f64,
    /// Smallest step tried before giving up, in (0, 1). Default 1e-10.
    pub min_step: f64,
}

impl Default for Armijo {
    fn default() -> Self {
        Self::defaults()
    }
}

impl StepRule for Armijo {
    const SOLVER: &'static str = "newton-ls";
    const TOLERANCE: f64 = 1e-12;
    const MAX_ITERATIONS: usize = 100;
    type State = ();

    fn defaults() -> Self {
        Self { armijo: 1e-4, backtrack: 0.5, min_step: 1e-10 }
    }

    fn validate(&self) -> Result<(), SettingsError> {
        open_interval("armijo", self.armijo, 0.0, 1.0)?;
        open_interval("backtrack", self.backtrack, 0.0, 1.0)?;
        positive("min_step", self.min_step)?;
        open_interval("min_step", self.min_step, 0.0, 1.0)
    }

    fn start(&self) {}

    fn step(
        &self,
        _: &mut (),
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        p: NewtonPoint,
    ) -> Step {
        // at most ceil(log(min_step) / log(backtrack)) trials: backtrack < 1 and min_step > 0
        let mut t = 1.0;
        loop {
            ws.trial.copy_from(y);
            ws.trial.axpy(t, &ws.d, 1.0);
            let v = problem.value(&ws.trial, &mut ws.cost);
            if v.is_finite() && v <= p.value - self.armijo * t * p.lambda2 {
                y.copy_from(&ws.trial);
                return Step::Taken;
            }
            t *= self.backtrack;
            if t < self.min_step {
                return Step::Stop(if decrement_small(p.lambda2, p.value, FLOOR_TOLERANCE) {
                    Outcome::Converged
                } else {
                    Outcome::NumericalError
                });
            }
        }
    }

    fn describe(&self) -> Vec<(&'static str, String)> {
        vec![
            ("armijo", self.armijo.to_string()),
            ("backtrack", self.backtrack.to_string()),
            ("min_step", format!("{:e}", self.min_step)),
        ]
    }
}
