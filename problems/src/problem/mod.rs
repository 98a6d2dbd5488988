//! The internal-force problem of section IV: `fbar(y) = f_p + E y` (eq. 24) and the
//! weighted barrier cost `V(y)` (eqs. 25-30) with its analytic gradient and Hessian.
//!
//! This is the one cost evaluator of handforce: every Newton variant minimises it and the
//! metrics that judge every solver (objective, violation, margin) are computed with it.
//!
//! Conventions (model notes, section 2):
//! - every norm is smoothed, `||x||_eps = sqrt(||x||^2 + eps^2)`, with `eps` =
//!   [`InternalForceProblem::norm_smoothing`]; `eps = 0` gives the plain norm;
//! - friction (Table I, k = 3): `alpha = (1 + mu^2)^-1/2` on the full force norm and
//!   `beta = 1 / torsion_mu` (`torsion_mu` is a length, the torsional friction coefficient);
//! - `f_z` is the compressive normal component, so "min normal force" is `f_z >= f_min`;
//! - constraint values are newtons for contacts and tendons alike.

#![allow(non_snake_case)]

pub mod barrier;
pub mod conic;
pub mod instance;
pub mod solver;
pub mod synthetic;

use nalgebra::{DMatrix, DVector};

use crate::error::ProblemError;
use crate::problem::barrier::Barrier;

/// Relative singular-value tolerance below which a basis or grasp matrix is rank deficient:
/// a singular value `s_i` counts when `s_i > RANK_TOLERANCE * s_max`.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Limits and weights of one contact (one connection of Table I).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLimits {
    /// Name, e.g. `finger1/pad`.
    pub name: String,
    /// Indices in fbar of the force components (fx, fy, fz).
    pub force: Vec<usize>,
    /// Indices in fbar of the moment components that enter the `beta` term (may be empty).
    pub moment: Vec<usize>,
    /// Index in fbar of the compressive normal force `f_z` (one of `force`).
    pub normal: usize,
    /// Coulomb friction coefficient mu > 0.
    pub mu: f64,
    /// Torsional friction coefficient mu_t (a length, metres); `None` when `moment` is empty.
    pub torsion_mu: Option<f64>,
    /// Minimum normal force (N).
    pub f_min: f64,
    /// Maximum force modulus (N).
    pub f_max: f64,
    /// Weights of the three constraints [max force, min normal, friction] in eq. (30).
    pub weights: [f64; 3],
}

/// Limits and weights of one tendon (Table II).
#[derive(Debug, Clone, PartialEq)]
pub struct TendonLimits {
    /// Name, e.g. `finger3/t1`.
    pub name: String,
    /// Index of the tension in fbar.
    pub index: usize,
    /// Minimum tension (N).
    pub t_min: f64,
    /// Maximum tension (N).
    pub t_max: f64,
    /// Weights of [max tension, min tension] in eq. (30).
    pub weights: [f64; 2],
}

/// Coefficients of one row of Table I: `sigma = alpha ||f|| + beta ||m|| + gamma f_z + delta` (eq. 25).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaCoefficients {
    /// Coefficient of the force norm.
    pub alpha: f64,
    /// Coefficient of the moment norm.
    pub beta: f64,
    /// Coefficient of the normal force.
    pub gamma: f64,
    /// Constant term.
    pub delta: f64,
}

/// Coefficients of one row of Table II: `nu = rho t + eta` (eq. 26).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NuCoefficients {
    /// Coefficient of the tension.
    pub rho: f64,
    /// Constant term.
    pub eta: f64,
}

impl ContactLimits {
    /// Table I rows k = 1 (max force), 2 (min normal force), 3 (friction cone with torsion).
    pub fn table_one(&self) -> [SigmaCoefficients; 3] {
        let beta = match (self.moment.is_empty(), self.torsion_mu) {
            (false, Some(mt)) => 1.0 / mt,
            _ => 0.0,
        };
        [
            SigmaCoefficients { alpha: 1.0, beta: 0.0, gamma: 0.0, delta: -self.f_max },
            SigmaCoefficients { alpha: 0.0, beta: 0.0, gamma: -1.0, delta: self.f_min },
            SigmaCoefficients { alpha: 1.0 / (1.0 + self.mu * self.mu).sqrt(), beta, gamma: -1.0, delta: 0.0 },
        ]
    }
}

impl TendonLimits {
    /// Table II rows l = 1 (max tension), 2 (min tension).
    pub fn table_two(&self) -> [NuCoefficients; 2] {
        [NuCoefficients { rho: 1.0, eta: -self.t_max }, NuCoefficients { rho: -1.0, eta: self.t_min }]
    }
}

/// Which constraint a row of [`InternalForceProblem::constraint_values`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConstraintKind {
    /// Table I, k = 1.
    MaxForce,
    /// Table I, k = 2.
    MinNormal,
    /// Table I, k = 3.
    Friction,
    /// Table II, l = 1.
    MaxTension,
    /// Table II, l = 2.
    MinTension,
}

impl ConstraintKind {
    /// A short lowercase name: `max force`, `min normal force`, `friction`, `max tension`,
    /// `min tension`.
    pub fn label(self) -> &'static str {
        match self {
            Self::MaxForce => "max force",
            Self::MinNormal => "min normal force",
            Self::Friction => "friction",
            Self::MaxTension => "max tension",
            Self::MinTension => "min tension",
        }
    }
}

/// One constraint and its margin at some y: which limit binds first.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TightLimit {
    /// The contact or tendon and the row, e.g. `finger3/pad friction`.
    pub limit: String,
    /// Its margin `-sigma` (or `-nu`), N: negative when the limit is violated.
    pub margin_n: f64,
}

/// Stiffness of the provenance record: Kbar, full or as its diagonal.
#[derive(Debug, Clone, PartialEq)]
pub enum Stiffness {
    /// diag(Kbar).
    Diagonal(DVector<f64>),
    /// Kbar in full.
    Full(DMatrix<f64>),
}

/// Where an instance came from (optional; carried through export for other tools).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Provenance {
    /// Gbar = [G T] (6n x N).
    pub grasp_matrix: Option<DMatrix<f64>>,
    /// Kbar.
    pub stiffness: Option<Stiffness>,
    /// F^B (6n).
    pub wrench: Option<DVector<f64>>,
}

/// Everything that defines one internal-force problem, before validation.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemData {
    /// Instance name, e.g. `finger/017`.
    pub name: String,
    /// f_p = G_K^R F^B (eq. 21), length N.
    pub particular: DVector<f64>,
    /// E (eq. 23), N x e, full column rank.
    pub internal_basis: DMatrix<f64>,
    /// Margin kappa > 0 (N).
    pub kappa: f64,
    /// Norm smoothing eps >= 0 (N, or N m for moments).
    pub norm_smoothing: f64,
    /// Contact limits.
    pub contacts: Vec<ContactLimits>,
    /// Tendon limits.
    pub tendons: Vec<TendonLimits>,
    /// Provenance.
    pub provenance: Provenance,
}

/// One contact's rows of `f_p` and `E`, gathered once so that evaluation touches only them.
#[derive(Debug, Clone)]
struct ContactBlock {
    /// force components first, then moment components
    n_force: usize,
    n_moment: usize,
    normal: usize,
    fp: DVector<f64>,
    E: DMatrix<f64>,
    table: [SigmaCoefficients; 3],
    weights: [f64; 3],
}

/// A validated internal-force problem with its cost evaluator.
#[derive(Debug, Clone)]
pub struct InternalForceProblem {
    data: ProblemData,
    barrier: Barrier,
    blocks: Vec<ContactBlock>,
    tendon_fp: DVector<f64>,
    tendon_E: DMatrix<f64>,
}

/// Scratch space for [`InternalForceProblem`] evaluations; build once, reuse for every call.
#[derive(Debug, Clone)]
pub struct CostWorkspace {
    x: Vec<DVector<f64>>,
    gl: Vec<DVector<f64>>,
    hl: Vec<DMatrix<f64>>,
    tmp: Vec<DMatrix<f64>>,
    t: DVector<f64>,
}

impl CostWorkspace {
    /// Whether this scratch has the shape `problem` needs (same e, same contact blocks,
    /// same number of tendons), so that it can be reused from one control tick to the next.
    pub fn fits(&self, problem: &InternalForceProblem) -> bool {
        self.x.len() == problem.blocks.len()
            && self.t.len() == problem.data.tendons.len()
            && self
                .x
                .iter()
                .zip(self.tmp.iter())
                .zip(problem.blocks.iter())
                .all(|((x, tmp), b)| x.len() == b.n_force + b.n_moment && tmp.ncols() == problem.dim())
    }
}

/// Objective, worst violation and smallest margin at one `y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// V(y), eq. (30).
    pub objective: f64,
    /// max(0, max_i sigma_i, max_h nu_h): violation of the true constraints (no kappa).
    pub max_violation: f64,
    /// min over constraints of -sigma_i (and -nu_h); negative when violated.
    pub min_margin: f64,
}

fn check_finite(field: &str, v: f64) -> Result<(), ProblemError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ProblemError::NonFinite { field: field.to_string(), value: v })
    }
}

fn check_index(field: String, index: usize, len: usize) -> Result<(), ProblemError> {
    if index < len {
        Ok(())
    } else {
        Err(ProblemError::IndexOutOfRange { field, index, len })
    }
}

/// Numerical rank of `a` with the relative tolerance [`RANK_TOLERANCE`].
pub fn numerical_rank(a: &DMatrix<f64>) -> usize {
    if a.nrows() == 0 || a.ncols() == 0 {
        return 0;
    }
    let sv = if a.nrows() >= a.ncols() {
        a.clone().svd(false, false).singular_values
    } else {
        a.transpose().svd(false, false).singular_values
    };
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    if smax == 0.0 {
        return 0;
    }
    sv.iter().filter(|&&s| s > RANK_TOLERANCE * smax).count()
}

impl InternalForceProblem {
    /// Validate `data` and build the evaluator.
    ///
    /// Errors name the offending field: non-finite numbers, indices outside fbar, a basis
    /// whose row count differs from `particular`, `kappa <= 0`, `mu <= 0`, `f_min > f_max`,
    /// non-positive weights, and an internal basis E without full column rank.
    pub fn new(data: ProblemData) -> Result<Self, ProblemError> {
        let n = data.particular.len();
        for (i, v) in data.particular.iter().enumerate() {
            check_finite(&format!("particular[{i}]"), *v)?;
        }
        if data.internal_basis.nrows() != n {
            return Err(ProblemError::Dimension {
                field: "internal_basis".into(),
                expected: format!("{n} rows (the length of `particular`)"),
                found: format!("{} rows", data.internal_basis.nrows()),
            });
        }
        for i in 0..n {
            for j in 0..data.internal_basis.ncols() {
                check_finite(&format!("internal_basis[{i}][{j}]"), data.internal_basis[(i, j)])?;
            }
        }
        check_finite("kappa", data.kappa)?;
        if data.kappa <= 0.0 {
            return Err(ProblemError::invalid("kappa", format!("must be > 0, found {}", data.kappa)));
        }
        check_finite("norm_smoothing", data.norm_smoothing)?;
        if data.norm_smoothing < 0.0 {
            return Err(ProblemError::invalid(
                "norm_smoothing",
                format!("must be >= 0, found {}", data.norm_smoothing),
            ));
        }
        for (c, ct) in data.contacts.iter().enumerate() {
            validate_contact(c, ct, n)?;
        }
        for (h, t) in data.tendons.iter().enumerate() {
            validate_tendon(h, t, n)?;
        }
        let e = data.internal_basis.ncols();
        if e > 0 {
            let rank = numerical_rank(&data.internal_basis);
            if rank < e {
                return Err(ProblemError::RankDeficient {
                    field: "internal_basis".into(),
                    rank,
                    expected: e,
                    tolerance: RANK_TOLERANCE,
                });
            }
        }
        Ok(Self::build(data))
    }

    fn build(data: ProblemData) -> Self {
        let e = data.internal_basis.ncols();
        let gather = |rows: &[usize]| {
            let fp = DVector::from_iterator(rows.len(), rows.iter().map(|&r| data.particular[r]));
            let E = DMatrix::from_fn(rows.len(), e, |i, j| data.internal_basis[(rows[i], j)]);
            (fp, E)
        };
        let blocks = data
            .contacts
            .iter()
            .map(|c| {
                let rows: Vec<usize> = c.force.iter().chain(c.moment.iter()).cloned().collect();
                let (fp, E) = gather(&rows);
                let normal = c.force.iter().position(|&i| i == c.normal).unwrap_or(0);
                ContactBlock {
                    n_force: c.force.len(),
                    n_moment: c.moment.len(),
                    normal,
                    fp,
                    E,
                    table: c.table_one(),
                    weights: c.weights,
                }
            })
            .collect();
        let trows: Vec<usize> = data.tendons.iter().map(|t| t.index).collect();
        let (tendon_fp, tendon_E) = gather(&trows);
        Self { barrier: Barrier::new(data.kappa), data, blocks, tendon_fp, tendon_E }
    }

    /// The problem's data.
    pub fn data(&self) -> &ProblemData {
        &self.data
    }
    /// Instance name.
    pub fn name(&self) -> &str {
        &self.data.name
    }
    /// e, the number of free parameters y.
    pub fn dim(&self) -> usize {
        self.data.internal_basis.ncols()
    }
    /// N = s + r, the length of fbar.
    pub fn len(&self) -> usize {
        self.data.particular.len()
    }
    /// True when fbar is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// kappa.
    pub fn kappa(&self) -> f64 {
        self.data.kappa
    }
    /// eps of `||x||_eps`.
    pub fn norm_smoothing(&self) -> f64 {
        self.data.norm_smoothing
    }
    /// f_p.
    pub fn particular(&self) -> &DVector<f64> {
        &self.data.particular
    }
    /// E.
    pub fn internal_basis(&self) -> &DMatrix<f64> {
        &self.data.internal_basis
    }
    /// Contact limits.
    pub fn contacts(&self) -> &[ContactLimits] {
        &self.data.contacts
    }
    /// Tendon limits.
    pub fn tendons(&self) -> &[TendonLimits] {
        &self.data.tendons
    }
    /// The barrier phi used by V.
    pub fn barrier(&self) -> &Barrier {
        &self.barrier
    }
    /// Number of scalar constraints: 3 per contact, 2 per tendon.
    pub fn num_constraints(&self) -> usize {
        3 * self.data.contacts.len() + 2 * self.data.tendons.len()
    }

    /// The kind and owner (contact or tendon index) of every constraint, in the order of
    /// [`Self::constraint_values`].
    pub fn constraint_kinds(&self) -> Vec<(ConstraintKind, usize)> {
        let mut out = Vec::with_capacity(self.num_constraints());
        for c in 0..self.data.contacts.len() {
            out.push((ConstraintKind::MaxForce, c));
            out.push((ConstraintKind::MinNormal, c));
            out.push((ConstraintKind::Friction, c));
        }
        for h in 0..self.data.tendons.len() {
            out.push((ConstraintKind::MaxTension, h));
            out.push((ConstraintKind::MinTension, h));
        }
        out
    }

    /// Preallocated scratch for this problem's evaluations.
    pub fn workspace(&self) -> CostWorkspace {
        let e = self.dim();
        let l = |b: &ContactBlock| b.n_force + b.n_moment;
        CostWorkspace {
            x: self.blocks.iter().map(|b| DVector::zeros(l(b))).collect(),
            gl: self.blocks.iter().map(|b| DVector::zeros(l(b))).collect(),
            hl: self.blocks.iter().map(|b| DMatrix::zeros(l(b), l(b))).collect(),
            tmp: self.blocks.iter().map(|b| DMatrix::zeros(l(b), e)).collect(),
            t: DVector::zeros(self.data.tendons.len()),
        }
    }

    /// The warm start for this problem from the forces `fbar_prev` (N) of a neighbouring
    /// one, e.g. the previous control tick: the least-squares `y0` of `E y0 = fbar_prev - f_p`
    /// (eq. 35). Its basis `E` may differ from the neighbour's (an SVD basis can rotate or
    /// flip sign from one state to the next), so passing the neighbour's `y` itself would
    /// start anywhere. `None` when the sizes differ or `E^T E` is singular.
    ///
    /// ```
    /// use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
    /// let shape = SyntheticShape { contacts: 3, moments: 1, tendons: 0, free: 4, norm_smoothing: 1e-3 };
    /// let p = synthetic_problem(3, shape);
    /// let y = nalgebra::DVector::from_element(p.dim(), 0.3);
    /// let y0 = p.warm_start_from(&p.fbar(&y)).unwrap();
    /// assert!((y0 - y).norm() < 1e-9);
    /// ```
    pub fn warm_start_from(&self, fbar_prev: &DVector<f64>) -> Option<DVector<f64>> {
        let e = &self.data.internal_basis;
        if fbar_prev.len() != e.nrows() {
            return None;
        }
        let rhs = e.transpose() * (fbar_prev - &self.data.particular);
        let y = (e.transpose() * e).cholesky()?.solve(&rhs);
        y.iter().all(|v| v.is_finite()).then_some(y)
    }

    /// fbar(y) = f_p + E y (eq. 24).
    pub fn fbar(&self, y: &DVector<f64>) -> DVector<f64> {
        let mut f = self.data.particular.clone();
        f.gemv(1.0, &self.data.internal_basis, y, 1.0);
        f
    }

    /// Fill the gathered local forces of every block and the tendon tensions.
    fn gather(&self, y: &DVector<f64>, ws: &mut CostWorkspace) {
        for (b, x) in self.blocks.iter().zip(ws.x.iter_mut()) {
            x.copy_from(&b.fp);
            x.gemv(1.0, &b.E, y, 1.0);
        }
        ws.t.copy_from(&self.tendon_fp);
        ws.t.gemv(1.0, &self.tendon_E, y, 1.0);
    }

    /// Every sigma (eq. 25) and nu (eq. 26) at `y`, in the order of [`Self::constraint_kinds`].
    pub fn constraint_values(&self, y: &DVector<f64>, ws: &mut CostWorkspace, out: &mut [f64]) {
        assert_eq!(out.len(), self.num_constraints(), "constraint_values: output length");
        self.gather(y, ws);
        let eps2 = self.data.norm_smoothing * self.data.norm_smoothing;
        let mut k = 0;
        for (b, x) in self.blocks.iter().zip(ws.x.iter()) {
            let (nf, nm) = block_norms(b, x, eps2);
            for row in &b.table {
                out[k] = row.alpha * nf + row.beta * nm + row.gamma * x[b.normal] + row.delta;
                k += 1;
            }
        }
        for (t, lim) in ws.t.iter().zip(self.data.tendons.iter()) {
            for row in lim.table_two() {
                out[k] = row.rho * t + row.eta;
                k += 1;
            }
        }
    }

    /// The `count` constraints with the smallest margins at `y`, tightest first (ties in
    /// the order of [`Self::constraint_kinds`]).
    pub fn tightest(&self, y: &DVector<f64>, count: usize) -> Vec<TightLimit> {
        let mut ws = self.workspace();
        let mut sigma = vec![0.0; self.num_constraints()];
        self.constraint_values(y, &mut ws, &mut sigma);
        let mut rows: Vec<(f64, usize)> = sigma.iter().enumerate().map(|(k, s)| (-s, k)).collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let kinds = self.constraint_kinds();
        rows.iter()
            .take(count)
            .map(|&(margin_n, k)| {
                let (kind, owner) = kinds[k];
                let name = match kind {
                    ConstraintKind::MaxTension | ConstraintKind::MinTension => &self.data.tendons[owner].name,
                    _ => &self.data.contacts[owner].name,
                };
                TightLimit { limit: format!("{name} {}", kind.label()), margin_n }
            })
            .collect()
    }

    /// V(y), eq. (30).
    pub fn value(&self, y: &DVector<f64>, ws: &mut CostWorkspace) -> f64 {
        self.gather(y, ws);
        let eps2 = self.data.norm_smoothing * self.data.norm_smoothing;
        let phi = &self.barrier;
        let mut v = 0.0;
        for (b, x) in self.blocks.iter().zip(ws.x.iter()) {
            let (nf, nm) = block_norms(b, x, eps2);
            for (row, w) in b.table.iter().zip(b.weights.iter()) {
                v += w * phi.value(row.alpha * nf + row.beta * nm + row.gamma * x[b.normal] + row.delta);
            }
        }
        for (t, lim) in ws.t.iter().zip(self.data.tendons.iter()) {
            for (row, w) in lim.table_two().iter().zip(lim.weights.iter()) {
                v += w * phi.value(row.rho * t + row.eta);
            }
        }
        v
    }

    /// V(y) with its gradient `g` (length e) and Hessian `H` (e x e), written in place.
    ///
    /// With `x_c = f_p,c + E_c y` the rows of one contact, `grad V = sum_c E_c^T grad_x V_c`
    /// and `hess V = sum_c E_c^T hess_x V_c E_c`, where for each row of Table I
    /// `hess_x phi(sigma) = phi'' grad sigma grad sigma^T + phi' hess sigma` and
    /// `hess ||x||_eps = (I - x x^T / ||x||_eps^2) / ||x||_eps`. Allocates nothing.
    pub fn value_grad_hess(
        &self,
        y: &DVector<f64>,
        ws: &mut CostWorkspace,
        g: &mut DVector<f64>,
        H: &mut DMatrix<f64>,
    ) -> f64 {
        self.gather(y, ws);
        g.fill(0.0);
        H.fill(0.0);
        let eps2 = self.data.norm_smoothing * self.data.norm_smoothing;
        let phi = &self.barrier;
        let mut v = 0.0;
        for (i, b) in self.blocks.iter().enumerate() {
            let x = &ws.x[i];
            let gl = &mut ws.gl[i];
            let hl = &mut ws.hl[i];
            let (nf, nm) = block_norms(b, x, eps2);
            let (nfo, nmo) = (b.n_force, b.n_moment);
            gl.fill(0.0);
            hl.fill(0.0);
            let mut c_force = 0.0; // sum w phi' alpha: multiplies hess ||f||_eps
            let mut c_moment = 0.0; // sum w phi' beta: multiplies hess ||m||_eps
            for (row, w) in b.table.iter().zip(b.weights.iter()) {
                let s = row.alpha * nf + row.beta * nm + row.gamma * x[b.normal] + row.delta;
                let p = phi.eval(s);
                v += w * p.value;
                // grad sigma, written into the scratch column of tmp? keep it explicit:
                // grad = alpha f/nf (force part) + beta m/nm (moment part) + gamma e_normal
                let ds = w * p.slope;
                let dds = w * p.curvature;
                let ga = if nf > 0.0 { row.alpha / nf } else { 0.0 };
                let gb = if nm > 0.0 { row.beta / nm } else { 0.0 };
                let grad = |j: usize| -> f64 {
                    let mut d = if j < nfo { ga * x[j] } else { gb * x[j] };
                    if j == b.normal {
                        d += row.gamma;
                    }
                    d
                };
                for j in 0..nfo + nmo {
                    let dj = grad(j);
                    gl[j] += ds * dj;
                    if dj != 0.0 {
                        for k in 0..nfo + nmo {
                            hl[(k, j)] += dds * dj * grad(k);
                        }
                    }
                }
                c_force += ds * row.alpha;
                c_moment += ds * row.beta;
            }
            if nf > 0.0 && c_force != 0.0 {
                add_norm_hessian(hl, x, 0, nfo, nf, c_force);
            }
            if nm > 0.0 && c_moment != 0.0 {
                add_norm_hessian(hl, x, nfo, nmo, nm, c_moment);
            }
            g.gemv_tr(1.0, &b.E, gl, 1.0);
            let tmp = &mut ws.tmp[i];
            tmp.gemm(1.0, hl, &b.E, 0.0);
            H.gemm_tr(1.0, &b.E, tmp, 1.0);
        }
        let e = self.dim();
        for (h, lim) in self.data.tendons.iter().enumerate() {
            let t = ws.t[h];
            let mut d1 = 0.0;
            let mut d2 = 0.0;
            for (row, w) in lim.table_two().iter().zip(lim.weights.iter()) {
                let p = phi.eval(row.rho * t + row.eta);
                v += w * p.value;
                d1 += w * p.slope * row.rho;
                d2 += w * p.curvature * row.rho * row.rho;
            }
            for j in 0..e {
                let ej = self.tendon_E[(h, j)];
                if ej == 0.0 {
                    continue;
                }
                g[j] += d1 * ej;
                for k in 0..e {
                    H[(k, j)] += d2 * ej * self.tendon_E[(h, k)];
                }
            }
        }
        v
    }

    /// Objective, worst violation and smallest margin at `y` (allocating convenience).
    pub fn assess(&self, y: &DVector<f64>) -> Assessment {
        let mut ws = self.workspace();
        let mut s = vec![0.0; self.num_constraints()];
        self.constraint_values(y, &mut ws, &mut s);
        let objective = self.value(y, &mut ws);
        let worst = s.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        Assessment {
            objective,
            max_violation: worst.max(0.0),
            min_margin: if s.is_empty() { f64::INFINITY } else { -worst },
        }
    }
}

/// `||f||_eps` and `||m||_eps` of one block (the moment norm is 0 when there is no moment).
#[inline]
fn block_norms(b: &ContactBlock, x: &DVector<f64>, eps2: f64) -> (f64, f64) {
    let mut sf = eps2;
    for j in 0..b.n_force {
        sf += x[j] * x[j];
    }
    let nm = if b.n_moment > 0 {
        let mut sm = eps2;
        for j in b.n_force..b.n_force + b.n_moment {
            sm += x[j] * x[j];
        }
        sm.sqrt()
    } else {
        0.0
    };
    (sf.sqrt(), nm)
}

/// hl[range, range] += c (I - x x^T / n^2) / n for the sub-vector x[start..start+len] with norm n.
#[inline]
fn add_norm_hessian(hl: &mut DMatrix<f64>, x: &DVector<f64>, start: usize, len: usize, n: f64, c: f64) {
    let inv = 1.0 / n;
    let inv3 = inv * inv * inv;
    for j in start..start + len {
        hl[(j, j)] += c * inv;
        for k in start..start + len {
            hl[(k, j)] -= c * x[k] * x[j] * inv3;
        }
    }
}

fn validate_contact(c: usize, ct: &ContactLimits, n: usize) -> Result<(), ProblemError> {
    let f = |name: &str| format!("contacts[{c}].{name}");
    if ct.force.is_empty() {
        return Err(ProblemError::invalid(f("force"), "must list at least one index"));
    }
    for (i, &ix) in ct.force.iter().enumerate() {
        check_index(format!("contacts[{c}].force[{i}]"), ix, n)?;
    }
    for (i, &ix) in ct.moment.iter().enumerate() {
        check_index(format!("contacts[{c}].moment[{i}]"), ix, n)?;
    }
    check_index(f("normal"), ct.normal, n)?;
    if !ct.force.contains(&ct.normal) {
        return Err(ProblemError::invalid(f("normal"), "must be one of the `force` indices"));
    }
    check_finite(&f("mu"), ct.mu)?;
    if ct.mu <= 0.0 {
        return Err(ProblemError::invalid(f("mu"), format!("must be > 0, found {}", ct.mu)));
    }
    match ct.torsion_mu {
        Some(mt) => {
            check_finite(&f("torsion_mu"), mt)?;
            if mt <= 0.0 {
                return Err(ProblemError::invalid(f("torsion_mu"), format!("must be > 0, found {mt}")));
            }
        }
        None if !ct.moment.is_empty() => {
            return Err(ProblemError::invalid(f("torsion_mu"), "required when `moment` is not empty"));
        }
        None => {}
    }
    check_finite(&f("f_min"), ct.f_min)?;
    check_finite(&f("f_max"), ct.f_max)?;
    if ct.f_min > ct.f_max {
        return Err(ProblemError::invalid(f("f_min"), format!("f_min = {} exceeds f_max = {}", ct.f_min, ct.f_max)));
    }
    for (i, w) in ct.weights.iter().enumerate() {
        check_finite(&format!("contacts[{c}].weights[{i}]"), *w)?;
        if *w <= 0.0 {
            return Err(ProblemError::invalid(
                format!("contacts[{c}].weights[{i}]"),
                format!("must be > 0, found {w}"),
            ));
        }
    }
    Ok(())
}

fn validate_tendon(h: usize, t: &TendonLimits, n: usize) -> Result<(), ProblemError> {
    let f = |name: &str| format!("tendons[{h}].{name}");
    check_index(f("index"), t.index, n)?;
    check_finite(&f("t_min"), t.t_min)?;
    check_finite(&f("t_max"), t.t_max)?;
    if t.t_min > t.t_max {
        return Err(ProblemError::invalid(f("t_min"), format!("t_min = {} exceeds t_max = {}", t.t_min, t.t_max)));
    }
    for (i, w) in t.weights.iter().enumerate() {
        check_finite(&format!("tendons[{h}].weights[{i}]"), *w)?;
        if *w <= 0.0 {
            return Err(ProblemError::invalid(format!("tendons[{h}].weights[{i}]"), format!("must be > 0, found {w}")));
        }
    }
    Ok(())
}
