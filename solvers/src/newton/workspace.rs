//! The preallocated state shared by every Newton variant: the cost workspace, gradient,
//! Hessian, its Cholesky factor, the Newton direction and a trial point. Built once per
//! problem structure; a solve allocates nothing.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::CostWorkspace;
use handforce_problems::InternalForceProblem;

use super::linalg::{cholesky_in_place, cholesky_solve_in_place};
use super::NewtonPoint;

/// Scratch for one problem structure (dimension e and contact/tendon layout).
#[derive(Debug, Clone)]
pub struct NewtonWorkspace {
    pub(crate) cost: CostWorkspace,
    /// grad V (eq. 30)
    pub(crate) g: DVector<f64>,
    /// hess V
    pub(crate) H: DMatrix<f64>,
    /// Cholesky factor of H (+ shift)
    pub(crate) L: DMatrix<f64>,
    /// Newton direction -H^-1 g
    pub(crate) d: DVector<f64>,
    /// trial point
    pub(crate) trial: DVector<f64>,
    /// a step (trust region)
    pub(crate) p: DVector<f64>,
    /// forces (length N): scratch of the cold start
    pub(crate) fbar: DVector<f64>,
}

impl NewtonWorkspace {
    /// Scratch for `problem` (and for every problem with the same structure).
    pub fn new(problem: &InternalForceProblem) -> Self {
        let e = problem.dim();
        Self {
            cost: problem.workspace(),
            g: DVector::zeros(e),
            H: DMatrix::zeros(e, e),
            L: DMatrix::zeros(e, e),
            d: DVector::zeros(e),
            trial: DVector::zeros(e),
            p: DVector::zeros(e),
            fbar: DVector::zeros(problem.len()),
        }
    }

    /// Whether this scratch can serve `problem`.
    pub fn fits(&self, problem: &InternalForceProblem) -> bool {
        self.g.len() == problem.dim() && self.fbar.len() == problem.len() && self.cost.fits(problem)
    }

    /// The cold start, written into `y`: of `t y_c` for t in 1, 1/2, 1/4, 1/8 and 0, the one
    /// with the smallest V, where `y_c` is the projection of the forces at the middle of every
    /// limit ([`InternalForceProblem::centre_start_into`]); `y = 0` when that projection
    /// fails. Five evaluations of V: a few percent of one Newton iteration.
    pub(crate) fn cold_start(&mut self, problem: &InternalForceProblem, y: &mut DVector<f64>) {
        y.fill(0.0);
        if !problem.centre_start_into(&mut self.fbar, &mut self.p) {
            return;
        }
        let mut best = problem.value(y, &mut self.cost);
        let mut t = 1.0;
        for _ in 0..4 {
            self.trial.copy_from(&self.p);
            self.trial *= t;
            let v = problem.value(&self.trial, &mut self.cost);
            if v < best {
                best = v;
                y.copy_from(&self.trial);
            }
            t *= 0.5;
        }
    }

    /// Evaluate V, g, H at `y`, factor H (with a growing diagonal shift if it is not
    /// numerically positive definite) and compute the Newton direction `d = -H^-1 g`.
    /// Returns `None` on non-finite values (V, g or the diagonal of H) or when no shift up to
    /// 1e-2 max|H_ii| helps (at most 6 factorisations).
    pub(crate) fn newton_point(&mut self, problem: &InternalForceProblem, y: &DVector<f64>) -> Option<NewtonPoint> {
        let value = problem.value_grad_hess(y, &mut self.cost, &mut self.g, &mut self.H);
        if !value.is_finite() || self.g.iter().any(|v| !v.is_finite()) {
            return None;
        }
        // (not `H.diagonal()`: that allocates a vector)
        let n = self.H.nrows();
        let scale = (0..n).fold(0.0f64, |m, i| m.max(self.H[(i, i)].abs())).max(f64::MIN_POSITIVE);
        if !scale.is_finite() {
            // an overflowed Hessian: no finite shift can help, and the loop below would not end
            return None;
        }
        let mut shift = 0.0;
        loop {
            self.L.copy_from(&self.H);
            if shift > 0.0 {
                for i in 0..self.L.nrows() {
                    self.L[(i, i)] += shift;
                }
            }
            if cholesky_in_place(&mut self.L) {
                break;
            }
            shift = if shift == 0.0 { 1e-12 * scale } else { shift * 100.0 };
            if shift > 1e-2 * scale {
                return None;
            }
        }
        self.d.copy_from(&self.g);
        cholesky_solve_in_place(&self.L, &mut self.d);
        self.d.neg_mut();
        let lambda2 = -self.g.dot(&self.d);
        if !lambda2.is_finite() {
            return None;
        }
        Some(NewtonPoint { value, lambda2 })
    }
}
