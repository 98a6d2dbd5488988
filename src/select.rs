//! Resolving what the user named on the command line: built-in problem sets (one table,
//! [`crate::sets`]) or instance files.

use std::path::Path;

use handforce_problems::problem::instance::read_instance;
use handforce_problems::{InternalForceProblem, ProblemError};

use crate::sets;

/// Load every instance named by `targets`: each is a built-in set name, one instance of a
/// set by its full name (`finger/007`, `paper-ellipse/t0100`), or an instance file.
/// A name that is neither is an error naming the known sets.
pub fn load_targets(targets: &[String]) -> Result<Vec<InternalForceProblem>, ProblemError> {
    let mut out = Vec::new();
    for t in targets {
        let path = Path::new(t);
        if sets::names().contains(&t.as_str()) && !path.exists() {
            out.extend(sets::load(t)?);
        } else if path.is_file() {
            out.push(read_instance(path)?.problem);
        } else if let Some(set) = t.split_once('/').map(|(s, _)| s).filter(|s| sets::names().contains(s)) {
            let found = sets::load(set)?.into_iter().find(|p| p.name() == t.as_str());
            out.push(found.ok_or_else(|| {
                ProblemError::invalid("target", format!("the set {set:?} has no instance named {t:?}"))
            })?);
        } else {
            return Err(ProblemError::invalid(
                "target",
                format!(
                    "{t:?} is neither a problem set ({}), nor one of their instances (`set/name`), nor an instance file",
                    sets::names().join(", ")
                ),
            ));
        }
    }
    Ok(out)
}
