//! The acceptance test of the core: on every instance of the built-in sets `sphere3` and
//! `finger`, the exact solvers agree with each other, the paper's flow reaches its
//! documented neighbourhood, statuses are honest, and the infeasible instances are certified.

use handforce_problems::{sets, InternalForceProblem, Solution, Status};
use handforce_solvers::newton::FlowSettings;
use handforce_solvers::registry;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn solve_all(p: &InternalForceProblem, names: &[&str]) -> Vec<Solution> {
    names.iter().map(|n| registry::create(n).unwrap().solve(p, None)).collect()
}

fn check_set(name: &str) {
    let problems = sets::load(name).unwrap();
    assert!(problems.len() >= 100, "{name}: {} instances", problems.len());
    let infeasible: Vec<&InternalForceProblem> = problems.iter().filter(|p| p.name().contains("infeasible")).collect();
    assert!(infeasible.len() >= 3, "{name}: needs infeasible instances named as such");
    let mut feasible_certified = 0;
    let mut nominal = 0;
    for p in &problems {
        let s = solve_all(p, &["newton-ls", "newton-tr", "clarabel-socp", "newton-flow", "clarabel-margin"]);
        let (ls, tr, socp, flow, margin) = (&s[0], &s[1], &s[2], &s[3], &s[4]);
        for sol in &s {
            if sol.status == Status::Optimal {
                assert_eq!(sol.max_violation, 0.0, "{} {} optimal with a violation", p.name(), sol.solver);
            }
            assert_eq!(sol.objective, p.assess(&sol.y).objective, "objective is V at y");
        }
        // Known limit (see the closing note of the core issue): on the grossly overloaded
        // `finger/infeasible-*` instances (V ~ 3e9) Clarabel stalls near 1e-6 relative; it must
        // then say so (`numerical_error`) rather than claim a converged answer.
        let socp_stalled = p.name().starts_with("finger/infeasible") && socp.status == Status::NumericalError;
        let exact: Vec<&Solution> = if socp_stalled { vec![ls, tr] } else { vec![ls, tr, socp] };
        for exact in exact.iter().copied() {
            assert!(
                matches!(exact.status, Status::Optimal | Status::Violated),
                "{} {}: {:?}",
                p.name(),
                exact.solver,
                exact.status
            );
        }
        let ynorm = ls.y.norm().max(1.0);
        if socp_stalled {
            assert!(rel(socp.objective, ls.objective) <= 1e-4, "{}: stalled socp far off", p.name());
        }
        for other in exact.iter().copied().skip(1) {
            assert!(
                rel(other.objective, ls.objective) <= 1e-7,
                "{} {}: V {} vs newton-ls {}",
                p.name(),
                other.solver,
                other.objective,
                ls.objective
            );
            assert!(
                (&other.y - &ls.y).norm() <= 1e-5 * ynorm,
                "{} {}: |y - y_ls| = {:e}",
                p.name(),
                other.solver,
                (&other.y - &ls.y).norm()
            );
        }
        let flow_tol = FlowSettings::default().tolerance;
        assert!(
            matches!(flow.status, Status::Optimal | Status::Violated),
            "{} newton-flow: {:?}",
            p.name(),
            flow.status
        );
        assert!(
            flow.objective - ls.objective <= 10.0 * flow_tol * ls.objective.abs().max(1.0),
            "{} newton-flow outside its neighbourhood: {} vs {}",
            p.name(),
            flow.objective,
            ls.objective
        );
        if p.name().contains("infeasible") {
            assert_eq!(margin.status, Status::Infeasible, "{}: clarabel-margin must certify", p.name());
            assert_eq!(ls.status, Status::Violated, "{}: V's minimiser violates a limit", p.name());
        } else {
            nominal += 1;
            if margin.min_margin > 0.0 && margin.status == Status::Optimal {
                feasible_certified += 1;
            }
            // the margin solver maximises the smallest margin: nobody beats it
            assert!(
                margin.min_margin >= ls.min_margin - 1e-6,
                "{}: margin {} < ls {}",
                p.name(),
                margin.min_margin,
                ls.min_margin
            );
        }
    }
    assert!(
        feasible_certified * 10 >= nominal * 9,
        "{name}: only {feasible_certified} of {nominal} nominal instances are feasible"
    );
}

#[test]
fn sphere3_solvers_agree() {
    check_set("sphere3");
}

#[test]
fn finger_solvers_agree() {
    check_set("finger");
}

#[test]
fn registry_knows_every_solver() {
    for n in ["newton-flow", "newton-ls", "newton-tr", "clarabel-socp", "clarabel-margin"] {
        assert!(registry::create(n).is_ok(), "{n}");
    }
    assert_eq!(registry::resolve("all").unwrap(), registry::names());
    assert!(registry::resolve("newton-ls,bogus").is_err());
}

/// Along the recorded trajectory (every 10th tick of `paper-ellipse`, 150 instances): the
/// max-margin SOCP answers every instance (`optimal` or `infeasible`, Clarabel stalls
/// `AlmostSolved` on many and the certificate must accept those), its margin bounds the
/// margin of newton-ls's answer from above, the two agree on which ticks are feasible, and
/// every one is.
#[test]
fn paper_ellipse_margin_bounds_the_barrier_answer_and_agrees_on_feasibility() {
    let all = sets::load("paper-ellipse").unwrap();
    let (mut feasible, mut infeasible) = (0, 0);
    for p in all.iter().step_by(10) {
        let s = solve_all(p, &["newton-ls", "clarabel-margin"]);
        let (ls, margin) = (&s[0], &s[1]);
        assert!(
            matches!(margin.status, Status::Optimal | Status::Infeasible),
            "{}: clarabel-margin {:?}",
            p.name(),
            margin.status
        );
        assert!(margin.min_margin >= ls.min_margin - 1e-6, "{}: {} < {}", p.name(), margin.min_margin, ls.min_margin);
        match margin.status {
            Status::Optimal => {
                feasible += 1;
                // a strictly feasible y exists: newton-ls finds one unless the margin is
                // below the barrier's kappa (there V's quadratic extension may win)
                if margin.min_margin > 2.0 * p.kappa() {
                    assert_eq!(ls.status, Status::Optimal, "{}: margin {}", p.name(), margin.min_margin);
                }
            }
            _ => {
                infeasible += 1;
                assert_ne!(ls.status, Status::Optimal, "{}: optimal on a certified-infeasible tick", p.name());
            }
        }
    }
    // the default run keeps a feasible distribution at every tick (issue 3); the certified
    // infeasible side of this test runs on the synthetic sets' infeasible instances
    assert_eq!((feasible, infeasible), (150, 0), "{feasible} feasible, {infeasible} infeasible");
}
