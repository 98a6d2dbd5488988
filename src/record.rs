//! `handforce record`: run the closed loop of section V on a hand file and write the
//! recorded states, and the trajectory data of the report (Figs. 3-6 of the paper).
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

use handforce_problems::hand::{Finger, Hand, HandState, PAPER_TOML};
use handforce_problems::mechanics::surface::Surface;
use handforce_problems::problem::instance::to_json;
use handforce_problems::sim::{
    simulate_with_referee, ContactEvents, Recording, ReferenceTick, RunSummary, SimulationOptions, TickRecord, YLaw,
    Zeta,
};
use handforce_problems::ForceSolver;
use handforce_solvers::registry::Registry;
use serde_json::{json, Value};

use crate::progress::Progress;
use crate::report::{NamedSeries, Plane, Segment, SegmentKind, Snapshot, Sphere, SphereKind, TrajectoryData};
use crate::Error;
use handforce_problems::io::ensure_dir;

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

/// One line of `states.jsonl`, as [`load_recording`] reads it back.
#[derive(serde::Deserialize)]
struct StateLine {
    tick: usize,
    time_s: f64,
    poses: Vec<[f64; 7]>,
    twists: Vec<[f64; 6]>,
    contacts: Vec<[f64; 5]>,
    reference_object_m: [f64; 3],
    wrench: Vec<Option<f64>>,
    tensions_n: Vec<Option<f64>>,
    motor_forces_n: Vec<Option<f64>>,
    planned_contact_forces: Vec<Option<f64>>,
    contact_forces: Vec<Option<f64>>,
    status: handforce_problems::Status,
    iterations: usize,
    objective: Option<f64>,
    max_violation: Option<f64>,
    min_margin: Option<f64>,
    connection_margins_n: Vec<Option<f64>>,
    #[serde(default)]
    reference_status: Option<handforce_problems::Status>,
    #[serde(default)]
    reference_min_margin_n: Option<f64>,
    #[serde(default)]
    reference_tightest_limit: Option<String>,
    #[serde(default)]
    y: Vec<Option<f64>>,
    #[serde(default)]
    objective_optimal: Option<f64>,
    #[serde(default)]
    tendon_margin_n: Option<f64>,
}

/// A JSON number that may have been written as `null` (not finite): NaN.
fn num(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn dvec(v: &[Option<f64>]) -> nalgebra::DVector<f64> {
    nalgebra::DVector::from_iterator(v.len(), v.iter().map(|x| num(*x)))
}

/// Read a recording folder written by `handforce record` (module documentation): its hand
/// (`hand.toml`), its ticks (`states.jsonl`), its layout and its contact events, as the
/// [`Recording`] the report draws. The problems themselves are not loaded (they are the
/// folder's `problems.jsonl`, read as a target). A missing or malformed file is an error
/// naming it (and the line, for `states.jsonl`).
pub fn load_recording(dir: &Path) -> Result<(Hand, Recording), Error> {
    let read = |name: &str| -> Result<(PathBuf, String), Error> {
        let path = dir.join(name);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        Ok((path, text))
    };
    let malformed = |path: &Path, line: Option<usize>, message: String| {
        Error::from(handforce_problems::ProblemError::Malformed { path: String::new(), message }.in_file(path, line))
    };
    let (hand_path, hand_text) = read("hand.toml")?;
    let hand = Hand::from_toml_str(&hand_text).map_err(|e| Error::from(e.in_file(&hand_path, None)))?;
    let (layout_path, layout_text) = read("layout.json")?;
    let layout: Value = serde_json::from_str(&layout_text).map_err(|e| malformed(&layout_path, None, e.to_string()))?;
    let field = |key: &str| {
        layout.get(key).cloned().ok_or_else(|| malformed(&layout_path, None, format!("missing key `{key}`")))
    };
    let dt = field("dt_s")?.as_f64().ok_or_else(|| malformed(&layout_path, None, "`dt_s` is not a number".into()))?;
    let step = field("integration_step_s")?.as_f64().unwrap_or(f64::NAN);
    let solver = field("solver")?.as_str().unwrap_or_default().to_string();
    let referee = layout.get("referee").and_then(Value::as_str).map(str::to_string);
    let y_law = match layout.get("zeta_per_s").and_then(Value::as_f64) {
        Some(z) => YLaw::Flow(Zeta::new(z).map_err(|e| malformed(&layout_path, None, e.to_string()))?),
        None => YLaw::Solve,
    };
    let (states_path, states_text) = read("states.jsonl")?;
    let (n, m) = (hand.num_bodies(), hand.connections.len());
    let mut ticks = Vec::new();
    let mut reference = Vec::new();
    for (k, line) in states_text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let bad = |message: String| malformed(&states_path, Some(k + 1), message);
        let l: StateLine = serde_json::from_str(line).map_err(|e| bad(e.to_string()))?;
        if l.poses.len() != n || l.twists.len() != n || l.contacts.len() != m {
            return Err(bad(format!("{n} bodies and {m} connections expected (hand.toml)")));
        }
        let state = HandState {
            poses: l
                .poses
                .iter()
                .map(|p| {
                    let q = nalgebra::Quaternion::new(p[3], p[4], p[5], p[6]);
                    handforce_problems::mechanics::geometry::Pose::from_parts(
                        nalgebra::Translation3::new(p[0], p[1], p[2]),
                        nalgebra::UnitQuaternion::from_quaternion(q),
                    )
                })
                .collect(),
            twists: l.twists.iter().map(|w| handforce_problems::mechanics::geometry::Vec6::from_row_slice(w)).collect(),
            contacts: l
                .contacts
                .iter()
                .map(|c| {
                    handforce_problems::mechanics::rolling::ContactCoordinates::new(
                        nalgebra::Vector2::new(c[0], c[1]),
                        nalgebra::Vector2::new(c[2], c[3]),
                        c[4],
                    )
                })
                .collect(),
        };
        if let (Some(status), Some(margin)) = (l.reference_status, l.reference_min_margin_n) {
            let tightest = l
                .reference_tightest_limit
                .iter()
                .map(|limit| handforce_problems::problem::TightLimit { limit: limit.clone(), margin_n: margin })
                .collect();
            reference.push(ReferenceTick { time: l.time_s, status, min_margin: margin, tightest });
        }
        let r = l.reference_object_m;
        ticks.push(TickRecord {
            tick: l.tick,
            time: l.time_s,
            state,
            reference_object: nalgebra::Vector3::new(r[0], r[1], r[2]),
            wrench: dvec(&l.wrench),
            tensions: dvec(&l.tensions_n),
            motor_forces: dvec(&l.motor_forces_n),
            planned_contact_forces: dvec(&l.planned_contact_forces),
            contact_forces: dvec(&l.contact_forces),
            status: l.status,
            iterations: l.iterations,
            objective: num(l.objective),
            max_violation: num(l.max_violation),
            min_margin: num(l.min_margin),
            connection_margins: l.connection_margins_n.iter().map(|x| num(*x)).collect(),
            tendon_margin: num(l.tendon_margin_n),
            y: dvec(&l.y),
            optimal_objective: l.objective_optimal,
        });
    }
    if reference.len() != ticks.len() {
        reference.clear();
    }
    let events: Vec<ContactEvents> = match read("summary.json") {
        Ok((path, text)) => {
            let v: Value = serde_json::from_str(&text).map_err(|e| malformed(&path, None, e.to_string()))?;
            serde_json::from_value(v.get("contact_events").cloned().unwrap_or(Value::Array(vec![])))
                .map_err(|e| malformed(&path, None, format!("contact_events: {e}")))?
        }
        Err(_) => Vec::new(),
    };
    let ellipse = handforce_problems::sim::task::Ellipse::new(&hand.task, &hand.nominal.poses[hand.object - 1]);
    let rec = Recording {
        hand: hand.name.clone(),
        dt,
        step,
        ellipse,
        ticks,
        problems: Vec::new(),
        events,
        solver,
        referee,
        y_law,
        reference,
        wall_seconds: 0.0,
    };
    Ok((hand, rec))
}

/// The report's trajectory figures from a recording: the barycenter in the ellipse plane,
/// the tensions and the contact margins of every finger, the flexor ratio of `finger3` (or
/// the last finger), and `frames` snapshots of the hand evenly spread over the motion (the
/// paper's Fig. 3 shows four).
pub fn trajectory_data(hand: &Hand, rec: &Recording, frames: usize) -> TrajectoryData {
    let o = hand.object - 1;
    let arr = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
    let finger = hand.finger("finger3").or(hand.fingers.last());
    let tendons: Vec<&str> = hand.tendons.iter().map(|t| t.name.as_str()).collect();
    let tensions = by_finger(hand, &tendons, |f| &f.tendons, |ti| rec.ticks.iter().map(|t| t.tensions[ti]).collect());
    let connections: Vec<&str> = hand.connections.iter().map(|c| c.name.as_str()).collect();
    let contact_margins_n = by_finger(
        hand,
        &connections,
        |f| &f.connections,
        |c| rec.ticks.iter().map(|t| t.connection_margins[c]).collect(),
    );
    // what any controller could do at best: the distribution along the reference motion
    let (reference_margin_n, reference_limit) = if rec.reference.len() == rec.ticks.len() {
        rec.reference
            .iter()
            .map(|r| (r.min_margin, r.tightest.first().map(|l| l.limit.clone()).unwrap_or_default()))
            .unzip()
    } else {
        (Vec::new(), Vec::new())
    };
    let e = &rec.ellipse;
    let n = rec.ticks.len();
    let snapshots = if n == 0 || frames == 0 {
        Vec::new()
    } else {
        (0..frames)
            .map(|f| if frames == 1 { 0 } else { f * (n - 1) / (frames - 1) })
            .map(|k| snapshot(hand, &rec.ticks[k]))
            .collect()
    };
    TrajectoryData {
        time_s: rec.ticks.iter().map(|t| t.time).collect(),
        reference_m: rec.ticks.iter().map(|t| arr(&t.reference_object)).collect(),
        actual_m: rec.ticks.iter().map(|t| arr(&t.state.poses[o].translation.vector)).collect(),
        plane: Some(Plane {
            origin_m: arr(&e.start),
            u: arr(&e.axis_a),
            v: arr(&e.axis_b),
            u_label: axis_label(&e.axis_a),
            v_label: axis_label(&e.axis_b),
        }),
        tensions,
        tension_min_n: hand.tendons.iter().map(|t| t.bounds.t_min).reduce(f64::min),
        contact_margins_n,
        reference_margin_n,
        reference_limit,
        flexor_ratio: finger.and_then(|f| rec.flexor_ratio(hand, &f.name)),
        flexor_finger: finger.map(|f| f.name.clone()).unwrap_or_default(),
        snapshots,
        ..Default::default()
    }
}

/// One series per entry of `names` (the hand's tendons or connections), in their order, grouped
/// by the finger whose `members` hold it: `group` the finger's name and `name` the hand
/// file's name within it (the full name less `finger/`); an entry of no finger keeps its
/// full name and no group.
fn by_finger(
    hand: &Hand,
    names: &[&str],
    members: fn(&Finger) -> &[usize],
    values: impl Fn(usize) -> Vec<f64>,
) -> Vec<NamedSeries> {
    names
        .iter()
        .enumerate()
        .map(|(k, full)| {
            let finger = hand.fingers.iter().find(|f| members(f).contains(&k));
            let (group, name) = match finger {
                Some(f) => {
                    let short = full.strip_prefix(&format!("{}/", f.name)).unwrap_or(full);
                    (f.name.clone(), short.to_string())
                }
                None => (String::new(), full.to_string()),
            };
            NamedSeries { group, name, values: values(k) }
        })
        .collect()
}

fn axis_label(a: &nalgebra::Vector3<f64>) -> String {
    let names = ["x", "y", "z"];
    match (0..3).find(|&i| (a[i].abs() - 1.0).abs() < 1e-9) {
        Some(i) => names[i].to_string(),
        None => format!("({:.2}, {:.2}, {:.2})", a.x, a.y, a.z),
    }
}

/// The hand at one tick: each finger as the polyline through its connections' contact
/// points (palm -> MCP -> PIP -> DIP -> pad), the tendon paths, the object and the pads.
fn snapshot(hand: &Hand, t: &TickRecord) -> Snapshot {
    let poses = t.state.poses_with_ground();
    let point = |c: usize| -> Option<[f64; 3]> {
        let conn = &hand.connections[c];
        let g = conn.surface_other.geometry(&t.state.contacts[c].alpha_k).ok()?.pose();
        let p = (poses[conn.other] * g).translation.vector;
        Some([p.x, p.y, p.z])
    };
    let mut segments = Vec::new();
    let mut spheres = Vec::new();
    for f in &hand.fingers {
        let pts: Vec<[f64; 3]> = f.connections.iter().filter_map(|&c| point(c)).collect();
        for w in pts.windows(2) {
            segments.push(Segment { a_m: w[0], b_m: w[1], kind: SegmentKind::Link });
        }
        for &ti in &f.tendons {
            let route: Vec<[f64; 3]> = hand.tendons[ti]
                .route
                .iter()
                .map(|rp| {
                    let p = poses[rp.body] * nalgebra::Point3::from(rp.point);
                    [p.x, p.y, p.z]
                })
                .collect();
            for w in route.windows(2) {
                segments.push(Segment { a_m: w[0], b_m: w[1], kind: SegmentKind::Tendon });
            }
        }
        if let Some(&pad) = f.connections.last() {
            let conn = &hand.connections[pad];
            let centre = (poses[conn.body] * conn.surface_body.pose).translation.vector;
            let radius = match &conn.surface_body.surface {
                handforce_problems::mechanics::surface::AnySurface::Sphere(s) => s.radius,
                _ => 0.0,
            };
            spheres.push(Sphere {
                center_m: [centre.x, centre.y, centre.z],
                radius_m: radius,
                kind: SphereKind::Fingerpad,
            });
        }
    }
    let c = poses[hand.object].translation.vector;
    spheres.push(Sphere { center_m: [c.x, c.y, c.z], radius_m: hand.object_radius, kind: SphereKind::Object });
    Snapshot { time_s: t.time, segments, spheres }
}
