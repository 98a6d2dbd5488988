//! The kept factor (`NewtonSettings::reuse_factor`) along the paper's motion, timed as a
//! controller runs it: `cargo run --release --example kept_factor`.
//!
//! One newton-ls workspace goes through all 1500 `paper-ellipse` ticks, each started from
//! the predictor of its own two previous answers (`2 f[k-1] - f[k-2]`, projected). Every
//! tick is timed from the same workspace state (a copy taken before its repeats, restored
//! after each), best of 7, so that a repeat does not see the factor its own earlier repeat
//! left. Three modes ([`ReuseFactor`]) on two kinds of bases:
//! - the recorded bases, computed afresh every tick (they turn and flip sign), and
//! - the same bases aligned along the motion, `E_k R_k` with `R_k` the polar factor of
//!   `E_k^T E_(k-1)` (same span, same V and forces, continuous y).
//!
//! The alignment is done here, once, before the timing: a controller would have to compute
//! its null-space basis continuously where it computes E.

use std::time::Instant;

use handforce_problems::{Deadline, InternalForceProblem, RunLimits};
use handforce_solvers::newton::{LineSearchSettings, NewtonLineSearch, NewtonWorkspace, ReuseFactor};
use nalgebra::{DMatrix, DVector};

/// Per-tick times (us, from the third tick on), the ticks that ended without evaluating H,
/// and V of every tick.
fn run_chain(ticks: &[InternalForceProblem], settings: &LineSearchSettings) -> (Vec<f64>, usize, Vec<f64>) {
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let mut ws = NewtonWorkspace::new(&ticks[0]);
    let mut answers: Vec<DVector<f64>> = Vec::new();
    let (mut times, mut kept, mut values) = (Vec::new(), 0, Vec::new());
    for (k, p) in ticks.iter().enumerate() {
        let start = match k {
            0 => p.warm_start_from(p.particular()),
            1 => p.warm_start_from(&answers[0]),
            _ => p.warm_start_from(&(&answers[k - 1] * 2.0 - &answers[k - 2])),
        }
        .expect("the projection");
        let mut y = start.clone();
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let mut scratch = ws.clone();
            y.copy_from(&start);
            let t = Instant::now();
            NewtonLineSearch::solve_in_place(settings, &mut scratch, p, &mut y, &limits);
            best = best.min(t.elapsed().as_secs_f64() * 1e6);
        }
        y.copy_from(&start);
        let info = NewtonLineSearch::solve_in_place(settings, &mut ws, p, &mut y, &limits);
        kept += usize::from(info.evaluations == 0);
        if k >= 2 {
            times.push(best);
        }
        values.push(p.assess(&y).objective);
        answers.push(p.particular() + p.internal_basis() * &y);
    }
    (times, kept, values)
}

fn main() {
    let ticks = handforce::sets::load("paper-ellipse").expect("the paper-ellipse set");
    let mut aligned: Vec<InternalForceProblem> = Vec::with_capacity(ticks.len());
    for p in &ticks {
        let mut data = p.data().clone();
        if let Some(previous) = aligned.last() {
            let m: DMatrix<f64> = data.internal_basis.transpose() * previous.internal_basis();
            let svd = m.svd(true, true);
            data.internal_basis = &data.internal_basis * (svd.u.unwrap() * svd.v_t.unwrap());
        }
        aligned.push(InternalForceProblem::new(data).expect("an aligned tick"));
    }
    println!("newton-ls, predicted warm ticks 3..1500 of paper-ellipse, best of 7 per tick (us)");
    println!(
        "{:9} {:14} {:>7} {:>7} {:>7} {:>9} {:>6} {:>10}",
        "bases", "reuse_factor", "median", "p95", "p99", "total ms", "kept", "max dV/V"
    );
    for (bases, set) in [("recorded", &ticks), ("aligned", &aligned)] {
        let mut reference = Vec::new();
        for mode in [ReuseFactor::Off, ReuseFactor::ChangeOfBasis, ReuseFactor::SameBasis] {
            let settings = LineSearchSettings { reuse_factor: mode, ..Default::default() };
            let (mut t, kept, values) = run_chain(set, &settings);
            if mode == ReuseFactor::Off {
                reference = values.clone();
            }
            let worst = values.iter().zip(&reference).map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
            t.sort_by(f64::total_cmp);
            let (n, total) = (t.len(), t.iter().sum::<f64>() / 1e3);
            let q = |f: usize| t[(n * f / 100).min(n - 1)];
            let mode = format!("{mode:?}");
            println!(
                "{bases:9} {mode:14} {:7.2} {:7.2} {:7.2} {total:9.2} {kept:6} {worst:10.1e}",
                q(50),
                q(95),
                q(99)
            );
        }
    }
}
