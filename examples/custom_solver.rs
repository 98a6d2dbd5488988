//! A solver of your own, in one file, benchmarked beside the built-in ones through the
//! library API: `cargo run --release --example custom_solver`.
//!
//! The solver is steepest descent on the barrier cost V (eq. 30) with `newton-ls`'s Armijo
//! backtracking ([`Armijo::search`], which any descent method can use): the method a
//! textbook starts from, here to show what the curvature of V is worth. It implements the
//! three steps of [`ForceSolver`] (prepare, run, y) and never times itself: the harness
//! that `bench::run_set` runs every solve through times it, enforces the time limit and
//! judges its answer (`Solution::assess`: `optimal` only if no limit is violated) exactly as
//! it does for every built-in solver. Its table row is [`entry`], added to the built-in
//! table with `Registry::with`.
//!
//! A solver inside the crate is the same file in `solvers/src/` plus one line in the
//! `builtin_solvers!` table of `solvers/src/lib.rs` (`bfgs.rs` is one).

use handforce::bench::{run_set, summarise, summary_table, BenchConfig};
use handforce::progress::Silent;
use handforce::sets;
use handforce_problems::problem::CostWorkspace;
use handforce_problems::{ForceSolver, InternalForceProblem, Outcome, Run, RunLimits};
use handforce_solvers::newton::Armijo;
use handforce_solvers::registry::{entry, Registered, Registry};
use nalgebra::{DMatrix, DVector};

/// The evaluator's scratch, g, the (unused) Hessian, the direction and the trial point.
type Scratch = (CostWorkspace, DVector<f64>, DMatrix<f64>, DVector<f64>, DVector<f64>);

/// Steepest descent with Armijo backtracking on V; stops when `||g||^2 / 2 <= tolerance
/// max(1, |V|)` (a gradient test, in the units of V per unit of y squared).
#[derive(Default)]
struct SteepestDescent {
    y: DVector<f64>,
    scratch: Option<Scratch>,
}

impl ForceSolver for SteepestDescent {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        let e = problem.dim();
        self.y = start.cloned().unwrap_or_else(|| DVector::zeros(e));
        let (g, d, trial) = (DVector::zeros(e), DVector::zeros(e), DVector::zeros(e));
        self.scratch = Some((problem.workspace(), g, DMatrix::zeros(e, e), d, trial));
    }

    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        let Some((cost, g, unused_hessian, d, trial)) = self.scratch.as_mut() else {
            return Run::new(Outcome::NumericalError, 0);
        };
        let search = Armijo::default();
        let max_iterations = limits.iterations(20_000);
        for k in 0..max_iterations {
            let v = problem.value_grad_hess(&self.y, cost, g, unused_hessian);
            let slope = g.norm_squared();
            if !v.is_finite() || !slope.is_finite() {
                return Run::new(Outcome::NumericalError, k);
            }
            if 0.5 * slope <= 1e-10 * v.abs().max(1.0) {
                return Run::new(Outcome::Converged, k);
            }
            if limits.deadline.expired() {
                return Run::new(Outcome::TimeLimit, k);
            }
            d.copy_from(g);
            d.neg_mut();
            if search.search(problem, &self.y, d, v, slope, trial, cost).is_none() {
                return Run::new(Outcome::NumericalError, k + 1);
            }
            self.y.copy_from(trial);
        }
        Run::new(Outcome::MaxIterations, max_iterations)
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }
}

impl Registered for SteepestDescent {
    const NAME: &'static str = "steepest-descent";
    const DESCRIPTION: &'static str = "steepest descent on V with Armijo backtracking (examples/custom_solver.rs)";
    const EXACT: bool = false;
    fn settings() -> Vec<(&'static str, String)> {
        vec![("stop", "||g||^2/2 <= 1e-10 max(1, |V|)".into()), ("max_iterations", "20000".into())]
    }
}

fn main() -> Result<(), handforce::Error> {
    let registry = Registry::builtin().with(entry::<SteepestDescent>())?;
    let config = BenchConfig {
        solvers: vec!["newton-ls".into(), "bfgs".into(), SteepestDescent::NAME.into()],
        ..Default::default()
    };
    let mut records = Vec::new();
    for set in ["sphere3", "finger"] {
        let problems: Vec<_> = sets::load(set)?.into_iter().take(20).collect();
        records.extend(run_set(set, &problems, &config, &registry, &mut Silent)?);
    }
    println!("{}", summary_table(&summarise(&records), &registry));
    Ok(())
}
