//! The house rules of the solver interface: a solver is one file and one line (`bfgs` was
//! added that way and is everywhere a built-in solver is); one harness times and limits every
//! solve, so a time limit and an iteration budget hold for every solver alike.

mod common;

use handforce::bench::{run_set, BenchConfig};
use handforce::progress::Silent;
use handforce::report::{write_report, ReportInputs};
use handforce::sets;
use handforce_problems::{SolveLimits, Start, Status};
use handforce_solvers::registry::{Registry, PALETTE};

/// `bfgs` is `solvers/src/bfgs.rs` plus its line in the `builtin_solvers!` table: it is in the
/// `solvers` listing, the bench, and the report with a colour no other solver has.
#[test]
fn a_one_file_solver_is_everywhere() {
    let out = common::bin().arg("solvers").output().unwrap();
    assert!(out.status.success());
    let listing = String::from_utf8(out.stdout).unwrap();
    assert!(listing.lines().any(|l| l == "bfgs"), "{listing}");

    let registry = Registry::builtin();
    let problems: Vec<_> = sets::load("finger").unwrap().into_iter().take(4).collect();
    let config = BenchConfig { solvers: vec!["newton-ls".into(), "bfgs".into()], ..Default::default() };
    let records = run_set("finger", &problems, &config, &registry, &mut Silent).unwrap();
    let bfgs: Vec<_> = records.iter().filter(|r| r.solver == "bfgs").collect();
    assert_eq!(bfgs.len(), 4);
    for r in &bfgs {
        assert_eq!(r.status, Status::Optimal, "{}", r.instance);
        // a quasi-Newton decrement of 1e-12: V within 1e-8 of newton-ls's
        assert!(r.gap <= 1e-8, "{}: gap {}", r.instance, r.gap);
    }

    let dir = common::tmpdir("one-file-solver");
    let inputs = ReportInputs { records, solvers: registry.entries().to_vec(), ..Default::default() };
    let files = write_report(&dir, &inputs).unwrap();
    let index = std::fs::read_to_string(&files.index_html).unwrap();
    let k = registry.names().iter().position(|n| *n == "bfgs").unwrap();
    let [r, g, b] = PALETTE[k];
    assert!(index.contains(&format!("background:#{r:02x}{g:02x}{b:02x}")), "bfgs's colour in the tables");
    let colours: Vec<_> = PALETTE[..registry.names().len()].to_vec();
    assert_eq!(colours.iter().filter(|c| **c == [r, g, b]).count(), 1, "a colour of its own");
}

/// A time limit that has passed before the first iteration stops every solver with
/// `time_limit` (whatever it is: Newton checks the clock between iterations, Clarabel and
/// OSQP are handed the time left as their own limit).
#[test]
fn every_solver_stops_at_the_time_limit() {
    let registry = Registry::builtin();
    let p = &sets::load("finger").unwrap()[3];
    let limits = SolveLimits { time_limit: 1e-9, max_iterations: None };
    for name in registry.names() {
        let sol = registry.create(name).unwrap().solve_within(p, Start::Cold, &limits);
        assert_eq!(sol.status, Status::TimeLimit, "{name}: {sol:?}");
        // the answer is still judged: its objective is V at the returned y, or NaN
        assert!(sol.objective.is_finite() || sol.objective.is_nan(), "{name}");
    }
    assert!(SolveLimits::with_time_limit(0.0).is_err());
    assert!(SolveLimits::with_time_limit(f64::NAN).is_err());
    assert!(SolveLimits { max_iterations: Some(0), ..Default::default() }.validate().is_err());
}

/// An iteration budget of one stops every iterative solver after one iteration, and the
/// default limits let them converge on the same instance.
#[test]
fn an_iteration_budget_holds_for_every_solver() {
    let registry = Registry::builtin();
    let p = &sets::load("finger").unwrap()[3];
    let budget = SolveLimits { max_iterations: Some(1), ..Default::default() };
    for name in registry.names() {
        let mut solver = registry.create(name).unwrap();
        let full = solver.solve_within(p, Start::Cold, &SolveLimits::default());
        assert_eq!(full.status, Status::Optimal, "{name}: {full:?}");
        assert!(full.iterations > 1, "{name}: {} iterations", full.iterations);
        let one = solver.solve_within(p, Start::Cold, &budget);
        assert_eq!(one.status, Status::MaxIterations, "{name}: {one:?}");
        assert!(one.iterations <= 1 + one.passes.unwrap_or(1), "{name}: {} iterations", one.iterations);
    }
}

/// `--time-limit` and `--budget-iterations` reach the solves, and bad values are usage errors.
#[test]
fn the_limits_on_the_command_line() {
    let out = common::bin()
        .args(["solve", "finger/003", "--solver", "newton-ls", "--json", "--budget-iterations", "1"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let row: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(row["status"], "max_iterations");
    assert_eq!(row["iterations"], 1);
    for bad in ["0", "-1", "nan", "1e9"] {
        let out = common::bin().args(["solve", "finger/003", "--time-limit", bad]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "--time-limit {bad}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("time-limit"), "--time-limit {bad}");
    }
}

/// The throughput pass sizes each solver's runs (at least `THROUGHPUT_MIN_INSTANCES` or all,
/// at most all) and reports one row per thread count, each over the same instances.
#[test]
fn throughput_runs_are_sized_within_their_bounds() {
    let problems = sets::load("sphere3").unwrap();
    let registry = Registry::builtin();
    let solvers = ["newton-ls".to_string(), "bfgs".to_string()];
    let rows = handforce::bench::throughput("sphere3", &problems, &solvers, &[1, 2], 2, &registry).unwrap();
    assert_eq!(rows.len(), 4);
    let least = problems.len().min(handforce::bench::THROUGHPUT_MIN_INSTANCES);
    for pair in rows.chunks(2) {
        assert_eq!((pair[0].threads, pair[1].threads), (1, 2));
        assert_eq!(pair[0].solver, pair[1].solver);
        assert_eq!(pair[0].instances, pair[1].instances, "{}", pair[0].solver);
        assert!((least..=problems.len()).contains(&pair[0].instances), "{}: {}", pair[0].solver, pair[0].instances);
        assert!(pair.iter().all(|r| r.wall_seconds.is_finite() && r.wall_seconds > 0.0));
    }
}

/// The work after the answer (`ForceSolver::prepare_next`) is timed by the harness apart
/// from the solve: on warm paper-ellipse ticks newton-ls refreshes its kept factor after
/// some answers (`after_seconds > 0`, a column of the CSV too), a solver without such work
/// (newton-flow: no kept factor) reports 0 on every tick, and a newton-ls without the hook
/// (`common::Copy`, which forwards only prepare, run and y) returns the same V on every tick to the
/// tolerance, with every tick optimal in both.
#[test]
fn the_work_after_the_answer_is_timed_apart_and_moves_no_answer() {
    let mut problems = sets::load("paper-ellipse").unwrap();
    problems.truncate(120);
    let registry = Registry::builtin().with(common::COPY).unwrap();
    let solvers: Vec<String> = ["newton-ls", "newton-ls-copy", "newton-flow"].map(String::from).to_vec();
    let config = BenchConfig { solvers, repeat: 1, warm: true, predict: true, ..Default::default() };
    let records = run_set("paper-ellipse", &problems, &config, &registry, &mut Silent).unwrap();
    let of = |s: &str| records.iter().filter(|r| r.solver == s).collect::<Vec<_>>();
    let (ls, plain, flow) = (of("newton-ls"), of("newton-ls-copy"), of("newton-flow"));
    assert_eq!((ls.len(), plain.len(), flow.len()), (120, 120, 120));
    let after = ls.iter().filter(|r| r.after_seconds > 0.0).count();
    assert!(after > 0, "no refresh after an answer on 120 warm ticks");
    assert!(ls.iter().all(|r| r.after_seconds.is_finite() && r.after_seconds >= 0.0));
    assert!(plain.iter().chain(&flow).all(|r| r.after_seconds == 0.0));
    for (a, b) in ls.iter().zip(&plain) {
        assert_eq!(a.instance, b.instance);
        assert_eq!((a.status, b.status), (Status::Optimal, Status::Optimal), "{}", a.instance);
        let scale = a.objective.abs().max(1.0);
        assert!(
            (a.objective - b.objective).abs() <= 2e-10 * scale,
            "{}: {} vs {}",
            a.instance,
            a.objective,
            b.objective
        );
    }
    let csv = handforce::bench::records_csv(&records);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"after_seconds"), "{header:?}");
}
