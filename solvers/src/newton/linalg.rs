//! Allocation-free dense kernels for the small symmetric positive definite Newton systems
//! (e x e with e ~ 5..60), in the in-place style of faer's `llt`: the factor overwrites
//! caller-owned storage.

use handforce_problems::problem::kernels;
use nalgebra::{DMatrix, DVector};

/// Overwrite the lower triangle of `a` with its Cholesky factor L (a = L L^T) and
/// `inv_diag` (length at least that of `a`) with the reciprocals of L's diagonal, for the
/// triangular solves. Returns `false` (leaving both partly overwritten) when `a` is not
/// numerically positive definite. The strict upper triangle is left untouched. (The one
/// Cholesky factorisation of handforce, [`kernels::cholesky_leading`].)
pub fn cholesky_in_place(a: &mut DMatrix<f64>, inv_diag: &mut [f64]) -> bool {
    debug_assert_eq!(a.nrows(), a.ncols());
    kernels::cholesky_leading(a, a.nrows(), inv_diag)
}

pub use kernels::{backward_solve_in_place, cholesky_solve_in_place, forward_solve_in_place};

/// `x^T A x` for symmetric `A` stored in full.
pub fn quadratic_form(a: &DMatrix<f64>, x: &DVector<f64>) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    for j in 0..n {
        let mut col = 0.0;
        for i in 0..n {
            col += a[(i, j)] * x[i];
        }
        s += col * x[j];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_systems() {
        let n = 7;
        let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.4);
        let a = &b * b.transpose() + DMatrix::identity(n, n) * 0.1;
        let rhs = DVector::from_fn(n, |i, _| i as f64 - 2.5);
        let mut l = a.clone();
        let mut inv = vec![0.0; n];
        assert!(cholesky_in_place(&mut l, &mut inv));
        for (i, r) in inv.iter().enumerate() {
            assert!((r * l[(i, i)] - 1.0).abs() < 1e-15);
        }
        let mut x = rhs.clone();
        cholesky_solve_in_place(&l, &inv, &mut x);
        assert!((&a * &x - &rhs).norm() < 1e-11 * rhs.norm());
        // the forward half alone: |L^-1 b|^2 = b^T A^-1 b
        let mut z = rhs.clone();
        forward_solve_in_place(&l, &inv, &mut z);
        assert!((z.norm_squared() - rhs.dot(&x)).abs() < 1e-10 * rhs.dot(&x).abs());
        assert!((quadratic_form(&a, &x) - x.dot(&(&a * &x))).abs() < 1e-10);
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut a, &mut [0.0; 2]));
        let mut z = DMatrix::<f64>::zeros(3, 3);
        assert!(!cholesky_in_place(&mut z, &mut [0.0; 3]));
    }
}
