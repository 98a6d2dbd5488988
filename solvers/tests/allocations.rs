//! The Newton solves allocate nothing: every heap allocation is counted
//! (`handforce_solvers::alloc_count`, installed as this test binary's global allocator)
//! around the timed part of a solve (`ForceSolver::run`) for the three variants,
//! cold and warm (from the previous instance's forces projected with the in-place
//! `warm_start_into`), on synthetic problems of several shapes (line contacts, many
//! tendons); and around `Newton::prepare` once the workspace fits the problem. The built-in
//! sets are `tests/allocations.rs`'s, through the bench.

use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
use handforce_problems::sets::SPHERE3;
use handforce_problems::{Deadline, ForceSolver, InternalForceProblem, RunLimits};
use handforce_solvers::alloc_count::{self, count, CountingAllocator};
use handforce_solvers::newton::{Armijo, Dogleg, FixedStep, Newton, StepRule};
use handforce_solvers::registry::Registered;
use nalgebra::DVector;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn sets() -> Vec<(&'static str, Vec<InternalForceProblem>)> {
    let synthetic = [(3, 1, 0, 6), (2, 2, 4, 5), (4, 1, 3, 9), (3, 2, 8, 12)]
        .iter()
        .enumerate()
        .flat_map(|(i, &(contacts, moments, tendons, free))| {
            (0..3u64).map(move |seed| {
                let shape = SyntheticShape { contacts, moments, tendons, free, norm_smoothing: 1e-3 };
                synthetic_problem(100 * i as u64 + seed, shape)
            })
        })
        .collect();
    vec![("synthetic", synthetic)]
}

/// Solve every instance of every set cold, then warm from the previous instance's forces,
/// counting allocations in the timed part.
fn allocation_free<R: StepRule>()
where
    Newton<R>: Registered,
{
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    assert!(alloc_count::installed(), "the counting allocator is this binary's allocator");
    let mut solver = Newton::<R>::default();
    for (set, problems) in sets() {
        let mut previous: Option<DVector<f64>> = None;
        for p in &problems {
            let name = format!("{} {set} {}", <Newton<R> as Registered>::NAME, p.name());
            // cold
            solver.prepare(p, None);
            let (cold, n) = count(|| solver.run(p, &limits));
            assert_eq!(n, 0, "{name} cold: {n} allocations in the timed solve ({cold:?})");
            // warm, from the previous instance's answer
            let mut y0 = DVector::zeros(p.dim());
            if let Some(f) = &previous {
                let (ok, n) = count(|| p.warm_start_into(f, &mut y0));
                assert_eq!(n, 0, "{name}: {n} allocations in warm_start_into");
                if !ok {
                    y0.fill(0.0);
                }
            }
            let (_, n) = count(|| solver.prepare(p, Some(&y0)));
            assert_eq!(n, 0, "{name}: {n} allocations preparing a fitting workspace");
            let (warm, n) = count(|| solver.run(p, &limits));
            assert_eq!(n, 0, "{name} warm: {n} allocations in the timed solve ({warm:?})");
            assert!(p.value(solver.y(), &mut p.workspace()).is_finite(), "{name}: {warm:?}");
            previous = Some(p.fbar(solver.y()));
        }
    }
    // the trait's solve is prepare + run (+ the allocated Solution): the same answer
    let p = &(SPHERE3.load)().unwrap()[0];
    solver.prepare(p, None);
    solver.run(p, &limits);
    let y = solver.y().clone();
    assert_eq!(solver.solve(p, None).y, y);
}

#[test]
fn newton_flow_allocates_nothing() {
    allocation_free::<FixedStep>();
}

#[test]
fn newton_ls_allocates_nothing() {
    allocation_free::<Armijo>();
}

#[test]
fn newton_tr_allocates_nothing() {
    allocation_free::<Dogleg>();
}

#[test]
fn the_counter_counts_this_thread() {
    let (v, n) = count(|| vec![0u8; 100]);
    assert_eq!((v.len(), n), (100, 1));
    let before = alloc_count::total_allocations();
    drop(std::hint::black_box(Box::new(1u64)));
    assert!(alloc_count::total_allocations() > before);
    // another thread's allocations are not this thread's
    let mine = std::thread::scope(|s| s.spawn(alloc_count::allocations).join().unwrap());
    let (_, n) = count(|| ());
    assert_eq!(n, 0);
    assert!(mine < alloc_count::allocations(), "a new thread starts from its own count");
}

/// The kept factor (`NewtonSettings::reuse_factor`) allocates nothing either: on each
/// synthetic problem a cold solve forms H, then a warm solve from a point near its answer
/// ends on the kept factor (no evaluation of H; checked, so that the count is not vacuous)
/// inside the counted part, the kept basis and its products included.
#[test]
fn the_kept_factor_allocates_nothing() {
    use handforce_solvers::newton::{LineSearchSettings, NewtonLineSearch, NewtonWorkspace, ReuseFactor};
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let settings = LineSearchSettings { reuse_factor: ReuseFactor::ChangeOfBasis, ..Default::default() };
    let mut kept = 0;
    for (_, problems) in sets() {
        for p in &problems {
            let mut ws = NewtonWorkspace::new(p);
            let mut y = DVector::zeros(p.dim());
            NewtonLineSearch::solve_in_place(&settings, &mut ws, p, &mut y, &limits);
            y.iter_mut().for_each(|v| *v *= 1.0 + 1e-7);
            let (info, n) = count(|| NewtonLineSearch::solve_in_place(&settings, &mut ws, p, &mut y, &limits));
            assert_eq!(n, 0, "{}: {n} allocations ({info:?})", p.name());
            kept += usize::from(info.evaluations == 0);
        }
    }
    assert!(kept >= 6, "only {kept} solves ended on the kept factor");
}
