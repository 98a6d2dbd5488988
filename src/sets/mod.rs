//! The one table of built-in problem sets, used by every verb (`solve`, `export`, `bench`,
//! `report`): the sets that need no solver (`sphere3`, `finger`, from
//! [`handforce_problems::sets`]) and the set recorded with the registry's `newton-ls`
//! along the paper's trajectory ([`paper_ellipse`]) and along the first 0.2 s of it by
//! generated hands of 2 to 10 fingers ([`scale`]: `scale-f2` ... `scale-f10`). A set recorded
//! with a solver is simulated the first time it is loaded, once per process, unless the cache
//! of recorded sets ([`cache`]) holds its instances.

pub mod cache;
pub mod paper_ellipse;
pub mod scale;

use handforce_problems::hand::Hand;
pub use handforce_problems::sets::SetEntry;
use handforce_problems::sim::{simulate, Recording, SimulationOptions};
use handforce_problems::{InternalForceProblem, ProblemData, ProblemError};
use handforce_solvers::registry::Registry;

/// Every built-in set, in listing order.
pub const SETS: &[SetEntry] = &[
    handforce_problems::sets::SPHERE3,
    handforce_problems::sets::FINGER,
    paper_ellipse::ENTRY,
    scale::ENTRIES[0],
    scale::ENTRIES[1],
    scale::ENTRIES[2],
    scale::ENTRIES[3],
    scale::ENTRIES[4],
    scale::ENTRIES[5],
];

/// The names of the built-in sets.
pub fn names() -> Vec<&'static str> {
    SETS.iter().map(|s| s.name).collect()
}

/// The entry of the set `name`.
pub fn get(name: &str) -> Option<&'static SetEntry> {
    SETS.iter().find(|s| s.name == name)
}

/// Why the instances of a set could not be had.
#[derive(Debug, thiserror::Error)]
pub enum SetError {
    /// No built-in set has that name (the message lists the known ones).
    #[error("field `set`: unknown problem set {name:?} (known: {})", names().join(", "))]
    Unknown {
        /// The name asked for.
        name: String,
    },
    /// The set is known but building (or recording) its instances failed.
    #[error(transparent)]
    Problem(#[from] ProblemError),
}

/// The instances of the set `name`, or [`SetError::Unknown`] naming the known sets.
pub fn load(name: &str) -> Result<Vec<InternalForceProblem>, SetError> {
    let entry = get(name).ok_or_else(|| SetError::Unknown { name: name.to_string() })?;
    Ok((entry.load)()?)
}

/// The closed-loop run behind a recorded set: `hand` under `options` (every tick's problem
/// kept) with the registry's [`paper_ellipse::SOLVER`], warm-started from tick to tick.
fn record_run(hand: Hand, mut options: SimulationOptions) -> Result<(Hand, Recording), ProblemError> {
    options.keep_problems = true;
    let mut solver = Registry::builtin()
        .create(paper_ellipse::SOLVER)
        .map_err(|e| ProblemError::invalid("solver", e.to_string()))?;
    let rec = simulate(&hand, solver.as_mut(), &options, &mut |_, _| {})?;
    Ok((hand, rec))
}

/// The recording solver's name and settings, for the cache key of a recorded set.
fn solver_identity() -> String {
    let settings = Registry::builtin().get(paper_ellipse::SOLVER).map(|e| (e.settings)()).unwrap_or_default();
    format!("{} {settings:?}", paper_ellipse::SOLVER)
}

/// The instances of a recorded set `name`, one per tick of `rec`, named `<name>/t0000`, ...
fn tick_instances(name: &str, rec: &Recording) -> Result<Vec<InternalForceProblem>, ProblemError> {
    rec.problems
        .iter()
        .enumerate()
        .map(|(k, p)| InternalForceProblem::new(ProblemData { name: format!("{name}/t{k:04}"), ..p.data().clone() }))
        .collect()
}
