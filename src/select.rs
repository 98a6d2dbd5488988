//! What a target on the command line names. One notion of a target serves `solve`,
//! `export`, `bench --sets`, `report --sets` and `score --sets`; each argument may hold
//! several targets separated by commas. A target is, in this order of precedence:
//!
//! 1. a built-in set name (`finger`; [`crate::sets`]), unless a file or folder of that name
//!    exists;
//! 2. a recording folder, written by `handforce record`: its `problems.jsonl` (a folder
//!    with `layout.json` or `states.jsonl` but no `problems.jsonl` was recorded by an older
//!    handforce, one without `summary.json` by a run that did not finish: both are errors);
//! 3. a folder of instance files: every `*.json` in it, sorted by file name;
//! 4. a `.jsonl` file: one instance object per line;
//! 5. an instance file;
//! 6. one instance of a built-in set by its full name (`finger/007`, `paper-ellipse/t0100`);
//! 7. one instance of a target of kinds 2 to 4 by the target followed by `/` and the last
//!    part of the instance's name (`grasp/t0003` for the recording folder `grasp`).
//!
//! Anything else is an error naming the target. The set name of what a target gives (in
//! bench rows and the report) is the built-in name, the folder name, or the file stem.

use std::path::{Path, PathBuf};

use handforce_problems::problem::instance::{read_instance, read_instances_jsonl};
use handforce_problems::{InternalForceProblem, ProblemError};

use crate::sets;

/// The file of a recording folder that holds its instances.
pub const RECORDING_PROBLEMS: &str = "problems.jsonl";

/// What one target gives: a set name and its instances, and the recording folder behind
/// them (a built-in trajectory set or a `handforce record` folder), if any.
#[derive(Debug, Clone)]
pub struct TargetSet {
    /// The set name of bench rows and the report.
    pub name: String,
    /// The instances, in order.
    pub problems: Vec<InternalForceProblem>,
    /// Where the motion behind the instances is, when there is one.
    pub recording: Option<Recording>,
}

/// The motion behind a set of instances.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Recording {
    /// The built-in run behind `paper-ellipse`.
    Builtin,
    /// A folder written by `handforce record`.
    Folder(PathBuf),
}

fn invalid(target: &str, reason: String) -> ProblemError {
    ProblemError::invalid("target", format!("{target:?}: {reason}"))
}

/// The last component of `path` without its extension (`.jsonl`, `.json`), for set names.
fn stem(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| path.display().to_string());
    name.strip_suffix(".jsonl").or_else(|| name.strip_suffix(".json")).map(str::to_string).unwrap_or(name)
}

/// The name of a folder (the last component of its canonical path, so that `.` works).
fn folder_name(dir: &Path) -> String {
    let canonical = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    stem(&canonical)
}

fn jsonl(path: &Path) -> Result<Vec<InternalForceProblem>, ProblemError> {
    Ok(read_instances_jsonl(path)?.into_iter().map(|i| i.problem).collect())
}

fn folder(target: &str, dir: &Path) -> Result<TargetSet, ProblemError> {
    let problems = dir.join(RECORDING_PROBLEMS);
    let recorded = dir.join("layout.json").exists() || dir.join("states.jsonl").exists();
    if recorded && problems.is_file() && !dir.join("summary.json").is_file() {
        return Err(ProblemError::io(
            &dir.join("summary.json"),
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "missing: an incomplete recording (the run did not finish); record it again",
            ),
        ));
    }
    if problems.is_file() {
        return Ok(TargetSet {
            name: folder_name(dir),
            problems: jsonl(&problems)?,
            recording: Some(Recording::Folder(dir.to_path_buf())),
        });
    }
    if recorded {
        return Err(ProblemError::io(
            &problems,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "missing: a recording without its instances (written by an older handforce); record it again",
            ),
        ));
    }
    let io = |e: std::io::Error| ProblemError::io(dir, e);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .map(|e| e.map(|e| e.path()).map_err(io))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .filter(|p| p.extension().is_some_and(|x| x == "json") && p.is_file())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(invalid(target, "a folder with neither problems.jsonl nor instance files (*.json)".into()));
    }
    let problems = files.iter().map(|f| read_instance(f).map(|i| i.problem)).collect::<Result<Vec<_>, _>>()?;
    Ok(TargetSet { name: folder_name(dir), problems, recording: None })
}

/// Resolve one target (module documentation).
pub fn resolve_one(target: &str) -> Result<TargetSet, ProblemError> {
    let path = Path::new(target);
    if let (Some(entry), false) = (sets::get(target), path.exists()) {
        let recording = (entry.name == sets::paper_ellipse::NAME).then_some(Recording::Builtin);
        return Ok(TargetSet { name: entry.name.to_string(), problems: (entry.load)()?, recording });
    }
    if path.is_dir() {
        return folder(target, path);
    }
    if path.exists() {
        let problems = if target.ends_with(".jsonl") { jsonl(path)? } else { vec![read_instance(path)?.problem] };
        return Ok(TargetSet { name: stem(path), problems, recording: None });
    }
    if let Some((set, entry)) = target.split_once('/').and_then(|(s, _)| Some((s, sets::get(s)?))) {
        let found = (entry.load)()?.into_iter().find(|p| p.name() == target);
        let problem = found.ok_or_else(|| invalid(target, format!("the set {set:?} has no instance of that name")))?;
        return Ok(TargetSet { name: set.to_string(), problems: vec![problem], recording: None });
    }
    if let Some(found) = instance_of_folder(target)? {
        return Ok(found);
    }
    Err(invalid(
        target,
        format!(
            "neither a problem set ({}), nor one of their instances (`set/name`), nor a recording folder, \
             a folder of instance files, a .jsonl file, an instance file or one instance of these (`DIR/t0003`)",
            sets::names().join(", ")
        ),
    ))
}

/// One instance of a folder or `.jsonl` target by its name: `grasp/t0003` for the instance
/// `grasp/t0003` of the recording folder `grasp` (also `runs/grasp/t0003`, the folder given
/// by its path); `None` when `target` has no such prefix.
fn instance_of_folder(target: &str) -> Result<Option<TargetSet>, ProblemError> {
    let Some((prefix, last)) = target.rsplit_once('/') else {
        return Ok(None);
    };
    if prefix.is_empty() || last.is_empty() || !Path::new(prefix).exists() {
        return Ok(None);
    }
    let set = resolve_one(prefix)?;
    let wanted = format!("{}/{last}", set.name);
    let Some(problem) = set.problems.iter().find(|p| p.name() == target || p.name() == wanted) else {
        let first = set.problems.first().map(|p| p.name()).unwrap_or("");
        return Err(invalid(target, format!("{prefix:?} has no instance named {wanted:?} (its first is {first:?})")));
    };
    Ok(Some(TargetSet { name: set.name.clone(), problems: vec![problem.clone()], recording: None }))
}

/// Resolve every target of `args`, each argument split at commas (blanks around the
/// pieces ignored). Naming no target at all is an error.
pub fn resolve(args: &[String]) -> Result<Vec<TargetSet>, ProblemError> {
    let targets: Vec<&str> = args.iter().flat_map(|a| a.split(',')).map(str::trim).filter(|t| !t.is_empty()).collect();
    if targets.is_empty() {
        return Err(ProblemError::invalid("target", "no target named"));
    }
    targets.into_iter().map(resolve_one).collect()
}

/// Every instance of every target of `args`, in order.
pub fn load_targets(args: &[String]) -> Result<Vec<InternalForceProblem>, ProblemError> {
    load_targets_limited(args, None)
}

/// The first `limit` instances (all with `None`) of every target of `args`, in order.
pub fn load_targets_limited(args: &[String], limit: Option<usize>) -> Result<Vec<InternalForceProblem>, ProblemError> {
    Ok(resolve_limited(args, limit)?.into_iter().flat_map(|t| t.problems).collect())
}

/// [`resolve`], each target cut to its first `limit` instances (`None`: all).
pub fn resolve_limited(args: &[String], limit: Option<usize>) -> Result<Vec<TargetSet>, ProblemError> {
    let mut targets = resolve(args)?;
    if let Some(k) = limit {
        for t in &mut targets {
            t.problems.truncate(k);
        }
    }
    Ok(targets)
}
