//! The preallocated state shared by every Newton variant: the cost workspace, gradient,
//! Hessian, its Cholesky factor, the Newton direction and a trial point. Built once per
//! problem structure; a solve allocates nothing.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::CostWorkspace;
use handforce_problems::InternalForceProblem;

use super::linalg::{backward_solve_in_place, cholesky_in_place, cholesky_solve_in_place, forward_solve_in_place};
use super::NewtonPoint;

/// Largest contraction `mu / lambda` of the decrement over a full step that the full-step
/// certificate accepts ([`NewtonWorkspace::full_step`]): beyond it the step is not yet in
/// the quadratic region and the estimate of the self-concordance radius is unreliable.
pub(crate) const MAX_CONTRACTION: f64 = 0.25;

/// The rounding of V that the full-step certificate allows for, in units of
/// `f64::EPSILON (|V(y)| + |V(y+)|)`: the departure of V from its quadratic model below it
/// is not measured, and a step may raise V by that much. V is a sum of positive barrier
/// terms, each computed from `x = f_p + E y`; two evaluations at nearby points differ from
/// the exact difference by a few of these units. Measured on the first 140 warm
/// paper-ellipse ticks and the recording before them, where the model's part of that
/// departure is below a twentieth of it: at most 11 units, the median 3. Near the floor
/// (`lambda^2` around 1e-13 on paper-ellipse, where `|V| ~ 3.5`) the unmeasured rounding
/// read as a cubic term of 0.02 to 0.3, so that q crossed [`KEPT_FACTOR_REFRESH`] or
/// [`MAX_CONTRACTION`] on ticks whose contraction `mu / lambda` was 0.003.
pub(crate) const V_ROUNDING: f64 = 32.0;

/// Most chord steps the full-step certificate takes after the full step, each on the same
/// factor of H ([`NewtonWorkspace::full_step`]).
pub(crate) const MAX_CHORD_STEPS: usize = 3;

/// The contraction `q` above which a solve certified on the kept factor
/// ([`NewtonSettings::reuse_factor`](super::NewtonSettings::reuse_factor)) forgets it as
/// stale: the work after the answer ([`Newton::refresh_in_place`](super::Newton::refresh_in_place)) then forms H
/// at that answer, or, without that work, the next warm solve forms H at once, instead of
/// first trying a factor too stale to certify (a try that fails costs one to four
/// evaluations of V and g, and then H as well). The larger it is, the fewer refreshes and
/// the more tries that fail: on the 1499 warm paper-ellipse ticks of
/// `examples/kept_factor.rs` (the defaults, refreshes after the answer), 0.1 / 0.15 / 0.2
/// gave 315 / 225 / 145 refreshes, 0 / 1 / 26 tries that failed and 83 / 112 / 140 solves
/// that needed chord steps, and no gain in the motion's total at 0.15 (before q allowed for
/// V's rounding, `V_ROUNDING`, 0.1 gave 339 refreshes and 3 failed tries); 0.04 gave 804
/// refreshes. 0.1 leaves a factor 2.5 of growth in q per tick before a try fails (the
/// certificate accepts q up to 0.25).
pub const KEPT_FACTOR_REFRESH: f64 = 0.1;

/// The largest move of the basis, `||E - E_o||_F / sqrt(e)` over the stacked rows (the root
/// mean square of the columns' moves, estimated from the problems' sketches:
/// [`InternalForceProblem::sketch_distance2`]), for which [`ReuseFactor::SameBasis`](super::ReuseFactor::SameBasis)
/// tries the kept factor as it is: beyond it the solve forms H at once. A column that flips
/// sign moves by 2, so a basis computed afresh each tick lands far above it; the bases of the
/// recorded sets, aligned along the motion, move by at most 1e-3 per tick on `paper-ellipse`.
pub const BASIS_DRIFT: f64 = 0.05;

/// The cold start's continuation margin as a fraction of the start's worst violation (the
/// cold start of [`NewtonWorkspace`]). Measured on every built-in set (cold newton-ls,
/// median iterations at 0.2 / 0.3 / 0.5 / 0.7 / 1.0): 0.5 is the best or within one
/// iteration of it on each, and paper-ellipse goes from 17 to 11.
pub const CONTINUATION_FRACTION: f64 = 0.5;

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
    /// The reciprocals of the diagonal of `L`, for its triangular solves
    pub(crate) inv_diag: Vec<f64>,
    /// The diagonal shift in `L` (0 when `L` is the factor of H itself)
    pub(crate) shift: f64,
    /// `L` is the unshifted factor of H at the last evaluation of the problem's own V,
    /// perhaps of another problem of this structure (the previous control tick's): the
    /// kept factor of [`Self::reused_factor_step`]. Cleared by the cold start.
    kept_factor: bool,
    /// The last solve forgot the kept factor because it had grown stale (a certificate on it
    /// with a contraction above [`KEPT_FACTOR_REFRESH`]): [`Self::refresh_kept_factor`] forms
    /// a new one. Cleared by that refresh, by the cold start and by every evaluation of H.
    refresh_due: bool,
    /// The [`InternalForceProblem::stacked_basis`] of the problem whose H `L` factors, once a
    /// solve has ended on it ([`Self::keep_basis`], for [`ReuseFactor::ChangeOfBasis`](super::ReuseFactor::ChangeOfBasis))
    kept_basis: Vec<f64>,
    /// That problem's [`InternalForceProblem::basis_sketch`], for the gate of
    /// [`ReuseFactor::SameBasis`](super::ReuseFactor::SameBasis)
    kept_sketch: Vec<f64>,
    /// `kept_basis` is the kept factor's (it was copied with `turn`)
    kept_basis_current: bool,
    /// scratch of [`InternalForceProblem::change_of_basis`] (length `stacked_len`)
    stacked: Vec<f64>,
    /// Newton direction -H^-1 g
    pub(crate) d: DVector<f64>,
    /// trial point
    pub(crate) trial: DVector<f64>,
    /// a step (trust region)
    pub(crate) p: DVector<f64>,
    /// forces (length N): scratch of the cold start
    pub(crate) fbar: DVector<f64>,
    /// The constraint values at the cold start's candidates `t y_c`, one run of
    /// `num_constraints` per t of [`CENTRE_SCALES`]
    centre: Vec<f64>,
}

/// The scales t of the cold start's candidates `t y_c`, in the order they are compared
/// ([`NewtonWorkspace::cold_start`]; the first of equal values is kept).
const CENTRE_SCALES: [f64; 5] = [0.0, 1.0, 0.5, 0.25, 0.125];

impl NewtonWorkspace {
    /// Scratch for `problem` (and for every problem with the same structure).
    pub fn new(problem: &InternalForceProblem) -> Self {
        let e = problem.dim();
        Self {
            cost: problem.workspace(),
            g: DVector::zeros(e),
            H: DMatrix::zeros(e, e),
            L: DMatrix::zeros(e, e),
            inv_diag: vec![0.0; e],
            shift: 0.0,
            kept_factor: false,
            refresh_due: false,
            kept_basis: vec![0.0; problem.stacked_basis().len()],
            kept_sketch: vec![0.0; problem.basis_sketch().len()],
            kept_basis_current: false,
            stacked: vec![0.0; problem.stacked_len()],
            d: DVector::zeros(e),
            trial: DVector::zeros(e),
            p: DVector::zeros(e),
            fbar: DVector::zeros(problem.len()),
            centre: vec![0.0; CENTRE_SCALES.len() * problem.num_constraints()],
        }
    }

    /// Whether this scratch can serve `problem`.
    pub fn fits(&self, problem: &InternalForceProblem) -> bool {
        self.g.len() == problem.dim()
            && self.fbar.len() == problem.len()
            && self.centre.len() == CENTRE_SCALES.len() * problem.num_constraints()
            && self.kept_basis.len() == problem.stacked_basis().len()
            && self.kept_sketch.len() == problem.basis_sketch().len()
            && self.cost.fits(problem)
    }

    /// The cold start, written into `y`: of `t y_c` for t in 1, 1/2, 1/4, 1/8 and 0, the one
    /// with the smallest V, where `y_c` is the projection of the forces at the middle of every
    /// limit ([`InternalForceProblem::centre_start_into`]); `y = 0` when that projection
    /// fails. Five evaluations of the constraints: a few percent of one Newton iteration.
    ///
    /// With `continuation` and a start that violates a limit by `w` newtons, the solve then
    /// begins on V with the softer barrier of margin `kappa' = CONTINUATION_FRACTION w`
    /// ([`CostWorkspace::set_continuation`](handforce_problems::problem::CostWorkspace::set_continuation);
    /// only when kappa' exceeds the problem's kappa), the start chosen again by that V from
    /// the same constraint values ([`InternalForceProblem::value_at_constraints`]). With
    /// the paper's kappa (0.01 N) the barrier's quadratic extension has
    /// curvature `3 / kappa^4`, 3e8 per violated limit: far outside, each Newton step fixes
    /// the limits it sees and overshoots the others, and most of a cold solve went there.
    /// The loop ends the continuation for good once every margin exceeds kappa' (there both
    /// barriers are `1/(2 s^2)`: V, g and H are the problem's own, so nothing is evaluated
    /// again) or when it converges first ([`Self::end_continuation`]).
    pub(crate) fn cold_start(&mut self, problem: &InternalForceProblem, y: &mut DVector<f64>, continuation: bool) {
        self.cost.set_continuation(None);
        self.kept_factor = false;
        self.refresh_due = false;
        y.fill(0.0);
        if !problem.centre_start_into(&mut self.fbar, &mut self.p) {
            return;
        }
        let m = problem.num_constraints();
        for (k, &t) in CENTRE_SCALES.iter().enumerate() {
            scaled_into(&mut self.trial, &self.p, t);
            problem.constraint_values(&self.trial, &mut self.cost, &mut self.centre[k * m..(k + 1) * m]);
        }
        let violation = self.best_scaled_centre(problem, y);
        let kappa = CONTINUATION_FRACTION * violation;
        if continuation && kappa > problem.kappa() {
            self.cost.set_continuation(Some(kappa));
            self.best_scaled_centre(problem, y);
        }
    }

    /// Of `t p` (the centre start in `p`) for t in [`CENTRE_SCALES`], the one with the
    /// smallest V through `cost` (from the constraint values in `centre`), written into `y`;
    /// returns the worst violation there, `max(0, -margin)` in newtons.
    fn best_scaled_centre(&mut self, problem: &InternalForceProblem, y: &mut DVector<f64>) -> f64 {
        let m = problem.num_constraints();
        let (mut best, mut worst, mut scale) = (f64::INFINITY, f64::INFINITY, 0.0);
        for (k, &t) in CENTRE_SCALES.iter().enumerate() {
            let v = problem.value_at_constraints(&self.centre[k * m..(k + 1) * m], &mut self.cost);
            if k == 0 || v < best {
                (best, worst, scale) = (v, -self.cost.last_min_margin(), t);
            }
        }
        scaled_into(y, &self.p, scale);
        worst.max(0.0)
    }

    /// The end of the cold start's continuation, checked after the evaluation `point` at `y`
    /// whose smallest margin was `margin`: the continuation ends for good when every margin
    /// exceeds its kappa (V, g and H at y are then the problem's own: `point` stands) or
    /// when `converged` (its V is near its minimum, with a margin still below its kappa: y
    /// is then evaluated again with the problem's barrier). Returns the point to go
    /// on from and the evaluations that took (0 or 1), or `None` on a numerical failure.
    pub(crate) fn end_continuation(
        &mut self,
        problem: &InternalForceProblem,
        y: &DVector<f64>,
        point: NewtonPoint,
        margin: f64,
        converged: bool,
    ) -> Option<(NewtonPoint, usize)> {
        let Some(kappa) = self.cost.continuation() else {
            return Some((point, 0));
        };
        if margin > kappa {
            self.cost.set_continuation(None);
            return Some((point, 0));
        }
        if !converged {
            return Some((point, 0));
        }
        self.cost.set_continuation(None);
        self.newton_point(problem, y).map(|p| (p, 1))
    }

    /// Evaluate V, g, H at `y`, factor H (with a growing diagonal shift if it is not
    /// numerically positive definite) and compute the Newton direction `d = -H^-1 g`.
    /// Returns `None` on non-finite values (V, g or the diagonal of H) or when no shift up to
    /// 1e-2 max|H_ii| helps (at most 6 factorisations).
    pub(crate) fn newton_point(&mut self, problem: &InternalForceProblem, y: &DVector<f64>) -> Option<NewtonPoint> {
        self.kept_factor = false;
        self.refresh_due = false;
        let value = problem.value_grad_hess(y, &mut self.cost, &mut self.g, &mut self.H);
        if !self.finite_at(value) {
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
            if cholesky_in_place(&mut self.L, &mut self.inv_diag) {
                break;
            }
            shift = if shift == 0.0 { 1e-12 * scale } else { shift * 100.0 };
            if shift > 1e-2 * scale {
                return None;
            }
        }
        self.shift = shift;
        self.kept_factor = shift == 0.0 && self.cost.continuation().is_none();
        let lambda2 = self.direction(problem, false)?;
        Some(NewtonPoint { value, lambda2 })
    }

    /// Whether V (`value`) and `g` of an evaluation are finite.
    fn finite_at(&self, value: f64) -> bool {
        value.is_finite() && self.g.as_slice().iter().all(|v| v.is_finite())
    }

    /// The direction `d = -H^-1 g` on the factor `L` (with `turn`, the kept factor of
    /// another problem carried over by T: `d = -T^T H_o^-1 T g`, see
    /// [`Self::reused_factor_step`]) and the decrement `lambda^2 = -g^T d`, or `None` when
    /// that is not finite.
    fn direction(&mut self, problem: &InternalForceProblem, turn: bool) -> Option<f64> {
        self.d.copy_from(&self.g);
        if turn {
            problem.change_of_basis(&self.kept_basis, &mut self.d, &mut self.stacked, false);
        }
        cholesky_solve_in_place(&self.L, &self.inv_diag, &mut self.d);
        if turn {
            problem.change_of_basis(&self.kept_basis, &mut self.d, &mut self.stacked, true);
        }
        self.d.neg_mut();
        let lambda2 = -self.g.dot(&self.d);
        lambda2.is_finite().then_some(lambda2)
    }

    /// After a solve of `problem` that evaluated H: keep its basis with the factor, for the
    /// next warm solve's [`Self::reused_factor_step`]: its
    /// [`InternalForceProblem::basis_sketch`] (`8 e` doubles) and, with `turn`, a copy of
    /// [`InternalForceProblem::stacked_basis`] (`n e` doubles); nothing when no factor is kept.
    pub(crate) fn keep_basis(&mut self, problem: &InternalForceProblem, turn: bool) {
        if self.kept_factor {
            self.kept_sketch.copy_from_slice(problem.basis_sketch());
            if turn {
                self.kept_basis.copy_from_slice(problem.stacked_basis());
            }
            self.kept_basis_current = turn;
        }
    }

    /// Whether `problem`'s basis is within [`BASIS_DRIFT`] of the kept one, by the sketch's
    /// estimate of the distance ([`InternalForceProblem::sketch_distance2`], `24 e` flops; the
    /// distance itself took `3 n e`, 0.1 us a tick on `paper-ellipse`).
    fn near_kept_basis(&self, problem: &InternalForceProblem) -> bool {
        problem.sketch_distance2(&self.kept_sketch) <= BASIS_DRIFT * BASIS_DRIFT * problem.dim() as f64
    }

    /// The kept factor's certificate of a warm start: the full-step certificate
    /// ([`Self::full_step`]) from `y` on the factor `L` that the workspace kept from the last
    /// solve that evaluated H (the previous control tick's, or one before it), instead of a
    /// new one. That factor is of `H_o`, the other problem's Hessian in its own coordinates;
    /// with `T = E_o^T E` ([`InternalForceProblem::change_of_basis`], the kept basis `E_o`)
    /// it stands for this problem's as `T^T H_o T`: one product with T before every solve
    /// with `L`, one with `T^T` after. From V and g at `y` (no Hessian) the certificate takes
    /// the chord step `y+ = y - T^-1 H_o^-1 T^-T g(y)` (with `T^T` for `T^-1`, exact for
    /// orthonormal bases of one span) and decides at `y+` (and after up to
    /// [`MAX_CHORD_STEPS`] more chord steps) exactly as after a full Newton step, with
    /// `lambda^2 = g^T T^T H_o^-1 T g` at `y`. On success `y` becomes the certified point,
    /// returned with V there, the bound's `lambda^2` and the chord steps taken after the
    /// first; otherwise `None`, `y` untouched (`g`, `d`, `trial` and `p` overwritten).
    /// `None` at once when no factor is kept (a new workspace, a cold start, a shifted or
    /// continuation factor), without `turn` when the basis moved by more than
    /// [`BASIS_DRIFT`] since the factor was formed (by the sketches' estimate), with `turn`
    /// when the kept basis was not copied with the factor (the last solve kept it without
    /// `turn`), when V or g is not finite, or when `lambda^2 / 2` exceeds
    /// [`FULL_STEP_WINDOW`](super::FULL_STEP_WINDOW)` max(1, |V|)`. Once certified with a
    /// contraction above [`KEPT_FACTOR_REFRESH`], the factor is forgotten: the next solve
    /// forms H.
    ///
    /// **The bound.** [`Self::full_step`] needs `H(z) >= (1 - r)^2 H_o` (in this problem's
    /// coordinates) on a ball round y that holds y* and the trial point, and estimates `r`
    /// from how far V and g depart from the quadratic model of `H_o`. With `H_o = H(y)` that
    /// departure is V's third derivative along the step; with a kept factor it is that plus
    /// the mismatch `H(y) - H_o` of a problem that moved, and both estimates see it: along the
    /// first step `3 |V(y) - V(y+) - lambda^2 / 2| / lambda^2 = 1.5 |1 - d^T H d / d^T H_o d|`
    /// to first order, and each chord step contracts mu by `I - H H_o^-1` along the gradient
    /// it starts from, so `mu+ / mu` is a lower bound on the mismatch's norm. Twice the larger
    /// is `q`, as before, and the certificate asks `q <= 1/4`. Like the estimate of M, this is
    /// a bound measured on the steps, not proved beforehand: a mismatch in a direction the
    /// steps do not probe is not seen. `solvers/tests/newton.rs` checks it against V* on warm
    /// chains of synthetic problems whose forces drift and whose bases turn, tilt and flip
    /// sign between solves, and `tests/agreement.rs` against cold solves on the warm ticks of
    /// `paper-ellipse`.
    ///
    /// Cost when certified without a chord step: two [`InternalForceProblem::value_grad`],
    /// three triangular solves and, with `turn`, three products with T or `T^T` (`4 n e`
    /// flops each, about half a `value_grad` each on `paper-ellipse`). Without `turn` (the
    /// caller's basis is continuous: [`ReuseFactor::SameBasis`](super::ReuseFactor::SameBasis))
    /// a warm paper-ellipse tick costs about 0.68x one that forms H; with it, about 1.05x
    /// (`examples/kept_factor.rs`).
    pub(crate) fn reused_factor_step(
        &mut self,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        tolerance: f64,
        turn: bool,
    ) -> Option<(NewtonPoint, usize)> {
        let basis = if turn { self.kept_basis_current } else { self.near_kept_basis(problem) };
        if !self.kept_factor || self.cost.continuation().is_some() || !basis {
            return None;
        }
        let value = problem.value_grad(y, &mut self.cost, &mut self.g);
        if !self.finite_at(value) {
            return None;
        }
        let lambda2 = self.direction(problem, turn)?;
        if !super::decrement_small(lambda2, value, super::FULL_STEP_WINDOW) {
            return None;
        }
        let (point, chords, q) = self.certify(problem, y, NewtonPoint { value, lambda2 }, tolerance, turn)?;
        if q > KEPT_FACTOR_REFRESH {
            self.kept_factor = false;
            self.refresh_due = true;
        }
        Some((point, chords))
    }

    /// The kept factor made fresh after a solve, for the next one: when the last solve forgot
    /// a stale kept factor ([`KEPT_FACTOR_REFRESH`]), evaluate V, g and H at its answer `y`
    /// on `problem` (the one just solved), factor H and keep the factor with the problem's
    /// basis ([`Self::keep_basis`]), as the loop does after an evaluation of H. Returns
    /// whether H was evaluated. It changes nothing of the answer: it is the evaluation of H
    /// that the next warm solve would otherwise begin with, moved to after this one's
    /// answer (a control loop runs it once the command is out). The factor is then of the
    /// last tick's H at its answer instead of the new tick's H at its start: one tick older,
    /// which the next certificate measures like any mismatch. Cost: one
    /// [`InternalForceProblem::value_grad_hess`] and its factorisation; allocates nothing.
    pub(crate) fn refresh_kept_factor(&mut self, problem: &InternalForceProblem, y: &DVector<f64>, turn: bool) -> bool {
        if !self.refresh_due || self.kept_factor || self.cost.continuation().is_some() {
            return false;
        }
        // a failed evaluation or factorisation leaves no kept factor: the next solve forms H
        if self.newton_point(problem, y).is_some() {
            self.keep_basis(problem, turn);
        } else {
            self.kept_factor = false;
        }
        true
    }

    /// The full-step certificate: take the full Newton step `y+ = y + d` from the evaluation
    /// `point` at `y` and decide, from V and g at `y+` alone (no Hessian, no factorisation),
    /// whether `y+` is within `tolerance * max(1, |V(y+)|)` of V*; if not yet, take up to
    /// [`MAX_CHORD_STEPS`] chord steps `z+ = z - H(y)^-1 g(z)` on the same factor and decide
    /// at each point the same way. On success `y` becomes the certified point, returned with
    /// V there, the bound's `lambda^2` (twice the certified gap) and the chord steps taken;
    /// otherwise `None`, `y` untouched (`trial` and `p` overwritten).
    ///
    /// With `lambda^2 = g^T H^-1 g` at y and `mu^2 = g(y+)^T H(y)^-1 g(y+)` (the new gradient
    /// in the old factor's metric, one triangular solve), the bound is
    ///
    /// ```text
    /// V(y+) - V* <= mu^2 / (2 (1 - r)^2),   r = q / (1 - q),   q = M lambda,
    /// ```
    ///
    /// for V self-concordant with constant M (`|D^3 V[u,u,u]| <= 2 M (u^T H u)^(3/2)`) on the
    /// ball `||z - y||_H(y) <= lambda / (1 - q)`, q < 1/2. Derivation (Nesterov, *Lectures on
    /// Convex Optimization*, 2018, thm. 5.1.7 and 5.1.8): the gradient inequality
    /// `<g(y) - g(y*), y - y*> >= s^2 / (1 + M s)` with `s = ||y - y*||_H(y)` and
    /// `<g(y), y - y*> <= lambda s` give `s <= lambda / (1 - q)`; y+ is at distance lambda, so
    /// the segment from y+ to y* lies in that ball, on which `H(z) >= (1 - r)^2 H(y)`; V is
    /// then strongly convex there in the `(1 - r)^2 H(y)` metric, and minimising its lower
    /// quadratic model from y+ gives the bound. M is not known for V (the barrier
    /// `1/(2 s^2)` composed with the smoothed norms has no global constant), so q is
    /// estimated from the step itself, as twice the larger of two lower bounds on M lambda
    /// that a self-concordant V satisfies: `mu / lambda` (from `mu <= M lambda^2 / (1 - M
    /// lambda)`) and `3 |V(y) - V(y+) - lambda^2 / 2| / lambda^2` (the cubic term of V along
    /// d), less the rounding of the two values of V ([`V_ROUNDING`]: near the floor the
    /// rounding, not V, is most of that departure). With `mu / lambda` alone the bound failed
    /// by 5% on a cold synthetic solve of the test below. The certificate requires `V(y+) <=
    /// V(y)` (to within that rounding), `q <= 1/4` (the quadratic
    /// region: r <= 1/3, the factor `1 / (1 - r)^2 <= 2.25`) and no diagonal shift in the
    /// factor (a shifted factor would under-measure mu).
    ///
    /// **Chord steps.** The bound holds at any point z of the ball, with `mu^2 = g(z)^T
    /// H(y)^-1 g(z)`, once the ball's radius covers z too: with `delta >= ||z - y||_H(y)`
    /// (lambda plus the `mu` of each chord step, by the triangle inequality, since a chord
    /// step's length in that metric is the `mu` of its start), `r = max(q / (1 - q), q delta /
    /// lambda)`, still at most 1/3. A chord step on a self-concordant V contracts mu by at
    /// most about `2 M delta` (`H(y)^-1/2 H(z) H(y)^-1/2` is within `(1 - M delta)^(+-2)` of
    /// I on the ball), so `mu+ / mu` is twice a lower bound on `M lambda` and joins the
    /// estimate: `q = max(q, mu+ / mu)`. Each step must decrease V, and one is taken only
    /// when the contraction q measured so far can reach the tolerance within the steps left.
    ///
    /// `solvers/tests/newton.rs` checks the bound against V* from converged solves on
    /// synthetic problems, cold and warm; `tests/agreement.rs` checks the exact solvers
    /// against each other on every built-in set. Cost: one [`InternalForceProblem::value_grad`]
    /// (about a third of an evaluation with the Hessian) and one triangular solve, plus one
    /// of each and a second triangular solve per chord step.
    pub(crate) fn full_step(
        &mut self,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        point: NewtonPoint,
        tolerance: f64,
    ) -> Option<(NewtonPoint, usize)> {
        self.certify(problem, y, point, tolerance, false).map(|(p, chords, _)| (p, chords))
    }

    /// [`Self::full_step`] from the step `d` at `y` on the factor `L` (of this problem's H,
    /// or the kept factor of another: [`Self::reused_factor_step`]); with `turn`, every solve
    /// with `L` between products with `T` and `T^T`. On success also
    /// returns the contraction q the bound was taken at.
    fn certify(
        &mut self,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        point: NewtonPoint,
        tolerance: f64,
        turn: bool,
    ) -> Option<(NewtonPoint, usize, f64)> {
        if self.shift != 0.0 || point.lambda2.is_nan() || point.lambda2 <= 0.0 {
            return None;
        }
        self.trial.copy_from(y);
        self.trial += &self.d;
        let (mut value, mut mu2) = self.trial_gradient(problem, point.value, turn)?;
        // two lower bounds on M lambda for a self-concordant V: the gradient left by the step
        // (mu <= M lambda^2 / (1 - M lambda)) and the value's departure from the quadratic
        // model (|V(y) - V(y+) - lambda^2 / 2| <= M lambda^3 / 3 to third order); twice the
        // larger is the estimate
        // (less the rounding of the two values of V, which is not a property of V)
        let departure = ((point.value - value) - 0.5 * point.lambda2).abs() - rounding(point.value, value);
        let cubic = 3.0 * departure.max(0.0) / point.lambda2;
        let mut q = 2.0 * (mu2 / point.lambda2).sqrt().max(cubic);
        // the trial point's distance from y in the H(y) metric (bounded: the triangle
        // inequality over the steps)
        let lambda = point.lambda2.sqrt();
        let mut distance = lambda;
        let mut chords = 0;
        loop {
            if q.is_nan() || q > MAX_CONTRACTION {
                return None;
            }
            // M times the radius of a ball round y that holds y* and the trial point
            let r = (q / (1.0 - q)).max(q * distance / lambda);
            if r > MAX_CONTRACTION / (1.0 - MAX_CONTRACTION) {
                return None;
            }
            let lambda2 = mu2 / ((1.0 - r) * (1.0 - r));
            if super::decrement_small(lambda2, value, tolerance) {
                y.copy_from(&self.trial);
                return Some((NewtonPoint { value, lambda2 }, chords, q));
            }
            // a chord step would have to bring the gradient below the tolerance within the
            // steps left, at the contraction q measured so far
            let left = (MAX_CHORD_STEPS - chords) as i32;
            if left == 0 || !super::decrement_small(lambda2 * q.powi(2 * left), value, tolerance) {
                return None;
            }
            chords += 1;
            // the chord step z+ = z - H(y)^-1 g(z), on the factor of H(y): p holds L^-1 g(z)
            backward_solve_in_place(&self.L, &self.inv_diag, &mut self.p);
            if turn {
                problem.change_of_basis(&self.kept_basis, &mut self.p, &mut self.stacked, true);
            }
            self.trial -= &self.p;
            distance += mu2.sqrt();
            let (v, m2) = self.trial_gradient(problem, value, turn)?;
            // the chord step contracts the gradient's H(y)^-1 norm by at most about
            // 2 M x (the distance): mu+ / mu is twice a lower bound on M lambda
            q = q.max((m2 / mu2).sqrt());
            (value, mu2) = (v, m2);
        }
    }

    /// V and g at `trial` (g into `p`, then `L^-1 g` in its place, or `L^-1 T g` with
    /// `turn`) for the certificate of [`Self::certify`]: `(V, mu^2 = g^T H(y)^-1 g)`,
    /// or `None` when V is not finite or exceeds `below` by more than the rounding of the two
    /// values ([`V_ROUNDING`]; each of the certificate's steps must decrease V).
    fn trial_gradient(&mut self, problem: &InternalForceProblem, below: f64, turn: bool) -> Option<(f64, f64)> {
        let value = problem.value_grad(&self.trial, &mut self.cost, &mut self.p);
        if !(value.is_finite() && value <= below + rounding(below, value)) {
            return None;
        }
        if turn {
            problem.change_of_basis(&self.kept_basis, &mut self.p, &mut self.stacked, false);
        }
        forward_solve_in_place(&self.L, &self.inv_diag, &mut self.p);
        Some((value, self.p.norm_squared()))
    }
}

/// The rounding allowed between two values `a` and `b` of V ([`V_ROUNDING`]); finite for
/// finite values (the sum is capped at `f64::MAX`: at the edge of the range an overflowed
/// allowance would accept any rise of V and hide any departure).
fn rounding(a: f64, b: f64) -> f64 {
    V_ROUNDING * f64::EPSILON * (a.abs() + b.abs()).min(f64::MAX)
}

/// `out = t p` (exact zeros for t = 0).
fn scaled_into(out: &mut DVector<f64>, p: &DVector<f64>, t: f64) {
    if t == 0.0 {
        out.fill(0.0);
    } else {
        out.copy_from(p);
        *out *= t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The allowance is `V_ROUNDING` units of `eps (|a| + |b|)`, and stays finite at the edge
    /// of the range, where the sum of the two values overflows (an infinite allowance would
    /// turn an infinite departure into NaN and a zero estimate).
    #[test]
    fn the_rounding_allowance_is_finite_for_finite_values() {
        assert_eq!(rounding(3.5, -3.5), V_ROUNDING * f64::EPSILON * 7.0);
        assert_eq!(rounding(0.0, 0.0), 0.0);
        let edge = rounding(f64::MAX, f64::MAX);
        assert!(edge.is_finite() && edge > 0.0, "{edge:e}");
        // so the departure of an infinite V is not cancelled (an infinite V is refused
        // before, but the allowance must not be what makes it pass)
        assert!(f64::INFINITY - edge == f64::INFINITY);
    }
}
