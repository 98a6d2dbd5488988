//! The opening paragraph of the index: what was run and what it found, one sentence per
//! finding, generated from the records, the summary, the registry entries and the motion.

use std::collections::BTreeMap;

use handforce_problems::Status;

use crate::bench::{BenchRecord, SummaryRow};
use crate::report::data::ReportInputs;
use crate::report::figures::order;
use crate::report::warm::{hot_rows, warm_rows, WarmRow, CONTROL_BUDGET_US};
use handforce_problems::number::fmt_num;
use indexmap::{IndexMap, IndexSet};

/// One row of the opening's table: the fastest solver of a set by median solve time among
/// those that answered every instance (optimal, or infeasible / violated where no y is
/// feasible), against the reference solver (or the next fastest), and the faster solvers
/// that did not answer every instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Fastest {
    /// The set.
    pub set: String,
    /// The fastest solver, with a note when no solver answered every instance.
    pub solver: String,
    /// Its median solve time, e.g. `12.5 us`.
    pub median: String,
    /// Against the reference solver (`0.5x the median of newton-ls (12.5 us)`) or, when it is
    /// the reference, the next fastest; empty when there is neither.
    pub versus: String,
    /// The solvers faster than it without an answer on every instance, e.g. `newton-tr (0.8x)`.
    pub faster: Vec<String>,
}

/// The rows of the opening's table ([`Fastest`]), one per set in summary order.
pub fn fastest_per_set(inputs: &ReportInputs, summary: &[SummaryRow]) -> Vec<Fastest> {
    let opt = &inputs.options;
    let mut out = Vec::new();
    let set_order: indexmap::IndexSet<&str> = summary.iter().map(|r| r.set.as_str()).collect();
    for set in set_order {
        let rows: Vec<&SummaryRow> =
            summary.iter().filter(|r| r.set == set && r.median_solve_seconds.is_finite()).collect();
        // a solver is complete on a set when every answer is a success by the rule of the
        // performance profile (optimal; or infeasible / violated where nobody found a feasible y)
        let feasible_found = |instance: &str| {
            inputs.records.iter().any(|q| q.set == set && q.instance == instance && q.status == Status::Optimal)
        };
        let complete_solver = |solver: &str| {
            inputs
                .records
                .iter()
                .filter(|q| q.set == set && q.solver == solver)
                .all(|q| crate::report::profile::is_success(q.status, feasible_found(&q.instance)))
        };
        let complete: Vec<&SummaryRow> =
            rows.iter().copied().filter(|r| r.instances > 0 && complete_solver(&r.solver)).collect();
        let (mut cand, note) = if complete.is_empty() {
            (rows.clone(), " (no solver answered every instance: all ranked)")
        } else {
            (complete, "")
        };
        cand.sort_by(|a, b| a.median_solve_seconds.total_cmp(&b.median_solve_seconds));
        let Some(best) = cand.first() else { continue };
        let us = |r: &SummaryRow| format!("{} us", fmt_num(r.median_solve_seconds * 1e6, Some(3)));
        let reference = rows.iter().find(|r| r.solver == opt.reference_solver);
        let versus = match reference {
            Some(rf) if rf.solver != best.solver && rf.median_solve_seconds > 0.0 => format!(
                "{}x the median of {} ({})",
                fmt_num(best.median_solve_seconds / rf.median_solve_seconds, Some(3)),
                rf.solver,
                us(rf)
            ),
            Some(_) => match cand.get(1) {
                Some(next) if best.median_solve_seconds > 0.0 => format!(
                    "the next, {}, takes {}x as long ({})",
                    next.solver,
                    fmt_num(next.median_solve_seconds / best.median_solve_seconds, Some(3)),
                    us(next)
                ),
                _ => String::new(),
            },
            None => String::new(),
        };
        let faster: Vec<String> = rows
            .iter()
            .filter(|r| r.median_solve_seconds < best.median_solve_seconds && best.median_solve_seconds > 0.0)
            .map(|r| {
                format!("{} ({}x)", r.solver, fmt_num(r.median_solve_seconds / best.median_solve_seconds, Some(3)))
            })
            .collect();
        out.push(Fastest {
            set: set.to_string(),
            solver: format!("{}{note}", best.solver),
            median: us(best),
            versus,
            faster,
        });
    }
    out
}

/// The opening paragraph: one sentence per finding, generated from the records and the
/// trajectory. What holds per set is a table, not a sentence per set: the fastest solver
/// (`fastest_per_set`) and the comparison at matched accuracy (`matched_accuracy`) in
/// the opening, the passes of the solvers that solve in passes (`passes_spent`) among the
/// details.
pub fn findings(inputs: &ReportInputs) -> Vec<String> {
    let mut out = Vec::new();
    let records = &inputs.records;
    let opt = &inputs.options;
    let (solvers, sets) = order(records);
    if records.is_empty() {
        out.push("No bench records were given, so there is no solver comparison.".to_string());
    } else {
        let per_set: Vec<String> = sets
            .iter()
            .map(|set| {
                let mut inst: Vec<(&str, usize)> =
                    records.iter().filter(|r| &r.set == set).map(|r| (r.instance.as_str(), r.index)).collect();
                inst.sort();
                inst.dedup();
                format!("{set} ({} instances)", inst.len())
            })
            .collect();
        out.push(format!(
            "Ran {} solver{} ({}) on {} problem set{} ({}): {} (solver, instance) results.",
            solvers.len(),
            if solvers.len() == 1 { "" } else { "s" },
            solvers.join(", "),
            sets.len(),
            if sets.len() == 1 { "" } else { "s" },
            per_set.join(", "),
            records.len()
        ));
    }

    // agreement of the exact solvers
    if !records.is_empty() {
        let exact: Vec<&String> =
            solvers.iter().filter(|s| inputs.solvers.iter().any(|e| e.exact && e.name == s.as_str())).collect();
        if exact.len() >= 2 {
            // (set, instance, index) -> [(solver, status, V)]
            type Answers<'r> = Vec<(&'r str, Status, f64)>;
            let mut by_inst: BTreeMap<(&str, &str, usize), Answers> = BTreeMap::new();
            for r in records.iter().filter(|r| exact.contains(&&r.solver)) {
                by_inst.entry((&r.set, &r.instance, r.index)).or_default().push((&r.solver, r.status, r.objective));
            }
            let (mut compared, mut not_all) = (0usize, 0usize);
            let mut worst: (f64, &str, &str) = (0.0, "", "");
            for ((_, inst, _), v) in &by_inst {
                if v.len() < exact.len() || v.iter().any(|(_, st, obj)| *st != Status::Optimal || !obj.is_finite()) {
                    not_all += 1;
                    continue;
                }
                compared += 1;
                let best = v.iter().map(|x| x.2).fold(f64::INFINITY, f64::min);
                for (s, _, obj) in v {
                    let g = (obj - best) / best.abs().max(1.0);
                    if g > worst.0 {
                        worst = (g, s, inst);
                    }
                }
            }
            let names: Vec<&str> = exact.iter().map(|s| s.as_str()).collect();
            let rest = if not_all > 0 {
                format!(" On {not_all} instances at least one of them did not return optimal and is not compared.")
            } else {
                String::new()
            };
            if compared == 0 {
                out.push(format!(
                    "The exact solvers ({}) never all returned optimal on the same instance, so their \
                     agreement cannot be checked.",
                    names.join(", ")
                ));
            } else if worst.0 <= opt.agreement_tolerance {
                out.push(format!(
                    "The exact solvers ({}) agree on all {compared} instances where each returned optimal: worst \
                     relative difference in V {} (tolerance {}).{rest}",
                    names.join(", "),
                    fmt_num(worst.0, Some(3)),
                    fmt_num(opt.agreement_tolerance, Some(3))
                ));
            } else {
                out.push(format!(
                    "The exact solvers ({}) disagree: worst relative difference in V {} ({} on {}), above the \
                     tolerance {}, over {compared} instances where each returned optimal.{rest}",
                    names.join(", "),
                    fmt_num(worst.0, Some(3)),
                    worst.1,
                    worst.2,
                    fmt_num(opt.agreement_tolerance, Some(3))
                ));
            }
        } else if exact.len() == 1 {
            out.push(format!("Only one exact solver ran ({}), so there is no agreement check.", exact[0]));
        }
    }

    // statuses other than optimal: how many, where nobody found a feasible y; the table is
    // among the details
    if !records.is_empty() {
        let rows = non_optimal(records);
        if rows.is_empty() {
            out.push("Every solve returned optimal: no violated limit, no failure.".to_string());
        } else {
            let answers: usize = rows.iter().map(|r| r.counts.iter().map(|c| c.1).sum::<usize>()).sum();
            let mut instances: IndexMap<(&str, &str, usize), bool> = IndexMap::new();
            for r in records {
                *instances.entry((&r.set, &r.instance, r.index)).or_default() |= r.status == Status::Optimal;
            }
            let unsolved = instances.values().filter(|solved| !**solved).count();
            let nobody = if unsolved == 0 {
                String::new()
            } else {
                format!("; on {unsolved} instance{} no solver returned optimal", if unsolved == 1 { "" } else { "s" })
            };
            out.push(format!(
                "{} of {} solvers returned answers other than optimal, {answers} in all (per solver in the table \
                 \"Answers other than optimal\" after the summary tables){nobody}.",
                rows.len(),
                solvers.len()
            ));
        }
    }

    // the controller's view
    if let Some((set, rows)) = warm_rows(records, &inputs.warm_records, &solvers) {
        let best =
            rows.iter().filter(|r| r.all_optimal()).min_by(|a, b| a.warm_median_us().total_cmp(&b.warm_median_us()));
        if let Some(b) = best {
            let fit: Vec<&str> = rows.iter().filter(|r| r.fits_budget()).map(|r| r.solver.as_str()).collect();
            out.push(format!(
                "Warm-started from tick to tick on the first {} ticks of {set}, as a controller would run it, \
                 {} is fastest among the solvers optimal on every tick: median {} us, 95th percentile {} us, \
                 99th {} us ({} us cold){}. Within a 1 kHz period ({} us) at the 95th percentile: {}.",
                b.warm_us.len(),
                b.solver,
                fmt_num(b.warm_median_us(), Some(3)),
                fmt_num(b.warm_p95_us(), Some(3)),
                fmt_num(b.warm_p99_us(), Some(3)),
                fmt_num(crate::bench::median(&b.cold_us), Some(3)),
                match b.ticks_with_after() {
                    0 => String::new(),
                    n => format!(
                        "; with the work after {n} of its answers that prepares the next tick, a tick's whole work \
                         averages {} us",
                        fmt_num(b.warm_work_mean_us(), Some(3))
                    ),
                },
                fmt_num(CONTROL_BUDGET_US, Some(3)),
                if fit.is_empty() { "none".to_string() } else { fit.join(", ") }
            ));
            out.extend(hot_start(inputs, b));
        }
    }

    out.extend(flop_rate(records));

    // the motion
    if let Some(t) = &inputs.trajectory {
        let n = t.time_s.len();
        let span = match (t.time_s.first(), t.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        };
        let mut s = format!("The simulated motion covers {} s in {n} ticks", fmt_num(span, Some(3)));
        if t.reference_m.len() == n && t.actual_m.len() == n && n > 0 {
            let e = t
                .reference_m
                .iter()
                .zip(&t.actual_m)
                .map(|(r, a)| 1e3 * ((r[0] - a[0]).powi(2) + (r[1] - a[1]).powi(2) + (r[2] - a[2]).powi(2)).sqrt())
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            s.push_str(&format!(": largest tracking error {} mm", fmt_num(e, Some(3))));
        }
        let tmin = t
            .tensions
            .iter()
            .flat_map(|x| x.values.iter().copied())
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        if tmin.is_finite() {
            s.push_str(&format!("; smallest tendon tension {} N", fmt_num(tmin, Some(3))));
            if let Some(lim) = t.tension_min_n {
                s.push_str(&format!(
                    " (t_min = {} N{})",
                    fmt_num(lim, Some(3)),
                    if tmin < lim { ", violated" } else { ", respected" }
                ));
            }
        }
        let cmin = t
            .contact_margins_n
            .iter()
            .flat_map(|x| x.values.iter().copied())
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        if cmin.is_finite() {
            s.push_str(&format!("; smallest contact margin {} N", fmt_num(cmin, Some(3))));
        }
        if let Some(r) = t.flexor_ratio.filter(|r| r.is_finite()) {
            s.push_str(&format!(
                "; tendons 1 and 3 carry a median {} times the mean of tendons 2 and 4-8 ({}; the \
                 paper: about an order of magnitude)",
                fmt_num(r, Some(3)),
                t.flexor_finger
            ));
        }
        s.push('.');
        out.push(s);
    }
    out
}

/// The warm pass's fastest solver optimal on every tick (`best`, chosen by the controller's
/// finding) against each hot-started outside solver ([`ReportInputs::hot_records`]) on the
/// ticks both solved; `None` without a hot-started solver.
fn hot_start(inputs: &ReportInputs, best: &WarmRow) -> Option<String> {
    let hot = hot_rows(&inputs.hot_records);
    let parts: Vec<String> = hot
        .iter()
        .filter_map(|h| {
            let warm = h.times_on(&inputs.warm_records, &best.solver);
            let (mine, theirs) = (crate::bench::median(&warm), crate::bench::median(&h.hot_us));
            (!warm.is_empty() && theirs > 0.0).then(|| {
                format!(
                    "{} hot-started {} us ({} of {} answers judged optimal; {} us cold), {} warm {} us: {}x on the \
                     same {} ticks",
                    h.solver,
                    fmt_num(theirs, Some(3)),
                    h.hot_optimal,
                    h.hot_us.len(),
                    fmt_num(crate::bench::median(&h.cold_us), Some(3)),
                    best.solver,
                    fmt_num(mine, Some(3)),
                    fmt_num(mine / theirs, Some(3)),
                    warm.len()
                )
            })
        })
        .collect();
    (!parts.is_empty()).then(|| {
        format!(
            "Against the QP route along the motion (medians; the outside solver by its own clock in another process, \
             without its setup; fig_hot_start.svg): {}.",
            parts.join("; ")
        )
    })
}

/// The achieved GFLOP/s per Newton iteration (median over the instances of a set) against the
/// core's peak measured in the same run: one sentence for the set with the largest e, and one
/// for the paper's motion (`paper-ellipse`, the controller's size) when it is another set.
fn flop_rate(records: &[crate::bench::BenchRecord]) -> Option<String> {
    let rated: Vec<_> = records.iter().filter_map(|r| Some((r, r.flops?))).collect();
    let (big, _) = rated.iter().max_by_key(|(r, _)| r.dim)?;
    let peak = rated.iter().map(|(_, f)| f.peak_gflops).fold(0.0, f64::max);
    // the solvers' medians on one set, with its e and flops an iteration (None: no rated record)
    let rates = |set: &str| -> Option<(String, usize, f64)> {
        let (first, f) = rated.iter().find(|(r, _)| r.set == set)?;
        let (solvers, _) = order(rated.iter().filter(|(r, _)| r.set == set).map(|(r, _)| *r));
        let parts: Vec<String> = solvers
            .iter()
            .map(|s| {
                let g: Vec<f64> =
                    rated.iter().filter(|(r, _)| r.set == set && &r.solver == s).map(|(_, f)| f.gflops).collect();
                let m = crate::bench::median(&g);
                format!("{s} {} GFLOP/s ({}% of peak)", fmt_num(m, Some(3)), fmt_num(100.0 * m / peak, Some(3)))
            })
            .collect();
        Some((parts.join(", "), first.dim, f.iteration_flops))
    };
    let (parts, dim, flops) = rates(&big.set)?;
    let mut text = format!(
        "Per Newton iteration on {} (e = {dim}, {} flops an iteration by the count of \
         `newton::iteration_flops`), median over instances: {parts}; the peak, a 64 x 64 syrk in \
         the same run, was {} GFLOP/s.",
        big.set,
        fmt_num(flops, Some(3)),
        fmt_num(peak, Some(3))
    );
    let motion = crate::sets::paper_ellipse::NAME;
    if big.set != motion {
        if let Some((parts, dim, flops)) = rates(motion) {
            text.push_str(&format!(
                " On {motion} (e = {dim}, {} flops an iteration; cold solves, their line searches \
                 and certificates included): {parts}.",
                fmt_num(flops, Some(3))
            ));
        }
    }
    Some(text)
}

/// The records of each solver, the solvers in the order of their first record.
fn by_solver(records: &[BenchRecord]) -> IndexMap<&str, Vec<&BenchRecord>> {
    let mut out: IndexMap<&str, Vec<&BenchRecord>> = IndexMap::new();
    for r in records {
        out.entry(r.solver.as_str()).or_default().push(r);
    }
    out
}

/// One row of the table of answers other than optimal: a solver with at least one.
#[derive(Debug, Clone, PartialEq)]
pub struct NonOptimal {
    /// The solver.
    pub solver: String,
    /// Answers per status other than optimal, by status name.
    pub counts: Vec<(String, usize)>,
    /// The largest violation of its `violated` answers, newtons (NaN without any).
    pub worst_violation_n: f64,
}

/// The table of answers other than optimal over every set, one row per solver with any, in
/// the order of their first record.
pub fn non_optimal(records: &[BenchRecord]) -> Vec<NonOptimal> {
    let mut out = Vec::new();
    for (s, mine) in by_solver(records) {
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for r in mine.iter().filter(|r| r.status != Status::Optimal) {
            *counts.entry(r.status.as_str()).or_default() += 1;
        }
        if counts.is_empty() {
            continue;
        }
        let worst_violation_n = mine
            .iter()
            .filter(|r| r.status == Status::Violated)
            .map(|r| r.max_violation)
            .filter(|v| v.is_finite())
            .fold(f64::NAN, f64::max);
        out.push(NonOptimal {
            solver: s.to_string(),
            counts: counts.into_iter().map(|(st, n)| (st.to_string(), n)).collect(),
            worst_violation_n,
        });
    }
    out
}

/// One row of the passes table: a solver that solves in passes (a record with `passes` > 1,
/// e.g. `clarabel-socp`'s estimate and rescaled passes) on one set.
#[derive(Debug, Clone, PartialEq)]
pub struct Passes {
    /// The solver.
    pub solver: String,
    /// The set.
    pub set: String,
    /// Median passes per instance.
    pub median_passes: f64,
    /// Most passes on an instance.
    pub most_passes: usize,
    /// Median per instance of the interior-point iterations summed over its passes.
    pub median_iterations: f64,
}

/// The passes table, one row per (solver that solves in passes, set), solvers and sets in
/// the order of their first record.
pub fn passes_spent(records: &[BenchRecord]) -> Vec<Passes> {
    let (_, sets) = order(records);
    let mut out = Vec::new();
    for (s, mine) in by_solver(records) {
        if !mine.iter().any(|r| r.passes.is_some_and(|p| p > 1)) {
            continue;
        }
        for set in &sets {
            let rows: Vec<_> = mine.iter().filter(|r| &r.set == set && r.passes.is_some()).collect();
            if rows.is_empty() {
                continue;
            }
            let passes: Vec<f64> = rows.iter().filter_map(|r| r.passes).map(|p| p as f64).collect();
            let iterations: Vec<f64> = rows.iter().map(|r| r.iterations as f64).collect();
            out.push(Passes {
                solver: s.to_string(),
                set: set.clone(),
                median_passes: crate::bench::median(&passes),
                most_passes: rows.iter().filter_map(|r| r.passes).max().unwrap_or(0),
                median_iterations: crate::bench::median(&iterations),
            });
        }
    }
    out
}

/// Every answer of a sweep row must be optimal and within this relative gap of the best V
/// for the row to count as accurate.
pub const MATCHED_GAP: f64 = 1e-6;

/// One row of the matched-accuracy table: on one set of the work-precision sweep, the
/// solvers whose every answer was optimal and within [`MATCHED_GAP`] of the best V at some
/// tolerance, each at its fastest such tolerance, fastest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Matched {
    /// The set.
    pub set: String,
    /// Instances of the sweep on it.
    pub instances: usize,
    /// The fastest solver.
    pub solver: String,
    /// Its tolerance (`1e-6`, or `default`).
    pub tolerance: String,
    /// Its median solve time, e.g. `13.7 us`.
    pub median: String,
    /// The others, e.g. `newton-tr 1.89x (1e-6)`.
    pub others: Vec<String>,
}

/// The matched-accuracy table ([`Matched`]), one row per set of the sweep.
pub fn matched_accuracy(inputs: &ReportInputs) -> Vec<Matched> {
    let rows = crate::bench::summarise(&inputs.precision_records);
    let sets: IndexSet<&str> = rows.iter().map(|r| r.set.as_str()).collect();
    let mut out = Vec::new();
    for set in sets {
        // per solver, its fastest accurate row
        let mut fastest: IndexMap<&str, &SummaryRow> = IndexMap::new();
        for r in rows.iter().filter(|r| r.set == set && r.optimal == r.instances && r.worst_gap <= MATCHED_GAP) {
            let b = fastest.entry(r.solver.as_str()).or_insert(r);
            if r.median_solve_seconds < b.median_solve_seconds {
                *b = r;
            }
        }
        let mut best: Vec<&SummaryRow> = fastest.into_values().collect();
        best.sort_by(|a, b| a.median_solve_seconds.total_cmp(&b.median_solve_seconds));
        let Some(first) = best.first() else { continue };
        let tol = |r: &SummaryRow| r.tolerance.map_or("default".to_string(), |t| format!("{t:e}"));
        let others = best[1..]
            .iter()
            .map(|r| {
                format!(
                    "{} {}x ({})",
                    r.solver,
                    fmt_num(r.median_solve_seconds / first.median_solve_seconds, Some(3)),
                    tol(r)
                )
            })
            .collect();
        out.push(Matched {
            set: set.to_string(),
            instances: first.instances,
            solver: first.solver.clone(),
            tolerance: tol(first),
            median: format!("{} us", fmt_num(first.median_solve_seconds * 1e6, Some(3))),
            others,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{BenchRecord, FlopRate};
    use handforce_problems::Status;

    fn rated(set: &str, dim: usize, solver: &str, gflops: f64) -> BenchRecord {
        BenchRecord {
            set: set.into(),
            instance: format!("{set}/0"),
            index: 0,
            dim,
            len: 4,
            constraints: 3,
            solver: solver.into(),
            status: Status::Optimal,
            objective: 1.0,
            gap: 0.0,
            max_violation: 0.0,
            min_margin: 0.1,
            iterations: 3,
            setup_seconds: 1e-6,
            solve_seconds: 2e-6,
            after_seconds: 0.0,
            tolerance: None,
            allocations: None,
            flops: Some(FlopRate { iteration_flops: 1000.0, gflops, peak_gflops: 8.0 }),
            passes: None,
            y: vec![0.0],
        }
    }

    #[test]
    fn flop_rate_reports_the_largest_set_per_solver_in_order() {
        let records = vec![
            rated("small", 8, "newton-tr", 1.0),
            rated("big", 64, "newton-tr", 2.0),
            rated("big", 64, "newton-ls", 4.0),
            rated("big", 64, "newton-tr", 6.0),
            rated("big", 64, "newton-ls", 4.0),
        ];
        let text = flop_rate(&records).unwrap();
        assert!(text.starts_with("Per Newton iteration on big (e = 64"), "{text}");
        // solvers in the order of their first record in the set, each the median of its rates
        let tr = text.find("newton-tr 4 GFLOP/s (50% of peak)").expect(&text);
        let ls = text.find("newton-ls 4 GFLOP/s (50% of peak)").expect(&text);
        assert!(tr < ls, "{text}");
        assert!(!text.contains("1 GFLOP/s"), "the small set is left out: {text}");
        assert!(!text.contains("paper-ellipse"), "{text}");
        assert!(flop_rate(&[]).is_none());
        // the paper's motion gets a sentence of its own, after the largest set's
        let mut with_motion = records.clone();
        with_motion.push(rated(crate::sets::paper_ellipse::NAME, 15, "newton-ls", 3.0));
        with_motion.push(rated(crate::sets::paper_ellipse::NAME, 15, "newton-ls", 1.0));
        with_motion.push(rated(crate::sets::paper_ellipse::NAME, 15, "newton-ls", 2.0));
        let text = flop_rate(&with_motion).unwrap();
        assert!(text.starts_with("Per Newton iteration on big (e = 64"), "{text}");
        let motion = text.find("On paper-ellipse (e = 15").expect(&text);
        assert!(text[motion..].contains("newton-ls 2 GFLOP/s (25% of peak)"), "{text}");
        assert!(!text[motion..].contains("newton-tr"), "{text}");
    }
}
