//! `osqp-qp` (cargo feature `osqp`): the polyhedral QP of [`crate::qp`] solved by OSQP 0.6.
//!
//! # Status mapping
//!
//! | OSQP status | [`Outcome`] | why |
//! |---|---|---|
//! | `Solved` | `Converged` | then `Solution::assess` says `optimal` (every true constraint holds) or `violated` |
//! | `SolvedInaccurate`, `MaxIterationsReached`, `TimeLimitReached` | `MaxIterations` | OSQP reports "inaccurate" only when it stopped at a limit |
//! | `PrimalInfeasible` (or inaccurate) | `NumericalError` | see below |
//! | `DualInfeasible`, `NonConvex`, setup failure | `NumericalError` | P is positive (semi)definite, so these are numerical |
//!
//! **QP infeasibility is not reported as `infeasible`.** In handforce `infeasible` means
//! *certified*: no y satisfies the constraints. OSQP's certificate only proves that no y
//! satisfies the conservative polyhedral *inner* approximation with margin kappa; the true
//! problem may well be feasible (the test suite has such an instance). `max_iterations` would
//! be false too (no limit was hit). The honest reading is "the baseline gave up without a
//! point", which is what `numerical_error` ("a solver that gave up") stands for; the precise
//! reason, [`QpStatus::PrimalInfeasible`], is kept in [`OsqpQp::last_report`]. In that case
//! the returned y is the start (when given and valid) or y = 0, i.e. fbar = f_p.
//!
//! # OSQP settings
//!
//! `eps_abs = eps_rel = 1e-7`, polishing on, verbose off, 20000 iterations, and OSQP's Ruiz
//! equilibration **off** ([`OsqpQpSettings::scaling_iterations`] = `None`). The last one is
//! measured, not a guess: with torsion rows (beta = 1/mu_t = 200 per N m on the reference
//! instances) the equilibrated ADMM crawled, 11100 iterations (about 20 ms) on
//! `reference-sphere3.json` with OSQP's default 10 passes against 325 (about 0.3 ms) without,
//! and on 20 random soft-finger instances 17 stopped at 20000 iterations with it, none without.
//! Normalising the rows ourselves was slower still.
//!
//! # Workspace and timing
//!
//! With [`OsqpQpSettings::reuse_workspace`] (default on), the OSQP workspace is kept between
//! calls and, for a problem with the same number of variables and rows, updated in place
//! (`update_P_A`, `update_lin_cost`, `update_bounds`: a numeric refactorisation, no symbolic
//! one) instead of being set up again, as a control loop solving one problem per tick would do.
//! Matrices are passed dense (explicit zeros included) so their sparsity pattern depends on
//! the dimensions only. Starting points: with `start = Some(y0)` OSQP's primal iterate is set
//! to y0 (its duals are those of the previous call when the workspace was reused, zero
//! otherwise: the usual warm start of a control loop); with `start = None` the solve is cold
//! (x, z and the duals reset to zero), even on a reused workspace, so that `None` never
//! depends on history. `setup_seconds` times building the QP data plus `osqp::Problem::new`
//! (or the update); `solve_seconds` times `osqp::Problem::solve` (ADMM and polishing). Both
//! are wall-clock times measured with `std::time::Instant`.

#![allow(non_snake_case)]

use std::borrow::Cow;
use std::time::Instant;

use nalgebra::DVector;

use super::{PolyhedralQp, QpError, QpFormulation};
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Solution};

/// The QP's errors, under the name this adapter has always used.
pub type OsqpQpError = QpError;

/// OSQP's infinity (`OSQP_INFTY` in its `constants.h`): bounds beyond it are treated as absent.
pub const OSQP_INFINITY: f64 = 1e30;

/// Settings of [`OsqpQp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OsqpQpSettings {
    /// OSQP's absolute tolerance `eps_abs` (newtons: rows and residuals are in N). Default 1e-7.
    pub eps_abs: f64,
    /// OSQP's relative tolerance `eps_rel`. Default 1e-7.
    pub eps_rel: f64,
    /// OSQP's initial ADMM step rho (adapted during the solve). Default 0.1 (OSQP's own).
    pub rho: f64,
    /// Iterations of OSQP's Ruiz equilibration of the KKT matrix (OSQP's own default is 10);
    /// `None` turns it off. Default `None`: on instances with torsion (beta = 1/mu_t ~ 100 to
    /// 200 per N m) the scaled ADMM crawled (reference sphere3: 11100 iterations with 10
    /// scaling passes, 325 without; 20 synthetic soft-finger instances: 17 of 20 hit 20000
    /// iterations with it, none without). The rows are left as they are (unit-free rescaling
    /// of rows by their norms was slower still).
    pub scaling_iterations: Option<u32>,
    /// OSQP's ADMM iteration limit. Default 20000.
    pub max_iter: u32,
    /// Polish the ADMM solution (solve the KKT system of the guessed active set). Default on.
    pub polish: bool,
    /// The QP itself: force bound, objective, regularisation.
    pub formulation: QpFormulation,
    /// Keep OSQP's workspace between calls and update it in place when the dimensions match.
    /// Default on.
    pub reuse_workspace: bool,
}

impl Default for OsqpQpSettings {
    fn default() -> Self {
        Self {
            eps_abs: 1e-7,
            eps_rel: 1e-7,
            rho: 0.1,
            scaling_iterations: None,
            max_iter: 20_000,
            polish: true,
            formulation: QpFormulation::default(),
            reuse_workspace: true,
        }
    }
}

impl OsqpQpSettings {
    /// Check every setting: tolerances finite and >= 0, not both zero; `max_iter >= 1`;
    /// `formulation.regularization` finite and >= 0.
    pub fn validate(&self) -> Result<(), OsqpQpError> {
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(OsqpQpError::Settings { field, reason: format!("must be finite and >= 0, found {v}") })
            }
        };
        nonneg("eps_abs", self.eps_abs)?;
        nonneg("eps_rel", self.eps_rel)?;
        if self.eps_abs == 0.0 && self.eps_rel == 0.0 {
            return Err(OsqpQpError::Settings {
                field: "eps_abs",
                reason: "eps_abs and eps_rel cannot both be 0".into(),
            });
        }
        nonneg("regularization", self.formulation.regularization)?;
        if !(self.rho.is_finite() && self.rho > 0.0) {
            return Err(OsqpQpError::Settings {
                field: "rho",
                reason: format!("must be finite and > 0, found {}", self.rho),
            });
        }
        if self.scaling_iterations.is_some_and(|k| k > i32::MAX as u32) {
            return Err(OsqpQpError::Settings {
                field: "scaling_iterations",
                reason: format!("must be <= {}", i32::MAX),
            });
        }
        // OSQP takes max_iter as a C int: larger values panic on 32-bit targets.
        if self.max_iter == 0 || self.max_iter > i32::MAX as u32 {
            return Err(OsqpQpError::Settings {
                field: "max_iter",
                reason: format!("must be in 1..={}, found {}", i32::MAX, self.max_iter),
            });
        }
        Ok(())
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let f = &self.formulation;
        vec![
            ("objective", format!("{:?}, regularisation {:e}", f.objective, f.regularization)),
            ("force bound", format!("{:?}", f.force_bound)),
            ("eps_abs / eps_rel", format!("{:e} / {:e}", self.eps_abs, self.eps_rel)),
            ("rho", self.rho.to_string()),
            ("scaling", self.scaling_iterations.map_or("off".into(), |k| format!("{k} Ruiz passes"))),
            ("max_iter", self.max_iter.to_string()),
            ("polish", self.polish.to_string()),
            ("reuse workspace", self.reuse_workspace.to_string()),
        ]
    }

    fn osqp(&self) -> ::osqp::Settings {
        ::osqp::Settings::default()
            .verbose(false)
            .eps_abs(self.eps_abs)
            .eps_rel(self.eps_rel)
            .rho(self.rho)
            .scaling(self.scaling_iterations)
            .max_iter(self.max_iter)
            .polish(self.polish)
            .warm_start(true)
    }
}

/// P's upper triangle in OSQP's CSC form, dense (explicit zeros kept).
fn P_csc(qp: &PolyhedralQp) -> ::osqp::CscMatrix<'static> {
    let e = qp.num_variables();
    let mut indptr = Vec::with_capacity(e + 1);
    let mut indices = Vec::with_capacity(e * (e + 1) / 2);
    let mut data = Vec::with_capacity(e * (e + 1) / 2);
    indptr.push(0);
    for j in 0..e {
        for i in 0..=j {
            indices.push(i);
            data.push(qp.P[(i, j)]);
        }
        indptr.push(data.len());
    }
    ::osqp::CscMatrix {
        nrows: e,
        ncols: e,
        indptr: Cow::Owned(indptr),
        indices: Cow::Owned(indices),
        data: Cow::Owned(data),
    }
}

/// A in OSQP's CSC form, dense (nalgebra is column-major, as CSC is).
fn A_csc(qp: &PolyhedralQp) -> ::osqp::CscMatrix<'static> {
    ::osqp::CscMatrix::from_column_iter_dense(qp.A.nrows(), qp.A.ncols(), qp.A.iter().copied())
}

/// OSQP's final status (its `Status` without the borrowed solution), or why OSQP never ran.
#[derive(Debug, Clone, PartialEq)]
pub enum QpStatus {
    /// Solved to `eps_abs` / `eps_rel`.
    Solved,
    /// Stopped at the iteration or time limit with a point that meets OSQP's looser tolerances.
    SolvedInaccurate,
    /// Stopped at the iteration limit.
    MaxIterations,
    /// Stopped at the time limit.
    TimeLimit,
    /// OSQP certified the QP (the polyhedral inner approximation) infeasible.
    PrimalInfeasible,
    /// As `PrimalInfeasible`, to the looser tolerance.
    PrimalInfeasibleInaccurate,
    /// OSQP claims the QP unbounded (cannot happen for P positive definite: numerical).
    DualInfeasible,
    /// As `DualInfeasible`, to the looser tolerance.
    DualInfeasibleInaccurate,
    /// OSQP found P non-convex (numerical).
    NonConvex,
    /// Settings, data or OSQP's setup were refused; OSQP did not run.
    Failed(OsqpQpError),
    /// No free parameter (e = 0): the rows were checked directly at y = () and all hold.
    TrivialFeasible,
    /// No free parameter (e = 0): a row fails at y = (), so the QP is infeasible.
    TrivialInfeasible,
}

impl QpStatus {
    /// The [`Outcome`] handed to [`Solution::assess`] (module docs, "Status mapping").
    pub fn outcome(&self) -> Outcome {
        match self {
            QpStatus::Solved | QpStatus::TrivialFeasible => Outcome::Converged,
            QpStatus::SolvedInaccurate | QpStatus::MaxIterations | QpStatus::TimeLimit => Outcome::MaxIterations,
            QpStatus::PrimalInfeasible
            | QpStatus::PrimalInfeasibleInaccurate
            | QpStatus::TrivialInfeasible
            | QpStatus::DualInfeasible
            | QpStatus::DualInfeasibleInaccurate
            | QpStatus::NonConvex
            | QpStatus::Failed(_) => Outcome::NumericalError,
        }
    }

    /// True when the QP itself (not the true problem) was found infeasible.
    pub fn qp_infeasible(&self) -> bool {
        matches!(self, QpStatus::PrimalInfeasible | QpStatus::PrimalInfeasibleInaccurate | QpStatus::TrivialInfeasible)
    }
}

/// What the last [`OsqpQp`] solve did, beyond the [`Solution`].
#[derive(Debug, Clone, PartialEq)]
pub struct QpReport {
    /// OSQP's status.
    pub status: QpStatus,
    /// J(y) at the returned y when OSQP returned a point (QP objective, not V).
    pub objective: Option<f64>,
    /// OSQP's multipliers of the rows `A y <= u` (>= 0 at a solution) when OSQP returned a point.
    pub duals: Option<DVector<f64>>,
    /// OSQP's primal residual `||A y - z||_inf` when OSQP returned a point.
    pub primal_residual: Option<f64>,
    /// OSQP's dual residual `||P y + q + A^T lambda||_inf` when OSQP returned a point.
    pub dual_residual: Option<f64>,
    /// Whether polishing succeeded (false when it failed or was not performed).
    pub polished: bool,
    /// ADMM iterations.
    pub iterations: usize,
    /// Number of QP rows m.
    pub rows: usize,
    /// True when OSQP's workspace of the previous call was updated instead of set up again.
    pub reused_workspace: bool,
}

/// An OSQP workspace kept between calls, with what it was built for.
struct Cached {
    problem: ::osqp::Problem,
    n: usize,
    m: usize,
    settings: OsqpQpSettings,
}

/// `osqp-qp`: the polyhedral minimum-squeezing QP of the module docs, solved by OSQP 0.6.
#[derive(Default)]
pub struct OsqpQp {
    /// Settings.
    pub settings: OsqpQpSettings,
    cache: Option<Cached>,
    last: Option<QpReport>,
}

impl std::fmt::Debug for OsqpQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OsqpQp")
            .field("settings", &self.settings)
            .field("cached", &self.cache.as_ref().map(|c| (c.n, c.m)))
            .field("last", &self.last)
            .finish()
    }
}

impl OsqpQp {
    /// Registry name.
    pub const NAME: &'static str = "osqp-qp";

    /// A solver with the given settings (checked at each solve, see [`OsqpQpSettings::validate`]).
    pub fn new(settings: OsqpQpSettings) -> Self {
        Self { settings, cache: None, last: None }
    }

    /// The report of the last solve, if any.
    pub fn last_report(&self) -> Option<&QpReport> {
        self.last.as_ref()
    }

    /// Solve and return the report too (also kept in [`Self::last_report`], which is how the
    /// [`ForceSolver::solve`] path exposes it).
    pub fn solve_with_report(
        &mut self,
        problem: &InternalForceProblem,
        start: Option<&DVector<f64>>,
    ) -> (Solution, QpReport) {
        let (solution, report) = self.solve_inner(problem, start);
        self.last = Some(report.clone());
        (solution, report)
    }

    fn solve_inner(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> (Solution, QpReport) {
        let t0 = Instant::now();
        let e = problem.dim();
        let start = start.filter(|s| s.len() == e && s.iter().all(|v| v.is_finite()));
        let fallback = || start.cloned().unwrap_or_else(|| DVector::zeros(e));
        let failed = |err: OsqpQpError, rows: usize| QpReport {
            status: QpStatus::Failed(err),
            objective: None,
            duals: None,
            primal_residual: None,
            dual_residual: None,
            polished: false,
            iterations: 0,
            rows,
            reused_workspace: false,
        };
        let finish = |y: DVector<f64>, report: QpReport, setup: f64, solve: f64| {
            let sol =
                Solution::assess(Self::NAME, problem, report.status.outcome(), y, report.iterations, setup, solve);
            (sol, report)
        };

        if let Err(err) = self.settings.validate() {
            return finish(fallback(), failed(err, 0), t0.elapsed().as_secs_f64(), 0.0);
        }
        let qp = match PolyhedralQp::build(problem, &self.settings.formulation) {
            Ok(qp) => qp,
            Err(err) => return finish(fallback(), failed(err, 0), t0.elapsed().as_secs_f64(), 0.0),
        };
        let m = qp.num_rows();

        if e == 0 {
            // Nothing to choose: the QP is feasible iff every row holds at y = ().
            let y = DVector::zeros(0);
            let feasible = qp.u.iter().all(|&ur| ur >= 0.0);
            let report = QpReport {
                status: if feasible { QpStatus::TrivialFeasible } else { QpStatus::TrivialInfeasible },
                objective: feasible.then_some(qp.constant),
                duals: feasible.then(|| DVector::zeros(m)),
                primal_residual: None,
                dual_residual: None,
                polished: false,
                iterations: 0,
                rows: m,
                reused_workspace: false,
            };
            return finish(y, report, t0.elapsed().as_secs_f64(), 0.0);
        }

        let P = P_csc(&qp);
        let A = A_csc(&qp);
        let l = vec![-OSQP_INFINITY; m];
        let u: Vec<f64> = qp.u.iter().map(|&v| v.min(OSQP_INFINITY)).collect();
        let settings = self.settings;
        let reuse = settings.reuse_workspace
            && self.cache.as_ref().is_some_and(|c| c.n == e && c.m == m && c.settings == settings);
        if reuse {
            let cached = self.cache.as_mut().expect("checked above");
            cached.problem.update_P_A(P, A);
            cached.problem.update_lin_cost(qp.q.as_slice());
            cached.problem.update_bounds(&l, &u);
        } else {
            self.cache = None;
            match ::osqp::Problem::new(P, qp.q.as_slice(), A, &l, &u, &settings.osqp()) {
                Ok(problem) => self.cache = Some(Cached { problem, n: e, m, settings }),
                Err(err) => {
                    let report = failed(OsqpQpError::Setup(err.to_string()), m);
                    return finish(fallback(), report, t0.elapsed().as_secs_f64(), 0.0);
                }
            }
        }
        let cached = self.cache.as_mut().expect("built or reused above");
        match start {
            Some(s) => cached.problem.warm_start_x(s.as_slice()),
            None if reuse => cached.problem.warm_start(&vec![0.0; e], &vec![0.0; m]),
            None => {}
        }
        let setup = t0.elapsed().as_secs_f64();

        let t1 = Instant::now();
        let status = cached.problem.solve();
        let solve = t1.elapsed().as_secs_f64();
        let iterations = status.iter() as usize;
        let (qp_status, point) = match &status {
            ::osqp::Status::Solved(s) => (QpStatus::Solved, Some(s.clone())),
            ::osqp::Status::SolvedInaccurate(s) => (QpStatus::SolvedInaccurate, Some(s.clone())),
            ::osqp::Status::MaxIterationsReached(s) => (QpStatus::MaxIterations, Some(s.clone())),
            ::osqp::Status::TimeLimitReached(s) => (QpStatus::TimeLimit, Some(s.clone())),
            ::osqp::Status::PrimalInfeasible(_) => (QpStatus::PrimalInfeasible, None),
            ::osqp::Status::PrimalInfeasibleInaccurate(_) => (QpStatus::PrimalInfeasibleInaccurate, None),
            ::osqp::Status::DualInfeasible(_) => (QpStatus::DualInfeasible, None),
            ::osqp::Status::DualInfeasibleInaccurate(_) => (QpStatus::DualInfeasibleInaccurate, None),
            ::osqp::Status::NonConvex(_) => (QpStatus::NonConvex, None),
            _ => (QpStatus::Failed(OsqpQpError::Setup("unknown OSQP status".into())), None),
        };
        let mut report = QpReport {
            status: qp_status,
            objective: None,
            duals: None,
            primal_residual: None,
            dual_residual: None,
            polished: false,
            iterations,
            rows: m,
            reused_workspace: reuse,
        };
        let y = match point {
            Some(s) => {
                let y = DVector::from_column_slice(s.x());
                report.objective = Some(qp.objective(&y));
                report.duals = Some(DVector::from_column_slice(s.y()));
                report.primal_residual = Some(s.pri_res());
                report.dual_residual = Some(s.dua_res());
                report.polished = matches!(s.polish_status(), ::osqp::PolishStatus::Successful);
                y
            }
            None => fallback(),
        };
        finish(y, report, setup, solve)
    }
}

impl ForceSolver for OsqpQp {
    fn name(&self) -> &str {
        Self::NAME
    }
    fn solve(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Solution {
        self.solve_with_report(problem, start).0
    }
}
