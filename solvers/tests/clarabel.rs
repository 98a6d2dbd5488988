//! `clarabel-socp` and `clarabel-margin` against independent answers:
//! - golden: the two reference instances (CVXPY + Clarabel + Newton polish, outside handforce);
//! - random instances: the conic optimum equals V at the returned y (the form is exact, not
//!   a bound) and agrees with a damped Newton written here from `value_grad_hess`;
//! - closed forms: a one-tendon problem (midpoint, weighted point, narrow interval inside
//!   the quadratic extension) for both solvers;
//! - the rescaled forms (any positive term scales) have the same optimum, solved raw;
//! - a single uniformly scaled pass is enough on the reference instance;
//! - infeasible instances with a closed-form margin: `clarabel-margin` says Infeasible,
//!   `clarabel-socp` says Violated.

#![allow(non_snake_case)]

use std::path::PathBuf;

use clarabel::solver::IPSolver;
use handforce_problems::problem::conic::{ConicForm, TermScale};
use handforce_problems::problem::instance::read_instance;
use handforce_problems::{ContactLimits, ForceSolver, InternalForceProblem, Status, TendonLimits};
use handforce_solvers::clarabel::ClarabelMargin;
use handforce_solvers::clarabel::{ClarabelData, ClarabelSettings, ClarabelSocp, ClarabelSocpSettings};
use nalgebra::{DMatrix, DVector};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/tests/data").join(name)
}

#[path = "support/qp_problems.rs"]
mod qp_problems;
use qp_problems::{parts, synthetic_problem, SyntheticRng, SyntheticShape};

/// A problem from its parts with kappa = 0.05.
fn problem(
    name: &str,
    fp: DVector<f64>,
    E: DMatrix<f64>,
    eps: f64,
    contacts: Vec<ContactLimits>,
    tendons: Vec<TendonLimits>,
) -> InternalForceProblem {
    parts(name, fp, E, 0.05, eps, contacts, tendons).expect("valid problem")
}

/// Damped Newton on V with backtracking (Armijo), Cholesky with a diagonal shift if needed:
/// an independent exact solver for the comparison (stops when the decrement is ~1e-14 V).
fn newton(p: &InternalForceProblem, y0: DVector<f64>) -> DVector<f64> {
    let e = p.dim();
    let mut ws = p.workspace();
    let mut g = DVector::zeros(e);
    let mut H = DMatrix::zeros(e, e);
    let mut y = y0;
    for _ in 0..200 {
        let v = p.value_grad_hess(&y, &mut ws, &mut g, &mut H);
        let mut shift = 0.0;
        let d = loop {
            let mut Hs = H.clone();
            for i in 0..e {
                Hs[(i, i)] += shift;
            }
            if let Some(ch) = Hs.cholesky() {
                break -ch.solve(&g);
            }
            shift = if shift == 0.0 { 1e-10 * H.diagonal().amax().max(1.0) } else { 10.0 * shift };
        };
        let dec = -g.dot(&d);
        if dec <= 1e-15 * v.max(1e-300) {
            break;
        }
        let mut step = 1.0;
        loop {
            let yt = &y + step * &d;
            if p.value(&yt, &mut ws) <= v - 1e-4 * step * dec || step < 1e-12 {
                y = yt;
                break;
            }
            step *= 0.5;
        }
    }
    y
}

fn tendon(name: &str, index: usize, t_min: f64, t_max: f64, weights: [f64; 2]) -> TendonLimits {
    TendonLimits { name: name.into(), index, t_min, t_max, weights }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn y_close(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}

#[test]
fn golden_reference_instances() {
    for file in ["reference-sphere3.json", "reference-sphere3-twisted.json"] {
        let inst = read_instance(&data(file)).expect("reference instance loads");
        let reference = inst.reference.expect("reference_optimum present");
        let p = &inst.problem;
        let mut solver = ClarabelSocp::default();
        let sol = solver.solve(p, None);
        assert_eq!(sol.status, Status::Optimal, "{file}");
        let r = rel(sol.objective, reference.objective);
        assert!(r <= 1e-7, "{file}: V {} vs reference {} (rel {r:e})", sol.objective, reference.objective);
        let yref = DVector::from_vec(reference.y.clone());
        let dy = y_close(&sol.y, &yref);
        assert!(dy <= 1e-5, "{file}: y off by {dy:e} relative");
        // the conic optimum is V itself, not a bound on it
        let c = solver.last_info().unwrap().primal_objective;
        assert!(rel(c, sol.objective) <= 1e-7, "{file}: conic {c} vs V(y) {}", sol.objective);
        assert!(sol.iterations > 0 && sol.solve_seconds >= 0.0 && sol.setup_seconds >= 0.0);
    }
}

#[test]
fn golden_margins_are_positive_and_certified() {
    for file in ["reference-sphere3.json", "reference-sphere3-twisted.json"] {
        let p = read_instance(&data(file)).unwrap().problem;
        let mut m = ClarabelMargin::default();
        let out = m.solve_margin(&p);
        let s = out.margin.expect("margin converged");
        assert_eq!(m.last_margin(), Some(s));
        assert_eq!(out.solution.status, Status::Optimal, "{file}");
        // certified: the returned y achieves the margin, and it beats the min-V point's margin
        assert!((out.solution.min_margin - s).abs() <= 1e-7 * s.max(1.0), "{file}: {} vs {s}", out.solution.min_margin);
        let v = ClarabelSocp::default().solve(&p, None);
        assert!(s >= v.min_margin - 1e-8, "{file}: max margin {s} below min-V point's {}", v.min_margin);
        assert!(s > p.kappa(), "{file}: Omega should be nonempty");
    }
}

#[test]
fn random_instances_match_newton_and_the_conic_value_is_v() {
    let cases = [
        synthetic_problem(11, SyntheticShape::new(3, 1, 0, 6, 1e-3)),
        synthetic_problem(12, SyntheticShape::new(3, 1, 0, 5, 1e-2)),
        synthetic_problem(13, SyntheticShape::new(2, 0, 3, 4, 1e-3)),
        synthetic_problem(14, SyntheticShape::new(0, 0, 4, 2, 0.0)),
        synthetic_problem(15, SyntheticShape::new(2, 0, 2, 5, 0.0)),
        synthetic_problem(16, SyntheticShape::new(2, 1, 2, 5, 1e-3)),
        synthetic_problem(17, SyntheticShape::new(3, 0, 0, 6, 0.0)),
    ];
    for p in &cases {
        let mut solver = ClarabelSocp::default();
        let sol = solver.solve(p, None);
        assert!(matches!(sol.status, Status::Optimal | Status::Violated), "{}: {:?}", p.name(), sol.status);
        let c = solver.last_info().unwrap().primal_objective;
        // the certificate's measure: relative to max(1, |V|)
        assert!(
            (c - sol.objective).abs() <= 1e-8 * sol.objective.abs().max(1.0),
            "{}: conic {c} vs V(y) {}",
            p.name(),
            sol.objective
        );
        let yn = newton(p, DVector::zeros(p.dim()));
        let vn = p.value(&yn, &mut p.workspace());
        assert!(rel(sol.objective, vn) <= 1e-7, "{}: clarabel {} vs newton {vn}", p.name(), sol.objective);
        // a certified 1e-8 gap in V pins y only to about sqrt(1e-8 / curvature): 1e-5 on most
        // instances, 1.5e-5 on synthetic/14, whose V is flat along one direction
        let dy = y_close(&sol.y, &yn);
        assert!(dy <= 3e-5, "{}: y off by {dy:e}", p.name());
    }
}

#[test]
fn plain_norms_with_moments_the_conic_value_is_v() {
    // eps = 0 with moments: ||m|| is nonsmooth at 0, so no Newton comparison; the conic
    // optimum must still equal V at its own y, and no nearby y may do better.
    for seed in [21, 22] {
        let p = synthetic_problem(seed, SyntheticShape::new(3, 1, 1, 6, 0.0));
        let mut solver = ClarabelSocp::default();
        let sol = solver.solve(&p, None);
        assert!(matches!(sol.status, Status::Optimal | Status::Violated));
        let c = solver.last_info().unwrap().primal_objective;
        assert!(rel(c, sol.objective) <= 1e-8, "conic {c} vs V(y) {}", sol.objective);
        let mut ws = p.workspace();
        let mut rng = SyntheticRng::new(seed);
        for _ in 0..50 {
            let d = DVector::from_fn(p.dim(), |_, _| rng.range(-1.0, 1.0)) * 1e-3;
            let v = p.value(&(&sol.y + d), &mut ws);
            assert!(v >= sol.objective * (1.0 - 1e-9), "a neighbour does better: {v} < {}", sol.objective);
        }
    }
}

/// One tendon, fbar = t0 + y: V(y) = w1 phi(t - t_max) + w2 phi(t_min - t).
fn one_tendon(t0: f64, t_min: f64, t_max: f64, w: [f64; 2]) -> InternalForceProblem {
    problem(
        "one-tendon",
        DVector::from_vec(vec![t0]),
        DMatrix::from_element(1, 1, 1.0),
        0.0,
        vec![],
        vec![tendon("t", 0, t_min, t_max, w)],
    )
}

/// eqs. (28)-(29) as printed (with the 1/(2 s^2) erratum), written here independently.
fn phi(s: f64, k: f64) -> f64 {
    if s < -k {
        0.5 / (s * s)
    } else {
        1.5 / k.powi(4) * s * s + 4.0 / k.powi(3) * s + 3.0 / (k * k)
    }
}

#[test]
fn one_tendon_closed_forms() {
    let k = 0.05;
    // equal weights: the midpoint, V* = 2 phi(-(t_max - t_min)/2), margin (t_max - t_min)/2;
    // the narrow interval puts both rows in the quadratic extension (half-width < kappa).
    for &(t0, t_min, t_max) in &[(1.0, 0.1, 5.0), (0.3, 0.1, 0.16), (7.0, 2.0, 2.5)] {
        let p = one_tendon(t0, t_min, t_max, [1.0, 1.0]);
        let mid = 0.5 * (t_min + t_max);
        let half = 0.5 * (t_max - t_min);
        let sol = ClarabelSocp::default().solve(&p, None);
        assert!((sol.y[0] - (mid - t0)).abs() <= 1e-6, "y {} vs {}", sol.y[0], mid - t0);
        assert!(rel(sol.objective, 2.0 * phi(-half, k)) <= 1e-9, "V {} vs {}", sol.objective, 2.0 * phi(-half, k));
        let mut m = ClarabelMargin::default();
        let out = m.solve_margin(&p);
        assert!((out.margin.unwrap() - half).abs() <= 1e-7, "margin {:?} vs {half}", out.margin);
        assert!((out.solution.y[0] - (mid - t0)).abs() <= 1e-6);
        assert_eq!(out.solution.status, Status::Optimal);
    }
    // unequal weights, both rows inside Omega: w1/(t_max - t)^3 = w2/(t - t_min)^3
    let (t_min, t_max, w1, w2) = (0.1, 5.0, 1.0f64, 8.0f64);
    let c = (w2 / w1).powf(1.0 / 3.0);
    let t = (t_min + c * t_max) / (1.0 + c);
    let p = one_tendon(1.0, t_min, t_max, [w1, w2]);
    let sol = ClarabelSocp::default().solve(&p, None);
    assert!((sol.y[0] + 1.0 - t).abs() <= 1e-6, "t {} vs {t}", sol.y[0] + 1.0);
    let vstar = w1 * phi(t - t_max, k) + w2 * phi(t_min - t, k);
    assert!(rel(sol.objective, vstar) <= 1e-9);
}

#[test]
fn infeasible_contact_force_above_f_max() {
    // f_p demands ||f|| = 20 > f_max = 10 and y only moves f_x, which can only add to ||f||:
    // s* = f_max - ||(0, 0, 20, eps)|| (the max-force row binds; friction allows s <= 4.4).
    let eps = 1e-3;
    let c = ContactLimits {
        name: "c".into(),
        force: vec![0, 1, 2],
        moment: vec![3],
        normal: 2,
        mu: 0.8,
        torsion_mu: Some(0.005),
        f_min: 0.1,
        f_max: 10.0,
        weights: [1.0, 1.0, 1.0],
    };
    let E = DMatrix::from_column_slice(4, 1, &[1.0, 0.0, 0.0, 0.0]);
    let p = problem("overload", DVector::from_vec(vec![0.0, 0.0, 20.0, 0.0]), E, eps, vec![c], vec![]);
    let mut m = ClarabelMargin::default();
    let out = m.solve_margin(&p);
    assert_eq!(out.solution.status, Status::Infeasible);
    let expect = 10.0 - (400.0f64 + eps * eps).sqrt();
    assert!((out.margin.unwrap() - expect).abs() <= 1e-7, "margin {:?} vs {expect}", out.margin);
    assert_eq!(m.solve(&p, None).status, Status::Infeasible);
    let sol = ClarabelSocp::default().solve(&p, None);
    assert_eq!(sol.status, Status::Violated);
    assert!(sol.y[0].abs() <= 1e-5, "min V keeps f_x = 0, got {}", sol.y[0]);
}

#[test]
fn infeasible_two_tendons_on_one_tension() {
    // two tendons bound to the same fbar entry: t <= 1 and t >= 2 -> s* = (1 - 2)/2 = -0.5
    // (their outer rows t >= -2, t <= 5 keep the pair symmetric about t = 1.5)
    let p = problem(
        "clash",
        DVector::from_vec(vec![1.5, 0.7]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
        0.0,
        vec![],
        vec![
            tendon("a", 0, -2.0, 1.0, [1.0, 1.0]),
            tendon("b", 0, 2.0, 5.0, [1.0, 1.0]),
            tendon("c", 1, 0.1, 5.0, [1.0, 1.0]),
        ],
    );
    let mut m = ClarabelMargin::default();
    let out = m.solve_margin(&p);
    assert_eq!(out.solution.status, Status::Infeasible);
    assert!((out.margin.unwrap() + 0.5).abs() <= 1e-7, "margin {:?}", out.margin);
    let sol = ClarabelSocp::default().solve(&p, None);
    assert_eq!(sol.status, Status::Violated);
    // V is symmetric about t = 1.5 in the clashing pair: the min-V tension is there
    assert!((sol.fbar[0] - 1.5).abs() <= 1e-6, "t = {}", sol.fbar[0]);
}

#[test]
fn no_constraints() {
    let p = problem("free", DVector::from_vec(vec![1.0]), DMatrix::from_element(1, 1, 1.0), 0.0, vec![], vec![]);
    let sol = ClarabelSocp::default().solve(&p, None);
    assert_eq!(sol.status, Status::Optimal);
    assert_eq!(sol.objective, 0.0);
    let mut m = ClarabelMargin::default();
    assert_eq!(m.solve(&p, None).status, Status::NumericalError);
    assert_eq!(m.last_margin(), None);
}

#[test]
fn a_direction_no_constraint_sees_is_harmless() {
    // fbar[1] belongs to no contact or tendon, so y[1] is free: V does not depend on it and
    // the conic form has an empty column. Both solvers must still converge.
    let p = problem(
        "free-direction",
        DVector::from_vec(vec![1.0, 0.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
        0.0,
        vec![],
        vec![tendon("t", 0, 0.1, 5.0, [1.0, 1.0])],
    );
    let sol = ClarabelSocp::default().solve(&p, None);
    assert_eq!(sol.status, Status::Optimal);
    assert!((sol.fbar[0] - 2.55).abs() <= 1e-6, "t = {}", sol.fbar[0]);
    assert!(sol.y[1].is_finite());
    let mut m = ClarabelMargin::default();
    let out = m.solve_margin(&p);
    assert_eq!(out.solution.status, Status::Optimal);
    assert!((out.margin.unwrap() - 2.45).abs() <= 1e-7);
}

#[test]
fn term_scales_do_not_change_the_optimum() {
    // Solve the rescaled form directly (no passes, no certificate) at random scales: a wrong
    // coefficient in the scaled algebra would move the optimum away from Newton's.
    let p = synthetic_problem(31, SyntheticShape::new(2, 1, 2, 5, 1e-3));
    let yn = newton(&p, DVector::zeros(p.dim()));
    let vn = p.value(&yn, &mut p.workspace());
    let mut rng = SyntheticRng::new(31);
    for _ in 0..3 {
        let scales: Vec<TermScale> = (0..p.num_constraints())
            .map(|_| TermScale { w: p.kappa() * rng.range(0.5, 20.0), v: p.kappa() * rng.range(0.5, 20.0) })
            .collect();
        let form = ConicForm::min_v_scaled(&p, &scales).unwrap();
        let settings = ClarabelSettings::default().with_tolerance(1e-9).to_clarabel();
        let mut solver = ClarabelData::new(&form).solver(settings).unwrap();
        solver.solve();
        let x = &solver.solution.x;
        let y = form.extract_y(x);
        let v = p.value(&y, &mut p.workspace());
        assert!(rel(v, vn) <= 1e-7, "V {v} vs newton {vn}");
        assert!(rel(solver.solution.obj_val, vn) <= 1e-6, "conic {} vs newton {vn}", solver.solution.obj_val);
    }
}

#[test]
fn one_uniform_pass_suffices_on_the_reference() {
    let inst = read_instance(&data("reference-sphere3.json")).unwrap();
    let reference = inst.reference.unwrap();
    let settings = ClarabelSocpSettings { max_rescales: 0, ..ClarabelSocpSettings::default() };
    let mut solver = ClarabelSocp::new(settings).unwrap();
    let sol = solver.solve(&inst.problem, None);
    assert_eq!(sol.status, Status::Optimal);
    assert_eq!(solver.last_info().unwrap().passes, 1);
    assert!(rel(sol.objective, reference.objective) <= 1e-7);
    // the default runs an estimate and at least one rescaled pass
    let mut solver = ClarabelSocp::default();
    let sol = solver.solve(&inst.problem, None);
    assert_eq!(sol.status, Status::Optimal);
    assert!(solver.last_info().unwrap().passes >= 2);
}

/// When Clarabel cannot run (here: the max-margin program of a problem without any
/// constraint has no finite optimum, so its conic form is refused), the solve ends
/// `numerical_error` and the report says why instead of a bare failure.
#[test]
fn a_refusal_is_reported_with_its_reason() {
    let p = problem("free", DVector::from_vec(vec![1.0, 2.0]), DMatrix::identity(2, 2), 0.0, vec![], vec![]);
    let mut margin = ClarabelMargin::default();
    let sol = margin.solve(&p, None);
    assert_eq!(sol.status, Status::NumericalError);
    let report = margin.last_info().expect("a report of the refused run");
    assert!(report.status.is_none());
    let why = report.refusal.as_deref().expect("a reason");
    assert!(why.starts_with("the max-margin conic form: ") && why.contains("no constraints"), "{why}");
}

#[test]
fn bad_clarabel_settings_are_refused_when_the_solver_is_built() {
    use handforce_solvers::clarabel::{ClarabelMargin, ClarabelMarginSettings, ClarabelSettings};
    let bad = ClarabelSettings { tol_gap_rel: -1.0, ..ClarabelSettings::default() };
    let err = ClarabelSocp::new(ClarabelSocpSettings { clarabel: bad, ..Default::default() }).unwrap_err();
    assert_eq!(err.field, "tol_gap_rel");
    let err =
        ClarabelSocp::new(ClarabelSocpSettings { estimate_tolerance: f64::NAN, ..Default::default() }).unwrap_err();
    assert_eq!(err.field, "estimate_tolerance");
    let err = ClarabelMargin::new(ClarabelMarginSettings { infeasibility_tolerance: -1.0, ..Default::default() })
        .unwrap_err();
    assert_eq!(err.field, "infeasibility_tolerance");
    let bad = ClarabelSettings { max_step_fraction: 0.0, ..ClarabelSettings::default() };
    assert!(ClarabelMargin::new(ClarabelMarginSettings { clarabel: bad, ..Default::default() }).is_err());
    // the defaults and the tolerance knob's settings are valid
    assert!(ClarabelSocp::new(ClarabelSocpSettings::default()).is_ok());
    let r = handforce_solvers::registry::Registry::builtin();
    for name in ["clarabel-socp", "clarabel-margin", "clarabel-qp"] {
        assert!(r.create_at(name, 1e-4).is_ok() && r.create_at(name, 0.0).is_err(), "{name}");
    }
}
