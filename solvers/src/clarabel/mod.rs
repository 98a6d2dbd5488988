//! Clarabel behind handforce's solvers: the settings and the duality certificate shared by
//! `clarabel-socp` ([`socp`]), `clarabel-margin` ([`margin`]) and `clarabel-qp` ([`qp`]), the
//! conversion of a [`ConicForm`] into Clarabel's data, and one run of Clarabel's
//! interior-point method through a solver kept between runs ([`ClarabelCache`]).
//!
//! # Along a trajectory
//!
//! Every Clarabel solver keeps its Clarabel solver between solves. A solve given a start
//! (`ForceSolver::solve(problem, Some(y0))`: the next tick of a trajectory, what `record` and
//! `bench --warm` do) reuses it when the new problem has the same structure, through
//! Clarabel's data updates ([`ClarabelCache`]), so its `setup_seconds` is the time to build
//! the conic form and overwrite the data. A solve without a start is cold: nothing carried
//! over, a one-off Clarabel solver is built (and not kept), so cold times stay those of one
//! independent solve. Clarabel's iterates are never warm started (it has no such option);
//! the start's values are ignored.

#![allow(non_snake_case)]

pub mod margin;
pub mod qp;
mod settings;
pub mod socp;

pub use margin::{ClarabelMargin, ClarabelMarginSettings, MarginSolve};
pub use qp::{polyhedral_qp_minimiser, ClarabelQp, ClarabelQpSettings};
pub use settings::ClarabelSettings;
pub use socp::{ClarabelSocp, ClarabelSocpSettings};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverError, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::conic::{ConeKind, ConicForm};
use handforce_problems::{Outcome, RunLimits};

/// A [`ConicForm`] in Clarabel's types: P (its diagonal [`ConicForm::P_diagonal`], upper
/// triangle, n x n), q, A, b, cones.
#[derive(Debug, Clone)]
pub struct ClarabelData {
    /// The quadratic term (upper triangle).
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

/// The upper triangle of an n x n matrix from `(row, col, value)` entries with row <= col,
/// duplicates summed, every position given stored (zero or not), rows sorted per column.
pub(crate) fn upper_csc(n: usize, mut entries: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    entries.sort_by_key(|&(r, c, _)| (c, r));
    let mut col_ptr = vec![0usize; n + 1];
    let (mut rows, mut vals): (Vec<usize>, Vec<f64>) = (Vec::new(), Vec::new());
    let mut last: Option<(usize, usize)> = None;
    for (r, c, v) in entries {
        if last == Some((r, c)) {
            *vals.last_mut().expect("an entry was pushed for this position") += v;
            continue;
        }
        rows.push(r);
        vals.push(v);
        col_ptr[c + 1] += 1;
        last = Some((r, c));
    }
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    CscMatrix::new(n, n, col_ptr, rows, vals)
}

impl ClarabelData {
    /// Convert `form` (its CSC matrix is already in Clarabel's layout). The objective's
    /// constant term is not part of Clarabel's data: add [`ConicForm::constant`] to `obj_val`.
    pub fn new(form: &ConicForm) -> Self {
        let n = form.num_vars();
        let P = upper_csc(n, form.P_diagonal.iter().map(|&(j, p)| (j, j, p)).collect());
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

    /// Add the quadratic `1/2 y^T P_y y + q_y^T y` on the y variables of `form` to the
    /// form's own objective (`P_y` symmetric e x e; Clarabel takes the upper triangle, stored
    /// dense so that the pattern depends only on e).
    pub fn with_quadratic(mut self, form: &ConicForm, P_y: &DMatrix<f64>, q_y: &DVector<f64>) -> Self {
        let n = self.q.len();
        let y = &form.y_indices;
        let mut entries: Vec<(usize, usize, f64)> = form.P_diagonal.iter().map(|&(j, p)| (j, j, p)).collect();
        for (k, &j) in y.iter().enumerate() {
            for (i, &r) in y.iter().enumerate().take(k + 1) {
                let (r, c) = if r <= j { (r, j) } else { (j, r) };
                entries.push((r, c, P_y[(i, k)]));
            }
        }
        self.P = upper_csc(n, entries);
        for (k, &j) in y.iter().enumerate() {
            self.q[j] += q_y[k];
        }
        self
    }

    /// A Clarabel solver for this data (checks dimensions and settings).
    pub fn solver(&self, settings: DefaultSettings<f64>) -> Result<DefaultSolver<f64>, SolverError> {
        DefaultSolver::new(&self.P, &self.q, &self.A, &self.b, &self.cones, settings)
    }
}

/// Clarabel's account of one run (the last pass), kept by the solvers for the bench and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct ClarabelInfo {
    /// Clarabel's final status (`None` when Clarabel never ran: see `refusal`).
    pub status: Option<SolverStatus>,
    /// Why Clarabel never ran: the conic form could not be built, or Clarabel refused the
    /// data or the settings (its own message). `None` when it ran.
    pub refusal: Option<String>,
    /// Clarabel's primal objective `1/2 x^T P x + q^T x + constant`, divided by the form's
    /// [`ConicForm::objective_scale`] (so in the units of min V or of the margin).
    pub primal_objective: f64,
    /// Clarabel's dual objective (+ constant, divided likewise): a lower bound on the
    /// optimum when the dual residual is small (weak duality).
    pub dual_objective: f64,
    /// Clarabel's relative dual residual.
    pub dual_residual: f64,
    /// Clarabel's relative primal residual.
    pub primal_residual: f64,
    /// Number of Clarabel runs behind this solve (passes).
    pub passes: usize,
    /// How many of those runs updated the data of a kept solver instead of building one
    /// ([`ClarabelCache`]).
    pub reused: usize,
}

impl ClarabelInfo {
    /// The info of a run that never happened, and why.
    pub fn refused(reason: String) -> Self {
        Self {
            status: None,
            refusal: Some(reason),
            primal_objective: f64::NAN,
            dual_objective: f64::NAN,
            dual_residual: f64::NAN,
            primal_residual: f64::NAN,
            passes: 0,
            reused: 0,
        }
    }
}

/// What one Clarabel run gave, before the caller judges it.
#[derive(Debug, Clone)]
pub(crate) struct ConicRun {
    /// Clarabel's numbers.
    pub info: ClarabelInfo,
    /// x (NaN-filled when Clarabel could not run).
    pub x: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: usize,
}

impl ConicRun {
    /// The run that never happened, and why.
    fn refused(form: &ConicForm, reason: String) -> Self {
        Self {
            info: ClarabelInfo { passes: 1, ..ClarabelInfo::refused(reason) },
            x: vec![f64::NAN; form.num_vars()],
            iterations: 0,
        }
    }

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
    ///   means), `MaxIterations` to `MaxIterations`, `MaxTime` to `TimeLimit`, anything else
    ///   (including an uncertified `Solved`) to `NumericalError`.
    pub fn outcome(&self, primal: f64, settings: &ClarabelSettings) -> Outcome {
        let r = &self.info;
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
            SolverStatus::MaxIterations => Outcome::MaxIterations,
            SolverStatus::MaxTime => Outcome::TimeLimit,
            _ => Outcome::NumericalError,
        }
    }
}

/// The structure of Clarabel's data that its data updates keep: dimensions, the sparsity
/// patterns of P (upper triangle) and A (explicit zeros included), the cones, and the settings
/// the solver was built with.
#[derive(Debug, Clone, PartialEq)]
struct Structure {
    P: (usize, Vec<usize>, Vec<usize>),
    A: (usize, usize, Vec<usize>, Vec<usize>),
    cones: Vec<SupportedConeT<f64>>,
    settings: ClarabelSettings,
}

impl Structure {
    fn of(data: &ClarabelData, settings: &ClarabelSettings) -> Self {
        Self {
            P: (data.P.n, data.P.colptr.clone(), data.P.rowval.clone()),
            A: (data.A.m, data.A.n, data.A.colptr.clone(), data.A.rowval.clone()),
            cones: data.cones.clone(),
            settings: *settings,
        }
    }

    /// Same structure as `data` run with `settings` (no allocation).
    fn fits(&self, data: &ClarabelData, settings: &ClarabelSettings) -> bool {
        self.settings == *settings
            && self.P.0 == data.P.n
            && self.P.1 == data.P.colptr
            && self.P.2 == data.P.rowval
            && self.A.0 == data.A.m
            && self.A.1 == data.A.n
            && self.A.2 == data.A.colptr
            && self.A.3 == data.A.rowval
            && self.cones == data.cones
    }
}

/// A Clarabel solver kept between solves, for trajectories.
///
/// Clarabel's setup (equilibration, the KKT matrix, its ordering and symbolic
/// factorisation) depends on the structure of the data only, and consecutive ticks of a
/// trajectory have the same structure: the same hand and contacts give the same dimensions,
/// cones and sparsity patterns (the conic form keeps every entry of E as an explicit entry,
/// zero or not, so the pattern does not depend on the values). `ClarabelCache::run` with
/// `reuse` keeps the solver of the previous run when the new data has its structure and
/// the same settings, and overwrites its data with Clarabel's `update_P`, `update_q`,
/// `update_A` and `update_b` instead of building a new solver. The updates reapply the
/// equilibration computed when the solver was built (Clarabel does not recompute it), so
/// the scaling is that of the first tick of the run of same-structure ticks; the answer is
/// the same to the solver's tolerance (the tests compare reuse with fresh builds). The
/// updates need presolve off and no dropped structural zeros:
/// [`ClarabelSettings::to_clarabel`] sets `presolve_enable = false` and
/// `input_sparse_dropzeros = false` (and the default build has no chordal decomposition).
/// Any other structure, other settings, or an update Clarabel refuses builds a new solver.
///
/// Clarabel has no warm start of its iterates: a reused solver still starts every solve
/// from its default start, so only the setup is saved.
#[derive(Default)]
pub struct ClarabelCache {
    kept: Option<(DefaultSolver<f64>, Structure)>,
    /// What [`Self::prepare`] made ready for [`Self::solve`].
    ready: Ready,
}

/// The solver [`ClarabelCache::prepare`] made ready.
#[derive(Default)]
enum Ready {
    /// Nothing prepared.
    #[default]
    Nothing,
    /// The kept solver, built (`reused == false`) or updated (`reused == true`).
    Kept { reused: bool },
    /// A one-off solver, not kept.
    OneOff(Box<DefaultSolver<f64>>),
    /// Clarabel (or the settings check) refused; why.
    Refused(String),
}

impl Clone for ClarabelCache {
    /// A clone starts empty (its first run builds a solver).
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for ClarabelCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelCache").field("holds_solver", &self.kept.is_some()).finish()
    }
}

impl ClarabelCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Update the kept solver with `data` if it has the same structure and settings; false
    /// (and the cache emptied) otherwise.
    fn update(&mut self, data: &ClarabelData, settings: &ClarabelSettings) -> bool {
        let ok = match self.kept.as_mut() {
            Some((solver, structure)) if structure.fits(data, settings) => solver
                .update_P(&data.P.nzval)
                .and_then(|()| solver.update_q(&data.q))
                .and_then(|()| solver.update_A(&data.A.nzval))
                .and_then(|()| solver.update_b(&data.b))
                .is_ok(),
            _ => false,
        };
        if !ok {
            self.kept = None;
        }
        ok
    }

    /// Make a Clarabel solver for `data` ready with `settings`: with `reuse`, the kept
    /// solver updated when the structure allows (type docs), else a new solver, which is
    /// kept for the next run; without `reuse`, a new solver that is not kept (and the cache
    /// is emptied), built as a one-off solve would be (Clarabel drops explicit zeros).
    pub(crate) fn prepare(&mut self, data: &ClarabelData, settings: &ClarabelSettings, reuse: bool) {
        if reuse && self.update(data, settings) {
            self.ready = Ready::Kept { reused: true };
            return;
        }
        self.kept = None;
        // A solver that may be updated later keeps its structural zeros (the updates
        // overwrite a fixed pattern); a one-off build lets Clarabel drop them, as it always
        // did: explicit zeros change its KKT ordering, and on 2 of the 100 `scale-f2`
        // instances a tight pass built with them ended in numerical error.
        let mut clarabel_settings = settings.to_clarabel();
        clarabel_settings.input_sparse_dropzeros = !reuse;
        let built = match settings.validate() {
            Ok(()) => {
                data.solver(clarabel_settings).map_err(|e| format!("Clarabel refused the data or the settings: {e}"))
            }
            Err(e) => Err(e.to_string()),
        };
        self.ready = match built {
            Ok(solver) if reuse => {
                self.kept = Some((solver, Structure::of(data, settings)));
                Ready::Kept { reused: false }
            }
            Ok(solver) => Ready::OneOff(Box::new(solver)),
            Err(reason) => Ready::Refused(reason),
        };
    }

    /// [`Self::prepare`] on `form` converted to Clarabel's data.
    pub(crate) fn prepare_form(&mut self, form: &ConicForm, settings: &ClarabelSettings, reuse: bool) {
        self.prepare(&ClarabelData::new(form), settings, reuse);
    }

    /// Run the solver made ready by the last [`Self::prepare`] (for `form`) under `limits`:
    /// Clarabel's own time limit is the time left before the deadline, its iteration limit
    /// the smaller of `max_iter` and the budget. A one-off solver is dropped after the run.
    pub(crate) fn solve(&mut self, form: &ConicForm, max_iter: u32, limits: &RunLimits) -> ConicRun {
        let mut one_off = None;
        let (solver, reused) = match std::mem::take(&mut self.ready) {
            Ready::Kept { reused } => match self.kept.as_mut() {
                Some((solver, _)) => (solver, reused),
                None => return ConicRun::refused(form, "no Clarabel solver was prepared".into()),
            },
            Ready::OneOff(solver) => (&mut **one_off.insert(solver), false),
            Ready::Refused(reason) => return ConicRun::refused(form, reason),
            Ready::Nothing => return ConicRun::refused(form, "no Clarabel solver was prepared".into()),
        };
        let mut settings = solver.settings().clone();
        settings.time_limit = limits.deadline.remaining();
        settings.max_iter = limits.iterations(max_iter as usize).try_into().unwrap_or(max_iter);
        if let Err(e) = solver.update_settings(settings) {
            return ConicRun::refused(form, format!("Clarabel refused the limits: {e}"));
        }
        solver.solve();
        let sol = &solver.solution;
        ConicRun {
            info: ClarabelInfo {
                status: Some(sol.status),
                refusal: None,
                // in the units of the program as built (ConicForm::objective_scale)
                primal_objective: (sol.obj_val + form.constant) / form.objective_scale,
                dual_objective: (sol.obj_val_dual + form.constant) / form.objective_scale,
                dual_residual: sol.r_dual,
                primal_residual: sol.r_prim,
                passes: 1,
                reused: usize::from(reused),
            },
            x: sol.x.clone(),
            iterations: sol.iterations as usize,
        }
    }
}
