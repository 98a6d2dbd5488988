//! The internal-force problem of section IV: `fbar(y) = f_p + E y` (eq. 24) and the
//! weighted barrier cost `V(y)` (eqs. 25-30) with its analytic gradient and Hessian.
//!
//! This is the one cost evaluator of handforce: every Newton variant minimises it and the
//! metrics that judge every solver (objective, violation, margin) are computed with it.
//!
//! Conventions (docs/model.md, section 2):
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
pub mod kernels;
pub mod lanes;
pub mod solver;
pub mod synthetic;

mod cost;
mod data;
mod limits;
mod local;
mod validate;

pub use cost::{Assessment, CostWorkspace};
pub use data::{ProblemData, Provenance, Stiffness};
pub use limits::{ConstraintKind, ContactLimits, NuCoefficients, SigmaCoefficients, TendonLimits, TightLimit};
pub use validate::{numerical_rank, RANK_TOLERANCE};

use nalgebra::{DMatrix, DVector};

use crate::problem::barrier::Barrier;

/// One contact's rows in the stacked layout ([`InternalForceProblem`]'s `stacked_E`).
#[derive(Debug, Clone)]
struct ContactBlock {
    /// first stacked row of the block: force components first, then moment components
    offset: usize,
    n_force: usize,
    n_moment: usize,
    /// position of the normal component within the block
    normal: usize,
    table: [SigmaCoefficients; 3],
    weights: [f64; 3],
}

impl ContactBlock {
    /// Rows of the block, `n_force + n_moment`.
    fn len(&self) -> usize {
        self.n_force + self.n_moment
    }
}

/// A validated internal-force problem with its cost evaluator.
#[derive(Debug, Clone)]
pub struct InternalForceProblem {
    data: ProblemData,
    barrier: Barrier,
    blocks: Vec<ContactBlock>,
    /// The contact blocks grouped by shape for the local pass, [`lanes::W`] to a group.
    contact_groups: Vec<local::ContactGroup>,
    /// The tendons grouped likewise.
    tendon_groups: Vec<local::TendonGroup>,
    /// The rows of `f_p` that enter a constraint, gathered once in the layout the kernels
    /// want: every contact's rows (force, then moment components), then every tendon's.
    stacked_fp: DVector<f64>,
    /// The same rows of `E` (column-major, `stacked_len x e`), so that the local forces of
    /// every block are one product `stacked_fp + stacked_E y`; each column padded with zeros
    /// to [`kernels::padded`]`(stacked_len)` doubles ([`kernels::add_columns`]).
    stacked_E: Vec<f64>,
    /// The same rows again, row-major, each padded with zeros to [`kernels::padded`]`(e)`
    /// doubles: the layout of the Hessian's rows `B` ([`Self::value_grad_hess`]).
    stacked_rows: Vec<f64>,
    /// First stacked row of the tendons.
    tendon_offset: usize,
    /// The weight of every constraint (Tables I and II) in the order of
    /// [`Self::constraint_kinds`].
    constraint_weights: Vec<f64>,
    /// The pseudo-inverse `E^+ = (E^T E)^-1 E^T` (e x N), the warm-start projection's
    /// operator, from the Cholesky factor of `E^T E` (`None` when that is numerically
    /// singular): column-major, each column padded with zeros to [`kernels::padded`]`(e)`
    /// doubles ([`kernels::add_columns`]).
    pinv: Option<Vec<f64>>,
    /// `W E` over the stacked rows ([`Self::basis_sketch`]), row-major `SKETCH_ROWS x e`.
    basis_sketch: Vec<f64>,
}

/// Rows of the sketch matrix W of [`InternalForceProblem::basis_sketch`].
pub const SKETCH_ROWS: usize = 8;

/// Entry `(r, i)` of the sketch matrix W: a fixed pseudo-random number, uniform on
/// `(-sqrt 3, sqrt 3)` (mean 0, variance 1; from splitmix64 of the pair), the same for
/// every problem and every run.
fn sketch_weight(r: usize, i: usize) -> f64 {
    let mut z = (((r as u64) << 32) | i as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    let u = ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64;
    3f64.sqrt() * (2.0 * u - 1.0)
}

impl InternalForceProblem {
    fn build(data: ProblemData) -> Self {
        let e = data.internal_basis.ncols();
        let mut rows: Vec<usize> = Vec::new();
        let mut blocks = Vec::with_capacity(data.contacts.len());
        for c in &data.contacts {
            blocks.push(ContactBlock {
                offset: rows.len(),
                n_force: c.force.len(),
                n_moment: c.moment.len(),
                normal: c.force.iter().position(|&i| i == c.normal).unwrap_or(0),
                table: c.table_one(),
                weights: c.weights,
            });
            rows.extend(c.force.iter().chain(c.moment.iter()));
        }
        let tendon_offset = rows.len();
        rows.extend(data.tendons.iter().map(|t| t.index));
        let stacked_fp = DVector::from_iterator(rows.len(), rows.iter().map(|&r| data.particular[r]));
        let n_stride = kernels::padded(rows.len());
        let mut stacked_E = vec![0.0; n_stride * e];
        for (j, col) in stacked_E.chunks_exact_mut(n_stride.max(1)).enumerate() {
            for (c, &r) in col.iter_mut().zip(rows.iter()) {
                *c = data.internal_basis[(r, j)];
            }
        }
        let stride = kernels::padded(e);
        let mut stacked_rows = vec![0.0; rows.len() * stride];
        for (k, &r) in rows.iter().enumerate() {
            for j in 0..e {
                stacked_rows[k * stride + j] = data.internal_basis[(r, j)];
            }
        }
        let E = &data.internal_basis;
        let mut gram = E.transpose() * E;
        let mut inv_diag = vec![0.0; e];
        let pinv = kernels::cholesky_leading(&mut gram, e, &mut inv_diag).then(|| {
            let mut pinv = vec![0.0; E.nrows() * stride];
            for (row, col) in E.row_iter().zip(pinv.chunks_exact_mut(stride.max(1))) {
                let mut x = row.transpose();
                kernels::cholesky_solve_in_place(&gram, &inv_diag, &mut x);
                col[..e].copy_from_slice(x.as_slice());
            }
            pinv
        });
        let constraint_weights =
            data.contacts.iter().flat_map(|c| c.weights).chain(data.tendons.iter().flat_map(|t| t.weights)).collect();
        // row r of W E: the dot product of W's row r with every column of E
        let mut basis_sketch = vec![0.0; SKETCH_ROWS * e];
        if !rows.is_empty() {
            for (r, out) in basis_sketch.chunks_exact_mut(e.max(1)).enumerate() {
                let w: Vec<f64> = (0..rows.len()).map(|i| sketch_weight(r, i)).collect();
                kernels::dot_columns(&stacked_E, n_stride, &w, out);
            }
        }
        Self {
            barrier: Barrier::new(data.kappa),
            contact_groups: local::group_contacts(&blocks),
            tendon_groups: local::group_tendons(&data.tendons),
            data,
            blocks,
            stacked_fp,
            stacked_E,
            stacked_rows,
            tendon_offset,
            constraint_weights,
            pinv,
            basis_sketch,
        }
    }

    /// Rows in the stacked layout: the force and moment components of every contact, then
    /// every tendon (the rows of `B` in [`Self::value_grad_hess`]).
    pub fn stacked_len(&self) -> usize {
        self.stacked_fp.len()
    }

    /// E's stacked rows ([`Self::stacked_len`] of them, in the order of the contacts'
    /// force and moment components, then the tendons), column-major with each column padded
    /// with zeros to [`kernels::padded`]`(stacked_len)` doubles: what
    /// [`Self::change_of_basis`] takes of another problem of the same structure.
    pub fn stacked_basis(&self) -> &[f64] {
        &self.stacked_E
    }

    /// `||E - E_o||_F^2` over the stacked rows, for another problem of the same structure
    /// whose [`Self::stacked_basis`] is `other`: how far the basis moved (0 for the same
    /// basis; each column that flips sign adds 4), `3 n e` flops ([`kernels::distance2`]).
    ///
    /// # Panics
    /// When `other` has another length than this problem's.
    pub fn basis_distance2(&self, other: &[f64]) -> f64 {
        assert_eq!(other.len(), self.stacked_E.len(), "basis_distance2: another structure");
        kernels::distance2(&self.stacked_E, other)
    }

    /// `W E` over the stacked rows, row-major [`SKETCH_ROWS`]` x e`, with W a fixed
    /// `SKETCH_ROWS x stacked_len` matrix of pseudo-random weights (the same for every
    /// problem): a fingerprint of the basis, computed once with the problem, for
    /// [`Self::sketch_distance2`].
    pub fn basis_sketch(&self) -> &[f64] {
        &self.basis_sketch
    }

    /// `||W E - S_o||_F^2 / SKETCH_ROWS` for another problem of the same structure whose
    /// [`Self::basis_sketch`] is `other` (`S_o = W E_o`): an estimate of
    /// [`Self::basis_distance2`] from `2 SKETCH_ROWS e` numbers instead of two bases (`3
    /// SKETCH_ROWS e` flops against `3 n e`). W's entries are independent with mean 0 and variance 1, so
    /// for every column `v` of `E - E_o`, `(w^T v)^2` has mean `|v|^2`: the estimate is
    /// unbiased, and a column's share of it is small only when each of the SKETCH_ROWS
    /// products `w^T v` is near 0. A gate that only saves work (the Newton solvers'
    /// `BASIS_DRIFT`, a factor tried or not) can take the rare miss: a column that flips sign
    /// is still seen by the solver's certificate, at the cost of the try.
    /// `tests/agreement.rs` checks that every column flip of sampled recorded and synthetic
    /// bases reads above a tenth of its distance (a hundredth of it is above the gate).
    ///
    /// # Panics
    /// When `other` has another length than this problem's.
    pub fn sketch_distance2(&self, other: &[f64]) -> f64 {
        assert_eq!(other.len(), self.basis_sketch.len(), "sketch_distance2: another structure");
        kernels::distance2(&self.basis_sketch, other) / SKETCH_ROWS as f64
    }

    /// The change of coordinates to another problem of the same structure whose
    /// [`Self::stacked_basis`] is `other`: with E and E_o the two bases' stacked rows,
    /// `T = E_o^T E`, applied in place to `v` (length e): `v <- T v`, or with `transpose`
    /// `v <- T^T v`. For orthonormal stacked rows spanning the same space, `T` maps this
    /// problem's y of a force to the other's, and `T^T` back; a Hessian of the other
    /// problem's V in its coordinates, `H_o`, stands for this one's as `T^T H_o T` (the
    /// kept factor of the Newton solvers). `x` (length [`Self::stacked_len`]) is scratch.
    /// Two products, `4 n e` flops ([`kernels::add_columns`], [`kernels::dot_columns`]).
    ///
    /// # Panics
    /// When `other`, `v` or `x` has another length than this problem's.
    ///
    /// ```
    /// use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
    /// let shape = SyntheticShape { contacts: 2, moments: 1, tendons: 2, free: 3, norm_smoothing: 1e-3 };
    /// let (p, q) = (synthetic_problem(1, shape), synthetic_problem(2, shape));
    /// let (mut v, mut x) = (nalgebra::DVector::from_vec(vec![1.0, -2.0, 0.5]), vec![0.0; p.stacked_len()]);
    /// let (a, b) = (p.stacked_basis(), q.stacked_basis());
    /// let stride = a.len() / 3;
    /// let entry = |i: usize, j: usize| (0..p.stacked_len()).map(|r| b[i * stride + r] * a[j * stride + r]).sum::<f64>();
    /// let t = nalgebra::DMatrix::from_fn(3, 3, entry);
    /// let expected = &t * &v;
    /// p.change_of_basis(b, &mut v, &mut x, false);
    /// assert!((&v - &expected).norm() <= 1e-12 * expected.norm());
    /// ```
    pub fn change_of_basis(&self, other: &[f64], v: &mut DVector<f64>, x: &mut [f64], transpose: bool) {
        let (n, e) = (self.stacked_len(), self.dim());
        assert!(
            other.len() == self.stacked_E.len() && v.len() == e && x.len() == n,
            "change_of_basis: another structure"
        );
        // (with no stacked rows: stride 0, x empty, and v becomes 0)
        let stride = kernels::padded(n);
        let (first, second) = if transpose { (other, &self.stacked_E[..]) } else { (&self.stacked_E[..], other) };
        x.fill(0.0);
        kernels::add_columns(first, stride, v.as_slice().iter().copied(), x);
        kernels::dot_columns(second, stride, x, v.as_mut_slice());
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

    /// The warm start for this problem from the forces `fbar_prev` (N) of a neighbouring
    /// one, e.g. the previous control tick: the least-squares `y0` of `E y0 = fbar_prev - f_p`
    /// (eq. 35). Its basis `E` may differ from the neighbour's (an SVD basis can rotate or
    /// flip sign from one state to the next), so passing the neighbour's `y` itself would
    /// start anywhere. `None` when the sizes differ or `E^T E` is singular.
    ///
    /// This allocates the returned vector; [`Self::warm_start_into`] is the same projection
    /// written into a caller-owned `y0`, allocating nothing.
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
        let mut y0 = DVector::zeros(self.dim());
        self.warm_start_into(fbar_prev, &mut y0).then_some(y0)
    }

    /// [`Self::warm_start_from`] in place: writes the projection into `y0` (length e) and
    /// returns `true`, or returns `false` (leaving `y0` unspecified) when a size differs,
    /// `E^T E` is singular or the result is not finite. Allocates nothing: the pseudo-inverse
    /// `E^+ = (E^T E)^-1 E^T` is computed once, when the problem is built (from the Cholesky
    /// factor of `E^T E`), so a call is one product, `2 N e` flops (N = [`Self::len`], e =
    /// [`Self::dim`]).
    ///
    /// A controller calls it between ticks, before [`ForceSolver::solve`](crate::ForceSolver::solve):
    /// its time is the caller's, in neither of the solution's times.
    pub fn warm_start_into(&self, fbar_prev: &DVector<f64>, y0: &mut DVector<f64>) -> bool {
        let (E, fp) = (&self.data.internal_basis, &self.data.particular);
        let Some(pinv) = &self.pinv else { return false };
        if fbar_prev.len() != E.nrows() || y0.len() != E.ncols() {
            return false;
        }
        // y0 = E^+ (fbar_prev - f_p)
        let stride = kernels::padded(y0.len());
        y0.fill(0.0);
        kernels::add_columns(
            pinv,
            stride,
            fbar_prev.as_slice().iter().zip(fp.as_slice()).map(|(f, p)| f - p),
            y0.as_mut_slice(),
        );
        y0.as_slice().iter().all(|v| v.is_finite())
    }

    /// A cold start better than `y = 0`: the projection ([`Self::warm_start_into`]) of the
    /// forces at the middle of every limit, written into `y0` (length e). `fbar` (length N)
    /// is scratch: it is set to `f_p`, then every contact's normal component to
    /// `(f_min + f_max) / 2` and its other force and moment components to 0 (the axis of the
    /// friction cone), and every tendon's tension to `(t_min + t_max) / 2`. Returns `false`
    /// (leaving `y0` unspecified) when a size differs, `E^T E` is singular or the result is
    /// not finite (e.g. an infinite limit). Allocates nothing; costs about `2 N e` flops.
    ///
    /// ```
    /// use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
    /// let shape = SyntheticShape { contacts: 3, moments: 1, tendons: 2, free: 4, norm_smoothing: 1e-3 };
    /// let p = synthetic_problem(3, shape);
    /// let (mut f, mut y0) = (nalgebra::DVector::zeros(p.len()), nalgebra::DVector::zeros(p.dim()));
    /// assert!(p.centre_start_into(&mut f, &mut y0));
    /// // y0 is the least-squares fit of E y0 = f - f_p: the residual is orthogonal to E
    /// let r = p.fbar(&y0) - &f;
    /// assert!((p.internal_basis().transpose() * r).norm() < 1e-9 * f.norm());
    /// ```
    pub fn centre_start_into(&self, fbar: &mut DVector<f64>, y0: &mut DVector<f64>) -> bool {
        if fbar.len() != self.len() {
            return false;
        }
        fbar.copy_from(&self.data.particular);
        for c in &self.data.contacts {
            for &i in c.force.iter().chain(c.moment.iter()) {
                fbar[i] = 0.0;
            }
            fbar[c.normal] = 0.5 * (c.f_min + c.f_max);
        }
        for t in &self.data.tendons {
            fbar[t.index] = 0.5 * (t.t_min + t.t_max);
        }
        self.warm_start_into(fbar, y0)
    }

    /// [`Self::centre_start_into`] into new vectors: the centre start, or `y = 0` when it
    /// cannot be computed. For callers outside a hot loop (a conic solver's setup).
    pub fn centre_start(&self) -> DVector<f64> {
        let (mut fbar, mut y) = (DVector::zeros(self.len()), DVector::zeros(self.dim()));
        if !self.centre_start_into(&mut fbar, &mut y) {
            y.fill(0.0);
        }
        y
    }

    /// fbar(y) = f_p + E y (eq. 24).
    pub fn fbar(&self, y: &DVector<f64>) -> DVector<f64> {
        let mut f = self.data.particular.clone();
        f.gemv(1.0, &self.data.internal_basis, y, 1.0);
        f
    }
}
