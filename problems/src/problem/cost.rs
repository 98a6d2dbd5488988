//! The one cost evaluator: `sigma`, `nu` (eqs. 25-26), `V(y)` (eq. 30), its gradient and
//! Hessian, and the assessment (objective, violation, margin) that judges every solver.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use super::{ConstraintKind, ContactBlock, InternalForceProblem, TightLimit};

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

impl InternalForceProblem {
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
