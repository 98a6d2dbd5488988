//! `handforce score`: answers from outside solvers judged with the same yardstick as the
//! built-in ones.
//!
//! An answers file is JSON lines, one answer per line:
//!
//! | key | | meaning |
//! |---|---|---|
//! | `instance` | required | the instance's full name, e.g. `finger/007` or `run/t0042` |
//! | `solver` | required | the outside solver's name, e.g. `mosek` |
//! | `y` | required | the free vector y (length e), the variables the CBF and Clarabel-JSON exports name; `null` entries stand for non-finite values |
//! | `solve_seconds` | optional | the outside solver's own time |
//! | `iterations` | optional | its iteration count |
//! | `status` | optional | its own claim, one of handforce's status names (`optimal`, `violated`, `infeasible`, `max_iterations`, `numerical_error`); absent means a claim of success |
//! | `problem` | optional | the problem the answer solves: `min-v` (the default), `qp` (`osqp-qp`'s polyhedral QP, `export --format qp`) or `margin` (`clarabel-margin`'s max-margin SOCP); [`crate::judge`] |
//! | `tolerance` | optional | the accuracy the outside solver was asked for (null or absent: its defaults), carried into the bench rows |
//!
//! Each answer is evaluated by the problem's own evaluator and its status decided by the
//! rule every built-in solver is judged by (`Solution::assess`): `optimal` only if the claim
//! is a success and no limit is violated at y. An answer whose y has the wrong length or a
//! non-finite entry, whose claim is not a status name, or whose instance is in none of the
//! targets is an error row with a reason, never a crash and never `optimal`. A line that is
//! not a JSON object with the three required keys is an error naming the line and the key.
//! An answer to `qp` or `margin` is judged by that problem's evaluator ([`crate::judge`]):
//! its row's `status`, `objective` and `max_violation` are the problem's (J and the QP rows;
//! the margin), with `v`, V at y, beside them, and a claim of `infeasible` where y holds
//! every limit of its problem is an error row. `gap` is `(objective - best) / max(1, |best|)`
//! (for the margin `best - objective`), `best` the best objective built-in solvers reach for
//! that problem on the instance ([`crate::judge::Reference`]; for min V the smallest V of
//! `newton-ls` and `newton-tr`); negative: the outside answer is better.
//! A file without a single answer and a second answer of the same solver for the same
//! instance are errors naming the file and the line (exit code 2); when not one answer could
//! be judged (every row is an error row), `score` prints the rows and exits with code 3.

use std::collections::HashMap;
use std::path::Path;

use handforce_problems::{InternalForceProblem, Outcome, ProblemError, Solution, Status};
use handforce_solvers::registry::Registry;
use nalgebra::DVector;
use serde_json::{json, Value};

use crate::bench::BenchRecord;
use crate::judge::{self, ProblemKind, Verdict};
use crate::select::TargetSet;
use crate::Error;

/// The built-in solvers whose best V is the reference of `gap`.
pub const REFERENCE_SOLVERS: [&str; 2] = judge::MIN_V_REFERENCE;

/// The suffix that marks an outside solver's name in bench rows and the report.
pub const OUTSIDE: &str = " (outside)";

/// One line of an answers file.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// 1-based line number in its file.
    pub line: usize,
    /// Instance name.
    pub instance: String,
    /// Outside solver.
    pub solver: String,
    /// y, `None` entries non-finite.
    pub y: Vec<Option<f64>>,
    /// The outside solver's time, if given.
    pub solve_seconds: Option<f64>,
    /// Its iterations, if given.
    pub iterations: Option<usize>,
    /// Its claimed status, if given.
    pub status: Option<String>,
    /// The problem it answers (`problem`; `None`: absent, min V), as written.
    pub problem: Option<String>,
    /// The accuracy it was asked for (`tolerance`), if given.
    pub tolerance: Option<f64>,
    /// The digest of the instance it solved (`instance_digest`, copied from the export),
    /// if given: checked against the instance it is judged on.
    pub instance_digest: Option<String>,
}

/// An answer judged: the solution by handforce's yardstick, or why there is none.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The answer.
    pub answer: Answer,
    /// The set of the instance, when it was found in the targets.
    pub set: Option<String>,
    /// The judged solution (its status the problem's verdict), or the reason the answer
    /// could not be judged.
    pub result: Result<Solution, String>,
    /// The problem the answer solves and its evaluator's verdict, when it was judged.
    pub verdict: Option<(ProblemKind, Verdict)>,
    /// The gap to the best objective of built-in solvers for that problem (NaN without a
    /// verdict).
    pub gap: f64,
}

fn malformed(path: &Path, line: usize, message: String) -> Error {
    Error::from(ProblemError::Malformed { path: String::new(), message }.in_file(path, Some(line)))
}

/// Read an answers file (module documentation).
pub fn read_answers(path: &Path) -> Result<Vec<Answer>, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::io(path, std::io::Error::other("not a regular file")));
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let n = k + 1;
        let v: Value = serde_json::from_str(line).map_err(|e| malformed(path, n, e.to_string()))?;
        let obj = v.as_object().ok_or_else(|| malformed(path, n, "not a JSON object".into()))?;
        let key = |k: &str| obj.get(k).ok_or_else(|| malformed(path, n, format!("missing key `{k}`")));
        let text_of = |k: &str| -> Result<String, Error> {
            key(k)?.as_str().map(str::to_string).ok_or_else(|| malformed(path, n, format!("key `{k}`: not a string")))
        };
        let y = key("y")?
            .as_array()
            .ok_or_else(|| malformed(path, n, "key `y`: not an array".into()))?
            .iter()
            .enumerate()
            .map(|(i, x)| match x {
                Value::Null => Ok(None),
                Value::Number(v) => Ok(v.as_f64()),
                _ => Err(malformed(path, n, format!("key `y`: entry {i} is not a number"))),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let optional_f64 = |k: &str| -> Result<Option<f64>, Error> {
            match obj.get(k) {
                None | Some(Value::Null) => Ok(None),
                Some(x) => x.as_f64().map(Some).ok_or_else(|| malformed(path, n, format!("key `{k}`: not a number"))),
            }
        };
        let iterations = match obj.get("iterations") {
            None | Some(Value::Null) => None,
            Some(x) => Some(
                x.as_u64()
                    .and_then(|i| usize::try_from(i).ok())
                    .ok_or_else(|| malformed(path, n, "key `iterations`: not a count".into()))?,
            ),
        };
        let optional_text = |k: &str| match obj.get(k) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(_) => Err(malformed(path, n, format!("key `{k}`: not a string"))),
        };
        out.push(Answer {
            line: n,
            instance: text_of("instance")?,
            solver: text_of("solver")?,
            y,
            solve_seconds: optional_f64("solve_seconds")?,
            iterations,
            status: optional_text("status")?,
            problem: optional_text("problem")?,
            tolerance: optional_f64("tolerance")?,
            instance_digest: optional_text("instance_digest")?,
        });
    }
    check_answers(path, &out)?;
    Ok(out)
}

/// Every file of `paths` read by [`read_answers`], with its path.
pub fn read_answer_files(paths: &[std::path::PathBuf]) -> Result<Vec<(std::path::PathBuf, Vec<Answer>)>, Error> {
    paths.iter().map(|p| Ok((p.clone(), read_answers(p)?))).collect()
}

/// An answers file must hold at least one answer and at most one per (instance, solver).
/// What makes an answer unique: (instance, solver, problem, tolerance bits).
type AnswerKey<'a> = (&'a str, &'a str, Option<&'a str>, Option<u64>);

fn check_answers(path: &Path, answers: &[Answer]) -> Result<(), Error> {
    if answers.is_empty() {
        return Err(Error::from(
            ProblemError::Malformed {
                path: String::new(),
                message: "no answers (the file has no non-blank line)".into(),
            }
            .in_file(path, None),
        ));
    }
    // one answer per (instance, solver, problem, tolerance): a solver may answer the same
    // instance at several accuracy levels, or for several problems
    let mut first: HashMap<AnswerKey, usize> = HashMap::new();
    for a in answers {
        let key = (a.instance.as_str(), a.solver.as_str(), a.problem.as_deref(), a.tolerance.map(f64::to_bits));
        if let Some(&earlier) = first.get(&key) {
            return Err(malformed(
                path,
                a.line,
                format!(
                    "a second answer of solver {:?} for instance {:?} at the same problem and tolerance (the first is line {earlier})",
                    a.solver, a.instance
                ),
            ));
        }
        first.insert(key, a.line);
    }
    Ok(())
}

/// [`Error::BadResults`] when not one answer of `scored` could be judged (every row is an
/// error row): `score`'s exit code 3.
pub fn check_judged(scored: &[Scored]) -> Result<(), Error> {
    if scored.iter().any(|s| s.result.is_ok()) {
        return Ok(());
    }
    Err(Error::BadResults(format!("none of the {} answers could be judged (every row is an error)", scored.len())))
}

/// The outcome an outside solver claims.
fn claimed(status: Option<&str>) -> Result<Outcome, String> {
    match status {
        None | Some("optimal") | Some("violated") => Ok(Outcome::Converged),
        Some("infeasible") => Ok(Outcome::Infeasible),
        Some("max_iterations") => Ok(Outcome::MaxIterations),
        Some("numerical_error") => Ok(Outcome::NumericalError),
        Some(other) => Err(format!(
            "status {other:?} is not one of optimal, violated, infeasible, max_iterations, numerical_error"
        )),
    }
}

/// How the reason of an answer to another version of its instance begins.
const STALE: &str = "the answer is for another version of instance";

/// Judge `a` on `p`; `here` is `p`'s digest, given when `a` carries one.
fn judge(a: &Answer, p: &InternalForceProblem, here: Option<&str>) -> Result<(Solution, ProblemKind, Verdict), String> {
    if let (Some(d), Some(here)) = (&a.instance_digest, here) {
        if d != here {
            return Err(format!(
                "{STALE} {:?} (its digest {d}, this instance's {here}): export the instance again and re-run \
                 the solver",
                a.instance
            ));
        }
    }
    let kind = a.problem.as_deref().map_or(Ok(ProblemKind::MinV), ProblemKind::parse)?;
    if a.y.len() != p.dim() {
        return Err(format!("y has {} entries, the instance has e = {}", a.y.len(), p.dim()));
    }
    if let Some(i) = a.y.iter().position(|v| !v.is_some_and(f64::is_finite)) {
        return Err(format!("y[{i}] is not a finite number"));
    }
    let outcome = claimed(a.status.as_deref())?;
    let y = DVector::from_iterator(a.y.len(), a.y.iter().map(|v| v.unwrap_or(f64::NAN)));
    let verdict = judge::verdict(kind, p, outcome, &y)?;
    let seconds = a.solve_seconds.unwrap_or(f64::NAN);
    let solution = Solution::assess(&a.solver, p, outcome, y, a.iterations.unwrap_or(0), 0.0, seconds);
    Ok((Solution { status: verdict.status, ..solution }, kind, verdict))
}

/// Judge every answer against the instances of `targets`; the reference of each gap comes
/// from the built-in solvers of `registry` ([`judge::Reference`]), once per instance and
/// problem.
pub fn score(answers: &[Answer], targets: &[TargetSet], registry: &Registry) -> Result<Vec<Scored>, Error> {
    let mut by_name: HashMap<&str, (&str, &InternalForceProblem)> = HashMap::new();
    for t in targets {
        for p in &t.problems {
            by_name.entry(p.name()).or_insert((t.name.as_str(), p));
        }
    }
    let references = judge::Reference::new(registry);
    let mut best: HashMap<(String, ProblemKind), f64> = HashMap::new();
    // one digest per instance (it serialises the whole instance), not one per answer
    let mut digests: HashMap<&str, String> = HashMap::new();
    let mut out = Vec::with_capacity(answers.len());
    for a in answers {
        let Some(&(set, p)) = by_name.get(a.instance.as_str()) else {
            out.push(Scored {
                answer: a.clone(),
                set: None,
                result: Err(format!("instance {:?} is in none of the targets", a.instance)),
                verdict: None,
                gap: f64::NAN,
            });
            continue;
        };
        let here = a.instance_digest.as_ref().map(|_| {
            digests.entry(p.name()).or_insert_with(|| handforce_problems::problem::instance::digest(p)).as_str()
        });
        let judged = judge(a, p, here);
        let gap = match &judged {
            Ok((_, kind, v)) => {
                let best = *best.entry((a.instance.clone(), *kind)).or_insert_with(|| references.objective(*kind, p));
                judge::gap(*kind, v.objective, best)
            }
            Err(_) => f64::NAN,
        };
        let (result, verdict) = match judged {
            Ok((s, kind, v)) => (Ok(s), Some((kind, v))),
            Err(e) => (Err(e), None),
        };
        out.push(Scored { answer: a.clone(), set: Some(set.to_string()), result, verdict, gap });
    }
    Ok(out)
}

/// The JSON row of one scored answer: the keys of `solve --json` plus `gap` and `line`; an
/// error row has `status: null` and `error`.
pub fn scored_json(s: &Scored) -> Value {
    match &s.result {
        Ok(sol) => {
            let mut row = crate::output::solution_json(&s.answer.instance, sol);
            if let Some((kind, v)) = s.verdict {
                row["problem"] = json!(kind.as_str());
                if kind != ProblemKind::MinV {
                    row["v"] = json!(sol.objective);
                    row["objective"] = json!(v.objective);
                    row["max_violation"] = json!(v.max_violation);
                }
            }
            row["gap"] = json!(s.gap);
            row["line"] = json!(s.answer.line);
            row
        }
        Err(reason) => json!({
            "instance": s.answer.instance,
            "solver": s.answer.solver,
            "status": Value::Null,
            "error": reason,
            "line": s.answer.line,
        }),
    }
}

/// What [`external_records`] gives: the bench rows of the answers at default settings, the
/// notes on answers that could not be judged or were dropped, and every judged answer.
pub type ExternalRecords = (Vec<BenchRecord>, Vec<String>, Vec<Scored>);

/// The bench rows of the outside answers `answers` (each file's path and its answers, read
/// by [`read_answers`]) on `targets` ([`score`], then [`bench_records`]), with one line per
/// problem for stderr: each answer that could not be judged (its file, line, solver,
/// instance and reason), and per file the count of answers dropped because their instance
/// is in none of the targets.
pub fn external_records(
    answers: &[(std::path::PathBuf, Vec<Answer>)],
    targets: &[TargetSet],
    registry: &Registry,
) -> Result<ExternalRecords, Error> {
    let mut records = Vec::new();
    let mut notes = Vec::new();
    let mut all = Vec::new();
    for (path, list) in answers {
        let scored = score(list, targets, registry)?;
        let mut dropped = 0;
        let stale: Vec<&Scored> =
            scored.iter().filter(|s| s.result.as_ref().is_err_and(|r| r.starts_with(STALE))).collect();
        if let Some(first) = stale.first() {
            notes.push(format!(
                "{}: {} of {} answers are for another version of their instance (numerical_error rows; the first, \
                 line {}: {})",
                path.display(),
                stale.len(),
                scored.len(),
                first.answer.line,
                first.result.as_ref().err().map_or("", String::as_str)
            ));
        }
        let unchecked = scored.iter().filter(|s| s.answer.instance_digest.is_none()).count();
        if unchecked > 0 {
            notes.push(format!(
                "{}: {unchecked} of {} answers carry no instance_digest: not checked against the version of the \
                 instance they answered",
                path.display(),
                scored.len()
            ));
        }
        for s in &scored {
            match (&s.set, &s.result) {
                (None, _) => dropped += 1,
                (Some(_), Err(reason)) if reason.starts_with(STALE) => {}
                (Some(_), Err(reason)) => notes.push(format!(
                    "{} line {}: solver {:?}, instance {:?}: {reason} (a numerical_error row)",
                    path.display(),
                    s.answer.line,
                    s.answer.solver,
                    s.answer.instance
                )),
                _ => {}
            }
        }
        if dropped > 0 {
            let first = scored.iter().find(|s| s.set.is_none()).map(|s| s.answer.instance.as_str()).unwrap_or("");
            notes.push(format!(
                "{}: {dropped} of {} answers dropped: their instance is in none of the sets (the first: {first:?})",
                path.display(),
                scored.len()
            ));
        }
        // default-settings answers join the tables; answers at a tolerance only the overview
        // (the sweep's findings compare gaps in V, which a QP answer is not judged by)
        records.extend(bench_records(&scored, targets).into_iter().filter(|r| r.tolerance.is_none()));
        all.extend(scored);
    }
    Ok((records, notes, all))
}

/// Bench rows of the judged answers (instances found in the targets only), the solver
/// named with [`OUTSIDE`] appended. An answer that could not be judged (wrong length,
/// non-finite y, unknown claim) is a `numerical_error` row without an objective: the
/// outside solver gave no usable point there. `gap` is left NaN for
/// [`crate::bench::recompute_gaps`].
pub fn bench_records(scored: &[Scored], targets: &[TargetSet]) -> Vec<BenchRecord> {
    let mut index: HashMap<&str, (usize, &InternalForceProblem)> = HashMap::new();
    for t in targets {
        for (i, p) in t.problems.iter().enumerate() {
            index.entry(p.name()).or_insert((i, p));
        }
    }
    scored
        .iter()
        .filter_map(|s| {
            let set = s.set.clone()?;
            let &(i, p) = index.get(s.answer.instance.as_str())?;
            let solver = format!("{}{OUTSIDE}", s.answer.solver);
            let base = BenchRecord {
                set,
                instance: s.answer.instance.clone(),
                index: i,
                dim: p.dim(),
                len: p.len(),
                constraints: p.num_constraints(),
                solver,
                tolerance: s.answer.tolerance,
                status: Status::NumericalError,
                objective: f64::NAN,
                gap: f64::NAN,
                max_violation: f64::NAN,
                min_margin: f64::NAN,
                iterations: s.answer.iterations.unwrap_or(0),
                setup_seconds: f64::NAN,
                solve_seconds: s.answer.solve_seconds.unwrap_or(f64::NAN),
                after_seconds: f64::NAN,
                allocations: None,
                flops: None,
                passes: None,
                y: s.answer.y.iter().map(|v| v.unwrap_or(f64::NAN)).collect(),
            };
            Some(match &s.result {
                Ok(sol) => BenchRecord {
                    status: sol.status,
                    objective: sol.objective,
                    max_violation: sol.max_violation,
                    min_margin: sol.min_margin,
                    ..base
                },
                Err(_) => base,
            })
        })
        .collect()
}
