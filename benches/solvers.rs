//! `cargo bench`: every registered solver on every built-in problem set (`sphere3`,
//! `finger`, a sample of `paper-ellipse`), cold and warm.
//!
//! One criterion group per (set, mode), one `BenchmarkId` per solver, throughput in
//! instances: an iteration solves every instance of the set once. Solver construction is
//! kept out of the timing (`iter_batched` builds fresh solvers per batch); for `warm`, each
//! solve starts from the same solver's forces on the previous instance of the set, projected
//! on this instance's basis (`InternalForceProblem::warm_start_from`), as a controller does
//! from one tick to the next.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use handforce::sets;
use handforce_problems::{ForceSolver, InternalForceProblem, SolveLimits, Start};
use handforce_solvers::registry::Registry;

/// At most this many instances per set, so that one iteration stays short on 2 cores.
const SAMPLE: usize = 40;

/// The instances benchmarked: the first [`SAMPLE`] of a set, but for the trajectory set
/// `paper-ellipse` [`SAMPLE`] consecutive ticks from the middle of the motion (the hand is
/// moving there; consecutive, so that a warm start comes from the previous tick).
fn sample(set: &str, all: Vec<InternalForceProblem>) -> Vec<InternalForceProblem> {
    let start = if set == sets::paper_ellipse::NAME { all.len().saturating_sub(SAMPLE) / 2 } else { 0 };
    all.into_iter().skip(start).take(SAMPLE).collect()
}

fn run(solver: &mut dyn ForceSolver, problems: &[InternalForceProblem], warm: bool) -> f64 {
    let mut previous: Option<nalgebra::DVector<f64>> = None;
    let mut total = 0.0;
    for p in problems {
        let start = if warm { previous.as_ref().map_or(Start::Cold, Start::Forces) } else { Start::Cold };
        let s = solver.solve_within(p, start, &SolveLimits::default());
        total += s.objective;
        previous = Some(s.fbar);
    }
    total
}

fn bench_sets(c: &mut Criterion) {
    let registry = Registry::builtin();
    for set in sets::names() {
        let Ok(all) = sets::load(set) else { continue };
        let problems = sample(set, all);
        for (mode, warm) in [("cold", false), ("warm", true)] {
            let mut group = c.benchmark_group(format!("{set}/{mode}"));
            group.throughput(Throughput::Elements(problems.len() as u64));
            group.sample_size(10);
            for name in registry.names() {
                group.bench_with_input(BenchmarkId::new(name, set), &problems, |b, problems| {
                    b.iter_batched(
                        || registry.create(name).expect("registered"),
                        |mut solver| black_box(run(solver.as_mut(), problems, warm)),
                        BatchSize::PerIteration,
                    )
                });
            }
            group.finish();
        }
    }
}

criterion_group!(benches, bench_sets);
criterion_main!(benches);
