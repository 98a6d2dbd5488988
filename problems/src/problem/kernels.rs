//! The dense kernels of the evaluation and the Newton system: the square-root-free
//! factorisation `U D U^T` of the small local Hessians of W contacts at once (one per lane
//! of a [`Simd`] type), the rank-k update `H = B^T B` (BLAS `syrk`) over the stacked, scaled
//! rows `B` of every contact and tendon, the matrix-vector product of the gather and the
//! warm-start projection, and the Cholesky factorisation with its triangular solves. They
//! write into caller-owned storage and allocate nothing.
//!
//! `syrk` is written here rather than taken from nalgebra or faer because neither fits the
//! solve at these sizes (B is 75 x 15 on `paper-ellipse`): nalgebra's `gemm_tr` is a
//! column of scalar dot products and its `gemm` hands sizes over 5 to `matrixmultiply`, which
//! allocates packing buffers on every call; faer's `matmul` is built for larger blocks.
//!
//! `B` is kept **row-major with padded rows** ([`padded`]: e rounded up to a multiple of 4,
//! the zeros after column e never read into the result): one stacked row of forces is one
//! contiguous run of whole 4-double vectors, so that the contact kernel writes a row of
//! `D_c^(1/2) U_c^T E_c` with vector stores, and `syrk` is an outer-product kernel: an 8 x 4 tile of
//! `H` stays in 8 vector registers while every row of `B` streams past it once (2 vector
//! loads and 4 broadcasts feed 8 multiply-adds, no horizontal sums). On x86-64 with AVX2 and
//! FMA (detected at run time, [`avx2_fma`]) the same loop is compiled with those
//! instructions.

use nalgebra::{DMatrix, DVector};

use super::lanes::{Simd, W};

/// Whether this CPU has AVX2 and FMA, the features every `_avx2` variant of handforce's
/// kernels and evaluator is compiled for (run-time detection; std caches the answer): where
/// it holds, the syrk's multiply-adds are fused.
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// The row stride of the row-major kernels for `e` columns: `e` rounded up to a multiple
/// of 4 (one AVX vector of doubles).
///
/// ```
/// use handforce_problems::problem::kernels::padded;
/// assert_eq!((padded(0), padded(1), padded(4), padded(15)), (0, 4, 4, 16));
/// ```
pub const fn padded(e: usize) -> usize {
    e.div_ceil(4) * 4
}

/// Lower triangle of `h = B^T B` (the strict upper triangle is left untouched): for every
/// `i >= j`, `h[(i, j)] = sum_k B[k][i] B[k][j]`, where `B` is `n x e` **row-major** with row
/// stride `stride` (`rows[k * stride + j]` is `B[k][j]`; `stride` a multiple of 4 and at
/// least e, `rows.len()` a multiple of it; the entries of a row after column e are not
/// read into `h`) and `h` is `e x e`. Costs `n e (e + 1)` flops.
///
/// ```
/// use handforce_problems::problem::kernels::syrk_lower;
/// // B = [1 2; 3 4; 5 6], rows padded to 4
/// let rows = [1.0, 2.0, 0.0, 0.0, 3.0, 4.0, 0.0, 0.0, 5.0, 6.0, 0.0, 0.0];
/// let mut h = nalgebra::DMatrix::zeros(2, 2);
/// syrk_lower(&rows, 4, &mut h);
/// assert_eq!((h[(0, 0)], h[(1, 0)], h[(1, 1)]), (35.0, 44.0, 56.0));
/// ```
pub fn syrk_lower(rows: &[f64], stride: usize, h: &mut DMatrix<f64>) {
    let e = h.nrows();
    assert_eq!(h.ncols(), e, "syrk_lower: h must be square");
    assert!(
        stride.is_multiple_of(4) && stride >= e,
        "syrk_lower: the row stride must be a multiple of 4 and at least e"
    );
    assert!(stride > 0 || rows.is_empty(), "syrk_lower: rows without a stride");
    if e == 0 {
        return;
    }
    assert!(rows.len().is_multiple_of(stride), "syrk_lower: rows must be whole rows of the stride");
    #[cfg(target_arch = "x86_64")]
    {
        if avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { syrk_avx2(rows, stride, h.as_mut_slice(), e) };
            return;
        }
    }
    syrk_body(rows, stride, h.as_mut_slice(), e, scalar_tile);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn syrk_avx2(rows: &[f64], stride: usize, h: &mut [f64], e: usize) {
    syrk_body(rows, stride, h, e, |rows, stride, cols, r0, v| match v {
        // SAFETY (each arm): the CPU has AVX2 and FMA (this function's features)
        2 => unsafe { avx::tile::<2>(rows, stride, cols, r0) },
        _ => unsafe { avx::tile::<1>(rows, stride, cols, r0) },
    });
}

/// Columns of `h` a tile of [`syrk_lower`] computes.
const TILE_COLUMNS: usize = 4;

/// Most vectors of 4 rows of `h` a tile of [`syrk_lower`] computes. With [`TILE_COLUMNS`]:
/// 8 accumulators, and 2 loads and 4 broadcasts a row of B. Measured against the other
/// shapes of 8 to 12 accumulators (columns x vectors; 2 x 4 was the kernel before): 4 x 2
/// is the fastest at e = 15, 22 and 64; 4 x 3 and 3 x 4 spill an accumulator to the stack.
const TILE_VECTORS: usize = 2;

/// A tile of [`syrk_lower`]: for the [`TILE_COLUMNS`] columns from `j`, the rows `r0 .. r0 +
/// 4 v` (`v <= TILE_VECTORS` vectors of 4; the rest are 0).
type Tile = [[[f64; 4]; TILE_VECTORS]; TILE_COLUMNS];

/// The loop of [`syrk_lower`]: columns of `h` [`TILE_COLUMNS`] at a time (from j, the last
/// repeated where they would pass e - 1); for each group, the rows from the 4-aligned one at
/// or above j down to `e`, `4 TILE_VECTORS` at a time, each one `tile(rows, stride, cols,
/// r0, v)`; writes the entries `i >= j` of the columns below e. Every entry is its own
/// accumulator, summed over the rows of B in order, whatever the tile's shape.
#[inline(always)]
fn syrk_body(
    rows: &[f64],
    stride: usize,
    h: &mut [f64],
    e: usize,
    tile: impl Fn(&[f64], usize, [usize; TILE_COLUMNS], usize, usize) -> Tile,
) {
    for j in (0..e).step_by(TILE_COLUMNS) {
        let cols: [usize; TILE_COLUMNS] = std::array::from_fn(|c| (j + c).min(e - 1));
        let mut r0 = j / 4 * 4;
        while r0 < e {
            let t = tile(rows, stride, cols, r0, (e - r0).div_ceil(4).min(TILE_VECTORS));
            for (c, col) in t.iter().enumerate().take(e - j) {
                let jc = j + c;
                for i in r0.max(jc)..(r0 + 4 * TILE_VECTORS).min(e) {
                    h[jc * e + i] = col[(i - r0) / 4][(i - r0) % 4];
                }
            }
            r0 += 4 * TILE_VECTORS;
        }
    }
}

/// The tile of [`syrk_body`] in portable scalar code: each entry the sum over the rows of
/// `B` in order (the AVX tile's sums, without fused multiply-adds).
fn scalar_tile(rows: &[f64], stride: usize, cols: [usize; TILE_COLUMNS], r0: usize, v: usize) -> Tile {
    let mut t = [[[0.0f64; 4]; TILE_VECTORS]; TILE_COLUMNS];
    for row in rows.chunks_exact(stride) {
        for (c, col) in t.iter_mut().enumerate() {
            let x = row[cols[c]];
            for (q, acc) in col.iter_mut().enumerate().take(v) {
                for (l, a) in acc.iter_mut().enumerate() {
                    *a += row[r0 + 4 * q + l] * x;
                }
            }
        }
    }
    t
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    use super::{TILE_COLUMNS, TILE_VECTORS};

    /// [`super::scalar_tile`] with `V` AVX accumulators per column and fused multiply-adds.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tile<const V: usize>(
        rows: &[f64],
        stride: usize,
        cols: [usize; TILE_COLUMNS],
        r0: usize,
    ) -> super::Tile {
        assert!(
            V <= TILE_VECTORS && r0 + 4 * V <= stride && cols.iter().all(|&c| c < stride),
            "syrk tile outside the row"
        );
        let mut acc = [[_mm256_setzero_pd(); V]; TILE_COLUMNS];
        for row in rows.chunks_exact(stride) {
            let p = row.as_ptr();
            // SAFETY: every index read is below `stride` (asserted above), the length of `row`
            unsafe {
                let b: [__m256d; V] = std::array::from_fn(|q| _mm256_loadu_pd(p.add(r0 + 4 * q)));
                for (c, a) in acc.iter_mut().enumerate() {
                    let x = _mm256_broadcast_sd(&*p.add(cols[c]));
                    for q in 0..V {
                        a[q] = _mm256_fmadd_pd(b[q], x, a[q]);
                    }
                }
            }
        }
        let mut t = [[[0.0f64; 4]; TILE_VECTORS]; TILE_COLUMNS];
        for (tc, a) in t.iter_mut().zip(&acc) {
            for q in 0..V {
                // SAFETY: each destination holds 4 doubles
                unsafe { _mm256_storeu_pd(tc[q].as_mut_ptr(), a[q]) };
            }
        }
        t
    }
}

/// `y += sum_k c_k a_k` over the columns `a_k` of a column-major matrix stored with column
/// stride `stride` (a multiple of 4, at least `y.len()`; the entries of a column after row
/// `y.len()` are not read into `y`), with `c_k` the k-th item of `coefficients` (the
/// columns after its last item are not read): a matrix-vector product added to `y`, each
/// entry summed from its value on entry in the order of k. Sixteen entries of `y` at a time
/// stay in registers while every column streams past; on x86-64 with AVX2 and FMA (detected
/// at run time) the loop is compiled with those instructions, without fused multiply-adds
/// (the same bits).
/// Costs `2 n e` flops for n columns and e = `y.len()`.
///
/// ```
/// use handforce_problems::problem::kernels::add_columns;
/// // A = [1 3; 2 4] with columns padded to 4, c = (1, 2)
/// let a = [1.0, 2.0, 0.0, 0.0, 3.0, 4.0, 0.0, 0.0];
/// let mut y = [0.5, 0.0];
/// add_columns(&a, 4, [1.0, 2.0].into_iter(), &mut y);
/// assert_eq!(y, [7.5, 10.0]);
/// ```
pub fn add_columns(a: &[f64], stride: usize, coefficients: impl Iterator<Item = f64> + Clone, y: &mut [f64]) {
    assert!(
        stride.is_multiple_of(4) && stride >= y.len(),
        "add_columns: the column stride must be a multiple of 4 and at least the length of y"
    );
    assert!(stride > 0 || y.is_empty(), "add_columns: columns without a stride");
    if y.is_empty() {
        return;
    }
    assert!(a.len().is_multiple_of(stride), "add_columns: a must be whole columns of the stride");
    #[cfg(target_arch = "x86_64")]
    {
        if avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { add_columns_avx2(a, stride, coefficients, y) };
            return;
        }
    }
    add_columns_body(a, stride, coefficients, y);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn add_columns_avx2(a: &[f64], stride: usize, coefficients: impl Iterator<Item = f64> + Clone, y: &mut [f64]) {
    add_columns_body(a, stride, coefficients, y);
}

/// The loop of [`add_columns`] (its checks are the caller's): the entries of `y` sixteen at
/// a time, each sixteen one [`add_columns_block`]. Inlined, so that it is compiled with the
/// caller's instructions.
#[inline(always)]
pub(crate) fn add_columns_body(
    a: &[f64],
    stride: usize,
    coefficients: impl Iterator<Item = f64> + Clone,
    y: &mut [f64],
) {
    let e = y.len();
    for r0 in (0..e).step_by(16) {
        let out = &mut y[r0..(r0 + 16).min(e)];
        match (stride - r0).min(16) / 4 {
            4 => add_columns_block::<4>(a, stride, r0, coefficients.clone(), out),
            3 => add_columns_block::<3>(a, stride, r0, coefficients.clone(), out),
            2 => add_columns_block::<2>(a, stride, r0, coefficients.clone(), out),
            _ => add_columns_block::<1>(a, stride, r0, coefficients.clone(), out),
        }
    }
}

/// Rows `r0 .. r0 + out.len()` of [`add_columns`] (at most `4 V`), summed in `V` vectors of
/// 4 from the values of `out`.
#[inline(always)]
fn add_columns_block<const V: usize>(
    a: &[f64],
    stride: usize,
    r0: usize,
    coefficients: impl Iterator<Item = f64>,
    out: &mut [f64],
) {
    let mut acc = [[0.0f64; 4]; V];
    for (i, o) in out.iter().enumerate() {
        acc[i / 4][i % 4] = *o;
    }
    for (col, c) in a.chunks_exact(stride).zip(coefficients) {
        let col = &col[r0..r0 + 4 * V];
        for q in 0..V {
            for l in 0..4 {
                acc[q][l] += col[4 * q + l] * c;
            }
        }
    }
    for (i, o) in out.iter_mut().enumerate() {
        *o = acc[i / 4][i % 4];
    }
}

/// `out[j] = a_j . v` for every column `a_j` of the column-major `a` (column stride
/// `stride`, a multiple of 4 and at least `v.len()`; `out.len()` columns), each dot product in four partial sums over whole 4-entry
/// chunks, `(s0 + s2) + (s1 + s3)`, then the tail entries one by one (the order of the
/// gradient's `E^T grad_x V`); on x86-64 with AVX2 and FMA (detected at run time) compiled
/// with those instructions, without fused multiply-adds. Costs `2 n e` flops for e columns of n.
///
/// ```
/// use handforce_problems::problem::kernels::dot_columns;
/// // A = [1 3; 2 4] with columns padded to 4, v = (1, 2)
/// let a = [1.0, 2.0, 0.0, 0.0, 3.0, 4.0, 0.0, 0.0];
/// let mut out = [0.0; 2];
/// dot_columns(&a, 4, &[1.0, 2.0], &mut out);
/// assert_eq!(out, [5.0, 11.0]);
/// ```
pub fn dot_columns(a: &[f64], stride: usize, v: &[f64], out: &mut [f64]) {
    assert!(
        stride.is_multiple_of(4) && stride >= v.len() && a.len() >= out.len() * stride,
        "dot_columns: out.len() whole columns of a stride that is a multiple of 4 and at least v.len()"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { dot_columns_avx2(a, stride, v, out) };
            return;
        }
    }
    dot_columns_body::<super::lanes::Lanes>(a, stride, v, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dot_columns_avx2(a: &[f64], stride: usize, v: &[f64], out: &mut [f64]) {
    dot_columns_body::<super::lanes::Avx>(a, stride, v, out);
}

/// `out[j] = a_j . v` for every column `a_j` of the column-major `a` (column stride
/// `stride`, at least `v.len()`; `out.len()` columns): each dot product in four partial sums
/// over whole 4-entry chunks, `(s0 + s2) + (s1 + s3)`, then the tail entries one by one. The
/// columns go four at a time so that their four sums are independent chains (one column
/// alone waits on its own additions), each sum in the lanes of `S` (left to the compiler,
/// the sums of `[f64; 4]` went into half-width SSE registers). Inlined, so that it is
/// compiled with the caller's instructions.
#[inline(always)]
pub(crate) fn dot_columns_body<S: Simd>(a: &[f64], stride: usize, v: &[f64], out: &mut [f64]) {
    if v.is_empty() {
        out.fill(0.0);
        return;
    }
    let mut j0 = 0;
    while j0 < out.len() {
        let q = (out.len() - j0).min(4);
        let out = &mut out[j0..j0 + q];
        match q {
            4 => dot_columns_block::<S, 4>(a, stride, j0, v, out),
            3 => dot_columns_block::<S, 3>(a, stride, j0, v, out),
            2 => dot_columns_block::<S, 2>(a, stride, j0, v, out),
            _ => dot_columns_block::<S, 1>(a, stride, j0, v, out),
        }
        j0 += q;
    }
}

/// Columns `j0 .. j0 + Q` of [`dot_columns_body`].
#[inline(always)]
fn dot_columns_block<S: Simd, const Q: usize>(a: &[f64], stride: usize, j0: usize, v: &[f64], out: &mut [f64]) {
    let n = v.len();
    let cols: [&[f64]; Q] = std::array::from_fn(|q| &a[(j0 + q) * stride..(j0 + q) * stride + n]);
    let mut s = [S::splat(0.0); Q];
    for (c, d) in v.chunks_exact(W).enumerate() {
        let d = S::from_fn(|l| d[l]);
        for q in 0..Q {
            let col = &cols[q][W * c..W * c + W];
            s[q] = s[q] + S::from_fn(|l| col[l]) * d;
        }
    }
    for q in 0..Q {
        let mut t = reduce_fours(s[q].to_array());
        for k in n / 4 * 4..n {
            t += cols[q][k] * v[k];
        }
        out[q] = t;
    }
}

/// The sum of `v` in the order of the gradient's dot products (`E^T grad_x V`): four partial sums
/// over whole 4-entry chunks (entry j into sum `j % 4`), `(s0 + s2) + (s1 + s3)`, then the
/// tail entries one by one. The order of V's barrier terms (eq. 30) in every evaluation: four
/// chains of additions instead of one.
///
/// ```
/// use handforce_problems::problem::kernels::sum_in_fours;
/// let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
/// assert_eq!(sum_in_fours(&v), ((1.0 + 3.0) + (2.0 + 4.0)) + 5.0 + 6.0);
/// assert_eq!(sum_in_fours(&[]), 0.0);
/// ```
#[inline(always)]
pub fn sum_in_fours(v: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..4 {
            s[l] += c[l];
        }
    }
    tail.iter().fold(reduce_fours(s), |t, x| t + x)
}

/// `sum_i (a_i - b_i)^2`, in sixteen partial sums (AVX2 behind the run-time check): about
/// `len` flops' time, not a chain of `len` additions.
///
/// ```
/// use handforce_problems::problem::kernels::distance2;
/// let (a, b): (Vec<f64>, Vec<f64>) = ((0..37).map(f64::from).collect(), vec![1.0; 37]);
/// assert_eq!(distance2(&a, &b), (0..37).map(|i| (i as f64 - 1.0).powi(2)).sum::<f64>());
/// ```
///
/// # Panics
/// When the lengths differ.
pub fn distance2(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "distance2: slices of different lengths");
    #[cfg(target_arch = "x86_64")]
    {
        if avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { distance2_avx2(a, b) };
        }
    }
    distance2_body(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn distance2_avx2(a: &[f64], b: &[f64]) -> f64 {
    distance2_body(a, b)
}

/// The loop of [`distance2`], inlined into each caller's instructions.
#[inline(always)]
fn distance2_body(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0f64; 16];
    let (x, y) = (a.chunks_exact(16), b.chunks_exact(16));
    let tail: f64 = x.remainder().iter().zip(y.remainder()).map(|(p, q)| (p - q) * (p - q)).sum();
    for (p, q) in x.zip(y) {
        for l in 0..16 {
            let d = p[l] - q[l];
            s[l] += d * d;
        }
    }
    s.iter().sum::<f64>() + tail
}

/// `(s0 + s2) + (s1 + s3)`: the four partial sums of [`sum_in_fours`] as one.
#[inline(always)]
pub fn reduce_fours(s: [f64; 4]) -> f64 {
    (s[0] + s[2]) + (s[1] + s[3])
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
/// becomes L with `a = L L^T`, and `inv_diag[j]` (`inv_diag` at least `l` long) the
/// reciprocal `1 / L_jj` of its diagonal, which the triangular solves multiply by (no
/// division on their chain from one unknown to the next); entries above the diagonal are
/// left untouched. Costs about `l^3 / 3` flops. Returns `false`, `a` and `inv_diag` partly
/// overwritten, at a pivot that is not a finite number above 0 (`a` not numerically
/// positive definite).
pub fn cholesky_leading(a: &mut DMatrix<f64>, l: usize, inv_diag: &mut [f64]) -> bool {
    let lda = a.nrows();
    assert!(l <= lda && l <= a.ncols(), "cholesky_leading: block larger than the matrix");
    assert!(inv_diag.len() >= l, "cholesky_leading: inv_diag shorter than the block");
    cholesky_columns(a.as_mut_slice(), lda, l, inv_diag)
}

/// [`cholesky_leading`] on column-major storage with leading dimension `lda` (entry
/// `(i, j)` at `a[j * lda + i]`): the one Cholesky factorisation of handforce.
///
/// Every entry receives its updates in the order of the pivots,
/// `a_ij - l_i0 l_j0 - l_i1 l_j1 - ...`, unfused, then is scaled by `1 / L_jj`; two loops do
/// that, with the same result to the bit:
/// - below [`RIGHT_LOOKING_FROM`] columns, the dot-product (left-looking) loop: column j is
///   computed from the finished columns before it, each entry one scalar chain of j updates
///   (up to [`UNROLLED_UP_TO`] columns without padding, as straight-line code:
///   `cholesky_unrolled`);
/// - from there on, the right-looking loop ([`cholesky_right_looking`]): once four columns
///   are factored, their outer products are subtracted from the whole trailing lower
///   triangle in one pass, two contiguous columns at a time, in vector operations (with
///   AVX2 where the CPU has it). Its chains are short, but its loop overhead is what the
///   small factors cannot carry (up to e = 16 the straight-line code is faster).
pub fn cholesky_columns(a: &mut [f64], lda: usize, l: usize, inv_diag: &mut [f64]) -> bool {
    assert!(l <= lda && a.len() >= l * lda, "cholesky_columns: block larger than the storage");
    assert!(inv_diag.len() >= l, "cholesky_columns: inv_diag shorter than the block");
    if l <= UNROLLED_UP_TO && lda == l {
        #[cfg(target_arch = "x86_64")]
        {
            if avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                return unsafe { cholesky_unrolled_avx2(a, l, inv_diag) };
            }
        }
        return cholesky_unrolled(a, l, inv_diag);
    }
    if l < RIGHT_LOOKING_FROM {
        return cholesky_left_looking(a, lda, l, inv_diag);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { cholesky_avx2(a, lda, l, inv_diag) };
        }
    }
    cholesky_right_looking(a, lda, l, inv_diag)
}

/// The size from which [`cholesky_columns`] runs the right-looking loop: the crossover of
/// the two loops' times on this project's machine (`cargo bench --bench kernels`; the
/// README gives them).
pub const RIGHT_LOOKING_FROM: usize = 17;

/// The largest square factor [`cholesky_columns`] runs as straight-line code
/// (`cholesky_unrolled`).
pub const UNROLLED_UP_TO: usize = 16;

/// The dot-product loop of [`cholesky_columns`] on an `l x l` matrix stored without padding
/// (`lda = l`), `l <= UNROLLED_UP_TO`, with every size a compile-time constant so that every
/// loop unrolls: the same operations in the same order as [`cholesky_left_looking`], without
/// its loop control, which at these sizes took more time than the chain from one pivot to
/// the next. Any other `l` runs the loop.
#[inline(always)]
fn cholesky_unrolled(a: &mut [f64], l: usize, inv_diag: &mut [f64]) -> bool {
    macro_rules! columns {
        ($n:literal; $($j:literal)*) => { true $(&& unrolled_column::<$n, $j>(a, inv_diag))* };
    }
    match l {
        1 => columns!(1; 0),
        2 => columns!(2; 0 1),
        3 => columns!(3; 0 1 2),
        4 => columns!(4; 0 1 2 3),
        5 => columns!(5; 0 1 2 3 4),
        6 => columns!(6; 0 1 2 3 4 5),
        7 => columns!(7; 0 1 2 3 4 5 6),
        8 => columns!(8; 0 1 2 3 4 5 6 7),
        9 => columns!(9; 0 1 2 3 4 5 6 7 8),
        10 => columns!(10; 0 1 2 3 4 5 6 7 8 9),
        11 => columns!(11; 0 1 2 3 4 5 6 7 8 9 10),
        12 => columns!(12; 0 1 2 3 4 5 6 7 8 9 10 11),
        13 => columns!(13; 0 1 2 3 4 5 6 7 8 9 10 11 12),
        14 => columns!(14; 0 1 2 3 4 5 6 7 8 9 10 11 12 13),
        15 => columns!(15; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14),
        16 => columns!(16; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15),
        _ => cholesky_left_looking(a, l, l, inv_diag),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn cholesky_unrolled_avx2(a: &mut [f64], l: usize, inv_diag: &mut [f64]) -> bool {
    cholesky_unrolled(a, l, inv_diag)
}

/// Column `J` of [`cholesky_left_looking`] on an `N x N` matrix, `N` and `J` constants.
#[inline(always)]
fn unrolled_column<const N: usize, const J: usize>(a: &mut [f64], inv_diag: &mut [f64]) -> bool {
    left_column(&mut a[..N * N], N, N, J, &mut inv_diag[..N])
}

/// The dot-product loop of [`cholesky_columns`] (left-looking).
fn cholesky_left_looking(a: &mut [f64], lda: usize, l: usize, inv_diag: &mut [f64]) -> bool {
    (0..l).all(|j| left_column(a, lda, l, j, inv_diag))
}

/// Column j of the dot-product loop: its pivot from the finished columns before it, then
/// its entries below the pivot; `false` at a pivot that is not a finite number above 0.
#[inline(always)]
fn left_column(a: &mut [f64], lda: usize, l: usize, j: usize, inv_diag: &mut [f64]) -> bool {
    let mut d = a[j * lda + j];
    for k in 0..j {
        d -= a[k * lda + j] * a[k * lda + j];
    }
    if !(d > 0.0 && d.is_finite()) {
        return false;
    }
    let r = d.sqrt();
    a[j * lda + j] = r;
    let inv = 1.0 / r;
    inv_diag[j] = inv;
    for i in j + 1..l {
        let mut s = a[j * lda + i];
        for k in 0..j {
            s -= a[k * lda + i] * a[k * lda + j];
        }
        a[j * lda + i] = s * inv;
    }
    true
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn cholesky_avx2(a: &mut [f64], lda: usize, l: usize, inv_diag: &mut [f64]) -> bool {
    cholesky_right_looking(a, lda, l, inv_diag)
}

/// The right-looking loop of [`cholesky_columns`], for any size (the caller picks it from
/// [`RIGHT_LOOKING_FROM`] on), four pivots at a time: the panel's columns are factored
/// first (each scaled column's outer product subtracted from the panel columns after it),
/// then the panel's outer products are subtracted from each trailing entry in one pass, in
/// the order of its pivots. Every entry gets the same updates in the same order as one pivot
/// at a time, with a quarter of the loads and stores of the trailing triangle.
#[inline(always)]
pub fn cholesky_right_looking(a: &mut [f64], lda: usize, l: usize, inv_diag: &mut [f64]) -> bool {
    let mut j0 = 0;
    while j0 < l {
        let w = PANEL.min(l - j0);
        let (done, rest) = a.split_at_mut((j0 + w) * lda);
        // the panel: columns j0 .. j0 + w, one pivot at a time
        for j in j0..j0 + w {
            let d = done[j * lda + j];
            if !(d > 0.0 && d.is_finite()) {
                return false;
            }
            let r = d.sqrt();
            let inv = 1.0 / r;
            inv_diag[j] = inv;
            let (left, right) = done.split_at_mut((j + 1) * lda);
            left[j * lda + j] = r;
            let col = &mut left[j * lda + j + 1..j * lda + l];
            for v in col.iter_mut() {
                *v *= inv;
            }
            // the panel columns k > j, rows k .. l: a_ik -= l_ij l_kj
            for (k, dst) in right.chunks_exact_mut(lda).take(j0 + w - j - 1).enumerate() {
                trailing_update::<1>(&mut dst[j + 1 + k..l], [&col[k..]]);
            }
        }
        // the trailing columns k >= j0 + w, rows k .. l: the panel's updates in pivot order,
        // two columns at a time (each row of the panel loaded once for both)
        let panel = &done[j0 * lda..];
        let column = |q: usize, k: usize| &panel[q * lda + k..q * lda + l];
        let mut k = j0 + w;
        for pair in rest[..(l - j0 - w) * lda].chunks_mut(2 * lda) {
            if w < PANEL {
                // the last panel, narrower: one pivot at a time
                for (t, dst) in pair.chunks_exact_mut(lda).enumerate() {
                    for q in 0..w {
                        trailing_update::<1>(&mut dst[k + t..l], [column(q, k + t)]);
                    }
                }
            } else if pair.len() == 2 * lda {
                let (x0, x1) = pair.split_at_mut(lda);
                trailing_pair::<PANEL>(&mut x0[k..l], &mut x1[k + 1..l], std::array::from_fn(|q| column(q, k)));
            } else {
                trailing_update::<PANEL>(&mut pair[k..l], std::array::from_fn(|q| column(q, k)));
            }
            k += 2;
        }
        j0 += w;
    }
    true
}

/// [`trailing_update`] on the trailing columns k (rows k .. l in `x0`) and k + 1 (rows
/// k + 1 .. l in `x1`) at once, with `c_q` rows k .. l: the same operations in the same
/// order for each column, every `c_q,i` loaded once for both.
#[inline(always)]
fn trailing_pair<const W: usize>(x0: &mut [f64], x1: &mut [f64], c: [&[f64]; W]) {
    let n = x1.len();
    let (head, x0) = x0.split_at_mut(1);
    let (head, x0) = (&mut head[0], &mut x0[..n]);
    let c = c.map(|c| &c[..n + 1]);
    let (l0, l1) = (c.map(|c| c[0]), c.map(|c| c[1]));
    let mut v = *head;
    for q in 0..W {
        v -= c[q][0] * l0[q];
    }
    *head = v;
    for i in 0..n {
        let (mut v0, mut v1) = (x0[i], x1[i]);
        for q in 0..W {
            let a = c[q][i + 1];
            v0 -= a * l0[q];
            v1 -= a * l1[q];
        }
        x0[i] = v0;
        x1[i] = v1;
    }
}

/// Pivots per panel of [`cholesky_right_looking`].
const PANEL: usize = 4;

/// `x_i -= c_q,i c_q,0` for q = 0 .. W in that order, each unfused, for every i: the updates
/// of one trailing column (rows k .. l in `x`) by W finished columns (the same rows in
/// `c_q`, whose first entry is row k, the factor of that column).
#[inline(always)]
fn trailing_update<const W: usize>(x: &mut [f64], c: [&[f64]; W]) {
    let n = x.len();
    let c = c.map(|c| &c[..n]);
    let lk = c.map(|c| c[0]);
    for i in 0..n {
        let mut v = x[i];
        for q in 0..W {
            v -= c[q][i] * lk[q];
        }
        x[i] = v;
    }
}

/// The square-root-free factorisation `a = U D U^T` of the symmetric positive semidefinite
/// `L x L` matrix `a` (column-major, `a.len() >= L * L`), U unit lower triangular, in each
/// lane of a [`Simd`] type (W matrices at once, each factored as it would be alone): the strict
/// lower triangle of `a` becomes that of U (its diagonal and upper triangle are not read
/// back) and `d[j]` the pivots. A pivot at or below `1e-13 max_i a_ii` (the rounding of an
/// exact zero) is taken as 0, with a zero column of U, so a singular `a` factors too; a pivot
/// that is not finite is NaN. A factor of `a` is then `U D^(1/2)`. `L` is at most 6 here (3
/// force and 3 moment components of one contact), a constant so that the loops unroll.
///
/// Against a Cholesky factorisation, the only operation on the path from one pivot to the
/// next is a division (`1 / d_j`, then multiplications), where Cholesky has a square root
/// and then a division: the pivots' square roots are taken afterwards, independent of each
/// other.
///
/// ```
/// use handforce_problems::problem::kernels::ldl_semidefinite;
/// use handforce_problems::problem::lanes::{Lanes, Simd};
/// // rank one: [1 2; 2 4] = [1; 2] [1 2], column-major: U = [1 0; 2 1], d = (1, 0)
/// let mut a = [1.0, 2.0, 2.0, 4.0].map(Lanes::splat);
/// let mut d = [Lanes::splat(0.0); 2];
/// ldl_semidefinite::<_, 2>(&mut a, &mut d);
/// assert_eq!((a[1].lane(0), d[0].lane(0), d[1].lane(0)), (2.0, 1.0, 0.0));
/// ```
#[inline(always)]
pub fn ldl_semidefinite<S: Simd, const L: usize>(a: &mut [S], d: &mut [S]) {
    let (a, d) = (&mut a[..L * L], &mut d[..L]);
    let zero = S::splat(0.0);
    let tol = S::splat(1e-13) * (0..L).fold(zero, |m, i| m.max(a[i * L + i].abs()));
    // (every loop runs over 0..L, the triangle chosen by conditions on constants, so that
    // the compiler unrolls them all: with triangular bounds it kept the factor in memory)
    for j in 0..L {
        // the Schur complement's column j (right-looking: the earlier pivots are subtracted)
        let dj = a[j * L + j];
        let finite = dj.finite();
        let ok = S::and(dj.gt(tol), finite);
        d[j] = S::select(ok, dj, S::select(finite, zero, S::splat(f64::NAN)));
        let inv = S::splat(1.0) / dj;
        for k in 0..L {
            if k > j {
                // a[k][j] unscaled times U[k][j]: the update of column k
                let ukj = a[j * L + k] * inv;
                for i in 0..L {
                    if i >= k {
                        a[k * L + i] = S::select(ok, a[k * L + i] - a[j * L + i] * ukj, a[k * L + i]);
                    }
                }
            }
        }
        for i in 0..L {
            if i > j {
                a[j * L + i] = S::select(ok, a[j * L + i] * inv, zero);
            }
        }
    }
}

/// Solve `L z = b` in place (`x` holds b on entry), L the lower triangle of `l` and
/// `inv_diag` the reciprocals of its diagonal (both from [`cholesky_leading`]; the strict
/// upper triangle and the diagonal itself are not read): then `|z|^2 = b^T (L L^T)^-1 b`.
/// Costs `e^2` flops.
///
/// Each unknown is `(b_i - l_i0 z_0 - l_i1 z_1 - ...) / L_ii` in that order, unfused, by one
/// of two loops with the same result to the bit: below [`FORWARD_COLUMNS_FROM`] unknowns by
/// rows (one scalar chain per unknown, the chains of consecutive unknowns overlapping; up to
/// [`UNROLLED_UP_TO`] unknowns as straight-line code, like the Cholesky factor), from it by
/// columns (once `z_k` is known it is subtracted from every later unknown at once, in vector
/// operations, with AVX2 where the CPU has it).
pub fn forward_solve_in_place(l: &DMatrix<f64>, inv_diag: &[f64], x: &mut DVector<f64>) {
    let n = l.nrows();
    assert!(l.ncols() == n && x.len() == n && inv_diag.len() >= n, "forward_solve_in_place: sizes differ");
    if n >= FORWARD_COLUMNS_FROM {
        #[cfg(target_arch = "x86_64")]
        {
            if avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                unsafe { forward_columns_avx2(l.as_slice(), inv_diag, x.as_mut_slice()) };
                return;
            }
        }
        forward_columns(l.as_slice(), inv_diag, x.as_mut_slice());
        return;
    }
    if n <= UNROLLED_UP_TO {
        solve_small::<false>(l.as_slice(), inv_diag, x.as_mut_slice());
        return;
    }
    forward_rows(l.as_slice(), n, inv_diag, x.as_mut_slice());
}

/// The row loop of [`forward_solve_in_place`] on the `n x n` column-major `l`.
#[inline(always)]
fn forward_rows(l: &[f64], n: usize, inv_diag: &[f64], x: &mut [f64]) {
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
}

/// The row loop of [`backward_solve_in_place`] on the `n x n` column-major `l`.
#[inline(always)]
fn backward_rows(l: &[f64], n: usize, inv_diag: &[f64], x: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in (i + 1..n).rev() {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
}

/// [`forward_rows`] (or with `BACK`, [`backward_rows`]) with the size a compile-time
/// constant up to [`UNROLLED_UP_TO`], so that every loop unrolls into straight-line code
/// (the same operations in the same order: the same bits): at these sizes the loop control
/// of the short inner loops took more time than the chain from one unknown to the next.
#[inline(always)]
fn solve_unrolled<const BACK: bool>(l: &[f64], inv_diag: &[f64], x: &mut [f64]) {
    macro_rules! sizes {
        ($($n:literal)*) => {
            match x.len() {
                $($n => {
                    let (l, inv, x) = (&l[..$n * $n], &inv_diag[..$n], &mut x[..$n]);
                    if BACK { backward_rows(l, $n, inv, x) } else { forward_rows(l, $n, inv, x) }
                })*
                n => if BACK { backward_rows(l, n, inv_diag, x) } else { forward_rows(l, n, inv_diag, x) },
            }
        };
    }
    sizes!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

/// [`solve_unrolled`] with AVX2 where the CPU has it (run-time detection).
fn solve_small<const BACK: bool>(l: &[f64], inv_diag: &[f64], x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { solve_unrolled_avx2::<BACK>(l, inv_diag, x) };
            return;
        }
    }
    solve_unrolled::<BACK>(l, inv_diag, x);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn solve_unrolled_avx2<const BACK: bool>(l: &[f64], inv_diag: &[f64], x: &mut [f64]) {
    solve_unrolled::<BACK>(l, inv_diag, x)
}

/// The size from which [`forward_solve_in_place`] runs by columns: the crossover of the two
/// loops' times on this project's machine, as for [`RIGHT_LOOKING_FROM`].
pub const FORWARD_COLUMNS_FROM: usize = 32;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn forward_columns_avx2(l: &[f64], inv_diag: &[f64], x: &mut [f64]) {
    forward_columns(l, inv_diag, x)
}

/// The column loop of [`forward_solve_in_place`] (`l` column-major, `x.len()` square).
#[inline(always)]
fn forward_columns(l: &[f64], inv_diag: &[f64], x: &mut [f64]) {
    let n = x.len();
    for (k, col) in l.chunks_exact(n.max(1)).take(n).enumerate() {
        let (done, rest) = x.split_at_mut(k + 1);
        let zk = done[k] * inv_diag[k];
        done[k] = zk;
        for (xi, &lik) in rest.iter_mut().zip(&col[k + 1..]) {
            *xi -= lik * zk;
        }
    }
}

/// Solve `L^T x = z` in place (`x` holds z on entry), L and `inv_diag` as in
/// [`forward_solve_in_place`]. Costs `e^2` flops.
///
/// Each unknown is `(z_i - l_(n-1)i x_(n-1) - ... - l_(i+1)i x_(i+1)) / L_ii`, the terms from
/// the last unknown back: the one just found comes last, so the others' terms can be
/// subtracted while it is being computed (in the other order every unknown would wait for
/// the one before it to start its chain). Up to [`UNROLLED_UP_TO`] unknowns as straight-line
/// code.
pub fn backward_solve_in_place(l: &DMatrix<f64>, inv_diag: &[f64], x: &mut DVector<f64>) {
    let n = l.nrows();
    assert!(l.ncols() == n && x.len() == n && inv_diag.len() >= n, "backward_solve_in_place: sizes differ");
    if n <= UNROLLED_UP_TO {
        solve_small::<true>(l.as_slice(), inv_diag, x.as_mut_slice());
        return;
    }
    backward_rows(l.as_slice(), n, inv_diag, x.as_mut_slice());
}

/// Solve `L L^T x = b` in place (`x` holds b on entry), L and `inv_diag` as in
/// [`forward_solve_in_place`]: [`forward_solve_in_place`], then
/// [`backward_solve_in_place`]. Costs `2 e^2` flops.
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, inv_diag: &[f64], x: &mut DVector<f64>) {
    forward_solve_in_place(l, inv_diag, x);
    backward_solve_in_place(l, inv_diag, x);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::lanes::{Lanes, Simd};

    #[test]
    fn syrk_matches_the_product_at_odd_and_even_sizes() {
        for (n, e) in [(1, 1), (3, 2), (7, 5), (13, 6), (72, 15), (75, 15), (9, 16), (10, 17), (40, 33), (5, 64)] {
            let b = DMatrix::from_fn(n, e, |i, j| ((i * 13 + j * 7) % 17) as f64 / 17.0 - 0.45);
            let full = b.transpose() * &b;
            let stride = padded(e) + 4 * (n % 2);
            let mut rows = vec![f64::NAN; n * stride];
            for k in 0..n {
                for i in 0..e {
                    rows[k * stride + i] = b[(k, i)];
                }
            }
            let mut h = DMatrix::from_element(e, e, 7.0);
            syrk_lower(&rows, stride, &mut h);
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

    /// Four columns at a time or one: every dot product is summed in the documented order, to
    /// the bit, and is the dot product; no input is left unread, none past the rows read.
    #[test]
    fn column_dot_products_in_their_documented_order() {
        for (n, cols) in [(0, 3), (1, 1), (3, 2), (4, 5), (7, 4), (9, 9), (75, 15)] {
            let stride = padded(n).max(1);
            let mut a = vec![f64::NAN; stride * cols];
            for j in 0..cols {
                for i in 0..n {
                    a[j * stride + i] = ((i * 7 + j * 13) % 11) as f64 / 3.0 - 1.7;
                }
            }
            let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut out = vec![7.0; cols];
            dot_columns_body::<Lanes>(&a, stride, &v, &mut out);
            for j in 0..cols {
                let col = &a[j * stride..j * stride + n];
                let mut s = [0.0f64; 4];
                for k in 0..n / 4 * 4 {
                    s[k % 4] += col[k] * v[k];
                }
                let mut t = (s[0] + s[2]) + (s[1] + s[3]);
                for k in n / 4 * 4..n {
                    t += col[k] * v[k];
                }
                assert_eq!(out[j].to_bits(), t.to_bits(), "({n}, {cols}) column {j}");
                let plain: f64 = col.iter().zip(&v).map(|(x, y)| x * y).sum();
                assert!((out[j] - plain).abs() <= 1e-12 * (1.0 + plain.abs()), "({n}, {cols}) column {j}");
            }
        }
    }

    /// The right-looking factor (alone, and through the dispatch with AVX2) is the
    /// dot-product loop's to the bit (each entry's updates in pivot order, unfused), in a
    /// leading block of a larger matrix too, with the upper triangle and the rest untouched,
    /// and fails at the same pivot; and it is a factor.
    #[test]
    fn cholesky_is_the_dot_product_loop_to_the_bit() {
        let square = (1..=UNROLLED_UP_TO + 2).map(|n| (n, n));
        for (n, l) in [(0, 0), (5, 3), (17, 16), (33, 33), (64, 64), (70, 66)].into_iter().chain(square) {
            let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.4 + (i as f64).sin() / 9.0);
            for shift in [0.1, -0.2] {
                // shift -0.2 makes some blocks indefinite: both must stop at the same pivot
                let m = &b * b.transpose() + DMatrix::identity(n, n) * shift;
                let (mut x, mut y, mut z) = (m.clone(), m.clone(), m.clone());
                let (mut ix, mut iy, mut iz) = (vec![0.0; l], vec![0.0; l], vec![0.0; l]);
                let ok = cholesky_right_looking(x.as_mut_slice(), n, l, &mut ix);
                assert_eq!(ok, cholesky_left_looking(y.as_mut_slice(), n, l, &mut iy), "({n}, {l}, {shift})");
                assert_eq!(ok, cholesky_columns(z.as_mut_slice(), n, l, &mut iz), "({n}, {l}, {shift})");
                if ok {
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(x.as_slice()), bits(y.as_slice()), "({n}, {l}, {shift})");
                    assert_eq!(bits(z.as_slice()), bits(y.as_slice()), "({n}, {l}, {shift})");
                    assert_eq!(bits(&ix), bits(&iy), "({n}, {l}, {shift})");
                    assert_eq!(bits(&iz), bits(&iy), "({n}, {l}, {shift})");
                    // and it is a factor: L L^T is the leading block
                    let f = x.view((0, 0), (l, l)).lower_triangle();
                    let r = &f * f.transpose() - m.view((0, 0), (l, l));
                    assert!(r.amax() <= 1e-12 * (1.0 + m.amax()), "({n}, {l}, {shift})");
                    // outside the lower triangle of the block, nothing moved
                    for j in 0..n {
                        for i in 0..n {
                            if !(i >= j && j < l && i < l) {
                                assert_eq!(x[(i, j)].to_bits(), m[(i, j)].to_bits(), "({n}, {l}) entry ({i}, {j})");
                            }
                        }
                    }
                }
            }
        }
    }

    /// Every loop of the triangular solves (unrolled up to [`UNROLLED_UP_TO`], by rows, by
    /// columns from [`FORWARD_COLUMNS_FROM`]) gives each unknown in its documented order, to
    /// the bit, on either side of the sizes where the loop changes, and solves the system.
    #[test]
    fn triangular_solves_in_their_documented_order() {
        let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for n in
            [1, 2, 5, 15, UNROLLED_UP_TO, UNROLLED_UP_TO + 1, FORWARD_COLUMNS_FROM - 1, FORWARD_COLUMNS_FROM, 41, 64]
        {
            let b = DMatrix::from_fn(n, n, |i, j| ((i * 5 + j * 11) % 13) as f64 / 13.0 - 0.5);
            let m = &b * b.transpose() + DMatrix::identity(n, n);
            let mut f = m.clone();
            let mut inv = vec![0.0; n];
            assert!(cholesky_leading(&mut f, n, &mut inv));
            let rhs = DVector::from_fn(n, |i, _| (i as f64 * 0.7).cos());
            let mut z = rhs.clone();
            forward_solve_in_place(&f, &inv, &mut z);
            let mut expected = rhs.clone();
            for i in 0..n {
                let s = (0..i).fold(expected[i], |s, k| s - f[(i, k)] * expected[k]);
                expected[i] = s * inv[i];
            }
            assert_eq!(bits(&z), bits(&expected), "forward, n = {n}");
            let lower = f.lower_triangle();
            assert!((&lower * &z - &rhs).amax() <= 1e-12, "n = {n}");
            // L^T x = z, the terms from the last unknown back
            let mut x = z.clone();
            backward_solve_in_place(&f, &inv, &mut x);
            let mut expected = z.clone();
            for i in (0..n).rev() {
                let s = (i + 1..n).rev().fold(expected[i], |s, k| s - f[(k, i)] * expected[k]);
                expected[i] = s * inv[i];
            }
            assert_eq!(bits(&x), bits(&expected), "backward, n = {n}");
            assert!((lower.transpose() * &x - &z).amax() <= 1e-12, "n = {n}");
        }
    }

    #[test]
    fn semidefinite_factor_reproduces_the_matrix_in_each_lane() {
        // PD, rank-deficient (rank 2 in 4), zero, and rank one with a zero first pivot: one
        // matrix per lane, factored together
        let v = DMatrix::from_fn(4, 2, |i, j| (i as f64 + 1.0) * if j == 0 { 1.0 } else { -0.5 } + j as f64);
        let pd = DMatrix::from_fn(4, 4, |i, j| if i == j { 2.0 } else { 0.3 });
        let w = DMatrix::from_column_slice(4, 1, &[0.0, 1.0, -2.0, 0.5]);
        let mats = [pd, &v * v.transpose(), DMatrix::zeros(4, 4), &w * w.transpose()];
        let mut f: Vec<Lanes> = (0..16).map(|k| Lanes::from_fn(|l| mats[l].as_slice()[k])).collect();
        let mut d = [Lanes::splat(7.0); 4];
        ldl_semidefinite::<_, 4>(&mut f, &mut d);
        for (l, a) in mats.iter().enumerate() {
            let dl: Vec<f64> = d.iter().map(|p| p.lane(l)).collect();
            assert!(dl.iter().all(|&p| p >= 0.0), "lane {l}: {dl:?}");
            let u = DMatrix::from_fn(4, 4, |i, j| match i.cmp(&j) {
                std::cmp::Ordering::Greater => f[j * 4 + i].lane(l),
                std::cmp::Ordering::Equal => 1.0,
                std::cmp::Ordering::Less => 0.0,
            });
            let back = &u * DMatrix::from_diagonal(&DVector::from_column_slice(&dl)) * u.transpose();
            assert!((back - a).abs().max() <= 1e-12 * a.abs().max().max(1.0), "lane {l}: {a}");
        }
        // a non-finite pivot is NaN, in its lane only
        let mut a = [Lanes([f64::INFINITY, 1.0, 1.0, 1.0]), Lanes::splat(0.0), Lanes::splat(0.0), Lanes::splat(1.0)];
        let mut d = [Lanes::splat(0.0); 2];
        ldl_semidefinite::<_, 2>(&mut a, &mut d);
        assert!(d[0].lane(0).is_nan());
        assert_eq!(&d[0].to_array()[1..], &[1.0; 3]);
    }
}
