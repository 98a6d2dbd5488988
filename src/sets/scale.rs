//! `scale-f2`, `scale-f3`, `scale-f4`, `scale-f6`, `scale-f8`, `scale-f10`: the same task on
//! hands of n fingers, so that the report can show how every solver's cost grows with the
//! problem (e and the number of barrier terms grow linearly in n).
//!
//! Set `scale-f<n>` is the internal-force problem of every control tick of a short closed-loop
//! run ([`handforce_problems::sim`]) of the generated hand of n fingers of 3 phalanges
//! ([`handforce_problems::hand::generate`]: the paper's joint and tendon pattern, the paper
//! file's control gains, the ball grown for n >= 8 so that the pads fit): the first
//! [`DURATION_S`] of the paper's ellipse (5 x 3 mm in 3 s), at 500 Hz, [`TICKS`] instances
//! named `scale-f<n>/t0000`, .... As for `paper-ellipse`, the run uses the registry's
//! `newton-ls` warm-started from tick to tick, is deterministic (the same bytes on every run),
//! and is done once per process and per set, the first time the set is loaded: loading one
//! scale set runs only its own hand. Every tick of every set is `optimal` (every limit holds
//! with margin; `tests/scale.rs` checks `scale-f2`, the report's bench checks the others).
//! The reference check of `record` is not run (it would double the time).
//!
//! | set | e | barrier terms | smallest margin, newton-ls cold |
//! |---|---|---|---|
//! | `scale-f2` | 8 | 56 | 0.91 N |
//! | `scale-f3` | 15 | 84 | 0.91 N |
//! | `scale-f4` | 22 | 112 | 0.90 N |
//! | `scale-f6` | 36 | 168 | 0.90 N |
//! | `scale-f8` | 50 | 224 | 0.90 N |
//! | `scale-f10` | 64 | 280 | 0.92 N |
//!
//! (The README gives the recording times.)
//!
//! (e = 7n - 6: 25 components of fbar per finger, 6 per body.)

use std::sync::OnceLock;

use handforce_problems::hand::generate::generate_toml;
use handforce_problems::hand::Hand;
use handforce_problems::sets::SetEntry;
use handforce_problems::sim::{Recording, SimulationOptions};
use handforce_problems::{InternalForceProblem, ProblemError};

/// The finger counts of the sets, smallest first.
pub const FINGERS: [usize; 6] = [2, 3, 4, 6, 8, 10];

/// Phalanges per finger (the paper's).
pub const PHALANGES: usize = 3;

/// Simulated seconds of each run.
pub const DURATION_S: f64 = 0.2;

/// Instances per set: [`DURATION_S`] at the hand file's 500 Hz.
pub const TICKS: usize = 100;

/// The entries of the six sets in [`crate::sets::SETS`].
pub const ENTRIES: [SetEntry; 6] = [
    entry::<0>("scale-f2", "2 generated 3-phalanx fingers (8 tendons each) on the ball, 0.2 s of the ellipse"),
    entry::<1>("scale-f3", "3 generated 3-phalanx fingers (the paper's hand) on the ball, 0.2 s of the ellipse"),
    entry::<2>("scale-f4", "4 generated 3-phalanx fingers on the ball, 0.2 s of the ellipse"),
    entry::<3>("scale-f6", "6 generated 3-phalanx fingers on the ball, 0.2 s of the ellipse"),
    entry::<4>("scale-f8", "8 generated 3-phalanx fingers on a 26.2 mm ball, 0.2 s of the ellipse"),
    entry::<5>("scale-f10", "10 generated 3-phalanx fingers on a 32.4 mm ball, 0.2 s of the ellipse"),
];

const fn entry<const K: usize>(name: &'static str, description: &'static str) -> SetEntry {
    SetEntry { name, description, load: instances::<K> }
}

/// Whether `name` is one of the scale sets.
pub fn is_scale_set(name: &str) -> bool {
    ENTRIES.iter().any(|e| e.name == name)
}

static RUNS: [OnceLock<Result<(Hand, Recording), String>>; 6] = [const { OnceLock::new() }; 6];

/// The hand of `scale-f<n>` (n in [`FINGERS`]): the generated hand file read back.
pub fn hand(fingers: usize) -> Result<Hand, ProblemError> {
    Hand::generated(fingers, PHALANGES)
}

/// The run behind the `k`-th set of [`ENTRIES`] (hand and recording with every tick's
/// problem), computed on first use and cached for the process.
///
/// ```no_run
/// let (hand, rec) = handforce::sets::scale::recording(0).unwrap();
/// assert_eq!(hand.fingers.len(), 2);
/// assert_eq!(rec.problems.len(), handforce::sets::scale::TICKS);
/// ```
pub fn recording(k: usize) -> Result<&'static (Hand, Recording), ProblemError> {
    let (Some(&n), Some(cell)) = (FINGERS.get(k), RUNS.get(k)) else {
        return Err(ProblemError::invalid("set", format!("no scale set number {k} (0..{})", FINGERS.len())));
    };
    cell.get_or_init(|| {
        let run = || -> Result<(Hand, Recording), ProblemError> {
            let hand = hand(n)?;
            let options = options(&hand);
            super::record_run(hand, options)
        };
        run().map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| ProblemError::invalid(ENTRIES[k].name, format!("the closed-loop run failed: {e}")))
}

/// The options of the run of `hand`: the hand file's, for [`DURATION_S`], without the
/// reference check.
fn options(hand: &Hand) -> SimulationOptions {
    let mut options = SimulationOptions::from_hand(hand);
    options.duration = DURATION_S;
    options.check_reference = false;
    options
}

/// The instances of the `K`-th set of [`ENTRIES`], one per tick: from the cache of recorded
/// sets when it holds this run ([`super::cache`]), else from [`recording`].
pub fn instances<const K: usize>() -> Result<Vec<InternalForceProblem>, ProblemError> {
    let n = FINGERS[K];
    let text = generate_toml(n, PHALANGES).map_err(ProblemError::from)?;
    let options = format!("{:?}", options(&hand(n)?));
    super::cache::cached(ENTRIES[K].name, &[&text, &options, &super::solver_identity()], || {
        super::tick_instances(ENTRIES[K].name, &recording(K)?.1)
    })
}
