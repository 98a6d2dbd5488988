//! `newton-flow`: the paper's Newton-Raphson flow, eq. (32), `ydot = -zeta H^-1 g`,
//! discretised with a unit time step: `y+ = y - zeta H^-1 g`.

use nalgebra::DVector;

use handforce_problems::InternalForceProblem;

use super::super::{NewtonPoint, NewtonWorkspace, Step, StepRule};
use crate::settings::{positive, SettingsError};

/// The paper's method (section IV, eq. 32; remark at the end of section V.B): a fixed step
/// `zeta` along the Newton direction.
///
/// With a fixed step the iteration contracts the error by about `1 - zeta` per step near
/// y*; it has no globalisation, so it converges only for small enough zeta and, as the
/// paper warns, only to a neighbourhood of the optimal grasp. Measured on the built-in
/// sets: zeta = 0.5 converges on every feasible instance but cycles without converging on
/// heavily overloaded ones (`sphere3/infeasible-01..03`, `finger/infeasible-*`, where the
/// barrier's curvature jumps by 1e8 between its two branches); zeta = 0.3 still fails on
/// three of them, zeta = 0.1 converges on all in about 90-260 iterations. Hence the
/// default 0.1, with a decrement tolerance of 1e-9 and 500 iterations. **Documented
/// neighbourhood:** on `Converged` the Newton decrement satisfies
/// `lambda^2 / 2 <= tolerance * max(1, |V|)`, hence for a locally quadratic V,
/// `V(y) - V* <= tolerance * max(1, |V|)` (1e-9 relative by default, against 1e-12 for
/// `newton-ls` and `newton-tr`). The test suite checks
/// `V(y) - V* <= 10 * tolerance * max(1, |V*|)` against the exact solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedStep {
    /// The fixed step zeta of eq. (32), in (0, 1]. Default 0.1.
    pub zeta: f64,
}

impl Default for FixedStep {
    fn default() -> Self {
        Self { zeta: 0.1 }
    }
}

impl StepRule for FixedStep {
    type State = ();

    fn validate(&self) -> Result<(), SettingsError> {
        positive("zeta", self.zeta)?;
        if self.zeta > 1.0 {
            return Err(SettingsError::new("zeta", format!("must be in (0, 1], found {}", self.zeta)));
        }
        Ok(())
    }

    fn start(&self) {}

    fn step(
        &self,
        _: &mut (),
        ws: &mut NewtonWorkspace,
        _: &InternalForceProblem,
        y: &mut DVector<f64>,
        _: NewtonPoint,
    ) -> Step {
        y.axpy(self.zeta, &ws.d, 1.0);
        Step::Taken
    }

    fn describe(&self) -> Vec<(&'static str, String)> {
        vec![("zeta", self.zeta.to_string())]
    }

    /// Only the undamped flow (zeta = 1) is Newton's method with full steps.
    fn takes_full_steps(&self) -> bool {
        self.zeta == 1.0
    }
}
