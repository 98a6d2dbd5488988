//! The kept factor (`NewtonSettings::reuse_factor`) and the predictor along the paper's
//! motion, timed as a controller runs them: `cargo run --release --example kept_factor`.
//!
//! One newton-ls workspace goes through all 1500 `paper-ellipse` ticks, each started from
//! the predictor of its own previous answers, projected: the secant `2 f[k-1] - f[k-2]` or
//! the quadratic `3 f[k-1] - 3 f[k-2] + f[k-3]` (the harness's `Start::Predicted`). Every
//! tick is timed from the same workspace state (a copy taken before its repeats, restored
//! after each), best of 7, the solve alone (the projection is outside the clock), so that a
//! repeat does not see the factor its own earlier repeat left; the work after the answer
//! that forms a stale kept factor again (`NewtonLineSearch::refresh_in_place`, what the
//! harness times as `after_seconds`) is timed on its own, best of the same 7, and is in the
//! total. Three modes ([`ReuseFactor`]) on two kinds of bases:
//! - the recorded bases, aligned along the motion by the recorder
//!   (`Distribution::align_basis`: continuous, as a controller would keep them), and
//! - the same bases with one column's sign flipped on every other tick (same span, same V and
//!   forces): what a basis computed afresh each tick looks like to the kept factor.

use std::time::Instant;

use handforce_problems::{Deadline, InternalForceProblem, RunLimits};
use handforce_solvers::newton::{LineSearchSettings, NewtonLineSearch, NewtonWorkspace, ReuseFactor};
use nalgebra::DVector;

/// What one pass over the motion measured.
struct Pass {
    /// Per-tick times (us, from the fourth tick on): the solve, and the work after it.
    times: Vec<f64>,
    after: Vec<f64>,
    /// Ticks that ended without evaluating H, and of those, the ones after chord steps.
    kept: usize,
    chorded: usize,
    /// V of every tick.
    values: Vec<f64>,
}

fn run_chain(ticks: &[InternalForceProblem], settings: &LineSearchSettings, quadratic: bool) -> Pass {
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let mut ws = NewtonWorkspace::new(&ticks[0]);
    let mut answers: Vec<DVector<f64>> = Vec::new();
    let mut pass = Pass { times: Vec::new(), after: Vec::new(), kept: 0, chorded: 0, values: Vec::new() };
    for (k, p) in ticks.iter().enumerate() {
        let forces = match k {
            0 => p.particular().clone(),
            1 => answers[0].clone(),
            _ if k == 2 || !quadratic => &answers[k - 1] * 2.0 - &answers[k - 2],
            _ => &answers[k - 1] * 3.0 - &answers[k - 2] * 3.0 + &answers[k - 3],
        };
        let start = p.warm_start_from(&forces).expect("the projection");
        let mut y = start.clone();
        let (mut best, mut after) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..7 {
            let mut scratch = ws.clone();
            y.copy_from(&start);
            let t = Instant::now();
            NewtonLineSearch::solve_in_place(settings, &mut scratch, p, &mut y, &limits);
            best = best.min(t.elapsed().as_secs_f64() * 1e6);
            let t = Instant::now();
            let refreshed = NewtonLineSearch::refresh_in_place(settings, &mut scratch, p, &y);
            after = after.min(if refreshed { t.elapsed().as_secs_f64() * 1e6 } else { 0.0 });
        }
        y.copy_from(&start);
        let info = NewtonLineSearch::solve_in_place(settings, &mut ws, p, &mut y, &limits);
        NewtonLineSearch::refresh_in_place(settings, &mut ws, p, &y);
        if info.evaluations == 0 {
            pass.kept += 1;
            pass.chorded += usize::from(info.chord_steps > 0);
        }
        if k >= 3 {
            pass.times.push(best);
            pass.after.push(after);
        }
        pass.values.push(p.assess(&y).objective);
        answers.push(p.particular() + p.internal_basis() * &y);
    }
    pass
}

fn main() {
    let ticks = handforce::sets::load("paper-ellipse").expect("the paper-ellipse set");
    let flipped: Vec<InternalForceProblem> = ticks
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let mut data = p.data().clone();
            if k % 2 == 1 {
                let j = (k / 2) % data.internal_basis.ncols();
                data.internal_basis.column_mut(j).neg_mut();
            }
            InternalForceProblem::new(data).expect("a flipped tick")
        })
        .collect();
    println!("newton-ls, warm ticks 4..1500 of paper-ellipse, best of 7 per tick: the solve alone (us); total: solves and the work after them (ms); after: ticks with that work");
    println!(
        "{:9} {:9} {:14} {:>7} {:>7} {:>7} {:>9} {:>6} {:>7} {:>6} {:>10}",
        "bases",
        "predictor",
        "reuse_factor",
        "median",
        "p95",
        "p99",
        "total ms",
        "kept",
        "chorded",
        "after",
        "max dV/V"
    );
    for (bases, set) in [("recorded", &ticks), ("flipped", &flipped)] {
        let mut reference = Vec::new();
        for quadratic in [false, true] {
            for mode in [ReuseFactor::Off, ReuseFactor::ChangeOfBasis, ReuseFactor::SameBasis] {
                let settings = LineSearchSettings { reuse_factor: mode, ..Default::default() };
                let mut pass = run_chain(set, &settings, quadratic);
                if reference.is_empty() {
                    reference = pass.values.clone();
                }
                let worst = pass.values.iter().zip(&reference).map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
                let after_ticks = pass.after.iter().filter(|&&a| a > 0.0).count();
                let t = &mut pass.times;
                let total = (t.iter().sum::<f64>() + pass.after.iter().sum::<f64>()) / 1e3;
                t.sort_by(f64::total_cmp);
                let n = t.len();
                let q = |f: usize| t[(n * f / 100).min(n - 1)];
                let (mode, predictor) = (format!("{mode:?}"), if quadratic { "quadratic" } else { "secant" });
                println!(
                    "{bases:9} {predictor:9} {mode:14} {:7.2} {:7.2} {:7.2} {total:9.2} {:6} {:7} {after_ticks:6} {worst:10.1e}",
                    q(50),
                    q(95),
                    q(99),
                    pass.kept,
                    pass.chorded
                );
            }
        }
    }
}
