//! `handforce record`: run the closed loop of section V on a hand file and write the
//! recorded states ([`load_recording`], in `read.rs`, reads them back; the report's motion
//! figures are drawn from them by `crate::report::trajectory_data`).
//!
//! # Output folder
//!
//! - `layout.json`: what the columns of the states are: `bodies` (names, in state order),
//!   `connections` (name, kind, number of force components c), `tendons` (names, in motor
//!   order), `dt_s` (tick), `integration_step_s`, `solver`.
//! - `states.jsonl`: one JSON object per control tick, in tick order, with the keys
//!   - `tick`, `time_s`;
//!   - `poses`: per body `[x, y, z, qw, qx, qy, qz]` (palm frame, m; unit quaternion);
//!   - `twists`: per body the body twist `[vx, vy, vz, wx, wy, wz]` (m/s, rad/s);
//!   - `contacts`: per connection `[u_i, v_i, u_k, v_k, psi]` (the contact coordinates of
//!     Montana's equations, eqs. 14-15);
//!   - `reference_object_m`: the reference barycenter `[x, y, z]`;
//!   - `wrench`: F^B of eq. (34) (6 per body, body frames);
//!   - `tensions_n`: the commanded tensions t (eq. 35), `motor_forces_n`: tau = Gamma t (eq. 36);
//!   - `planned_contact_forces`: the connection part of fbar (eq. 35), `contact_forces`: what
//!     the simulator's springs carry at that state (eq. 9), both c per connection in
//!     `layout.json` order;
//!   - `status`, `iterations`, `objective`, `max_violation`, `min_margin`,
//!     `connection_margins_n` (the smallest Table I margin -sigma of each connection).
//!   - `reference_status`, `reference_min_margin_n`, `reference_tightest_limit`: the best
//!     distribution along the *reference* motion at that tick (the solver's status there, its
//!     smallest margin and the limit that sets it), when the run checked the reference
//!     (null otherwise);
//!   - only in a run with a referee (`--forces flow`, or `--iterations K`; absent from the
//!     default run, whose bytes they would change): `y`, the free vector the controller
//!     applied (eq. 35, length e); `objective_optimal`, V* of the tick's problem from a
//!     converged `newton-ls` solved beside the loop (warm-started from its own previous
//!     answer, never fed to the loop); `gap`, `V(y) - V*` (`objective - objective_optimal`,
//!     nonnegative up to rounding); `tendon_margin_n`, the smallest Table II margin of the applied
//!     tensions; `within_limits`, whether every Table I and II limit holds at the applied
//!     forces (`max_violation` = 0). In `--forces flow`, `status` is `max_iterations` (a
//!     fixed number of Euler steps, not a converged solve; `numerical_error` if y is not
//!     finite) and `iterations` is the number of Euler steps over the tick.
//! - `problems.jsonl`: the internal-force problem of every tick, one instance object per
//!   line in the documented instance format, named `<folder name>/t0000`, ... (so that the
//!   folder is a problem set of its own for `solve`, `bench`, `export`, `report`, `score`);
//! - `hand.toml`: the hand file of the run (the report redraws the hand from it);
//! - `summary.json`: [`RunSummary`] (also written to `--summary-json` when given). A run
//!   with a referee adds the keys of
//!   [`GapSummary`](handforce_problems::sim::recording::GapSummary): `y_law` (`solve` or `flow`),
//!   `zeta_per_s`, `iteration_budget`, `referee`, `gap_median`, `gap_max`, `gap_settled`
//!   (median gap over the second half of the ticks), `within_limits_ticks`, `min_margin_n`
//!   (every limit, all ticks) and `min_tendon_margin_n`; `layout.json` then also has
//!   `y_law`, `zeta_per_s` and `referee`.
//!
//! # How y is chosen (`--forces`)
//!
//! - `solve` (default): the solver's answer at every tick, warm-started from the previous
//!   tick's forces. With `--iterations K` (a Newton solver only) the solver stops after K
//!   iterations per tick and the loop carries on with what it returned (real-time
//!   iteration); the run then has a referee, whose converged answer is applied at tick 0
//!   (the loop starts at the optimum).
//! - `flow --zeta Z`: the paper's dynamic optimisation, y integrated with the plant by eq.
//!   (32) at the integration step (`handforce_problems::sim::flow`: one explicit Euler
//!   step per integration step on the tick's problem, carried to the next tick's basis E
//!   like a warm start, y(0) the minimiser of tick 0). `--solver` is then the referee.
//!
//! [`load_recording`] reads such a folder back (the motion figures of `report --sets DIR`).

use std::io::Write;
use std::path::{Path, PathBuf};

use handforce_problems::hand::{Hand, PAPER_TOML};
use handforce_problems::problem::instance::to_json;
use handforce_problems::sim::{
    simulate_with_referee, Recording, ReferenceTick, RunSummary, SimulationOptions, TickRecord, YLaw, Zeta,
};
use handforce_problems::ForceSolver;
use handforce_solvers::registry::Registry;
use serde_json::{json, Value};

use crate::progress::Progress;
use crate::Error;
use handforce_problems::io::ensure_dir;

mod read;
pub use read::load_recording;

/// Options of `handforce record`.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Hand file; `None`: the paper's hand ([`Hand::paper`]).
    pub hand: Option<PathBuf>,
    /// Simulated seconds; `None`: the hand file's task duration.
    pub duration: Option<f64>,
    /// Control rate (Hz); `None`: the hand file's.
    pub rate_hz: Option<f64>,
    /// Force-distribution solver (a registry name).
    pub solver: String,
    /// Output folder.
    pub out: PathBuf,
    /// Where to write a copy of the summary.
    pub summary_json: Option<PathBuf>,
    /// How y is chosen at every tick (module documentation, `--forces`).
    pub forces: Forces,
    /// zeta of eq. (32) (1/s), required by [`Forces::Flow`] and refused otherwise.
    pub zeta: Option<f64>,
    /// Iteration budget per tick of a Newton `solver` (>= 1), with [`Forces::Solve`] only.
    pub iterations: Option<usize>,
}

/// `record --forces`: how the controller chooses y at every tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Forces {
    /// The solver's answer (to convergence, or within `--iterations`).
    #[default]
    Solve,
    /// The flow of eq. (32) integrated with the plant.
    Flow,
}

/// The referee of runs that measure the gap: a converged newton-ls.
pub const REFEREE: &str = "newton-ls";

/// The loop's y law, its solver and its referee for `opts` (module documentation): a typed
/// error naming `zeta` or `iterations` when they do not fit `--forces`, or when the
/// iteration budget is given for a solver that is not a Newton solver.
#[allow(clippy::type_complexity)]
pub fn loop_solvers(
    opts: &RecordOptions,
    registry: &Registry,
) -> Result<(YLaw, Box<dyn ForceSolver>, Option<Box<dyn ForceSolver>>), Error> {
    let law = match (opts.forces, opts.zeta) {
        (Forces::Flow, Some(z)) => YLaw::Flow(Zeta::new(z)?),
        (Forces::Flow, None) => return Err(invalid("zeta", "required with --forces flow (1/s, finite, > 0)")),
        (Forces::Solve, Some(_)) => return Err(invalid("zeta", "only with --forces flow")),
        (Forces::Solve, None) => YLaw::Solve,
    };
    let solver = match opts.iterations {
        None => registry.create(&opts.solver)?,
        Some(_) if law != YLaw::Solve => return Err(invalid("iterations", "only with --forces solve")),
        Some(0) => return Err(invalid("iterations", "must be >= 1, found 0")),
        Some(k) => budgeted_newton(&opts.solver, k)?,
    };
    let referee = if opts.iterations.is_some() { Some(registry.create(REFEREE)?) } else { None };
    Ok((law, solver, referee))
}

fn invalid(field: &str, reason: &str) -> Error {
    Error::Problem(handforce_problems::ProblemError::invalid(field, reason))
}

/// The Newton solver `name` with its default settings but at most `k` iterations per solve.
fn budgeted_newton(name: &str, k: usize) -> Result<Box<dyn ForceSolver>, Error> {
    use handforce_solvers::newton::{NewtonFlow, NewtonLineSearch, NewtonSettings, NewtonTrustRegion};
    Ok(match name {
        NewtonLineSearch::NAME => {
            Box::new(NewtonLineSearch::new(NewtonSettings { max_iterations: k, ..Default::default() })?)
        }
        NewtonTrustRegion::NAME => {
            Box::new(NewtonTrustRegion::new(NewtonSettings { max_iterations: k, ..Default::default() })?)
        }
        NewtonFlow::NAME => Box::new(NewtonFlow::new(NewtonSettings { max_iterations: k, ..Default::default() })?),
        other => {
            return Err(invalid(
                "iterations",
                &format!(
                    "an iteration budget needs a Newton solver (newton-ls, newton-tr, newton-flow), not {other:?}"
                ),
            ))
        }
    })
}

/// Load the hand of `path` (or the paper's) with the text of its file.
pub fn load_hand(path: Option<&Path>) -> Result<(Hand, String), Error> {
    Ok(match path {
        Some(p) => {
            let hand = Hand::from_path(p)?;
            (hand, std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?)
        }
        None => (Hand::paper()?, PAPER_TOML.to_string()),
    })
}

/// The name of the instances of a recording in `out`: the folder's own name.
fn set_name(out: &Path) -> String {
    let canonical = out.canonicalize().unwrap_or_else(|_| out.to_path_buf());
    canonical.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "recording".into())
}

/// Run the closed loop with `solver` (and `referee` beside it,
/// [`simulate_with_referee`]), reporting every tick to `progress`.
pub fn simulate_with_progress(
    hand: &Hand,
    options: &SimulationOptions,
    solver: &mut dyn ForceSolver,
    referee: Option<&mut dyn ForceSolver>,
    progress: &mut dyn Progress,
) -> Result<Recording, Error> {
    progress.start("closed loop", options.ticks() as u64);
    let rec = simulate_with_referee(hand, solver, referee, options, &mut |k, _| progress.advance(k as u64));
    progress.finish();
    Ok(rec?)
}

/// `handforce record`: simulate with the solver `opts.solver` of `registry`, write the
/// folder of the module documentation, return the summary.
pub fn run_record(opts: &RecordOptions, registry: &Registry, progress: &mut dyn Progress) -> Result<RunSummary, Error> {
    let (hand, hand_text) = load_hand(opts.hand.as_deref())?;
    let mut options = SimulationOptions::from_hand(&hand);
    options.keep_problems = true;
    if let Some(d) = opts.duration {
        options.duration = d;
    }
    if let Some(r) = opts.rate_hz {
        options.rate_hz = r;
    }
    // an unknown solver or a bad zeta or budget is an error before anything is written
    let (law, mut solver, mut referee) = loop_solvers(opts, registry)?;
    options.y_law = law;
    ensure_dir(&opts.out)?;
    // summary.json says a run is complete: remove an earlier run's before this one starts,
    // write this one's last, so that a killed or failed run never looks complete
    let summary_path = opts.out.join("summary.json");
    match std::fs::remove_file(&summary_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(&summary_path, e)),
        _ => {}
    }
    let rec = simulate_with_progress(
        &hand,
        &options,
        solver.as_mut(),
        referee.as_deref_mut().map(|r| r as &mut dyn ForceSolver),
        progress,
    )?;
    let mut summary = rec.summary(&hand);
    if let Some(m) = summary.measured.as_mut() {
        m.iteration_budget = opts.iterations;
    }
    let write = |path: &Path, text: String| {
        handforce_problems::io::write_atomic(path, text.as_bytes()).map_err(|e| Error::io(path, e))
    };
    write(&opts.out.join("hand.toml"), hand_text)?;
    write(&opts.out.join("layout.json"), serde_json::to_string_pretty(&layout(&hand, &rec)).expect("json"))?;
    write_lines(
        &opts.out.join("states.jsonl"),
        rec.ticks.iter().enumerate().map(|(k, t)| tick_json(t, rec.reference.get(k)).to_string() + "\n"),
    )?;
    let name = set_name(&opts.out);
    write_lines(
        &opts.out.join(crate::select::RECORDING_PROBLEMS),
        rec.problems.iter().enumerate().map(|(k, p)| {
            let mut json = to_json(p);
            json["name"] = json!(format!("{name}/t{k:04}"));
            json.to_string() + "\n"
        }),
    )?;
    let text = serde_json::to_string_pretty(&summary).expect("summary serialises");
    if let Some(p) = &opts.summary_json {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            ensure_dir(dir)?;
        }
        write(p, text.clone())?;
    }
    write(&summary_path, text)?;
    Ok(summary)
}

/// What `record` says on stderr when some ticks did not end `optimal`: how many, and the
/// worst ([`RunSummary::worst_tick`]); `None` when every tick is optimal.
pub fn not_optimal_note(summary: &RunSummary) -> Option<String> {
    let w = summary.worst_tick.as_ref()?;
    Some(format!(
        "{} of {} ticks not optimal; worst at tick {} (t = {:.4} s): {}, max violation {:.3e} N, smallest margin {:.3e} N",
        summary.ticks - summary.optimal_ticks,
        summary.ticks,
        w.tick,
        w.time_s,
        w.status.as_str(),
        w.max_violation,
        w.min_margin
    ))
}

/// Write `lines` (each ending in a newline) to `path`, atomically.
fn write_lines(path: &Path, lines: impl Iterator<Item = String>) -> Result<(), Error> {
    let io = |e| Error::io(path, e);
    let mut w = handforce_problems::io::AtomicFile::create(path).map_err(io)?;
    for l in lines {
        w.write_all(l.as_bytes()).map_err(io)?;
    }
    w.commit().map_err(io)
}

fn layout(hand: &Hand, rec: &Recording) -> Value {
    let mut layout = json!({
        "format": "handforce.states",
        "version": 1,
        "hand": hand.name,
        "solver": rec.solver,
        "dt_s": rec.dt,
        "integration_step_s": rec.step,
        "bodies": hand.bodies.iter().map(|b| b.name.clone()).collect::<Vec<_>>(),
        "connections": hand.connections.iter().map(|c| json!({
            "name": c.name,
            "kind": format!("{:?}", c.kind),
            "components": c.kind.components(),
        })).collect::<Vec<_>>(),
        "tendons": hand.tendons.iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
    });
    if let Some(referee) = &rec.referee {
        layout["referee"] = json!(referee);
        layout["y_law"] = json!(rec.y_law.as_str());
        layout["zeta_per_s"] = json!(match rec.y_law {
            YLaw::Flow(z) => Some(z.get()),
            YLaw::Solve => None,
        });
    }
    layout
}

fn vec_of(v: &nalgebra::DVector<f64>) -> Vec<f64> {
    v.iter().copied().collect()
}

/// One line of `states.jsonl` (module documentation), with the reference check's tick when
/// the run made one.
pub fn tick_json(t: &TickRecord, reference: Option<&ReferenceTick>) -> Value {
    let poses: Vec<[f64; 7]> = t
        .state
        .poses
        .iter()
        .map(|p| {
            let (v, q) = (p.translation.vector, p.rotation.quaternion());
            [v.x, v.y, v.z, q.w, q.i, q.j, q.k]
        })
        .collect();
    let twists: Vec<Vec<f64>> = t.state.twists.iter().map(|w| w.iter().copied().collect()).collect();
    let contacts: Vec<[f64; 5]> =
        t.state.contacts.iter().map(|c| [c.alpha_i[0], c.alpha_i[1], c.alpha_k[0], c.alpha_k[1], c.psi]).collect();
    let r = t.reference_object;
    let mut line = json!({
        "tick": t.tick,
        "time_s": t.time,
        "poses": poses,
        "twists": twists,
        "contacts": contacts,
        "reference_object_m": [r.x, r.y, r.z],
        "wrench": vec_of(&t.wrench),
        "tensions_n": vec_of(&t.tensions),
        "motor_forces_n": vec_of(&t.motor_forces),
        "planned_contact_forces": vec_of(&t.planned_contact_forces),
        "contact_forces": vec_of(&t.contact_forces),
        "status": t.status,
        "iterations": t.iterations,
        "objective": t.objective,
        "max_violation": t.max_violation,
        "min_margin": t.min_margin,
        "connection_margins_n": t.connection_margins,
        "reference_status": reference.map(|r| r.status),
        "reference_min_margin_n": reference.map(|r| r.min_margin),
        "reference_tightest_limit": reference.and_then(|r| r.tightest.first()).map(|l| l.limit.clone()),
    });
    if let Some(v) = t.optimal_objective {
        line["y"] = json!(vec_of(&t.y));
        line["objective_optimal"] = json!(v);
        line["gap"] = json!(t.objective - v);
        line["tendon_margin_n"] = json!(t.tendon_margin);
        line["within_limits"] = json!(t.within_limits());
    }
    line
}
