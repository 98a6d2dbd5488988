//! Built-in problem sets, looked up by name (one registry for `solve`, `export`, `bench`
//! and `report`).

use crate::error::ProblemError;
use crate::problem::InternalForceProblem;

pub mod finger;
pub mod paper_ellipse;
pub mod sphere3;

/// A built-in set: its name and a one-line description.
#[derive(Debug, Clone, Copy)]
pub struct SetInfo {
    /// Name used on the command line.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// Every built-in set, in listing order.
pub const SETS: &[SetInfo] = &[
    SetInfo { name: "sphere3", description: "a sphere held by three soft-finger contacts, seeded random loads" },
    SetInfo {
        name: "finger",
        description: "one three-phalanx, eight-tendon finger with rolling joints pressing on a fixed surface",
    },
    SetInfo {
        name: "paper-ellipse",
        description: "every control tick of the paper's hand moving the sphere round the ellipse (3 s, 500 Hz)",
    },
];

/// The names of the built-in sets.
pub fn names() -> Vec<&'static str> {
    SETS.iter().map(|s| s.name).collect()
}

/// The instances of the set `name`, or [`ProblemError::Invalid`] naming the known sets.
pub fn load(name: &str) -> Result<Vec<InternalForceProblem>, ProblemError> {
    match name {
        "sphere3" => sphere3::instances(),
        "finger" => finger::instances(),
        paper_ellipse::NAME => paper_ellipse::instances(),
        _ => Err(ProblemError::invalid("set", format!("unknown problem set {name:?} (known: {})", names().join(", ")))),
    }
}
