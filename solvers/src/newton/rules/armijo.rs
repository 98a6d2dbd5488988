//! `newton-ls`: damped Newton with a backtracking (Armijo) line search.

use nalgebra::DVector;

use handforce_problems::problem::CostWorkspace;
use handforce_problems::InternalForceProblem;

use super::super::{floor_stop, NewtonPoint, NewtonWorkspace, Step, StepRule};
use crate::settings::{open_interval, positive, SettingsError};

/// Damped Newton (Nocedal and Wright, the paper's ref. \[20\], alg. 3.1 with Newton
/// directions): `y+ = y + t d`, `d = -H^-1 g`, t the first of 1, b, b^2, ... with
/// `V(y + t d) <= V(y) - c1 t lambda^2` (the Armijo condition). V is convex and C2, so this
/// converges globally, and quadratically once full steps are accepted.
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
        Self { armijo: 1e-4, backtrack: 0.5, min_step: 1e-10 }
    }
}

impl Armijo {
    /// Backtrack along the direction `d` from `y`, where V is `value` and its directional
    /// derivative is `-slope` (`slope = lambda^2` for a Newton direction, `-g^T d` for any
    /// descent direction): the first `t` of 1, b, b^2, ... down to `min_step` with
    /// `V(y + t d) <= value - armijo t slope`, or `None`. The accepted point is left in
    /// `trial`; `cost` is the evaluator's scratch. Allocates nothing; at most
    /// `ceil(log(min_step) / log(b))` values of V. Any descent method can use it.
    #[allow(clippy::too_many_arguments)]
    pub fn search(
        &self,
        problem: &InternalForceProblem,
        y: &DVector<f64>,
        d: &DVector<f64>,
        value: f64,
        slope: f64,
        trial: &mut DVector<f64>,
        cost: &mut CostWorkspace,
    ) -> Option<f64> {
        let mut t = 1.0;
        while t >= self.min_step {
            trial.copy_from(y);
            trial.axpy(t, d, 1.0);
            let v = problem.value(trial, cost);
            if v.is_finite() && v <= value - self.armijo * t * slope {
                return Some(t);
            }
            t *= self.backtrack;
        }
        None
    }
}

impl StepRule for Armijo {
    type State = ();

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
        if self.search(problem, y, &ws.d, p.value, p.lambda2, &mut ws.trial, &mut ws.cost).is_some() {
            y.copy_from(&ws.trial);
            Step::Taken
        } else {
            floor_stop(p)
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
