//! The cost evaluator against finite differences and against an independent evaluation of
//! eqs. (25)-(30) written from the paper's tables.

use handforce_problems::problem::instance::read_instance;
use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
use handforce_problems::InternalForceProblem;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// V written again from Table I/II and eq. (28)-(30) with phi = 1/(2 s^2): a second,
/// deliberately naive implementation.
fn naive_v(p: &InternalForceProblem, y: &DVector<f64>) -> f64 {
    naive_v_at(p, y, p.kappa())
}

/// [`naive_v`] with the barrier of margin `k` in place of the problem's kappa.
fn naive_v_at(p: &InternalForceProblem, y: &DVector<f64>, k: f64) -> f64 {
    let eps = p.norm_smoothing();
    let phi = |s: f64| {
        if s < -k {
            1.0 / (2.0 * s * s)
        } else {
            3.0 / (2.0 * k.powi(4)) * s * s + 4.0 / k.powi(3) * s + 3.0 / (k * k)
        }
    };
    let f = p.particular() + p.internal_basis() * y;
    let norm = |ix: &[usize]| (ix.iter().map(|&i| f[i] * f[i]).sum::<f64>() + eps * eps).sqrt();
    let mut v = 0.0;
    for c in p.contacts() {
        let nf = norm(&c.force);
        let fz = f[c.normal];
        let tors = match c.torsion_mu {
            Some(mt) if !c.moment.is_empty() => norm(&c.moment) / mt,
            _ => 0.0,
        };
        v += c.weights[0] * phi(nf - c.f_max);
        v += c.weights[1] * phi(-fz + c.f_min);
        v += c.weights[2] * phi(nf / (1.0 + c.mu * c.mu).sqrt() + tors - fz);
    }
    for t in p.tendons() {
        v += t.weights[0] * phi(f[t.index] - t.t_max);
        v += t.weights[1] * phi(-f[t.index] + t.t_min);
    }
    v
}

fn check_derivatives(p: &InternalForceProblem, y: &DVector<f64>) {
    let e = p.dim();
    let mut ws = p.workspace();
    let mut g = DVector::zeros(e);
    let mut h = DMatrix::zeros(e, e);
    let v = p.value_grad_hess(y, &mut ws, &mut g, &mut h);
    let v_naive = naive_v(p, y);
    assert!((v - v_naive).abs() <= 1e-12 * v.abs().max(1.0), "V {v} vs naive {v_naive}");
    assert!((p.value(y, &mut ws) - v).abs() <= 1e-14 * v.abs().max(1.0));
    // the evaluation without the Hessian: the same V and g (checked against differences below)
    let mut g1 = DVector::from_element(e, f64::NAN);
    let v1 = p.value_grad(y, &mut ws, &mut g1);
    assert!((v1 - v).abs() <= 1e-14 * v.abs().max(1.0), "value_grad V {v1} vs {v}");
    assert!((&g1 - &g).norm() <= 1e-13 * g.norm().max(1.0), "value_grad g {g1} vs {g}");
    let mut g2 = DVector::zeros(e);
    let mut h2 = DMatrix::zeros(e, e);
    for j in 0..e {
        let step = 1e-6 * (1.0 + y[j].abs());
        let mut yp = y.clone();
        yp[j] += step;
        let mut ym = y.clone();
        ym[j] -= step;
        let fd = (naive_v(p, &yp) - naive_v(p, &ym)) / (2.0 * step);
        let gs = g[j].abs().max(1.0);
        assert!((fd - g[j]).abs() <= 1e-5 * gs, "grad[{j}]: fd {fd} vs {}", g[j]);
        p.value_grad_hess(&yp, &mut ws, &mut g2, &mut h2);
        let gp = g2.clone();
        p.value_grad_hess(&ym, &mut ws, &mut g2, &mut h2);
        let col = (gp - &g2) / (2.0 * step);
        let hs = h.abs().max().max(1.0);
        for i in 0..e {
            assert!((col[i] - h[(i, j)]).abs() <= 1e-5 * hs, "hess[{i},{j}]: fd {} vs {}", col[i], h[(i, j)]);
        }
    }
    assert!((&h - h.transpose()).abs().max() <= 1e-10 * h.abs().max().max(1.0), "H symmetric");
}

#[test]
fn reference_instances_value_and_derivatives() {
    for f in ["reference-sphere3.json", "reference-sphere3-twisted.json"] {
        let inst = read_instance(&data(f)).unwrap();
        let r = inst.reference.as_ref().unwrap();
        let y = DVector::from_column_slice(&r.y);
        // V at the reference optimum equals the recorded optimum (computed outside handforce)
        let v = inst.problem.assess(&y).objective;
        assert!((v - r.objective).abs() <= 1e-9 * r.objective, "{f}: {v} vs {}", r.objective);
        check_derivatives(&inst.problem, &y);
        check_derivatives(&inst.problem, &DVector::zeros(inst.problem.dim()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn synthetic_derivatives(seed in 0u64..10_000, contacts in 1usize..4, moments in 0usize..3,
                             tendons in 0usize..5, free in 1usize..8, smooth in prop::bool::ANY,
                             scale in 0.0f64..3.0) {
        let shape = SyntheticShape { contacts, moments, tendons, free, norm_smoothing: if smooth { 1e-3 } else { 0.0 } };
        let p = synthetic_problem(seed, shape);
        // points both inside Omega and in the quadratic extension
        let y = DVector::from_fn(p.dim(), |i, _| scale * ((i as f64 * 1.7 + seed as f64).sin()));
        check_derivatives(&p, &y);
    }
}

/// The continuation barrier of `CostWorkspace::set_continuation`: V through it is V with
/// that kappa (the naive evaluation), never above the problem's V (the softer barrier lies
/// below), and exactly the problem's V, g and H where every margin exceeds it;
/// `last_min_margin` is the judge's smallest margin; a kappa that is not finite and
/// positive leaves the problem's barrier in place.
#[test]
fn continuation_barrier_is_softer_and_exact_inside() {
    for f in ["reference-sphere3.json", "reference-sphere3-twisted.json"] {
        let p = read_instance(&data(f)).unwrap().problem;
        let r = read_instance(&data(f)).unwrap().reference.unwrap();
        let y_star = DVector::from_column_slice(&r.y);
        let e = p.dim();
        let mut ws = p.workspace();
        for bad in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
            ws.set_continuation(Some(bad));
            assert_eq!(ws.continuation(), None, "{f}: kappa {bad}");
        }
        let margin_star = p.assess(&y_star).min_margin;
        assert!(margin_star > 2.0 * p.kappa(), "{f}: the optimum is inside ({margin_star})");
        for k in [0.5 * margin_star, 2.0 * p.kappa(), 10.0 * margin_star] {
            for (i, y) in [y_star.clone(), DVector::zeros(e), y_star.map(|v| 3.0 * v + 1.0)].iter().enumerate() {
                let mut plain = p.workspace();
                let (mut g0, mut h0) = (DVector::zeros(e), DMatrix::zeros(e, e));
                let v0 = p.value_grad_hess(y, &mut plain, &mut g0, &mut h0);
                let margin = p.assess(y).min_margin;
                assert_eq!(plain.last_min_margin(), margin, "{f} point {i}");
                ws.set_continuation(Some(k));
                assert_eq!(ws.continuation(), Some(k));
                let (mut g, mut h) = (DVector::zeros(e), DMatrix::zeros(e, e));
                let v = p.value_grad_hess(y, &mut ws, &mut g, &mut h);
                let naive = naive_v_at(&p, y, k);
                assert!((v - naive).abs() <= 1e-12 * naive.abs().max(1.0), "{f} point {i} k {k}: {v} vs {naive}");
                assert!(v <= v0 * (1.0 + 1e-15), "{f} point {i} k {k}: softer V {v} above V {v0}");
                assert_eq!(p.value(y, &mut ws), v, "{f} point {i}: value agrees with value_grad_hess");
                if margin > k {
                    assert_eq!((v, &g, &h), (v0, &g0, &h0), "{f} point {i} k {k}: inside, the problem's own");
                } else {
                    assert!(v < v0, "{f} point {i} k {k}: a margin below k ({margin}) makes V softer");
                }
                ws.set_continuation(None);
                assert_eq!(p.value(y, &mut ws), p.value(y, &mut plain), "{f} point {i}: off again");
            }
        }
    }
}

/// `tightest` names the rows with the smallest margins, computed here by hand for one point
/// contact at f = (0.3, 0, 2) N and one tendon at 1 N.
#[test]
fn tightest_limits_are_named_and_ordered() {
    use handforce_problems::{ContactLimits, ProblemData, Provenance, TendonLimits};
    let contact = ContactLimits {
        name: "pad".into(),
        force: vec![0, 1, 2],
        moment: vec![],
        normal: 2,
        mu: 0.5,
        torsion_mu: None,
        f_min: 1.0,
        f_max: 10.0,
        weights: [1.0; 3],
    };
    let tendon = TendonLimits { name: "t1".into(), index: 3, t_min: 0.1, t_max: 1.5, weights: [1.0; 2] };
    let p = InternalForceProblem::new(ProblemData {
        name: "tight".into(),
        particular: DVector::from_vec(vec![0.3, 0.0, 2.0, 1.0]),
        internal_basis: DMatrix::from_column_slice(4, 1, &[0.0, 0.0, 0.0, 1.0]),
        kappa: 0.01,
        norm_smoothing: 0.0,
        contacts: vec![contact],
        tendons: vec![tendon],
        provenance: Provenance::default(),
    })
    .unwrap();
    let y = DVector::zeros(1);
    let norm = (0.3f64 * 0.3 + 4.0).sqrt();
    // margins: friction fz - |f| / sqrt(1 + mu^2), max tension 0.5, min tension 0.9,
    // min normal 1.0, max force 10 - |f|
    let friction = 2.0 - norm / (1.0f64 + 0.25).sqrt();
    let t = p.tightest(&y, 3);
    let names: Vec<&str> = t.iter().map(|l| l.limit.as_str()).collect();
    assert_eq!(names, ["pad friction", "t1 max tension", "t1 min tension"]);
    assert!((t[0].margin_n - friction).abs() < 1e-12, "{}", t[0].margin_n);
    assert!((t[1].margin_n - 0.5).abs() < 1e-12);
    assert!((t[2].margin_n - 0.9).abs() < 1e-12);
    assert_eq!(p.tightest(&y, 99).len(), 5);
    assert!((p.tightest(&y, 5)[4].margin_n - (10.0 - norm)).abs() < 1e-12);
}

/// Every sigma and nu of `constraint_values`, and every barrier term of an evaluation, at its
/// place in the order of `constraint_kinds`, computed naively per constraint: with 1 to 9
/// tendons the tendons' lanes hold runs of four consecutive tendons (stored as one vector)
/// and shorter groups (stored lane by lane), and a mix-up of the places would leave V's sum
/// unchanged but not these.
#[test]
fn constraint_values_in_the_order_of_their_kinds() {
    use handforce_problems::problem::ConstraintKind;
    for tendons in 1..10 {
        let shape = SyntheticShape { contacts: 3, moments: 1, tendons, free: 4, norm_smoothing: 1e-3 };
        let p = synthetic_problem(17 + tendons as u64, shape);
        let y = DVector::from_fn(p.dim(), |i, _| 0.3 * (i as f64 * 1.3).cos());
        let f = p.particular() + p.internal_basis() * &y;
        let eps = p.norm_smoothing();
        let norm = |ix: &[usize]| (ix.iter().map(|&i| f[i] * f[i]).sum::<f64>() + eps * eps).sqrt();
        let naive: Vec<f64> = p
            .constraint_kinds()
            .iter()
            .map(|&(kind, owner)| match kind {
                ConstraintKind::MaxTension => f[p.tendons()[owner].index] - p.tendons()[owner].t_max,
                ConstraintKind::MinTension => -f[p.tendons()[owner].index] + p.tendons()[owner].t_min,
                ConstraintKind::MaxForce => norm(&p.contacts()[owner].force) - p.contacts()[owner].f_max,
                ConstraintKind::MinNormal => -f[p.contacts()[owner].normal] + p.contacts()[owner].f_min,
                ConstraintKind::Friction => {
                    let c = &p.contacts()[owner];
                    let tors = match c.torsion_mu {
                        Some(mt) if !c.moment.is_empty() => norm(&c.moment) / mt,
                        _ => 0.0,
                    };
                    norm(&c.force) / (1.0 + c.mu * c.mu).sqrt() + tors - f[c.normal]
                }
            })
            .collect();
        let mut ws = p.workspace();
        let mut sigma = vec![f64::NAN; p.num_constraints()];
        p.constraint_values(&y, &mut ws, &mut sigma);
        for (k, (s, n)) in sigma.iter().zip(&naive).enumerate() {
            assert!((s - n).abs() <= 1e-12 * n.abs().max(1.0), "{tendons} tendons, constraint {k}: {s} vs {n}");
        }
        // V from these values (the terms of value_grad in the same places) is V itself
        let mut g = DVector::zeros(p.dim());
        let v = p.value_grad(&y, &mut ws, &mut g);
        assert_eq!(p.value_at_constraints(&sigma, &mut ws).to_bits(), v.to_bits(), "{tendons} tendons");
    }
}
