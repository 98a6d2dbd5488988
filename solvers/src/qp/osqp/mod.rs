//! `osqp-qp` (cargo feature `osqp`): the polyhedral QP of [`crate::qp`] solved by OSQP 0.6.
//!
//! # Status mapping
//!
//! | OSQP status | [`Outcome`] | why |
//! |---|---|---|
//! | `Solved` | `Converged` | then `Solution::assess` says `optimal` (every true constraint holds) or `violated` |
//! | `SolvedInaccurate`, `MaxIterationsReached` | `MaxIterations` | OSQP reports "inaccurate" only when it stopped at a limit |
//! | `TimeLimitReached` | `TimeLimit` | the harness hands OSQP the time left before the solve's deadline |
//! | `PrimalInfeasible` (or inaccurate) | `NumericalError` | see below |
//! | `DualInfeasible`, `NonConvex`, setup failure | `NumericalError` | P is positive (semi)definite, so these are numerical |
//!
//! **QP infeasibility is not reported as `infeasible`.** In handforce `infeasible` means
//! *certified*: no y satisfies the constraints. OSQP's certificate only proves that no y
//! satisfies the conservative polyhedral *inner* approximation with margin kappa; the true
//! problem may well be feasible (the test suite has such an instance). `max_iterations` would
//! be false too (no limit was hit). The honest reading is "the baseline gave up without a
//! point", which is what `numerical_error` ("a solver that gave up") stands for; the precise
//! reason, [`QpStatus::PrimalInfeasible`], is kept in [`OsqpQp::last_info`]. In that case
//! the returned y is the start (when given and valid) or y = 0, i.e. fbar = f_p.
//!
//! # OSQP settings, from a work-precision sweep
//!
//! Defaults ([`OsqpQpSettings::default`]): `eps_abs = eps_rel = 1e-4`, OSQP's Ruiz
//! equilibration (10 passes), rho 0.1 adapted every 25 iterations, termination checked every
//! 25 iterations, polishing on, at most 4000 iterations, and the QP solved in **whitened
//! variables** `x = L^T y` with `P = L L^T` (Cholesky, e x e): J becomes `1/2 |x|^2 + c^T x`,
//! the rows `A L^-T x <= u` keep their units (newtons) and their multipliers. The objective
//! ([`crate::qp::QpObjective::MidRange`]) is strongly convex, which is what ADMM needs; the
//! previous minimum-squeezing objective (J almost linear, regularisation 1e-9) left OSQP at its
//! iteration limit on 98 of the first 100 `paper-ellipse` ticks.
//!
//! The sweep behind the choice (release build, this 2-core machine; first 300 ticks of
//! `paper-ellipse`, whitened, rho 0.1 unless said; cold = no start, warm = the previous
//! tick's forces projected on this basis plus the previous duals; "optimal" counts
//! `Status::Optimal`; row excess is `max_r (A y - u)_r` in N at the returned y; J's error is
//! against Clarabel on the same QP to 1e-11):
//!
//! | eps | Ruiz | adaptive rho | cold: optimal, iterations median / max | warm: optimal, median / max | polished cold / warm | worst row excess cold (N) | median error of J cold |
//! |---|---|---|---|---|---|---|---|
//! | 1e-3 | 10 | every 25 | 300, 75 / 100 | 300, 25 / 75 | 0 / 223 | 4.4e-2 | 5.9e-5 |
//! | 1e-3 | off | every 25 | 300, 100 / 125 | 300, 25 / 100 | 0 / 163 | 6.8e-2 | 6.3e-4 |
//! | 1e-3 | 10 | off | 300, 475 / 525 | 300, 25 / 525 | 255 / 281 | 9.5e-4 | 1e-13 |
//! | **1e-4** | **10** | **every 25** | **300, 175 / 550** | **300, 25 / 100** | **47 / 224** | **8.3e-3** | **3.5e-5** |
//! | 1e-4 | off | every 25 | 300, 250 / 575 | 300, 25 / 125 | 55 / 163 | 8.3e-3 | 7.1e-6 |
//! | 1e-4 | 10 | off | 300, 650 / 725 | 300, 75 / 725 | 274 / 294 | 4.9e-4 | 8e-14 |
//! | 1e-4 | off | off | 300, 3300 / 3300 | 300, 300 / 3300 | 300 / 299 | 4e-14 | 6e-14 |
//! | 1e-4, rho 0.01 | 10 | every 25 | 300, 200 / 400 | 300, 25 / 75 | 59 / 223 | 8.1e-3 | 4.0e-5 |
//! | 1e-4, rho 1 | 10 | every 25 | 300, 275 / 450 | 300, 25 / 125 | 71 / 161 | 8.2e-3 | 2.2e-5 |
//! | 1e-4, not whitened | 10 | every 25 | 300, 275 / 675 | 300, 25 / 250 | 46 / 96 | 8.3e-3 | 4.4e-5 |
//! | 1e-5 | 10 | every 25 | 300, 575 / 2375 | 300, 25 / 750 | 212 / 276 | 8.4e-4 | 3e-13 |
//! | 1e-6 | 10 | every 25 | 288, 1475 / 4000 | 296, 50 / 4000 | 294 / 295 | 2.0e-4 | 7e-14 |
//! | 1e-6 | 10 | off | 300, 1100 / 1900 | 300, 250 / 1275 | 299 / 299 | 1.2e-5 | 6e-14 |
//! | 1e-7 | 10 | off | 300, 1275 / 2950 | 300, 325 / 2325 | 300 / 300 | 5e-14 | 6e-14 |
//! | 1e-8 | 10 | every 25 | 211, 1825 / 4000 | 204, 100 / 4000 | 300 / 300 | 2.0e-4 | 7e-14 |
//! | 1e-8 | off | off | 0, 4000 / 4000 | 299, 2050 / 4000 | 0 / 299 | 4e-8 | 9e-10 |
//!
//! On `finger` and `sphere3` every setting with adaptive rho solves every QP-feasible
//! instance within 200 iterations cold and polishes all of them (J to 1e-13). What makes
//! `paper-ellipse` hard is geometry, not scaling: at its optimum one friction row of each pad
//! is active and its sign twin (the other sign of the pad's tangential `f_x`, which the
//! internal forces barely move: `|E_fx| = 0.06` against 0.15 for the other components) is
//! 4e-3 N away and 2 degrees from parallel. ADMM splits the multiplier between the two rows
//! for hundreds of iterations (0.015 each at eps 1e-4, then 0.029 on one), polishing guesses
//! the wrong active set until it has settled, and no setting of rho, sigma, alpha, the
//! adaptation tolerance or the scaling passes moved that tail. So the default stops at eps
//! 1e-4, the loosest tolerance whose row excess stays below the smallest kappa of the sets
//! (0.01 N): a QP row exceeded by v still implies the true limit with margin kappa - v > 0
//! (module docs of [`crate::qp`]), so the answer is `optimal` in the sense of every other
//! solver, with J within about 1e-4 of the QP optimum where polishing fails (exact where it
//! succeeds). For a precise QP answer use eps 1e-7 with fixed rho (last rows), at 5 to 10
//! times the iterations. [`OsqpQpSettings::with_tolerance`] sets `eps_abs = eps_rel`.
//! Adaptive rho is set to a fixed interval: OSQP 0.6 is built with profiling, and its
//! automatic interval is a fraction of the measured setup time, which makes iteration counts
//! vary from run to run.
//!
//! # Workspace, warm start and timing
//!
//! With [`OsqpQpSettings::reuse_workspace`] (default on), the OSQP workspace is kept between
//! calls and, for a problem with the same number of variables and rows, updated in place
//! (`update_P_A`, `update_lin_cost`, `update_bounds`: a numeric refactorisation, no symbolic
//! one) instead of being set up again, as a control loop solving one problem per tick would do.
//! Matrices are passed dense (explicit zeros included; P is the identity when whitened) so
//! their sparsity pattern depends on the dimensions only. Starting points: with
//! `start = Some(y0)` the solve is warm, `osqp_warm_start(x0, lambda0)` with `x0` from y0 and
//! `lambda0` the multipliers the previous call returned if it had exactly these rows (same
//! [`crate::qp::QpRow`] list: the same contacts and tendons, as on consecutive ticks), zero
//! otherwise ([`QpInfo::warm_duals`] says which), and rho stays where the previous solve
//! adapted it; with `start = None` the solve is cold, even on a reused workspace, so that
//! `None` never depends on history: the duals zero, rho back to its initial value, and the
//! primal at the forces in the middle of every limit projected on E
//! ([`InternalForceProblem::centre_start_into`], the Newton solvers' cold start too; y = 0
//! when a limit is infinite). That point is nearly the minimiser of the mid-range objective
//! without the friction rows, the natural start of a practitioner. Measured against x = 0
//! (release, cold, every instance, one run): median iterations on `paper-ellipse` 275 -> 175
//! (all 1500 optimal either way), `finger` 75 -> 100, `sphere3` 25 -> 25. The sweep table
//! above was taken from x = 0.
//! `prepare` builds the QP data (whitening included) and calls `osqp::Problem::new` (or
//! the update) and the warm start: the harness times it as `setup_seconds`; `run` is
//! `osqp::Problem::solve` (ADMM and polishing), timed as `solve_seconds`. The residuals in [`QpInfo`] are
//! OSQP's, in its variables (the dual residual of the whitened problem is `L^-1` times the
//! one in y).

#![allow(non_snake_case)]

use std::borrow::Cow;
use std::time::Duration;

use nalgebra::{DMatrix, DVector};

use super::{PolyhedralQp, QpError, QpRow};
use crate::registry::Registered;
use crate::settings::SettingsError;
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Run, RunLimits, Solution};

mod settings;
pub use settings::OsqpQpSettings;

/// The QP's errors, under the name this adapter has always used.
pub type OsqpQpError = QpError;

/// OSQP's infinity (`OSQP_INFTY` in its `constants.h`): bounds beyond it are treated as absent.
pub const OSQP_INFINITY: f64 = 1e30;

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

/// A matrix in OSQP's CSC form, dense (nalgebra is column-major, as CSC is).
fn dense_csc(A: &DMatrix<f64>) -> ::osqp::CscMatrix<'static> {
    ::osqp::CscMatrix::from_column_iter_dense(A.nrows(), A.ncols(), A.iter().copied())
}

/// The QP in whitened variables `x = L^T y` (`P = L L^T`): `1/2 |x|^2 + (L^-1 q)^T x`
/// subject to `(A L^-T) x <= u`. The rows, and so their multipliers, are the same.
struct Whitened {
    /// `L^T` (upper triangular).
    Lt: DMatrix<f64>,
    q: DVector<f64>,
    A: DMatrix<f64>,
}

impl Whitened {
    /// `None` when P is not numerically positive definite, or so ill-conditioned (the
    /// squared ratio of the smallest to the largest diagonal entry of L below 1e-10, as for the
    /// almost linear objectives with their 1e-9 regularisation) that `L^-1` would amplify
    /// rounding more than it helps ADMM.
    fn new(qp: &PolyhedralQp) -> Option<Self> {
        let chol = qp.P.clone().cholesky()?;
        let L = chol.l();
        let d = L.diagonal();
        let (lo, hi) = (d.min(), d.max());
        if !(lo > 0.0 && (lo / hi).powi(2) >= 1e-10) {
            return None;
        }
        let q = L.solve_lower_triangular(&qp.q)?;
        // A L^-T = (L^-1 A^T)^T
        let A = L.solve_lower_triangular(&qp.A.transpose())?.transpose();
        Some(Self { Lt: L.transpose(), q, A })
    }

    /// x of y.
    fn to_x(&self, y: &DVector<f64>) -> DVector<f64> {
        &self.Lt * y
    }

    /// y of x (NaN when the triangular solve fails).
    fn to_y(&self, x: &DVector<f64>) -> DVector<f64> {
        self.Lt.solve_upper_triangular(x).unwrap_or_else(|| DVector::from_element(x.len(), f64::NAN))
    }

    /// The identity as OSQP's upper triangle.
    fn P_csc(&self) -> ::osqp::CscMatrix<'static> {
        let e = self.Lt.nrows();
        ::osqp::CscMatrix {
            nrows: e,
            ncols: e,
            indptr: Cow::Owned((0..=e).collect()),
            indices: Cow::Owned((0..e).collect()),
            data: Cow::Owned(vec![1.0; e]),
        }
    }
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
            QpStatus::SolvedInaccurate | QpStatus::MaxIterations => Outcome::MaxIterations,
            QpStatus::TimeLimit => Outcome::TimeLimit,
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
pub struct QpInfo {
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
    /// True when the duals were warm-started from the previous call (a start was given and
    /// the previous call returned duals for the same rows).
    pub warm_duals: bool,
}

/// An OSQP workspace kept between calls, with what it was built for.
struct Cached {
    problem: ::osqp::Problem,
    n: usize,
    m: usize,
    settings: OsqpQpSettings,
    /// Whether P is the identity of the whitened variables (its pattern differs).
    whitened: bool,
}

/// The answer of the previous call, for the dual warm start of the next one.
#[derive(Debug, Clone)]
struct Previous {
    rows: Vec<QpRow>,
    duals: Vec<f64>,
}

/// `osqp-qp`: the polyhedral mid-range QP of [`crate::qp`], solved by OSQP 0.6 (module docs).
#[derive(Default)]
pub struct OsqpQp {
    /// Settings, checked by [`OsqpQp::new`].
    settings: OsqpQpSettings,
    cache: Option<Cached>,
    previous: Option<Previous>,
    last: Option<QpInfo>,
    /// What [`ForceSolver::prepare`] left for [`ForceSolver::run`].
    prepared: Option<Prepared>,
    y: DVector<f64>,
}

/// The state between [`ForceSolver::prepare`] and [`ForceSolver::run`].
enum Prepared {
    /// Nothing to iterate: the answer and its info are known (a formulation error, a
    /// refused setup, no free variable).
    Done(DVector<f64>, Box<QpInfo>),
    /// OSQP is set up (its workspace built or updated, its iterates warm started).
    Ready {
        qp: Box<PolyhedralQp>,
        white: Option<Whitened>,
        /// The answer when OSQP returns no point: the start, or y = 0.
        fallback: DVector<f64>,
        reuse: bool,
        warm_duals: bool,
    },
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

    /// A solver with the given settings, or the [`SettingsError`] naming the first setting
    /// out of range ([`OsqpQpSettings::validate`]).
    ///
    /// ```
    /// use handforce_solvers::qp::osqp::{OsqpQp, OsqpQpSettings};
    /// assert!(OsqpQp::new(OsqpQpSettings::default()).is_ok());
    /// let err = OsqpQp::new(OsqpQpSettings { rho: 0.0, ..Default::default() }).unwrap_err();
    /// assert_eq!(err.field, "rho");
    /// ```
    pub fn new(settings: OsqpQpSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, ..Self::default() })
    }

    /// The settings this solver runs with.
    pub fn settings(&self) -> &OsqpQpSettings {
        &self.settings
    }

    /// OSQP's numbers for the last solve, if any.
    pub fn last_info(&self) -> Option<&QpInfo> {
        self.last.as_ref()
    }

    /// Solve and return the report too (also kept in [`Self::last_info`], which is how the
    /// [`ForceSolver::solve`] path exposes it).
    pub fn solve_with_info(
        &mut self,
        problem: &InternalForceProblem,
        start: Option<&DVector<f64>>,
    ) -> (Solution, QpInfo) {
        let solution = self.solve(problem, start);
        let info = self.last.clone().expect("every run leaves its info");
        (solution, info)
    }

    /// The info of a run that never reached OSQP's iterations.
    fn failed(err: OsqpQpError, rows: usize) -> QpInfo {
        QpInfo {
            status: QpStatus::Failed(err),
            objective: None,
            duals: None,
            primal_residual: None,
            dual_residual: None,
            polished: false,
            iterations: 0,
            rows,
            reused_workspace: false,
            warm_duals: false,
        }
    }

    /// Build the QP, set OSQP up (or update its workspace) and warm start its iterates.
    fn prepare_inner(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Prepared {
        let e = problem.dim();
        let fallback = start.cloned().unwrap_or_else(|| DVector::zeros(e));
        let qp = match PolyhedralQp::build(problem, &self.settings.formulation) {
            Ok(qp) => qp,
            Err(err) => return Prepared::Done(fallback, Box::new(Self::failed(err, 0))),
        };
        let m = qp.num_rows();

        if e == 0 {
            // Nothing to choose: the QP is feasible iff every row holds at y = ().
            let feasible = qp.u.iter().all(|&ur| ur >= 0.0);
            let info = QpInfo {
                status: if feasible { QpStatus::TrivialFeasible } else { QpStatus::TrivialInfeasible },
                objective: feasible.then_some(qp.constant),
                duals: feasible.then(|| DVector::zeros(m)),
                primal_residual: None,
                dual_residual: None,
                polished: false,
                iterations: 0,
                rows: m,
                reused_workspace: false,
                warm_duals: false,
            };
            return Prepared::Done(DVector::zeros(0), Box::new(info));
        }

        let white = if self.settings.whiten { Whitened::new(&qp) } else { None };
        let (P, A, q) = match &white {
            Some(w) => (w.P_csc(), dense_csc(&w.A), w.q.clone()),
            None => (P_csc(&qp), dense_csc(&qp.A), qp.q.clone()),
        };
        let l = vec![-OSQP_INFINITY; m];
        let u: Vec<f64> = qp.u.iter().map(|&v| v.min(OSQP_INFINITY)).collect();
        let settings = self.settings;
        let reuse = settings.reuse_workspace
            && self
                .cache
                .as_ref()
                .is_some_and(|c| c.n == e && c.m == m && c.settings == settings && c.whitened == white.is_some());
        if reuse {
            let cached = self.cache.as_mut().expect("checked above");
            cached.problem.update_P_A(P, A);
            cached.problem.update_lin_cost(q.as_slice());
            cached.problem.update_bounds(&l, &u);
        } else {
            self.cache = None;
            match ::osqp::Problem::new(P, q.as_slice(), A, &l, &u, &settings.osqp()) {
                Ok(problem) => self.cache = Some(Cached { problem, n: e, m, settings, whitened: white.is_some() }),
                Err(err) => {
                    return Prepared::Done(fallback, Box::new(Self::failed(OsqpQpError::Setup(err.to_string()), m)))
                }
            }
        }
        let mut warm_duals = false;
        let cached = self.cache.as_mut().expect("built or reused above");
        match start {
            // warm: the primal start, and the duals of the previous call if it had these rows
            Some(s) => {
                let duals = self.previous.as_ref().filter(|p| p.rows == qp.rows).map(|p| p.duals.clone());
                warm_duals = duals.is_some();
                let x0 = white.as_ref().map_or_else(|| s.clone(), |w| w.to_x(s));
                cached.problem.warm_start(x0.as_slice(), &duals.unwrap_or_else(|| vec![0.0; m]));
            }
            // cold, even on a reused workspace: the centre start (module docs), zero duals
            // and the initial rho
            None => {
                let yc = problem.centre_start();
                let x0 = white.as_ref().map_or_else(|| yc.clone(), |w| w.to_x(&yc));
                cached.problem.warm_start(x0.as_slice(), &vec![0.0; m]);
                if reuse {
                    cached.problem.update_rho(settings.rho);
                }
            }
        }
        Prepared::Ready { qp: Box::new(qp), white, fallback, reuse, warm_duals }
    }

    /// Run OSQP on what [`Self::prepare_inner`] set up, under `limits` (OSQP's own time and
    /// iteration limits); the answer and its info.
    fn run_inner(&mut self, prepared: Prepared, limits: &RunLimits) -> (DVector<f64>, QpInfo) {
        let (qp, white, fallback, reuse, warm_duals) = match prepared {
            Prepared::Done(y, info) => return (y, *info),
            Prepared::Ready { qp, white, fallback, reuse, warm_duals } => (qp, white, fallback, reuse, warm_duals),
        };
        let m = qp.num_rows();
        let Some(cached) = self.cache.as_mut() else {
            return (fallback, Self::failed(OsqpQpError::Setup("OSQP was not set up".into()), m));
        };
        // OSQP reads a zero duration as "no limit": an expired deadline is the smallest one
        let left = Duration::from_secs_f64(limits.deadline.remaining()).max(Duration::from_nanos(1));
        cached.problem.update_time_limit(Some(left));
        cached.problem.update_max_iter(
            limits.iterations(self.settings.max_iter as usize).try_into().unwrap_or(self.settings.max_iter),
        );
        let status = cached.problem.solve();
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
        let mut info = QpInfo {
            status: qp_status,
            objective: None,
            duals: None,
            primal_residual: None,
            dual_residual: None,
            polished: false,
            iterations,
            rows: m,
            reused_workspace: reuse,
            warm_duals,
        };
        let y = match point {
            Some(s) => {
                let x = DVector::from_column_slice(s.x());
                let y = white.as_ref().map_or(x.clone(), |w| w.to_y(&x));
                info.objective = Some(qp.objective(&y));
                info.duals = Some(DVector::from_column_slice(s.y()));
                info.primal_residual = Some(s.pri_res());
                info.dual_residual = Some(s.dua_res());
                info.polished = matches!(s.polish_status(), ::osqp::PolishStatus::Successful);
                self.previous = Some(Previous { rows: qp.rows.clone(), duals: s.y().to_vec() });
                y
            }
            None => {
                self.previous = None;
                fallback
            }
        };
        (y, info)
    }
}

impl Registered for OsqpQp {
    const NAME: &'static str = Self::NAME;
    const DESCRIPTION: &'static str = "force-distribution QP (mid-range objective, inscribed friction pyramids), OSQP";
    const EXACT: bool = false;
    const HAS_TOLERANCE: bool = true;
    fn settings() -> Vec<(&'static str, String)> {
        OsqpQpSettings::default().describe()
    }
    fn at_tolerance(tol: f64) -> Result<Self, SettingsError> {
        Self::new(OsqpQpSettings::default().with_tolerance(tol))
    }
}

impl ForceSolver for OsqpQp {
    fn name(&self) -> &str {
        Self::NAME
    }

    /// Build the QP and set OSQP up: its workspace updated when the structure allows, its
    /// iterates warm started from the start (and the previous duals) or the centre start.
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        self.prepared = Some(self.prepare_inner(problem, start));
    }

    /// OSQP's ADMM iterations under the limits.
    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        let prepared = self.prepared.take().unwrap_or_else(|| {
            Prepared::Done(
                DVector::zeros(problem.dim()),
                Box::new(Self::failed(OsqpQpError::Setup("OsqpQp::run before prepare".into()), 0)),
            )
        });
        let (y, info) = self.run_inner(prepared, limits);
        let run = Run::new(info.status.outcome(), info.iterations);
        self.y = y;
        self.last = Some(info);
        run
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }
}
