//! The exact conic form of `min_y V(y)` (eq. 30) and the max-margin SOCP, as plain data.
//!
//! One builder, several callers: the Clarabel solvers solve a [`ConicForm`], the CBF and
//! Clarabel-JSON exporters write it. The convention is Clarabel's:
//!
//! ```text
//! minimise   1/2 x^T P x + q^T x + constant      (P diagonal, often zero)
//! subject to A x + s = b,   s in K = K_1 x K_2 x ... (in the order of `cones`)
//! ```
//!
//! with cones of three kinds only: the zero cone, the nonnegative orthant and the standard
//! second-order cone `{ s : s_0 >= ||(s_1, .., s_{d-1})|| }`. There are no rotated or power
//! cones, because the Conic Benchmark Format has none in the subset the exporters use. The
//! min-V form comes in two shapes ([`SquareOfV`]): with every square in a cone and P = 0
//! (what CBF, which has no quadratic objective, can carry: the exporters' form), or with the
//! square of each `v` in a diagonal P (one variable, three rows and one cone fewer per
//! barrier term: CVXPY's form, what `clarabel-socp` solves).
//!
//! # Why the form is exact (docs/model.md, section 3)
//!
//! For the barrier of eqs. (28)-(29) (with the erratum `phi(s) = 1/(2 s^2)` inside Omega),
//!
//! ```text
//! phi(s) = min { h(u) + g(v) : u <= -kappa, v >= 0, u + v >= s },
//! h(u) = 1/(2 u^2),   g(v) = phi'(-kappa) v + phi''(-kappa) v^2/2 = v/kappa^3 + 3 v^2/(2 kappa^4).
//! ```
//!
//! Both pieces are increasing on their domains and `h'(u) <= h'(-kappa) = 1/kappa^3 <= g'(v)`,
//! so the minimum puts as much as possible into `u`: `u = min(s, -kappa)`,
//! `v = max(s + kappa, 0)`. For `s < -kappa` that gives `1/(2 s^2)`; for `s >= -kappa` it
//! gives `1/(2 kappa^2) + (s + kappa)/kappa^3 + 3 (s + kappa)^2/(2 kappa^4)
//! = 3 s^2/(2 kappa^4) + 4 s/kappa^3 + 3/kappa^2`, the printed quadratic extension.
//! Every row of Table I is `sigma = alpha ||f||_eps + beta ||m||_eps + gamma f_z + delta`
//! (eq. 25) with `alpha, beta >= 0`, and `phi` is nondecreasing, so replacing the norms by
//! epigraph variables `a >= ||(f, eps)||`, `b >= ||(m, eps)||` loses nothing. Hence the
//! optimal value of the program below *equals* `min V`, and its `y` part is the minimiser.
//!
//! # Scaling
//!
//! Clarabel equilibrates `A` (and scales the cost by one scalar) but `1/kappa^4` with
//! `kappa ~ 0.05` is ~ 6e5, and the barrier variables of one term span many decades
//! (`w = -u` from kappa to ~100 N, `t = 1/(2 w^2)` down to 1e-5 and below), so each term i
//! gets two positive scales, `c_i` for `w` and `d_i` for `v` ([`TermScale`]), and the
//! variables in x are dimensionless:
//!
//! ```text
//! w' = w / c >= kappa / c        z' = c z     w' z' >= 1          (z >= 1/w)
//! t' = c^2 t                      2 t' >= z'^2                      (t >= 1/(2 w^2))
//! v' = v / d >= 0                 r' = r / d^2  r' >= v'^2          (r >= v^2)
//! ```
//!
//! Then `w_i phi(sigma_i) = w_i (t'/c^2 + d v'/kappa^3 + 1.5 d^2 r'/kappa^4)` and the coupling
//! `sigma_i <= u_i + v_i = -c w' + d v'` becomes `sigma_i/c + w' - (d/c) v' <= 0`. The
//! optimal value is the same for every choice of scales (exactness does not depend on them);
//! they only condition the program. [`ConicForm::min_v`] uses `c = d = kappa`, which gives
//! `w~ = w/kappa >= 1`, `v~ = v/kappa`, `t~ = kappa^2 t` and the objective
//! `(1/kappa^2) sum_i w_i (t~_i + v~_i + 1.5 r~_i)`, well conditioned for terms whose sigma
//! is near `-kappa`. Terms far inside Omega (`w >> kappa`) then sit where the standard-cone
//! forms below are nearly degenerate (`w' + z' ~ |w' - z'|`, `t' + 1/2 ~ |t' - 1/2|`) and
//! lose digits to cancellation; [`ConicForm::min_v_scaled`] with
//! [`TermScale::at_sigma`] of a previous estimate of y (`c = max(-sigma, kappa)`,
//! `d = max(sigma + kappa, kappa)`) puts every term at `w' = z' = 1`, `t' = 1/2`
//! (and `v' = r' = 1` when `sigma >= 0`, `v' <= 1` below), the balanced point of its cones.
//!
//! The rotated cones are written as standard ones:
//!
//! ```text
//! w' z' >= 1   <=>  ||(2, w' - z')||       <= w' + z'
//! 2 t' >= z'^2 <=>  ||(z', t' - 1/2)||     <= t' + 1/2
//! r' >= v'^2   <=>  ||(2 v', r' - 1)||     <= r' + 1
//! ```
//!
//! The smoothing `eps` of `||x||_eps = sqrt(||x||^2 + eps^2)` enters each norm cone as a
//! constant entry: `||(x, eps)|| <= a` (the entry is left out when `eps = 0`).
//!
//! # Layout
//!
//! Variables: `y` first (indices `0..e`, also listed in [`ConicForm::y_indices`]), then per
//! contact `a_c` (and `b_c` when the contact has moments), then (min V) five barrier
//! variables `w', z', t', v', r'` (four, without `r'`, with [`SquareOfV::Objective`]) per
//! constraint in the order of
//! [`InternalForceProblem::constraint_kinds`], or (max margin) the margin `s`.
//! Rows: one nonnegative cone holding every linear inequality first, then the second-order
//! cones (norm cones per contact, then three, or two, per barrier term). [`ConicForm::row_names`]
//! names every row for exporters' comments.

#![allow(non_snake_case)]

mod builder;
mod sparse;

pub use sparse::SparseMatrix;

use builder::{add_y_and_norms, Builder};

use nalgebra::DVector;

use crate::error::ProblemError;
use crate::problem::{ConstraintKind, InternalForceProblem};

/// Kind of one cone of `K`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConeKind {
    /// `{0}^d` (equalities).
    Zero,
    /// `R_+^d`.
    Nonnegative,
    /// `{ s in R^d : s_0 >= ||(s_1, .., s_{d-1})|| }`.
    SecondOrder,
}

/// One cone of `K`: its kind and dimension; it covers the next `dim` rows of `A`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Cone {
    /// Kind.
    pub kind: ConeKind,
    /// Dimension (number of rows).
    pub dim: usize,
}

/// Which of the two programs a [`ConicForm`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConicKind {
    /// `min_y V(y)` (eq. 30), exact.
    MinV,
    /// `max s` s.t. `sigma_i(y) <= -s`, `nu_h(y) <= -s` (written as `min -s`).
    MaxMargin,
    /// The set `sigma_i(y) <= -kappa`, `nu_h(y) <= -kappa` with a zero objective: every limit
    /// kept with margin kappa, cones exact. A caller adds its own objective (`clarabel-qp`
    /// adds the force-distribution QP's quadratic in y).
    WithinKappa,
}

/// Where the min-V form keeps the square `v'^2` of each barrier term's quadratic piece
/// `g(v)` (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SquareOfV {
    /// In a second-order cone `r' >= v'^2` with a variable `r'` of its own, so the objective
    /// stays linear: the form the Conic Benchmark Format (no quadratic objective) can carry,
    /// written by the exporters.
    #[default]
    Cone,
    /// In the diagonal quadratic objective [`ConicForm::P_diagonal`], as CVXPY writes
    /// `cp.square(v)` for a QP-capable solver: no `r'`, no cone; what `clarabel-socp` solves.
    Objective,
}

/// One of the five dimensionless variables of one barrier term (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BarrierPart {
    /// `w' = -u/c >= kappa/c`.
    W,
    /// `z' = c z`, `w' z' >= 1`.
    Z,
    /// `t' = c^2 t`, `2 t' >= z'^2`.
    T,
    /// `v' = v/d >= 0`.
    V,
    /// `r' = r/d^2 >= v'^2` (only when the square is in a cone, [`SquareOfV::Cone`]).
    R,
}

impl BarrierPart {
    /// The five parts in their layout order.
    pub const ALL: [BarrierPart; 5] = [BarrierPart::W, BarrierPart::Z, BarrierPart::T, BarrierPart::V, BarrierPart::R];

    fn letter(self) -> &'static str {
        match self {
            BarrierPart::W => "w",
            BarrierPart::Z => "z",
            BarrierPart::T => "t",
            BarrierPart::V => "v",
            BarrierPart::R => "r",
        }
    }
}

/// What a variable of a [`ConicForm`] stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VariableRole {
    /// `y[index]`, the free vector of eq. (24).
    Y {
        /// Index into y.
        index: usize,
    },
    /// `a_c >= ||(f_c, eps)||` of contact `contact`.
    ForceNorm {
        /// Contact index.
        contact: usize,
    },
    /// `b_c >= ||(m_c, eps)||` of contact `contact`.
    MomentNorm {
        /// Contact index.
        contact: usize,
    },
    /// One variable of the barrier term of constraint `constraint` (its index in
    /// [`InternalForceProblem::constraint_kinds`]).
    Barrier {
        /// Constraint index.
        constraint: usize,
        /// Which of the five variables.
        part: BarrierPart,
    },
    /// The margin `s` of the max-margin program (N).
    Margin,
}

/// The scales `c` (of w) and `d` (of v) of one barrier term (see the module docs). Both
/// must be positive and finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermScale {
    /// `c`: `w = c w'`.
    pub w: f64,
    /// `d`: `v = d v'`.
    pub v: f64,
}

impl TermScale {
    /// `c = d = kappa`: the dimensionless form of [`ConicForm::min_v`].
    pub fn uniform(kappa: f64) -> Self {
        Self { w: kappa, v: kappa }
    }

    /// The balanced scales for a term whose value is near `sigma`:
    /// `c = max(-sigma, kappa)`, `d = max(sigma + kappa, kappa)` (kappa if `sigma` is not finite).
    pub fn at_sigma(sigma: f64, kappa: f64) -> Self {
        if !sigma.is_finite() {
            return Self::uniform(kappa);
        }
        Self { w: (-sigma).max(kappa), v: (sigma + kappa).max(kappa) }
    }
}

/// A named variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name for exporters' comments, e.g. `contact1/max_force/w`.
    pub name: String,
    /// What it stands for.
    pub role: VariableRole,
}

/// A conic program `min 1/2 x^T P x + q^T x + constant s.t. A x + s = b, s in K` (Clarabel's
/// convention) with a diagonal P ([`Self::P_diagonal`], empty for the purely conic forms).
///
/// # Size
///
/// Per piece of the problem (e = dim y; a contact has nf force and nm moment components;
/// `s` is 1 when `norm_smoothing > 0`, else 0; the orthant rows of all pieces form one
/// nonnegative cone, counted once):
///
/// | piece | variables | rows | cones |
/// |---|---|---|---|
/// | y | e | 0 | 0 |
/// | force norm `a_c >= \|(f_c, eps)\|` (every contact) | 1 | 1 + nf + s | 1 SOC |
/// | moment norm `b_c >= \|(m_c, eps)\|` (contacts with moments: soft-finger torsion, line-contact moments) | 1 | 1 + nm + s | 1 SOC |
/// | min V, each barrier term (max force, min normal force, friction, max and min tension alike), [`SquareOfV::Cone`] | 5 (`w', z', t', v', r'`) | 12: 3 orthant, 3 x 3 for `w'z' >= 1`, `2t' >= z'^2`, `r' >= v'^2` | 3 SOC |
/// | min V, each barrier term, [`SquareOfV::Objective`] | 4 (`w', z', t', v'`), and one diagonal entry of P | 9: 3 orthant, 2 x 3 for `w'z' >= 1`, `2t' >= z'^2` | 2 SOC |
/// | max margin: the margin s, then each barrier term | 1, then 0 | 0, then 1 orthant | 0 |
/// | within kappa: each barrier term | 0 | 1 orthant | 0 |
///
/// The Table I and II rows are linear in y and the norm variables, so the kinds of term
/// differ only in which norms they use (max force `a_c`; min normal force none; friction
/// `a_c` and `b_c`; tendons none), not in their size. No kind needs fewer cones: `1/(2 w^2)`
/// is not second-order representable with one 3-dimensional cone (CVXPY uses the same two),
/// and the bound `w' >= kappa/c` and `v' >= 0` are what make the infimal convolution exact
/// (module docs). On `paper-ellipse` (e = 15, 12 contacts of which 9 have moments, 24
/// tendons: 84 barrier terms, smoothing on):
///
/// | form | variables | rows | cones | P |
/// |---|---|---|---|---|
/// | [`SquareOfV::Cone`] (exporters) | 15 + 21 + 5 x 84 = 456 | 93 + 12 x 84 = 1101 | 1 + 21 + 3 x 84 = 274 | 0 |
/// | [`SquareOfV::Objective`] (`clarabel-socp`) | 15 + 21 + 4 x 84 = 372 | 93 + 9 x 84 = 849 | 1 + 21 + 2 x 84 = 190 | 84 diagonal entries |
/// | CVXPY 1.9.3 | 372 | 849 | 190 | 84 diagonal entries |
///
/// The CVXPY row is `benches/outside/cvxpy_form.py` (the same infimal convolution written with
/// `cp.power(w, -2)`, `cp.square(v)` and `cp.norm`, paper-ellipse/t0000): it writes
/// `1/(2 w^2)` with the same two 3-dimensional cones and keeps the square of `v` in P, as
/// [`SquareOfV::Objective`] does. A variant with one 4-dimensional cone per term for both
/// squares (`2t >= z^2 + 3v^2/kappa^4`: CVXPY's counts without P) was tried and left out:
/// with the balanced scales the coefficient of v' in that cone grows as `c/kappa` inside
/// Omega, and `clarabel-socp` then lost accuracy (a one-tendon closed form off by 7.5e-6 in
/// y, `sphere3/infeasible-00` not certified).
#[derive(Debug, Clone, PartialEq)]
pub struct ConicForm {
    /// Which program.
    pub kind: ConicKind,
    /// Linear objective, length n.
    pub q: Vec<f64>,
    /// The quadratic part of the objective, `1/2 sum p_j x_j^2` over these `(j, p_j)`
    /// (distinct j, p_j >= 0): the diagonal of Clarabel's P. Empty except for the min-V form
    /// with [`SquareOfV::Objective`].
    pub P_diagonal: Vec<(usize, f64)>,
    /// Constant term of the objective (0 for both programs built here; kept for exporters).
    pub constant: f64,
    /// The positive factor the objective carries: the objective (P, q and the constant) is
    /// `objective_scale` times that of the program as built, whose optimal value is min V
    /// (or the margin). 1 unless [`Self::scale_objective`] changed it.
    pub objective_scale: f64,
    /// Constraint matrix A (m x n), CSC.
    pub A: SparseMatrix,
    /// Right-hand side b, length m.
    pub b: Vec<f64>,
    /// The cones, in row order; their dimensions sum to m.
    pub cones: Vec<Cone>,
    /// Indices of y in x: `x[y_indices[j]] = y[j]`.
    pub y_indices: Vec<usize>,
    /// Index of the margin `s` (max-margin program only).
    pub margin_index: Option<usize>,
    /// Name and role of every variable, length n.
    pub variables: Vec<Variable>,
    /// Name of every row, length m (e.g. `contact1/force_norm[0]`).
    pub row_names: Vec<String>,
    /// Scales of the barrier terms, one per constraint (min V only; empty for max margin).
    pub term_scales: Vec<TermScale>,
}

impl ConicForm {
    /// The exact conic form of `min_y V(y)` (eqs. 25-30; docs/model.md, section 3) with the
    /// uniform scales `c = d = kappa` (module docs). Its optimal value equals `min V` and its
    /// `y` part is the minimiser.
    pub fn min_v(problem: &InternalForceProblem) -> Result<Self, ProblemError> {
        let scales = vec![TermScale::uniform(problem.kappa()); problem.num_constraints()];
        Self::min_v_scaled(problem, &scales)
    }

    /// Balanced scales for the terms at `y` ([`TermScale::at_sigma`] of every sigma and nu),
    /// for [`Self::min_v_scaled`] when an estimate of the minimiser is at hand.
    pub fn term_scales_at(problem: &InternalForceProblem, y: &DVector<f64>) -> Result<Vec<TermScale>, ProblemError> {
        if y.len() != problem.dim() {
            return Err(ProblemError::Dimension {
                field: "y".into(),
                expected: format!("length {}", problem.dim()),
                found: format!("length {}", y.len()),
            });
        }
        let mut ws = problem.workspace();
        let mut sigma = vec![0.0; problem.num_constraints()];
        problem.constraint_values(y, &mut ws, &mut sigma);
        Ok(sigma.iter().map(|&s| TermScale::at_sigma(s, problem.kappa())).collect())
    }

    /// The exact conic form of `min_y V(y)` with one [`TermScale`] per constraint (in the
    /// order of [`InternalForceProblem::constraint_kinds`]), every square in a cone
    /// ([`SquareOfV::Cone`]: the form the exporters write). Same optimal value and minimiser
    /// for every choice of positive scales.
    pub fn min_v_scaled(problem: &InternalForceProblem, scales: &[TermScale]) -> Result<Self, ProblemError> {
        Self::min_v_with(problem, scales, SquareOfV::Cone)
    }

    /// The exact conic form of `min_y V(y)` with these scales and the square of each `v`
    /// where `square` says: in a cone with its own variable `r'` (linear objective), or in
    /// the diagonal quadratic objective [`Self::P_diagonal`] (one variable, three rows and
    /// one cone fewer per barrier term). Both have the optimal value min V and the
    /// minimiser as y part.
    pub fn min_v_with(
        problem: &InternalForceProblem,
        scales: &[TermScale],
        square: SquareOfV,
    ) -> Result<Self, ProblemError> {
        if scales.len() != problem.num_constraints() {
            return Err(ProblemError::Dimension {
                field: "term_scales".into(),
                expected: format!("{} scales (one per constraint)", problem.num_constraints()),
                found: format!("{}", scales.len()),
            });
        }
        for (i, sc) in scales.iter().enumerate() {
            if !(sc.w.is_finite() && sc.w > 0.0 && sc.v.is_finite() && sc.v > 0.0) {
                return Err(ProblemError::invalid(
                    format!("term_scales[{i}]"),
                    format!("scales must be positive and finite, found c = {}, d = {}", sc.w, sc.v),
                ));
            }
        }
        let mut bld = Builder::new();
        let (y, rows) = add_y_and_norms(&mut bld, problem)?;
        let kappa = problem.kappa();
        let k3 = kappa * kappa * kappa;
        let weights: Vec<f64> = problem
            .contacts()
            .iter()
            .flat_map(|c| c.weights)
            .chain(problem.tendons().iter().flat_map(|t| t.weights))
            .collect();
        for (i, ((row, w), sc)) in rows.into_iter().zip(weights).zip(scales).enumerate() {
            let (c, d) = (sc.w, sc.v);
            let role = |part| VariableRole::Barrier { constraint: i, part };
            let name = |p: BarrierPart| format!("{}/{}", row.label, p.letter());
            // objective w (t'/c^2 + d v'/kappa^3 + 1.5 d^2 v'^2/kappa^4), the square as r' or in P
            let square_cost = 1.5 * w * (d / k3) * (d / kappa);
            let wv = bld.var(name(BarrierPart::W), role(BarrierPart::W), 0.0);
            let zv = bld.var(name(BarrierPart::Z), role(BarrierPart::Z), 0.0);
            let tv = bld.var(name(BarrierPart::T), role(BarrierPart::T), w / (c * c));
            let vv = bld.var(name(BarrierPart::V), role(BarrierPart::V), w * d / k3);
            let l = &row.label;
            // -(sigma/c + w' - (d/c) v') >= 0
            let mut terms: Vec<(usize, f64)> = row.terms.iter().map(|&(j, a)| (j, -a / c)).collect();
            terms.push((wv, -1.0));
            terms.push((vv, d / c));
            bld.nonneg(terms, -row.constant / c, format!("{l}: sigma/c + w - (d/c) v <= 0"));
            bld.nonneg(vec![(wv, 1.0)], -kappa / c, format!("{l}: w >= kappa/c"));
            bld.nonneg(vec![(vv, 1.0)], 0.0, format!("{l}: v >= 0"));
            // w z >= 1  <=>  ||(2, w - z)|| <= w + z
            bld.soc(vec![
                Builder::row(vec![(wv, 1.0), (zv, 1.0)], 0.0, format!("{l}: wz>=1 [w+z]")),
                Builder::row(Vec::new(), 2.0, format!("{l}: wz>=1 [2]")),
                Builder::row(vec![(wv, 1.0), (zv, -1.0)], 0.0, format!("{l}: wz>=1 [w-z]")),
            ]);
            // 2 t >= z^2  <=>  ||(z, t - 1/2)|| <= t + 1/2
            bld.soc(vec![
                Builder::row(vec![(tv, 1.0)], 0.5, format!("{l}: 2t>=z^2 [t+1/2]")),
                Builder::row(vec![(zv, 1.0)], 0.0, format!("{l}: 2t>=z^2 [z]")),
                Builder::row(vec![(tv, 1.0)], -0.5, format!("{l}: 2t>=z^2 [t-1/2]")),
            ]);
            match square {
                SquareOfV::Cone => {
                    let rv = bld.var(name(BarrierPart::R), role(BarrierPart::R), square_cost);
                    // r >= v^2  <=>  ||(2v, r - 1)|| <= r + 1
                    bld.soc(vec![
                        Builder::row(vec![(rv, 1.0)], 1.0, format!("{l}: r>=v^2 [r+1]")),
                        Builder::row(vec![(vv, 2.0)], 0.0, format!("{l}: r>=v^2 [2v]")),
                        Builder::row(vec![(rv, 1.0)], -1.0, format!("{l}: r>=v^2 [r-1]")),
                    ]);
                }
                // square_cost v'^2 = (2 square_cost) v'^2 / 2
                SquareOfV::Objective => bld.quadratic(vv, 2.0 * square_cost),
            }
        }
        let mut form = bld.finish(ConicKind::MinV, y, None)?;
        form.term_scales = scales.to_vec();
        Ok(form)
    }

    /// The max-margin SOCP: `max s` s.t. `sigma_i(y) <= -s` for every Table-I row and
    /// `nu_h(y) <= -s` for every Table-II row, with the same smoothed norms as V, written as
    /// `min -s`. Its optimum `s*` is the largest margin any y achieves: `s* < 0` certifies
    /// that no y satisfies the constraints, `s* <= kappa` that Omega is empty.
    ///
    /// Bounded whenever there is a constraint (a max-force row gives
    /// `s <= f_max - ||f||_eps`, a tendon gives `2 s <= t_max - t_min`); a problem with no
    /// constraint at all has no finite margin and gives [`ProblemError::Invalid`].
    pub fn max_margin(problem: &InternalForceProblem) -> Result<Self, ProblemError> {
        if problem.num_constraints() == 0 {
            return Err(ProblemError::invalid("contacts", "no constraints: the margin is unbounded"));
        }
        let mut bld = Builder::new();
        let (y, rows) = add_y_and_norms(&mut bld, problem)?;
        let s = bld.var("s".into(), VariableRole::Margin, -1.0);
        for row in rows {
            // -(sigma + s) >= 0
            let mut terms: Vec<(usize, f64)> = row.terms.iter().map(|&(j, c)| (j, -c)).collect();
            terms.push((s, -1.0));
            bld.nonneg(terms, -row.constant, format!("{}: sigma + s <= 0", row.label));
        }
        bld.finish(ConicKind::MaxMargin, y, Some(s))
    }

    /// The constraints of the polyhedral QP with exact cones: `sigma_i(y) <= -kappa` (every
    /// Table-I row, eq. 25) and `nu_h(y) <= -kappa` (Table II, eq. 26), on the same variables
    /// as [`Self::max_margin`] without `s` (y, then the norm epigraphs), with `q = 0`.
    /// Size: e + (one or two norm variables per contact) variables; one orthant row per
    /// barrier term plus one second-order cone per contact norm.
    pub fn within_kappa(problem: &InternalForceProblem) -> Result<Self, ProblemError> {
        let mut bld = Builder::new();
        let (y, rows) = add_y_and_norms(&mut bld, problem)?;
        let kappa = problem.kappa();
        for row in rows {
            // -(sigma + kappa) >= 0
            let terms: Vec<(usize, f64)> = row.terms.iter().map(|&(j, c)| (j, -c)).collect();
            bld.nonneg(terms, -row.constant - kappa, format!("{}: sigma + kappa <= 0", row.label));
        }
        bld.finish(ConicKind::WithinKappa, y, None)
    }

    /// Multiply the objective (P, q and the constant) by `factor` (finite, > 0), and record
    /// it in [`Self::objective_scale`]: same minimiser, optimal value times `factor`. A conic
    /// solver without equilibration of its own needs an objective of order one; the
    /// `clarabel-socp` rescaled passes divide by an estimate of min V.
    pub fn scale_objective(&mut self, factor: f64) -> Result<(), ProblemError> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(ProblemError::invalid(
                "objective_scale",
                format!("the objective's factor must be positive and finite, found {factor}"),
            ));
        }
        self.q.iter_mut().for_each(|q| *q *= factor);
        self.P_diagonal.iter_mut().for_each(|(_, p)| *p *= factor);
        self.constant *= factor;
        self.objective_scale *= factor;
        Ok(())
    }

    /// Number of variables n.
    pub fn num_vars(&self) -> usize {
        self.q.len()
    }

    /// Number of rows m of A.
    pub fn num_rows(&self) -> usize {
        self.b.len()
    }

    /// `1/2 x^T P x + q^T x + constant`; for [`ConicKind::MinV`] at a feasible x this is at
    /// least V(y) (times [`Self::objective_scale`]), with equality at [`Self::lift`] and at
    /// the optimum.
    pub fn evaluate_objective(&self, x: &[f64]) -> f64 {
        let quadratic: f64 = self.P_diagonal.iter().map(|&(j, p)| 0.5 * p * x[j] * x[j]).sum();
        self.q.iter().zip(x).map(|(q, x)| q * x).sum::<f64>() + quadratic + self.constant
    }

    /// The slack `s = b - A x`.
    pub fn slack(&self, x: &[f64]) -> Vec<f64> {
        let ax = self.A.mul_vec(x);
        self.b.iter().zip(ax).map(|(b, ax)| b - ax).collect()
    }

    /// Largest violation of `s = b - A x in K` (0 when x is feasible): `|s_i|` on zero cones,
    /// `-s_i` on the orthant, `||s_1..|| - s_0` on second-order cones.
    pub fn max_cone_violation(&self, x: &[f64]) -> f64 {
        let s = self.slack(x);
        let mut worst: f64 = 0.0;
        let mut k = 0;
        for c in &self.cones {
            let part = &s[k..k + c.dim];
            let v = match c.kind {
                ConeKind::Zero => part.iter().fold(0.0f64, |m, v| m.max(v.abs())),
                ConeKind::Nonnegative => part.iter().fold(0.0f64, |m, v| m.max(-v)),
                ConeKind::SecondOrder => {
                    if part.is_empty() {
                        0.0
                    } else {
                        part[1..].iter().map(|v| v * v).sum::<f64>().sqrt() - part[0]
                    }
                }
            };
            worst = worst.max(v);
            k += c.dim;
        }
        worst
    }

    /// The y part of x.
    pub fn extract_y(&self, x: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.y_indices.len(), self.y_indices.iter().map(|&i| x[i]))
    }

    /// The margin part of x (max-margin program only).
    pub fn extract_margin(&self, x: &[f64]) -> Option<f64> {
        self.margin_index.map(|i| x[i])
    }

    /// A feasible point of this program with y part `y`, the best one for that y: norms at
    /// their values, barrier variables at `u = min(sigma, -kappa)`, `v = max(sigma + kappa, 0)`
    /// (so `evaluate_objective` gives exactly V(y), times [`Self::objective_scale`]), or the
    /// margin at `min_i -sigma_i(y)`.
    /// `problem` must be the one this form was built from (dimensions are checked).
    pub fn lift(&self, problem: &InternalForceProblem, y: &DVector<f64>) -> Result<Vec<f64>, ProblemError> {
        if y.len() != self.y_indices.len() || problem.dim() != y.len() {
            return Err(ProblemError::Dimension {
                field: "y".into(),
                expected: format!("length {}", self.y_indices.len()),
                found: format!("length {}", y.len()),
            });
        }
        let fbar = problem.fbar(y);
        let eps2 = problem.norm_smoothing() * problem.norm_smoothing();
        let norm = |ix: &[usize]| (ix.iter().map(|&i| fbar[i] * fbar[i]).sum::<f64>() + eps2).sqrt();
        let mut ws = problem.workspace();
        let mut sigma = vec![0.0; problem.num_constraints()];
        problem.constraint_values(y, &mut ws, &mut sigma);
        let kappa = problem.kappa();
        let mut x = vec![0.0; self.num_vars()];
        for (xi, v) in x.iter_mut().zip(&self.variables) {
            *xi = match v.role {
                VariableRole::Y { index } => y[index],
                VariableRole::ForceNorm { contact } => norm(&problem.contacts()[contact].force),
                VariableRole::MomentNorm { contact } => norm(&problem.contacts()[contact].moment),
                VariableRole::Margin => sigma.iter().map(|s| -s).fold(f64::INFINITY, f64::min),
                VariableRole::Barrier { constraint, part } => {
                    let s = sigma[constraint];
                    let sc = self.term_scales.get(constraint).copied().unwrap_or(TermScale::uniform(kappa));
                    // u = min(s, -kappa) = -w, v = max(s + kappa, 0), then scaled
                    let w = (-s).max(kappa) / sc.w;
                    let vv = (s + kappa).max(0.0) / sc.v;
                    match part {
                        BarrierPart::W => w,
                        BarrierPart::Z => 1.0 / w,
                        BarrierPart::T => 0.5 / (w * w),
                        BarrierPart::V => vv,
                        BarrierPart::R => vv * vv,
                    }
                }
            };
        }
        Ok(x)
    }
}
