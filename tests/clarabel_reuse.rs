//! Clarabel's data updates along a trajectory (`handforce_solvers::clarabel::ClarabelCache`):
//! every Clarabel solver, run warm over consecutive instances of one structure, updates its
//! kept Clarabel solver instead of building one, and its answers equal those of fresh builds
//! to the solvers' certified tolerances; a change of structure builds a new solver and is
//! still right.

use handforce::sets;
use handforce_problems::{ForceSolver, InternalForceProblem, Status};
use handforce_solvers::clarabel::{ClarabelMargin, ClarabelQp, ClarabelSocp};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// The first `n` regular instances of `set` (one hand, one structure).
fn consecutive(set: &str, n: usize) -> Vec<InternalForceProblem> {
    sets::load(set).unwrap().into_iter().filter(|p| !p.name().contains("infeasible")).take(n).collect()
}

#[test]
fn clarabel_socp_reuse_matches_fresh_builds() {
    let problems = consecutive("finger", 4);
    let mut kept = ClarabelSocp::default();
    for (k, p) in problems.iter().enumerate() {
        // a start marks the next tick of a trajectory (its values are ignored)
        let start = (k > 0).then(|| nalgebra::DVector::zeros(p.dim()));
        let reused = kept.solve(p, start.as_ref());
        let report = kept.last_info().unwrap().clone();
        let fresh = ClarabelSocp::default().solve(p, None);
        assert_eq!(reused.status, Status::Optimal, "{}", p.name());
        assert_eq!(fresh.status, Status::Optimal, "{}", p.name());
        // both are certified to 1e-8 of min V, so they agree to that
        assert!(
            rel(reused.objective, fresh.objective) <= 2e-8,
            "{}: {} vs {}",
            p.name(),
            reused.objective,
            fresh.objective
        );
        assert!((&reused.y - &fresh.y).amax() <= 1e-5 * fresh.y.amax().max(1.0), "{}: y differs", p.name());
        assert_eq!(reused.passes, Some(report.passes));
        match k {
            // cold: one-off builds, nothing kept
            0 => assert_eq!(report.reused, 0),
            // the first warm tick builds both kept solvers; a later tight pass updates
            1 => assert_eq!(report.reused, report.passes - 2),
            _ => assert_eq!(report.reused, report.passes, "{}: every pass updates a kept solver", p.name()),
        }
    }
}

#[test]
fn clarabel_qp_reuse_matches_fresh_builds() {
    let problems = consecutive("finger", 4);
    let mut kept = ClarabelQp::default();
    for (k, p) in problems.iter().enumerate() {
        let start = (k > 0).then(|| nalgebra::DVector::zeros(p.dim()));
        let reused = kept.solve(p, start.as_ref());
        let (j_reused, report) = (kept.last_objective(), kept.last_info().unwrap().clone());
        let mut fresh_solver = ClarabelQp::default();
        let fresh = fresh_solver.solve(p, None);
        assert_eq!(reused.status, fresh.status, "{}", p.name());
        assert_eq!(reused.status, Status::Optimal, "{}", p.name());
        // each J is certified to 1e-6 of Clarabel's dual bound
        let (a, b) = (j_reused.unwrap(), fresh_solver.last_objective().unwrap());
        assert!(rel(a, b) <= 2e-6, "{}: J {a} vs {b}", p.name());
        // the cold first tick keeps nothing; the first warm tick builds the kept solver
        assert_eq!(report.reused, usize::from(k > 1), "{}", p.name());
    }
}

#[test]
fn clarabel_margin_reuse_matches_fresh_builds() {
    let problems = consecutive("finger", 4);
    let mut kept = ClarabelMargin::default();
    for (k, p) in problems.iter().enumerate() {
        let reused = kept.solve_margin_reusing(p, k > 0);
        let report = kept.last_info().unwrap().clone();
        let fresh = ClarabelMargin::default().solve_margin(p);
        assert_eq!(reused.solution.status, fresh.solution.status, "{}", p.name());
        // both margins certified to 1e-4 N
        let (a, b) = (reused.margin.unwrap(), fresh.margin.unwrap());
        assert!((a - b).abs() <= 2e-4 * b.abs().max(1.0), "{}: s* {a} vs {b}", p.name());
        assert_eq!(report.reused, usize::from(k > 1), "{}", p.name());
    }
}

#[test]
fn a_change_of_structure_builds_a_new_solver() {
    let finger = consecutive("finger", 1).remove(0);
    let sphere = consecutive("sphere3", 1).remove(0);
    let mut kept = ClarabelSocp::default();
    // a warm solve keeps its solvers (a cold one keeps nothing)
    kept.solve(&finger, Some(&nalgebra::DVector::zeros(finger.dim())));
    let warm = kept.solve(&sphere, Some(&nalgebra::DVector::zeros(sphere.dim())));
    let report = kept.last_info().unwrap().clone();
    // the estimate and the first tight pass are built anew; only later tight passes update
    assert_eq!(report.reused, report.passes - 2, "{report:?}");
    let fresh = ClarabelSocp::default().solve(&sphere, None);
    assert_eq!(warm.status, fresh.status);
    assert!(rel(warm.objective, fresh.objective) <= 2e-8);
    // and back: the kept solvers now have the sphere's structure
    let mut qp = ClarabelQp::default();
    qp.solve(&finger, Some(&nalgebra::DVector::zeros(finger.dim())));
    assert_eq!(qp.last_info().unwrap().reused, 0);
    qp.solve(&sphere, Some(&nalgebra::DVector::zeros(sphere.dim())));
    assert_eq!(qp.last_info().unwrap().reused, 0);
    qp.solve(&sphere, Some(&nalgebra::DVector::zeros(sphere.dim())));
    assert_eq!(qp.last_info().unwrap().reused, 1);
}
