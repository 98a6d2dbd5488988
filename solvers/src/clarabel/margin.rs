//! `clarabel-margin`: the max-margin SOCP, solved by Clarabel.
//!
//! ```text
//! maximise s   subject to   sigma_i(y) <= -s  (every Table-I row, eq. 25)
//!                           nu_h(y)    <= -s  (every Table-II row, eq. 26)
//! ```
//!
//! with the same smoothed norms `||x||_eps` as V (built by
//! [`handforce_problems::problem::conic::ConicForm::max_margin`], sharing the norm cones of the min-V
//! form). Its optimum `s*` is the largest margin any y achieves: `s* > 0` certifies that the
//! true constraints hold with margin `s*` at the returned y, `s* <= kappa` that Omega (the
//! barrier's region of eq. 28) is empty, and `s* < 0` that no y satisfies the constraints.
//!
//! The program is bounded whenever there is at least one constraint: every contact has a
//! max-force row, so `s <= f_max - ||f||_eps`, and every tendon gives
//! `2 s <= t_max - t_min`. Anything odd (no constraint at all, a dual-infeasibility
//! certificate, a Clarabel failure) is reported as a numerical error, never a panic.
//! The returned y is the max-margin point, judged like every other solver's by
//! `Solution::assess` (objective = V(y), status optimal or violated).

use nalgebra::DVector;

use handforce_problems::problem::conic::ConicForm;
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Run, RunLimits, Solution};

use super::{ClarabelCache, ClarabelInfo, ClarabelSettings};
use crate::registry::Registered;
use crate::settings::SettingsError;

/// Settings of [`ClarabelMargin`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelMarginSettings {
    /// Clarabel's tolerances (those of `clarabel-socp`) and the certificate: the margin the
    /// returned y achieves (checked on the true constraints) and Clarabel's dual bound on the
    /// best margin must agree to `certificate_gap` (1e-4 N below 1 N, relative above), with
    /// a dual residual below `certificate_dual_residual` (1e-7). Looser than `clarabel-socp`'s
    /// 1e-8 / 1e-10 because Clarabel stalls `AlmostSolved` on many trajectory instances
    /// (on 463 of the 1500 `paper-ellipse` ticks with the tight certificate; the worst
    /// bound gap seen is 1e-5 N, with dual residuals up to 2e-8, at Clarabel's own default
    /// tolerances too): a margin in newtons known to 0.1 mN is what users need of it.
    pub clarabel: ClarabelSettings,
    /// `s* < -infeasibility_tolerance` (N) is reported as [`Outcome::Infeasible`].
    pub infeasibility_tolerance: f64,
}

impl ClarabelMarginSettings {
    /// Check every setting: [`ClarabelSettings::validate`] and the infeasibility tolerance
    /// finite and >= 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        crate::settings::nonnegative("infeasibility_tolerance", self.infeasibility_tolerance)?;
        self.clarabel.validate()
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let mut out = self.clarabel.describe();
        out.push(("infeasible below", format!("s* = -{:e} N", self.infeasibility_tolerance)));
        out
    }
}

impl Default for ClarabelMarginSettings {
    /// `clarabel-socp`'s tolerances, the margin certificate above; infeasible below
    /// `s* = -1e-8` N.
    fn default() -> Self {
        let clarabel =
            ClarabelSettings { certificate_gap: 1e-4, certificate_dual_residual: 1e-7, ..ClarabelSettings::default() };
        Self { clarabel, infeasibility_tolerance: 1e-8 }
    }
}

/// One max-margin solve: the judged solution and the certified margin.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginSolve {
    /// The solution at the max-margin point (status from `Solution::assess`, or
    /// `Infeasible` when `s* < -tolerance`).
    pub solution: Solution,
    /// `s*` (N), the margin the returned y achieves, when Clarabel converged, else `None`.
    pub margin: Option<f64>,
    /// Clarabel's upper bound on `s*` (minus its dual objective), when it converged.
    pub upper_bound: Option<f64>,
}

/// `clarabel-margin`: the max-margin SOCP.
#[derive(Debug, Clone, Default)]
pub struct ClarabelMargin {
    settings: ClarabelMarginSettings,
    last_margin: Option<f64>,
    last_upper_bound: Option<f64>,
    last_info: Option<ClarabelInfo>,
    cache: ClarabelCache,
    /// The program [`ForceSolver::prepare`] built, or why it could not be built.
    prepared: Option<Result<ConicForm, String>>,
    y: DVector<f64>,
}

impl ClarabelMargin {
    /// Registry name.
    pub const NAME: &'static str = "clarabel-margin";

    /// A solver with these settings.
    pub fn new(settings: ClarabelMarginSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, ..Self::default() })
    }

    /// The settings.
    pub fn settings(&self) -> &ClarabelMarginSettings {
        &self.settings
    }

    /// `s*` of the last solve, `None` before the first or when it did not converge.
    pub fn last_margin(&self) -> Option<f64> {
        self.last_margin
    }

    /// Clarabel's numbers for the last solve (`None` before the first or when the
    /// program could not be built).
    pub fn last_info(&self) -> Option<&ClarabelInfo> {
        self.last_info.as_ref()
    }

    /// Solve the max-margin program and return the solution with `s*`, with a new Clarabel
    /// solver (cold; [`Self::solve_margin_reusing`] for the next tick of a trajectory).
    pub fn solve_margin(&mut self, problem: &InternalForceProblem) -> MarginSolve {
        self.solve_margin_reusing(problem, false)
    }

    /// [`Self::solve_margin`], through the Clarabel solver of the previous solve when `reuse`
    /// and the program has its structure (module docs of [`super`]).
    ///
    /// The margin reported is the one the returned y achieves, `min_i -sigma_i(y)`
    /// recomputed by handforce's evaluator (a lower bound on `s*`); Clarabel's dual objective
    /// `d` of `min -s` gives the upper bound `s* <= -d`. Infeasibility is claimed only on the
    /// upper bound: `-d < -infeasibility_tolerance` means no y reaches margin 0.
    pub fn solve_margin_reusing(&mut self, problem: &InternalForceProblem, reuse: bool) -> MarginSolve {
        // the start's values are ignored: giving one only asks for the reuse
        let y0 = DVector::zeros(problem.dim());
        let solution = self.solve(problem, reuse.then_some(&y0));
        MarginSolve { solution, margin: self.last_margin, upper_bound: self.last_upper_bound }
    }
}

impl Registered for ClarabelMargin {
    const NAME: &'static str = Self::NAME;
    const DESCRIPTION: &'static str = "max-margin SOCP: max s s.t. sigma_i(y) <= -s; certifies infeasibility";
    const EXACT: bool = false;
    const HAS_TOLERANCE: bool = true;
    fn settings() -> Vec<(&'static str, String)> {
        ClarabelMarginSettings::default().describe()
    }
    fn at_tolerance(tol: f64) -> Result<Self, SettingsError> {
        let d = ClarabelMarginSettings::default();
        Self::new(ClarabelMarginSettings { clarabel: d.clarabel.at_accuracy(tol), ..d })
    }
}

impl ForceSolver for ClarabelMargin {
    fn name(&self) -> &str {
        Self::NAME
    }

    /// Build the max-margin program and make a Clarabel solver ready for it, reusing the
    /// previous one when a start is given (the next tick of a trajectory); the start's values
    /// are ignored (Clarabel has no warm start).
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        self.last_margin = None;
        self.last_upper_bound = None;
        self.last_info = None;
        self.y = DVector::zeros(problem.dim());
        self.prepared = Some(match ConicForm::max_margin(problem) {
            Ok(form) => {
                self.cache.prepare_form(&form, &self.settings.clarabel, start.is_some());
                Ok(form)
            }
            Err(err) => Err(format!("the max-margin conic form: {err}")),
        });
    }

    /// One Clarabel pass, judged as [`ClarabelMargin::solve_margin_reusing`] says.
    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        let form = match self.prepared.take() {
            Some(Ok(form)) => form,
            Some(Err(reason)) => {
                self.last_info = Some(ClarabelInfo::refused(reason));
                return Run::new(Outcome::NumericalError, 0);
            }
            None => return Run::new(Outcome::NumericalError, 0),
        };
        let run = self.cache.solve(&form, self.settings.clarabel.max_iter, limits);
        self.last_info = Some(run.info.clone());
        self.y = form.extract_y(&run.x);
        let achieved = if self.y.iter().all(|v| v.is_finite()) { problem.assess(&self.y).min_margin } else { f64::NAN };
        let upper = -run.info.dual_objective;
        let (outcome, margin) = match run.outcome(-achieved, &self.settings.clarabel) {
            Outcome::Converged if achieved.is_finite() => {
                if upper < -self.settings.infeasibility_tolerance {
                    (Outcome::Infeasible, Some(achieved))
                } else {
                    (Outcome::Converged, Some(achieved))
                }
            }
            // the program is always feasible (s -> -inf): a certificate of primal
            // infeasibility, or anything unfinished, is a failure
            o @ (Outcome::MaxIterations | Outcome::TimeLimit) => (o, None),
            _ => (Outcome::NumericalError, None),
        };
        self.last_margin = margin;
        self.last_upper_bound = margin.map(|_| upper);
        Run { outcome, iterations: run.iterations, passes: Some(run.info.passes) }
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }
}
