//! Every solver on a per-tick budget along the trajectory (issue 21, real-time iteration):
//! each tick starts from what the same solver returned at the previous one and stops at the
//! budget; its answer is judged against V* of a converged newton-ls.

use handforce::budget::{budget_data, Budget, Ticks};
use handforce::progress::Silent;
use handforce::sets;
use handforce_problems::SolveLimits;
use handforce_solvers::registry::Registry;

fn ticks(n: usize) -> (Vec<handforce_problems::InternalForceProblem>, Vec<f64>) {
    let problems: Vec<_> = sets::load("paper-ellipse").unwrap().into_iter().take(n).collect();
    // the default run ticks at 500 Hz
    let time_s = (0..problems.len()).map(|k| k as f64 * 2e-3).collect();
    (problems, time_s)
}

#[test]
fn budgets_bound_iterations_and_converged_runs_meet_v_star() {
    let (problems, time_s) = ticks(20);
    let solvers: Vec<String> = ["newton-ls", "newton-tr", "clarabel-socp", "bfgs"].map(String::from).to_vec();
    let budgets = [Budget::Converged, Budget::Iterations(1), Budget::Iterations(3)];
    let registry = Registry::builtin();
    let ticks = Ticks { set: "paper-ellipse", problems: &problems, time_s: &time_s };
    let d = budget_data(ticks, &solvers, &budgets, &SolveLimits::default(), &registry, &mut Silent).unwrap();
    // the runs start from the referee's converged first tick and cover the ticks after it
    assert_eq!(d.time_s, time_s[1..]);
    assert_eq!(d.budgets.len(), 3);
    let labels: Vec<&str> = d.budgets.iter().map(|b| b.label.as_str()).collect();
    assert_eq!(labels, ["converged", "1 iteration", "3 iterations"]);
    for b in &d.budgets {
        assert_eq!(b.series.len(), solvers.len());
        for s in &b.series {
            assert_eq!(s.gap.len(), 19, "{} {}", b.label, s.solver);
            assert_eq!(s.iterations.len(), 19);
        }
    }
    let series = |b: usize, name: &str| d.budgets[b].series.iter().find(|s| s.solver == name).unwrap();
    // converged: the exact solvers meet V* (newton-ls is the referee: its own gap is 0 up to
    // the warm start's different path), every tick within every limit
    for name in ["newton-ls", "newton-tr", "clarabel-socp"] {
        let s = series(0, name);
        assert!(s.gap.iter().all(|g| g.abs() <= 1e-8), "{name}: {:?}", s.gap);
        assert!(s.violation_n.iter().all(|v| *v == 0.0), "{name}");
    }
    // a budget of K stops every solver after at most K iterations (Clarabel counts its
    // iterations over passes: at most K per pass)
    for (b, k) in [(1, 1), (2, 3)] {
        for name in ["newton-ls", "newton-tr", "bfgs"] {
            let s = series(b, name);
            assert!(s.iterations.iter().all(|&i| i <= k), "{name} at {k}: {:?}", s.iterations);
        }
    }
    // from the previous tick's answer, newton-ls's real-time iteration tracks V* closely
    // (consecutive ticks differ little); with three iterations it is closer than with one
    let median = |v: &[f64]| handforce_problems::stats::median(v);
    let one = series(1, "newton-ls");
    let three = series(2, "newton-ls");
    assert!(one.gap.iter().all(|g| g.is_finite() && *g >= -1e-12), "{:?}", one.gap);
    assert!(median(&three.gap) <= median(&one.gap), "{:?} vs {:?}", three.gap, one.gap);
    assert!(median(&one.gap) < 1e-3, "{:?}", one.gap);
    // started at the optimum, one Newton step per tick keeps every limit on every tick
    assert!(one.violation_n.iter().all(|v| *v == 0.0), "{:?}", one.violation_n);
}

#[test]
fn mismatched_times_are_an_error() {
    let (problems, _) = ticks(3);
    let registry = Registry::builtin();
    let ticks = Ticks { set: "paper-ellipse", problems: &problems, time_s: &[0.0, 1.0] };
    let err = budget_data(
        ticks,
        &["newton-ls".into()],
        &[Budget::Converged],
        &SolveLimits::default(),
        &registry,
        &mut Silent,
    )
    .unwrap_err();
    assert!(err.to_string().contains("time_s"), "{err}");
}
