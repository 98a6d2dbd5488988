//! Tests of the polyhedral QP formulation (`handforce_solvers::qp`), independent of any QP
//! solver, so they run without the `osqp` feature (and without cmake):
//! - the 1-norm rows with halved sign combinations define the same polyhedron as the full
//!   2^nf expansion written out here from Table I (membership at random points);
//! - the chord slope against the norm at the pyramid vertex, and the classical friction
//!   pyramid at m = 0.
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::ConstraintKind;
use handforce_solvers::qp::{chord_slope, ForceBound, PolyhedralQp, QpFormulation, QpRowKind};

#[path = "support/qp_problems.rs"]
mod qp_problems;
use qp_problems::*;

#[test]
fn halved_one_norm_rows_define_the_full_expansion_polyhedron() {
    let mut rng = SyntheticRng::new(7);
    let (mut inside, mut outside) = (0, 0);
    let formulation = QpFormulation { force_bound: ForceBound::OneNorm, ..Default::default() };
    for p in [free_problem(1, 3, 1, 2, 1e-3), free_problem(2, 2, 0, 0, 0.0), free_problem(3, 2, 2, 1, 1e-3)] {
        let qp = PolyhedralQp::build(&p, &formulation).unwrap();
        let centre = free_interior(&p);
        assert!(qp.row_excess(&centre).max() < 0.0);
        for k in 0..3000 {
            let r = [0.2, 0.5, 1.0, 3.0][k % 4];
            let y = &centre + rng.vector(p.dim(), r);
            let excess = qp.row_excess(&y).max();
            if excess.abs() < 1e-9 {
                continue; // on the boundary: rounding decides
            }
            let halved = excess < 0.0;
            assert_eq!(halved, full_one_norm_rows_hold(&p, &y, 0.0), "{}: y = {y}", p.name());
            if halved {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    assert!(inside > 300 && outside > 300, "samples: {inside} inside, {outside} outside");
}

#[test]
fn chord_slope_meets_the_norm_at_the_pyramid_vertex() {
    for mu in [0.1, 0.5, 0.8, 1.0, 2.0] {
        let s = chord_slope(mu);
        // f = (mu fz, 0, fz): ||f|| = fz sqrt(1 + mu^2) = fz + s mu fz.
        assert!((1.0 + s * mu - (1.0 + mu * mu).sqrt()).abs() < 1e-14, "mu = {mu}");
        // and above the norm inside: at a = mu/2, fz = 1.
        assert!(1.0 + s * mu / 2.0 >= (1.0 + mu * mu / 4.0).sqrt());
    }
}

#[test]
fn pyramid_friction_rows_are_the_classical_inscribed_pyramid() {
    // One point contact, f = y (E = I), no moment, eps = 0: the friction rows must read
    // |fx| + |fy| <= mu fz - kappa / (alpha s) and the max-force rows fz + s(|fx|+|fy|) <= f_max - kappa.
    let mu: f64 = 0.8;
    let kappa = 0.05;
    let c = point_contact(mu, 0.1);
    let p = problem(vec![0.0; 3], DMatrix::identity(3, 3), kappa, vec![c], vec![]);
    let qp = PolyhedralQp::build(&p, &QpFormulation { regularization: 0.0, ..Default::default() }).unwrap();
    assert_eq!(qp.num_rows(), 4 + 4 + 1 + 4);
    let alpha = 1.0 / (1.0 + mu * mu).sqrt();
    let s = (alpha.recip() - 1.0) / mu;
    let fz = 3.0;
    let edge = mu * fz - kappa / (alpha * s);
    for (fx, fy) in [(edge, 0.0), (0.0, -edge), (0.5 * edge, -0.5 * edge)] {
        let y = DVector::from_vec(vec![fx, fy, fz]);
        let ex = qp.row_excess(&y);
        let friction_max = (0..qp.num_rows())
            .filter(|&r| qp.rows[r].kind == QpRowKind::Constraint(ConstraintKind::Friction))
            .map(|r| ex[r])
            .fold(f64::MIN, f64::max);
        assert!(friction_max.abs() < 1e-12, "on the pyramid edge the friction rows are tight: {friction_max}");
        let y_out = DVector::from_vec(vec![fx * 1.01 + 1e-3 * fx.signum(), fy * 1.01 + 1e-3 * fy.signum(), fz]);
        assert!(qp.max_row_violation(&y_out) > 0.0);
    }
    // max-force row at the cone axis: fz <= f_max - kappa.
    let top = DVector::from_vec(vec![0.0, 0.0, 10.0 - kappa]);
    let ex = qp.row_excess(&top);
    let max_force = (0..qp.num_rows())
        .filter(|&r| qp.rows[r].kind == QpRowKind::Constraint(ConstraintKind::MaxForce))
        .map(|r| ex[r])
        .fold(f64::MIN, f64::max);
    assert!(max_force.abs() < 1e-12);
}
