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
/// **Expansion.** When the full step decreases V by more than `EXPANSION_RATIO` times the
/// quadratic model's `lambda^2 / 2`, V is steeper than its model along d and its minimum
/// along the ray lies beyond t = 1: then t = 2, 4, ... up to `expand` are tried while V keeps
/// decreasing, and the best is taken. This is what a barrier `1/(2 s^2)` needs far from y*:
/// a Newton step on it alone moves s to `4 s / 3` (the margin grows by a third per
/// iteration; measured, most of the 26 iterations of a cold paper-ellipse solve), while V
/// decreases along the whole ray. Every accepted step decreases V at least as much as the
/// full step (which satisfies the Armijo condition), so the convergence is unchanged; near
/// y* the decrease matches the model and no expansion is tried.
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
    /// Largest step tried by the expansion, >= 1 (1: no expansion). Default 1024.
    pub expand: f64,
}

/// The full step's decrease over the model's `lambda^2 / 2` beyond which [`Armijo`] tries
/// longer steps (a step on `1/(2 s^2)` alone gives 21/16 = 1.31).
pub const EXPANSION_RATIO: f64 = 1.2;

impl Default for Armijo {
    fn default() -> Self {
        Self { armijo: 1e-4, backtrack: 0.5, min_step: 1e-10, expand: 1024.0 }
    }
}

impl Armijo {
    /// Backtrack along the direction `d` from `y`, where V is `value` and its directional
    /// derivative is `-slope` (`slope = lambda^2` for a Newton direction, `-g^T d` for any
    /// descent direction): the first `t` of 1, b, b^2, ... down to `min_step` with
    /// `V(y + t d) <= value - armijo t slope`, with V there, or `None`. The accepted point is
    /// left in `trial`; `cost` is the evaluator's scratch. Allocates nothing; at most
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
    ) -> Option<(f64, f64)> {
        let mut t = 1.0;
        while t >= self.min_step {
            trial.copy_from(y);
            trial.axpy(t, d, 1.0);
            let v = problem.value(trial, cost);
            if v.is_finite() && v <= value - self.armijo * t * slope {
                return Some((t, v));
            }
            t *= self.backtrack;
        }
        None
    }
}

impl Armijo {
    /// The expansion from the accepted full step with value `v1`: the step t in 1, 2, 4, ...,
    /// up to `expand`, after which V stops decreasing (or is not finite). Uses `ws.trial`.
    fn expansion(&self, ws: &mut NewtonWorkspace, problem: &InternalForceProblem, y: &DVector<f64>, v1: f64) -> f64 {
        let (mut best, mut t) = (v1, 1.0);
        while 2.0 * t <= self.expand {
            ws.trial.copy_from(y);
            ws.trial.axpy(2.0 * t, &ws.d, 1.0);
            let v = problem.value(&ws.trial, &mut ws.cost);
            if !(v.is_finite() && v < best) {
                break;
            }
            best = v;
            t *= 2.0;
        }
        t
    }
}

impl StepRule for Armijo {
    type State = ();

    fn validate(&self) -> Result<(), SettingsError> {
        open_interval("armijo", self.armijo, 0.0, 1.0)?;
        open_interval("backtrack", self.backtrack, 0.0, 1.0)?;
        positive("min_step", self.min_step)?;
        open_interval("min_step", self.min_step, 0.0, 1.0)?;
        if !(self.expand >= 1.0 && self.expand.is_finite()) {
            return Err(SettingsError::new("expand", format!("must be finite and >= 1, found {}", self.expand)));
        }
        Ok(())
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
        match self.search(problem, y, &ws.d, p.value, p.lambda2, &mut ws.trial, &mut ws.cost) {
            Some((t, v)) => {
                if t == 1.0 && p.value - v > EXPANSION_RATIO * 0.5 * p.lambda2 {
                    let t = self.expansion(ws, problem, y, v);
                    y.axpy(t, &ws.d, 1.0);
                } else {
                    y.copy_from(&ws.trial);
                }
                Step::Taken
            }
            None => floor_stop(p),
        }
    }

    fn describe(&self) -> Vec<(&'static str, String)> {
        vec![
            ("armijo", self.armijo.to_string()),
            ("backtrack", self.backtrack.to_string()),
            ("min_step", format!("{:e}", self.min_step)),
            ("expand", self.expand.to_string()),
        ]
    }
}
