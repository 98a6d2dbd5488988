//! The conic form of min V against the cost evaluator, without any conic solver:
//! - at the lift of any y, the point is feasible for the cones and `q^T x + c = V(y)`;
//! - every cone of the form is tight at the lift where it should be (norm cones, barrier
//!   cones), checked by recomputing the slack from `A` and `b`;
//! - the same holds for the rescaled forms at any positive term scales, and the balanced
//!   scales at y put every term of the lift at `w' = z' = 1`, `t' = 1/2`;
//! - phi(s) = min_u h(u) + g(s - u) by brute force over u (the identity the form relies on);
//! - the max-margin form's lift gives `-min_i(-sigma_i)` and is feasible;
//! - the form with the square of v in the objective (`SquareOfV::Objective`) is the same
//!   program: its lift attains V at any scales, its P entry is twice the cone form's cost
//!   of r', and it has one variable, three rows and one cone fewer per barrier term;
//! - `scale_objective` multiplies the objective and refuses factors that are not positive;
//! - structure: cone dimensions sum to m, names and roles cover every row and variable,
//!   `SparseMatrix::from_triplets` sums duplicates and keeps explicit (structural) zeros.

#![allow(non_snake_case)]

use handforce_problems::problem::conic::{
    BarrierPart, ConeKind, ConicForm, ConicKind, SparseMatrix, SquareOfV, TermScale, VariableRole,
};
use handforce_problems::{InternalForceProblem, ProblemData, Provenance};
use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticRng, SyntheticShape};

fn problems() -> Vec<InternalForceProblem> {
    vec![
        synthetic_problem(1, SyntheticShape::new(3, 1, 0, 6, 1e-3)),
        synthetic_problem(2, SyntheticShape::new(3, 1, 0, 6, 0.0)),
        synthetic_problem(3, SyntheticShape::new(2, 0, 3, 4, 1e-3)),
        synthetic_problem(4, SyntheticShape::new(0, 0, 4, 2, 0.0)),
        synthetic_problem(5, SyntheticShape::new(2, 1, 2, 5, 1e-2)),
    ]
}

#[test]
fn lift_is_feasible_and_attains_v() {
    let mut rng = SyntheticRng::new(77);
    for p in problems() {
        let form = ConicForm::min_v(&p).unwrap();
        let mut ws = p.workspace();
        for trial in 0..20 {
            // small y: mostly inside Omega; large y: many rows in the quadratic extension
            let scale = if trial < 10 { 0.5 } else { 8.0 };
            let y = rng.vector(p.dim(), scale);
            let x = form.lift(&p, &y).unwrap();
            let viol = form.max_cone_violation(&x);
            let v = p.value(&y, &mut ws);
            let c = form.evaluate_objective(&x);
            assert!(
                viol <= 1e-9 * (1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()))),
                "{}: violation {viol}",
                p.name()
            );
            assert!((c - v).abs() <= 1e-11 * v.abs().max(1.0), "{}: conic {c} vs V {v}", p.name());
            assert_eq!(form.extract_y(&x), y);
        }
    }
}

#[test]
fn lowering_a_barrier_variable_leaves_the_feasible_set() {
    // The lift is the best point for its y: t~ and r~ sit on their cones, so lowering
    // either makes x infeasible (each objective variable is tight).
    let mut rng = SyntheticRng::new(78);
    let p = synthetic_problem(9, SyntheticShape::new(3, 1, 2, 6, 1e-3));
    let form = ConicForm::min_v(&p).unwrap();
    let y = rng.vector(p.dim(), 6.0);
    let x = form.lift(&p, &y).unwrap();
    for (j, v) in form.variables.iter().enumerate() {
        if let VariableRole::Barrier { part, .. } = v.role {
            let tight = match part {
                BarrierPart::T => true,
                BarrierPart::R => x[j] > 1e-6,
                _ => false,
            };
            if tight {
                let mut x2 = x.clone();
                x2[j] -= 1e-6 * x[j].abs().max(1e-3);
                assert!(form.max_cone_violation(&x2) > 0.0, "{} is not tight", v.name);
            }
        }
    }
}

#[test]
fn barrier_is_the_infimal_convolution_of_h_and_g() {
    // phi(s) = min { h(u) + g(v) : u <= -kappa, v >= 0, u + v >= s } (docs/model.md, section 3),
    // checked by brute force over u on a fine grid, against the printed eqs. (28)-(29).
    let kappa = 0.05f64;
    let h = |u: f64| 1.0 / (2.0 * u * u);
    let g = |v: f64| v / kappa.powi(3) + 1.5 * v * v / kappa.powi(4);
    let phi = |s: f64| {
        if s < -kappa {
            1.0 / (2.0 * s * s)
        } else {
            1.5 / kappa.powi(4) * s * s + 4.0 / kappa.powi(3) * s + 3.0 / (kappa * kappa)
        }
    };
    for &s in &[-2.0f64, -0.3, -0.06, -0.05, -0.02, 0.0, 0.1, 1.0] {
        // the claimed minimiser u = min(s, -kappa) attains phi(s) ...
        let u0 = s.min(-kappa);
        let at_u0 = h(u0) + g((s - u0).max(0.0));
        assert!((at_u0 - phi(s)).abs() <= 1e-12 * phi(s), "s = {s}: {at_u0} vs {}", phi(s));
        // ... and no other u on a fine grid does better
        let mut best = at_u0;
        let lo = (s - 1.0).min(-kappa - 1.0);
        let steps = 100_000;
        for k in 0..=steps {
            let u = lo + (-kappa - lo) * k as f64 / steps as f64;
            let v = (s - u).max(0.0);
            best = best.min(h(u) + g(v));
        }
        assert!(best >= phi(s) * (1.0 - 1e-12), "s = {s}: brute {best} below phi {}", phi(s));
    }
}

#[test]
fn max_margin_lift_gives_the_smallest_margin() {
    let mut rng = SyntheticRng::new(79);
    for p in problems() {
        let form = ConicForm::max_margin(&p).unwrap();
        assert_eq!(form.kind, ConicKind::MaxMargin);
        let mut ws = p.workspace();
        let mut sig = vec![0.0; p.num_constraints()];
        for _ in 0..10 {
            let y = rng.vector(p.dim(), 3.0);
            let x = form.lift(&p, &y).unwrap();
            p.constraint_values(&y, &mut ws, &mut sig);
            let margin = sig.iter().map(|s| -s).fold(f64::INFINITY, f64::min);
            assert!(form.max_cone_violation(&x) <= 1e-9);
            assert_eq!(form.extract_margin(&x), Some(margin));
            assert!((form.evaluate_objective(&x) + margin).abs() <= 1e-12 * margin.abs().max(1.0));
            // any larger margin is infeasible for this y
            let mut x2 = x.clone();
            x2[form.margin_index.unwrap()] += 1e-6;
            assert!(form.max_cone_violation(&x2) > 0.0);
        }
    }
}

#[test]
fn structure_is_consistent() {
    for p in problems() {
        for form in [ConicForm::min_v(&p).unwrap(), ConicForm::max_margin(&p).unwrap()] {
            let m: usize = form.cones.iter().map(|c| c.dim).sum();
            assert_eq!(m, form.num_rows());
            assert_eq!(form.A.nrows, m);
            assert_eq!(form.A.ncols, form.num_vars());
            assert_eq!(form.variables.len(), form.num_vars());
            assert_eq!(form.row_names.len(), m);
            assert_eq!(form.A.col_ptr.len(), form.num_vars() + 1);
            for j in 0..form.A.ncols {
                let rows = &form.A.row_idx[form.A.col_ptr[j]..form.A.col_ptr[j + 1]];
                assert!(rows.windows(2).all(|w| w[0] < w[1]), "rows sorted within a column");
            }
            assert!(form.A.values.iter().all(|v| v.is_finite()));
            for (j, &ix) in form.y_indices.iter().enumerate() {
                assert_eq!(form.variables[ix].role, VariableRole::Y { index: j });
            }
            // cones: only the three kinds, second-order cones of dimension >= 2
            for c in &form.cones {
                if c.kind == ConeKind::SecondOrder {
                    assert!(c.dim >= 2);
                }
            }
            // every contact has a force-norm cone (+ eps entry iff eps > 0)
            let eps_rows = form.row_names.iter().filter(|r| r.ends_with("[eps]")).count();
            let n_norms = p.contacts().iter().map(|c| 1 + usize::from(!c.moment.is_empty())).sum::<usize>();
            assert_eq!(eps_rows, if p.norm_smoothing() > 0.0 { n_norms } else { 0 });
        }
        let form = ConicForm::min_v(&p).unwrap();
        // min V: 5 barrier variables per constraint, objective weights w/kappa^2 (1, 1, 1.5)
        let k2 = p.kappa() * p.kappa();
        let weights: Vec<f64> =
            p.contacts().iter().flat_map(|c| c.weights).chain(p.tendons().iter().flat_map(|t| t.weights)).collect();
        let mut count = 0;
        for (j, v) in form.variables.iter().enumerate() {
            if let VariableRole::Barrier { constraint, part } = v.role {
                count += 1;
                let w = weights[constraint] / k2;
                let expect = match part {
                    BarrierPart::T | BarrierPart::V => w,
                    BarrierPart::R => 1.5 * w,
                    _ => 0.0,
                };
                assert!((form.q[j] - expect).abs() <= 1e-12 * expect.max(1.0));
            } else {
                assert_eq!(form.q[j], 0.0);
            }
        }
        assert_eq!(count, 5 * p.num_constraints());
    }
}

#[test]
fn sparse_from_triplets_sums_and_keeps_structural_zeros() {
    let a = SparseMatrix::from_triplets(
        3,
        2,
        &[(2, 1, 1.0), (0, 0, 2.0), (2, 1, 0.5), (1, 0, 0.0), (1, 1, 3.0), (1, 1, -3.0)],
    )
    .unwrap();
    // (1, 0) given as 0 and (1, 1) summing to 0 are stored: the pattern is the positions given
    assert_eq!(a.col_ptr, vec![0, 2, 4]);
    assert_eq!(a.row_idx, vec![0, 1, 1, 2]);
    assert_eq!(a.values, vec![2.0, 0.0, 0.0, 1.5]);
    let d = a.to_dense();
    assert_eq!(d, DMatrix::from_row_slice(3, 2, &[2.0, 0.0, 0.0, 0.0, 0.0, 1.5]));
    assert_eq!(a.mul_vec(&[1.0, 2.0]), vec![2.0, 0.0, 3.0]);
    assert!(SparseMatrix::from_triplets(2, 2, &[(2, 0, 1.0)]).is_err());
}

#[test]
fn no_constraints_has_no_margin_form() {
    let p = InternalForceProblem::new(ProblemData {
        name: "empty".into(),
        particular: DVector::from_vec(vec![1.0]),
        internal_basis: DMatrix::from_element(1, 1, 1.0),
        kappa: 0.05,
        norm_smoothing: 0.0,
        contacts: vec![],
        tendons: vec![],
        provenance: Provenance::default(),
    })
    .unwrap();
    assert!(ConicForm::max_margin(&p).is_err());
    let f = ConicForm::min_v(&p).unwrap();
    assert_eq!(f.num_rows(), 0);
    assert_eq!(f.num_vars(), 1);
    assert!(f.lift(&p, &DVector::zeros(2)).is_err());
}

#[test]
fn scaled_forms_lift_to_v_at_any_scales() {
    let mut rng = SyntheticRng::new(80);
    for p in problems() {
        let mut ws = p.workspace();
        for _ in 0..5 {
            let scales: Vec<TermScale> = (0..p.num_constraints())
                .map(|_| TermScale { w: 10f64.powf(rng.range(-3.0, 2.0)), v: 10f64.powf(rng.range(-3.0, 2.0)) })
                .collect();
            let form = ConicForm::min_v_scaled(&p, &scales).unwrap();
            assert_eq!(form.term_scales, scales);
            let y = rng.vector(p.dim(), 6.0);
            assert_lift_attains_v(&form, &p, &y, &mut ws);
        }
    }
}

#[test]
fn balanced_scales_put_every_term_at_the_centre_of_its_cones() {
    let mut rng = SyntheticRng::new(81);
    let p = synthetic_problem(10, SyntheticShape::new(3, 1, 3, 6, 1e-3));
    let k = p.kappa();
    let mut ws = p.workspace();
    let mut sig = vec![0.0; p.num_constraints()];
    for _ in 0..5 {
        let y = rng.vector(p.dim(), 6.0);
        p.constraint_values(&y, &mut ws, &mut sig);
        let scales = ConicForm::term_scales_at(&p, &y).unwrap();
        for (sc, s) in scales.iter().zip(&sig) {
            assert_eq!(sc.w, (-s).max(k));
            assert_eq!(sc.v, (s + k).max(k));
        }
        let form = ConicForm::min_v_scaled(&p, &scales).unwrap();
        let x = form.lift(&p, &y).unwrap();
        for (j, v) in form.variables.iter().enumerate() {
            if let VariableRole::Barrier { constraint, part } = v.role {
                // v' = v/d = max(sigma + k, 0) / max(sigma + k, k): 1 for violated rows
                // (sigma >= 0), (sigma + k)/k in between, 0 inside Omega
                let s = sig[constraint];
                let vp = (s + k).max(0.0) / (s + k).max(k);
                let expect = match part {
                    BarrierPart::W | BarrierPart::Z => 1.0,
                    BarrierPart::T => 0.5,
                    BarrierPart::V => vp,
                    BarrierPart::R => vp * vp,
                };
                assert!((x[j] - expect).abs() <= 1e-12, "{} = {} (sigma {})", v.name, x[j], sig[constraint]);
            }
        }
        let v = p.value(&y, &mut ws);
        assert!((form.evaluate_objective(&x) - v).abs() <= 1e-11 * v.max(1.0));
    }
}

#[test]
fn bad_scales_are_typed_errors() {
    let p = synthetic_problem(12, SyntheticShape::new(1, 0, 1, 2, 0.0));
    let n = p.num_constraints();
    let ok = vec![TermScale::uniform(p.kappa()); n];
    assert!(ConicForm::min_v_scaled(&p, &ok).is_ok());
    assert!(ConicForm::min_v_scaled(&p, &ok[..n - 1]).is_err());
    for bad in [TermScale { w: 0.0, v: 1.0 }, TermScale { w: 1.0, v: -1.0 }, TermScale { w: f64::NAN, v: 1.0 }] {
        let mut s = ok.clone();
        s[1] = bad;
        assert!(ConicForm::min_v_scaled(&p, &s).is_err());
    }
    assert!(ConicForm::term_scales_at(&p, &DVector::zeros(3)).is_err());
    assert_eq!(TermScale::at_sigma(f64::NAN, 0.05), TermScale::uniform(0.05));
}

/// The lift of y is feasible (to 1e-9 of its largest entry), attains V(y) and carries y.
fn assert_lift_attains_v(
    form: &ConicForm,
    p: &InternalForceProblem,
    y: &DVector<f64>,
    ws: &mut handforce_problems::problem::CostWorkspace,
) {
    let x = form.lift(p, y).unwrap();
    let v = p.value(y, ws);
    let big = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    assert!(form.max_cone_violation(&x) <= 1e-9 * big, "{}", p.name());
    let c = form.evaluate_objective(&x);
    assert!((c - v).abs() <= 1e-10 * v.abs().max(1.0), "{}: conic {c} vs V {v}", p.name());
    assert_eq!(&form.extract_y(&x), y);
}

fn random_scales(rng: &mut SyntheticRng, n: usize) -> Vec<TermScale> {
    (0..n).map(|_| TermScale { w: 10f64.powf(rng.range(-3.0, 2.0)), v: 10f64.powf(rng.range(-3.0, 2.0)) }).collect()
}

#[test]
fn square_in_the_objective_is_the_same_program() {
    let mut rng = SyntheticRng::new(82);
    for p in problems() {
        let mut ws = p.workspace();
        let n = p.num_constraints();
        for trial in 0..5 {
            let scales = if trial == 0 { vec![TermScale::uniform(p.kappa()); n] } else { random_scales(&mut rng, n) };
            let cone = ConicForm::min_v_with(&p, &scales, SquareOfV::Cone).unwrap();
            let quad = ConicForm::min_v_with(&p, &scales, SquareOfV::Objective).unwrap();
            assert_eq!(cone, ConicForm::min_v_scaled(&p, &scales).unwrap());
            assert!(cone.P_diagonal.is_empty());
            // one variable (r'), three rows (its 3-dimensional cone) and one cone fewer per term
            assert_eq!(cone.num_vars() - quad.num_vars(), n, "{}", p.name());
            assert_eq!(cone.num_rows() - quad.num_rows(), 3 * n);
            assert_eq!(cone.cones.len() - quad.cones.len(), n);
            assert!(quad
                .variables
                .iter()
                .all(|v| !matches!(v.role, VariableRole::Barrier { part: BarrierPart::R, .. })));
            // the P entry of each v' is twice the cost of r' (= v'^2 at the optimum) in the cone form
            assert_eq!(quad.P_diagonal.len(), n);
            for &(j, pj) in &quad.P_diagonal {
                let VariableRole::Barrier { constraint, part: BarrierPart::V } = quad.variables[j].role else {
                    panic!("P entry on {}", quad.variables[j].name);
                };
                let r = cone
                    .variables
                    .iter()
                    .position(|v| v.role == VariableRole::Barrier { constraint, part: BarrierPart::R })
                    .unwrap();
                assert!((pj - 2.0 * cone.q[r]).abs() <= 1e-14 * pj.abs(), "{}", quad.variables[j].name);
            }
            for _ in 0..4 {
                let y = rng.vector(p.dim(), 6.0);
                assert_lift_attains_v(&quad, &p, &y, &mut ws);
            }
        }
    }
}

#[test]
fn sizes_follow_the_table() {
    // the rustdoc table of ConicForm, per piece: y, a norm per contact (and per contact
    // with moments), 4 variables / 9 rows / 2 cones per barrier term with the square in P
    for p in problems() {
        let e = p.dim();
        let n = p.num_constraints();
        let s = usize::from(p.norm_smoothing() > 0.0);
        let norms: usize = p.contacts().iter().map(|c| 1 + usize::from(!c.moment.is_empty())).sum();
        let norm_rows: usize = p
            .contacts()
            .iter()
            .map(|c| 1 + c.force.len() + s + if c.moment.is_empty() { 0 } else { 1 + c.moment.len() + s })
            .sum();
        let orthant = usize::from(n > 0);
        let quad = ConicForm::min_v_with(&p, &vec![TermScale::uniform(p.kappa()); n], SquareOfV::Objective).unwrap();
        assert_eq!(quad.num_vars(), e + norms + 4 * n, "{}", p.name());
        assert_eq!(quad.num_rows(), norm_rows + 9 * n);
        assert_eq!(quad.cones.len(), orthant + norms + 2 * n);
        let cone = ConicForm::min_v(&p).unwrap();
        assert_eq!(cone.num_vars(), e + norms + 5 * n);
        assert_eq!(cone.num_rows(), norm_rows + 12 * n);
        assert_eq!(cone.cones.len(), orthant + norms + 3 * n);
    }
}

#[test]
fn scaling_the_objective_scales_its_value() {
    let mut rng = SyntheticRng::new(83);
    let p = synthetic_problem(13, SyntheticShape::new(2, 1, 2, 4, 1e-3));
    let mut ws = p.workspace();
    let scales = random_scales(&mut rng, p.num_constraints());
    let base = ConicForm::min_v_with(&p, &scales, SquareOfV::Objective).unwrap();
    for factor in [1e-9, 0.25, 3.0, 1e7] {
        let mut f = base.clone();
        f.scale_objective(factor).unwrap();
        assert_eq!(f.objective_scale, factor);
        let y = rng.vector(p.dim(), 4.0);
        let x = f.lift(&p, &y).unwrap();
        let v = p.value(&y, &mut ws);
        assert!((f.evaluate_objective(&x) - factor * v).abs() <= 1e-10 * (factor * v).max(1e-300));
        // the constraints are untouched
        assert_eq!(f.A, base.A);
        assert_eq!(f.b, base.b);
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut f = base.clone();
        assert!(f.scale_objective(bad).is_err(), "factor {bad}");
        assert_eq!(f, base, "a refused factor changes nothing");
    }
}
