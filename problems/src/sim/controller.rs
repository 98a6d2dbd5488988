//! The controller's step at one state, eqs. (34)-(35): the mechanism there, F^B by
//! computed torque, the internal-force problem and its solution warm-started from the
//! previous ticks (the predictor, `WarmChain`); and the same along the reference
//! motion (the reference check).

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use super::recording::{ReferenceTick, REFERENCE_TIGHTEST};
use crate::error::ProblemError;
use crate::hand::{Hand, HandState};
use crate::mechanics::dynamics::RigidBody;
use crate::problem::solver::{ForceSolver, Solution, SolveLimits, WarmChain};
use crate::problem::{ConstraintKind, InternalForceProblem};
use crate::sim::task::{computed_torque, Reference};

/// The smallest Table I margin (-sigma, N) of each connection at `y`, and the smallest
/// Table II margin (-nu, N) over the tendons (infinite without tendons).
pub(super) fn connection_margins(problem: &InternalForceProblem, y: &DVector<f64>) -> (Vec<f64>, f64) {
    let mut ws = problem.workspace();
    let mut out = vec![0.0; problem.num_constraints()];
    problem.constraint_values(y, &mut ws, &mut out);
    let mut margins = vec![f64::INFINITY; problem.data().contacts.len()];
    let mut tendons = f64::INFINITY;
    for ((kind, c), s) in problem.constraint_kinds().iter().zip(&out) {
        match kind {
            ConstraintKind::MaxForce | ConstraintKind::MinNormal | ConstraintKind::Friction => {
                margins[*c] = margins[*c].min(-s)
            }
            ConstraintKind::MaxTension | ConstraintKind::MinTension => tendons = tendons.min(-s),
        }
    }
    (margins, tendons)
}

/// Eq. (34) at one state: the mechanism at `state`, F^B by computed torque towards
/// `reference` (`accel` its accelerations) and the internal-force problem `name` of eq. (35)
/// there (unsolved), its basis E turned to the one nearest `previous` (the previous tick's
/// E, if any: [`Distribution::align_basis`](crate::mechanics::distribution::Distribution::align_basis)),
/// as a controller keeps it continuous along the motion. The closed loop and the reference
/// check both take this path.
pub(super) fn tick_problem(
    hand: &Hand,
    bodies: &[RigidBody],
    state: &HandState,
    reference: &HandState,
    accel: &DVector<f64>,
    name: String,
    previous: Option<&DMatrix<f64>>,
) -> Result<(crate::mechanics::mechanism::Mechanism, DVector<f64>, InternalForceProblem), ProblemError> {
    let mech = hand.mechanism(state)?;
    let mut asm = mech.assemble()?;
    if let Some(basis) = previous {
        asm.distribution.align_basis(basis)?;
    }
    let wrench = computed_torque(hand, bodies, state, reference, accel)?;
    let problem = asm.problem(name, &wrench, &hand.settings)?;
    Ok((mech, wrench, problem))
}

/// `solver` on `problem`, warm-started along `chain` (projected on its basis E).
pub(super) fn solve_warm(solver: &mut dyn ForceSolver, problem: &InternalForceProblem, chain: &WarmChain) -> Solution {
    solver.solve_within(problem, chain.start(), &SolveLimits::default())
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
    let mut previous = WarmChain::default();
    let mut basis: Option<DMatrix<f64>> = None;
    for (k, (state, accel)) in reference.states.iter().zip(&reference.accels).enumerate() {
        let name = format!("{}/reference/{k:04}", hand.name);
        let (_, _, problem) = tick_problem(hand, bodies, state, state, accel, name, basis.as_ref())?;
        basis = Some(problem.internal_basis().clone());
        let sol = solve_warm(solver, &problem, &previous);
        out.push(ReferenceTick {
            time: k as f64 * dt,
            status: sol.status,
            min_margin: sol.min_margin,
            tightest: problem.tightest(&sol.y, REFERENCE_TIGHTEST),
        });
        previous.push(sol.fbar);
    }
    Ok(out)
}
