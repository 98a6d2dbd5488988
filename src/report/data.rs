//! Plain-data inputs of the report. Nothing here depends on the simulator or the solvers:
//! the caller (the `report` verb) fills these structs from a bench run and, when it has one,
//! from a closed-loop simulation of the paper's ellipse motion (section V, Figs. 3-6).
//!
//! Units: positions in metres, forces and margins in newtons, times in seconds. The plots
//! convert to millimetres and microseconds where that reads better and say so on the axes.

use std::collections::BTreeMap;

use handforce_solvers::registry::SolverEntry;

use crate::bench::{BenchRecord, SummaryRow, Throughput};

/// Everything the report shows.
#[derive(Debug, Clone, Default)]
pub struct ReportInputs {
    /// Title of the page (empty: "handforce report").
    pub title: String,
    /// What was run: hand file, sets, solver settings, tolerances, repeat count, ...
    /// Shown in the given order.
    pub configuration: Vec<(String, String)>,
    /// Versions: handforce, rustc, clarabel, ... Shown in the given order.
    pub versions: Vec<(String, String)>,
    /// One line describing the machine (CPU, cores, OS).
    pub machine: String,
    /// Every (solver, instance) result of the bench run ([`crate::bench::run_set`]).
    pub records: Vec<BenchRecord>,
    /// Per-(set, solver) summary, usually `bench::summarise(&records)`. When empty the report
    /// computes it from `records`.
    pub summary: Vec<SummaryRow>,
    /// Warm-started solves on consecutive ticks of one set (`BenchConfig::warm`): what a
    /// controller pays per tick, compared with `records` on the same instances
    /// ([`crate::report::warm`]). Empty skips that figure.
    pub warm_records: Vec<BenchRecord>,
    /// Answers of outside solvers along the motion, each cold and hot-started from the
    /// previous tick on the same consecutive ticks (`benches/outside/hot_start.py`: `daqp`
    /// and `daqp-hot`), judged by [`crate::score`] like every outside answer, with the
    /// outside solver's own clock ([`crate::report::warm::hot_rows`]). Empty skips that
    /// figure.
    pub hot_records: Vec<BenchRecord>,
    /// A work-precision sweep ([`crate::bench::tolerance_sweep`]): the same instances solved
    /// at several tolerances, records tagged with `tolerance`. Empty skips those figures.
    pub precision_records: Vec<BenchRecord>,
    /// Instances per second with 1 and 2 threads ([`crate::bench::throughput`]); empty skips
    /// that figure.
    pub throughput: Vec<Throughput>,
    /// The simulated motion (Figs. 3-6 of the paper); `None` skips those plots.
    pub trajectory: Option<TrajectoryData>,
    /// Smallest margin per solver along the trajectory (feasibility plot); `None` skips it.
    /// [`solver_margins_from_records`] derives it from the records of the trajectory's set.
    pub solver_margins: Option<SolverMargins>,
    /// The registry entries of the solvers (built-in or registered): their colours,
    /// whether they are exact (the agreement check) and their settings (the settings table).
    /// A solver of the records without an entry gets an extra colour and no settings row.
    pub solvers: Vec<SolverEntry>,
    /// Choices that change what the plots and the opening paragraph show.
    pub options: ReportOptions,
    /// The paper's dynamic optimisation (section V): the same motion with y integrated by
    /// eq. (32) and on an iteration budget, against the converged run; `None` draws nothing.
    pub dynamic: Option<DynamicData>,
    /// Every solver on a per-tick budget along the trajectory; `None` draws nothing.
    pub budget: Option<BudgetData>,
    /// The overview table that opens the page ([`crate::overview`]); `None` leaves it out.
    pub overview: Option<Overview>,
    /// The outside solvers of the run as their harness's manifest lists them (ran, not
    /// installed, cannot take the form), with their settings at each accuracy level.
    pub outside_solvers: Vec<OutsideSolver>,
}

/// Runs of one motion that differ in how y is chosen per tick (`record --forces flow`,
/// `record --iterations K`, the converged default), for the dynamic-optimisation figures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DynamicData {
    /// Time of every tick (s), the same for every run.
    pub time_s: Vec<f64>,
    /// The tendons whose tensions are drawn (names, e.g. `finger3/t1`).
    pub tendons: Vec<String>,
    /// The runs; the first is the converged one the others are compared with.
    pub runs: Vec<DynamicRun>,
}

/// One run of [`DynamicData`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DynamicRun {
    /// Legend entry, e.g. `flow, zeta = 400 1/s`.
    pub label: String,
    /// `V(y) - V*` per tick; empty for a run without a referee (the converged one).
    pub gap: Vec<f64>,
    /// Per drawn tendon ([`DynamicData::tendons`]), the commanded tension per tick (N).
    pub tensions_n: Vec<Vec<f64>>,
    /// RMS tracking error of the object barycenter (m).
    pub tracking_rms_m: f64,
    /// Smallest margin over every limit of the applied forces, all ticks (N).
    pub min_margin_n: f64,
    /// Ticks at which every Table I and II limit holds.
    pub within_limits_ticks: usize,
}

/// Every solver on a per-tick budget along the trajectory (real-time iteration): each tick
/// starts from the forces the same solver returned at the previous tick and stops after K
/// iterations or a time budget, whatever it reached; its answer is judged against V* of a
/// converged newton-ls on the same tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BudgetData {
    /// The set whose consecutive ticks ran.
    pub set: String,
    /// Time of every tick (s).
    pub time_s: Vec<f64>,
    /// One entry per budget, in column order (the converged warm run first).
    pub budgets: Vec<BudgetRuns>,
}

/// The solvers' runs at one budget of [`BudgetData`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BudgetRuns {
    /// The budget, e.g. `1 iteration`, `100 us`, `converged`.
    pub label: String,
    /// One series per solver.
    pub series: Vec<BudgetSeries>,
}

/// One solver along the ticks at one budget ([`BudgetRuns`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BudgetSeries {
    /// Solver name.
    pub solver: String,
    /// `(V(y) - V*) / max(1, |V*|)` per tick; NaN where V(y) is not finite (y outside the
    /// barrier's domain) or V* is unknown.
    pub gap: Vec<f64>,
    /// Worst violation of the true limits per tick (N, 0 when every limit holds).
    pub violation_n: Vec<f64>,
    /// Smallest margin per tick (N).
    pub margin_n: Vec<f64>,
    /// Solve time per tick (s).
    pub solve_s: Vec<f64>,
    /// Iterations per tick (the solver's own).
    pub iterations: Vec<usize>,
}

/// The overview table ([`crate::overview`]): one row per solver, one column pair (default,
/// high) per set group.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overview {
    /// Set groups, in column order.
    pub groups: Vec<String>,
    /// One row per solver.
    pub rows: Vec<OverviewRow>,
    /// The overview instances per group, as text (e.g. `finger 8, scale 12`).
    pub instances: String,
}

/// One solver's row of the [`Overview`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OverviewRow {
    /// Solver name (outside ones with " (outside)").
    pub solver: String,
    /// The problem it solves (`min-v`, `qp`, `margin`, ...).
    pub problem: String,
    /// Per group: the default and the high-accuracy cell (`None`: not run).
    pub cells: Vec<[Option<OverviewCell>; 2]>,
}

/// One cell of the [`Overview`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OverviewCell {
    /// Runs.
    pub instances: usize,
    /// Verified successes.
    pub successes: usize,
    /// Shifted geometric mean of solve time, failures charged (s).
    pub sgm_seconds: f64,
    /// Median solve time over the successes (s; NaN without any).
    pub median_solved_seconds: f64,
}

/// One outside solver of a harness manifest.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OutsideSolver {
    /// Its name in the answers.
    pub name: String,
    /// Its Python package and version (`None`: not installed).
    pub package: String,
    /// The version, when installed.
    pub version: Option<String>,
    /// The problem it solves.
    pub problem: String,
    /// `ran`, `not installed`, `not run`, `cannot take the form`.
    pub state: String,
    /// Why it did not run, when it did not.
    pub reason: Option<String>,
    /// `solver` (its own reported solve time) or `wall` (wall clock round the call).
    pub time_source: Option<String>,
    /// Its settings at default, 1e-3, 1e-6, 1e-9.
    pub settings: [String; 4],
}

/// Which size the cost-of-growth plot puts on its x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SizeAxis {
    /// e, the number of free parameters y ([`BenchRecord::dim`]).
    #[default]
    Dim,
    /// N, the length of fbar ([`BenchRecord::len`]).
    Len,
}

/// Report options; [`Default`] gives the documented values.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// The solver every other one is compared with in the opening paragraph (`newton-ls`).
    pub reference_solver: String,
    /// Largest relative gap for exact solvers to count as agreeing (1e-6).
    pub agreement_tolerance: f64,
    /// Gaps below this (in particular 0, the best solver's own gap) are drawn at it on the
    /// log axis of the gap plot (1e-16).
    pub gap_floor: f64,
    /// Solve times below this, in seconds, are raised to it before ratios and logarithms
    /// (1e-9 s, one nanosecond: the timer cannot resolve less).
    pub time_floor_s: f64,
    /// x axis of the cost-of-growth plot.
    pub growth_size: SizeAxis,
    /// Pixel size of a single plot (800 x 500).
    pub plot_size: (u32, u32),
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            reference_solver: "newton-ls".to_string(),
            agreement_tolerance: 1e-6,
            gap_floor: 1e-16,
            time_floor_s: 1e-9,
            growth_size: SizeAxis::Dim,
            plot_size: (800, 500),
        }
    }
}

/// The closed-loop motion of section V: object barycenter, tensions, contact margins and a
/// few frames of the hand. Every per-tick series has one value per entry of `time_s`.
#[derive(Debug, Clone, Default)]
pub struct TrajectoryData {
    /// Tick times, seconds, increasing.
    pub time_s: Vec<f64>,
    /// Desired object barycenter per tick, metres (world frame).
    pub reference_m: Vec<[f64; 3]>,
    /// Simulated object barycenter per tick, metres (world frame).
    pub actual_m: Vec<[f64; 3]>,
    /// The plane of the ellipse; `None`: the best-fit plane of `reference_m` (principal axes).
    pub plane: Option<Plane>,
    /// Tendon tensions per tick, newtons: one series per tendon, `group` the finger that
    /// holds it and `name` its name in the hand file (`t1`), drawn as one panel per finger
    /// (the paper's Figs. 5-6 show one finger of its hand).
    pub tensions: Vec<NamedSeries>,
    /// Median over ticks of mean(t1, t3) / mean(t2, t4..t8) of the finger `flexor_finger`
    /// (the paper's flexor claim; `Recording::flexor_ratio` of the run), stated in the opening
    /// paragraph; `None`: not stated (no finger has tendons t1..t8).
    pub flexor_ratio: Option<f64>,
    /// The finger of `flexor_ratio`, by its name in the hand file.
    pub flexor_finger: String,
    /// Lower tension limit t_min, newtons, drawn as a dashed line (the paper: 0.1 N).
    pub tension_min_n: Option<f64>,
    /// Contact margins over time (smallest margin -sigma of each contact or joint), newtons:
    /// `group` the finger that holds the connection, `name` its name in the hand file (`pad`),
    /// drawn as one panel per finger.
    pub contact_margins_n: Vec<NamedSeries>,
    /// Smallest margin over every limit of the best distribution along the *reference*
    /// motion, per tick, newtons (what any controller could do at best); empty: not drawn.
    pub reference_margin_n: Vec<f64>,
    /// The tightest limit of that distribution per tick (e.g. `finger2/pad friction`), as
    /// long as `reference_margin_n` or empty: named in the caption.
    pub reference_limit: Vec<String>,
    /// Frames of the hand and the object to draw (the paper's Fig. 3 shows four).
    pub snapshots: Vec<Snapshot>,
    /// Direction of the oblique projection of the snapshots.
    pub view: ViewAngles,
}

/// A plane through `origin_m` spanned by the orthonormal directions `u` and `v`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    /// A point of the plane (the origin of the plot), metres.
    pub origin_m: [f64; 3],
    /// First in-plane direction (plot x), unit vector.
    pub u: [f64; 3],
    /// Second in-plane direction (plot y), unit vector orthogonal to `u`.
    pub v: [f64; 3],
    /// Name of the first direction on the axis, e.g. "x".
    pub u_label: String,
    /// Name of the second direction on the axis, e.g. "z".
    pub v_label: String,
}

/// A named series with one value per tick, in a group: the finger (or other part of the
/// hand) it belongs to, one panel of a figure per group.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedSeries {
    /// The group, e.g. `finger3`; empty: drawn in a panel of the series of no group.
    pub group: String,
    /// Legend entry within its group, e.g. `t1` or `pad` (the hand file's names).
    pub name: String,
    /// One value per tick.
    pub values: Vec<f64>,
}

impl NamedSeries {
    /// `group/name`, or the name alone without a group (`finger3/pad`, as the hand's
    /// connections and tendons are named).
    pub fn full_name(&self) -> String {
        if self.group.is_empty() {
            self.name.clone()
        } else {
            format!("{}/{}", self.group, self.name)
        }
    }
}

/// One frame of the hand: line segments and spheres in world coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Time of the frame, seconds.
    pub time_s: f64,
    /// Phalanges (as segments between joint centres) and tendon paths.
    pub segments: Vec<Segment>,
    /// The object and the fingerpads.
    pub spheres: Vec<Sphere>,
}

/// What a segment stands for (it sets the line style).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// A phalanx or palm link: thick dark line.
    Link,
    /// A stretch of tendon: thin coloured line.
    Tendon,
}

/// A line segment from `a_m` to `b_m`, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Start point, metres.
    pub a_m: [f64; 3],
    /// End point, metres.
    pub b_m: [f64; 3],
    /// Link or tendon.
    pub kind: SegmentKind,
}

/// What a sphere stands for (it sets the colour).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SphereKind {
    /// The manipulated object.
    Object,
    /// A spherical fingerpad.
    Fingerpad,
}

/// A sphere, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    /// Centre, metres.
    pub center_m: [f64; 3],
    /// Radius, metres (>= 0).
    pub radius_m: f64,
    /// Object or fingerpad.
    pub kind: SphereKind,
}

/// Direction of the viewer for the oblique (orthographic, axonometric) projection of the
/// snapshots, world z up: the viewer looks from azimuth `azimuth_deg` (about z, from +x) and
/// elevation `elevation_deg` (above the xy plane) towards the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewAngles {
    /// Azimuth, degrees.
    pub azimuth_deg: f64,
    /// Elevation, degrees.
    pub elevation_deg: f64,
}

impl Default for ViewAngles {
    /// Azimuth 35 degrees, elevation 25 degrees.
    fn default() -> Self {
        Self { azimuth_deg: 35.0, elevation_deg: 25.0 }
    }
}

/// What the x values of [`SolverMargins`] are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickAxis {
    /// Seconds of the motion.
    TimeS,
    /// Position of the instance in its set.
    Index,
}

/// Smallest constraint margin of each solver's answer, tick by tick.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverMargins {
    /// The set (or simulation) the ticks come from, for the caption.
    pub set: String,
    /// What x is.
    pub x_axis: TickAxis,
    /// One series per solver, in a stable order.
    pub series: Vec<SolverMarginSeries>,
}

/// One solver's margins.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverMarginSeries {
    /// Solver name.
    pub solver: String,
    /// Tick time (s) or instance index, increasing.
    pub x: Vec<f64>,
    /// Smallest margin -sigma over all constraints at the solver's answer, newtons
    /// ([`BenchRecord::min_margin`]); negative means a violated limit.
    pub min_margin_n: Vec<f64>,
}

/// The per-solver smallest margin along a trajectory set (e.g. `paper-ellipse`), from the
/// bench records of that set, ordered by instance index. With `time_s` (one entry per tick,
/// indexed by [`BenchRecord::index`]) x is the tick time, otherwise the index; if an index
/// falls outside `time_s` the index is used for every solver. `None` when no record
/// belongs to `set`. Solvers appear in the order of their first record.
pub fn solver_margins_from_records(
    records: &[BenchRecord],
    set: &str,
    time_s: Option<&[f64]>,
) -> Option<SolverMargins> {
    let mut order: Vec<String> = Vec::new();
    let mut by_solver: BTreeMap<String, Vec<(usize, f64)>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.set == set) {
        if !by_solver.contains_key(&r.solver) {
            order.push(r.solver.clone());
        }
        by_solver.entry(r.solver.clone()).or_default().push((r.index, r.min_margin));
    }
    if order.is_empty() {
        return None;
    }
    let use_time = match time_s {
        Some(t) => by_solver.values().flatten().all(|(i, _)| *i < t.len()),
        None => false,
    };
    let series = order
        .into_iter()
        .map(|solver| {
            let mut pts = by_solver.remove(&solver).unwrap_or_default();
            pts.sort_by_key(|p| p.0);
            let x = pts
                .iter()
                .map(|(i, _)| match (use_time, time_s) {
                    (true, Some(t)) => t[*i],
                    _ => *i as f64,
                })
                .collect();
            SolverMarginSeries { solver, x, min_margin_n: pts.iter().map(|p| p.1).collect() }
        })
        .collect();
    Some(SolverMargins {
        set: set.to_string(),
        x_axis: if use_time { TickAxis::TimeS } else { TickAxis::Index },
        series,
    })
}
