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
//! ([`Hand::mechanism`]) and assemble it; `F^B` by eq. (34) ([`computed_torque`](crate::sim::task::computed_torque)); the
//! problem `fbar = G_K^R F^B + E y` (eq. 35) solved by the given solver, warm-started from
//! the prediction `3 f[k-1] - 3 f[k-2] + f[k-3]` of the previous ticks' forces (the secant
//! `2 f[k-1] - f[k-2]` at tick 2, the previous tick's alone at tick 1;
//! [`Start::Predicted`](crate::problem::solver::Start)),
//! projected on the new basis ([`InternalForceProblem::warm_start_from`], since the basis
//! itself changes from tick to tick, though each tick's E is turned to the one of its span
//! nearest the previous tick's:
//! [`Distribution::align_basis`](crate::mechanics::distribution::Distribution::align_basis));
//! tensions `t` = the tendon
//! part of fbar (clamped at 0: a tendon cannot push) and motor forces `tau = Gamma t`
//! (eq. 36; Gamma = identity in the paper's hand). At tick 0 the spring states are set to
//! the planned contact forces, `s = f / K`, so the loop starts in equilibrium.
//!
//! That is [`YLaw::Solve`], the default. With [`YLaw::Flow`] y is instead a state of the
//! loop integrated by eq. (32) beside the plant ([`crate::sim::flow`]). Either way a
//! *referee* ([`simulate_with_referee`]: a converged solver, warm-started from its own
//! previous answers) can solve every tick's problem beside the loop, without feeding the
//! loop, to record the gap `V(y) - V*` of the y the controller applied
//! ([`TickRecord::optimal_objective`]).

#![allow(non_snake_case)]

use std::time::Instant;

use nalgebra::DVector;

use super::controller::{connection_margins, reference_distribution, solve_warm, tick_problem};
use super::flow::{euler_step, FlowWorkspace, YLaw};
use super::plant::{contact_events, evaluate, Drive, Layout};
use super::recording::{ContactEvents, Recording, TickRecord};
use crate::bounds;
use crate::error::ProblemError;
use crate::hand::Hand;
use crate::mechanics::dynamics::{lie_rk4_step, LieState};
use crate::problem::solver::{ForceSolver, Outcome, Solution, WarmChain};
use crate::problem::{InternalForceProblem, Provenance};
use crate::sim::task::{pack_coords, reference_trajectory, Ellipse, Reference};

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
    /// How y is chosen at every tick: solved (the default) or integrated by eq. (32).
    pub y_law: YLaw,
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
            y_law: YLaw::Solve,
        }
    }

    /// Check the options against [`crate::bounds`]: rate in (0, 100 kHz], duration in
    /// (0, 3600 s], substeps in 1..=1000, at most 10^6 ticks and 2 10^7 integration steps.
    pub fn validate(&self) -> Result<(), ProblemError> {
        bounds::positive_up_to("rate_hz", self.rate_hz, bounds::MAX_RATE_HZ)?;
        bounds::positive_up_to("duration", self.duration, bounds::MAX_DURATION_S)?;
        bounds::count("substeps", self.substeps, bounds::MAX_SUBSTEPS)?;
        let ticks = self.ticks().max(1);
        bounds::count("ticks (duration x rate)", ticks, bounds::MAX_TICKS)?;
        bounds::count("integration steps (ticks x substeps)", ticks.saturating_mul(self.substeps), bounds::MAX_STEPS)
    }

    /// Number of control ticks, `round(duration * rate_hz)` (saturating).
    pub fn ticks(&self) -> usize {
        (self.duration * self.rate_hz).round() as usize
    }
}

/// Run the closed loop (module documentation) for `options.ticks()` ticks with `solver`,
/// calling `progress(tick, total)` after every tick.
pub fn simulate(
    hand: &Hand,
    solver: &mut dyn ForceSolver,
    options: &SimulationOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Recording, ProblemError> {
    simulate_with_referee(hand, solver, None, options, progress)
}

/// [`simulate`] with a `referee`: a converged solver that solves every tick's problem beside
/// the loop (warm-started from its own previous answers, never feeding the loop) so that
/// every [`TickRecord`] has V* and the gap of the applied y. The one exception is tick 0,
/// which applies the referee's answer, so that a budgeted solver starts at the optimum as
/// the flow does (the springs start in equilibrium with it). The referee also runs the
/// reference check in place of `solver` (the best any controller can do, whatever
/// `solver`'s budget).
///
/// With [`YLaw::Flow`], `solver` is not used by the loop: y(0) is the minimiser of the first
/// tick's problem found by the referee (or by `solver` when there is none, which then also
/// acts as the referee).
pub fn simulate_with_referee(
    hand: &Hand,
    solver: &mut dyn ForceSolver,
    mut referee: Option<&mut dyn ForceSolver>,
    options: &SimulationOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Recording, ProblemError> {
    let t_start = Instant::now();
    options.validate()?;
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
    let mut previous = WarmChain::default();
    // the referee's own chain of warm starts, beside the loop
    let mut previous_optimum = WarmChain::default();
    let mut flow_ws: Option<FlowWorkspace> = None;
    let referee_name = match (&referee, options.y_law) {
        (Some(r), _) => Some(r.name().to_string()),
        (None, YLaw::Flow(_)) => Some(solver.name().to_string()),
        (None, YLaw::Solve) => None,
    };
    let r = hand.tendons.len();
    // the previous tick's E, to which each tick's is turned (continuous along the motion)
    let mut basis: Option<nalgebra::DMatrix<f64>> = None;
    for k in 0..ticks {
        let time = k as f64 * dt;
        let at = |e: ProblemError| e.in_context(&format!("closed loop, tick {k}, t = {time:.4} s"));
        let state = lay.state(&y);
        let (reference_state, accel) = (&reference.states[k], &reference.accels[k]);
        let name = format!("{}/{k:04}", hand.name);
        let (mech, wrench, mut problem) =
            tick_problem(hand, &bodies, &state, reference_state, accel, name, basis.as_ref()).map_err(at)?;
        basis = Some(problem.internal_basis().clone());
        // V* beside the loop: the referee, or the solver itself when the flow drives y
        let optimum = match (&mut referee, options.y_law) {
            (Some(referee), _) => Some(solve_warm(&mut **referee, &problem, &previous_optimum)),
            (None, YLaw::Flow(_)) => Some(solve_warm(solver, &problem, &previous_optimum)),
            (None, YLaw::Solve) => None,
        };
        if let Some(o) = &optimum {
            previous_optimum.push(o.fbar.clone());
        }
        let sol = match options.y_law {
            // with a referee, tick 0 applies its converged answer: the loop starts at the
            // optimum whatever the solver's budget, as the flow does
            YLaw::Solve if k == 0 && optimum.is_some() => optimum.clone().expect("checked"),
            YLaw::Solve => solve_warm(solver, &problem, &previous),
            YLaw::Flow(_) => {
                let y = match previous.last() {
                    None => optimum.as_ref().expect("the flow always has V*").y.clone(),
                    Some(f) => problem.warm_start_from(f).ok_or_else(|| {
                        at(ProblemError::invalid("y", "the flow's y cannot be carried to this tick's basis E"))
                    })?,
                };
                // a fixed number of Euler steps, not a converged solve: judged as max_iterations
                Solution::assess("flow", &problem, Outcome::MaxIterations, y, options.substeps, 0.0, 0.0)
            }
        };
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
        let (margins, tendon_margin) = connection_margins(&problem, &sol.y);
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
            tendon_margin,
            y: sol.y.clone(),
            optimal_objective: optimum.map(|o| o.objective),
        });
        let mut y_flow = sol.y;
        let fbar = sol.fbar;
        for sub in 0..options.substeps {
            let t0 = time + sub as f64 * h;
            if let YLaw::Flow(zeta) = options.y_law {
                let ws = flow_ws.get_or_insert_with(|| FlowWorkspace::new(&problem));
                euler_step(&problem, &mut y_flow, zeta, h, ws).map_err(at)?;
            }
            y = lie_rk4_step::<ProblemError, _>(&y, t0, h, |_, yy| {
                let (_, rate) = evaluate(hand, &bodies, &lay, &drive, yy, true)?;
                Ok(rate.expect("rates requested"))
            })
            .map_err(at)?;
            contact_events(hand, &lay, &mut y, t0 + h, &mut events);
        }
        previous.push(match options.y_law {
            YLaw::Flow(_) => problem.fbar(&y_flow),
            YLaw::Solve => fbar,
        });
        if options.keep_problems {
            problems.push(problem);
        }
        progress(k + 1, ticks);
    }
    let reference_ticks = if options.check_reference {
        match referee {
            Some(referee) => reference_distribution(hand, &bodies, &reference, referee, dt)?,
            None => reference_distribution(hand, &bodies, &reference, solver, dt)?,
        }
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
        solver: match options.y_law {
            YLaw::Solve => solver.name().to_string(),
            YLaw::Flow(_) => "flow".to_string(),
        },
        referee: referee_name,
        y_law: options.y_law,
        reference: reference_ticks,
        wall_seconds: t_start.elapsed().as_secs_f64(),
    })
}
