//! Machine-readable results: the JSON object of one (instance, solver) solve.

use handforce_problems::Solution;
use serde_json::{json, Value};

/// The keys of `solve --json`: `instance, solver, status, objective, max_violation,
/// min_margin, iterations, setup_seconds, solve_seconds, after_seconds, y`. Non-finite numbers become `null`
/// (serde_json writes every non-finite f64 so).
pub fn solution_json(instance: &str, s: &Solution) -> Value {
    json!({
        "instance": instance,
        "solver": s.solver,
        "status": s.status.as_str(),
        "objective": s.objective,
        "max_violation": s.max_violation,
        "min_margin": s.min_margin,
        "iterations": s.iterations,
        "setup_seconds": s.setup_seconds,
        "solve_seconds": s.solve_seconds,
        "after_seconds": s.after_seconds,
        "y": s.y.as_slice(),
    })
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    /// What `solution_json` relies on: serde_json writes a non-finite f64 as `null`, alone or
    /// in a slice, and a finite one as before.
    #[test]
    fn serde_json_writes_non_finite_numbers_as_null() {
        let y = [1.5, f64::NAN, f64::INFINITY, -1e-310];
        let v = json!({ "objective": f64::NEG_INFINITY, "gap": 0.25, "y": y.as_slice() });
        assert!(v["objective"].is_null());
        assert_eq!(v["gap"], json!(0.25));
        assert_eq!(serde_json::to_string(&v["y"]).unwrap(), "[1.5,null,null,-1e-310]");
    }
}
