//! The overview table that opens the report: every solver, built-in and outside, by set and
//! problem, at default and at matched high accuracy, summarised as the field reads a
//! benchmark (qpbenchmark, Mittelmann), with every success verified by handforce's own
//! evaluator of the problem the solver solves ([`crate::judge`]).
//!
//! Per (solver, set group, level) cell, over the group's overview instances:
//!
//! - the **verified success rate**: a run succeeds when its verdict is `optimal` (the claim
//!   is a success and the problem's constraints hold), its gap to the best objective of
//!   built-in solvers is at most the level's tolerance, and (QP) its row violation too. The
//!   default level is judged at [`DEFAULT_JUDGED_AT`], high at [`HIGH`]. `clarabel-qp`
//!   solves a problem of its own (J under exact cones) with no second solver to compare:
//!   its cells count `optimal` verdicts only.
//! - the **shifted geometric mean** of solve time, `exp(mean ln(t + s)) - s` with the shift
//!   `s` = [`SHIFT_SECONDS`] (the time scale of these solves: qpbenchmark's 10 s shift on
//!   sub-millisecond solves would rank solvers by their failure count alone), each failure
//!   charged at [`FAILURE_SECONDS`];
//! - the **median solve time over the solved runs**, beside it.
//!
//! Overview instances of a set: those the outside answers cover when there are any (so that
//! every row is measured on the same instances), else the instances of the work-precision
//! sweep; scale sets are pooled as one group `scale`.

use std::collections::HashMap;

use indexmap::{IndexMap, IndexSet};

use handforce_problems::{InternalForceProblem, Outcome, Status};
use handforce_solvers::registry::Registry;
use nalgebra::DVector;

use crate::bench::BenchRecord;
use crate::judge::{self, ProblemKind, Reference};
use crate::report::data::{Overview, OverviewCell, OverviewRow};
use crate::score::{Scored, OUTSIDE};

/// The tolerance at which default-settings runs are judged (qpbenchmark's mid level).
pub const DEFAULT_JUDGED_AT: f64 = 1e-6;
/// The matched high accuracy (qpbenchmark's high level).
pub const HIGH: f64 = 1e-9;
/// The shift of the shifted geometric mean (s).
pub const SHIFT_SECONDS: f64 = 10e-6;
/// What a failed run is charged in the shifted geometric mean (s): the outside harness's
/// time limit.
pub const FAILURE_SECONDS: f64 = 1.0;

/// One run, reduced to what a cell needs.
#[derive(Debug, Clone)]
struct Run {
    group: String,
    solver: String,
    problem: Option<ProblemKind>,
    instance: String,
    high: bool,
    success: bool,
    seconds: f64,
}

/// The set group of a set: the scale sets pooled.
fn group_of(set: &str) -> String {
    if crate::sets::scale::is_scale_set(set) {
        "scale".to_string()
    } else {
        set.to_string()
    }
}

/// The outcome a built-in record's status stands for, as a claim.
fn claim_of(status: Status) -> Outcome {
    match status {
        Status::Optimal | Status::Violated => Outcome::Converged,
        Status::Infeasible => Outcome::Infeasible,
        Status::MaxIterations => Outcome::MaxIterations,
        _ => Outcome::NumericalError,
    }
}

/// Whether a verdict with `gap` passes at `tol` (module docs).
fn passes(kind: Option<ProblemKind>, status: Status, gap: f64, violation: f64, tol: f64) -> bool {
    status == Status::Optimal && (kind.is_none() || (gap <= tol && violation <= tol))
}

/// Judges built-in records by their problem's evaluator, with cached references.
struct Judge<'a> {
    problems: HashMap<&'a str, &'a InternalForceProblem>,
    reference: Reference<'a>,
    best: HashMap<(String, ProblemKind), f64>,
}

impl Judge<'_> {
    fn builtin(&mut self, r: &BenchRecord, kind: Option<ProblemKind>, high: bool) -> Option<Run> {
        let p = *self.problems.get(r.instance.as_str())?;
        let tol = if high { HIGH } else { DEFAULT_JUDGED_AT };
        let success = match kind {
            None => r.status == Status::Optimal,
            Some(k) => {
                let y = DVector::from_column_slice(&r.y);
                match (y.len() == p.dim()).then(|| judge::verdict(k, p, claim_of(r.status), &y)) {
                    Some(Ok(v)) => {
                        let best =
                            *self.best.entry((r.instance.clone(), k)).or_insert_with(|| self.reference.objective(k, p));
                        passes(kind, v.status, judge::gap(k, v.objective, best), v.max_violation, tol)
                    }
                    _ => false,
                }
            }
        };
        Some(Run {
            group: group_of(&r.set),
            solver: r.solver.clone(),
            problem: kind,
            instance: r.instance.clone(),
            high,
            success,
            seconds: r.solve_seconds,
        })
    }
}

fn outside_run(s: &Scored) -> Option<Run> {
    let high = match s.answer.tolerance {
        None => false,
        Some(t) if t == HIGH => true,
        Some(_) => return None,
    };
    let tol = if high { HIGH } else { DEFAULT_JUDGED_AT };
    let (kind, success) = match (&s.result, s.verdict) {
        (Ok(_), Some((k, v))) => (Some(k), passes(Some(k), v.status, s.gap, v.max_violation, tol)),
        _ => (s.answer.problem.as_deref().and_then(|p| ProblemKind::parse(p).ok()), false),
    };
    Some(Run {
        group: group_of(s.set.as_deref()?),
        solver: format!("{}{OUTSIDE}", s.answer.solver),
        problem: kind.or(Some(ProblemKind::MinV)),
        instance: s.answer.instance.clone(),
        high,
        success,
        seconds: s.answer.solve_seconds.unwrap_or(f64::NAN),
    })
}

/// The shifted geometric mean of `times` with shift `shift` (module docs).
pub fn shifted_geometric_mean(times: &[f64], shift: f64) -> f64 {
    if times.is_empty() {
        return f64::NAN;
    }
    let mean = times.iter().map(|t| (t + shift).ln()).sum::<f64>() / times.len() as f64;
    mean.exp() - shift
}

/// One cell from its runs (module docs).
fn cell(runs: &[&Run]) -> Option<OverviewCell> {
    if runs.is_empty() {
        return None;
    }
    let charged: Vec<f64> =
        runs.iter().map(|r| if r.success && r.seconds.is_finite() { r.seconds } else { FAILURE_SECONDS }).collect();
    let solved: Vec<f64> = runs.iter().filter(|r| r.success && r.seconds.is_finite()).map(|r| r.seconds).collect();
    Some(OverviewCell {
        instances: runs.len(),
        successes: runs.iter().filter(|r| r.success).count(),
        sgm_seconds: shifted_geometric_mean(&charged, SHIFT_SECONDS),
        median_solved_seconds: crate::bench::median(&solved),
    })
}

/// The overview instances of each group (module docs).
fn overview_instances(runs: &[Run], precision: &[Run]) -> HashMap<String, IndexSet<String>> {
    let mut out: HashMap<String, IndexSet<String>> = HashMap::new();
    let outside = runs.iter().filter(|r| r.solver.ends_with(OUTSIDE));
    let chosen: Vec<&Run> =
        if runs.iter().any(|r| r.solver.ends_with(OUTSIDE)) { outside.collect() } else { precision.iter().collect() };
    for r in chosen {
        out.entry(r.group.clone()).or_default().insert(r.instance.clone());
    }
    out
}

/// The overview of a run (module docs): `records` the cold default bench rows (built-in and
/// outside), `precision` the sweep's rows (their 1e-9 rows are the built-in high level),
/// `outside` every scored outside answer, `problems` the instances by name.
pub fn build(
    records: &[BenchRecord],
    precision: &[BenchRecord],
    outside: &[Scored],
    problems: &[&InternalForceProblem],
    registry: &Registry,
) -> Overview {
    let mut judge = Judge {
        problems: problems.iter().map(|p| (p.name(), *p)).collect(),
        reference: Reference::new(registry),
        best: HashMap::new(),
    };
    let mut runs: Vec<Run> = Vec::new();
    let mut sweep_runs: Vec<Run> = Vec::new();
    for entry in registry.entries() {
        let kind = ProblemKind::of_builtin(entry.name);
        let mine = |r: &&BenchRecord| r.solver == entry.name;
        runs.extend(records.iter().filter(mine).filter_map(|r| judge.builtin(r, kind, false)));
        sweep_runs.extend(
            precision
                .iter()
                .filter(mine)
                .filter(|r| r.tolerance == Some(HIGH))
                .filter_map(|r| judge.builtin(r, kind, true)),
        );
    }
    runs.extend(outside.iter().filter_map(outside_run));
    let instances = overview_instances(&runs, &sweep_runs);
    runs.extend(sweep_runs);
    runs.retain(|r| instances.get(&r.group).is_some_and(|l| l.contains(&r.instance)));
    // groups and solvers in order of first appearance, each solver with its first problem
    let groups: Vec<String> = runs.iter().map(|r| r.group.clone()).collect::<IndexSet<_>>().into_iter().collect();
    let mut solvers: IndexMap<String, Option<ProblemKind>> = IndexMap::new();
    for r in &runs {
        solvers.entry(r.solver.clone()).or_insert(r.problem);
    }
    let rows = solvers
        .into_iter()
        .map(|(solver, problem)| {
            let cells = groups
                .iter()
                .map(|g| {
                    let of = |high: bool| {
                        let these: Vec<&Run> =
                            runs.iter().filter(|r| r.solver == solver && r.group == *g && r.high == high).collect();
                        cell(&these)
                    };
                    [of(false), of(true)]
                })
                .collect();
            OverviewRow {
                solver,
                problem: problem.map_or("qp, exact cones".to_string(), |k| k.as_str().to_string()),
                cells,
            }
        })
        .collect();
    let counts =
        groups.iter().map(|g| format!("{g} {}", instances.get(g).map_or(0, IndexSet::len))).collect::<Vec<_>>();
    Overview { groups, rows, instances: counts.join(", ") }
}

/// The manifest the outside harness writes beside an answers file: `X.jsonl` ->
/// `X.manifest.json` (`benches/outside/README.md`).
pub fn manifest_path(answers: &std::path::Path) -> std::path::PathBuf {
    let name = answers.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let stem = name.strip_suffix(".jsonl").unwrap_or(&name);
    answers.with_file_name(format!("{stem}.manifest.json"))
}

/// The outside solvers of the manifest beside `answers`, if there is one (none: empty).
/// A manifest that is not JSON with a `solvers` array is an error naming the file.
pub fn read_manifest(answers: &std::path::Path) -> Result<Vec<crate::report::data::OutsideSolver>, crate::Error> {
    let path = manifest_path(answers);
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(&path).map_err(|e| crate::Error::io(&path, e))?;
    let bad = |message: String| {
        crate::Error::from(
            handforce_problems::ProblemError::Malformed { path: String::new(), message }.in_file(&path, None),
        )
    };
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let solvers = v["solvers"].as_array().ok_or_else(|| bad("key `solvers`: not an array".into()))?;
    let text_of = |s: &serde_json::Value, k: &str| s[k].as_str().map(str::to_string);
    Ok(solvers
        .iter()
        .map(|s| crate::report::data::OutsideSolver {
            name: text_of(s, "name").unwrap_or_default(),
            package: text_of(s, "package").unwrap_or_default(),
            version: text_of(s, "version"),
            problem: text_of(s, "problem").unwrap_or_default(),
            state: text_of(s, "state").unwrap_or_default(),
            reason: text_of(s, "reason"),
            time_source: text_of(s, "time_source"),
            settings: ["default", "low", "mid", "high"].map(|l| text_of(&s["settings"], l).unwrap_or_default()),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_geometric_mean_is_the_mean_for_equal_times_and_damps_small_ones() {
        assert!((shifted_geometric_mean(&[2e-3, 2e-3], SHIFT_SECONDS) - 2e-3).abs() < 1e-15);
        // exp(mean(ln(1e-6 + s), ln(1 + s))) - s by hand: the failure dominates
        let by_hand = ((1e-6f64 + 1e-5).ln() * 0.5 + (1.0f64 + 1e-5).ln() * 0.5).exp() - 1e-5;
        assert!((shifted_geometric_mean(&[1e-6, 1.0], 1e-5) - by_hand).abs() < 1e-15);
        assert!(shifted_geometric_mean(&[], 1e-5).is_nan());
    }

    #[test]
    fn a_cell_charges_failures_at_the_limit_and_takes_the_median_of_solved_runs() {
        let run = |success, seconds| Run {
            group: "g".into(),
            solver: "s".into(),
            problem: Some(ProblemKind::MinV),
            instance: "i".into(),
            high: false,
            success,
            seconds,
        };
        let runs = [run(true, 1e-4), run(true, 3e-4), run(false, 1e-5)];
        let c = cell(&runs.iter().collect::<Vec<_>>()).unwrap();
        assert_eq!((c.instances, c.successes), (3, 2));
        assert!((c.median_solved_seconds - 2e-4).abs() < 1e-18);
        let expected = shifted_geometric_mean(&[1e-4, 3e-4, FAILURE_SECONDS], SHIFT_SECONDS);
        assert_eq!(c.sgm_seconds, expected);
    }

    #[test]
    fn success_needs_the_verdict_the_gap_and_the_rows() {
        let qp = Some(ProblemKind::Qp);
        assert!(passes(qp, Status::Optimal, 1e-10, 0.0, HIGH));
        assert!(!passes(qp, Status::Optimal, 1e-7, 0.0, HIGH));
        assert!(!passes(qp, Status::Violated, 0.0, 0.0, HIGH));
        assert!(!passes(Some(ProblemKind::MinV), Status::Optimal, f64::NAN, 0.0, DEFAULT_JUDGED_AT));
        assert!(passes(None, Status::Optimal, f64::NAN, 0.0, HIGH));
    }
}
