//! Tests of `clarabel-qp`: the force-distribution QP's objective under the exact cones.
//!
//! Checked against: closed forms (a free contact, a tendon), the polyhedral QP of the same
//! objective solved independently (its feasible set is inside the exact one, so its J can
//! only be larger), the problem's own evaluator for the margins, and the exact cone
//! program's own feasibility.
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::{ForceSolver, Status};
use handforce_solvers::clarabel::{ClarabelQp, ClarabelQpSettings, ClarabelSettings};
use handforce_solvers::qp::{PolyhedralQp, QpFormulation};

#[path = "support/qp_problems.rs"]
mod qp_problems;
use qp_problems::*;

fn solver() -> ClarabelQp {
    ClarabelQp::new(ClarabelQpSettings::default()).unwrap()
}

#[test]
fn a_free_contact_and_a_tendon_go_to_the_middle_of_their_limits() {
    // E = I: mid-range wants f_t = 0 and f_z = (f_min + f_max)/2 = 5.05 N, inside every cone.
    let p = problem(vec![0.2, -0.1, 3.0], DMatrix::identity(3, 3), 0.05, vec![point_contact(0.5, 0.1)], vec![]);
    let sol = solver().solve(&p, None);
    assert_eq!(sol.status, Status::Optimal);
    assert!((&sol.fbar - DVector::from_vec(vec![0.0, 0.0, 5.05])).amax() < 1e-6, "f = {}", sol.fbar);
    // a tendon t = 2 + y in [0.1, 20]: t = 10.05
    let p = problem(vec![2.0], DMatrix::from_element(1, 1, 1.0), 0.05, vec![], vec![tendon(0, 0.1, 20.0)]);
    let sol = solver().solve(&p, None);
    assert_eq!(sol.status, Status::Optimal);
    assert!((sol.fbar[0] - 10.05).abs() < 1e-6, "t = {}", sol.fbar[0]);
}

#[test]
fn exact_cones_never_cost_more_than_pyramids_and_keep_margin_kappa() {
    let mut problems = vec![reference("reference-sphere3.json"), reference("reference-sphere3-twisted.json")];
    problems.extend((0..6).map(|s| {
        synthetic_problem(300 + s, SyntheticShape::new(3, (s % 3) as usize, (s % 4) as usize, 4 + s as usize, 1e-3))
    }));
    let formulation = QpFormulation::default();
    let mut compared = 0;
    for p in &problems {
        let mut s = solver();
        let sol = s.solve(p, None);
        let qp = PolyhedralQp::build(p, &formulation).unwrap();
        let (status, y_poly, _) = clarabel_qp(&qp);
        if sol.status != Status::Optimal {
            // no y keeps every limit with margin kappa: then the polyhedral QP (a subset) is
            // infeasible too
            assert_ne!(status, clarabel::solver::SolverStatus::Solved, "{}: {:?}", p.name(), sol.status);
            continue;
        }
        // every limit with margin kappa, by the problem's own evaluator
        assert!(sol.min_margin >= p.kappa() - 1e-6, "{}: margin {}", p.name(), sol.min_margin);
        let J = s.last_objective().unwrap();
        assert!((J - qp.objective(&sol.y)).abs() <= 1e-9 * (1.0 + J.abs()), "{}: J", p.name());
        if status == clarabel::solver::SolverStatus::Solved {
            compared += 1;
            let J_poly = qp.objective(&y_poly);
            assert!(J <= J_poly + 1e-6 * (1.0 + J_poly.abs()), "{}: exact J {J} > polyhedral J {J_poly}", p.name());
            // the polyhedral point is feasible for the exact program, so it has margin kappa too
            assert!(p.assess(&y_poly).min_margin >= p.kappa() - 1e-6);
        }
    }
    assert!(compared >= 4, "only {compared} problems compared");
}

#[test]
fn no_margin_kappa_is_a_numerical_error_not_infeasible() {
    // A tendon range narrower than 2 kappa: the true limits hold at t = 1.03, margin kappa
    // does not exist; the solver must not claim the problem infeasible.
    let p = problem(vec![1.0], DMatrix::from_element(1, 1, 1.0), 0.05, vec![], vec![tendon(0, 1.0, 1.06)]);
    assert_eq!(p.assess(&DVector::from_element(1, 0.03)).max_violation, 0.0);
    let mut s = solver();
    let sol = s.solve(&p, None);
    assert_eq!(sol.status, Status::NumericalError);
    assert!(s.last_objective().is_none());
}

#[test]
fn bad_settings_are_errors_naming_the_setting() {
    let bad = [
        (ClarabelSettings { tol_gap_abs: f64::NAN, ..ClarabelSettings::clarabel_defaults() }, "tol_gap_abs"),
        (ClarabelSettings { tol_feas: 0.0, ..ClarabelSettings::clarabel_defaults() }, "tol_feas"),
        (ClarabelSettings { max_step_fraction: 1.5, ..ClarabelSettings::clarabel_defaults() }, "max_step_fraction"),
        (ClarabelSettings { max_iter: 0, ..ClarabelSettings::clarabel_defaults() }, "max_iter"),
    ];
    for (clarabel, field) in bad {
        let err = ClarabelQp::new(ClarabelQpSettings { clarabel, ..Default::default() }).unwrap_err();
        assert_eq!(err.field, field);
    }
    let f = QpFormulation { regularization: -1.0, ..Default::default() };
    let err = ClarabelQp::new(ClarabelQpSettings { formulation: f, ..Default::default() }).unwrap_err();
    assert_eq!(err.field, "regularization");
}
