//! `clarabel-socp`: the exact conic form of `min_y V(y)` (eq. 30; docs/model.md, section 3)
//! solved by Clarabel's interior-point method.
//!
//! The program is built by [`handforce_problems::problem::conic::ConicForm`], the same data the CBF
//! and Clarabel-JSON exporters write, and its optimal value *is* `min V`, so this solver is an
//! exact referee for the barrier (Newton) solvers rather than one more heuristic.
//!
//! # The form
//!
//! The solver hands Clarabel the form with the square of each barrier term's `v` in the
//! quadratic objective (`SquareOfV::Objective`): 4 variables, 9 rows and 2 second-order
//! cones per barrier term, the size CVXPY builds for the same model (372 variables, 849 rows,
//! 190 cones on `paper-ellipse`), against 5, 12 and 3 for the all-cone form the exporters
//! write (456, 1101, 274). Measured in one run on all of paper-ellipse (1500 ticks, cold):
//! median iterations 68 -> 48, every tick certified with both forms.
//!
//! # Passes
//!
//! The barrier terms of the form carry scales (`TermScale`, see `handforce_problems::problem::conic`)
//! that change nothing in the optimum but everything in the conditioning: with the uniform
//! scale kappa, terms far inside Omega (|sigma| up to 2000 kappa on the finger) sit where
//! the standard-cone forms of the rotated cones lose digits to cancellation, and Clarabel
//! stalls with V right only to ~1e-8 and y to ~5e-5 (its own dual bound is then off by 1e-3).
//! So the solve runs in passes:
//!
//! 1. the uniform form, to a loose tolerance ([`ClarabelSocpSettings::estimate_tolerance`],
//!    1e-6): only an estimate of every sigma is needed;
//! 2. the form rescaled at that estimate (`TermScale::at_sigma`: every term at the balanced
//!    point of its cones), to the tight tolerances;
//! 3. if that pass is not certified (below), rescale at its y and solve again, up to
//!    [`ClarabelSocpSettings::max_rescales`] tight passes (default 2).
//!
//! The first certified tight pass ends the solve. If none is, the y with the lowest V
//! among the passes is returned with that pass's status (`NumericalError` or
//! `MaxIterations`).
//!
//! # Scaling
//!
//! The term scales are this form's equilibration of the variables, so Clarabel's own
//! (Ruiz) equilibration is off by default. With it on, the rescaled passes of the
//! quadratic-objective form stall (`AlmostSolved`) on about one sphere3 instance in ten,
//! with a dual objective 1e-8 *above* V(y), so not a bound, and y off by up to 1e-4;
//! with it off, the same passes end `Solved`, y within ~1e-6 of Newton's. What equilibration
//! does that the term scales cannot is scale the objective, whose size is that of min V: 1 to
//! 10 on regular ticks, 1e7 to 1e10 on the grossly overloaded `*/infeasible-*` instances,
//! where an unscaled pass ends `InsufficientProgress` with V off by 50%. So a pass whose
//! estimate of min V is above [`ClarabelSocpSettings::objective_ceiling`] (1e3) has its
//! objective multiplied by `ceiling / V` ([`ConicForm::scale_objective`]; Clarabel's
//! objectives are reported back in V's units). The estimate is V at the y the pass's scales
//! were taken at, and V at the centre start for the first pass. Regular ticks are thus solved
//! as built (scaling their objective of order 1 down to 1 as well cost the certificate, by the
//! dual residual, on 5 of 1500 paper-ellipse ticks). With this, every instance of every
//! built-in set is certified, the infeasible ones included (there they come out `violated`,
//! the right verdict; before, the three `finger/infeasible-*` ended in `numerical_error`).
//!
//! # Reuse along a trajectory
//!
//! The solver keeps two Clarabel solvers ([`ClarabelCache`]): one for the estimate pass
//! (uniform scales, loose tolerance) and one for the tight passes (rescaled forms, tight
//! tolerances). The forms of all passes of all ticks of a trajectory have one structure (the
//! scales change values only), but the two kinds of pass differ in settings and in the
//! magnitude of their data, and Clarabel's updates keep the equilibration of the data the
//! solver was built with; so each kind keeps its own solver, equilibrated on data of its
//! kind. On a warm solve (a start given: the next tick) the estimate pass and the first
//! tight pass update the previous tick's solvers, and a second or third tight pass updates
//! the tight solver of the pass before it (same problem, scales moved a little). A cold
//! solve builds every pass afresh, as a one-off solve would, and keeps nothing: a solver
//! built to be updated keeps its explicit zeros, and built that way 2 of the 100 `scale-f2`
//! instances ended cold in numerical error (0 as one-off builds). The passes and how many of them reused a solver are in
//! [`ClarabelInfo::passes`] and [`ClarabelInfo::reused`].
//!
//! On every built-in set, pass 2 is certified on almost every instance (V to ~1e-12
//! relative, y to ~1e-6 against Newton). Iterations are summed over the passes. `prepare`
//! (timed by the harness as setup) builds the first pass's form and Clarabel solver; `run`
//! (timed as solve) runs the passes, building the rescaled passes' forms and solvers
//! inside that time.
//!
//! # Convergence: a duality certificate
//!
//! Clarabel's status alone is not trusted (a badly scaled pass can end `Solved` with its
//! primal objective 1e-3 away from V at its own y; a well-scaled one often ends
//! `AlmostSolved` when the last digits stall although y is exact). A pass is converged when
//! V at the returned y, recomputed by handforce's evaluator (an upper bound on min V), and
//! Clarabel's dual objective (a lower bound by weak duality when the dual residual is tiny)
//! agree: `|V(y) - d| <= certificate_gap * max(1, |V(y)|)` (1e-8, ten times tighter than
//! the 1e-7 acceptance on V) with a dual residual below `certificate_dual_residual`. See
//! [`ClarabelSettings`] for Clarabel's own tolerances (1e-10; its defaults are 1e-8).
//! min V is always feasible and bounded, so an infeasibility status from Clarabel is a
//! numerical error here. Clarabel has no warm start: the values of `start` are ignored.

use nalgebra::DVector;

use super::{ClarabelCache, ClarabelInfo, ClarabelSettings};
use crate::registry::Registered;
use crate::settings::SettingsError;
use handforce_problems::problem::conic::{ConicForm, SquareOfV, TermScale};
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Run, RunLimits};

/// Settings of [`ClarabelSocp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelSocpSettings {
    /// Clarabel's settings for the rescaled (tight) passes, and the certificate.
    pub clarabel: ClarabelSettings,
    /// A pass whose estimate of min V is above this has its objective multiplied by
    /// `objective_ceiling / V` (module docs, "Scaling"). The estimate is V at the y the
    /// pass's term scales were taken at, and V at the centre start for the first pass.
    pub objective_ceiling: f64,
    /// Gap and feasibility tolerance of the first, uniformly scaled pass (an estimate).
    pub estimate_tolerance: f64,
    /// Tight passes, each rescaled at the previous pass's y, before giving up (0: one
    /// uniformly scaled pass at the tight tolerances, no estimate).
    pub max_rescales: usize,
}

impl ClarabelSocpSettings {
    /// Check every setting: [`ClarabelSettings::validate`] and the estimate tolerance finite
    /// and > 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        crate::settings::positive("estimate_tolerance", self.estimate_tolerance)?;
        crate::settings::positive("objective_ceiling", self.objective_ceiling)?;
        self.clarabel.validate()
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let mut out = vec![
            (
                "passes",
                format!(
                    "an estimate to {:e}, then up to {} rescaled tight passes",
                    self.estimate_tolerance, self.max_rescales
                ),
            ),
            (
                "form",
                "min V with the square of each v in P (SquareOfV::Objective): 4 variables, 9 rows, 2 SOCs per barrier term"
                    .into(),
            ),
            (
                "objective ceiling",
                format!(
                    "a pass's objective is multiplied by {0:e}/V when its estimate V of min V exceeds {0:e}",
                    self.objective_ceiling
                ),
            ),
        ];
        out.extend(self.clarabel.describe());
        out
    }
}

impl Default for ClarabelSocpSettings {
    /// [`ClarabelSettings::default`] with Clarabel's equilibration off (module docs,
    /// "Scaling"), objective ceiling 1e3, estimate to 1e-6, at most 2 tight passes.
    fn default() -> Self {
        Self {
            clarabel: ClarabelSettings { equilibrate: false, ..ClarabelSettings::default() },
            objective_ceiling: 1e3,
            estimate_tolerance: 1e-6,
            max_rescales: 2,
        }
    }
}

/// `clarabel-socp`: min V through its exact conic form.
#[derive(Debug, Clone, Default)]
pub struct ClarabelSocp {
    settings: ClarabelSocpSettings,
    last_info: Option<ClarabelInfo>,
    /// The Clarabel solver of the estimate pass (uniform scales, loose tolerance).
    estimate: ClarabelCache,
    /// The Clarabel solver of the tight passes (rescaled forms, tight tolerances).
    tight: ClarabelCache,
    /// What [`ForceSolver::prepare`] made ready for the first pass.
    prepared: Option<FirstPass>,
    y: DVector<f64>,
}

/// The first pass as [`ForceSolver::prepare`] left it: its form (made ready in its cache),
/// or why the form could not be built; the estimate of min V behind its objective scale;
/// whether the Clarabel solvers are reused.
#[derive(Debug, Clone)]
struct FirstPass {
    form: Result<ConicForm, String>,
    estimate_value: f64,
    reuse: bool,
}

impl ClarabelSocp {
    /// Registry name.
    pub const NAME: &'static str = "clarabel-socp";

    /// A solver with these settings.
    pub fn new(settings: ClarabelSocpSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, ..Self::default() })
    }

    /// The settings.
    pub fn settings(&self) -> &ClarabelSocpSettings {
        &self.settings
    }

    /// Clarabel's numbers for the last pass of the last solve (`None` before the first, or
    /// when the problem had no constraint or its conic form could not be built).
    pub fn last_info(&self) -> Option<&ClarabelInfo> {
        self.last_info.as_ref()
    }
}

/// V at `y`, NaN when y is not finite.
fn value_at(problem: &InternalForceProblem, y: &DVector<f64>) -> f64 {
    if y.iter().all(|v| v.is_finite()) {
        problem.value(y, &mut problem.workspace())
    } else {
        f64::NAN
    }
}

impl ClarabelSocp {
    /// The form of a pass: min V with these term scales, its objective scaled down when the
    /// estimate of min V exceeds the ceiling (module docs, "Scaling").
    fn pass_form(
        &self,
        problem: &InternalForceProblem,
        scales: &[TermScale],
        estimate_value: f64,
    ) -> Result<ConicForm, String> {
        let ceiling = self.settings.objective_ceiling;
        ConicForm::min_v_with(problem, scales, SquareOfV::Objective)
            .and_then(|mut f| {
                if estimate_value.is_finite() && estimate_value > ceiling {
                    f.scale_objective(ceiling / estimate_value)?;
                }
                Ok(f)
            })
            .map_err(|err| format!("the min-V conic form: {err}"))
    }

    /// Whether pass `pass` is the loose estimate, and its settings.
    fn pass_settings(&self, pass: usize) -> (bool, ClarabelSettings) {
        let estimate = pass == 0 && self.settings.max_rescales > 0;
        let tight = self.settings.clarabel;
        (estimate, if estimate { tight.with_tolerance(self.settings.estimate_tolerance) } else { tight })
    }
}

impl Registered for ClarabelSocp {
    const NAME: &'static str = Self::NAME;
    const DESCRIPTION: &'static str = "exact conic form of min V (docs/model.md section 3), Clarabel";
    const EXACT: bool = true;
    const HAS_TOLERANCE: bool = true;
    fn settings() -> Vec<(&'static str, String)> {
        ClarabelSocpSettings::default().describe()
    }
    fn at_tolerance(tol: f64) -> Result<Self, SettingsError> {
        let d = ClarabelSocpSettings::default();
        let clarabel = d.clarabel.at_accuracy(tol);
        let estimate_tolerance = d.estimate_tolerance.max(tol);
        Self::new(ClarabelSocpSettings { clarabel, estimate_tolerance, ..d })
    }
}

impl ForceSolver for ClarabelSocp {
    fn name(&self) -> &str {
        Self::NAME
    }

    /// The first pass: the estimate of min V at the centre start, its uniformly scaled form
    /// and a Clarabel solver made ready for it, the one of the previous solve updated when a
    /// start is given ("Reuse along a trajectory"); the start's values are ignored (Clarabel
    /// has no warm start).
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        self.last_info = None;
        self.y = DVector::zeros(problem.dim());
        if problem.num_constraints() == 0 {
            self.prepared = None;
            return;
        }
        let estimate_value = value_at(problem, &problem.centre_start());
        let scales = vec![TermScale::uniform(problem.kappa()); problem.num_constraints()];
        let form = self.pass_form(problem, &scales, estimate_value);
        let reuse = start.is_some();
        if let Ok(f) = &form {
            let (estimate, settings) = self.pass_settings(0);
            let cache = if estimate { &mut self.estimate } else { &mut self.tight };
            cache.prepare_form(f, &settings, reuse);
        }
        self.prepared = Some(FirstPass { form, estimate_value, reuse });
    }

    /// Solve min V in passes (module docs): the prepared first pass, then up to
    /// `max_rescales` tight passes, each rescaled at the previous pass's y (their forms built
    /// inside this time). A problem without any constraint has V = 0 everywhere: y = 0 at once.
    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        let Some(first) = self.prepared.take() else {
            return Run { outcome: Outcome::Converged, iterations: 0, passes: Some(0) };
        };
        let tight = self.settings.clarabel;
        let (mut iterations, mut passes, mut reused) = (0usize, 0usize, 0usize);
        let mut estimate_value = first.estimate_value;
        let mut form = first.form;
        // the certified pass, or else the pass with the lowest V(y) (reported as not converged)
        let mut best: Option<(Outcome, DVector<f64>, ClarabelInfo, f64)> = None;
        let mut refusal: Option<String> = None;
        let mut stopped = None;
        for pass in 0..=self.settings.max_rescales {
            let f = match form {
                Ok(f) => f,
                Err(reason) => {
                    refusal = Some(reason);
                    break;
                }
            };
            let (estimate, settings) = self.pass_settings(pass);
            let cache = if estimate { &mut self.estimate } else { &mut self.tight };
            if pass > 0 {
                // reuse only on a warm solve (module docs: a cold solve is one-off builds)
                cache.prepare_form(&f, &settings, first.reuse);
            }
            let budget = RunLimits {
                max_iterations: limits.max_iterations.map(|b| b.saturating_sub(iterations).max(1)),
                ..*limits
            };
            let run = cache.solve(&f, settings.max_iter, &budget);
            iterations += run.iterations;
            passes += 1;
            reused += run.info.reused;
            let y = f.extract_y(&run.x);
            let value = value_at(problem, &y);
            // min V is always feasible (V is finite everywhere): an infeasibility
            // "certificate" is a failure of the conic solve, not a statement about the limits.
            let outcome = match run.outcome(value, &tight) {
                Outcome::Infeasible => Outcome::NumericalError,
                o => o,
            };
            // The loose estimate never ends the solve even when certified: a 1e-8 gap in V
            // bounds y only loosely where V is flat, and the tight pass is what pins y.
            let outcome = if estimate && outcome == Outcome::Converged { Outcome::NumericalError } else { outcome };
            let better = match &best {
                None => true,
                Some((_, _, _, v)) => value.is_finite() && (v.is_nan() || value < *v),
            };
            if outcome == Outcome::Converged || better {
                best = Some((outcome, y.clone(), run.info, value));
            }
            if outcome == Outcome::Converged {
                break;
            }
            // the deadline or the budget ends the passes: the best so far is the answer
            if limits.deadline.expired() || outcome == Outcome::TimeLimit {
                stopped = Some(Outcome::TimeLimit);
                break;
            }
            if limits.max_iterations.is_some_and(|b| iterations >= b) {
                stopped = Some(Outcome::MaxIterations);
                break;
            }
            let mut scales = None;
            if value.is_finite() {
                if let Ok(s) = ConicForm::term_scales_at(problem, &y) {
                    scales = Some(s);
                    estimate_value = value;
                }
            }
            form = match scales {
                Some(s) => self.pass_form(problem, &s, estimate_value),
                // no better scales: the next pass runs the previous one's scales again
                None => Ok(f),
            };
        }
        let outcome = match best {
            Some((outcome, y, mut info, _)) => {
                info.passes = passes;
                info.reused = reused;
                self.last_info = Some(info);
                self.y = y;
                match (outcome, stopped) {
                    (Outcome::Converged, _) => Outcome::Converged,
                    (_, Some(stop)) => stop,
                    (o, None) => o,
                }
            }
            None => {
                self.last_info = refusal.map(ClarabelInfo::refused);
                Outcome::NumericalError
            }
        };
        Run { outcome, iterations, passes: Some(passes) }
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }
}
