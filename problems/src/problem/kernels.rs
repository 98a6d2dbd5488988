//! The dense kernels of the Hessian assembly: a semidefinite Cholesky of one contact's
//! small local Hessian, and the rank-k update `H = B^T B` (BLAS `syrk`) over the stacked,
//! scaled rows `B` of every contact and tendon. They write into caller-owned storage and
//! allocate nothing.
//!
//! `syrk` is written here rather than taken from nalgebra or faer because neither fits the
//! solve at these sizes (B is about 70 x 15 on `paper-ellipse`): nalgebra's `gemm_tr` is a
//! column of scalar dot products and its `gemm` hands sizes over 5 to `matrixmultiply`, which
//! allocates packing buffers on every call; faer's `matmul` is built for larger blocks. On
//! x86-64 with AVX2 and FMA (detected at run time) the same loop is compiled with those
//! instructions.

use nalgebra::DMatrix;

/// Lower triangle of `h = B^T B` (the strict upper triangle is left untouched): for every
/// `i >= j`, `h[(i, j)] = sum_k B[(k, i)] B[(k, j)]`. `B` is `n x e` column-major, `h` is
/// `e x e`. Costs `n e (e + 1)` flops.
///
/// ```
/// use handforce_problems::problem::kernels::syrk_lower;
/// let b = nalgebra::DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
/// let mut h = nalgebra::DMatrix::zeros(2, 2);
/// syrk_lower(&b, &mut h);
/// assert_eq!((h[(0, 0)], h[(1, 0)], h[(1, 1)]), (35.0, 44.0, 56.0));
/// ```
pub fn syrk_lower(b: &DMatrix<f64>, h: &mut DMatrix<f64>) {
    let (n, e) = b.shape();
    assert_eq!(h.shape(), (e, e), "syrk_lower: h must be e x e");
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { syrk_avx2(b.as_slice(), n, e, h) };
            return;
        }
    }
    syrk_body::<false>(b.as_slice(), n, e, h);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn syrk_avx2(b: &[f64], n: usize, e: usize, h: &mut DMatrix<f64>) {
    syrk_body::<true>(b, n, e, h);
}

/// The loop of [`syrk_lower`]: for each column j, two columns i at a time against it, four
/// partial sums each (so that the compiler vectorises the reduction).
#[inline(always)]
fn syrk_body<const FMA: bool>(b: &[f64], n: usize, e: usize, h: &mut DMatrix<f64>) {
    #[inline(always)]
    fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
        if FMA {
            a.mul_add(b, c)
        } else {
            a * b + c
        }
    }
    let col = |j: usize| &b[j * n..(j + 1) * n];
    for j in 0..e {
        let cj = col(j);
        let mut i = j;
        while i + 1 < e {
            let (c0, c1) = (col(i), col(i + 1));
            let mut s0 = [0.0f64; 4];
            let mut s1 = [0.0f64; 4];
            let m = n / 4 * 4;
            for k in (0..m).step_by(4) {
                for l in 0..4 {
                    s0[l] = madd::<FMA>(c0[k + l], cj[k + l], s0[l]);
                    s1[l] = madd::<FMA>(c1[k + l], cj[k + l], s1[l]);
                }
            }
            let (mut t0, mut t1) = ((s0[0] + s0[2]) + (s0[1] + s0[3]), (s1[0] + s1[2]) + (s1[1] + s1[3]));
            for k in m..n {
                t0 = madd::<FMA>(c0[k], cj[k], t0);
                t1 = madd::<FMA>(c1[k], cj[k], t1);
            }
            h[(i, j)] = t0;
            h[(i + 1, j)] = t1;
            i += 2;
        }
        if i < e {
            let c0 = col(i);
            let mut s0 = [0.0f64; 4];
            let m = n / 4 * 4;
            for k in (0..m).step_by(4) {
                for l in 0..4 {
                    s0[l] = madd::<FMA>(c0[k + l], cj[k + l], s0[l]);
                }
            }
            let mut t0 = (s0[0] + s0[2]) + (s0[1] + s0[3]);
            for k in m..n {
                t0 = madd::<FMA>(c0[k], cj[k], t0);
            }
            h[(i, j)] = t0;
        }
    }
}

/// Copy the lower triangle of the square `h` onto its strict upper triangle.
pub fn mirror_lower(h: &mut DMatrix<f64>) {
    let e = h.nrows();
    for j in 0..e {
        for i in j + 1..e {
            h[(j, i)] = h[(i, j)];
        }
    }
}

/// Cholesky factorisation of the leading `l x l` block of `a` in place: its lower triangle
/// becomes L with `a = L L^T`; entries above the diagonal are left untouched. Costs about
/// `l^3 / 3` flops. What a pivot `d` that is not a finite number above `floor` does:
///
/// - `floor = None` (positive definite expected): the factorisation stops and returns
///   `false`, `a` partly overwritten (a pivot `<= 0` or non-finite);
/// - `floor = Some(r)` (positive semidefinite, see [`factor_semidefinite`]): a pivot at or
///   below `r max_i a_ii` gives a zero column of L (NaN for a non-finite pivot) and the
///   factorisation goes on; it returns `true`.
pub fn cholesky_leading(a: &mut DMatrix<f64>, l: usize, floor: Option<f64>) -> bool {
    let lda = a.nrows();
    assert!(l <= lda && l <= a.ncols(), "cholesky_leading: block larger than the matrix");
    cholesky_columns(a.as_mut_slice(), lda, l, floor)
}

/// [`cholesky_leading`] on column-major storage with leading dimension `lda` (entry
/// `(i, j)` at `a[j * lda + i]`): the one Cholesky loop of handforce. Row `j` of L up to
/// its diagonal is read along a row (stride `lda`), each column below the diagonal is
/// contiguous.
pub fn cholesky_columns(a: &mut [f64], lda: usize, l: usize, floor: Option<f64>) -> bool {
    let tol = floor.map_or(0.0, |r| r * (0..l).fold(0.0f64, |m, i| m.max(a[i * lda + i].abs())));
    for j in 0..l {
        let mut d = a[j * lda + j];
        for k in 0..j {
            d -= a[k * lda + j] * a[k * lda + j];
        }
        if d > tol && d.is_finite() {
            let r = d.sqrt();
            a[j * lda + j] = r;
            let inv = 1.0 / r;
            for i in j + 1..l {
                let mut s = a[j * lda + i];
                for k in 0..j {
                    s -= a[k * lda + i] * a[k * lda + j];
                }
                a[j * lda + i] = s * inv;
            }
        } else if floor.is_none() {
            return false;
        } else {
            for i in j..l {
                a[j * lda + i] = if d.is_finite() { 0.0 } else { f64::NAN };
            }
        }
    }
    true
}

/// Overwrite the lower triangle of the symmetric positive semidefinite `l x l` matrix `a`
/// (column-major, `a.len() >= l * l`) with a factor L, `a = L L^T`, tolerating a singular
/// `a`: a pivot at or below `1e-13 max_i a_ii` (rounding of an exact zero) gives a zero
/// column of L ([`cholesky_columns`] with that floor). `l` is at most 6 here (3 force and 3
/// moment components of one contact).
///
/// ```
/// use handforce_problems::problem::kernels::factor_semidefinite;
/// // rank one: [1 2; 2 4] = [1; 2] [1 2], column-major
/// let mut a = [1.0, 2.0, 2.0, 4.0];
/// factor_semidefinite(&mut a, 2);
/// assert_eq!((a[0], a[1], a[3]), (1.0, 2.0, 0.0));
/// ```
pub fn factor_semidefinite(a: &mut [f64], l: usize) {
    cholesky_columns(a, l, l, Some(1e-13));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn syrk_matches_the_product_at_odd_and_even_sizes() {
        for (n, e) in [(1, 1), (3, 2), (7, 5), (13, 6), (72, 15), (9, 16)] {
            let b = DMatrix::from_fn(n, e, |i, j| ((i * 13 + j * 7) % 17) as f64 / 17.0 - 0.45);
            let full = b.transpose() * &b;
            let mut h = DMatrix::from_element(e, e, 7.0);
            syrk_lower(&b, &mut h);
            for j in 0..e {
                for i in 0..e {
                    if i >= j {
                        assert!((h[(i, j)] - full[(i, j)]).abs() < 1e-12, "({n},{e}) [{i},{j}]");
                    } else {
                        assert_eq!(h[(i, j)], 7.0, "upper triangle untouched");
                    }
                }
            }
            mirror_lower(&mut h);
            assert!((h - full).abs().max() < 1e-12);
        }
    }

    #[test]
    fn semidefinite_factor_reproduces_the_matrix() {
        // PD, rank-deficient (rank 2 in 4) and zero
        let v = DMatrix::from_fn(4, 2, |i, j| (i as f64 + 1.0) * if j == 0 { 1.0 } else { -0.5 } + j as f64);
        let pd = DMatrix::from_fn(4, 4, |i, j| if i == j { 2.0 } else { 0.3 });
        for a in [pd, &v * v.transpose(), DMatrix::zeros(4, 4)] {
            let mut f = a.clone();
            factor_semidefinite(f.as_mut_slice(), 4);
            let l = f.lower_triangle();
            let back = &l * l.transpose();
            assert!((back - &a).abs().max() <= 1e-12 * a.abs().max().max(1.0), "{a}");
        }
    }
}
