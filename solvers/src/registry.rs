//! Solver lookup by name: the one registry used by every CLI verb and the benches.

use handforce_problems::ForceSolver;
use thiserror::Error;

use crate::clarabel::ClarabelMargin;
use crate::clarabel::ClarabelSocp;
use crate::newton::{NewtonFlow, NewtonLineSearch, NewtonTrustRegion};
#[cfg(feature = "osqp")]
use crate::qp::osqp::OsqpQp;

/// One registered solver.
#[derive(Debug, Clone, Copy)]
pub struct SolverInfo {
    /// Name used on the command line.
    pub name: &'static str,
    /// What it optimises, in one line.
    pub description: &'static str,
    /// Whether it minimises V exactly (and so must agree with the other exact solvers).
    pub exact: bool,
}

/// An unknown solver name.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown solver {name:?} (known: {known})")]
pub struct UnknownSolver {
    /// The name asked for.
    pub name: String,
    /// The names known, comma separated.
    pub known: String,
}

/// Every solver compiled into this build, in listing order.
pub const SOLVERS: &[SolverInfo] = &[
    SolverInfo {
        name: NewtonFlow::NAME,
        description: "the paper's Newton flow, eq. (32), fixed step zeta",
        exact: false,
    },
    SolverInfo {
        name: NewtonLineSearch::NAME,
        description: "damped Newton, backtracking Armijo line search",
        exact: true,
    },
    SolverInfo { name: NewtonTrustRegion::NAME, description: "trust-region Newton, dogleg steps", exact: true },
    SolverInfo {
        name: ClarabelSocp::NAME,
        description: "exact conic form of min V (model notes section 3), Clarabel",
        exact: true,
    },
    SolverInfo {
        name: ClarabelMargin::NAME,
        description: "max-margin SOCP: max s s.t. sigma_i(y) <= -s; certifies infeasibility",
        exact: false,
    },
    #[cfg(feature = "osqp")]
    SolverInfo {
        name: OsqpQp::NAME,
        description: "polyhedral QP (inscribed friction pyramid, minimum squeezing), OSQP",
        exact: false,
    },
];

/// Names of every solver in this build.
pub fn names() -> Vec<&'static str> {
    SOLVERS.iter().map(|s| s.name).collect()
}

/// A fresh solver with default settings.
pub fn create(name: &str) -> Result<Box<dyn ForceSolver>, UnknownSolver> {
    Ok(match name {
        NewtonFlow::NAME => Box::new(NewtonFlow::default()),
        NewtonLineSearch::NAME => Box::new(NewtonLineSearch::default()),
        NewtonTrustRegion::NAME => Box::new(NewtonTrustRegion::default()),
        ClarabelSocp::NAME => Box::new(ClarabelSocp::default()),
        ClarabelMargin::NAME => Box::new(ClarabelMargin::default()),
        #[cfg(feature = "osqp")]
        OsqpQp::NAME => Box::new(OsqpQp::default()),
        _ => return Err(UnknownSolver { name: name.to_string(), known: names().join(", ") }),
    })
}

/// Resolve a `--solver` argument: `all`, one name, or a comma-separated list.
pub fn resolve(spec: &str) -> Result<Vec<&'static str>, UnknownSolver> {
    if spec == "all" {
        return Ok(names());
    }
    spec.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            SOLVERS
                .iter()
                .find(|i| i.name == s)
                .map(|i| i.name)
                .ok_or_else(|| UnknownSolver { name: s.to_string(), known: names().join(", ") })
        })
        .collect()
}
