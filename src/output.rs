//! Machine-readable results: the JSON object of one (instance, solver) solve.

use handforce_problems::Solution;
use serde_json::{json, Value};

/// The keys of `solve --json`: `instance, solver, status, objective, max_violation,
/// min_margin, iterations, setup_seconds, solve_seconds, y`. Non-finite numbers become `null`.
pub fn solution_json(instance: &str, s: &Solution) -> Value {
    json!({
        "instance": instance,
        "solver": s.solver,
        "status": s.status.as_str(),
        "objective": finite(s.objective),
        "max_violation": finite(s.max_violation),
        "min_margin": finite(s.min_margin),
        "iterations": s.iterations,
        "setup_seconds": s.setup_seconds,
        "solve_seconds": s.solve_seconds,
        "y": s.y.iter().map(|v| finite(*v)).collect::<Vec<_>>(),
    })
}

fn finite(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}
