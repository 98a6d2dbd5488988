//! `paper-ellipse`: the internal-force problem of every control tick of the default closed
//! loop run of section VI (the paper's hand, [`Hand::paper`], holding the sphere while its
//! barycenter runs once round the reference ellipse in 3 s; [`handforce_problems::sim`]).
//!
//! Tick k is the instance `paper-ellipse/t<kkkk>` (k = 0..1499 at 500 Hz): the problem the
//! controller solved at that tick, `fbar = G_K^R F^B + E y` with F^B from eq. (34) at the
//! *simulated* state. The run uses the registry's own `newton-ls` (the solver users
//! benchmark, with its default settings), warm-started from the prediction of the previous
//! ticks' answers (quadratic from tick 3, the secant at tick 2, the previous answer alone at
//! tick 1), its basis E aligned with the previous tick's: it is the run
//! of `handforce record` with its defaults. Everything is deterministic (sequential floating
//! point, no randomness): the instances are the same bytes on every run, and on every
//! machine with IEEE 754 doubles and the same fused multiply-add support (the Hessian's
//! kernel, `handforce_problems::problem::kernels::syrk_lower`, uses FMA where the CPU has it,
//! which moves the last bits of the recorded forces).
//!
//! The run (the README gives its time) is done once per process ([`recording`]),
//! and the command line keeps its instances in the cache of recorded sets between processes
//! ([`super::cache`]). What the run shows (tracking, tensions, margins, lost contacts) is in its
//! [`handforce_problems::sim::RunSummary`]. With the paper's hand file every tick has a strictly
//! feasible point (smallest margin about 0.47 N); a run of another hand file may leave the
//! feasible set, and such ticks would be kept as they are.

use std::sync::OnceLock;

use handforce_problems::hand::{Hand, PAPER_TOML};
use handforce_problems::sets::SetEntry;
use handforce_problems::sim::{Recording, SimulationOptions};
use handforce_problems::{InternalForceProblem, ProblemError};

/// The set's name.
pub const NAME: &str = "paper-ellipse";

/// The solver of the recorded run.
pub const SOLVER: &str = "newton-ls";

/// The set's entry in [`crate::sets::SETS`].
pub const ENTRY: SetEntry = SetEntry {
    name: NAME,
    description: "every control tick of the paper's hand moving the sphere round the ellipse (3 s, 500 Hz)",
    load: instances,
};

static RUN: OnceLock<Result<(Hand, Recording), String>> = OnceLock::new();

/// The default run (hand and recording with every tick's problem), computed on first use
/// and cached for the process.
///
/// ```
/// let (hand, rec) = handforce::sets::paper_ellipse::recording().unwrap();
/// assert_eq!(rec.ticks.len(), rec.problems.len());
/// assert_eq!(hand.name, "paper");
/// ```
pub fn recording() -> Result<&'static (Hand, Recording), ProblemError> {
    RUN.get_or_init(|| {
        let run = || -> Result<(Hand, Recording), ProblemError> {
            let (hand, options) = setup()?;
            super::record_run(hand, options)
        };
        run().map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| ProblemError::invalid(NAME, format!("the default closed-loop run failed: {e}")))
}

/// The hand and the options of the run.
fn setup() -> Result<(Hand, SimulationOptions), ProblemError> {
    let hand = Hand::paper()?;
    let options = SimulationOptions::from_hand(&hand);
    Ok((hand, options))
}

/// The instances, one per tick, named `paper-ellipse/t0000`, ...: from the cache of
/// recorded sets when it holds this run ([`super::cache`]), else from [`recording`].
pub fn instances() -> Result<Vec<InternalForceProblem>, ProblemError> {
    let options = format!("{:?}", setup()?.1);
    super::cache::cached(NAME, &[PAPER_TOML, &options, &super::solver_identity()], || {
        super::tick_instances(NAME, &recording()?.1)
    })
}
