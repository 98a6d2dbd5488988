//! `newton-flow`: the paper's Newton-Raphson flow, eq. (32), `ydot = -zeta H^-1 g`,
//! discretised with a unit time step: `y+ = y - zeta H^-1 g`.

use nalgebra::DVector;

use handforce_problems::InternalForceProblem;

use super::{impl_force_solver, iterate, NewtonReport, NewtonWorkspace, Step};

/// Settings of [`NewtonFlow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowSettings {
    /// The fixed step zeta of eq. (32), in (0, 1]. Default 0.1.
    pub zeta: f64,
    /// Stop when `lambda^2 / 2 <= tolerance * max(1, |V|)`. Default 1e-9.
    pub tolerance: f64,
    /// Iteration limit. Default 500.
    pub max_iterations: usize,
}

impl Default for FlowSettings {
    fn default() -> Self {
        Self { zeta: 0.1, tolerance: 1e-9, max_iterations: 500 }
    }
}

/// The paper's method (section IV, eq. 32; remark at the end of section V.B).
///
/// With a fixed step the iteration contracts the error by about `1 - zeta` per step near
/// y*; it has no globalisation, so it converges only for small enough zeta and, as the
/// paper warns, only to a neighbourhood of the optimal grasp. Measured on the built-in
/// sets: zeta = 0.5 converges on every feasible instance but cycles without converging on
/// heavily overloaded ones (`sphere3/infeasible-01..03`, `finger/infeasible-*`, where the
/// barrier's curvature jumps by 1e8 between its two branches); zeta = 0.3 still fails on
/// three of them, zeta = 0.1 converges on all in about 90-260 iterations. Hence the
/// default 0.1. **Documented neighbourhood:**
/// on `Converged` the Newton decrement satisfies `lambda^2 / 2 <= tolerance * max(1, |V|)`,
/// hence for a locally quadratic V, `V(y) - V* <= tolerance * max(1, |V|)` (1e-9 relative by
/// default, against 1e-12 for `newton-ls` and `newton-tr`). The test suite checks
/// `V(y) - V* <= 10 * tolerance * max(1, |V*|)` against the exact solvers.
#[derive(Debug, Clone, Default)]
pub struct NewtonFlow {
    /// Settings.
    pub settings: FlowSettings,
    workspace: Option<NewtonWorkspace>,
}

impl NewtonFlow {
    /// Registry name.
    pub const NAME: &'static str = "newton-flow";

    /// A flow with the given settings.
    pub fn new(settings: FlowSettings) -> Self {
        Self { settings, workspace: None }
    }

    /// Iterate from `y` (overwritten with the result). Allocates nothing.
    pub fn solve_in_place(
        settings: &FlowSettings,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
    ) -> NewtonReport {
        let zeta = settings.zeta;
        iterate(settings.tolerance, settings.max_iterations, ws, problem, y, |ws, y, _| {
            y.axpy(zeta, &ws.d, 1.0);
            Step::Taken
        })
    }
}

impl_force_solver!(NewtonFlow);
