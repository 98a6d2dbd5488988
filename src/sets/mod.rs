//! The one table of built-in problem sets, used by every verb (`solve`, `export`, `bench`,
//! `report`): the sets that need no solver (`sphere3`, `finger`, from
//! [`handforce_problems::sets`]) and the set recorded with the registry's `newton-ls`
//! along the paper's trajectory ([`paper_ellipse`]).

pub mod paper_ellipse;

pub use handforce_problems::sets::SetEntry;
use handforce_problems::{InternalForceProblem, ProblemError};

/// Every built-in set, in listing order.
pub const SETS: &[SetEntry] =
    &[handforce_problems::sets::SPHERE3, handforce_problems::sets::FINGER, paper_ellipse::ENTRY];

/// The names of the built-in sets.
pub fn names() -> Vec<&'static str> {
    SETS.iter().map(|s| s.name).collect()
}

/// The entry of the set `name`.
pub fn get(name: &str) -> Option<&'static SetEntry> {
    SETS.iter().find(|s| s.name == name)
}

/// The instances of the set `name`, or [`ProblemError::Invalid`] naming the known sets.
pub fn load(name: &str) -> Result<Vec<InternalForceProblem>, ProblemError> {
    match get(name) {
        Some(s) => (s.load)(),
        None => {
            Err(ProblemError::invalid("set", format!("unknown problem set {name:?} (known: {})", names().join(", "))))
        }
    }
}
