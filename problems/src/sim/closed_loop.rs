//! The closed loop of sections V-VI: computed torque (eq. 34), force distribution (eq. 35)
//! with any [`ForceSolver`], motor forces (eq. 36), and a simulator of the hand and the
//! object under the commanded tendon tensions; with recording of every tick.
//!
//! # The simulator
//!
//! State on `SE(3)^n x R^m`: the body poses `g_PBi`, and the vector
//! `[V (6n) | contact coordinates (5 per connection) | spring states s (c per connection)]`.
//!
//! - Bodies: eq. (17) per body, `Vdot = M^-1 (F - C V - N)` ([`crate::mechanics::dynamics`]), with
//!   `F = sum of the connections' penalty wrenches + T(g) t` (tendon wrenches of eqs. 2-4
//!   and 37-38 at the current configuration) and gravity through `N`.
//! - Motors and tendons (eqs. 6-7): the motors are position servos. At every tick each
//!   motor is displaced (`dq`) so that its tendon carries the commanded tension `t^cmd` at
//!   the measured configuration; during the tick the motor holds that position and the
//!   tendon is the linear spring of eq. (7):
//!   `t_j = max(0, t_j^cmd + k_j (L_j(g) - L_j(g_tick)))`, `L_j` the route length. (Ideal
//!   force sources instead would leave the hand's mobility without any stiffness but the
//!   controller's: the tendon-loaded rolling joints then buckle within 0.2 s.)
//! - Contact points: Montana's equations ([`crate::mechanics::rolling::contact_rates`], eq. 14 with
//!   the full relative twist of eq. 15), integrated as part of the state (not re-found
//!   geometrically; `tests/hand.rs` compares the two).
//! - Penalty springs (eq. 9): `s_dot = B^T V_rel` (eq. 8 per unit time: the constrained
//!   relative twist of the proximal body k with respect to i in the force frame), and
//!   `f = K s + D s_dot` with the hand file's diagonal K and damping D (damping added for
//!   stability: the springs are stiff and the tensions change stepwise at every tick).
//!   **Unilateral**: when the normal state `s_z <= 0` the connection is separated and
//!   transmits nothing, and the compressive normal force is clamped at `f_z >= 0`.
//!   After every step, a separated connection has its other states reset to 0 (counted as a
//!   separation), and a connection whose elastic tangential force exceeds `mu K_z s_z` slips:
//!   its tangential state is scaled back onto the cone (counted as a slip). Moments are not
//!   limited.
//! - Integrator: [`crate::mechanics::dynamics::lie_rk4_step`] (CF4), step `1 / (rate_hz substeps)`.
//!
//! # The controller, every tick
//!
//! Measure the state; build the [`crate::mechanics::mechanism::Mechanism`] there
//! ([`Hand::mechanism`]) and assemble it; `F^B` by eq. (34) ([`computed_torque`]); the
//! problem `fbar = G_K^R F^B + E y` (eq. 35) solved by the given solver, warm-started from
//! the previous tick's forces projected on the new basis
//! ([`InternalForceProblem::warm_start_from`], since the basis itself changes from tick to
//! tick); tensions `t` = the tendon
//! part of fbar (clamped at 0: a tendon cannot push) and motor forces `tau = Gamma t`
//! (eq. 36; Gamma = identity in the paper's hand). At tick 0 the spring states are set to
//! the planned contact forces, `s = f / K`, so the loop starts in equilibrium.

#![allow(non_snake_case)]

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use crate::error::ProblemError;
use crate::hand::{Hand, HandState};
use crate::mechanics::dynamics::{forward_dynamics, lie_rk4_step, BodyState, LieRate, LieState, RigidBody};
use crate::mechanics::geometry::{wrench_transform, Vec6};
use crate::problem::solver::{ForceSolver, Outcome, Solution, Status};
use crate::problem::{ConstraintKind, InternalForceProblem, Provenance, TightLimit};
use crate::sim::task::{computed_torque, pack_coords, reference_trajectory, unpack_coords, Ellipse, Reference};

/// Options of one closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// Simulated time (s); the reference ellipse keeps the hand file's period.
    pub duration: f64,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Integration steps per tick.
    pub substeps: usize,
    /// Keep the internal-force problem of every tick in [`Recording::problems`].
    pub keep_problems: bool,
    /// Keep Gbar in the problems' provenance (36 kB per tick for the paper's hand).
    pub keep_grasp_matrix: bool,
    /// Also solve the problem of every *reference* state (F^B of eq. 34 with zero error):
    /// [`Recording::reference`]. It tells a task that no distribution can hold from a
    /// controller that failed.
    pub check_reference: bool,
}

impl SimulationOptions {
    /// The hand file's settings: its task duration, control rate and substeps.
    pub fn from_hand(hand: &Hand) -> Self {
        Self {
            duration: hand.task.duration,
            rate_hz: hand.control.rate_hz,
            substeps: hand.control.substeps,
            keep_problems: false,
            keep_grasp_matrix: false,
            check_reference: true,
        }
    }

    /// Number of control ticks, `round(duration * rate_hz)`.
    pub fn ticks(&self) -> usize {
        (self.duration * self.rate_hz).round() as usize
    }
}

/// What happened at one tick.
#[derive(Debug, Clone)]
pub struct TickRecord {
    /// Tick index.
    pub tick: usize,
    /// Time (s).
    pub time: f64,
    /// The measured state (poses, twists, contact coordinates).
    pub state: HandState,
    /// The reference position of the object's barycenter.
    pub reference_object: nalgebra::Vector3<f64>,
    /// F^B of eq. (34).
    pub wrench: DVector<f64>,
    /// Commanded tensions t (r).
    pub tensions: DVector<f64>,
    /// Motor forces tau = Gamma t (q), eq. (36).
    pub motor_forces: DVector<f64>,
    /// Planned contact forces (s): the connection part of fbar, eq. (35).
    pub planned_contact_forces: DVector<f64>,
    /// Actual contact forces (s) of the simulator's springs at this state.
    pub contact_forces: DVector<f64>,
    /// Solver status.
    pub status: Status,
    /// Solver iterations.
    pub iterations: usize,
    /// V at the solution.
    pub objective: f64,
    /// Worst violation of the true constraints at the solution.
    pub max_violation: f64,
    /// Smallest margin over all constraints.
    pub min_margin: f64,
    /// The smallest Table I margin of each connection (hand order), N.
    pub connection_margins: Vec<f64>,
}

impl TickRecord {
    /// Smallest margin over the contact constraints (Table I) only: the smallest of
    /// [`TickRecord::connection_margins`] (infinite without connections).
    pub fn contact_margin(&self) -> f64 {
        self.connection_margins.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Separation and slip events of one connection.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ContactEvents {
    /// Connection name.
    pub name: String,
    /// Integration steps that ended separated.
    pub separations: usize,
    /// Time of the first separation (s).
    pub first_separation_s: Option<f64>,
    /// Integration steps that ended slipping.
    pub slips: usize,
    /// Time of the first slip (s).
    pub first_slip_s: Option<f64>,
}

/// A closed-loop run.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Hand name.
    pub hand: String,
    /// Tick period (s).
    pub dt: f64,
    /// Integration step (s).
    pub step: f64,
    /// The reference ellipse.
    pub ellipse: Ellipse,
    /// Every tick.
    pub ticks: Vec<TickRecord>,
    /// The problems of every tick (when [`SimulationOptions::keep_problems`]).
    pub problems: Vec<InternalForceProblem>,
    /// Contact events, per connection.
    pub events: Vec<ContactEvents>,
    /// Solver name.
    pub solver: String,
    /// The distribution along the reference motion, one per tick (when
    /// [`SimulationOptions::check_reference`]).
    pub reference: Vec<ReferenceTick>,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
}

/// The best distribution at one state of the reference motion: the problem of the reference
/// state with its feedforward wrench (eq. 34 with `e = edot = 0`), solved by the run's
/// solver. If it is not `optimal`, no controller can keep every limit there.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTick {
    /// Time (s).
    pub time: f64,
    /// Solver status.
    pub status: Status,
    /// Smallest margin over all constraints (N); negative: some limit is violated.
    pub min_margin: f64,
    /// The [`REFERENCE_TIGHTEST`] tightest limits of that distribution: what a hand designer
    /// must relax where the reference is tight or infeasible.
    pub tightest: Vec<TightLimit>,
}

/// How many of the tightest limits [`ReferenceTick`] keeps.
pub const REFERENCE_TIGHTEST: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The figures of merit of a run (the `summary.json` of the `record` verb).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Hand name.
    pub hand: String,
    /// Solver.
    pub solver: String,
    /// Number of ticks.
    pub ticks: usize,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Control rate (Hz).
    pub control_rate_hz: f64,
    /// Integration step (s).
    pub integration_step_s: f64,
    /// Semi-axes of the reference ellipse (m).
    pub ellipse_semi_axes_m: [f64; 2],
    /// RMS over ticks of |p_object - p_reference| (m).
    pub tracking_rms_m: f64,
    /// Max over ticks of the same (m).
    pub tracking_max_m: f64,
    /// Smallest commanded tension (N).
    pub min_tension_n: f64,
    /// Largest commanded tension (N).
    pub max_tension_n: f64,
    /// Smallest Table I margin (-sigma) of the planned forces over all ticks (N).
    pub min_contact_margin_n: f64,
    /// Largest max_violation of the solutions (0 when every constraint held).
    pub max_violation: f64,
    /// Ticks whose solve ended `optimal`.
    pub optimal_ticks: usize,
    /// Connections that separated or slipped at least once.
    pub lost_contacts: usize,
    /// Per-connection events (only those with events).
    pub contact_events: Vec<ContactEvents>,
    /// Reference states whose best distribution holds every limit (of `ticks`; `None`
    /// without [`SimulationOptions::check_reference`]).
    pub reference_optimal_ticks: Option<usize>,
    /// Smallest margin of the best distribution along the reference motion (N).
    pub reference_min_margin_n: Option<f64>,
    /// First time the reference motion has no distribution holding every limit (s).
    pub reference_first_infeasible_s: Option<f64>,
    /// Time of the reference state with the smallest margin (s).
    pub reference_tightest_s: Option<f64>,
    /// The tightest limits there, tightest first (empty without the reference check).
    pub reference_tightest_limits: Vec<TightLimit>,
    /// Median over ticks of mean(t1, t3) / mean(t2, t4..t8) of the third finger (or of the
    /// last finger if there is no `finger3`; NaN without tendons named t1..t8).
    pub flexor_ratio_finger3: f64,
    /// Mean solver iterations per tick.
    pub mean_iterations: f64,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
}

impl Recording {
    /// The summary of the run; `hand` is the simulated hand (for tendon names).
    pub fn summary(&self, hand: &Hand) -> RunSummary {
        let errs: Vec<f64> = self
            .ticks
            .iter()
            .map(|t| (t.state.poses[hand.object - 1].translation.vector - t.reference_object).norm())
            .collect();
        let n = errs.len().max(1) as f64;
        let rms = (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
        let fmin = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::INFINITY, f64::min);
        let min_tension = fmin(&mut self.ticks.iter().map(|t| t.tensions.min()));
        let max_tension = self.ticks.iter().map(|t| t.tensions.max()).fold(f64::NEG_INFINITY, f64::max);
        let finger = hand.finger("finger3").or(hand.fingers.last()).map(|f| f.name.clone()).unwrap_or_default();
        let idx = |j: usize| hand.tendon_index(&format!("{finger}/t{j}"));
        let flex: Vec<usize> = [1, 3].iter().filter_map(|&j| idx(j)).collect();
        let anta: Vec<usize> = [2, 4, 5, 6, 7, 8].iter().filter_map(|&j| idx(j)).collect();
        let tightest_reference = self.reference.iter().min_by(|a, b| a.min_margin.total_cmp(&b.min_margin));
        // t5 is a flexor but the paper plots it with the low tensions (Fig. 6): the issue's
        // criterion compares 1 and 3 with 2 and 4..8
        let ratio = if flex.len() == 2 && anta.len() == 6 {
            median(
                self.ticks
                    .iter()
                    .map(|t| {
                        let f = flex.iter().map(|&j| t.tensions[j]).sum::<f64>() / 2.0;
                        let a = anta.iter().map(|&j| t.tensions[j]).sum::<f64>() / 6.0;
                        f / a
                    })
                    .collect(),
            )
        } else {
            f64::NAN
        };
        let events: Vec<ContactEvents> =
            self.events.iter().filter(|e| e.separations > 0 || e.slips > 0).cloned().collect();
        RunSummary {
            hand: self.hand.clone(),
            solver: self.solver.clone(),
            ticks: self.ticks.len(),
            duration_s: self.ticks.len() as f64 * self.dt,
            control_rate_hz: 1.0 / self.dt,
            integration_step_s: self.step,
            ellipse_semi_axes_m: self.ellipse.semi_axes,
            tracking_rms_m: rms,
            tracking_max_m: errs.iter().cloned().fold(0.0, f64::max),
            min_tension_n: min_tension,
            max_tension_n: max_tension,
            min_contact_margin_n: fmin(&mut self.ticks.iter().map(|t| t.contact_margin())),
            max_violation: self.ticks.iter().map(|t| t.max_violation).fold(0.0, f64::max),
            optimal_ticks: self.ticks.iter().filter(|t| t.status == Status::Optimal).count(),
            lost_contacts: events.len(),
            contact_events: events,
            reference_optimal_ticks: (!self.reference.is_empty())
                .then(|| self.reference.iter().filter(|r| r.status == Status::Optimal).count()),
            reference_min_margin_n: self.reference.iter().map(|r| r.min_margin).reduce(f64::min),
            reference_first_infeasible_s: self.reference.iter().find(|r| r.status != Status::Optimal).map(|r| r.time),
            reference_tightest_s: tightest_reference.map(|r| r.time),
            reference_tightest_limits: tightest_reference.map(|r| r.tightest.clone()).unwrap_or_default(),
            flexor_ratio_finger3: ratio,
            mean_iterations: self.ticks.iter().map(|t| t.iterations as f64).sum::<f64>() / n,
            wall_seconds: self.wall_seconds,
        }
    }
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

/// Layout of the simulator's vector state.
struct Layout {
    n: usize,
    m: usize,
    coords: usize,
    springs: Vec<usize>,
    len: usize,
}

impl Layout {
    fn new(hand: &Hand) -> Self {
        let n = hand.num_bodies();
        let m = hand.connections.len();
        let coords = 6 * n;
        let mut springs = Vec::with_capacity(m);
        let mut o = coords + 5 * m;
        for c in &hand.connections {
            springs.push(o);
            o += c.kind.components();
        }
        Self { n, m, coords, springs, len: o }
    }

    fn state(&self, y: &LieState) -> HandState {
        HandState {
            poses: y.poses.clone(),
            twists: (0..self.n).map(|i| y.x.fixed_rows::<6>(6 * i).into_owned()).collect(),
            contacts: unpack_coords(&y.x, self.coords, self.m),
        }
    }
}

/// The spring force (eq. 9 with damping, unilateral) of connection `c` for the state `s`
/// and its rate `sdot`.
fn spring_force(hand: &Hand, c: usize, s: &[f64], sdot: &[f64]) -> DVector<f64> {
    let conn = &hand.connections[c];
    let k = conn.kind.components();
    let nz = conn.kind.normal_component();
    let mut f = DVector::zeros(k);
    if s[nz] <= 0.0 {
        return f;
    }
    for j in 0..k {
        f[j] = conn.stiffness[j] * s[j] + conn.damping[j] * sdot[j];
    }
    f[nz] = f[nz].max(0.0);
    f
}

/// The tendon drive of one tick: commanded tensions and the route lengths at the tick.
struct Drive {
    command: DVector<f64>,
    lengths: Vec<f64>,
}

impl Drive {
    fn new(hand: &Hand, command: DVector<f64>, poses: &[crate::mechanics::geometry::Pose]) -> Self {
        Self { command, lengths: hand.tendons.iter().map(|t| t.length(poses)).collect() }
    }

    /// Eq. (7) with the motors held: `max(0, t^cmd + k (L - L_tick))`.
    fn tension(&self, hand: &Hand, j: usize, poses: &[crate::mechanics::geometry::Pose]) -> f64 {
        let t = &hand.tendons[j];
        (self.command[j] + t.stiffness * (t.length(poses) - self.lengths[j])).max(0.0)
    }
}

/// Actual contact forces and the rates of the vector state at `y` under the tendon drive.
fn evaluate(
    hand: &Hand,
    bodies: &[RigidBody],
    lay: &Layout,
    drive: &Drive,
    y: &LieState,
    rates: bool,
) -> Result<(DVector<f64>, Option<LieRate>), ProblemError> {
    let st = lay.state(y);
    let poses = st.poses_with_ground();
    let twists = st.twists_with_ground();
    let mut F = DVector::zeros(6 * lay.n);
    let mut x_dot = DVector::zeros(lay.len);
    let s_total: usize = hand.connections.iter().map(|c| c.kind.components()).sum();
    let mut forces = DVector::zeros(s_total);
    let mut off = 0;
    for (c, conn) in hand.connections.iter().enumerate() {
        let fr = hand.connection_frame(c, &st.contacts[c])?;
        let (vs, vf) = hand.connection_twist(c, &poses, &twists, &fr);
        let rows = conn.kind.selected_rows();
        let k = rows.len();
        let so = lay.springs[c];
        let s: Vec<f64> = (0..k).map(|j| y.x[so + j]).collect();
        let sdot: Vec<f64> = rows.iter().map(|&r| vf[r]).collect();
        let f = spring_force(hand, c, &s, &sdot);
        forces.rows_mut(off, k).copy_from(&f);
        off += k;
        if !rates {
            continue;
        }
        let r = conn.contact_rates(c, &st.contacts[c], &vs)?;
        let b = lay.coords + 5 * c;
        x_dot[b] = r.alpha_i_dot[0];
        x_dot[b + 1] = r.alpha_i_dot[1];
        x_dot[b + 2] = r.alpha_k_dot[0];
        x_dot[b + 3] = r.alpha_k_dot[1];
        x_dot[b + 4] = r.psi_dot;
        for j in 0..k {
            x_dot[so + j] = sdot[j];
        }
        let mut w = Vec6::zeros();
        for (j, &r) in rows.iter().enumerate() {
            w[r] = f[j];
        }
        let (i, kk) = (conn.body, conn.other);
        let g_BkC = fr.force_frame;
        let g_BiC = poses[i].inverse() * poses[kk] * g_BkC;
        let wi = wrench_transform(&g_BiC) * w;
        for a in 0..6 {
            F[6 * (i - 1) + a] += wi[a];
        }
        if kk != 0 {
            let wk = wrench_transform(&g_BkC) * w;
            for a in 0..6 {
                F[6 * (kk - 1) + a] -= wk[a];
            }
        }
    }
    if !rates {
        return Ok((forces, None));
    }
    for (j, tendon) in hand.tendons.iter().enumerate() {
        let t = drive.tension(hand, j, &poses);
        let mut seen: Vec<usize> = Vec::with_capacity(4);
        for rp in &tendon.route {
            if rp.body == 0 || seen.contains(&rp.body) {
                continue;
            }
            seen.push(rp.body);
            let w = tendon.wrench_body(rp.body, &poses);
            for a in 0..6 {
                F[6 * (rp.body - 1) + a] += w[a] * t;
            }
        }
    }
    let bs: Vec<BodyState> = (0..lay.n).map(|i| BodyState { pose: st.poses[i], twist: st.twists[i] }).collect();
    let acc = forward_dynamics(bodies, &bs, &F, &hand.gravity)
        .map_err(|e| ProblemError::invalid("simulation", e.to_string()))?;
    x_dot.rows_mut(0, 6 * lay.n).copy_from(&acc);
    Ok((forces, Some(LieRate { twists: st.twists, x_dot })))
}

/// Separation and slip handling after a step (module documentation); updates `events`.
fn contact_events(hand: &Hand, lay: &Layout, y: &mut LieState, time: f64, events: &mut [ContactEvents]) {
    for (c, conn) in hand.connections.iter().enumerate() {
        let so = lay.springs[c];
        let k = conn.kind.components();
        let nz = conn.kind.normal_component();
        let sz = y.x[so + nz];
        if sz <= 0.0 {
            for j in (0..k).filter(|&j| j != nz) {
                y.x[so + j] = 0.0;
            }
            let e = &mut events[c];
            e.separations += 1;
            e.first_separation_s.get_or_insert(time);
            continue;
        }
        let fz = conn.stiffness[nz] * sz;
        let ft = ((conn.stiffness[0] * y.x[so]).powi(2) + (conn.stiffness[1] * y.x[so + 1]).powi(2)).sqrt();
        let cap = conn.limits.mu * fz;
        if ft > cap {
            let scale = cap / ft;
            y.x[so] *= scale;
            y.x[so + 1] *= scale;
            let e = &mut events[c];
            e.slips += 1;
            e.first_slip_s.get_or_insert(time);
        }
    }
}

/// The smallest Table I margin (-sigma, N) of each connection at `y`.
fn connection_margins(problem: &InternalForceProblem, y: &DVector<f64>) -> Vec<f64> {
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

/// Run the closed loop (module documentation) for `options.ticks()` ticks with `solver`,
/// calling `progress(tick, total)` after every tick.
pub fn simulate(
    hand: &Hand,
    solver: &mut dyn ForceSolver,
    options: &SimulationOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Recording, ProblemError> {
    let t_start = Instant::now();
    if !(options.rate_hz.is_finite() && options.rate_hz > 0.0) {
        return Err(ProblemError::invalid("rate_hz", format!("must be > 0, found {}", options.rate_hz)));
    }
    if !(options.duration.is_finite() && options.duration > 0.0) {
        return Err(ProblemError::invalid("duration", format!("must be > 0, found {}", options.duration)));
    }
    if options.substeps == 0 {
        return Err(ProblemError::invalid("substeps", "must be >= 1"));
    }
    let ticks = options.ticks().max(1);
    let dt = 1.0 / options.rate_hz;
    let h = dt / options.substeps as f64;
    let ellipse = Ellipse::new(&hand.task, &hand.nominal.poses[hand.object - 1]);
    let reference: Reference = reference_trajectory(hand, &ellipse, ticks, dt)?;
    let bodies = hand.rigid_bodies();
    let lay = Layout::new(hand);
    let mut y = LieState { poses: hand.nominal.poses.clone(), x: DVector::zeros(lay.len) };
    pack_coords(&hand.nominal.contacts, &mut y.x, lay.coords);
    let mut events: Vec<ContactEvents> = hand
        .connections
        .iter()
        .map(|c| ContactEvents {
            name: c.name.clone(),
            separations: 0,
            first_separation_s: None,
            slips: 0,
            first_slip_s: None,
        })
        .collect();
    let mut records = Vec::with_capacity(ticks);
    let mut problems = Vec::new();
    let mut previous: Option<DVector<f64>> = None;
    let r = hand.tendons.len();
    for k in 0..ticks {
        let time = k as f64 * dt;
        let at = |e: ProblemError| e.in_context(&format!("closed loop, tick {k}, t = {time:.4} s"));
        let state = lay.state(&y);
        let (reference_state, accel) = (&reference.states[k], &reference.accels[k]);
        let name = format!("{}/{k:04}", hand.name);
        let Distribution { mech, wrench, mut problem, sol } =
            distribute(hand, &bodies, &state, reference_state, accel, name, solver, previous.as_ref()).map_err(at)?;
        if !options.keep_grasp_matrix {
            let data = problem.data().clone();
            problem = InternalForceProblem::new(crate::problem::ProblemData {
                provenance: Provenance { grasp_matrix: None, ..data.provenance },
                ..data
            })?;
        }
        let s = mech.num_connection_components();
        let tensions = DVector::from_iterator(r, (0..r).map(|j| sol.fbar[s + j].max(0.0)));
        let planned = sol.fbar.rows(0, s).into_owned();
        if k == 0 {
            for (c, conn) in hand.connections.iter().enumerate() {
                let o = mech.connection_offset(c);
                for j in 0..conn.kind.components() {
                    y.x[lay.springs[c] + j] = planned[o + j] / conn.stiffness[j];
                }
            }
        }
        let drive = Drive::new(hand, tensions.clone(), &state.poses_with_ground());
        let (actual, _) = evaluate(hand, &bodies, &lay, &drive, &y, false)?;
        let motor_forces = mech.gamma() * &tensions;
        let margins = connection_margins(&problem, &sol.y);
        records.push(TickRecord {
            tick: k,
            time,
            state: lay.state(&y),
            reference_object: ellipse.position(time),
            wrench,
            tensions: tensions.clone(),
            motor_forces,
            planned_contact_forces: planned,
            contact_forces: actual,
            status: sol.status,
            iterations: sol.iterations,
            objective: sol.objective,
            max_violation: sol.max_violation,
            min_margin: sol.min_margin,
            connection_margins: margins,
        });
        previous = Some(sol.fbar.clone());
        if options.keep_problems {
            problems.push(problem);
        }
        for sub in 0..options.substeps {
            let t0 = time + sub as f64 * h;
            y = lie_rk4_step::<ProblemError, _>(&y, t0, h, |_, yy| {
                let (_, rate) = evaluate(hand, &bodies, &lay, &drive, yy, true)?;
                Ok(rate.expect("rates requested"))
            })
            .map_err(at)?;
            contact_events(hand, &lay, &mut y, t0 + h, &mut events);
        }
        progress(k + 1, ticks);
    }
    let reference_ticks = if options.check_reference {
        reference_distribution(hand, &bodies, &reference, solver, dt)?
    } else {
        Vec::new()
    };
    Ok(Recording {
        hand: hand.name.clone(),
        dt,
        step: h,
        ellipse,
        ticks: records,
        problems,
        events,
        solver: solver.name().to_string(),
        reference: reference_ticks,
        wall_seconds: t_start.elapsed().as_secs_f64(),
    })
}

/// One control tick's force distribution, what [`distribute`] returns.
struct Distribution {
    mech: crate::mechanics::mechanism::Mechanism,
    wrench: DVector<f64>,
    problem: InternalForceProblem,
    sol: Solution,
}

/// Eqs. (34)-(35) at one state: the mechanism at `state`, F^B by computed torque towards
/// `reference` (`accel` its accelerations), the internal-force problem `name`, and its
/// solution warm-started from the previous tick's forces `previous` (projected on this
/// tick's basis E). The closed loop and the reference check both take this path.
#[allow(clippy::too_many_arguments)]
fn distribute(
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
fn reference_distribution(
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
