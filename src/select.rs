//! Resolving what the user named on the command line: built-in problem sets (one registry,
//! `handforce_problems::sets`) or instance files.

use std::path::Path;

use handforce_problems::instance::read_instance;
use handforce_problems::{sets, InternalForceProblem, ProblemError};

/// Load every instance named by `targets`: each is a built-in set name or an instance file.
/// A name that is neither is an error naming the known sets.
pub fn load_targets(targets: &[String]) -> Result<Vec<InternalForceProblem>, ProblemError> {
    let mut out = Vec::new();
    for t in targets {
        let path = Path::new(t);
        if sets::names().contains(&t.as_str()) && !path.exists() {
            out.extend(sets::load(t)?);
        } else if path.is_file() {
            out.push(read_instance(path)?.problem);
        } else {
            return Err(ProblemError::invalid(
                "target",
                format!("{t:?} is neither a problem set ({}) nor an instance file", sets::names().join(", ")),
            ));
        }
    }
    Ok(out)
}

/// File name of an instance in an export folder: its name with `/` replaced by `_`.
pub fn file_stem(instance_name: &str) -> String {
    instance_name.replace('/', "_")
}
