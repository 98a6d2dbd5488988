//! The per-(set, solver) summary of a bench run: counts by status, median and p95 solve
//! times, the worst gap and violation, and the text table of `handforce bench`.

use handforce_problems::Status;
use handforce_solvers::registry::Registry;
use indexmap::IndexMap;
use serde::Serialize;

use super::{median, percentile, BenchRecord};

/// Per-(set, solver) summary row of the bench table.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    /// Problem set.
    pub set: String,
    /// Solver.
    pub solver: String,
    /// The tolerance of its records (`None`: default settings).
    pub tolerance: Option<f64>,
    /// Instances.
    pub instances: usize,
    /// Status `optimal`.
    pub optimal: usize,
    /// Status `violated` (converged, a constraint fails at the answer).
    pub violated: usize,
    /// Status `infeasible` (certified).
    pub infeasible: usize,
    /// `max_iterations` or `numerical_error`.
    pub failed: usize,
    /// Median solve seconds.
    pub median_solve_seconds: f64,
    /// 95th percentile of solve seconds.
    pub p95_solve_seconds: f64,
    /// Median iterations.
    pub median_iterations: f64,
    /// Worst gap (NaN when no record has one).
    pub worst_gap: f64,
    /// Worst violation (NaN when no record has one).
    pub worst_violation: f64,
}

/// The largest finite value of `values`, NaN when there is none (every row an error).
fn worst_finite(values: impl Iterator<Item = f64>) -> f64 {
    values.filter(|v| v.is_finite()).reduce(f64::max).unwrap_or(f64::NAN)
}

/// Summarise records per (set, solver, tolerance), keeping the order in which they first
/// appear.
pub fn summarise(records: &[BenchRecord]) -> Vec<SummaryRow> {
    type Key = (String, String, Option<u64>);
    let mut groups: IndexMap<Key, Vec<&BenchRecord>> = IndexMap::new();
    for r in records {
        groups.entry((r.set.clone(), r.solver.clone(), r.tolerance.map(f64::to_bits))).or_default().push(r);
    }
    groups
        .into_iter()
        .map(|(key, g)| {
            let count = |s: Status| g.iter().filter(|r| r.status == s).count();
            let solve: Vec<f64> = g.iter().map(|r| r.solve_seconds).collect();
            let iters: Vec<f64> = g.iter().map(|r| r.iterations as f64).collect();
            SummaryRow {
                set: key.0,
                solver: key.1,
                tolerance: g[0].tolerance,
                instances: g.len(),
                optimal: count(Status::Optimal),
                violated: count(Status::Violated),
                infeasible: count(Status::Infeasible),
                failed: count(Status::MaxIterations) + count(Status::NumericalError),
                median_solve_seconds: median(&solve),
                p95_solve_seconds: percentile(&solve, 95.0),
                median_iterations: median(&iters),
                worst_gap: worst_finite(g.iter().map(|r| r.gap)),
                worst_violation: worst_finite(g.iter().map(|r| r.max_violation)),
            }
        })
        .collect()
}

/// Whether `solver` minimises V, for the table's `min_V` column: `yes` for an exact solver
/// of `registry`, `no` for one that optimises another objective, `-` for a name the
/// registry does not know (an outside solver's answers).
fn minimises_v(registry: &Registry, solver: &str) -> &'static str {
    match registry.get(solver) {
        Ok(entry) if entry.exact => "yes",
        Ok(_) => "no",
        Err(_) => "-",
    }
}

/// What the table's columns mean, printed under it.
pub const SUMMARY_LEGEND: &str = "\
optimal: converged with every limit holding at the answer; failed: max_iterations or numerical_error.
min_V: whether the solver minimises V. worst_gap: the largest (V - V_best) / max(1, |V_best|), V_best
the smallest V any solver found on the instance: for min_V = yes its distance from min V (about its
tolerance); for min_V = no (a QP, the max-margin problem) how much more V its forces cost, not an error.";

/// A number of the table, `-` when it is not a number (no row had one).
fn sci_or_dash(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else {
        format!("{v:.2e}")
    }
}

/// The summary as a fixed-width text table (one per set, separated by a blank line),
/// followed by [`SUMMARY_LEGEND`]; `registry` says which solvers minimise V.
pub fn summary_table(rows: &[SummaryRow], registry: &Registry) -> String {
    let mut s = String::new();
    let mut current = "";
    for r in rows {
        if r.set != current {
            if !current.is_empty() {
                s.push('\n');
            }
            current = &r.set;
            s.push_str(&format!("set {} ({} instances)\n", r.set, r.instances));
            s.push_str(&format!(
                "  {:<16} {:>5} {:>7} {:>8} {:>10} {:>6} {:>12} {:>12} {:>6} {:>10} {:>10}\n",
                "solver",
                "min_V",
                "optimal",
                "violated",
                "infeasible",
                "failed",
                "median_us",
                "p95_us",
                "iter",
                "worst_gap",
                "worst_viol"
            ));
        }
        s.push_str(&format!(
            "  {:<16} {:>5} {:>7} {:>8} {:>10} {:>6} {:>12.1} {:>12.1} {:>6.0} {:>10} {:>10}\n",
            match r.tolerance {
                None => r.solver.clone(),
                Some(t) => format!("{} @{t:e}", r.solver),
            },
            minimises_v(registry, &r.solver),
            r.optimal,
            r.violated,
            r.infeasible,
            r.failed,
            r.median_solve_seconds * 1e6,
            r.p95_solve_seconds * 1e6,
            r.median_iterations,
            sci_or_dash(r.worst_gap),
            sci_or_dash(r.worst_violation)
        ));
    }
    if !rows.is_empty() {
        s.push('\n');
        s.push_str(SUMMARY_LEGEND);
        s.push('\n');
    }
    s
}
