//! The one cost evaluator: `sigma`, `nu` (eqs. 25-26), `V(y)` (eq. 30), its gradient and
//! Hessian, and the assessment (objective, violation, margin) that judges every solver.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use super::barrier::Barrier;
use super::lanes::{Lanes, Simd, W};
use super::local::{
    contact_constraints, contact_group, tendon_constraints, tendon_group, Local, Out, CONTACT_ROWS, MAX_BLOCK,
};
use super::{ConstraintKind, ContactBlock, InternalForceProblem, TightLimit};

/// Scratch space for [`InternalForceProblem`] evaluations; build once, reuse for every call.
#[derive(Debug, Clone)]
pub struct CostWorkspace {
    /// The local forces of every stacked row, `x = f_p + E y` (contacts, then tendons).
    x: DVector<f64>,
    /// dV/dx per stacked row.
    gl: DVector<f64>,
    /// Every sigma (eq. 25) and nu (eq. 26) of the last
    /// [`InternalForceProblem::constraint_values`], in the order of
    /// [`InternalForceProblem::constraint_kinds`].
    sigma: Vec<f64>,
    /// The barrier terms `w phi` of every constraint at the `y` of the last evaluation (`value`,
    /// `value_grad`, `value_grad_hess`), in the same order, summed into V by
    /// [`super::kernels::sum_in_fours`].
    terms: Vec<f64>,
    /// The stacked, scaled rows `B` with `hess V = B^T B`: stacked length x e, row-major
    /// with the problem's padded row stride ([`super::kernels::padded`]).
    B: Vec<f64>,
    /// Rows of every contact block, to check that a problem fits.
    layout: Vec<usize>,
    /// The barrier that [`InternalForceProblem::value`], `value_grad` and `value_grad_hess`
    /// use through this workspace in place of the problem's, when set
    /// ([`Self::set_continuation`]).
    continuation: Option<Barrier>,
    /// The largest sigma or nu (minus the smallest margin) of the last of those passes.
    worst: f64,
}

impl CostWorkspace {
    /// Whether this scratch has the shape `problem` needs (same e, same contact blocks,
    /// same number of tendons), so that it can be reused from one control tick to the next.
    pub fn fits(&self, problem: &InternalForceProblem) -> bool {
        self.x.len() == problem.stacked_len()
            && self.sigma.len() == problem.num_constraints()
            && self.terms.len() == problem.num_constraints()
            && self.B.len() == problem.stacked_rows.len()
            && self.layout.len() == problem.blocks.len()
            && self.layout.iter().zip(problem.blocks.iter()).all(|(&l, b)| l == b.len())
    }

    /// Evaluate through this workspace with the barrier of margin `kappa` (eqs. 28-29) in
    /// place of the problem's own, or with the problem's again (`None`, or a `kappa` that is
    /// not finite and positive). A continuation for a solver's path, not another problem:
    /// with `kappa` above the problem's, V is unchanged wherever every margin exceeds
    /// `kappa` (both barriers are `1/(2 s^2)` there) and softer where it does not. The
    /// judge ([`InternalForceProblem::assess`]) never uses it.
    pub fn set_continuation(&mut self, kappa: Option<f64>) {
        self.continuation = kappa.filter(|k| k.is_finite() && *k > 0.0).map(Barrier::new);
    }

    /// The margin of the barrier set by [`Self::set_continuation`], if any.
    pub fn continuation(&self) -> Option<f64> {
        self.continuation.as_ref().map(Barrier::kappa)
    }

    /// The smallest margin (`-max(sigma, nu)`, eqs. 25-26; negative when a limit is
    /// violated) at the `y` of the last [`InternalForceProblem::value`], `value_grad` or
    /// `value_grad_hess` through this workspace; infinite before the first, or for a problem
    /// without constraints.
    pub fn last_min_margin(&self) -> f64 {
        -self.worst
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

impl InternalForceProblem {
    /// Preallocated scratch for this problem's evaluations.
    pub fn workspace(&self) -> CostWorkspace {
        let n = self.stacked_len();
        CostWorkspace {
            x: DVector::zeros(n),
            gl: DVector::zeros(n),
            sigma: vec![0.0; self.num_constraints()],
            terms: vec![0.0; self.num_constraints()],
            B: vec![0.0; self.stacked_rows.len()],
            layout: self.blocks.iter().map(ContactBlock::len).collect(),
            continuation: None,
            worst: f64::NEG_INFINITY,
        }
    }

    /// Fill the local forces of every stacked row, `x = f_p + E y` (one product,
    /// [`kernels::add_columns`](super::kernels::add_columns); inlined, so that it is compiled
    /// with the caller's instructions).
    #[inline(always)]
    fn gather(&self, y: &DVector<f64>, ws: &mut CostWorkspace) {
        let x = ws.x.as_mut_slice();
        x.copy_from_slice(self.stacked_fp.as_slice());
        let stride = super::kernels::padded(x.len());
        if stride > 0 {
            super::kernels::add_columns_body(&self.stacked_E, stride, y.as_slice().iter().copied(), x);
        }
    }

    /// `g = E^T grad_x V` over the stacked rows (`ws.gl`): a dot product per column of E,
    /// four partial sums each, four columns at a time
    /// ([`kernels::dot_columns_body`](super::kernels::dot_columns_body); inlined like
    /// [`Self::gather`]).
    #[inline(always)]
    fn scatter_gradient<S: Simd>(&self, ws: &CostWorkspace, g: &mut DVector<f64>) {
        let gl = ws.gl.as_slice();
        let stride = super::kernels::padded(gl.len()).max(1);
        super::kernels::dot_columns_body::<S>(&self.stacked_E, stride, gl, g.as_mut_slice());
    }

    /// One pass over the constraints at `y` (after [`Self::gather`]), W contacts or tendons
    /// at a time in the lanes of `S` (the groups of [`local`](super::local)): every sigma
    /// (eq. 25) and nu (eq. 26) into `ws.sigma`, or with `TERMS` their barrier terms into
    /// `ws.terms` (summed by the caller, [`kernels::sum_in_fours`](super::kernels::sum_in_fours)); the largest of them into `ws.worst`.
    #[inline(always)]
    fn constraint_pass<S: Simd, const TERMS: bool>(&self, y: &DVector<f64>, ws: &mut CostWorkspace) {
        self.gather(y, ws);
        let at = self.local(ws.x.as_slice(), ws.continuation);
        let out = if TERMS { ws.terms.as_mut_slice() } else { ws.sigma.as_mut_slice() };
        let mut worst = S::splat(f64::NEG_INFINITY);
        for group in &self.contact_groups {
            worst = worst.max(contact_constraints::<S, TERMS>(group, &at, out));
        }
        for group in &self.tendon_groups {
            worst = worst.max(tendon_constraints::<S, TERMS>(group, &at, out));
        }
        ws.worst = worst.max_lane();
    }

    /// What every group of a pass over the local forces `x` reads, with the barrier of
    /// `continuation` when set ([`CostWorkspace::set_continuation`]).
    #[inline(always)]
    fn local<'a>(&'a self, x: &'a [f64], continuation: Option<Barrier>) -> Local<'a> {
        Local {
            eps2: self.data.norm_smoothing * self.data.norm_smoothing,
            phi: continuation.unwrap_or(self.barrier),
            stride: super::kernels::padded(self.dim()),
            x,
            rows: &self.stacked_rows,
            tendon_offset: self.tendon_offset,
            tendon_terms: CONTACT_ROWS * self.blocks.len(),
        }
    }

    /// Every sigma (eq. 25) and nu (eq. 26) at `y`, in the order of [`Self::constraint_kinds`].
    pub fn constraint_values(&self, y: &DVector<f64>, ws: &mut CostWorkspace, out: &mut [f64]) {
        assert_eq!(out.len(), self.num_constraints(), "constraint_values: output length");
        #[cfg(target_arch = "x86_64")]
        {
            if super::kernels::avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                unsafe { self.constraint_values_avx2(y, ws) };
                out.copy_from_slice(&ws.sigma);
                return;
            }
        }
        self.constraint_pass::<Lanes, false>(y, ws);
        out.copy_from_slice(&ws.sigma);
    }

    /// The pass of [`Self::constraint_values`] compiled with AVX2, in AVX lanes (the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn constraint_values_avx2(&self, y: &DVector<f64>, ws: &mut CostWorkspace) {
        self.constraint_pass::<super::lanes::Avx, false>(y, ws);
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

    /// V(y), eq. (30) (with the barrier of [`CostWorkspace::set_continuation`] when set).
    pub fn value(&self, y: &DVector<f64>, ws: &mut CostWorkspace) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if super::kernels::avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                return unsafe { self.value_avx2(y, ws) };
            }
        }
        self.value_pass::<Lanes>(y, ws)
    }

    /// [`Self::value_pass`] compiled with AVX2, its terms in AVX lanes (no multiply-add is
    /// fused: the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn value_avx2(&self, y: &DVector<f64>, ws: &mut CostWorkspace) -> f64 {
        self.value_pass::<super::lanes::Avx>(y, ws)
    }

    /// The body of [`Self::value`].
    #[inline(always)]
    fn value_pass<S: Simd>(&self, y: &DVector<f64>, ws: &mut CostWorkspace) -> f64 {
        self.constraint_pass::<S, true>(y, ws);
        super::kernels::sum_in_fours(&ws.terms)
    }

    /// V from the constraint values `sigma` of some y (from [`Self::constraint_values`], in
    /// its order): what [`Self::value`] returns at that y, to the bit, without the product
    /// `E y`; with the barrier of [`CostWorkspace::set_continuation`] when set, and the
    /// smallest margin kept for [`CostWorkspace::last_min_margin`]. For a solver that weighs
    /// the same points under two barriers.
    ///
    /// # Panics
    /// When `sigma` is not [`Self::num_constraints`] long.
    pub fn value_at_constraints(&self, sigma: &[f64], ws: &mut CostWorkspace) -> f64 {
        assert_eq!(sigma.len(), self.num_constraints(), "value_at_constraints: input length");
        let phi = ws.continuation.unwrap_or(self.barrier);
        #[cfg(target_arch = "x86_64")]
        let (v, worst) = if super::kernels::avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { self.barrier_sum_avx2(sigma, phi) }
        } else {
            self.barrier_sum::<Lanes>(sigma, phi)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (v, worst) = self.barrier_sum::<Lanes>(sigma, phi);
        ws.worst = worst;
        v
    }

    /// [`Self::barrier_sum`] compiled with AVX2, in AVX lanes (the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn barrier_sum_avx2(&self, sigma: &[f64], phi: Barrier) -> (f64, f64) {
        self.barrier_sum::<super::lanes::Avx>(sigma, phi)
    }

    /// `(sum_i w_i phi(sigma_i), max_i sigma_i)` over every constraint (eq. 30): the terms W
    /// at a time in the lanes of `S` (the last few one by one), summed in the order of
    /// [`kernels::sum_in_fours`](super::kernels::sum_in_fours), as every evaluation sums them.
    /// (`sigma` is read four at a time: it must not have been written just before, value by
    /// value, or each load waits for the stores.)
    #[inline(always)]
    fn barrier_sum<S: Simd>(&self, sigma: &[f64], phi: Barrier) -> (f64, f64) {
        let full = sigma.len() / W * W;
        let weights = &self.constraint_weights;
        // the terms' four partial sums are the lanes (W = 4), as in sum_in_fours
        let mut sums = S::splat(0.0);
        let mut lanes = S::splat(f64::NEG_INFINITY);
        for (s, w) in sigma[..full].chunks_exact(W).zip(weights[..full].chunks_exact(W)) {
            let s = S::from_fn(|l| s[l]);
            lanes = lanes.max(s);
            sums = sums + S::from_fn(|l| w[l]) * phi.value_lanes(s);
        }
        let mut v = super::kernels::reduce_fours(sums.to_array());
        let mut worst = lanes.max_lane();
        for (s, w) in sigma[full..].iter().zip(&weights[full..]) {
            worst = worst.max(*s);
            v += w * phi.value(*s);
        }
        (v, worst)
    }

    /// V(y) with its gradient `g` (length e), written in place: [`Self::value_grad_hess`]
    /// without the Hessian (no local Hessians, no `B`, no syrk), about `4 n e` flops plus
    /// O(n) scalar work. Allocates nothing.
    pub fn value_grad(&self, y: &DVector<f64>, ws: &mut CostWorkspace, g: &mut DVector<f64>) -> f64 {
        self.local_derivatives::<false>(y, ws, g)
    }

    /// V(y) with its gradient `g` (length e) and Hessian `H` (e x e), written in place (with
    /// the barrier of [`CostWorkspace::set_continuation`] when set, as every evaluation).
    ///
    /// With `x_c = f_p,c + E_c y` the rows of one contact, `grad V = sum_c E_c^T grad_x V_c`
    /// and `hess V = sum_c E_c^T hess_x V_c E_c`, where for each row of Table I
    /// `hess_x phi(sigma) = phi'' grad sigma grad sigma^T + phi' hess sigma` and
    /// `hess ||x||_eps = (I - x x^T / ||x||_eps^2) / ||x||_eps`; a tendon adds
    /// `phi'' rho^2 E_h^T E_h` (Table II).
    ///
    /// Assembled as one rank-k update (BLAS `syrk`): every local Hessian is positive
    /// semidefinite (phi is convex and increasing, every sigma convex in x), so it factors as
    /// `hess_x V_c = U_c D_c U_c^T` (U unit lower triangular, D >= 0 diagonal:
    /// [`kernels::ldl_semidefinite`](super::kernels::ldl_semidefinite)); the rows `B_c =
    /// D_c^(1/2) U_c^T E_c` (and `sqrt(phi'' rho^2) E_h` for a tendon) are stacked into B and
    /// `hess V = B^T B` is one product ([`kernels::syrk_lower`](super::kernels::syrk_lower)). Likewise `x = f_p + E y` and
    /// `grad V = E^T grad_x V` are one product each over the stacked rows. With n =
    /// [`Self::stacked_len`] rows, l_c the rows of contact c and e = [`Self::dim`], a call
    /// costs about `n e (e + 1) + 4 n e + sum_c l_c (l_c + 1) e` flops
    /// (syrk, the two products, `U_c^T E_c`) plus O(n) scalar work. Allocates nothing.
    pub fn value_grad_hess(
        &self,
        y: &DVector<f64>,
        ws: &mut CostWorkspace,
        g: &mut DVector<f64>,
        H: &mut DMatrix<f64>,
    ) -> f64 {
        let v = self.local_derivatives::<true>(y, ws, g);
        super::kernels::syrk_lower(&ws.B, super::kernels::padded(self.dim()), H);
        super::kernels::mirror_lower(H);
        v
    }

    /// The local pass shared by [`Self::value_grad`] and [`Self::value_grad_hess`]: gathers
    /// `x = f_p + E y`, returns V and writes `grad_x V` of every stacked row into `ws.gl`;
    /// with `HESS`, also the scaled rows `B` (`hess V = B^T B`). The contacts and tendons go
    /// through the lanes of [`local`](super::local), W of one shape at a time, each contact
    /// group compiled for its number of rows.
    fn local_derivatives<const HESS: bool>(
        &self,
        y: &DVector<f64>,
        ws: &mut CostWorkspace,
        g: &mut DVector<f64>,
    ) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if super::kernels::avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                return unsafe { self.local_derivatives_avx2::<HESS>(y, ws, g) };
            }
        }
        self.local_pass::<HESS, Lanes>(y, ws, g)
    }

    /// [`Self::local_pass`] compiled with AVX2 (the same operations in the same order: no
    /// multiply-add is fused, so the results are the same bits as without).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn local_derivatives_avx2<const HESS: bool>(
        &self,
        y: &DVector<f64>,
        ws: &mut CostWorkspace,
        g: &mut DVector<f64>,
    ) -> f64 {
        self.local_pass::<HESS, super::lanes::Avx>(y, ws, g)
    }

    /// The body of [`Self::local_derivatives`].
    #[inline(always)]
    fn local_pass<const HESS: bool, S: Simd>(
        &self,
        y: &DVector<f64>,
        ws: &mut CostWorkspace,
        g: &mut DVector<f64>,
    ) -> f64 {
        self.gather(y, ws);
        let at = self.local(ws.x.as_slice(), ws.continuation);
        let mut out = Out { gl: ws.gl.as_mut_slice(), terms: &mut ws.terms, B: &mut ws.B };
        let mut worst = S::splat(f64::NEG_INFINITY);
        for group in &self.contact_groups {
            let w = match group.len() {
                1 => contact_group::<S, 1, HESS>(group, &at, &mut out),
                2 => contact_group::<S, 2, HESS>(group, &at, &mut out),
                3 => contact_group::<S, 3, HESS>(group, &at, &mut out),
                4 => contact_group::<S, 4, HESS>(group, &at, &mut out),
                5 => contact_group::<S, 5, HESS>(group, &at, &mut out),
                _ => contact_group::<S, MAX_BLOCK, HESS>(group, &at, &mut out),
            };
            worst = worst.max(w);
        }
        for group in &self.tendon_groups {
            worst = worst.max(tendon_group::<S, HESS>(group, &at, &mut out));
        }
        ws.worst = worst.max_lane();
        let v = super::kernels::sum_in_fours(&ws.terms);
        self.scatter_gradient::<S>(ws, g);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::synthetic::{synthetic_problem, SyntheticShape};

    /// The local pass gives the same bits through both implementations of the lanes (the
    /// array every CPU runs and the AVX vector): V, g and H, V and g, V alone, the constraint
    /// values and V from them, on the
    /// built-in sets and on synthetic problems of every block shape (point, soft-finger and
    /// line contacts, groups of one to six), at points inside the limits and outside them.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn array_and_avx_lanes_give_the_same_bits() {
        if !super::super::kernels::avx2_fma() {
            return;
        }
        let mut problems: Vec<InternalForceProblem> = (crate::sets::SPHERE3.load)().unwrap();
        problems.truncate(20);
        problems.extend((crate::sets::FINGER.load)().unwrap().into_iter().take(20));
        for (seed, contacts, moments, tendons) in [(1, 1, 0, 1), (2, 5, 1, 3), (3, 6, 2, 9), (4, 9, 3, 4), (5, 3, 2, 0)]
        {
            let shape = SyntheticShape { contacts, moments, tendons, free: 7, norm_smoothing: 1e-3 };
            problems.push(synthetic_problem(seed, shape));
        }
        let mut checked = 0;
        for p in &problems {
            let e = p.dim();
            let centre = p.centre_start();
            for y in [centre.clone(), &centre * 0.5, DVector::from_fn(e, |i, _| 3.0 * (i as f64 - 1.5))] {
                let (mut ws_a, mut ws_b) = (p.workspace(), p.workspace());
                let (mut g_a, mut g_b) = (DVector::zeros(e), DVector::zeros(e));
                // SAFETY: the CPU has AVX2 and FMA.
                let v_a = unsafe { p.local_derivatives_avx2::<true>(&y, &mut ws_a, &mut g_a) };
                let v_b = p.local_pass::<true, Lanes>(&y, &mut ws_b, &mut g_b);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(v_a.to_bits(), v_b.to_bits(), "{}: V", p.name());
                assert_eq!(bits(g_a.as_slice()), bits(g_b.as_slice()), "{}: g", p.name());
                assert_eq!(bits(&ws_a.B), bits(&ws_b.B), "{}: B", p.name());
                assert_eq!(ws_a.worst.to_bits(), ws_b.worst.to_bits(), "{}: margin", p.name());
                // SAFETY: as above.
                let v_a = unsafe { p.local_derivatives_avx2::<false>(&y, &mut ws_a, &mut g_a) };
                let v_b = p.local_pass::<false, Lanes>(&y, &mut ws_b, &mut g_b);
                assert_eq!(v_a.to_bits(), v_b.to_bits(), "{}: V without H", p.name());
                assert_eq!(bits(g_a.as_slice()), bits(g_b.as_slice()), "{}: g without H", p.name());
                // SAFETY: as above.
                let v_a = unsafe { p.value_avx2(&y, &mut ws_a) };
                let v_b = p.value_pass::<Lanes>(&y, &mut ws_b);
                assert_eq!(v_a.to_bits(), v_b.to_bits(), "{}: V alone", p.name());
                assert_eq!(bits(&ws_a.terms), bits(&ws_b.terms), "{}: the barrier terms", p.name());
                // SAFETY: as above.
                unsafe { p.constraint_values_avx2(&y, &mut ws_a) };
                p.constraint_pass::<Lanes, false>(&y, &mut ws_b);
                assert_eq!(bits(&ws_a.sigma), bits(&ws_b.sigma), "{}: sigma and nu", p.name());
                let phi = p.barrier;
                // SAFETY: as above.
                let (sum_a, worst_a) = unsafe { p.barrier_sum_avx2(&ws_a.sigma, phi) };
                let (sum_b, worst_b) = p.barrier_sum::<Lanes>(&ws_b.sigma, phi);
                assert_eq!((sum_a.to_bits(), worst_a.to_bits()), (sum_b.to_bits(), worst_b.to_bits()), "{}", p.name());
                // and V from the constraint values is V, to the bit
                assert_eq!(sum_a.to_bits(), v_a.to_bits(), "{}: V from sigma", p.name());
                checked += 1;
            }
        }
        assert!(checked >= 100, "{checked} points");
    }
}
