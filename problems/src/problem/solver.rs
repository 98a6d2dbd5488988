//! The one interface every force-distribution solver implements.
//!
//! It lives here, beside the problem, so that the closed-loop simulator (in this crate) can
//! take any solver without depending on the `handforce-solvers` crate.

use std::fmt;
use std::time::{Duration, Instant};

use nalgebra::DVector;

use crate::alloc_count;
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
    /// Stopped at the iteration limit (the solver's own, or a budget of [`SolveLimits`]).
    MaxIterations,
    /// Stopped at the wall-clock limit of [`SolveLimits::time_limit`]: a failure, charged at
    /// the limit in the bench's aggregates.
    TimeLimit,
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
            Status::TimeLimit => "time_limit",
            Status::NumericalError => "numerical_error",
        }
    }
    /// Every status, in a fixed order.
    pub const ALL: [Status; 6] = [
        Status::Optimal,
        Status::Violated,
        Status::Infeasible,
        Status::MaxIterations,
        Status::TimeLimit,
        Status::NumericalError,
    ];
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
    /// Iteration limit (the solver's own or the budget of [`RunLimits::max_iterations`]).
    MaxIterations,
    /// The wall-clock deadline of [`RunLimits::deadline`] passed.
    TimeLimit,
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
    /// Setup time, seconds: [`ForceSolver::prepare`] (building data, factorisation
    /// structures, workspaces; copying the start) and, when the start was given as the
    /// previous tick's forces ([`Start::Forces`]), their projection on the new basis E, all
    /// timed by [`Harness::solve`].
    pub setup_seconds: f64,
    /// Solve time, seconds: [`ForceSolver::run`], the solver's own iterations from the
    /// prepared start (or from its cold start, which it computes inside this time), timed by
    /// [`Harness::solve`]. The judging of the answer ([`Solution::assess`]) is in neither
    /// time.
    ///
    /// A control tick is therefore `setup_seconds + solve_seconds` (the projection, the
    /// preparation, the iterations), then the judging (untimed, allocating the solution).
    pub solve_seconds: f64,
    /// Time of the work after the answer that prepares the next solve
    /// ([`ForceSolver::prepare_next`]), seconds, timed by [`Harness::solve`]: 0 for solvers
    /// without such work and for solves that needed none. It is not in the answer's latency
    /// (`setup_seconds + solve_seconds`) but it is in the tick's work: a controller's tick
    /// must leave room for it.
    pub after_seconds: f64,
    /// Heap allocations inside [`ForceSolver::run`] and [`ForceSolver::prepare_next`], when the binary counts allocations
    /// ([`crate::alloc_count`]) and the solver says its run is allocation-free
    /// ([`ForceSolver::counts_allocations`]); `None` otherwise.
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
                Outcome::TimeLimit => Status::TimeLimit,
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
            after_seconds: 0.0,
            allocations: None,
            passes: None,
        }
    }
}

/// The usual first half of [`ForceSolver::prepare`] for a solver that keeps its iterate:
/// resize `y` to length e (allocating only when the length changes) and copy `start` into it;
/// `true` when there is no start and the run must start cold.
pub fn take_start(y: &mut DVector<f64>, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> bool {
    if y.len() != problem.dim() {
        *y = DVector::zeros(problem.dim());
    }
    match start.filter(|s| s.len() == problem.dim()) {
        Some(s) => {
            y.copy_from(s);
            false
        }
        None => true,
    }
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// The solver's own cold start.
    Cold,
    /// This y (length e; a y of another length or with a non-finite entry is ignored and the
    /// solve starts cold).
    Y(&'a DVector<f64>),
    /// The previous tick's forces fbar (length N), projected on this problem's basis E
    /// ([`InternalForceProblem::warm_start_into`]) inside the timed setup; cold when the
    /// projection fails.
    Forces(&'a DVector<f64>),
    /// The forces of the previous ticks, extrapolated to this tick and projected like
    /// [`Start::Forces`], inside the timed setup: the predictor of path following. With
    /// `earlier`, the quadratic through the last three, `3 last - 3 before + earlier`;
    /// without it, the secant `2 last - before`. Along a smooth trajectory the optimum's
    /// forces are a smooth function of time, so the quadratic's error is third order in the
    /// tick, the secant's second order and the previous tick's first order. A vector of
    /// another length or with a non-finite entry is left out: `earlier` (then the secant),
    /// `before` (then [`Start::Forces`]`(last)`).
    Predicted {
        /// The previous tick's forces.
        last: &'a DVector<f64>,
        /// The forces of the tick before it.
        before: &'a DVector<f64>,
        /// The forces of the tick before that, when there was one.
        earlier: Option<&'a DVector<f64>>,
    },
}

impl<'a> Start<'a> {
    /// The start along a trajectory from the forces of the previous ticks, the last first:
    /// [`Start::Predicted`] with two or three, [`Start::Forces`] with `last` only,
    /// [`Start::Cold`] without `last`.
    pub fn along(
        last: Option<&'a DVector<f64>>,
        before: Option<&'a DVector<f64>>,
        earlier: Option<&'a DVector<f64>>,
    ) -> Self {
        match (last, before) {
            (Some(last), Some(before)) => Start::Predicted { last, before, earlier },
            (Some(last), None) => Start::Forces(last),
            (None, _) => Start::Cold,
        }
    }
}

/// The forces a solver returned at the last three ticks of a run (the tick just solved,
/// `last`, and the two before): the start of its next solve, [`Start::along`] (the
/// predictor from the third tick on, quadratic from the fourth). Forces that are not finite
/// need no check here: a start from them fails to project and the solve starts cold (the
/// predictor leaves out earlier ticks whose forces are not finite).
#[derive(Debug, Clone, Default)]
pub struct WarmChain {
    last: Option<DVector<f64>>,
    before: Option<DVector<f64>>,
    earlier: Option<DVector<f64>>,
}

impl WarmChain {
    /// A chain whose last tick's forces are `seed` (a tick before the first one solved).
    pub fn seeded(seed: Option<DVector<f64>>) -> Self {
        let mut chain = Self::default();
        if let Some(f) = seed {
            chain.push(f);
        }
        chain
    }

    /// The start of the next tick's solve.
    pub fn start(&self) -> Start<'_> {
        Start::along(self.last.as_ref(), self.before.as_ref(), self.earlier.as_ref())
    }

    /// The forces of the tick just solved.
    pub fn push(&mut self, fbar: DVector<f64>) {
        self.earlier = std::mem::replace(&mut self.before, self.last.replace(fbar));
    }

    /// The forces of the last tick.
    pub fn last(&self) -> Option<&DVector<f64>> {
        self.last.as_ref()
    }
}

impl<'a> From<Option<&'a DVector<f64>>> for Start<'a> {
    fn from(y: Option<&'a DVector<f64>>) -> Self {
        y.map_or(Start::Cold, Start::Y)
    }
}

/// The limits every solve runs under: a wall-clock limit, and optionally an iteration
/// budget below the solver's own limit (a real-time iteration scheme stops each tick's
/// solve after K iterations and carries on with what it returned).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveLimits {
    /// Wall-clock limit of one solve (prepare and run), seconds: finite and > 0.
    /// Default [`SolveLimits::DEFAULT_TIME_LIMIT`].
    pub time_limit: f64,
    /// At most this many iterations (>= 1), on top of the solver's own limit; `None`: the
    /// solver's own limit only.
    pub max_iterations: Option<usize>,
}

impl SolveLimits {
    /// The default wall-clock limit of one solve, seconds: far above any built-in instance
    /// (whose slowest solves take well under a second) and low enough that a run on an
    /// instance at the input limits ([`crate::bounds`]) ends.
    pub const DEFAULT_TIME_LIMIT: f64 = 10.0;

    /// Limits with this time limit (checked) and no iteration budget.
    pub fn with_time_limit(seconds: f64) -> Result<Self, LimitsError> {
        let limits = Self { time_limit: seconds, ..Self::default() };
        limits.validate().map(|()| limits)
    }

    /// Check the limits: a time limit finite and > 0, a budget >= 1.
    pub fn validate(&self) -> Result<(), LimitsError> {
        if !(self.time_limit.is_finite() && self.time_limit > 0.0) {
            return Err(LimitsError::TimeLimit(self.time_limit));
        }
        if self.max_iterations == Some(0) {
            return Err(LimitsError::Budget);
        }
        Ok(())
    }
}

impl Default for SolveLimits {
    fn default() -> Self {
        Self { time_limit: Self::DEFAULT_TIME_LIMIT, max_iterations: None }
    }
}

/// Limits out of range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LimitsError {
    /// The time limit is not finite and > 0.
    #[error("time limit must be a finite number of seconds > 0, found {0}")]
    TimeLimit(f64),
    /// An iteration budget of 0.
    #[error("an iteration budget must be at least 1")]
    Budget,
}

/// The wall clock of one solve, started by [`Harness::solve`] before
/// [`ForceSolver::prepare`]; solvers check it between iterations (reading the clock
/// allocates nothing) or hand [`Deadline::remaining`] to a library's own time limit.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    start: Instant,
    limit: Duration,
}

impl Deadline {
    /// A deadline `seconds` from now (a non-finite or negative limit is taken as 0: expired).
    pub fn after(seconds: f64) -> Self {
        let limit = Duration::try_from_secs_f64(seconds).unwrap_or(Duration::ZERO);
        Self { start: Instant::now(), limit }
    }

    /// Whether the limit has passed.
    #[inline]
    pub fn expired(&self) -> bool {
        self.start.elapsed() >= self.limit
    }

    /// Time left, seconds (0 once expired).
    pub fn remaining(&self) -> f64 {
        self.limit.saturating_sub(self.start.elapsed()).as_secs_f64()
    }
}

/// What [`ForceSolver::run`] works under: the deadline of the solve and the iteration budget.
#[derive(Debug, Clone, Copy)]
pub struct RunLimits {
    /// The wall clock of this solve.
    pub deadline: Deadline,
    /// At most this many iterations, on top of the solver's own limit.
    pub max_iterations: Option<usize>,
}

impl RunLimits {
    /// The smaller of `own` (the solver's iteration limit) and the budget.
    pub fn iterations(&self, own: usize) -> usize {
        self.max_iterations.map_or(own, |b| b.min(own))
    }
}

/// How [`ForceSolver::run`] ended, before the answer is judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    /// How the solver's own iteration ended.
    pub outcome: Outcome,
    /// Iterations of its main loop (summed over passes).
    pub iterations: usize,
    /// Runs of an inner method behind the answer ([`Solution::passes`]), for solvers that
    /// solve in passes; `None` otherwise.
    pub passes: Option<usize>,
}

impl Run {
    /// A run of one loop.
    pub fn new(outcome: Outcome, iterations: usize) -> Self {
        Self { outcome, iterations, passes: None }
    }
}

/// A force-distribution solver: given an internal-force problem (and optionally a starting
/// y, e.g. the previous control tick's), choose y.
///
/// A solver implements three steps and never times itself: [`Self::prepare`] (build what
/// the run needs, copy the start), [`Self::run`] (iterate under the limits) and
/// [`Self::y`] (the answer). [`Harness::solve`] is the one place that runs them: it times
/// prepare as `setup_seconds` and run as `solve_seconds`, counts the allocations of run,
/// enforces the time limit and judges the answer with [`Solution::assess`];
/// [`Self::solve`] and [`Self::solve_within`] call it.
///
/// `&mut self` lets an implementation keep its workspace between calls, so a control loop
/// that solves one problem per tick allocates only when the dimensions change.
pub trait ForceSolver {
    /// Registry name, e.g. `newton-ls`.
    fn name(&self) -> &str;

    /// Build what [`Self::run`] needs for `problem` and take `start` (a y of length e with
    /// finite entries; solvers that cannot warm start ignore its values). Timed as setup.
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>);

    /// Iterate on the problem given to the last [`Self::prepare`] until the solver's
    /// stopping test, its iteration limit or the budget of `limits`, or the deadline of
    /// `limits`: checked between iterations, or handed to the library's own time limit.
    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run;

    /// The answer of the last [`Self::run`] (length e).
    fn y(&self) -> &DVector<f64>;

    /// Work after the answer of the last [`Self::run`] that prepares the next solve and
    /// leaves this answer as it is: a control loop runs it once the command is out, so that
    /// it is not in the answer's latency (the Newton solvers form the kept factor of H again
    /// here when the last solve forgot a stale one: `Newton::refresh_in_place` in
    /// `handforce-solvers`). [`Harness::solve`] runs it after the judging's inputs are taken
    /// and times it as [`Solution::after_seconds`]. Returns whether it did any work. Bounded
    /// (at most one solve's worth), allocation-free for solvers that count allocations.
    /// Default: nothing.
    fn prepare_next(&mut self, _problem: &InternalForceProblem) -> bool {
        false
    }

    /// Save what the solver carries from one solve to the next beyond the start it is given
    /// (the Newton solvers' kept factor of H), for [`Self::restore_state`]: a benchmark that
    /// repeats one tick saves before the repeats and restores before each, so that a repeat
    /// starts from what the previous tick left, not from what its own earlier repeat left.
    /// Default: nothing to save. Outside the timed solve; may allocate.
    fn save_state(&mut self) {}

    /// Return to the state of the last [`Self::save_state`] (nothing when none was saved).
    fn restore_state(&mut self) {}

    /// Whether [`Self::run`] is meant to allocate nothing, so that its allocations are worth
    /// reporting ([`Solution::allocations`]). Default `false`.
    fn counts_allocations(&self) -> bool {
        false
    }

    /// Solve `problem` from `start` under the default [`SolveLimits`] ([`Harness::solve`]).
    fn solve(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Solution {
        Harness::new(SolveLimits::default()).solve(self, problem, start.into())
    }

    /// Solve `problem` from `start` under `limits` ([`Harness::solve`]).
    fn solve_within(&mut self, problem: &InternalForceProblem, start: Start<'_>, limits: &SolveLimits) -> Solution {
        Harness::new(*limits).solve(self, problem, start)
    }
}

/// The forces of [`Start::Predicted`]: `3 last - 3 before + earlier`, or `2 last - before`
/// without a usable `earlier`, written into `out` (resized only when its length differs), or
/// `last` itself without a usable `before` (usable: the length of `last`, every entry finite).
fn predict<'a>(
    out: &'a mut DVector<f64>,
    last: &'a DVector<f64>,
    before: &DVector<f64>,
    earlier: Option<&DVector<f64>>,
) -> &'a DVector<f64> {
    let usable = |v: &DVector<f64>| v.len() == last.len() && v.as_slice().iter().all(|x| x.is_finite());
    if !usable(before) {
        return last;
    }
    if out.len() != last.len() {
        *out = DVector::zeros(last.len());
    }
    out.copy_from(last);
    match earlier.filter(|v| usable(v)) {
        Some(earlier) => {
            out.axpy(-3.0, before, 3.0);
            *out += earlier;
        }
        None => out.axpy(-1.0, before, 2.0),
    }
    out
}

/// The one place a solve is run and timed: prepare (with the warm-start projection, as
/// setup), run (as solve, its allocations counted, under the limits), the work for the next
/// solve (as after, its allocations counted too), then the judging.
/// Keeps the projection's scratch, so a control loop that reuses it allocates nothing but
/// the returned solution.
#[derive(Debug, Clone)]
pub struct Harness {
    limits: SolveLimits,
    y0: DVector<f64>,
    /// The predicted forces of [`Start::Predicted`].
    predicted: DVector<f64>,
}

impl Harness {
    /// A harness that runs every solve under `limits`.
    pub fn new(limits: SolveLimits) -> Self {
        Self { limits, y0: DVector::zeros(0), predicted: DVector::zeros(0) }
    }

    /// The limits of every solve.
    pub fn limits(&self) -> &SolveLimits {
        &self.limits
    }

    /// Run `solver` on `problem` from `start`: the deadline starts, then
    /// [`ForceSolver::prepare`] (with the projection of [`Start::Forces`], or the prediction
    /// and projection of [`Start::Predicted`]) is timed as
    /// `setup_seconds`, [`ForceSolver::run`] as `solve_seconds` with its allocations counted,
    /// [`ForceSolver::prepare_next`] as `after_seconds`, and the answer (taken before
    /// `prepare_next`) is judged by [`Solution::assess`].
    pub fn solve<S: ForceSolver + ?Sized>(
        &mut self,
        solver: &mut S,
        problem: &InternalForceProblem,
        start: Start<'_>,
    ) -> Solution {
        let deadline = Deadline::after(self.limits.time_limit);
        let t0 = Instant::now();
        let forces = match start {
            Start::Forces(last) => Some(last),
            Start::Predicted { last, before, earlier } => Some(predict(&mut self.predicted, last, before, earlier)),
            Start::Cold | Start::Y(_) => None,
        };
        let y0 = match (start, forces) {
            (Start::Y(y), _) => Some(y),
            (_, Some(fbar)) => {
                if self.y0.len() != problem.dim() {
                    self.y0 = DVector::zeros(problem.dim());
                }
                problem.warm_start_into(fbar, &mut self.y0).then_some(&self.y0)
            }
            (_, None) => None,
        };
        let y0 = y0.filter(|y| y.len() == problem.dim() && y.as_slice().iter().all(|v| v.is_finite()));
        solver.prepare(problem, y0);
        let setup = t0.elapsed().as_secs_f64();
        let limits = RunLimits { deadline, max_iterations: self.limits.max_iterations };
        let before = alloc_count::allocations();
        let t1 = Instant::now();
        let run = solver.run(problem, &limits);
        let solve = t1.elapsed().as_secs_f64();
        let mut allocations = alloc_count::allocations() - before;
        let y = solver.y().clone();
        let before = alloc_count::allocations();
        let t2 = Instant::now();
        let after = if solver.prepare_next(problem) { t2.elapsed().as_secs_f64() } else { 0.0 };
        allocations += alloc_count::allocations() - before;
        let mut sol = Solution::assess(solver.name(), problem, run.outcome, y, run.iterations, setup, solve);
        sol.after_seconds = after;
        sol.passes = run.passes;
        if solver.counts_allocations() && alloc_count::is_counting() {
            sol.allocations = Some(allocations);
        }
        sol
    }
}
