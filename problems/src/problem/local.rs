//! The local pass of the evaluator ([`InternalForceProblem::value_grad`] and
//! [`InternalForceProblem::value_grad_hess`]), W contacts or W tendons at a time: for each
//! row of Tables I and II its barrier term `w phi(sigma)`, the gradient `grad_x V` of every
//! stacked row and, for the Hessian, the scaled rows `B` with `hess V = B^T B`.
//!
//! The contacts of one shape (the same force and moment components, the normal at the same
//! place) are grouped [`W`] to a group at build time ([`group_contacts`]), the tendons
//! likewise ([`group_tendons`]), and a group is evaluated in the lanes of a [`Simd`] type: lane l
//! does, operation for operation, what one contact alone would, so the results are the
//! bits of a contact-by-contact pass. A group with fewer than W members fills its last lanes
//! with copies of its first, whose results are never written.
//!
//! The formulas ([`InternalForceProblem::value_grad_hess`]): for each row of Table I,
//! `sigma = alpha ||f||_eps + beta ||m||_eps + gamma f_z + delta` (eq. 25) and `grad sigma =
//! alpha f / ||f||_eps + beta m / ||m||_eps + gamma e_normal`; the local Hessian is `sum w
//! (phi'' grad sigma grad sigma^T + phi' hess sigma)`, with `hess ||x||_eps = (I - x x^T /
//! ||x||_eps^2) / ||x||_eps` for the force and the moment part, factored `U D U^T`
//! ([`kernels::ldl_semidefinite`](super::kernels::ldl_semidefinite)) into the contact's rows
//! `D^(1/2) U^T E_c` of B. A tendon (eq. 26, `nu = rho t + eta`) has one row of B,
//! `sqrt(sum w phi'' rho^2) E_h`.

use std::ops::Range;

use super::barrier::Barrier;
use super::kernels::ldl_semidefinite;
use super::lanes::{Simd, W};
use super::{ContactBlock, TendonLimits};

/// Most rows of one contact block: 3 force and 3 moment components
/// ([`crate::bounds::MAX_CONTACT_COMPONENTS`] each).
pub(super) const MAX_BLOCK: usize = 2 * crate::bounds::MAX_CONTACT_COMPONENTS;

/// Rows of Table I per contact (max force, min normal force, friction cone).
pub(super) const CONTACT_ROWS: usize = 3;

/// Rows of Table II per tendon (max and min tension).
pub(super) const TENDON_ROWS: usize = 2;

/// Up to [`W`] contact blocks of one shape, one per lane, with their rows of Table I.
#[derive(Debug, Clone)]
pub(super) struct ContactGroup {
    /// Each lane's block, by its index among the problem's contacts.
    block: [usize; W],
    /// Each lane's first stacked row.
    offset: [usize; W],
    /// Lanes in use; the others repeat lane 0.
    count: usize,
    n_force: usize,
    n_moment: usize,
    /// Position of the normal component within a block.
    normal: usize,
    /// The coefficients of eq. (25), row by row of Table I, lane by lane.
    alpha: [[f64; W]; CONTACT_ROWS],
    beta: [[f64; W]; CONTACT_ROWS],
    gamma: [[f64; W]; CONTACT_ROWS],
    delta: [[f64; W]; CONTACT_ROWS],
    /// The weights of eq. (30), row by row.
    weight: [[f64; W]; CONTACT_ROWS],
}

impl ContactGroup {
    /// Rows of each of its blocks.
    pub(super) fn len(&self) -> usize {
        self.n_force + self.n_moment
    }
}

/// Up to [`W`] tendons, one per lane, with their rows of Table II.
#[derive(Debug, Clone)]
pub(super) struct TendonGroup {
    /// Each lane's tendon, by its index among the problem's tendons.
    tendon: [usize; W],
    /// Lanes in use; the others repeat lane 0.
    count: usize,
    /// Whether the lanes hold W consecutive tendons (their tensions and their entries of
    /// `grad_x V` are then W consecutive stacked rows, loaded and stored as one vector).
    consecutive: bool,
    /// The coefficients of eq. (26), row by row of Table II, lane by lane.
    rho: [[f64; W]; TENDON_ROWS],
    eta: [[f64; W]; TENDON_ROWS],
    /// The weights of eq. (30), row by row.
    weight: [[f64; W]; TENDON_ROWS],
}

/// The members `0..n` in groups of at most [`W`] with the same `key`, in the order of their
/// first members; each group's lanes, with those past its count repeating its first member.
fn lane_groups<K: PartialEq>(n: usize, key: impl Fn(usize) -> K) -> Vec<([usize; W], usize)> {
    let mut keys: Vec<K> = Vec::new();
    for i in 0..n {
        let k = key(i);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut groups = Vec::with_capacity(n.div_ceil(W));
    for k in &keys {
        let members: Vec<usize> = (0..n).filter(|&i| key(i) == *k).collect();
        for chunk in members.chunks(W) {
            groups.push((std::array::from_fn(|l| chunk[if l < chunk.len() { l } else { 0 }]), chunk.len()));
        }
    }
    groups
}

/// The contact blocks grouped by shape, [`W`] to a group.
pub(super) fn group_contacts(blocks: &[ContactBlock]) -> Vec<ContactGroup> {
    lane_groups(blocks.len(), |i| (blocks[i].n_force, blocks[i].n_moment, blocks[i].normal))
        .into_iter()
        .map(|(block, count)| {
            let first = &blocks[block[0]];
            let coefficient = |f: &dyn Fn(&ContactBlock, usize) -> f64| -> [[f64; W]; CONTACT_ROWS] {
                std::array::from_fn(|r| std::array::from_fn(|l| f(&blocks[block[l]], r)))
            };
            ContactGroup {
                block,
                offset: block.map(|b| blocks[b].offset),
                count,
                n_force: first.n_force,
                n_moment: first.n_moment,
                normal: first.normal,
                alpha: coefficient(&|b, r| b.table[r].alpha),
                beta: coefficient(&|b, r| b.table[r].beta),
                gamma: coefficient(&|b, r| b.table[r].gamma),
                delta: coefficient(&|b, r| b.table[r].delta),
                weight: coefficient(&|b, r| b.weights[r]),
            }
        })
        .collect()
}

/// The tendons, [`W`] to a group in order.
pub(super) fn group_tendons(tendons: &[TendonLimits]) -> Vec<TendonGroup> {
    lane_groups(tendons.len(), |_| ())
        .into_iter()
        .map(|(tendon, count)| {
            let coefficient = |f: &dyn Fn(&TendonLimits, usize) -> f64| -> [[f64; W]; TENDON_ROWS] {
                std::array::from_fn(|r| std::array::from_fn(|l| f(&tendons[tendon[l]], r)))
            };
            TendonGroup {
                tendon,
                count,
                consecutive: count == W && (0..W).all(|l| tendon[l] == tendon[0] + l),
                rho: coefficient(&|t, r| t.table_two()[r].rho),
                eta: coefficient(&|t, r| t.table_two()[r].eta),
                weight: coefficient(&|t, r| t.weights[r]),
            }
        })
        .collect()
}

impl ContactGroup {
    /// `||f||_eps` and `||m||_eps` of every lane (the moment norm 0 without moments), from
    /// the block's rows `x(j)`.
    #[inline(always)]
    fn norms<S: Simd>(&self, eps2: f64, x: impl Fn(usize) -> S) -> (S, S) {
        let nf = smoothed_norm(eps2, &x, 0..self.n_force);
        let nm = if self.n_moment > 0 {
            smoothed_norm(eps2, &x, self.n_force..self.n_force + self.n_moment)
        } else {
            S::splat(0.0)
        };
        (nf, nm)
    }

    /// The place of lane `l`'s row `r` among the constraint values.
    #[inline(always)]
    fn index(&self, l: usize, r: usize) -> usize {
        CONTACT_ROWS * self.block[l] + r
    }

    /// Row `r` of Table I in every lane: `(alpha, beta, gamma, delta, w)`.
    #[inline(always)]
    fn row<S: Simd>(&self, r: usize) -> [S; 5] {
        [self.alpha[r], self.beta[r], self.gamma[r], self.delta[r], self.weight[r]].map(S::from_array)
    }

    /// sigma (eq. 25) of `row` (from [`Self::row`]) at the norms `nf`, `nm` and the normal
    /// force `normal`, every lane.
    #[inline(always)]
    fn sigma<S: Simd>([alpha, beta, gamma, delta, _]: [S; 5], nf: S, nm: S, normal: S) -> S {
        alpha * nf + beta * nm + gamma * normal + delta
    }
}

/// `sqrt(eps^2 + sum_{j in range} x(j)^2)`, summed in order from `eps^2`. (A function, not
/// a closure: the compiler does not always inline a closure, and the AVX lanes must be
/// inlined into a function compiled with AVX.)
#[inline(always)]
fn smoothed_norm<S: Simd>(eps2: f64, x: &impl Fn(usize) -> S, range: Range<usize>) -> S {
    let mut s = S::splat(eps2);
    for j in range {
        let v = x(j);
        s = s + v * v;
    }
    s.sqrt()
}

impl TendonGroup {
    /// The place of lane `l`'s row `r` among the constraint values, the tendons' beginning
    /// at `first`.
    #[inline(always)]
    fn index(&self, l: usize, r: usize, first: usize) -> usize {
        first + TENDON_ROWS * self.tendon[l] + r
    }

    /// Row `r` of Table II in every lane: `(rho, eta, w)`.
    #[inline(always)]
    fn row<S: Simd>(&self, r: usize) -> [S; 3] {
        [self.rho[r], self.eta[r], self.weight[r]].map(S::from_array)
    }

    /// Row `r` of every lane's tendon, `rows[r]`, into `out` at its place among the constraint
    /// values (the tendons' beginning at `first`): for W consecutive tendons, one store of
    /// their 2 W consecutive entries.
    #[inline(always)]
    fn write_rows<S: Simd>(&self, rows: [S; TENDON_ROWS], first: usize, out: &mut [f64]) {
        if self.consecutive {
            let lanes = rows.map(S::to_array);
            let v: [f64; TENDON_ROWS * W] = std::array::from_fn(|k| lanes[k % TENDON_ROWS][k / TENDON_ROWS]);
            let start = self.index(0, 0, first);
            out[start..start + TENDON_ROWS * W].copy_from_slice(&v);
            return;
        }
        for (r, row) in rows.iter().enumerate() {
            for l in 0..self.count {
                out[self.index(l, r, first)] = row.lane(l);
            }
        }
    }

    /// The tensions of the lanes' tendons.
    #[inline(always)]
    fn tensions<S: Simd>(&self, at: &Local) -> S {
        if self.consecutive {
            let first = at.tendon_offset + self.tendon[0];
            return S::from_array(at.x[first..first + W].try_into().expect("W rows"));
        }
        S::from_fn(|l| at.x[at.tendon_offset + self.tendon[l]])
    }
}

/// One contact group's constraints (three per contact, at their places in the order of the
/// constraint values): with `TERMS`, their barrier terms `w phi(sigma)` under `at.phi` into
/// `out`, otherwise every sigma (eq. 25) itself. Returns the largest sigma of each lane.
#[inline(always)]
pub(super) fn contact_constraints<S: Simd, const TERMS: bool>(g: &ContactGroup, at: &Local, out: &mut [f64]) -> S {
    let (nf, nm) = g.norms(at.eps2, |j| S::from_fn(|l| at.x[g.offset[l] + j]));
    let normal = S::from_fn(|l| at.x[g.offset[l] + g.normal]);
    let mut worst = S::splat(f64::NEG_INFINITY);
    for r in 0..CONTACT_ROWS {
        let row = g.row::<S>(r);
        let s = ContactGroup::sigma(row, nf, nm, normal);
        worst = worst.max(s);
        let v = if TERMS { row[4] * at.phi.value_lanes(s) } else { s };
        for l in 0..g.count {
            out[g.index(l, r)] = v.lane(l);
        }
    }
    worst
}

/// One tendon group's constraints (two per tendon, after every contact's) as in
/// [`contact_constraints`]: every nu (eq. 26) or, with `TERMS`, its barrier term. Returns the
/// largest nu of each lane.
#[inline(always)]
pub(super) fn tendon_constraints<S: Simd, const TERMS: bool>(g: &TendonGroup, at: &Local, out: &mut [f64]) -> S {
    let t = g.tensions::<S>(at);
    let mut worst = S::splat(f64::NEG_INFINITY);
    let mut rows = [S::splat(0.0); TENDON_ROWS];
    for (r, v) in rows.iter_mut().enumerate() {
        let [rho, eta, w] = g.row::<S>(r);
        let s = rho * t + eta;
        worst = worst.max(s);
        *v = if TERMS { w * at.phi.value_lanes(s) } else { s };
    }
    g.write_rows(rows, at.tendon_terms, out);
    worst
}

/// What every group of one pass reads (for the constraint passes, `stride` and `rows` go
/// unread).
pub(super) struct Local<'a> {
    /// `eps^2` of `||x||_eps`.
    pub eps2: f64,
    /// The barrier of the pass.
    pub phi: Barrier,
    /// The row stride of `B` and of `rows`.
    pub stride: usize,
    /// The local forces of every stacked row, `x = f_p + E y`.
    pub x: &'a [f64],
    /// The stacked rows of E, row-major with row stride `stride`.
    pub rows: &'a [f64],
    /// First stacked row of the tendons.
    pub tendon_offset: usize,
    /// Index in `terms` of the first tendon's first term (after every contact's).
    pub tendon_terms: usize,
}

/// What one local pass writes.
pub(super) struct Out<'a> {
    /// `grad_x V` of every stacked row.
    pub gl: &'a mut [f64],
    /// `w phi(sigma)` of every constraint, in the order of the constraint values.
    pub terms: &'a mut [f64],
    /// The scaled rows `B` (with the Hessian only).
    pub B: &'a mut [f64],
}

/// One contact group for blocks of `L` rows (`L` = [`ContactGroup::len`], at most
/// [`MAX_BLOCK`], so that the small loops unroll; every loop over the rows of a local
/// Hessian runs over `0..L` with its triangle chosen by conditions, which the compiler folds):
/// writes its terms and its rows of `grad_x V` and, with `HESS`, of B; returns the largest
/// sigma of each lane.
#[inline(always)]
pub(super) fn contact_group<S: Simd, const L: usize, const HESS: bool>(
    g: &ContactGroup,
    at: &Local,
    out: &mut Out,
) -> S {
    debug_assert_eq!(g.len(), L);
    let zero = S::splat(0.0);
    let one = S::splat(1.0);
    let x: [S; L] = std::array::from_fn(|j| S::from_fn(|l| at.x[g.offset[l] + j]));
    let (nfo, nmo, normal) = (g.n_force, g.n_moment, g.normal);
    let (nf, nm) = g.norms(at.eps2, |j| x[j]);
    let inf = S::select(nf.gt(zero), one / nf, zero);
    let inm = S::select(nm.gt(zero), one / nm, zero);
    let mut worst = S::splat(f64::NEG_INFINITY);
    let mut gl = [zero; L];
    // the local Hessians, column-major L x L (lower triangle), then their factors
    let mut hl = [zero; MAX_BLOCK * MAX_BLOCK];
    let mut c_force = zero; // sum w phi' alpha: multiplies hess ||f||_eps
    let mut c_moment = zero; // sum w phi' beta: multiplies hess ||m||_eps
    for r in 0..CONTACT_ROWS {
        let row = g.row::<S>(r);
        let [alpha, beta, gamma, _, w] = row;
        let s = ContactGroup::sigma(row, nf, nm, x[normal]);
        worst = worst.max(s);
        let (value, slope, curvature) = at.phi.eval_lanes(s);
        let term = w * value;
        for l in 0..g.count {
            out.terms[g.index(l, r)] = term.lane(l);
        }
        let ds = w * slope;
        let (ga, gb) = (alpha * inf, beta * inm);
        let mut grad = [zero; L];
        for j in 0..L {
            grad[j] = if j < nfo { ga } else { gb } * x[j];
        }
        grad[normal] = grad[normal] + gamma;
        for j in 0..L {
            gl[j] = gl[j] + ds * grad[j];
        }
        if HESS {
            let dds = w * curvature;
            for j in 0..L {
                let dj = dds * grad[j];
                for k in 0..L {
                    if k >= j {
                        hl[j * L + k] = hl[j * L + k] + dj * grad[k];
                    }
                }
            }
        }
        c_force = c_force + ds * alpha;
        c_moment = c_moment + ds * beta;
    }
    for l in 0..g.count {
        for (j, v) in gl.iter().enumerate() {
            out.gl[g.offset[l] + j] = v.lane(l);
        }
    }
    if !HESS {
        return worst;
    }
    add_norm_hessian::<S, L>(&mut hl, &x, 0..nfo, nf, c_force, S::and(nf.gt(zero), c_force.ne(zero)));
    if nmo > 0 {
        add_norm_hessian::<S, L>(&mut hl, &x, nfo..nfo + nmo, nm, c_moment, S::and(nm.gt(zero), c_moment.ne(zero)));
    }
    // hl = U D U^T; each block's rows of B are D^(1/2) U^T E_c
    let mut sd = [zero; MAX_BLOCK];
    ldl_semidefinite::<S, L>(&mut hl, &mut sd);
    for v in &mut sd[..L] {
        *v = v.sqrt();
    }
    // the factors lane by lane, for the rows of B
    let mut u = [[0.0f64; W]; MAX_BLOCK * MAX_BLOCK];
    for (ui, h) in u.iter_mut().zip(&hl[..L * L]) {
        *ui = h.to_array();
    }
    let sd: [[f64; W]; L] = std::array::from_fn(|k| sd[k].to_array());
    let stride = at.stride;
    for l in 0..g.count {
        let off = g.offset[l];
        let ec = &at.rows[off * stride..(off + L) * stride];
        let bc = &mut out.B[off * stride..(off + L) * stride];
        // B_c = D^(1/2) U^T E_c, four columns at a time: row k is sqrt(d_k) (E_c[k] + sum_{i >
        // k} U[i][k] E_c[i])
        for c0 in (0..stride).step_by(4) {
            let mut er = [[0.0f64; 4]; L];
            for (i, r) in er.iter_mut().enumerate() {
                r.copy_from_slice(&ec[i * stride + c0..i * stride + c0 + 4]);
            }
            for k in 0..L {
                let mut s = er[k];
                for i in 0..L {
                    if i > k {
                        let f = u[k * L + i][l];
                        for q in 0..4 {
                            s[q] += f * er[i][q];
                        }
                    }
                }
                let d = sd[k][l];
                for v in &mut s {
                    *v *= d;
                }
                bc[k * stride + c0..k * stride + c0 + 4].copy_from_slice(&s);
            }
        }
    }
    worst
}

/// In the lanes of `apply`, the lower triangle of `hl[range, range] += c (I - x x^T / n^2) /
/// n` for the sub-vector `x[range]` with norm n; `hl` is column-major `L x L`.
#[inline(always)]
fn add_norm_hessian<S: Simd, const L: usize>(
    hl: &mut [S],
    x: &[S; L],
    range: Range<usize>,
    n: S,
    c: S,
    apply: S::Mask,
) {
    if !S::any(apply) {
        return;
    }
    let inv = S::splat(1.0) / n;
    let inv3 = inv * inv * inv;
    // (loops over 0..L with conditions, as in the factorisation, so that they unroll)
    for j in 0..L {
        if range.contains(&j) {
            hl[j * L + j] = S::select(apply, hl[j * L + j] + c * inv, hl[j * L + j]);
            let cj = c * x[j] * inv3;
            for k in 0..L {
                if k >= j && k < range.end {
                    hl[j * L + k] = S::select(apply, hl[j * L + k] - cj * x[k], hl[j * L + k]);
                }
            }
        }
    }
}

/// One tendon group: writes its terms, its rows of `grad_x V` and, with `HESS`, of B
/// (`sqrt(sum w phi'' rho^2)` times the tendon's row of E); returns the largest nu of each
/// lane.
#[inline(always)]
pub(super) fn tendon_group<S: Simd, const HESS: bool>(g: &TendonGroup, at: &Local, out: &mut Out) -> S {
    let zero = S::splat(0.0);
    let t0 = at.tendon_offset;
    let t = g.tensions::<S>(at);
    let mut worst = S::splat(f64::NEG_INFINITY);
    let (mut d1, mut d2) = (zero, zero);
    let mut terms = [zero; TENDON_ROWS];
    for (r, term) in terms.iter_mut().enumerate() {
        let [rho, eta, w] = g.row::<S>(r);
        let s = rho * t + eta;
        worst = worst.max(s);
        let (value, slope, curvature) = at.phi.eval_lanes(s);
        *term = w * value;
        d1 = d1 + w * slope * rho;
        d2 = d2 + w * curvature * rho * rho;
    }
    g.write_rows(terms, at.tendon_terms, out.terms);
    if g.consecutive {
        out.gl[t0 + g.tendon[0]..t0 + g.tendon[0] + W].copy_from_slice(&d1.to_array());
    } else {
        for l in 0..g.count {
            out.gl[t0 + g.tendon[l]] = d1.lane(l);
        }
    }
    if HESS {
        let scale = d2.max(zero).sqrt();
        let stride = at.stride;
        for l in 0..g.count {
            let k = (t0 + g.tendon[l]) * stride;
            let (dst, src) = (&mut out.B[k..k + stride], &at.rows[k..k + stride]);
            for (d, s) in dst.iter_mut().zip(src) {
                *d = scale.lane(l) * s;
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_hold_each_member_once_by_key_and_in_order() {
        let keys = [1, 2, 1, 1, 3, 1, 1, 2];
        let groups = lane_groups(keys.len(), |i| keys[i]);
        // key 1: members 0, 2, 3, 5 then 6; key 2: 1, 7; key 3: 4
        let expect: Vec<(Vec<usize>, usize)> =
            vec![(vec![0, 2, 3, 5], 4), (vec![6, 6, 6, 6], 1), (vec![1, 7, 1, 1], 2), (vec![4, 4, 4, 4], 1)];
        let got: Vec<(Vec<usize>, usize)> = groups.iter().map(|(m, c)| (m.to_vec(), *c)).collect();
        assert_eq!(got, expect);
        assert!(lane_groups(0, |i| i).is_empty());
    }
}
