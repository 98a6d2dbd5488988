//! What a closed-loop run records: every tick ([`TickRecord`]), the contact events, the
//! best distribution along the reference motion ([`ReferenceTick`]), and the figures of
//! merit of the run ([`RunSummary`], the `summary.json` of the `record` verb).

use crate::hand::{Hand, HandState};
use crate::problem::solver::Status;
use crate::problem::{InternalForceProblem, TightLimit};
use crate::sim::flow::YLaw;
use crate::sim::task::Ellipse;
use crate::stats::median;
use nalgebra::DVector;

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
    /// The smallest Table II margin over the tendons (min of `t - t_min`, `t_max - t`), N.
    pub tendon_margin: f64,
    /// The y the controller applied (eq. 35), length e.
    pub y: DVector<f64>,
    /// V* of this tick's problem, from the referee solved beside the loop
    /// ([`simulate_with_referee`](crate::sim::simulate_with_referee)); `None` without one.
    pub optimal_objective: Option<f64>,
}

impl TickRecord {
    /// Smallest margin over the contact constraints (Table I) only: the smallest of
    /// [`TickRecord::connection_margins`] (infinite without connections).
    pub fn contact_margin(&self) -> f64 {
        self.connection_margins.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// `V(y) - V*` of the applied y (>= 0 up to rounding when the referee converged), when
    /// the run had a referee.
    pub fn gap(&self) -> Option<f64> {
        self.optimal_objective.map(|v| self.objective - v)
    }

    /// Every Table I and II limit holds at the applied forces (`max_violation` = 0).
    pub fn within_limits(&self) -> bool {
        self.max_violation == 0.0
    }
}

/// Separation and slip events of one connection.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// The problems of every tick (when [`SimulationOptions::keep_problems`](crate::sim::SimulationOptions::keep_problems)).
    pub problems: Vec<InternalForceProblem>,
    /// Contact events, per connection.
    pub events: Vec<ContactEvents>,
    /// Solver name (`flow` when y followed eq. 32).
    pub solver: String,
    /// The solver that measured V* beside the loop, if any.
    pub referee: Option<String>,
    /// How y was chosen.
    pub y_law: YLaw,
    /// The distribution along the reference motion, one per tick (when
    /// [`SimulationOptions::check_reference`](crate::sim::SimulationOptions::check_reference)).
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

/// Where a run was worst: a tick whose solve did not end `optimal` ([`RunSummary::worst_tick`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WorstTick {
    /// Tick index.
    pub tick: usize,
    /// Time (s).
    pub time_s: f64,
    /// The solver's status there.
    pub status: Status,
    /// Worst violation of the true constraints there (N; 0 when every limit holds).
    pub max_violation: f64,
    /// Smallest margin there (N; negative when a limit is violated).
    pub min_margin: f64,
}

impl WorstTick {
    /// The worst of the ticks of `ticks` that are not `optimal`: largest violation first,
    /// then smallest margin (NaN counts as worst).
    pub fn of(ticks: &[TickRecord]) -> Option<Self> {
        let key = |t: &TickRecord| {
            let v = if t.max_violation.is_nan() { f64::INFINITY } else { t.max_violation };
            let m = if t.min_margin.is_nan() { f64::NEG_INFINITY } else { t.min_margin };
            (v, -m)
        };
        ticks
            .iter()
            .filter(|t| t.status != Status::Optimal)
            .max_by(|a, b| {
                let (ka, kb) = (key(a), key(b));
                ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(b.tick.cmp(&a.tick))
            })
            .map(|t| Self {
                tick: t.tick,
                time_s: t.time,
                status: t.status,
                max_violation: t.max_violation,
                min_margin: t.min_margin,
            })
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
    /// The worst tick that did not end `optimal` (largest violation, then smallest margin);
    /// `None` when every tick is optimal.
    pub worst_tick: Option<WorstTick>,
    /// Connections that separated or slipped at least once.
    pub lost_contacts: usize,
    /// Per-connection events (only those with events).
    pub contact_events: Vec<ContactEvents>,
    /// Reference states whose best distribution holds every limit (of `ticks`; `None`
    /// without [`SimulationOptions::check_reference`](crate::sim::SimulationOptions::check_reference)).
    pub reference_optimal_ticks: Option<usize>,
    /// Smallest margin of the best distribution along the reference motion (N).
    pub reference_min_margin_n: Option<f64>,
    /// First time the reference motion has no distribution holding every limit (s).
    pub reference_first_infeasible_s: Option<f64>,
    /// Time of the reference state with the smallest margin (s).
    pub reference_tightest_s: Option<f64>,
    /// The tightest limits there, tightest first (empty without the reference check).
    pub reference_tightest_limits: Vec<TightLimit>,
    /// Per finger with tendons named `t1` ... `t8` (the paper's pattern: `t1`, `t3` the
    /// flexors of the distal joints, `t2`, `t4`..`t8` the extensors and ab/adductors), by
    /// finger name: the median over ticks of mean(t1, t3) / mean(t2, t4..t8), the paper's
    /// "about an order of magnitude" claim. Fingers without those tendons are left out.
    pub flexor_ratios: std::collections::BTreeMap<String, f64>,
    /// Mean solver iterations per tick.
    pub mean_iterations: f64,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// The applied y against V*, when the run had a referee (absent from `summary.json`
    /// otherwise, so that the default run's summary keeps its keys).
    #[serde(flatten)]
    pub measured: Option<GapSummary>,
}

/// The keys a run with a referee adds to its summary: how y was chosen and how far the
/// applied y was from the minimiser of every tick.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GapSummary {
    /// `solve` or `flow` ([`YLaw`]).
    pub y_law: String,
    /// zeta of eq. (32) (1/s), for the flow.
    pub zeta_per_s: Option<f64>,
    /// The solver's iteration limit per tick, when the run set one (`record --iterations`).
    pub iteration_budget: Option<usize>,
    /// The solver that measured V* beside the loop.
    pub referee: String,
    /// Median over ticks of `V(y) - V*`.
    pub gap_median: f64,
    /// Largest `V(y) - V*`.
    pub gap_max: f64,
    /// Median of `V(y) - V*` over the second half of the ticks: the neighbourhood the loop
    /// settles in.
    pub gap_settled: f64,
    /// Ticks at which every Table I and II limit holds at the applied forces.
    pub within_limits_ticks: usize,
    /// Smallest margin over every limit of the applied forces, all ticks (N).
    pub min_margin_n: f64,
    /// Smallest Table II (tendon) margin of the applied forces, all ticks (N).
    pub min_tendon_margin_n: f64,
}

impl Recording {
    /// The median over ticks of mean(t1, t3) / mean(t2, t4..t8) of `finger`'s tendons
    /// ([`RunSummary::flexor_ratios`]); `None` when it lacks one of them.
    pub fn flexor_ratio(&self, hand: &Hand, finger: &str) -> Option<f64> {
        let idx = |j: usize| hand.tendon_index(&format!("{finger}/t{j}"));
        // t5 is a flexor but the paper plots it with the low tensions (Fig. 6): the issue's
        // criterion compares 1 and 3 with 2 and 4..8
        let flex = [1, 3].iter().map(|&j| idx(j)).collect::<Option<Vec<usize>>>()?;
        let anta = [2, 4, 5, 6, 7, 8].iter().map(|&j| idx(j)).collect::<Option<Vec<usize>>>()?;
        let mean = |t: &DVector<f64>, ids: &[usize]| ids.iter().map(|&j| t[j]).sum::<f64>() / ids.len() as f64;
        let ratios: Vec<f64> = self.ticks.iter().map(|t| mean(&t.tensions, &flex) / mean(&t.tensions, &anta)).collect();
        Some(median(&ratios))
    }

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
        let tightest_reference = self.reference.iter().min_by(|a, b| a.min_margin.total_cmp(&b.min_margin));
        let flexor_ratios =
            hand.fingers.iter().filter_map(|f| self.flexor_ratio(hand, &f.name).map(|r| (f.name.clone(), r))).collect();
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
            worst_tick: WorstTick::of(&self.ticks),
            lost_contacts: events.len(),
            contact_events: events,
            reference_optimal_ticks: (!self.reference.is_empty())
                .then(|| self.reference.iter().filter(|r| r.status == Status::Optimal).count()),
            reference_min_margin_n: self.reference.iter().map(|r| r.min_margin).reduce(f64::min),
            reference_first_infeasible_s: self.reference.iter().find(|r| r.status != Status::Optimal).map(|r| r.time),
            reference_tightest_s: tightest_reference.map(|r| r.time),
            reference_tightest_limits: tightest_reference.map(|r| r.tightest.clone()).unwrap_or_default(),
            flexor_ratios,
            mean_iterations: self.ticks.iter().map(|t| t.iterations as f64).sum::<f64>() / n,
            wall_seconds: self.wall_seconds,
            measured: self.gap_summary(),
        }
    }

    /// [`GapSummary`] of a run with a referee.
    fn gap_summary(&self) -> Option<GapSummary> {
        let referee = self.referee.clone()?;
        let gaps: Vec<f64> = self.ticks.iter().filter_map(TickRecord::gap).collect();
        let settled = &gaps[gaps.len() / 2..];
        let fmin = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::INFINITY, f64::min);
        Some(GapSummary {
            y_law: self.y_law.as_str().to_string(),
            zeta_per_s: match self.y_law {
                YLaw::Flow(z) => Some(z.get()),
                YLaw::Solve => None,
            },
            iteration_budget: None,
            referee,
            gap_median: median(&gaps),
            gap_max: gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            gap_settled: median(settled),
            within_limits_ticks: self.ticks.iter().filter(|t| t.within_limits()).count(),
            min_margin_n: fmin(&mut self.ticks.iter().map(|t| t.min_margin)),
            min_tendon_margin_n: fmin(&mut self.ticks.iter().map(|t| t.tendon_margin)),
        })
    }
}
