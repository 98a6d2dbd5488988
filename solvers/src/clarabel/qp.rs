//! `clarabel-qp`: the force-distribution QP of [`crate::qp`] with **exact** friction cones,
//! solved by Clarabel in one pass.
//!
//! ```text
//! minimise   J(y)                       (the QP's objective, QpObjective::MidRange by default)
//! subject to sigma_i(y) <= -kappa       (every Table-I row, eq. 25, norms as second-order cones)
//!            nu_h(y)    <= -kappa       (every Table-II row, eq. 26)
//! ```
//!
//! The constraints are [`ConicForm::within_kappa`]: the rows of `osqp-qp`'s polyhedral QP
//! without the linearisation (the QP replaces each friction cone by an inscribed pyramid,
//! module docs of [`crate::qp`]). The same objective under both constraint sets shows the
//! price of linearised cones: `osqp-qp` can only be more conservative (its feasible set is
//! inside this one), so its J is at least this solver's, and its margins are those of a
//! smaller set.
//!
//! Settings are Clarabel's own defaults ([`ClarabelSettings::clarabel_defaults`]), one pass,
//! no rescaling: how a practitioner runs Clarabel on a QP with cones. The answer is
//! converged when the duality certificate on J holds (the value of J recomputed at the
//! returned y against Clarabel's dual objective, 1e-6 relative). A certificate of primal
//! infeasibility says that no y keeps every limit with margin kappa, which is not the
//! problem's infeasibility (a margin between 0 and kappa may still exist): it is reported as a
//! numerical error, as `osqp-qp` does.
//!
//! As for every solver, the returned [`Solution::objective`](handforce_problems::Solution::objective) is V(y) (eq. 30) at the QP's
//! minimiser, via [`Solution::assess`](handforce_problems::Solution::assess).

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::conic::ConicForm;
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Run, RunLimits};

use super::{ClarabelCache, ClarabelData, ClarabelInfo, ClarabelSettings};
use crate::qp::{quadratic_value, QpFormulation};
use crate::registry::Registered;
use crate::settings::SettingsError;

/// Settings of [`ClarabelQp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelQpSettings {
    /// Clarabel's tolerances and the certificate on J. Default
    /// [`ClarabelSettings::clarabel_defaults`].
    pub clarabel: ClarabelSettings,
    /// The objective and its regularisation (the force bound is not used: the cones are
    /// exact). Default: `osqp-qp`'s, [`QpFormulation::default`].
    pub formulation: QpFormulation,
}

impl Default for ClarabelQpSettings {
    fn default() -> Self {
        Self { clarabel: ClarabelSettings::clarabel_defaults(), formulation: QpFormulation::default() }
    }
}

impl ClarabelQpSettings {
    /// Check every setting ([`ClarabelSettings::validate`], the regularisation finite and >= 0).
    pub fn validate(&self) -> Result<(), SettingsError> {
        crate::settings::nonnegative("regularization", self.formulation.regularization)?;
        self.clarabel.validate()
    }

    /// These settings at accuracy `tol` ([`ClarabelSettings::at_accuracy`]).
    pub fn with_tolerance(self, tol: f64) -> Self {
        Self { clarabel: self.clarabel.at_accuracy(tol), ..self }
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let mut out = vec![
            ("objective", format!("{:?} (the osqp-qp objective)", self.formulation.objective)),
            ("constraints", "sigma_i(y) <= -kappa with exact second-order cones".into()),
            ("passes", "one".into()),
        ];
        out.extend(self.clarabel.describe());
        out
    }
}

/// The program of one solve: the form and J's `P`, `q` and constant.
type Program = (ConicForm, DMatrix<f64>, DVector<f64>, f64);

/// `clarabel-qp`: the QP's objective under the exact cones (module docs).
#[derive(Debug, Clone, Default)]
pub struct ClarabelQp {
    settings: ClarabelQpSettings,
    last_info: Option<ClarabelInfo>,
    last_objective: Option<f64>,
    cache: ClarabelCache,
    /// The program [`ForceSolver::prepare`] built: the form and J's `P`, `q` and constant,
    /// or why it could not be built.
    prepared: Option<Result<Program, String>>,
    y: DVector<f64>,
}

impl ClarabelQp {
    /// Registry name.
    pub const NAME: &'static str = "clarabel-qp";

    /// A solver with these settings, checked ([`ClarabelQpSettings::validate`]).
    pub fn new(settings: ClarabelQpSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, ..Self::default() })
    }

    /// The settings.
    pub fn settings(&self) -> &ClarabelQpSettings {
        &self.settings
    }

    /// Clarabel's numbers for the last solve.
    pub fn last_info(&self) -> Option<&ClarabelInfo> {
        self.last_info.as_ref()
    }

    /// J at the last returned y (with the regularisation), when Clarabel converged.
    pub fn last_objective(&self) -> Option<f64> {
        self.last_objective
    }
}

impl Registered for ClarabelQp {
    const NAME: &'static str = Self::NAME;
    const DESCRIPTION: &'static str =
        "the osqp-qp objective with exact friction cones, Clarabel (one pass, its defaults)";
    const EXACT: bool = false;
    const HAS_TOLERANCE: bool = true;
    fn settings() -> Vec<(&'static str, String)> {
        ClarabelQpSettings::default().describe()
    }
    fn at_tolerance(tol: f64) -> Result<Self, SettingsError> {
        Self::new(ClarabelQpSettings::default().with_tolerance(tol))
    }
}

impl ForceSolver for ClarabelQp {
    fn name(&self) -> &str {
        Self::NAME
    }

    /// Build the program and make a Clarabel solver ready for it: the solver of the previous
    /// solve, updated, when a start is given and the structure allows (module docs of
    /// [`super`]); the start's values are ignored (Clarabel has no warm start).
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        self.last_info = None;
        self.last_objective = None;
        self.y = DVector::zeros(problem.dim());
        self.prepared = Some(match ConicForm::within_kappa(problem) {
            Ok(form) => {
                let f = self.settings.formulation;
                let (P, q, constant) = f.objective.quadratic(problem, f.regularization);
                let data = ClarabelData::new(&form).with_quadratic(&form, &P, &q);
                self.cache.prepare(&data, &self.settings.clarabel, start.is_some());
                Ok((form, P, q, constant))
            }
            Err(err) => Err(format!("the conic form: {err}")),
        });
    }

    /// One Clarabel pass; converged when the duality certificate on J holds.
    fn run(&mut self, _: &InternalForceProblem, limits: &RunLimits) -> Run {
        let (form, P, q, constant) = match self.prepared.take() {
            Some(Ok(prepared)) => prepared,
            Some(Err(reason)) => {
                self.last_info = Some(ClarabelInfo::refused(reason));
                return Run::new(Outcome::NumericalError, 0);
            }
            None => return Run::new(Outcome::NumericalError, 0),
        };
        let run = self.cache.solve(&form, self.settings.clarabel.max_iter, limits);
        self.y = form.extract_y(&run.x);
        let J = quadratic_value(&P, &q, 0.0, &self.y);
        // the certificate compares J without its constant with Clarabel's dual objective
        let outcome = match run.outcome(J, &self.settings.clarabel) {
            Outcome::Converged => {
                self.last_objective = Some(J + constant);
                Outcome::Converged
            }
            o @ (Outcome::MaxIterations | Outcome::TimeLimit) => o,
            _ => Outcome::NumericalError,
        };
        self.last_info = Some(run.info.clone());
        Run { outcome, iterations: run.iterations, passes: Some(run.info.passes) }
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }
}

/// The minimiser of the polyhedral QP `qp` (`min 1/2 y'Py + q'y s.t. A y <= u`, the problem
/// `osqp-qp` solves) by Clarabel with `settings`: the QP's referee (the reference J of
/// outside QP answers, and of the QP export's test). `None` unless Clarabel ends `Solved` or
/// `AlmostSolved` (e.g. `PrimalInfeasible`: the polyhedron is empty).
pub fn polyhedral_qp_minimiser(qp: &crate::qp::PolyhedralQp, settings: &ClarabelSettings) -> Option<DVector<f64>> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{IPSolver, SolverStatus, SupportedConeT};
    let (e, m) = (qp.num_variables(), qp.num_rows());
    let upper = (0..e).flat_map(|j| (0..=j).map(move |i| (i, j))).map(|(i, j)| (i, j, qp.P[(i, j)])).collect();
    let (mut col_ptr, mut rows, mut vals) = (vec![0], Vec::new(), Vec::new());
    for j in 0..e {
        for i in (0..m).filter(|&i| qp.A[(i, j)] != 0.0) {
            rows.push(i);
            vals.push(qp.A[(i, j)]);
        }
        col_ptr.push(rows.len());
    }
    let data = super::ClarabelData {
        P: super::upper_csc(e, upper),
        q: qp.q.as_slice().to_vec(),
        A: CscMatrix::new(m, e, col_ptr, rows, vals),
        b: qp.u.as_slice().to_vec(),
        cones: vec![SupportedConeT::NonnegativeConeT(m)],
    };
    let mut solver = data.solver(settings.to_clarabel()).ok()?;
    solver.solve();
    matches!(solver.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
        .then(|| DVector::from_column_slice(&solver.solution.x))
}
