//! The force distribution of section III: the stiffness-weighted right inverse `G_K^R`
//! (eq. 21), the particular solution `f_p = G_K^R F^B`, and the basis `E` of the active
//! internal forces (eqs. 19, 22, 23).
//!
//! # Numerical choices
//!
//! - `Gbar` must have full row rank 6n (`R(Gbar) = R^{6n}`, the technical condition of
//!   section III). Its numerical rank is counted with [`RANK_TOLERANCE`] relative to its
//!   largest singular value; a deficient `Gbar` gives [`ProblemError::RankDeficient`] with
//!   `field = "grasp_matrix"` (some wrench cannot be balanced), never a NaN.
//! - `Gbar Kbar Gbar^T` is factored by Cholesky.
//! - `E` is returned with orthonormal columns (`E^T E = I`): the left singular vectors of the
//!   generating matrix whose singular values exceed [`RANK_TOLERANCE`] times the largest
//!   singular value of the generating matrix or of the matrix it was projected from
//!   (`Kbar Gammabar^T`, resp. `M`), whichever is larger ([`column_basis`]).
//!   The production path ([`internal_basis_closed_form`], docs/model.md, section 1) is
//!   `E = colbasis((I - G_K^R Gbar) Kbar Gammabar^T)`; the paper's route
//!   ([`internal_basis_null_space`]) `E = colbasis(M B)`, `B` a basis of `N(Gbar M)`, spans
//!   the same space (tested). `N(Gbar M)` is taken from faer's full SVD (nalgebra's SVD is
//!   thin and gives no null space of a wide matrix), run sequentially (`Par::Seq`).
//! - Body-twist coordinates are used for displacements, so `J^B = I` in eq. (19):
//!   `M = Kbar [Gbar^T, -Gammabar^T]`. The physically restoring law in our sign conventions
//!   is `fbar = -M [dx; dq]` (see [`crate::mechanics::connection`]); `N(Gbar M)` and `R(M B)` do not
//!   change under `M -> -M`, so E is the same either way.

#![allow(non_snake_case)]

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors};
use faer::{Mat, Par, Spec};
use nalgebra::{DMatrix, DVector};

use crate::error::ProblemError;
use crate::problem::RANK_TOLERANCE;

/// `G_K^R = Kbar Gbar^T (Gbar Kbar Gbar^T)^-1` (eq. 21), N x 6n, for `Kbar = diag(kbar)`.
///
/// Errors: [`ProblemError::Dimension`] when `kbar` does not have one entry per column of
/// `gbar`; [`ProblemError::RankDeficient`] (`field = "grasp_matrix"`) when `Gbar` has rank
/// < 6n or the Cholesky factorisation of `Gbar Kbar Gbar^T` fails.
pub fn weighted_right_inverse(gbar: &DMatrix<f64>, kbar: &DVector<f64>) -> Result<DMatrix<f64>, ProblemError> {
    let (rows, cols) = gbar.shape();
    if kbar.len() != cols {
        return Err(ProblemError::Dimension {
            field: "stiffness".into(),
            expected: format!("{cols} entries (the columns of Gbar)"),
            found: format!("{} entries", kbar.len()),
        });
    }
    let rank = numerical_rank(gbar)?;
    let deficient = |rank: usize| ProblemError::RankDeficient {
        field: "grasp_matrix".into(),
        rank,
        expected: rows,
        tolerance: RANK_TOLERANCE,
    };
    if rank < rows {
        return Err(deficient(rank));
    }
    let mut gk = gbar.clone();
    for (j, k) in kbar.iter().enumerate() {
        gk.column_mut(j).scale_mut(*k);
    }
    let a = &gk * gbar.transpose();
    let chol = a.cholesky().ok_or_else(|| deficient(rank))?;
    // X = A^-1 Gbar Kbar (6n x N); G_K^R = X^T since A is symmetric
    let x = chol.solve(&gk);
    let out = x.transpose();
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(deficient(rank))
    }
}

/// The compliance map `M = Kbar [Gbar^T J^B, -Gammabar^T]` of eq. (19) with `J^B = I`
/// (N x (6n + q)).
pub fn compliance_map(gbar: &DMatrix<f64>, kbar: &DVector<f64>, gamma_bar: &DMatrix<f64>) -> DMatrix<f64> {
    let (rows, cols) = gbar.shape();
    let q = gamma_bar.nrows();
    let mut m = DMatrix::zeros(cols, rows + q);
    m.view_mut((0, 0), (cols, rows)).copy_from(&gbar.transpose());
    m.view_mut((0, rows), (cols, q)).copy_from(&(-gamma_bar.transpose()));
    for (j, k) in kbar.iter().enumerate() {
        m.row_mut(j).scale_mut(*k);
    }
    m
}

/// Singular values (descending), U and V (when requested) of one SVD.
type SvdParts = (Vec<f64>, Option<Mat<f64>>, Option<Mat<f64>>);

/// Singular values (descending) and the requested singular vectors of `a` (m x n) from
/// faer's SVD, run sequentially (`Par::Seq`).
fn svd_seq(a: &DMatrix<f64>, u: ComputeSvdVectors, v: ComputeSvdVectors) -> Result<SvdParts, ProblemError> {
    let (m, n) = a.shape();
    let fa = Mat::<f64>::from_fn(m, n, |i, j| a[(i, j)]);
    let size = m.min(n);
    let cols = |c: ComputeSvdVectors, dim: usize| match c {
        ComputeSvdVectors::No => None,
        ComputeSvdVectors::Thin => Some(Mat::<f64>::zeros(dim, size)),
        ComputeSvdVectors::Full => Some(Mat::<f64>::zeros(dim, dim)),
    };
    let mut um = cols(u, m);
    let mut vm = cols(v, n);
    let mut s = faer::diag::Diag::<f64>::zeros(size);
    let par = Par::Seq;
    let mut buf = MemBuffer::new(svd_scratch::<f64>(m, n, u, v, par, Spec::default()));
    svd(
        fa.as_ref(),
        s.as_mut(),
        um.as_mut().map(|x| x.as_mut()),
        vm.as_mut().map(|x| x.as_mut()),
        par,
        MemStack::new(&mut buf),
        Spec::default(),
    )
    .map_err(|e| ProblemError::invalid("svd", format!("singular value decomposition failed: {e:?}")))?;
    Ok(((0..size).map(|i| s[i]).collect(), um, vm))
}

/// Numerical rank of `a`: the number of singular values (faer's SVD, `Par::Seq`) above
/// [`RANK_TOLERANCE`] times the largest; 0 for an empty or zero matrix. The one rank test
/// of handforce (grasp matrices, internal bases of instances).
///
/// ```
/// use handforce_problems::mechanics::distribution::numerical_rank;
/// let a = nalgebra::DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 2.0, 4.0, 3.0, 6.0]);
/// assert_eq!(numerical_rank(&a).unwrap(), 1);
/// assert_eq!(numerical_rank(&nalgebra::DMatrix::identity(4, 3)).unwrap(), 3);
/// ```
pub fn numerical_rank(a: &DMatrix<f64>) -> Result<usize, ProblemError> {
    if a.is_empty() {
        return Ok(0);
    }
    Ok(count_rank(&svd_seq(a, ComputeSvdVectors::No, ComputeSvdVectors::No)?.0))
}

/// Number of singular values above [`RANK_TOLERANCE`] times the largest.
fn count_rank(sv: &[f64]) -> usize {
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    if smax.is_nan() || smax <= 0.0 {
        return 0;
    }
    sv.iter().filter(|&&x| x > RANK_TOLERANCE * smax).count()
}

/// An orthonormal basis of `R(a)` (`colbasis` of eq. 23): the left singular vectors (faer's
/// thin SVD, `Par::Seq`) whose singular values exceed `RANK_TOLERANCE * max(s_max(a),
/// reference)`. `reference` is the norm of the matrix `a` was computed from (0 for "a
/// itself"): a generating matrix that is zero up to roundoff, like `(I - G_K^R Gbar) Kbar
/// Gammabar^T` when the motors can only move the bodies rigidly, then has rank 0 instead of
/// a basis of roundoff. Empty (0 columns) for a zero or empty matrix.
///
/// (nalgebra's SVD is not used here: on the generating matrices of E, whose singular values
/// span 1e4 down to roundoff, its singular vectors were found off by 1e-4.)
pub fn column_basis(a: &DMatrix<f64>, reference: f64) -> Result<DMatrix<f64>, ProblemError> {
    let (m, n) = a.shape();
    if m == 0 || n == 0 {
        return Ok(DMatrix::zeros(m, 0));
    }
    let (sv, u, _) = svd_seq(a, ComputeSvdVectors::Thin, ComputeSvdVectors::No)?;
    let smax = sv.iter().cloned().fold(reference.max(0.0), f64::max);
    let rank = if smax.is_nan() || smax <= 0.0 { 0 } else { sv.iter().filter(|&&x| x > RANK_TOLERANCE * smax).count() };
    let u = u.expect("u was requested");
    Ok(DMatrix::from_fn(m, rank, |r, c| u[(r, c)]))
}

/// An orthonormal basis of the left null space of `a` (m x k, `a^T w = 0` for each column
/// w): the left singular vectors (faer's full SVD) beyond the numerical rank of
/// [`numerical_rank`]. For a grasp matrix Gbar these are the body motions (stacked body
/// twists) that no connection or tendon resists.
///
/// ```
/// use handforce_problems::mechanics::distribution::left_null_space;
/// let a = nalgebra::DMatrix::from_row_slice(3, 1, &[1.0, 0.0, 0.0]);
/// let w = left_null_space(&a).unwrap();
/// assert_eq!(w.ncols(), 2);
/// assert!((a.transpose() * &w).norm() < 1e-12);
/// ```
pub fn left_null_space(a: &DMatrix<f64>) -> Result<DMatrix<f64>, ProblemError> {
    let (m, n) = a.shape();
    if m == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    if n == 0 {
        return Ok(DMatrix::identity(m, m));
    }
    let (sv, u, _) = svd_seq(a, ComputeSvdVectors::Full, ComputeSvdVectors::No)?;
    let rank = count_rank(&sv);
    let u = u.expect("u was requested");
    Ok(DMatrix::from_fn(m, m - rank, |r, c| u[(r, rank + c)]))
}

/// The largest singular value of `a` (0 for an empty matrix).
fn spectral_norm(a: &DMatrix<f64>) -> Result<f64, ProblemError> {
    if a.is_empty() {
        return Ok(0.0);
    }
    Ok(svd_seq(a, ComputeSvdVectors::No, ComputeSvdVectors::No)?.0.iter().cloned().fold(0.0, f64::max))
}

/// An orthonormal basis of `N(a)` (n x (n - rank)) from faer's full SVD (`Par::Seq`), the
/// rank counted with [`RANK_TOLERANCE`] relative to the largest singular value.
pub fn null_space(a: &DMatrix<f64>) -> Result<DMatrix<f64>, ProblemError> {
    let (m, n) = a.shape();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    if m == 0 {
        return Ok(DMatrix::identity(n, n));
    }
    let (sv, _, v) = svd_seq(a, ComputeSvdVectors::No, ComputeSvdVectors::Full)?;
    let rank = count_rank(&sv);
    let v = v.expect("v was requested");
    Ok(DMatrix::from_fn(n, n - rank, |r, c| v[(r, rank + c)]))
}

/// `E = colbasis((I - G_K^R Gbar) Kbar Gammabar^T)` (docs/model.md, section 1): the production
/// route to the basis of eq. (23), orthonormal columns. `right_inverse` is `G_K^R`. The rank
/// tolerance is relative to the norm of `Kbar Gammabar^T` (see [`column_basis`]).
pub fn internal_basis_closed_form(
    gbar: &DMatrix<f64>,
    kbar: &DVector<f64>,
    gamma_bar: &DMatrix<f64>,
    right_inverse: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ProblemError> {
    // Kbar Gammabar^T
    let mut kg = gamma_bar.transpose();
    for (j, k) in kbar.iter().enumerate() {
        kg.row_mut(j).scale_mut(*k);
    }
    let w = &kg - right_inverse * (gbar * &kg);
    column_basis(&w, spectral_norm(&kg)?)
}

/// `E = colbasis(M B)` with `M` of eq. (19) ([`compliance_map`]) and `B` a basis of
/// `N(Gbar M)` (eq. 22): the paper's route to eq. (23), orthonormal columns. The rank
/// tolerance of `colbasis` is relative to the norm of `M` (see [`column_basis`]).
pub fn internal_basis_null_space(
    gbar: &DMatrix<f64>,
    kbar: &DVector<f64>,
    gamma_bar: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ProblemError> {
    let m = compliance_map(gbar, kbar, gamma_bar);
    let b = null_space(&(gbar * &m))?;
    let reference = spectral_norm(&m)?;
    column_basis(&(m * b), reference)
}

/// The force distribution of one assembled mechanism: `Gbar`, `Kbar`, `Gammabar`, `G_K^R`
/// and `E` (computed once; [`Distribution::particular`] is then one matrix-vector product).
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution {
    gbar: DMatrix<f64>,
    kbar: DVector<f64>,
    gamma_bar: DMatrix<f64>,
    right_inverse: DMatrix<f64>,
    internal_basis: DMatrix<f64>,
}

impl Distribution {
    /// Validate the shapes (`Gbar` 6n x N, `kbar` N entries > 0, `Gammabar` q x N), compute
    /// `G_K^R` (eq. 21) and `E` by the closed form (eq. 23, [`internal_basis_closed_form`]).
    pub fn new(gbar: DMatrix<f64>, kbar: DVector<f64>, gamma_bar: DMatrix<f64>) -> Result<Self, ProblemError> {
        let cols = gbar.ncols();
        for (idx, v) in gbar.iter().enumerate() {
            if !v.is_finite() {
                return Err(ProblemError::NonFinite {
                    field: format!("grasp_matrix[{}][{}]", idx % gbar.nrows(), idx / gbar.nrows()),
                    value: *v,
                });
            }
        }
        if kbar.len() != cols {
            return Err(ProblemError::Dimension {
                field: "stiffness".into(),
                expected: format!("{cols} entries (the columns of Gbar)"),
                found: format!("{} entries", kbar.len()),
            });
        }
        for (j, k) in kbar.iter().enumerate() {
            if !k.is_finite() {
                return Err(ProblemError::NonFinite { field: format!("stiffness[{j}]"), value: *k });
            }
            if *k <= 0.0 {
                return Err(ProblemError::invalid(format!("stiffness[{j}]"), format!("must be > 0, found {k}")));
            }
        }
        if gamma_bar.ncols() != cols {
            return Err(ProblemError::Dimension {
                field: "gamma_bar".into(),
                expected: format!("{cols} columns (the columns of Gbar)"),
                found: format!("{} columns", gamma_bar.ncols()),
            });
        }
        if let Some(v) = gamma_bar.iter().find(|v| !v.is_finite()) {
            return Err(ProblemError::NonFinite { field: "gamma_bar".into(), value: *v });
        }
        let right_inverse = weighted_right_inverse(&gbar, &kbar)?;
        let internal_basis = internal_basis_closed_form(&gbar, &kbar, &gamma_bar, &right_inverse)?;
        Ok(Self { gbar, kbar, gamma_bar, right_inverse, internal_basis })
    }

    /// Gbar (6n x N).
    pub fn grasp_matrix(&self) -> &DMatrix<f64> {
        &self.gbar
    }
    /// diag(Kbar) (N).
    pub fn stiffness(&self) -> &DVector<f64> {
        &self.kbar
    }
    /// Gammabar (q x N).
    pub fn gamma_bar(&self) -> &DMatrix<f64> {
        &self.gamma_bar
    }
    /// G_K^R (N x 6n), eq. (21).
    pub fn right_inverse(&self) -> &DMatrix<f64> {
        &self.right_inverse
    }
    /// E (N x e), orthonormal columns, eq. (23).
    pub fn internal_basis(&self) -> &DMatrix<f64> {
        &self.internal_basis
    }
    /// e = rank E, the number of free internal-force parameters y.
    pub fn dim(&self) -> usize {
        self.internal_basis.ncols()
    }

    /// Turn E within its span to the basis nearest `previous` (the previous control tick's
    /// E, N x e): `E <- E R` with `R = U V^T` from the SVD `E^T E_prev = U S V^T`, the
    /// orthogonal R that minimises `||E R - E_prev||_F` (orthogonal Procrustes). The span,
    /// f_p and every force `f_p + E y` are unchanged; only the coordinates y turn, by R^T.
    /// Afterwards `E^T E_prev = V S V^T` is symmetric positive semidefinite.
    ///
    /// Why: E of eq. (23) is any orthonormal basis of its span, and the SVD behind
    /// [`column_basis`] picks one per state with no memory, so from one tick to the next its
    /// columns flip sign or swap where singular values cross. A controller that keeps data
    /// in y between ticks (the Newton solver's kept factor of H, a QP solver's active set)
    /// needs the basis to move as little as the span does. Returns whether E was turned:
    /// nothing is done when `previous` has another shape (the span changed dimension).
    pub fn align_basis(&mut self, previous: &DMatrix<f64>) -> Result<bool, ProblemError> {
        let e = self.internal_basis.ncols();
        if previous.shape() != self.internal_basis.shape() || e == 0 {
            return Ok(false);
        }
        let m = self.internal_basis.transpose() * previous;
        let (_, u, v) = svd_seq(&m, ComputeSvdVectors::Full, ComputeSvdVectors::Full)?;
        let (u, v) = (u.expect("u was requested"), v.expect("v was requested"));
        let r = DMatrix::from_fn(e, e, |i, j| (0..e).map(|k| u[(i, k)] * v[(j, k)]).sum::<f64>());
        self.internal_basis = &self.internal_basis * r;
        Ok(true)
    }

    /// `f_p = G_K^R F^B` (eq. 21): the minimum-elastic-energy solution of `Gbar fbar = F^B`.
    /// Errors when `wrench` does not have 6n finite entries.
    pub fn particular(&self, wrench: &DVector<f64>) -> Result<DVector<f64>, ProblemError> {
        if wrench.len() != self.gbar.nrows() {
            return Err(ProblemError::Dimension {
                field: "wrench".into(),
                expected: format!("{} entries (6n)", self.gbar.nrows()),
                found: format!("{} entries", wrench.len()),
            });
        }
        if let Some((i, v)) = wrench.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ProblemError::NonFinite { field: format!("wrench[{i}]"), value: *v });
        }
        Ok(&self.right_inverse * wrench)
    }
}
