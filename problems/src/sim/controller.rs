//! The controller's step at one state, eqs. (34)-(35): the mechanism there, F^B by
//! computed torque, the internal-force problem and its solution warm-started from the
//! previous tick; and the same along the reference motion (the reference check).

#![allow(non_snake_case)]

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::recording::{ReferenceTick, REFERENCE_TIGHTEST};
use crate::error::ProblemError;
use crate::hand::{Hand, HandState};
use crate::mechanics::dynamics::RigidBody;
use crate::problem::solver::{ForceSolver, Outcome, Solution};
use crate::problem::{ConstraintKind, InternalForceProblem};
use crate::sim::task::{computed_torque, Reference};

/// The smallest Table I margin (-sigma, N) of each connection at `y`.
pub(super) fn connection_margins(problem: &InternalForceProblem, y: &DVector<f64>) -> Vec<f64> {
    let mut ws = problem.workspace();
    let mut out = vec![0.0; problem.num_constraints()];
    problem.constraint_values(y, &mut ws, &mut out);
    let mut margins = vec![f64::INFINITY; problem.data().contacts.len()];
    for ((kind, c), s) in problem.constraint_kinds().iter().zip(&out) {
        if matches!(kind, ConstraintKind::MaxForce | ConstraintKind::MinNormal | ConstraintKind::Friction) {
            margins[*c] = margins[*c].min(-s);
        }
    }
    margins
}

/// A compact damped Newton method (backtracking Armijo line search on V, Cholesky of the
/// Hessian), so that this crate can run the closed loop and regenerate the `paper-ellipse`
/// set without depending on `handforce-solvers`. Same algorithm and stopping rule as
/// `newton-ls` (decrement `lambda^2 / 2 <= tolerance max(1, |V|)`).
#[derive(Debug, Clone)]
pub struct DampedNewton {
    /// Relative decrement tolerance (default 1e-12).
    pub tolerance: f64,
    /// Iteration limit (default 100).
    pub max_iterations: usize,
}

impl Default for DampedNewton {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 100 }
    }
}

impl DampedNewton {
    /// Registry-style name.
    pub const NAME: &'static str = "builtin-newton";
}

impl ForceSolver for DampedNewton {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn solve(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Solution {
        let t0 = Instant::now();
        let e = problem.dim();
        let mut y = match start {
            Some(s) if s.len() == e => s.clone(),
            _ => DVector::zeros(e),
        };
        let mut ws = problem.workspace();
        let mut g = DVector::zeros(e);
        let mut H = DMatrix::zeros(e, e);
        let mut outcome = Outcome::MaxIterations;
        let mut iterations = 0;
        for k in 0..=self.max_iterations {
            iterations = k;
            let v = problem.value_grad_hess(&y, &mut ws, &mut g, &mut H);
            if !v.is_finite() {
                outcome = Outcome::NumericalError;
                break;
            }
            let Some(ch) = H.clone().cholesky() else {
                outcome = Outcome::NumericalError;
                break;
            };
            let d = -ch.solve(&g);
            let lambda2 = -g.dot(&d);
            if 0.5 * lambda2 <= self.tolerance * v.abs().max(1.0) {
                outcome = Outcome::Converged;
                break;
            }
            if k == self.max_iterations {
                break;
            }
            let mut t = 1.0;
            loop {
                let trial = &y + &d * t;
                let vt = problem.value(&trial, &mut ws);
                if vt.is_finite() && vt <= v - 1e-4 * t * lambda2 {
                    y = trial;
                    break;
                }
                t *= 0.5;
                if t < 1e-10 {
                    break;
                }
            }
            if t < 1e-10 {
                outcome =
                    if 0.5 * lambda2 <= 1e-8 * v.abs().max(1.0) { Outcome::Converged } else { Outcome::NumericalError };
                break;
            }
        }
        let secs = t0.elapsed().as_secs_f64();
        Solution::assess(Self::NAME, problem, outcome, y, iterations, 0.0, secs)
    }
}

/// One control tick's force distribution, what [`distribute`] returns.
pub(super) struct Distribution {
    pub(super) mech: crate::mechanics::mechanism::Mechanism,
    pub(super) wrench: DVector<f64>,
    pub(super) problem: InternalForceProblem,
    pub(super) sol: Solution,
}

/// Eqs. (34)-(35) at one state: the mechanism at `state`, F^B by computed torque towards
/// `reference` (`accel` its accelerations), the internal-force problem `name`, and its
/// solution warm-started from the previous tick's forces `previous` (projected on this
/// tick's basis E). The closed loop and the reference check both take this path.
#[allow(clippy::too_many_arguments)]
pub(super) fn distribute(
    hand: &Hand,
    bodies: &[RigidBody],
    state: &HandState,
    reference: &HandState,
    accel: &DVector<f64>,
    name: String,
    solver: &mut dyn ForceSolver,
    previous: Option<&DVector<f64>>,
) -> Result<Distribution, ProblemError> {
    let mech = hand.mechanism(state)?;
    let asm = mech.assemble()?;
    let wrench = computed_torque(hand, bodies, state, reference, accel)?;
    let problem = asm.problem(name, &wrench, &hand.settings)?;
    let start = previous.and_then(|f| problem.warm_start_from(f));
    let sol = solver.solve(&problem, start.as_ref());
    Ok(Distribution { mech, wrench, problem, sol })
}

/// [`ReferenceTick`] for every state of `reference` (zero tracking error: the feed-forward
/// wrench only), warm-started from tick to tick.
pub(super) fn reference_distribution(
    hand: &Hand,
    bodies: &[RigidBody],
    reference: &Reference,
    solver: &mut dyn ForceSolver,
    dt: f64,
) -> Result<Vec<ReferenceTick>, ProblemError> {
    let mut out = Vec::with_capacity(reference.states.len());
    let mut previous: Option<DVector<f64>> = None;
    for (k, (state, accel)) in reference.states.iter().zip(&reference.accels).enumerate() {
        let name = format!("{}/reference/{k:04}", hand.name);
        let Distribution { problem, sol, .. } =
            distribute(hand, bodies, state, state, accel, name, solver, previous.as_ref())?;
        out.push(ReferenceTick {
            time: k as f64 * dt,
            status: sol.status,
            min_margin: sol.min_margin,
            tightest: problem.tightest(&sol.y, REFERENCE_TIGHTEST),
        });
        previous = Some(sol.fbar);
    }
    Ok(out)
}
