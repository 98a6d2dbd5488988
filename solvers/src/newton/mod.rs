//! The Newton family: one Newton loop over a step rule, minimising the barrier cost V(y) of
//! eq. (30) with the one evaluator `InternalForceProblem::value_grad_hess`.
//!
//! | name | type | step rule | converges to |
//! |---|---|---|---|
//! | `newton-flow` | [`NewtonFlow`] | [`FixedStep`]: the paper's eq. (32) discretised, `y+ = y - zeta H^-1 g` | a neighbourhood of y* |
//! | `newton-ls` | [`NewtonLineSearch`] | [`Armijo`]: backtracking line search | y* (quadratically near it) |
//! | `newton-tr` | [`NewtonTrustRegion`] | [`Dogleg`]: trust region with the dogleg subproblem | y* |
//!
//! As in argmin, the loop ([`Newton`]) is generic and the step rule is a small type of its
//! own ([`StepRule`]): the loop evaluates V, g, H and the Newton direction, stops on the
//! decrement test or the iteration limit, and otherwise asks the rule to move `y`. One
//! iteration is one step attempt (an accepted step, or a trust-region step the rule
//! rejected; with the full-step stop below, the full step and its chord steps); a rejected
//! step keeps the evaluation it was computed from.
//!
//! Every variant stops on the Newton decrement: `lambda^2 / 2 = g^T H^-1 g / 2 <=
//! tolerance * max(1, |V|)`. For a locally quadratic V, `lambda^2 / 2` equals `V(y) - V*`,
//! so the tolerance is a relative optimality gap.
//!
//! **The full-step stop** ([`NewtonSettings::full_step_stop`], on by default for the rules
//! that take full steps near y*: newton-ls and newton-tr). Once `lambda^2 / 2 <=`
//! [`FULL_STEP_WINDOW`]` * max(1, |V|)`, the loop first tries the full step `y + d` itself and
//! stops there, without evaluating H again, when V and g at `y + d` certify
//! `V(y + d) - V* <= tolerance * max(1, |V(y + d)|)`; when they do not yet, it may take up to
//! three chord steps `z+ = z - H(y)^-1 g(z)` on the same factor and stop at the first point
//! certified (the bound and its derivation: [`NewtonWorkspace`]'s `full_step`); otherwise the
//! step rule moves y as before. These steps belong to the iteration whose factor they use:
//! an iteration is one Newton system (one evaluation of V, g and H and its factor) and the
//! steps taken on it. A warm tick then costs one evaluation of V, g and H plus one of V and g
//! instead of two or three of each.
//!
//! **The kept factor** ([`NewtonSettings::reuse_factor`], [`ReuseFactor`]; on by default for
//! newton-ls and newton-tr as [`ReuseFactor::SameBasis`]). The workspace keeps the factor of
//! H from its last evaluation. A warm solve (the previous tick's answer or the predictor's)
//! first evaluates V and g only, takes the chord step on that kept factor `H_o` and runs the
//! full-step certificate on it, the mismatch between `H_o` and the moved problem's H
//! entering its estimate of the quadratic region (the argument: [`NewtonWorkspace`]'s
//! `reused_factor_step`). Certified, the tick is one iteration with no evaluation of H
//! (`NewtonInfo::evaluations` 0); otherwise the loop starts as before from the same y, and
//! its first evaluation makes the kept factor fresh again. A solve certified on a factor
//! grown stale ([`KEPT_FACTOR_REFRESH`]) forgets it, and the work after its answer
//! ([`Newton::refresh_in_place`], [`ForceSolver::prepare_next`]: what a controller runs once
//! the command is out, timed by the harness as `after_seconds`) forms H at that answer, so
//! that the next tick again starts on a kept factor: the evaluation of H leaves the
//! answer's latency for the time between ticks. The cold start forgets it. `H_o`
//! is in the coordinates of the basis it was formed in: [`ReuseFactor::SameBasis`] uses it
//! as it is when the basis moved by at most [`BASIS_DRIFT`] since (the recorded sets' bases
//! are aligned along the motion: `Distribution::align_basis` in `handforce-problems`), and
//! forms H at once otherwise; [`ReuseFactor::ChangeOfBasis`] carries it over by
//! `T = E_o^T E`, for any bases, at the cost of products with the bases that eat most of
//! the saving. Measured: `examples/kept_factor.rs` and the README.
//!
//! **The cold continuation** ([`NewtonSettings::cold_continuation`], on by default for
//! newton-ls and newton-tr). A cold start that violates a limit by `w` newtons sits in the
//! barrier's quadratic extension, whose curvature `3 / kappa^4` is 3e8 per violated limit at
//! the paper's kappa = 0.01 N: each Newton step there fixes the limits it sees and overshoots
//! the others. The solve therefore begins on V with the softer barrier of margin `kappa' =`
//! [`CONTINUATION_FRACTION`]` w` and switches to the problem's own for good once every margin
//! exceeds kappa' (where the two barriers are the same `1/(2 s^2)`, so V, g and H are the
//! problem's and nothing is evaluated again), or once the softer V is minimised with a
//! margin still below kappa' (then y is evaluated again). Only the path changes: the stopping
//! test, the full-step stop and the reported V are always the problem's.
//! `tests/agreement.rs` checks the same status and V with and without it on the built-in sets.
//!
//! Settings are checked when a solver is built ([`Newton::new`]): a NaN or non-positive
//! tolerance, zero iterations, a backtracking factor outside (0, 1), ... are a
//! [`SettingsError`], not a loop that never ends.
//!
//! Each solver keeps its workspace between calls. Its [`ForceSolver::prepare`] builds the
//! workspace when the problem's structure changed and copies the start; its
//! [`ForceSolver::run`] iterates, checking the deadline and the iteration budget of
//! [`RunLimits`] between iterations, and allocates nothing, ever (`prepare` allocates nothing
//! on a problem of the same structure as the previous one): `tests/allocations.rs` counts
//! every heap allocation ([`handforce_problems::alloc_count`]) to prove it, for the three
//! variants, cold and warm, on every built-in set. The harness
//! ([`handforce_problems::Harness`]) times both.

pub mod linalg;
mod rules;
mod workspace;

use std::fmt::Debug;

use nalgebra::DVector;

use handforce_problems::{take_start, ForceSolver, InternalForceProblem, Outcome, Run, RunLimits};

pub use rules::{Armijo, Dogleg, FixedStep};
pub use workspace::{NewtonWorkspace, BASIS_DRIFT, CONTINUATION_FRACTION, KEPT_FACTOR_REFRESH};

use crate::registry::Registered;
use crate::settings::{at_least_one, positive, SettingsError};

/// What one Newton evaluation found at the current y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonPoint {
    /// V(y).
    pub value: f64,
    /// Newton decrement squared, `lambda^2 = g^T H^-1 g`.
    pub lambda2: f64,
}

/// What a step rule did with the Newton direction `ws.d` at the current point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// `y` was moved: evaluate again.
    Taken,
    /// `y` was left where it was (a trust-region step that failed its ratio test); the
    /// evaluation stays valid.
    Rejected,
    /// Stop here with this outcome.
    Stop(Outcome),
}

/// How a Newton variant moves along (or around) the Newton direction: argmin's line-search
/// conditions and trust-region subproblems, as one small trait. A rule is the method's step
/// only: the solver it makes, with its name and default settings, is
/// [`NewtonFlow`], [`NewtonLineSearch`] or [`NewtonTrustRegion`].
pub trait StepRule: Debug + Default + Clone + Copy + PartialEq + Send + Sync + 'static {
    /// State carried across the iterations of one solve (a trust-region radius), fresh
    /// for every solve.
    type State;
    /// Check the rule's parameters.
    fn validate(&self) -> Result<(), SettingsError>;
    /// The state at the start of a solve.
    fn start(&self) -> Self::State;
    /// Move `y` given the evaluation `point` at it (g, H, its factor and the direction
    /// `d = -H^-1 g` are in `ws`). May use `ws.trial`, `ws.p` and `ws.cost` as scratch.
    fn step(
        &self,
        state: &mut Self::State,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        point: NewtonPoint,
    ) -> Step;
    /// The parameters as `name = value` pairs, for settings tables.
    fn describe(&self) -> Vec<(&'static str, String)>;
    /// Whether the rule, near y*, moves y by the full Newton step `y + d` when that
    /// decreases V (Armijo: its first trial; dogleg: once `||d|| <= Delta`; a fixed step only
    /// with zeta = 1): the rules for which [`NewtonSettings::full_step_stop`] may take that
    /// step in their place.
    fn takes_full_steps(&self) -> bool {
        true
    }
}

/// Whether and how a warm solve starts from the factor of H that the workspace kept from the
/// last solve that formed it ([`NewtonSettings::reuse_factor`]; the argument: the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReuseFactor {
    /// Every solve forms H (the default of newton-flow, whose fixed step takes no full step).
    #[default]
    Off,
    /// The kept factor, carried into the new problem's coordinates by `T = E_o^T E`
    /// ([`InternalForceProblem::change_of_basis`]): for any bases, at the cost of two
    /// products with the bases per use.
    ChangeOfBasis,
    /// The kept factor as it is, when the basis E moved by at most [`BASIS_DRIFT`] since it
    /// was formed (a caller whose basis varies continuously from solve to solve, as the
    /// recorded sets' do); otherwise the solve forms H at once (a basis computed afresh,
    /// which turns and flips sign, would fail the certificate and waste the try). The
    /// default of newton-ls and newton-tr.
    SameBasis,
}

/// Settings of a Newton solver: the stopping test and the step rule's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings<R> {
    /// Stop when `lambda^2 / 2 <= tolerance * max(1, |V|)` (finite, > 0).
    pub tolerance: f64,
    /// Iteration limit (>= 1).
    pub max_iterations: usize,
    /// Near y* (`lambda^2 / 2 <= FULL_STEP_WINDOW max(1, |V|)`), try the full Newton step
    /// first and stop after it without a new Hessian when V and g there certify the
    /// tolerance (see the module docs). Applies only when the rule
    /// [takes full steps](StepRule::takes_full_steps). Default `true`.
    pub full_step_stop: bool,
    /// A cold solve from a start that violates a limit begins with the softer barrier of
    /// margin `CONTINUATION_FRACTION x` the worst violation and switches to the problem's
    /// once every margin exceeds it (see the module docs). Default `true` for newton-ls and
    /// newton-tr, `false` for newton-flow (the paper's path as published).
    pub cold_continuation: bool,
    /// Whether a warm solve on a workspace that kept the unshifted factor of its last
    /// evaluation (the previous control tick's) first tries to certify a chord step on that
    /// factor, without evaluating H (see the module docs), and how the factor is carried
    /// into the new problem's coordinates. Applies only with `full_step_stop` and a rule that
    /// [takes full steps](StepRule::takes_full_steps). Default [`ReuseFactor::SameBasis`] for
    /// newton-ls and newton-tr, [`ReuseFactor::Off`] for newton-flow.
    pub reuse_factor: ReuseFactor,
    /// The step rule.
    pub rule: R,
}

impl Default for FlowSettings {
    /// Decrement tolerance 1e-9, 500 iterations, zeta 0.1 ([`FixedStep`]).
    fn default() -> Self {
        Self {
            tolerance: 1e-9,
            max_iterations: 500,
            full_step_stop: true,
            cold_continuation: false,
            reuse_factor: ReuseFactor::Off,
            rule: FixedStep::default(),
        }
    }
}

impl Default for LineSearchSettings {
    /// Decrement tolerance 1e-12, 100 iterations, the full-step stop ([`Armijo`]).
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 100,
            full_step_stop: true,
            cold_continuation: true,
            reuse_factor: ReuseFactor::SameBasis,
            rule: Armijo::default(),
        }
    }
}

impl Default for TrustRegionSettings {
    /// Decrement tolerance 1e-12, 200 iterations, accepted and rejected steps, the full-step
    /// stop ([`Dogleg`]).
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 200,
            full_step_stop: true,
            cold_continuation: true,
            reuse_factor: ReuseFactor::SameBasis,
            rule: Dogleg::default(),
        }
    }
}

impl<R: StepRule> NewtonSettings<R> {
    /// Check every setting (see [`Newton::new`]).
    pub fn validate(&self) -> Result<(), SettingsError> {
        positive("tolerance", self.tolerance)?;
        at_least_one("max_iterations", self.max_iterations)?;
        self.rule.validate()
    }

    /// Whether a warm solve tries the kept factor: [`Self::reuse_factor`] on, with the
    /// full-step stop and a rule that takes full steps (the certificate it runs).
    pub fn keeps_factor(&self) -> bool {
        self.reuse_factor != ReuseFactor::Off && self.full_step_stop && self.rule.takes_full_steps()
    }

    /// Every setting as `name = value` pairs, stopping test first.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let mut out = vec![
            ("stop", format!("lambda^2/2 <= {:e} max(1, |V|)", self.tolerance)),
            ("max_iterations", self.max_iterations.to_string()),
        ];
        if self.full_step_stop && self.rule.takes_full_steps() {
            out.push(("full_step_stop", "certified V - V* after a full step and up to 3 chord steps".to_string()));
            match self.reuse_factor {
                ReuseFactor::Off => {}
                ReuseFactor::ChangeOfBasis => {
                    out.push(("reuse_factor", "warm: first the certificate on the kept factor, T^T H_o T".into()))
                }
                ReuseFactor::SameBasis => {
                    out.push(("reuse_factor", "warm: first the certificate on the kept factor, H_o".into()))
                }
            }
        }
        if self.cold_continuation {
            let text = format!(
                "cold: kappa' = {CONTINUATION_FRACTION} x the start's worst violation until every margin > kappa'"
            );
            out.push(("cold_continuation", text));
        }
        out.extend(self.rule.describe());
        out
    }
}

/// Settings of `newton-flow`.
pub type FlowSettings = NewtonSettings<FixedStep>;
/// Settings of `newton-ls`.
pub type LineSearchSettings = NewtonSettings<Armijo>;
/// Settings of `newton-tr`.
pub type TrustRegionSettings = NewtonSettings<Dogleg>;

/// The registry names of the three Newton solvers.
pub const NAMES: [&str; 3] = [NewtonFlow::NAME, NewtonLineSearch::NAME, NewtonTrustRegion::NAME];

/// `newton-flow`: the paper's method (see [`FixedStep`]).
pub type NewtonFlow = Newton<FixedStep>;
/// `newton-ls`: damped Newton with an Armijo line search (see [`Armijo`]).
pub type NewtonLineSearch = Newton<Armijo>;
/// `newton-tr`: trust-region Newton with dogleg steps (see [`Dogleg`]).
pub type NewtonTrustRegion = Newton<Dogleg>;

/// How an in-place Newton solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonInfo {
    /// Converged, MaxIterations, TimeLimit or NumericalError.
    pub outcome: Outcome,
    /// Step attempts (accepted or rejected).
    pub iterations: usize,
    /// V at the returned y.
    pub value: f64,
    /// Newton decrement squared at the last evaluation (after a full-step stop: twice the
    /// certified bound on `V(y) - V*`).
    pub lambda2: f64,
    /// Evaluations of V, g and H (the line-search and certificate evaluations without H
    /// are not counted): 0 when the solve was certified on the kept factor.
    pub evaluations: usize,
    /// Chord steps of the full-step stop that ended the solve (0 when it ended otherwise, or
    /// on the full step itself; on the kept factor, those after its first chord step).
    pub chord_steps: usize,
}

impl NewtonInfo {
    /// A numerical failure after `iterations` iterations.
    fn failed(iterations: usize) -> Self {
        Self {
            outcome: Outcome::NumericalError,
            iterations,
            value: f64::NAN,
            lambda2: f64::NAN,
            evaluations: 0,
            chord_steps: 0,
        }
    }
}

/// Floating-point operations of one Newton iteration on `problem`, counted from its
/// dimensions: with e = [`InternalForceProblem::dim`], n =
/// [`InternalForceProblem::stacked_len`] (the force and moment rows of every contact plus
/// one row per tendon) and l_c the rows of contact c,
///
/// ```text
/// F = n e (e + 1)            H = B^T B, the rank-n update (syrk, lower triangle)
///   + 4 n e                  x = f_p + E y and g = E^T grad_x V
///   + sum_c l_c (l_c + 1) e  B_c = D_c^(1/2) U_c^T E_c, the scaled contact rows
///   + e^3 / 3 + 2 e^2        Cholesky of H and the two triangular solves
///   + 2 n e                  one line-search value (x = f_p + E y at the trial point)
/// ```
///
/// The O(n) scalar work of the barrier (norms, phi and its derivatives, the local
/// Hessians) and extra line-search trials are not counted: F is the dense floor of an
/// iteration that takes its first trial step. `paper-ellipse` (e = 15): 30,465 flops.
///
/// ```
/// use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
/// use handforce_solvers::newton::iteration_flops;
/// let shape = SyntheticShape { contacts: 2, moments: 0, tendons: 1, free: 3, norm_smoothing: 1e-3 };
/// let p = synthetic_problem(1, shape);
/// // n = 2 * 3 + 1 = 7, e = 3, two blocks of 3 rows
/// assert_eq!(iteration_flops(&p), (7 * 3 * 4 + 6 * 7 * 3 + 2 * 12 * 3 + 9 + 18) as f64);
/// ```
pub fn iteration_flops(problem: &InternalForceProblem) -> f64 {
    let e = problem.dim() as f64;
    let n = problem.stacked_len() as f64;
    let blocks: f64 = problem
        .contacts()
        .iter()
        .map(|c| {
            let l = (c.force.len() + c.moment.len()) as f64;
            l * (l + 1.0) * e
        })
        .sum();
    n * e * (e + 1.0) + 6.0 * n * e + blocks + e * e * e / 3.0 + 2.0 * e * e
}

/// The decrement stopping test of the family.
#[inline]
pub(crate) fn decrement_small(lambda2: f64, value: f64, tolerance: f64) -> bool {
    0.5 * lambda2 <= tolerance * value.abs().max(1.0)
}

/// The relative decrement below which the loop tries the full-step stop
/// ([`NewtonSettings::full_step_stop`]) before the step rule: small enough that the full step,
/// with at most three chord steps after it, is usually certified (a failed try costs one to
/// four evaluations of V and g). Measured on every built-in set (cold newton-ls, median
/// iterations at 1e-6 / 1e-4 / 1e-3 / 1e-2): paper-ellipse 11 / 10 / 10 / 10, finger
/// 7 / 6 / 6 / 6, scale-f2 8 / 7 / 7 / 7; the mean time was lowest at 1e-4.
pub const FULL_STEP_WINDOW: f64 = 1e-4;

/// The relative decrement at which the cold start's continuation, with a margin still
/// below its kappa, has served: the solve goes on with the problem's barrier from there
/// (its own tolerance is not needed on a V that is not the problem's).
pub(crate) const CONTINUATION_TOLERANCE: f64 = 1e-6;

/// The relative decrement at which a step rule that can no longer make progress (the
/// floating-point floor of V) still counts the solve as converged.
pub(crate) const FLOOR_TOLERANCE: f64 = 1e-8;

/// The stop of a step rule that can no longer make progress at `point` (no step decreases V
/// measurably: the floating-point floor): converged if the decrement is small in the looser
/// sense of [`FLOOR_TOLERANCE`], otherwise a numerical error (a bad direction).
pub(crate) fn floor_stop(point: NewtonPoint) -> Step {
    Step::Stop(if decrement_small(point.lambda2, point.value, FLOOR_TOLERANCE) {
        Outcome::Converged
    } else {
        Outcome::NumericalError
    })
}

/// A Newton solver: the one loop, over the step rule `R`, with its workspace.
#[derive(Debug, Clone)]
pub struct Newton<R: StepRule> {
    settings: NewtonSettings<R>,
    workspace: Option<NewtonWorkspace>,
    /// The iterate: the start copied by [`Newton::prepare`], then the result of [`Newton::run`].
    y: DVector<f64>,
    /// No usable start was given to the last [`Newton::prepare`].
    cold: bool,
    /// The workspace at the last [`ForceSolver::save_state`] (its kept factor).
    saved: Option<NewtonWorkspace>,
}

impl<R: StepRule> Default for Newton<R>
where
    NewtonSettings<R>: Default,
{
    fn default() -> Self {
        Self { settings: NewtonSettings::default(), workspace: None, y: DVector::zeros(0), cold: true, saved: None }
    }
}

/// The registry row of a Newton variant: name, description, exactness; settings and the
/// tolerance knob (the decrement test) are the family's.
macro_rules! newton_variant {
    ($ty:ident, $settings:ident, $name:literal, $exact:literal, $description:literal) => {
        impl $ty {
            /// Registry name.
            pub const NAME: &'static str = $name;
        }

        impl Registered for $ty {
            const NAME: &'static str = $name;
            const DESCRIPTION: &'static str = $description;
            const EXACT: bool = $exact;
            const HAS_TOLERANCE: bool = true;
            fn settings() -> Vec<(&'static str, String)> {
                $settings::default().describe()
            }
            fn at_tolerance(tolerance: f64) -> Result<Self, SettingsError> {
                Self::new($settings { tolerance, ..Default::default() })
            }
        }
    };
}

newton_variant!(NewtonFlow, FlowSettings, "newton-flow", false, "the paper's Newton flow, eq. (32), fixed step zeta");
newton_variant!(
    NewtonLineSearch,
    LineSearchSettings,
    "newton-ls",
    true,
    "damped Newton, backtracking Armijo line search"
);
newton_variant!(NewtonTrustRegion, TrustRegionSettings, "newton-tr", true, "trust-region Newton, dogleg steps");

impl<R: StepRule> Newton<R> {
    /// A solver with `settings`, checked: a NaN or non-positive tolerance, zero
    /// iterations or a rule parameter out of range is an error.
    ///
    /// ```
    /// use handforce_solvers::newton::{Armijo, LineSearchSettings, NewtonLineSearch};
    /// let bad = LineSearchSettings { rule: Armijo { backtrack: 1.0, ..Armijo::default() }, ..Default::default() };
    /// assert!(NewtonLineSearch::new(bad).is_err());
    /// assert!(NewtonLineSearch::new(LineSearchSettings::default()).is_ok());
    /// ```
    pub fn new(settings: NewtonSettings<R>) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, workspace: None, y: DVector::zeros(0), cold: true, saved: None })
    }

    /// The settings.
    pub fn settings(&self) -> &NewtonSettings<R> {
        &self.settings
    }

    /// Iterate from `y` (overwritten with the result) on the scratch `ws` (built for
    /// `problem`'s structure), until the decrement test, the iteration limit (the smaller
    /// of the settings' and the budget of `limits`) or the deadline of `limits`, checked
    /// before every iteration. Allocates nothing.
    pub fn solve_in_place(
        settings: &NewtonSettings<R>,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        limits: &RunLimits,
    ) -> NewtonInfo {
        let reuse = settings.keeps_factor();
        let turn = settings.reuse_factor == ReuseFactor::ChangeOfBasis;
        if reuse && limits.iterations(settings.max_iterations) >= 1 && !limits.deadline.expired() {
            if let Some((p, chord_steps)) = ws.reused_factor_step(problem, y, settings.tolerance, turn) {
                let (value, lambda2) = (p.value, p.lambda2);
                let outcome = Outcome::Converged;
                return NewtonInfo { outcome, iterations: 1, value, lambda2, evaluations: 0, chord_steps };
            }
        }
        let mut info = Self::iterate(settings, ws, problem, y, limits);
        if reuse {
            ws.keep_basis(problem, turn);
        }
        if ws.cost.continuation().is_some() {
            // stopped inside the cold start's continuation (a limit or a failure): V is
            // reported for the problem's own barrier
            ws.cost.set_continuation(None);
            if info.outcome != Outcome::NumericalError {
                info.value = problem.value(y, &mut ws.cost);
            }
        }
        info
    }

    /// After a solve on `ws` that ended at `y` on `problem`, the work that prepares the next
    /// warm solve without touching this answer: when that solve was certified on a kept
    /// factor grown stale and forgot it ([`KEPT_FACTOR_REFRESH`]), evaluate H at `y` and keep
    /// its factor, so that the next warm solve tries a fresh one instead of beginning with
    /// that evaluation. Returns whether H was evaluated (never without the kept factor of
    /// [`NewtonSettings::reuse_factor`]). One evaluation of V, g and H and its factor;
    /// allocates nothing. [`ForceSolver::prepare_next`] for the Newton solvers.
    pub fn refresh_in_place(
        settings: &NewtonSettings<R>,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &DVector<f64>,
    ) -> bool {
        settings.keeps_factor()
            && ws.refresh_kept_factor(problem, y, settings.reuse_factor == ReuseFactor::ChangeOfBasis)
    }

    /// The loop of [`Self::solve_in_place`], which may stop inside the continuation.
    fn iterate(
        settings: &NewtonSettings<R>,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        limits: &RunLimits,
    ) -> NewtonInfo {
        let rule = &settings.rule;
        let max_iterations = limits.iterations(settings.max_iterations);
        let mut state = rule.start();
        let Some(mut point) = ws.newton_point(problem, y) else {
            return NewtonInfo::failed(0);
        };
        let mut margin = ws.cost.last_min_margin();
        let full_steps = settings.full_step_stop && rule.takes_full_steps();
        let mut k = 0;
        let mut evaluations = 1;
        loop {
            let mut converged = decrement_small(point.lambda2, point.value, settings.tolerance);
            if ws.cost.continuation().is_some() {
                let near = decrement_small(point.lambda2, point.value, CONTINUATION_TOLERANCE);
                let Some((p, again)) = ws.end_continuation(problem, y, point, margin, near) else {
                    return NewtonInfo::failed(k);
                };
                if again > 0 {
                    (point, evaluations) = (p, evaluations + again);
                    converged = decrement_small(point.lambda2, point.value, settings.tolerance);
                }
            }
            let info = |outcome, k, p: NewtonPoint| NewtonInfo {
                outcome,
                iterations: k,
                value: p.value,
                lambda2: p.lambda2,
                evaluations,
                chord_steps: 0,
            };
            if converged {
                return info(Outcome::Converged, k, point);
            }
            if k == max_iterations {
                return info(Outcome::MaxIterations, k, point);
            }
            if limits.deadline.expired() {
                return info(Outcome::TimeLimit, k, point);
            }
            k += 1;
            // (never on the continuation's V: its certificate is not the problem's)
            let continuing = ws.cost.continuation().is_some();
            if full_steps && !continuing && decrement_small(point.lambda2, point.value, FULL_STEP_WINDOW) {
                if let Some((p, chord_steps)) = ws.full_step(problem, y, point, settings.tolerance) {
                    return NewtonInfo { chord_steps, ..info(Outcome::Converged, k, p) };
                }
            }
            match rule.step(&mut state, ws, problem, y, point) {
                Step::Taken => match ws.newton_point(problem, y) {
                    Some(p) => {
                        (point, margin) = (p, ws.cost.last_min_margin());
                        evaluations += 1;
                    }
                    None => return NewtonInfo::failed(k),
                },
                Step::Rejected => {}
                Step::Stop(Outcome::Converged) if continuing => {
                    // the floating-point floor of the continuation's V: on with the problem's
                    match ws.end_continuation(problem, y, point, margin, true) {
                        Some((p, again)) => (point, evaluations) = (p, evaluations + again),
                        None => return NewtonInfo::failed(k),
                    }
                }
                Step::Stop(outcome) => return info(outcome, k, point),
            }
        }
    }
}

impl<R: StepRule> ForceSolver for Newton<R>
where
    Self: Registered,
{
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    /// (Re)build the workspace when `problem`'s structure differs from the last one's, and
    /// copy `start` into it (otherwise the next run starts cold). Allocates only when it
    /// builds the workspace.
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        if !self.workspace.as_ref().is_some_and(|ws| ws.fits(problem)) {
            self.workspace = Some(NewtonWorkspace::new(problem));
        }
        self.cold = take_start(&mut self.y, problem, start);
    }

    /// From the prepared start, or cold from the best of `t y_c`, `t` in 1, 1/2, 1/4, 1/8,
    /// 0, with `y_c` the projection of the forces at the middle of every limit
    /// ([`InternalForceProblem::centre_start_into`], computed inside this time), iterate
    /// ([`Newton::solve_in_place`]). Allocates nothing.
    ///
    /// # Panics
    /// When `prepare` was not called before, or on a problem of another structure.
    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        let ws = self.workspace.as_mut().expect("Newton::run before Newton::prepare");
        assert!(ws.fits(problem), "Newton::run: the problem's structure differs from the prepared one");
        if self.cold {
            ws.cold_start(problem, &mut self.y, self.settings.cold_continuation);
        }
        let info = Self::solve_in_place(&self.settings, ws, problem, &mut self.y, limits);
        Run::new(info.outcome, info.iterations)
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }

    /// The workspace, with the kept factor of [`NewtonSettings::reuse_factor`].
    fn save_state(&mut self) {
        self.saved.clone_from(&self.workspace);
    }

    fn restore_state(&mut self) {
        if self.saved.is_some() {
            self.workspace.clone_from(&self.saved);
        }
    }

    /// [`Newton::refresh_in_place`] on the last answer.
    fn prepare_next(&mut self, problem: &InternalForceProblem) -> bool {
        match self.workspace.as_mut() {
            Some(ws) if ws.fits(problem) => Self::refresh_in_place(&self.settings, ws, problem, &self.y),
            _ => false,
        }
    }

    fn counts_allocations(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_out_of_range_are_errors() {
        let tol = |t: f64| LineSearchSettings { tolerance: t, ..Default::default() };
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(NewtonLineSearch::new(tol(t)).unwrap_err().field, "tolerance", "{t}");
        }
        let iters = FlowSettings { max_iterations: 0, ..Default::default() };
        assert_eq!(NewtonFlow::new(iters).unwrap_err().field, "max_iterations");
        for b in [0.0, 1.0, 1.5, f64::NAN] {
            let s = LineSearchSettings { rule: Armijo { backtrack: b, ..Armijo::default() }, ..Default::default() };
            assert_eq!(NewtonLineSearch::new(s).unwrap_err().field, "backtrack", "{b}");
        }
        for m in [0.0, -1e-10, f64::NAN] {
            let s = LineSearchSettings { rule: Armijo { min_step: m, ..Armijo::default() }, ..Default::default() };
            assert_eq!(NewtonLineSearch::new(s).unwrap_err().field, "min_step", "{m}");
        }
        for x in [0.5, 0.0, f64::NAN, f64::INFINITY] {
            let s = LineSearchSettings { rule: Armijo { expand: x, ..Armijo::default() }, ..Default::default() };
            assert_eq!(NewtonLineSearch::new(s).unwrap_err().field, "expand", "{x}");
        }
        for z in [0.0, 1.5, f64::NAN] {
            let s = FlowSettings { rule: FixedStep { zeta: z }, ..Default::default() };
            assert_eq!(NewtonFlow::new(s).unwrap_err().field, "zeta", "{z}");
        }
        let r = TrustRegionSettings { rule: Dogleg { max_radius: 0.5, ..Dogleg::default() }, ..Default::default() };
        assert_eq!(NewtonTrustRegion::new(r).unwrap_err().field, "max_radius");
        assert!(NewtonTrustRegion::new(TrustRegionSettings::default()).is_ok());
        assert!(NewtonFlow::new(FlowSettings::default()).is_ok());
    }

    /// The cold continuation on sphere3 (its cold starts violate limits): it is set by the
    /// cold start only when asked for and only above the problem's kappa; a solve stopped
    /// inside it by the iteration budget reports the problem's own V at the returned y and
    /// leaves the workspace on the problem's barrier; run to the end, it converges on the
    /// problem's V.
    #[test]
    fn cold_continuation_is_set_ended_and_never_reported() {
        use handforce_problems::{Deadline, RunLimits};
        let problems = (handforce_problems::sets::SPHERE3.load)().unwrap();
        let settings = LineSearchSettings::default();
        let (mut started, mut stopped_inside) = (0, 0);
        for p in problems.iter().filter(|p| !p.name().contains("infeasible")) {
            let mut ws = NewtonWorkspace::new(p);
            let mut y = DVector::zeros(p.dim());
            ws.cold_start(p, &mut y, false);
            assert_eq!(ws.cost.continuation(), None, "{}: not asked for", p.name());
            ws.cold_start(p, &mut y, true);
            let Some(kappa) = ws.cost.continuation() else { continue };
            started += 1;
            assert!(kappa > p.kappa() && p.assess(&y).min_margin <= kappa, "{}: kappa' {kappa}", p.name());
            let one = RunLimits { deadline: Deadline::after(60.0), max_iterations: Some(1) };
            let info = NewtonLineSearch::solve_in_place(&settings, &mut ws, p, &mut y, &one);
            assert_eq!(ws.cost.continuation(), None, "{}: the workspace is left on the problem's barrier", p.name());
            if info.outcome == Outcome::MaxIterations {
                stopped_inside += usize::from(p.assess(&y).min_margin <= kappa);
            }
            // (V from the Hessian pass, when the continuation had ended: the same sums, rounded
            // apart by an ulp or two)
            let reported = |v: f64, y: &DVector<f64>| (v - p.assess(y).objective).abs() <= 1e-14 * v.abs();
            assert!(reported(info.value, &y), "{}: the problem's V is reported", p.name());
            let all = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
            ws.cold_start(p, &mut y, true);
            let info = NewtonLineSearch::solve_in_place(&settings, &mut ws, p, &mut y, &all);
            assert_eq!(info.outcome, Outcome::Converged, "{}", p.name());
            assert!(decrement_small(info.lambda2, info.value, settings.tolerance), "{}", p.name());
            assert!(reported(info.value, &y), "{}: {}", p.name(), info.value);
        }
        assert!(started >= 50 && stopped_inside >= 50, "{started} continuations, {stopped_inside} stopped inside");
    }

    #[test]
    fn names_and_defaults() {
        assert_eq!(NewtonFlow::NAME, "newton-flow");
        assert_eq!(NewtonLineSearch::NAME, "newton-ls");
        assert_eq!(NewtonTrustRegion::NAME, "newton-tr");
        assert_eq!(FlowSettings::default().tolerance, 1e-9);
        assert_eq!(LineSearchSettings::default().max_iterations, 100);
        assert_eq!(TrustRegionSettings::default().max_iterations, 200);
        let d = LineSearchSettings::default().describe();
        assert!(d.iter().any(|(k, v)| *k == "backtrack" && v == "0.5"), "{d:?}");
    }
}
