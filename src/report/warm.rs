//! The controller's view: cold against warm-started solves on the same consecutive ticks of
//! a trajectory. A controller solves one problem per tick and can start each solve from the
//! previous ticks' forces (`BenchConfig::warm`; on the motion's ticks from the prediction
//! `3 f[k-1] - 3 f[k-2] + f[k-3]`, `BenchConfig::predict`); what it pays per tick is the warm
//! time, against a budget of one control period.

use indexmap::IndexSet;

use crate::bench::{median, percentile, BenchRecord};

/// One control period at 1 kHz, microseconds: the budget the report compares warm solve
/// times with.
pub const CONTROL_BUDGET_US: f64 = 1000.0;

/// One solver's cold and warm solves on the ticks of the warm pass.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmRow {
    /// Solver name.
    pub solver: String,
    /// Cold solve times (us) on the warm pass's instances, from the main bench run.
    pub cold_us: Vec<f64>,
    /// Warm solve times (us): the answer's latency.
    pub warm_us: Vec<f64>,
    /// The work after each warm answer that prepares the next tick (us,
    /// `BenchRecord::after_seconds`; 0 on most ticks and for most solvers).
    pub warm_after_us: Vec<f64>,
    /// Iterations, cold and warm.
    pub cold_iterations: Vec<f64>,
    /// Iterations of the warm solves.
    pub warm_iterations: Vec<f64>,
    /// Warm solves that ended `optimal`.
    pub warm_optimal: usize,
}

impl WarmRow {
    /// Median warm time (us).
    pub fn warm_median_us(&self) -> f64 {
        median(&self.warm_us)
    }

    /// 95th-percentile warm time (us).
    pub fn warm_p95_us(&self) -> f64 {
        percentile(&self.warm_us, 95.0)
    }

    /// 99th-percentile warm time (us).
    pub fn warm_p99_us(&self) -> f64 {
        percentile(&self.warm_us, 99.0)
    }

    /// A tick's whole work (us): the warm solve and the work after its answer.
    pub fn warm_work_us(&self) -> Vec<f64> {
        self.warm_us.iter().zip(&self.warm_after_us).map(|(s, a)| s + a).collect()
    }

    /// The mean of a tick's whole work ([`Self::warm_work_us`], us).
    pub fn warm_work_mean_us(&self) -> f64 {
        let work = self.warm_work_us();
        work.iter().sum::<f64>() / work.len() as f64
    }

    /// Ticks with work after the answer.
    pub fn ticks_with_after(&self) -> usize {
        self.warm_after_us.iter().filter(|&&a| a > 0.0).count()
    }

    /// At least one warm solve, and every one ended `optimal`.
    pub fn all_optimal(&self) -> bool {
        !self.warm_us.is_empty() && self.warm_optimal == self.warm_us.len()
    }

    /// [`Self::all_optimal`] with the 95th percentile inside [`CONTROL_BUDGET_US`].
    pub fn fits_budget(&self) -> bool {
        self.all_optimal() && self.warm_p95_us() < CONTROL_BUDGET_US
    }
}

/// The comparison: the set of the warm pass, and one row per solver (in `solvers` order) that
/// has warm records; cold times are taken from `records` on the same instances of that set.
/// `None` when there are no warm records.
pub fn warm_rows(records: &[BenchRecord], warm: &[BenchRecord], solvers: &[String]) -> Option<(String, Vec<WarmRow>)> {
    let set = warm.first()?.set.clone();
    let mut order: IndexSet<String> =
        solvers.iter().filter(|s| warm.iter().any(|w| &w.solver == *s)).cloned().collect();
    order.extend(warm.iter().map(|w| w.solver.clone()));
    let rows = order
        .into_iter()
        .map(|solver| {
            let mine: Vec<&BenchRecord> = warm.iter().filter(|w| w.set == set && w.solver == solver).collect();
            let cold: Vec<&BenchRecord> = records
                .iter()
                .filter(|r| r.set == set && r.solver == solver && mine.iter().any(|w| w.instance == r.instance))
                .collect();
            WarmRow {
                cold_us: cold.iter().map(|r| r.solve_seconds * 1e6).collect(),
                warm_us: mine.iter().map(|r| r.solve_seconds * 1e6).collect(),
                warm_after_us: mine.iter().map(|r| r.after_seconds * 1e6).collect(),
                cold_iterations: cold.iter().map(|r| r.iterations as f64).collect(),
                warm_iterations: mine.iter().map(|r| r.iterations as f64).collect(),
                warm_optimal: mine.iter().filter(|r| r.status == handforce_problems::Status::Optimal).count(),
                solver,
            }
        })
        .collect();
    Some((set, rows))
}

/// The suffix that marks a hot-started outside solver in a hot-start answers file
/// (`benches/outside/hot_start.py`): `daqp-hot` is DAQP started from the previous tick's
/// active set, `daqp` the same solver cold on the same ticks.
pub const HOT_SUFFIX: &str = "-hot";

/// One outside solver along the motion ([`ReportInputs::hot_records`](crate::report::ReportInputs::hot_records)):
/// its cold and hot-started solves on the same consecutive ticks, by its own clock, with the
/// judge's statuses.
#[derive(Debug, Clone, PartialEq)]
pub struct HotRow {
    /// The cold solver's record name, e.g. `daqp (outside)`.
    pub solver: String,
    /// Set of the ticks.
    pub set: String,
    /// Instances of the hot-started answers, in their order.
    pub instances: IndexSet<String>,
    /// Cold solve times (us).
    pub cold_us: Vec<f64>,
    /// Hot-started solve times (us).
    pub hot_us: Vec<f64>,
    /// Cold and hot-started answers the judge found optimal.
    pub cold_optimal: usize,
    /// See `cold_optimal`.
    pub hot_optimal: usize,
}

/// The pairs of a hot-start file's records: every solver `S-hot (outside)` with `S
/// (outside)`, in the order of first appearance; a hot solver without its cold partner
/// gets an empty cold side.
pub fn hot_rows(hot: &[BenchRecord]) -> Vec<HotRow> {
    let outside = crate::score::OUTSIDE;
    let names: IndexSet<&str> = hot.iter().map(|r| r.solver.as_str()).collect();
    names
        .into_iter()
        .filter_map(|name| {
            let base = name.strip_suffix(outside)?.strip_suffix(HOT_SUFFIX)?;
            let cold_name = format!("{base}{outside}");
            let of = |n: &str| hot.iter().filter(|r| r.solver == n).collect::<Vec<_>>();
            let (hot_recs, cold) = (of(name), of(&cold_name));
            let optimal =
                |v: &[&BenchRecord]| v.iter().filter(|r| r.status == handforce_problems::Status::Optimal).count();
            Some(HotRow {
                set: hot_recs.first().map(|r| r.set.clone()).unwrap_or_default(),
                instances: hot_recs.iter().map(|r| r.instance.clone()).collect(),
                cold_us: cold.iter().map(|r| r.solve_seconds * 1e6).collect(),
                hot_us: hot_recs.iter().map(|r| r.solve_seconds * 1e6).collect(),
                cold_optimal: optimal(&cold),
                hot_optimal: optimal(&hot_recs),
                solver: cold_name,
            })
        })
        .collect()
}

impl HotRow {
    /// The solve times (us) of `solver`'s records on this row's instances, in the records'
    /// order: the in-house side of the comparison on the same ticks.
    pub fn times_on(&self, records: &[BenchRecord], solver: &str) -> Vec<f64> {
        records
            .iter()
            .filter(|r| r.solver == solver && self.instances.contains(r.instance.as_str()))
            .map(|r| r.solve_seconds * 1e6)
            .collect()
    }
}
