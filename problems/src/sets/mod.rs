//! Built-in problem sets that need no solver to generate (`sphere3`, `finger`), each with
//! its [`SetEntry`]. The one table of every built-in set, including those recorded with a
//! solver (`paper-ellipse`), is `handforce::sets`.

use crate::error::ProblemError;
use crate::problem::InternalForceProblem;

pub mod finger;
pub mod sphere3;

/// A built-in set: its name, a one-line description and how to build its instances.
#[derive(Debug, Clone, Copy)]
pub struct SetEntry {
    /// Name used on the command line; instances are named `<name>/...`.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Build the instances (deterministic: the same bytes on every call).
    pub load: fn() -> Result<Vec<InternalForceProblem>, ProblemError>,
}

/// `sphere3`.
pub const SPHERE3: SetEntry = SetEntry {
    name: "sphere3",
    description: "a sphere held by three soft-finger contacts, seeded random loads",
    load: sphere3::instances,
};

/// `finger`.
pub const FINGER: SetEntry = SetEntry {
    name: "finger",
    description: "one three-phalanx, eight-tendon finger with rolling joints pressing on a fixed surface",
    load: finger::instances,
};
