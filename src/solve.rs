//! `handforce solve`: every named solver on every instance, cold, one [`Solution`] each.

use handforce_problems::{InternalForceProblem, Solution, SolveLimits, Start};
use handforce_solvers::registry::Registry;

use crate::Error;

/// Solve every problem with every solver of `solvers` (registry names, already resolved),
/// cold, under `limits`, in instance-major order, handing each answer to `each` as it comes (an error from `each`,
/// e.g. a closed stdout, stops the run).
pub fn solve_all(
    problems: &[InternalForceProblem],
    solvers: &[&str],
    registry: &Registry,
    limits: &SolveLimits,
    mut each: impl FnMut(&InternalForceProblem, &Solution) -> Result<(), Error>,
) -> Result<(), Error> {
    let mut made = solvers.iter().map(|n| registry.create(n)).collect::<Result<Vec<_>, _>>()?;
    for p in problems {
        for s in made.iter_mut() {
            each(p, &s.solve_within(p, Start::Cold, limits))?;
        }
    }
    Ok(())
}
