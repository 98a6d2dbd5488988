//! `clarabel-socp`: the exact conic form of `min_y V(y)` (eq. 30; model notes, section 3)
//! solved by Clarabel's interior-point method.
//!
//! The program is built by [`handforce_problems::problem::conic::ConicForm`], the same data the CBF
//! and Clarabel-JSON exporters write, and its optimal value *is* `min V`, so this solver is an
//! exact referee for the barrier (Newton) solvers rather than one more heuristic.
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
//! `MaxIterations`). Known limit: on the three
//! `finger/infeasible-*` instances (V ~ 5e9, violations of ~100 N against kappa = 0.05, term
//! values spanning 1e-4..1e9) no pass is certified and the status is `numerical_error`
//! with V about 1e-4 above Newton's; `clarabel-margin` certifies those infeasible.
//!
//! On the sphere3 and finger sets, pass 2 is certified on almost every instance (V to
//! ~1e-12, y to ~1e-7 against Newton). Iterations, setup and solve times are summed over
//! the passes; setup is building the forms and Clarabel's setup, solve is Clarabel's
//! `solve`, both measured with `std::time::Instant`.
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
//! numerical error here. Clarabel has no warm start: the `start` argument is ignored.

#![allow(non_snake_case)]

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverError, SolverStatus, SupportedConeT,
};
use nalgebra::DVector;

use handforce_problems::problem::conic::{ConeKind, ConicForm, TermScale};
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Solution};

/// Clarabel's tolerances and handforce's certificate, shared by `clarabel-socp` and
/// `clarabel-margin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelSettings {
    /// Clarabel's `max_iter` (per pass).
    pub max_iter: u32,
    /// Clarabel's `tol_gap_abs`.
    pub tol_gap_abs: f64,
    /// Clarabel's `tol_gap_rel`.
    pub tol_gap_rel: f64,
    /// Clarabel's `tol_feas`.
    pub tol_feas: f64,
    /// Clarabel's `equilibrate_enable`.
    pub equilibrate: bool,
    /// Clarabel's `max_step_fraction`.
    pub max_step_fraction: f64,
    /// Clarabel's `static_regularization_constant`.
    pub static_regularization: f64,
    /// Clarabel's `iterative_refinement_reltol` and `iterative_refinement_abstol`.
    pub refinement_tolerance: f64,
    /// A run is converged when handforce's value at the returned y and Clarabel's dual
    /// objective agree to this, relative to `max(1, |value|)`.
    pub certificate_gap: f64,
    /// ... and Clarabel's relative dual residual is at most this (so that the dual
    /// objective is a lower bound).
    pub certificate_dual_residual: f64,
}

impl Default for ClarabelSettings {
    /// Gap and feasibility tolerances 1e-10, 200 iterations, equilibration on (Ruiz, default
    /// passes), step fraction 0.95 (Clarabel's 0.99 stalls in the last iterations on some
    /// sphere3 instances: AlmostSolved with V off by 3e-9 and y by 1.6e-5), static
    /// regularisation 1e-8 and refinement tolerance 1e-13 (Clarabel's defaults),
    /// certificate gap 1e-8 with dual residual at most 1e-10.
    fn default() -> Self {
        Self {
            max_iter: 200,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            equilibrate: true,
            max_step_fraction: 0.95,
            static_regularization: 1e-8,
            refinement_tolerance: 1e-13,
            certificate_gap: 1e-8,
            certificate_dual_residual: 1e-10,
        }
    }
}

impl ClarabelSettings {
    /// Clarabel's settings: these tolerances, `verbose(false)`, everything else default.
    pub fn to_clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.tol_gap_abs)
            .tol_gap_rel(self.tol_gap_rel)
            .tol_feas(self.tol_feas)
            .equilibrate_enable(self.equilibrate)
            .max_step_fraction(self.max_step_fraction)
            .static_regularization_constant(self.static_regularization)
            .iterative_refinement_reltol(self.refinement_tolerance)
            .iterative_refinement_abstol(self.refinement_tolerance)
            .build()
            .expect("every DefaultSettings field has a default")
    }

    /// The same settings with gap and feasibility tolerances `tol`.
    pub fn with_tolerance(&self, tol: f64) -> Self {
        Self { tol_gap_abs: tol, tol_gap_rel: tol, tol_feas: tol, ..*self }
    }
}

/// Settings of [`ClarabelSocp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelSocpSettings {
    /// Clarabel's tolerances for the tight passes and the certificate.
    pub clarabel: ClarabelSettings,
    /// Gap and feasibility tolerance of the first, uniformly scaled pass (an estimate).
    pub estimate_tolerance: f64,
    /// Tight passes, each rescaled at the previous pass's y, before giving up (0: one
    /// uniformly scaled pass at the tight tolerances, no estimate).
    pub max_rescales: usize,
}

impl Default for ClarabelSocpSettings {
    /// [`ClarabelSettings::default`], estimate to 1e-6, at most 2 tight passes.
    fn default() -> Self {
        Self { clarabel: ClarabelSettings::default(), estimate_tolerance: 1e-6, max_rescales: 2 }
    }
}

/// A [`ConicForm`] in Clarabel's types: `P = 0` (n x n), q, A, b, cones.
#[derive(Debug, Clone)]
pub struct ClarabelData {
    /// The zero quadratic term.
    pub P: CscMatrix<f64>,
    /// Linear objective.
    pub q: Vec<f64>,
    /// Constraint matrix.
    pub A: CscMatrix<f64>,
    /// Right-hand side.
    pub b: Vec<f64>,
    /// Cones.
    pub cones: Vec<SupportedConeT<f64>>,
}

impl ClarabelData {
    /// Convert `form` (its CSC matrix is already in Clarabel's layout). The objective's
    /// constant term is not part of Clarabel's data: add [`ConicForm::constant`] to `obj_val`.
    pub fn new(form: &ConicForm) -> Self {
        let n = form.num_vars();
        let P = CscMatrix::zeros((n, n));
        let A = CscMatrix::new(
            form.A.nrows,
            form.A.ncols,
            form.A.col_ptr.clone(),
            form.A.row_idx.clone(),
            form.A.values.clone(),
        );
        let cones = form
            .cones
            .iter()
            .map(|c| match c.kind {
                ConeKind::Zero => SupportedConeT::ZeroConeT(c.dim),
                ConeKind::Nonnegative => SupportedConeT::NonnegativeConeT(c.dim),
                ConeKind::SecondOrder => SupportedConeT::SecondOrderConeT(c.dim),
            })
            .collect();
        Self { P, q: form.q.clone(), A, b: form.b.clone(), cones }
    }

    /// A Clarabel solver for this data (checks dimensions and settings).
    pub fn solver(&self, settings: DefaultSettings<f64>) -> Result<DefaultSolver<f64>, SolverError> {
        DefaultSolver::new(&self.P, &self.q, &self.A, &self.b, &self.cones, settings)
    }
}

/// Clarabel's account of one run (the last pass), kept by the solvers for the bench and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelReport {
    /// Clarabel's final status (`None` when Clarabel refused the data or the settings).
    pub status: Option<SolverStatus>,
    /// Clarabel's primal objective `q^T x + constant`.
    pub primal_objective: f64,
    /// Clarabel's dual objective (+ constant): a lower bound on the optimum when the dual
    /// residual is small (weak duality).
    pub dual_objective: f64,
    /// Clarabel's relative dual residual.
    pub dual_residual: f64,
    /// Clarabel's relative primal residual.
    pub primal_residual: f64,
    /// Number of Clarabel runs behind this solve (passes).
    pub passes: usize,
}

/// What one Clarabel run gave, before the caller judges it.
#[derive(Debug, Clone)]
pub(crate) struct ConicRun {
    /// Clarabel's numbers.
    pub report: ClarabelReport,
    /// x (NaN-filled when Clarabel could not run).
    pub x: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: usize,
    /// Setup seconds (Clarabel's setup, plus `form_seconds` given to [`run_clarabel`]).
    pub setup_seconds: f64,
    /// Solve seconds.
    pub solve_seconds: f64,
}

impl ConicRun {
    /// Map this run onto [`Outcome`], given `primal`, the value of the program's objective
    /// at the y Clarabel returned *recomputed by handforce* (V(y) for min V,
    /// `-min_i(-sigma_i(y))` for the margin program), an upper bound on the optimum.
    ///
    /// - Converged when the duality certificate holds, whatever Clarabel's status (except an
    ///   infeasibility certificate): the dual residual is at most
    ///   [`ClarabelSettings::certificate_dual_residual`] and
    ///   `|primal - d| <= certificate_gap * max(1, |primal|)`, d the dual objective. The
    ///   upper side bounds the suboptimality of y; the lower side rejects a dual bound that
    ///   is not one.
    /// - Otherwise `PrimalInfeasible` maps to `Infeasible` (the caller decides what it
    ///   means), `MaxIterations`/`MaxTime` to `MaxIterations`, anything else (including an
    ///   uncertified `Solved`) to `NumericalError`.
    pub fn outcome(&self, primal: f64, settings: &ClarabelSettings) -> Outcome {
        let r = &self.report;
        let Some(status) = r.status else {
            return Outcome::NumericalError;
        };
        let infeasible = matches!(
            status,
            SolverStatus::PrimalInfeasible
                | SolverStatus::DualInfeasible
                | SolverStatus::AlmostPrimalInfeasible
                | SolverStatus::AlmostDualInfeasible
        );
        let d = r.dual_objective;
        let certified = !infeasible
            && primal.is_finite()
            && d.is_finite()
            && r.dual_residual.is_finite()
            && r.dual_residual <= settings.certificate_dual_residual
            && (primal - d).abs() <= settings.certificate_gap * primal.abs().max(1.0);
        if certified {
            return Outcome::Converged;
        }
        match status {
            SolverStatus::PrimalInfeasible => Outcome::Infeasible,
            SolverStatus::MaxIterations | SolverStatus::MaxTime => Outcome::MaxIterations,
            _ => Outcome::NumericalError,
        }
    }
}

/// Build Clarabel from `form` (the time already spent building `form` is `form_seconds`)
/// and solve.
pub(crate) fn run_clarabel(form: &ConicForm, settings: &ClarabelSettings, form_seconds: f64) -> ConicRun {
    let t0 = Instant::now();
    let data = ClarabelData::new(form);
    let solver = data.solver(settings.to_clarabel());
    let setup_seconds = form_seconds + t0.elapsed().as_secs_f64();
    let mut solver = match solver {
        Ok(s) => s,
        Err(_) => {
            return ConicRun {
                report: ClarabelReport {
                    status: None,
                    primal_objective: f64::NAN,
                    dual_objective: f64::NAN,
                    dual_residual: f64::NAN,
                    primal_residual: f64::NAN,
                    passes: 1,
                },
                x: vec![f64::NAN; form.num_vars()],
                iterations: 0,
                setup_seconds,
                solve_seconds: 0.0,
            }
        }
    };
    let t1 = Instant::now();
    solver.solve();
    let solve_seconds = t1.elapsed().as_secs_f64();
    let sol = &solver.solution;
    ConicRun {
        report: ClarabelReport {
            status: Some(sol.status),
            primal_objective: sol.obj_val + form.constant,
            dual_objective: sol.obj_val_dual + form.constant,
            dual_residual: sol.r_dual,
            primal_residual: sol.r_prim,
            passes: 1,
        },
        x: sol.x.clone(),
        iterations: sol.iterations as usize,
        setup_seconds,
        solve_seconds,
    }
}

/// `clarabel-socp`: min V through its exact conic form.
#[derive(Debug, Clone, Default)]
pub struct ClarabelSocp {
    settings: ClarabelSocpSettings,
    last_report: Option<ClarabelReport>,
}

impl ClarabelSocp {
    /// Registry name.
    pub const NAME: &'static str = "clarabel-socp";

    /// A solver with these settings.
    pub fn new(settings: ClarabelSocpSettings) -> Self {
        Self { settings, last_report: None }
    }

    /// The settings.
    pub fn settings(&self) -> &ClarabelSocpSettings {
        &self.settings
    }

    /// Clarabel's numbers for the last pass of the last solve (`None` before the first, or
    /// when the problem had no constraint or its conic form could not be built).
    pub fn last_report(&self) -> Option<&ClarabelReport> {
        self.last_report.as_ref()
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

impl ForceSolver for ClarabelSocp {
    fn name(&self) -> &str {
        Self::NAME
    }

    /// Solve min V in passes (module docs); `start` is ignored (Clarabel has no warm start).
    /// A problem without any constraint has V = 0 everywhere and returns y = 0 at once.
    fn solve(&mut self, problem: &InternalForceProblem, _start: Option<&DVector<f64>>) -> Solution {
        self.last_report = None;
        let e = problem.dim();
        if problem.num_constraints() == 0 {
            return Solution::assess(Self::NAME, problem, Outcome::Converged, DVector::zeros(e), 0, 0.0, 0.0);
        }
        let tight = self.settings.clarabel;
        let (mut setup, mut solve, mut iterations, mut passes) = (0.0, 0.0, 0usize, 0usize);
        let mut scales = vec![TermScale::uniform(problem.kappa()); problem.num_constraints()];
        // the certified pass, or else the pass with the lowest V(y) (reported as not converged)
        let mut best: Option<(Outcome, DVector<f64>, ClarabelReport, f64)> = None;
        for pass in 0..=self.settings.max_rescales {
            let t0 = Instant::now();
            let form = match ConicForm::min_v_scaled(problem, &scales) {
                Ok(f) => f,
                Err(_) => break,
            };
            let estimate = pass == 0 && self.settings.max_rescales > 0;
            let settings = if estimate { tight.with_tolerance(self.settings.estimate_tolerance) } else { tight };
            let run = run_clarabel(&form, &settings, t0.elapsed().as_secs_f64());
            setup += run.setup_seconds;
            solve += run.solve_seconds;
            iterations += run.iterations;
            passes += 1;
            let y = form.extract_y(&run.x);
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
                best = Some((outcome, y.clone(), run.report, value));
            }
            if outcome == Outcome::Converged {
                break;
            }
            if value.is_finite() {
                if let Ok(s) = ConicForm::term_scales_at(problem, &y) {
                    scales = s;
                }
            }
        }
        match best {
            Some((outcome, y, mut report, _)) => {
                report.passes = passes;
                self.last_report = Some(report);
                Solution::assess(Self::NAME, problem, outcome, y, iterations, setup, solve)
            }
            None => Solution::assess(Self::NAME, problem, Outcome::NumericalError, DVector::zeros(e), 0, setup, solve),
        }
    }
}
