//! The bench path counts heap allocations inside every Newton solve's timed parts (the run
//! and the work after the answer: `allocations` in bench rows), and there are none: the three Newton variants, cold and
//! warm, on every built-in set (the first 40 instances of each, 120 of paper-ellipse; of the scale sets, whose
//! recordings and e = 64 solves are slow, the smallest and the largest, 3 ticks each), through the same
//! `run_set` that `handforce bench` runs. This binary installs the counting allocator, as
//! the `handforce` binary does.

use handforce::bench::{run_set, BenchConfig};
use handforce::progress::Silent;
use handforce::sets;
use handforce_solvers::alloc_count::{self, CountingAllocator};
use handforce_solvers::registry::Registry;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn newton_solves_allocate_nothing_in_the_bench_on_every_builtin_set() {
    assert!(alloc_count::installed());
    let registry = Registry::builtin();
    let newton = ["newton-flow", "newton-ls", "newton-tr"];
    let solvers: Vec<String> = newton.iter().map(|s| s.to_string()).chain(["clarabel-margin".to_string()]).collect();
    let skipped = ["scale-f3", "scale-f4", "scale-f6", "scale-f8"];
    for name in sets::names().into_iter().filter(|n| !skipped.contains(n)) {
        let mut problems = sets::load(name).unwrap();
        // (paper-ellipse's first refresh after an answer comes after its 40th tick)
        let count = match name {
            _ if sets::scale::is_scale_set(name) => 3,
            "paper-ellipse" => 120,
            _ => 40,
        };
        problems.truncate(count);
        for warm in [false, true] {
            // warm along the motion as the main job runs it: from the predictor
            let config = BenchConfig { solvers: solvers.clone(), repeat: 2, warm, predict: warm, ..Default::default() };
            let records = run_set(name, &problems, &config, &registry, &mut Silent).unwrap();
            assert_eq!(records.len(), problems.len() * solvers.len());
            if warm && name == "paper-ellipse" {
                // the work after the answer is in the count too: it ran
                assert!(records.iter().any(|r| r.solver == "newton-ls" && r.after_seconds > 0.0), "no refresh");
            }
            for r in &records {
                if newton.contains(&r.solver.as_str()) {
                    assert_eq!(r.allocations, Some(0), "{name} warm={warm} {} {}", r.solver, r.instance);
                } else {
                    // a solver that does not count says so, rather than claiming 0
                    assert_eq!(r.allocations, None, "{}", r.solver);
                }
            }
        }
    }
}
