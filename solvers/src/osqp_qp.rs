//! `osqp-qp` (cargo feature `osqp`): the classical QP force distribution, the baseline a
//! roboticist would compare the barrier method of section IV to.
//!
//! # The QP
//!
//! Every constraint of the problem (Table I for contacts, eq. (25); Table II for tendons,
//! eq. (26)) is replaced by *linear* rows whose feasible set lies inside the true constraint
//! with margin kappa. With `fbar(y) = f_p + E y` (eq. 24) every row is affine in y. The norms
//! of the problem are the smoothed ones, `||x||_eps = sqrt(||x||^2 + eps^2) = ||(x, eps)||_2`.
//! A row `sigma = alpha ||f||_eps + beta ||m||_eps + gamma f_z + delta <= -kappa` of Table I
//! (coefficients from [`ContactLimits::table_one`]) is implied by
//! `alpha B_f + beta B_m + gamma f_z + delta <= -kappa` for any upper bounds
//! `B_f >= ||f||_eps`, `B_m >= ||m||_eps` (alpha, beta >= 0). Both bounds are maxima of affine
//! functions, so each row becomes one linear row per combination of pieces.
//!
//! **Moments** (torsion): `||m||_eps <= ||(m, eps)||_1 = max_t (t^T m) + eps` over sign vectors
//! `t in {-1, 1}^nm` (exact for the single torsion component of a soft finger at eps = 0).
//!
//! **Forces**, with `f = (f_t, f_z)`, f_t the nf - 1 tangential components; two choices
//! ([`ForceBound`]):
//!
//! * [`ForceBound::OneNorm`]: `||f||_eps <= sum_j |f_j| + eps`. The sign vectors are expanded
//!   only for the tangential components, with `|f_z| = f_z`, which halves the rows (2^(nf-1)
//!   instead of 2^nf). This is exact, not a further approximation: the kept friction row with
//!   `s_j = sign(f_j)` reads `alpha (sum_t |f_t| + eps) + beta (...) + (alpha - 1) f_z <= -kappa`,
//!   and since `alpha = (1 + mu^2)^-1/2 < 1` (mu > 0) it forces `f_z >= kappa / (1 - alpha) > 0`;
//!   where `f_z > 0`, a dropped row (`s_z = -1`) is implied by its kept twin (`s_z = +1`), so the
//!   halved and the full row sets define the same polyhedron (the tests check this at random
//!   points). This bound is loose along the cone axis: at m = 0 the friction rows only admit
//!   `sum_t |f_t| <= (sqrt(1 + mu^2) - 1) f_z`, i.e. 0.28 f_z at mu = 0.8 instead of mu f_z,
//!   and it makes both reference instances (`reference-sphere3*.json`) QP-infeasible.
//! * [`ForceBound::InscribedPyramid`] (default): on the pyramid
//!   `D = { sum_t |f_t| + eps <= mu f_z }` (2^(nf-1) extra rows, no margin: a domain, not a
//!   limit), `||f||_eps <= f_z + s (sum_t |f_t| + eps)` with `s = (sqrt(1 + mu^2) - 1) / mu`
//!   ([`chord_slope`]). Proof: with `a = ||(f_t, eps)||_1 in [0, mu f_z]`,
//!   `||f||_eps <= sqrt(f_z^2 + a^2)`, a convex function of a, lies below its chord between
//!   `a = 0` and `a = mu f_z`. The rows again expand the tangential signs only (f_z >= 0 on D).
//!   At m = 0, eps = 0 the friction rows are exactly the classical inscribed friction pyramid
//!   `sum_t |f_t| <= mu f_z - kappa / (alpha s)`, the standard linearised cone of QP force
//!   distribution; the max-force rows are tighter than the 1-norm ones too (s < 1).
//!
//! Per contact: max force `B_f <= f_max - kappa`; min normal force `f_z >= f_min + kappa`
//! (already linear, one row); friction with torsion `alpha B_f + beta B_m - f_z <= -kappa`
//! (a pyramidal cone, 2^(nf-1+nm) rows). Tendons: `t_h <= t_max - kappa` and
//! `t_h >= t_min + kappa` (Table II is linear: exact, one row each).
//!
//! Consequence: **any feasible point of the QP satisfies every true constraint of the problem
//! with margin kappa**, `sigma_i(y) <= -kappa` and `nu_h(y) <= -kappa`, so its
//! [`Solution::min_margin`] is `>= kappa` up to the solver's tolerance. The approximation is
//! conservative, so the QP can be infeasible while the true problem is not.
//!
//! **Objective** ([`QpObjective`]): by default minimum squeezing,
//!
//! ```text
//! J(y) = 1/2 sum_contacts f_z(y)^2 + 1/2 sum_tendons t_h(y)^2 + (reg / 2) ||y||^2,
//! ```
//!
//! the least normal force and tendon effort that keeps every row: the classical choice
//! (internal forces cost energy and wear), which holds the grasp at the edge of the pyramid,
//! i.e. with true margins close to kappa, so V at the QP's point is large (on
//! `reference-sphere3.json` V = 495.7 against min V = 1.2955). The tiny `reg`
//! ([`QpFormulation::regularization`], default 1e-9) keeps `P` positive definite when E has
//! directions that change neither f_z nor t (tangential forces, torsion); those directions are
//! then fixed only to OSQP's tolerance, so y (not J) can differ between cold and warm solves.
//! [`QpObjective::MinForceNorm`], `1/2 ||fbar(y)||^2 + (reg / 2) ||y||^2`, is the strictly
//! convex alternative with a unique minimiser.
//!
//! J is reported in [`QpReport::objective`]; the returned [`Solution::objective`] is the
//! barrier cost V(y) of eq. (30) at the QP's minimiser, via [`Solution::assess`], so that
//! every solver is judged by the same yardstick.
//!
//! **Size.** Per contact with nf force and nm moment components: 2^(nf-1) pyramid rows (with
//! [`ForceBound::InscribedPyramid`]), 2^(nf-1) max-force rows, 1 min-normal row and
//! 2^(nf-1+nm) friction rows (17 for a soft finger, nf = 3, nm = 1); 2 rows per tendon.
//! [`PolyhedralQp`] is the QP as plain data, built once per solve.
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

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use handforce_problems::problem::ConstraintKind;
use handforce_problems::{ContactLimits, ForceSolver, InternalForceProblem, Outcome, Solution};

/// OSQP's infinity (`OSQP_INFTY` in its `constants.h`): bounds beyond it are treated as absent.
pub const OSQP_INFINITY: f64 = 1e30;

/// Largest number of sign combinations (`2^(nf - 1 + nm)`) accepted for one friction row.
/// A contact with more components would need more than 65536 rows; it is refused with
/// [`OsqpQpError::TooManyRows`] rather than allocated.
pub const MAX_SIGN_ROWS: usize = 1 << 16;

/// Errors of the QP construction and of OSQP's setup.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OsqpQpError {
    /// A setting is out of its admissible range.
    #[error("setting `{field}`: {reason}")]
    Settings {
        /// Name of the setting.
        field: &'static str,
        /// Why it is wrong.
        reason: String,
    },
    /// The sign expansion of one contact would exceed [`MAX_SIGN_ROWS`] rows.
    #[error("contact {contact} (`{name}`): {components} force/moment components need 2^{exponent} sign rows (limit {limit})")]
    TooManyRows {
        /// Index of the contact.
        contact: usize,
        /// Its name.
        name: String,
        /// nf + nm.
        components: usize,
        /// nf - 1 + nm.
        exponent: usize,
        /// [`MAX_SIGN_ROWS`].
        limit: usize,
    },
    /// `osqp::Problem::new` refused the data or the settings.
    #[error("OSQP setup failed: {0}")]
    Setup(String),
}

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

    fn osqp(&self) -> osqp::Settings {
        osqp::Settings::default()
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

/// How the force norm `||f||_eps` of Table I is bounded above by linear rows (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForceBound {
    /// `||f||_eps <= sum_j |f_j| + eps` everywhere (with `|f_z| = f_z`, see the module docs):
    /// the plain 1-norm bound. Simple but loose along the cone: at m = 0 it only admits
    /// `sum_t |f_t| <= (sqrt(1 + mu^2) - 1) f_z`, 0.28 f_z at mu = 0.8.
    OneNorm,
    /// `||f||_eps <= f_z + s (sum_t |f_t| + eps)` on the inscribed pyramid
    /// `sum_t |f_t| + eps <= mu f_z` (extra rows), with `s = (sqrt(1 + mu^2) - 1) / mu`: the chord
    /// of the norm across the pyramid. At m = 0, eps = 0 the friction rows become the classical
    /// inscribed friction pyramid `sum_t |f_t| <= mu f_z`. The default.
    #[default]
    InscribedPyramid,
}

/// The objective J of the QP (module docs, "Objective").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QpObjective {
    /// `1/2 sum_contacts f_z^2 + 1/2 sum_tendons t_h^2`: minimum squeezing, the least normal
    /// force and tendon effort that keeps every row. Flat along the directions of E that move
    /// neither f_z nor t (tangential forces, torsion), where only the regularisation decides.
    /// The default.
    #[default]
    MinSqueezing,
    /// `1/2 ||fbar(y)||^2`: minimum-norm force (every component, contacts and tendons).
    /// Strictly convex for every problem (E has full column rank; with an orthonormal E its
    /// Hessian is the identity), so the minimiser is unique without regularisation.
    MinForceNorm,
}

/// What QP [`PolyhedralQp::build`] writes: the bound of the force norm, the objective, and
/// the regularisation `(reg / 2) ||y||^2` added to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpFormulation {
    /// Default [`ForceBound::InscribedPyramid`].
    pub force_bound: ForceBound,
    /// Default [`QpObjective::MinSqueezing`].
    pub objective: QpObjective,
    /// `reg` (N^2 per unit of y^2, finite, >= 0). Default 1e-9.
    pub regularization: f64,
}

impl Default for QpFormulation {
    fn default() -> Self {
        Self { force_bound: ForceBound::InscribedPyramid, objective: QpObjective::MinSqueezing, regularization: 1e-9 }
    }
}

/// What one row of [`PolyhedralQp`] stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QpRowKind {
    /// Approximates this constraint of [`InternalForceProblem::constraint_kinds`] with margin kappa.
    Constraint(ConstraintKind),
    /// A face of the inscribed pyramid on which the bound of [`ForceBound::InscribedPyramid`]
    /// holds (no margin: it is a domain, not a limit of the problem).
    PyramidDomain,
}

/// One row of [`PolyhedralQp`]: what it stands for and its owner (contact or tendon index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct QpRow {
    /// What the row stands for.
    pub kind: QpRowKind,
    /// Contact index (Table I and pyramid rows) or tendon index (Table II rows).
    pub owner: usize,
}

/// The polyhedral QP of the module docs, over y, as plain data:
///
/// ```text
/// min  J(y) = 1/2 y^T P y + q^T y + constant     s.t.  A y <= u.
/// ```
///
/// Rows are grouped by contact (pyramid-domain rows when [`ForceBound::InscribedPyramid`],
/// max-force sign rows, the min-normal row, friction sign rows), then two rows per tendon
/// (max, min). A Table I/II row r is `b_r(y) + kappa <= 0` with `b_r` an affine function
/// bounding the sigma (eq. 25) or nu (eq. 26) it stands for from above (on the pyramid
/// domain), so `A y <= u` implies every `sigma_i <= -kappa` and `nu_h <= -kappa`.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyhedralQp {
    /// Hessian of J (e x e, symmetric, positive definite when `regularization > 0`).
    pub P: DMatrix<f64>,
    /// Linear term of J (length e).
    pub q: DVector<f64>,
    /// Constant term of J: 1/2 of the squared normal forces and tensions of f_p.
    pub constant: f64,
    /// Row matrix (m x e).
    pub A: DMatrix<f64>,
    /// Upper bounds (length m).
    pub u: DVector<f64>,
    /// What each row stands for (length m).
    pub rows: Vec<QpRow>,
}

/// Number of rows one contact gets: 2^(nf-1) pyramid rows (if any), 2^(nf-1) max-force rows,
/// one min-normal row, 2^(nf-1+nm) friction rows.
fn contact_row_count(index: usize, c: &ContactLimits, bound: ForceBound) -> Result<usize, OsqpQpError> {
    let nf = c.force.len();
    let nm = c.moment.len();
    let exponent = nf.saturating_sub(1) + nm;
    if exponent >= usize::BITS as usize || (1usize << exponent) > MAX_SIGN_ROWS {
        return Err(OsqpQpError::TooManyRows {
            contact: index,
            name: c.name.clone(),
            components: nf + nm,
            exponent,
            limit: MAX_SIGN_ROWS,
        });
    }
    let tangential = 1usize << nf.saturating_sub(1);
    let pyramid = if bound == ForceBound::InscribedPyramid { tangential } else { 0 };
    Ok(pyramid + tangential + 1 + (1usize << exponent))
}

/// Chord slope `s = (sqrt(1 + rho^2) - 1) / rho` of `sqrt(1 + a^2)` over `a in [0, rho]`.
pub fn chord_slope(rho: f64) -> f64 {
    // Written without cancellation: (sqrt(1 + r^2) - 1) / r = r / (sqrt(1 + r^2) + 1).
    rho / ((1.0 + rho * rho).sqrt() + 1.0)
}

impl PolyhedralQp {
    /// Build the QP of `problem` (module docs) as `formulation` says.
    pub fn build(problem: &InternalForceProblem, formulation: &QpFormulation) -> Result<Self, OsqpQpError> {
        let QpFormulation { force_bound: bound, objective, regularization } = *formulation;
        if !(regularization.is_finite() && regularization >= 0.0) {
            return Err(OsqpQpError::Settings {
                field: "regularization",
                reason: format!("must be finite and >= 0, found {regularization}"),
            });
        }
        let fp = problem.particular();
        let E = problem.internal_basis();
        let e = problem.dim();
        let kappa = problem.kappa();
        let eps = problem.norm_smoothing();

        let mut m = 2 * problem.tendons().len();
        for (i, c) in problem.contacts().iter().enumerate() {
            m += contact_row_count(i, c, bound)?;
        }
        let mut A = DMatrix::zeros(m, e);
        let mut u = DVector::zeros(m);
        let mut rows = Vec::with_capacity(m);
        let mut r = 0;
        // Row r: sum_i w_i fbar_i + c0 <= -margin, i.e.
        // (sum_i w_i E_i) y <= -margin - c0 - sum_i w_i fp_i.
        let mut push = |terms: &[(usize, f64)], c0: f64, margin: f64, row: QpRow| {
            let mut rhs = -margin - c0;
            for &(i, w) in terms {
                rhs -= w * fp[i];
                for j in 0..e {
                    A[(r, j)] += w * E[(i, j)];
                }
            }
            u[r] = rhs;
            rows.push(row);
            r += 1;
        };

        let mut terms: Vec<(usize, f64)> = Vec::new();
        for (owner, c) in problem.contacts().iter().enumerate() {
            let tangential: Vec<usize> = c.force.iter().copied().filter(|&i| i != c.normal).collect();
            let n_tangential_patterns = 1usize << tangential.len();
            // ||f||_eps <= f_z + tau (s^T f_t + eps) for every sign vector s of the tangential
            // components: tau = 1 for the 1-norm, tau = chord slope on the pyramid.
            let tau = match bound {
                ForceBound::OneNorm => 1.0,
                ForceBound::InscribedPyramid => {
                    // Domain: s^T f_t + eps - mu f_z <= 0 for every s.
                    for sf in 0..n_tangential_patterns {
                        terms.clear();
                        terms.push((c.normal, -c.mu));
                        for (j, &i) in tangential.iter().enumerate() {
                            terms.push((i, sign(sf, j)));
                        }
                        push(&terms, eps, 0.0, QpRow { kind: QpRowKind::PyramidDomain, owner });
                    }
                    chord_slope(c.mu)
                }
            };
            let kinds = [ConstraintKind::MaxForce, ConstraintKind::MinNormal, ConstraintKind::Friction];
            for (coef, kind) in c.table_one().iter().zip(kinds) {
                let row = QpRow { kind: QpRowKind::Constraint(kind), owner };
                let use_force = coef.alpha != 0.0;
                let use_moment = coef.beta != 0.0 && !c.moment.is_empty();
                let force_patterns = if use_force { n_tangential_patterns } else { 1 };
                let moment_patterns = if use_moment { 1usize << c.moment.len() } else { 1 };
                // alpha (f_z + tau (s^T f_t + eps)) + beta (t^T m + eps) + gamma f_z + delta <= -kappa
                let c0 = coef.delta
                    + if use_force { coef.alpha * tau * eps } else { 0.0 }
                    + if use_moment { coef.beta * eps } else { 0.0 };
                for sf in 0..force_patterns {
                    for sm in 0..moment_patterns {
                        terms.clear();
                        terms.push((c.normal, coef.gamma + if use_force { coef.alpha } else { 0.0 }));
                        if use_force {
                            for (j, &i) in tangential.iter().enumerate() {
                                terms.push((i, coef.alpha * tau * sign(sf, j)));
                            }
                        }
                        if use_moment {
                            for (j, &i) in c.moment.iter().enumerate() {
                                terms.push((i, coef.beta * sign(sm, j)));
                            }
                        }
                        push(&terms, c0, kappa, row);
                    }
                }
            }
        }
        for (owner, t) in problem.tendons().iter().enumerate() {
            let kinds = [ConstraintKind::MaxTension, ConstraintKind::MinTension];
            for (coef, kind) in t.table_two().iter().zip(kinds) {
                push(&[(t.index, coef.rho)], coef.eta, kappa, QpRow { kind: QpRowKind::Constraint(kind), owner });
            }
        }
        debug_assert_eq!(r, m);

        // J = 1/2 sum_{i in S} (fp_i + E_i y)^2 + reg/2 |y|^2, with S every component of fbar
        // (MinForceNorm) or the normal forces and tensions (MinSqueezing).
        let mut P = DMatrix::identity(e, e) * regularization;
        let mut q = DVector::zeros(e);
        let mut constant = 0.0;
        let squared: Vec<usize> = match objective {
            QpObjective::MinForceNorm => (0..problem.len()).collect(),
            QpObjective::MinSqueezing => {
                problem.contacts().iter().map(|c| c.normal).chain(problem.tendons().iter().map(|t| t.index)).collect()
            }
        };
        for i in squared {
            let Ei = E.row(i).transpose();
            P.ger(1.0, &Ei, &Ei, 1.0);
            q.axpy(fp[i], &Ei, 1.0);
            constant += 0.5 * fp[i] * fp[i];
        }
        Ok(Self { P, q, constant, A, u, rows })
    }

    /// Number of variables e.
    pub fn num_variables(&self) -> usize {
        self.P.nrows()
    }

    /// Number of rows m.
    pub fn num_rows(&self) -> usize {
        self.A.nrows()
    }

    /// J(y), the QP's objective.
    pub fn objective(&self, y: &DVector<f64>) -> f64 {
        0.5 * y.dot(&(&self.P * y)) + self.q.dot(y) + self.constant
    }

    /// `A y - u`: row r is feasible when its entry is <= 0.
    pub fn row_excess(&self, y: &DVector<f64>) -> DVector<f64> {
        &self.A * y - &self.u
    }

    /// `max(0, max_r (A y - u)_r)`: the worst row violation (0 when y is QP-feasible).
    pub fn max_row_violation(&self, y: &DVector<f64>) -> f64 {
        self.row_excess(y).iter().copied().fold(0.0, f64::max)
    }

    /// P's upper triangle in OSQP's CSC form, dense (explicit zeros kept).
    fn P_csc(&self) -> osqp::CscMatrix<'static> {
        let e = self.num_variables();
        let mut indptr = Vec::with_capacity(e + 1);
        let mut indices = Vec::with_capacity(e * (e + 1) / 2);
        let mut data = Vec::with_capacity(e * (e + 1) / 2);
        indptr.push(0);
        for j in 0..e {
            for i in 0..=j {
                indices.push(i);
                data.push(self.P[(i, j)]);
            }
            indptr.push(data.len());
        }
        osqp::CscMatrix {
            nrows: e,
            ncols: e,
            indptr: Cow::Owned(indptr),
            indices: Cow::Owned(indices),
            data: Cow::Owned(data),
        }
    }

    /// A in OSQP's CSC form, dense (nalgebra is column-major, as CSC is).
    fn A_csc(&self) -> osqp::CscMatrix<'static> {
        osqp::CscMatrix::from_column_iter_dense(self.A.nrows(), self.A.ncols(), self.A.iter().copied())
    }
}

/// +1 or -1: bit `j` of `pattern` clear or set.
#[inline]
fn sign(pattern: usize, j: usize) -> f64 {
    if (pattern >> j) & 1 == 0 {
        1.0
    } else {
        -1.0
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
    problem: osqp::Problem,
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

        let P = qp.P_csc();
        let A = qp.A_csc();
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
            match osqp::Problem::new(P, qp.q.as_slice(), A, &l, &u, &settings.osqp()) {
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
            osqp::Status::Solved(s) => (QpStatus::Solved, Some(s.clone())),
            osqp::Status::SolvedInaccurate(s) => (QpStatus::SolvedInaccurate, Some(s.clone())),
            osqp::Status::MaxIterationsReached(s) => (QpStatus::MaxIterations, Some(s.clone())),
            osqp::Status::TimeLimitReached(s) => (QpStatus::TimeLimit, Some(s.clone())),
            osqp::Status::PrimalInfeasible(_) => (QpStatus::PrimalInfeasible, None),
            osqp::Status::PrimalInfeasibleInaccurate(_) => (QpStatus::PrimalInfeasibleInaccurate, None),
            osqp::Status::DualInfeasible(_) => (QpStatus::DualInfeasible, None),
            osqp::Status::DualInfeasibleInaccurate(_) => (QpStatus::DualInfeasibleInaccurate, None),
            osqp::Status::NonConvex(_) => (QpStatus::NonConvex, None),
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
                report.polished = matches!(s.polish_status(), osqp::PolishStatus::Successful);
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
