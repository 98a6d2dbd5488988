//! The paper's dynamic optimisation in the closed loop (issue 21): y integrated by eq. (32)
//! beside the plant (`record --forces flow --zeta Z`), and the loop on an iteration budget
//! (`record --iterations K`), each with V* measured beside the loop.

#![allow(non_snake_case)]

use handforce_problems::hand::Hand;
use handforce_problems::sim::{simulate_with_referee, SimulationOptions, YLaw, Zeta};
use handforce_solvers::newton::{LineSearchSettings, NewtonLineSearch};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;

mod common;
use common::{assert_usage_error, bin, stderr, tmpdir};

fn short(hand: &Hand, ticks: usize) -> SimulationOptions {
    let mut o = SimulationOptions::from_hand(hand);
    o.duration = ticks as f64 / o.rate_hz;
    o.keep_problems = true;
    o.check_reference = false;
    o
}

/// y(t_k+1) is y(t_k) after `substeps` explicit Euler steps of eq. (32) on tick k's problem,
/// `y <- y - h zeta H^-1 g` (H^-1 g by an LU solve here, not the code's Cholesky), carried to
/// tick k+1's basis as the least-squares fit of `E y = fbar - f_p` (normal equations here,
/// not the code's cached factor); y(0) is the minimiser of V_0 (zero gap).
#[test]
fn the_flow_s_y_obeys_eq_32_between_ticks() {
    let hand = Hand::paper().unwrap();
    let zeta = 400.0;
    let mut opts = short(&hand, 4);
    opts.y_law = YLaw::Flow(Zeta::new(zeta).unwrap());
    let mut referee = NewtonLineSearch::default();
    let mut unused = NewtonLineSearch::default();
    let rec = simulate_with_referee(&hand, &mut unused, Some(&mut referee), &opts, &mut |_, _| {}).unwrap();
    assert_eq!(rec.solver, "flow");
    assert_eq!(rec.referee.as_deref(), Some("newton-ls"));
    let h = 1.0 / (opts.rate_hz * opts.substeps as f64);
    let t0 = &rec.ticks[0];
    assert!(t0.gap().unwrap().abs() <= 1e-12 * t0.objective.abs().max(1.0), "y(0) is the minimiser");
    for k in 0..rec.ticks.len() - 1 {
        let p = &rec.problems[k];
        let e = p.dim();
        let mut y = rec.ticks[k].y.clone();
        let mut ws = p.workspace();
        let (mut g, mut H) = (DVector::zeros(e), DMatrix::zeros(e, e));
        for _ in 0..opts.substeps {
            p.value_grad_hess(&y, &mut ws, &mut g, &mut H);
            let d = H.clone().lu().solve(&g).unwrap();
            y -= h * zeta * d;
        }
        let next = &rec.problems[k + 1];
        let E = next.internal_basis();
        let rhs = E.transpose() * (p.fbar(&y) - next.particular());
        let expected = (E.transpose() * E).lu().solve(&rhs).unwrap();
        let got = &rec.ticks[k + 1].y;
        assert!((got - &expected).norm() <= 1e-8 * expected.norm(), "tick {}: {got} vs {expected}", k + 1);
        // the flow moved y between the ticks (it is not the warm start of a solve)
        assert!((got - &rec.ticks[k].y).norm() > 0.0);
        assert_eq!(rec.ticks[k].iterations, opts.substeps);
    }
}

#[test]
fn the_gap_is_v_minus_v_star_and_not_negative() {
    let hand = Hand::paper().unwrap();
    let mut opts = short(&hand, 30);
    opts.y_law = YLaw::Flow(Zeta::new(100.0).unwrap());
    let mut solver = NewtonLineSearch::default();
    let rec = simulate_with_referee(&hand, &mut solver, None, &opts, &mut |_, _| {}).unwrap();
    let mut positive = 0;
    for (k, t) in rec.ticks.iter().enumerate() {
        let v_star = t.optimal_objective.unwrap();
        // V of the applied y, evaluated again from the tick's problem
        let v = rec.problems[k].assess(&t.y).objective;
        assert_eq!(v, t.objective, "tick {k}");
        let gap = t.gap().unwrap();
        assert_eq!(gap, v - v_star);
        assert!(gap >= -1e-9 * v_star.abs().max(1.0), "tick {k}: gap {gap}");
        positive += usize::from(gap > 1e-9 * v_star.abs().max(1.0));
    }
    assert!(positive > 0, "the flow lags the moving minimiser somewhere");
    let s = rec.summary(&hand);
    let m = s.measured.expect("a run with a referee has the gap keys");
    assert_eq!(m.y_law, "flow");
    assert_eq!(m.zeta_per_s, Some(100.0));
    assert!(m.gap_max >= m.gap_median && m.gap_median >= -1e-9);
}

/// A budget no tick needs leaves the loop as the converged run's, to the bit.
#[test]
fn a_large_budget_reproduces_the_converged_run() {
    let hand = Hand::paper().unwrap();
    let opts = short(&hand, 25);
    let mut converged = NewtonLineSearch::default();
    let mut referee = NewtonLineSearch::default();
    let a = simulate_with_referee(&hand, &mut converged, Some(&mut referee), &opts, &mut |_, _| {}).unwrap();
    let mut budgeted = NewtonLineSearch::new(LineSearchSettings { max_iterations: 60, ..Default::default() }).unwrap();
    let mut referee = NewtonLineSearch::default();
    let b = simulate_with_referee(&hand, &mut budgeted, Some(&mut referee), &opts, &mut |_, _| {}).unwrap();
    let mut one = NewtonLineSearch::new(LineSearchSettings { max_iterations: 1, ..Default::default() }).unwrap();
    let mut referee = NewtonLineSearch::default();
    let c = simulate_with_referee(&hand, &mut one, Some(&mut referee), &opts, &mut |_, _| {}).unwrap();
    for k in 0..a.ticks.len() {
        assert_eq!(a.ticks[k].tensions, b.ticks[k].tensions, "tick {k}");
        assert_eq!(a.ticks[k].state.poses, b.ticks[k].state.poses, "tick {k}");
        assert!(c.ticks[k].iterations <= 1 || k == 0, "tick {k}");
    }
    // (newton-ls's full-step stop often certifies a warm tick after one iteration, so the
    // one-iteration run may well equal the converged one: only its budget is checked)
}

fn record(args: &[&str], out: &std::path::Path) -> std::process::Output {
    bin().arg("record").args(args).arg("--out").arg(out).output().unwrap()
}

#[test]
fn bad_zeta_and_budget_are_errors_naming_the_field() {
    let dir = tmpdir("dynamic-bad");
    let out = dir.join("run");
    for zeta in ["0", "-3", "nan", "inf"] {
        assert_usage_error(&record(&["--forces", "flow", "--zeta", zeta], &out), &["zeta"]);
    }
    assert_usage_error(&record(&["--forces", "flow"], &out), &["zeta", "required"]);
    assert_usage_error(&record(&["--zeta", "100"], &out), &["zeta", "--forces flow"]);
    assert_usage_error(&record(&["--iterations", "0"], &out), &["iterations"]);
    assert_usage_error(&record(&["--iterations", "2", "--solver", "clarabel-socp"], &out), &["iterations", "Newton"]);
    assert_usage_error(&record(&["--forces", "flow", "--zeta", "10", "--iterations", "2"], &out), &["iterations"]);
    assert!(!out.join("summary.json").exists());
}

#[test]
fn record_flow_writes_the_gap_keys_and_the_default_run_does_not() {
    let dir = tmpdir("dynamic-keys");
    let o = record(&["--duration", "0.02", "--forces", "flow", "--zeta", "200"], &dir.join("flow"));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = record(&["--duration", "0.02"], &dir.join("plain"));
    assert!(o.status.success(), "{}", stderr(&o));
    let lines = |run: &str| -> Vec<Value> {
        let text = std::fs::read_to_string(dir.join(run).join("states.jsonl")).unwrap();
        text.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
    };
    let keys = ["y", "objective_optimal", "gap", "tendon_margin_n", "within_limits"];
    for t in lines("flow") {
        for key in keys {
            assert!(!t[key].is_null(), "flow tick has no {key}");
        }
        let gap = t["gap"].as_f64().unwrap();
        let (v, v_star) = (t["objective"].as_f64().unwrap(), t["objective_optimal"].as_f64().unwrap());
        assert_eq!(gap, v - v_star);
        assert_eq!(t["within_limits"].as_bool().unwrap(), t["max_violation"].as_f64().unwrap() == 0.0);
    }
    for t in lines("plain") {
        for key in keys {
            assert!(t.get(key).is_none(), "the default run has no {key}");
        }
    }
    let summary = |run: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(run).join("summary.json")).unwrap()).unwrap()
    };
    let s = summary("flow");
    assert_eq!(s["y_law"], "flow");
    assert_eq!(s["zeta_per_s"], 200.0);
    assert_eq!(s["referee"], "newton-ls");
    assert_eq!(s["solver"], "flow");
    for key in ["gap_median", "gap_max", "gap_settled", "within_limits_ticks", "min_margin_n", "min_tendon_margin_n"] {
        assert!(s[key].is_number(), "summary has no {key}");
    }
    assert!(summary("plain").get("gap_median").is_none());
}
