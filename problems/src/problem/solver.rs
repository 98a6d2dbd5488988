//! The one interface every force-distribution solver implements.
//!
//! It lives here, beside the problem, so that the closed-loop simulator (in this crate) can
//! take any solver without depending on the `handforce-solvers` crate.

use std::fmt;

use nalgebra::DVector;

use crate::problem::InternalForceProblem;

/// Final status of a solve (the `status` key of `solve --json`, in snake case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Converged, and every true constraint (no kappa) holds at the returned y.
    Optimal,
    /// Converged to the minimiser of what the solver optimises, but a constraint is violated there.
    Violated,
    /// Certified: no y satisfies the constraints.
    Infeasible,
    /// Stopped at the iteration limit.
    MaxIterations,
    /// Factorisation failure, NaN, or a conic solver that gave up.
    NumericalError,
}

impl Status {
    /// The lower-case name used in JSON and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Violated => "violated",
            Status::Infeasible => "infeasible",
            Status::MaxIterations => "max_iterations",
            Status::NumericalError => "numerical_error",
        }
    }
    /// Every status, in a fixed order.
    pub const ALL: [Status; 5] =
        [Status::Optimal, Status::Violated, Status::Infeasible, Status::MaxIterations, Status::NumericalError];
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a solver's own iteration ended, before the constraints are checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The solver's stopping test passed.
    Converged,
    /// The solver certified that the constraints cannot hold.
    Infeasible,
    /// Iteration limit.
    MaxIterations,
    /// Numerical failure.
    NumericalError,
}

/// Result of one solve. `objective` is always V at the returned `y` (eq. 30), whatever the
/// solver optimised internally, so that every solver is judged by the same yardstick.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Registry name of the solver.
    pub solver: String,
    /// Final status.
    pub status: Status,
    /// The free vector y (length e).
    pub y: DVector<f64>,
    /// fbar = f_p + E y (contact forces, then tendon tensions).
    pub fbar: DVector<f64>,
    /// V(y).
    pub objective: f64,
    /// Worst violation of the true constraints (no kappa), >= 0.
    pub max_violation: f64,
    /// Smallest margin -sigma over all constraints.
    pub min_margin: f64,
    /// Iterations of the solver's main loop.
    pub iterations: usize,
    /// Setup time (building data, factorisation structures, workspaces; copying the
    /// start), seconds.
    pub setup_seconds: f64,
    /// Solve time, seconds: the solver's own iterations from the given start (or from its
    /// cold start, which it computes inside this time). Neither time includes the caller's
    /// warm-start projection ([`InternalForceProblem::warm_start_into`], about
    /// `2 N e + 2 e^2` flops) nor the judging of the answer in [`Solution::assess`].
    ///
    /// A control tick is therefore: the projection (the caller's), `setup_seconds`,
    /// `solve_seconds`, then the judging (untimed, allocating the solution). `handforce
    /// bench --warm` times the projection itself and adds it to the row's `setup_seconds`, so
    /// that a warm row's `setup_seconds + solve_seconds` is everything a tick costs before
    /// the judging.
    pub solve_seconds: f64,
    /// Heap allocations inside the timed solve, when the solver counts them and the binary
    /// counts allocations (`handforce_solvers::alloc_count`); `None` otherwise.
    pub allocations: Option<u64>,
    /// Runs of the solver's inner method behind this answer, for solvers that solve in
    /// passes (`clarabel-socp`: the estimate pass and the rescaled tight passes; 1 for the
    /// other Clarabel solvers; `iterations` is then summed over the passes); `None` for
    /// solvers with one loop.
    pub passes: Option<usize>,
}

impl Solution {
    /// Build a solution from a solver's raw result: evaluates V, violation and margin with the
    /// problem's own evaluator and maps `Converged` to `Optimal` only when no true constraint
    /// is violated at `y` (otherwise `Violated`). A non-finite `y` is a `NumericalError`.
    pub fn assess(
        solver: &str,
        problem: &InternalForceProblem,
        outcome: Outcome,
        y: DVector<f64>,
        iterations: usize,
        setup_seconds: f64,
        solve_seconds: f64,
    ) -> Self {
        let finite = y.iter().all(|v| v.is_finite());
        let a = problem.assess(&y);
        let status = if !finite || !a.objective.is_finite() {
            Status::NumericalError
        } else {
            match outcome {
                Outcome::Converged if a.max_violation > 0.0 => Status::Violated,
                Outcome::Converged => Status::Optimal,
                Outcome::Infeasible => Status::Infeasible,
                Outcome::MaxIterations => Status::MaxIterations,
                Outcome::NumericalError => Status::NumericalError,
            }
        };
        let fbar = problem.fbar(&y);
        Self {
            solver: solver.to_string(),
            status,
            y,
            fbar,
            objective: a.objective,
            max_violation: a.max_violation,
            min_margin: a.min_margin,
            iterations,
            setup_seconds,
            solve_seconds,
            allocations: None,
            passes: None,
        }
    }
}

/// A force-distribution solver: given an internal-force problem (and optionally a starting
/// y, e.g. the previous control tick's), choose y.
///
/// `&mut self` lets an implementation keep its workspace between calls, so a control loop
/// that solves one problem per tick allocates only when the dimensions change.
///
/// A control loop's tick is: the warm start `y0` from the previous tick's forces
/// ([`InternalForceProblem::warm_start_into`], allocation-free, timed by the caller: it is in
/// neither of the solution's times), then `solve(problem, Some(&y0))`, whose
/// `setup_seconds` and `solve_seconds` say where the solver's own time went.
pub trait ForceSolver {
    /// Registry name, e.g. `newton-ls`.
    fn name(&self) -> &str;
    /// Solve `problem`, starting from `start` when given (solvers that cannot warm start ignore it).
    fn solve(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Solution;
}
