//! The paper's dynamic optimisation of y (section V): instead of solving min V at every
//! tick, y is a state of the closed loop, integrated with the plant by the Newton-Raphson
//! flow of eq. (32),
//!
//! ```text
//! dy/dt = -zeta (d^2 V / dy^2)^-1 dV/dy        (eq. 32, zeta > 0 in 1/s)
//! ```
//!
//! and the controller applies `fbar = G_K^R F^B + E y(t)` (eq. 35) with that y.
//!
//! # The discrete flow in the loop ([`YLaw::Flow`])
//!
//! The control tick (2 ms by default) is coarser than the integration step `h` (0.25 ms).
//! At tick k the problem `V_k` (F^B and E of that state) is built once; then
//!
//! 1. y(t_k) is the flow's state carried to the new basis E_k the way warm starts are: the
//!    least-squares projection of the previous tick's final forces `fbar = f_p + E y` on
//!    `E_k` ([`InternalForceProblem::warm_start_into`]); at tick 0 it is the minimiser of
//!    `V_0` (the loop starts in equilibrium, as its springs do);
//! 2. the controller commands the tensions of `fbar(y(t_k))`, held over the tick (the motors
//!    are position servos set once per tick, like every other mode);
//! 3. over the tick, y is integrated beside the plant at the same step `h`: one explicit
//!    Euler step of eq. (32) on `V_k` per integration step ([`euler_step`]), `substeps`
//!    steps per tick, i.e. `y <- y - h zeta H^-1 g` with g and H of `V_k` at the current y.
//!
//! With `a = h zeta` the discrete flow is damped Newton with the fixed step `a`: near the
//! minimiser of a locally quadratic V the error contracts by `|1 - a|` per step, so the
//! iteration is stable only for `a < 2` (`zeta < 2 / h`) and, because the minimiser moves
//! from tick to tick, it settles in a neighbourhood of it rather than on it (the paper's
//! warning after eq. 36). The recording measures both: the gap `V(y(t_k)) - V*_k` per tick,
//! V* from a converged solver run beside the loop and not used by it.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use crate::error::ProblemError;
use crate::number::fmt_num;
use crate::problem::CostWorkspace;
use crate::problem::InternalForceProblem;

/// The gain zeta of eq. (32) (1/s), checked: finite and > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zeta(f64);

impl Zeta {
    /// zeta, or an error naming the field `zeta` when it is NaN, infinite or not > 0.
    ///
    /// ```
    /// use handforce_problems::sim::flow::Zeta;
    /// assert_eq!(Zeta::new(400.0).unwrap().get(), 400.0);
    /// assert!(Zeta::new(0.0).unwrap_err().to_string().contains("zeta"));
    /// ```
    pub fn new(zeta: f64) -> Result<Self, ProblemError> {
        if !zeta.is_finite() {
            return Err(ProblemError::NonFinite { field: "zeta".into(), value: zeta });
        }
        if zeta <= 0.0 {
            return Err(ProblemError::invalid("zeta", format!("must be > 0 (1/s), found {}", fmt_num(zeta, None))));
        }
        Ok(Self(zeta))
    }

    /// The value (1/s).
    pub fn get(self) -> f64 {
        self.0
    }
}

/// How the closed loop chooses y at every tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum YLaw {
    /// y is the solver's answer at every tick, warm-started from the prediction of the
    /// previous ticks' forces (the default; with an iteration budget, whatever the
    /// solver returned).
    #[default]
    Solve,
    /// y is a state of the loop integrated by eq. (32) with this zeta (module documentation).
    Flow(Zeta),
}

impl YLaw {
    /// `"solve"` or `"flow"`, the summary's `y_law`.
    pub fn as_str(&self) -> &'static str {
        match self {
            YLaw::Solve => "solve",
            YLaw::Flow(_) => "flow",
        }
    }
}

/// Scratch of [`euler_step`]: the evaluator's workspace, g and H.
#[derive(Debug, Clone)]
pub struct FlowWorkspace {
    cost: CostWorkspace,
    g: DVector<f64>,
    H: DMatrix<f64>,
}

impl FlowWorkspace {
    /// Scratch for problems of `problem`'s structure.
    pub fn new(problem: &InternalForceProblem) -> Self {
        let e = problem.dim();
        Self { cost: problem.workspace(), g: DVector::zeros(e), H: DMatrix::zeros(e, e) }
    }

    /// Whether this scratch fits `problem` (else build a new one).
    pub fn fits(&self, problem: &InternalForceProblem) -> bool {
        self.cost.fits(problem) && self.g.len() == problem.dim()
    }
}

/// One explicit Euler step of eq. (32) of length `h` (s) on `problem`:
/// `y <- y - h zeta H^-1 g`, with g and H the gradient and Hessian of V (eq. 30) at y from
/// the problem's evaluator ([`InternalForceProblem::value_grad_hess`]). Returns V at the
/// y before the step. An error (field `y`) when y is not finite or H is not positive
/// definite there: the discrete flow diverged.
pub fn euler_step(
    problem: &InternalForceProblem,
    y: &mut DVector<f64>,
    zeta: Zeta,
    h: f64,
    ws: &mut FlowWorkspace,
) -> Result<f64, ProblemError> {
    if !ws.fits(problem) {
        *ws = FlowWorkspace::new(problem);
    }
    let diverged = |what: &str| ProblemError::invalid("y", format!("the flow of eq. (32) diverged: {what}"));
    if !y.iter().all(|v| v.is_finite()) {
        return Err(diverged("y is not finite"));
    }
    let v = problem.value_grad_hess(y, &mut ws.cost, &mut ws.g, &mut ws.H);
    let chol = nalgebra::Cholesky::new(ws.H.clone()).ok_or_else(|| diverged("H is not positive definite"))?;
    let d = chol.solve(&ws.g);
    y.axpy(-h * zeta.get(), &d, 1.0);
    if !v.is_finite() || !y.iter().all(|v| v.is_finite()) {
        return Err(diverged("V or y is not finite"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::synthetic::{synthetic_problem, SyntheticShape};

    #[test]
    fn zeta_must_be_finite_and_positive() {
        for z in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = Zeta::new(z).unwrap_err();
            assert!(err.to_string().contains("`zeta`"), "{z}: {err}");
        }
        assert!(matches!(Zeta::new(f64::NAN), Err(ProblemError::NonFinite { .. })));
        assert!(matches!(Zeta::new(-2.0), Err(ProblemError::Invalid { .. })));
        assert_eq!(Zeta::new(1e-3).unwrap().get(), 1e-3);
    }

    /// One step moves y by -h zeta d with H d = g: checked against the evaluator's H
    /// (the linear system) and against a central-difference gradient of V (that the
    /// direction is built from grad V, not something else).
    #[test]
    fn one_euler_step_is_eq_32() {
        let shape = SyntheticShape { contacts: 3, moments: 1, tendons: 2, free: 4, norm_smoothing: 1e-3 };
        let p = synthetic_problem(5, shape);
        let y0 = p.centre_start();
        let (zeta, h) = (Zeta::new(400.0).unwrap(), 2.5e-4);
        let mut ws = FlowWorkspace::new(&p);
        let mut y = y0.clone();
        let v = euler_step(&p, &mut y, zeta, h, &mut ws).unwrap();
        let mut cw = p.workspace();
        assert_eq!(v, p.value(&y0, &mut cw));
        let d = (&y0 - &y) / (h * 400.0);
        let e = p.dim();
        let (mut g, mut H) = (DVector::zeros(e), DMatrix::zeros(e, e));
        p.value_grad_hess(&y0, &mut cw, &mut g, &mut H);
        assert!((&H * &d - &g).norm() <= 1e-8 * g.norm(), "H d != g");
        let fd = DVector::from_iterator(
            e,
            (0..e).map(|j| {
                let step = 1e-6;
                let (mut a, mut b) = (y0.clone(), y0.clone());
                a[j] += step;
                b[j] -= step;
                (p.value(&a, &mut cw) - p.value(&b, &mut cw)) / (2.0 * step)
            }),
        );
        assert!((&fd - &g).norm() <= 1e-5 * g.norm().max(1.0), "g is not grad V: {fd} vs {g}");
    }

    #[test]
    fn a_non_finite_y_is_an_error_naming_y() {
        let shape = SyntheticShape { contacts: 2, moments: 0, tendons: 1, free: 3, norm_smoothing: 1e-3 };
        let p = synthetic_problem(1, shape);
        let mut y = DVector::from_element(p.dim(), f64::NAN);
        let err = euler_step(&p, &mut y, Zeta::new(1.0).unwrap(), 1e-3, &mut FlowWorkspace::new(&p)).unwrap_err();
        assert!(err.to_string().contains("`y`"), "{err}");
    }
}
