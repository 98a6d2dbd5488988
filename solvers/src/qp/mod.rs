//! The classical QP force distribution, the baseline a roboticist would compare the
//! barrier method of section IV to: its formulation as plain data ([`PolyhedralQp`]),
//! independent of any QP solver; the `osqp` module (cargo feature `osqp`) solves it with OSQP.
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
//! [`Solution::min_margin`](handforce_problems::Solution::min_margin) is `>= kappa` up to the solver's tolerance. The approximation is
//! conservative, so the QP can be infeasible while the true problem is not.
//!
//! **Objective** ([`QpObjective`]): by default [`QpObjective::MidRange`], weighted squared
//! deviations from the middle of the limits,
//!
//! ```text
//! J(y) = 1/2 sum_tendons ((t_h - (t_min + t_max)/2) / r_h)^2
//!      + 1/2 sum_contacts [ ((f_z - (f_min + f_max)/2) / r_c)^2 + ||f_t / r_c||^2 + ||m / (mu_t r_c)||^2 ]
//!      + (reg / 2) ||y||^2,
//! ```
//!
//! with `r_h = (t_max - t_min)/2`, `r_c = (f_max - f_min)/2` the half ranges (J is
//! dimensionless), tangential forces `f_t` and moments `m` (as the force `m / mu_t` they are in
//! the friction row) aimed at the cone axis, 0. This is the classical force-distribution QP:
//! a quadratic cost on the forces under linearised (polyhedral) friction cones, as in Kerr
//! and Roth (Int. J. Robotics Research 4(4), 1986: pyramids inside the friction cones, forces
//! kept away from their limits) and Nahon and Angeles (IEEE Trans. Robotics and Automation
//! 8(4), 1992: the quadratic-programming form for real time); the quadratic is the
//! mid-range criterion of force distribution in wire- and tendon-driven mechanisms,
//! `min ||f - (f_min + f_max)/2||_2` (Pott, Bruckmann and Mikelsons, "Closed-form force
//! distribution for parallel wire robots", Computational Kinematics 2009), applied to the
//! tensions and to the contact normal forces, here normalised by each half range. We follow
//! that mid-range criterion, not Buss, Hashimoto and Moore's (IEEE TRA 12(3), 1996) positive
//! definite formulation, which needs no polyhedral cones and is not a QP.
//! Every component of fbar a limit involves is in J and E has full column rank, so J is
//! strongly convex (`P = E^T W E`, W > 0 diagonal): the minimiser is unique and ADMM converges
//! linearly. [`QpObjective::MinSqueezing`] (`1/2 sum f_z^2 + 1/2 sum t_h^2`, the least
//! squeezing, flat along tangential and torsion directions where only `reg` decides: an
//! almost linear program) and [`QpObjective::MinForceNorm`] (`1/2 ||fbar||^2`) are kept for
//! comparison. `reg` ([`QpFormulation::regularization`], default 1e-9) only matters for them.
//!
//! J is reported in the OSQP adapter's `QpInfo::objective`; the returned [`Solution::objective`](handforce_problems::Solution::objective) is the
//! barrier cost V(y) of eq. (30) at the QP's minimiser, via [`Solution::assess`](handforce_problems::Solution::assess), so that
//! every solver is judged by the same yardstick.
//! [`QpObjective::quadratic`] gives J alone, for solvers of the same objective under other
//! constraints (`clarabel-qp`).
//!
//! **Size.** Per contact with nf force and nm moment components: 2^(nf-1) pyramid rows (with
//! [`ForceBound::InscribedPyramid`]), 2^(nf-1) max-force rows, 1 min-normal row and
//! 2^(nf-1+nm) friction rows (17 for a soft finger, nf = 3, nm = 1); 2 rows per tendon.
//! [`PolyhedralQp`] is the QP as plain data, built once per solve.
//!

#![allow(non_snake_case)]

#[cfg(feature = "osqp")]
pub mod osqp;

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use crate::settings::{nonnegative, SettingsError};
use handforce_problems::problem::ConstraintKind;
use handforce_problems::{ContactLimits, InternalForceProblem};

/// Largest number of sign combinations (`2^(nf - 1 + nm)`) accepted for one friction row.
/// A contact with more components would need more than 65536 rows; it is refused with
/// [`QpError::TooManyRows`] rather than allocated.
pub const MAX_SIGN_ROWS: usize = 1 << 16;

/// Errors of the QP construction (and of OSQP's setup, in the adapter).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum QpError {
    /// A setting is out of its admissible range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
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
    /// Weighted squared deviations from the middle of the limits (module docs): tendon
    /// tensions from `(t_min + t_max)/2`, contact normal forces from `(f_min + f_max)/2`,
    /// tangential forces and moments (the latter as `m / torsion_mu`) from 0, each divided by
    /// the half range of its limits, so J is dimensionless. Strictly convex for every problem
    /// (every component of fbar that a limit involves is in it, and E has full column rank
    /// on them). The default.
    #[default]
    MidRange,
    /// `1/2 sum_contacts f_z^2 + 1/2 sum_tendons t_h^2`: minimum squeezing, the least normal
    /// force and tendon effort that keeps every row. Flat along the directions of E that move
    /// neither f_z nor t (tangential forces, torsion), where only the regularisation decides:
    /// an almost linear program, on which ADMM crawls (kept for comparison).
    MinSqueezing,
    /// `1/2 ||fbar(y)||^2`: minimum-norm force (every component, contacts and tendons).
    /// Strictly convex for every problem (E has full column rank; with an orthonormal E its
    /// Hessian is the identity), so the minimiser is unique without regularisation.
    MinForceNorm,
}

/// One squared term `weight/2 (fbar[index] - target)^2` of J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectiveTerm {
    /// Index into fbar.
    pub index: usize,
    /// Where the term is zero (N, or N m for moments).
    pub target: f64,
    /// Its weight (per N^2, or per (N m)^2 for moments).
    pub weight: f64,
}

impl QpObjective {
    /// The squared terms of J for `problem` (module docs, "Objective").
    pub fn terms(self, problem: &InternalForceProblem) -> Vec<ObjectiveTerm> {
        let term = |index, target, weight| ObjectiveTerm { index, target, weight };
        match self {
            QpObjective::MinForceNorm => (0..problem.len()).map(|i| term(i, 0.0, 1.0)).collect(),
            QpObjective::MinSqueezing => problem
                .contacts()
                .iter()
                .map(|c| term(c.normal, 0.0, 1.0))
                .chain(problem.tendons().iter().map(|t| term(t.index, 0.0, 1.0)))
                .collect(),
            QpObjective::MidRange => {
                let mut out = Vec::new();
                for c in problem.contacts() {
                    let half = half_range(c.f_min, c.f_max);
                    let w = 1.0 / (half * half);
                    for &i in &c.force {
                        let target = if i == c.normal { 0.5 * (c.f_min + c.f_max) } else { 0.0 };
                        out.push(term(i, target, w));
                    }
                    // a moment m counts as the force m / torsion_mu (its term in the friction row)
                    let mt = c.torsion_mu.unwrap_or(1.0);
                    for &i in &c.moment {
                        out.push(term(i, 0.0, w / (mt * mt)));
                    }
                }
                for t in problem.tendons() {
                    let half = half_range(t.t_min, t.t_max);
                    out.push(term(t.index, 0.5 * (t.t_min + t.t_max), 1.0 / (half * half)));
                }
                out
            }
        }
    }

    /// J with the regularisation as `1/2 y^T P y + q^T y + constant` over y (evaluate it
    /// with [`quadratic_value`]).
    pub fn quadratic(self, problem: &InternalForceProblem, regularization: f64) -> (DMatrix<f64>, DVector<f64>, f64) {
        let fp = problem.particular();
        let E = problem.internal_basis();
        let e = problem.dim();
        let mut P = DMatrix::identity(e, e) * regularization;
        let mut q = DVector::zeros(e);
        let mut constant = 0.0;
        // w/2 (fp_i - target + E_i y)^2
        for ObjectiveTerm { index, target, weight } in self.terms(problem) {
            let Ei = E.row(index).transpose();
            let r = fp[index] - target;
            P.ger(weight, &Ei, &Ei, 1.0);
            q.axpy(weight * r, &Ei, 1.0);
            constant += 0.5 * weight * r * r;
        }
        (P, q, constant)
    }
}

/// `1/2 y^T P y + q^T y + constant`: the value of the quadratic `(P, q, constant)` that
/// [`QpObjective::quadratic`] returns, the one evaluator of J for `osqp-qp`
/// ([`PolyhedralQp::objective`]) and `clarabel-qp`. NaN when y is not finite.
///
/// ```
/// use handforce_solvers::qp::quadratic_value;
/// use nalgebra::{DMatrix, DVector};
/// let P = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 4.0]);
/// let q = DVector::from_vec(vec![1.0, -1.0]);
/// let y = DVector::from_vec(vec![1.0, 1.0]);
/// // 1/2 (2 + 4) + (1 - 1) + 0.5
/// assert_eq!(quadratic_value(&P, &q, 0.5, &y), 3.5);
/// ```
pub fn quadratic_value(P: &DMatrix<f64>, q: &DVector<f64>, constant: f64, y: &DVector<f64>) -> f64 {
    if !y.iter().all(|v| v.is_finite()) {
        return f64::NAN;
    }
    0.5 * y.dot(&(P * y)) + q.dot(y) + constant
}

/// Half of `max - min`, or 1 when the range is empty or not finite (then the term only
/// regularises; the limits themselves are rows).
fn half_range(min: f64, max: f64) -> f64 {
    let h = 0.5 * (max - min);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1.0
    }
}

/// What QP [`PolyhedralQp::build`] writes: the bound of the force norm, the objective, and
/// the regularisation `(reg / 2) ||y||^2` added to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpFormulation {
    /// Default [`ForceBound::InscribedPyramid`].
    pub force_bound: ForceBound,
    /// Default [`QpObjective::MidRange`].
    pub objective: QpObjective,
    /// `reg` (N^2 per unit of y^2, finite, >= 0). Default 1e-9.
    pub regularization: f64,
}

impl Default for QpFormulation {
    fn default() -> Self {
        Self { force_bound: ForceBound::InscribedPyramid, objective: QpObjective::MidRange, regularization: 1e-9 }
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
    /// Constant term of J (its value at y = 0).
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
fn contact_row_count(index: usize, c: &ContactLimits, bound: ForceBound) -> Result<usize, QpError> {
    let nf = c.force.len();
    let nm = c.moment.len();
    let exponent = nf.saturating_sub(1) + nm;
    if exponent >= usize::BITS as usize || (1usize << exponent) > MAX_SIGN_ROWS {
        return Err(QpError::TooManyRows {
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
    pub fn build(problem: &InternalForceProblem, formulation: &QpFormulation) -> Result<Self, QpError> {
        let QpFormulation { force_bound: bound, objective, regularization } = *formulation;
        nonnegative("regularization", regularization)?;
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

        let (P, q, constant) = objective.quadratic(problem, regularization);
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
        quadratic_value(&self.P, &self.q, self.constant, y)
    }

    /// `A y - u`: row r is feasible when its entry is <= 0.
    pub fn row_excess(&self, y: &DVector<f64>) -> DVector<f64> {
        &self.A * y - &self.u
    }

    /// `max(0, max_r (A y - u)_r)`: the worst row violation (0 when y is QP-feasible).
    pub fn max_row_violation(&self, y: &DVector<f64>) -> f64 {
        self.row_excess(y).iter().copied().fold(0.0, f64::max)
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
