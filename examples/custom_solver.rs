//! A solver of your own, in one file, benchmarked beside the built-in ones through the
//! library API: `cargo run --release --example custom_solver`.
//!
//! The solver is BFGS on the barrier cost V (eq. 30): a quasi-Newton method that needs only
//! V and its gradient from the problem's own evaluator (`value_grad_hess`; the Hessian it
//! also fills is ignored), with an Armijo backtracking line search. It is registered as one
//! more row of the solver table (`Registry::with`), so `bench::run_set` times it, judges it
//! (`Solution::assess`: `optimal` only if no limit is violated) and compares its V with
//! newton-ls's exactly as it does for every built-in solver.

use std::time::Instant;

use handforce::bench::{run_set, summarise, summary_table, BenchConfig};
use handforce::progress::Silent;
use handforce::sets;
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Solution};
use handforce_solvers::registry::{Registry, SolverEntry};
use nalgebra::{DMatrix, DVector};

/// BFGS with an inverse-Hessian update and Armijo backtracking on V.
struct Bfgs {
    /// Stop when `g^T B g / 2 <= tolerance * max(1, |V|)` (B the inverse-Hessian estimate:
    /// the quasi-Newton decrement).
    tolerance: f64,
    /// Iteration limit.
    max_iterations: usize,
}

impl ForceSolver for Bfgs {
    fn name(&self) -> &str {
        "bfgs"
    }

    fn solve(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) -> Solution {
        let t0 = Instant::now();
        let e = problem.dim();
        let mut ws = problem.workspace();
        let (mut g, mut g_new) = (DVector::zeros(e), DVector::zeros(e));
        let mut unused_hessian = DMatrix::zeros(e, e);
        let mut b = DMatrix::<f64>::identity(e, e);
        let mut y = start.cloned().unwrap_or_else(|| DVector::zeros(e));
        let mut v = problem.value_grad_hess(&y, &mut ws, &mut g, &mut unused_hessian);
        let (mut outcome, mut iterations) = (Outcome::MaxIterations, self.max_iterations);
        for k in 0..self.max_iterations {
            let d = -(&b * &g);
            let decrement = -g.dot(&d);
            if !v.is_finite() || !decrement.is_finite() {
                (outcome, iterations) = (Outcome::NumericalError, k);
                break;
            }
            if 0.5 * decrement <= self.tolerance * v.abs().max(1.0) {
                (outcome, iterations) = (Outcome::Converged, k);
                break;
            }
            let mut t = 1.0;
            let trial = loop {
                let trial = &y + &d * t;
                let vt = problem.value(&trial, &mut ws);
                if vt.is_finite() && vt <= v - 1e-4 * t * decrement {
                    break Some(trial);
                }
                t *= 0.5;
                if t < 1e-12 {
                    break None;
                }
            };
            let Some(trial) = trial else {
                (outcome, iterations) = (Outcome::NumericalError, k);
                break;
            };
            v = problem.value_grad_hess(&trial, &mut ws, &mut g_new, &mut unused_hessian);
            let s = &trial - &y;
            let r = &g_new - &g;
            let sr = s.dot(&r);
            if sr > 1e-12 * s.norm() * r.norm() {
                // B+ = (I - rho s r^T) B (I - rho r s^T) + rho s s^T, rho = 1 / (s^T r)
                let rho = 1.0 / sr;
                let br = &b * &r;
                let rbr = r.dot(&br);
                b += (&s * s.transpose()) * (rho * (1.0 + rho * rbr))
                    - (&br * s.transpose() + &s * br.transpose()) * rho;
            }
            y = trial;
            g.copy_from(&g_new);
        }
        let seconds = t0.elapsed().as_secs_f64();
        Solution::assess(self.name(), problem, outcome, y, iterations, 0.0, seconds)
    }
}

/// The solver's row of the table.
const BFGS: SolverEntry = SolverEntry {
    name: "bfgs",
    description: "BFGS on V with Armijo backtracking (examples/custom_solver.rs)",
    exact: false,
    colour: [90, 90, 90],
    settings: || vec![("stop", "g^T B g / 2 <= 1e-12 max(1, |V|)".into()), ("max_iterations", "2000".into())],
    create: || Box::new(Bfgs { tolerance: 1e-12, max_iterations: 2000 }),
    with_tolerance: Some(|tolerance| Ok(Box::new(Bfgs { tolerance, max_iterations: 2000 }))),
};

fn main() -> Result<(), handforce::Error> {
    let registry = Registry::builtin().with(BFGS)?;
    let config = BenchConfig { solvers: vec!["newton-ls".into(), "bfgs".into()], ..Default::default() };
    let mut records = Vec::new();
    for set in ["sphere3", "finger"] {
        let problems: Vec<_> = sets::load(set)?.into_iter().take(20).collect();
        records.extend(run_set(set, &problems, &config, &registry, &mut Silent)?);
    }
    println!("{}", summary_table(&summarise(&records), &registry));
    Ok(())
}
