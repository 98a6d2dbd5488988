//! Tests of the OSQP QP baseline (`osqp-qp`, feature `osqp`).
//!
//! What is checked, and against what (the formulation alone: `qp_formulation.rs`):
//! - every QP-feasible point, for both force bounds, keeps every true constraint with margin
//!   kappa (the problem's own evaluator, `assess`), at random points around the optimum;
//! - optimality: a KKT certificate checked here (stationarity, signs, complementarity),
//!   the QP objective against Clarabel on the same QP, closed forms for tendon-only problems;
//! - statuses: a QP-infeasible instance whose true problem is feasible maps to
//!   `numerical_error` (not `infeasible`), bad settings, e = 0, warm start and reuse.
#![cfg(feature = "osqp")]
#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::{ContactLimits, ForceSolver, InternalForceProblem, Status};
use handforce_solvers::qp::osqp::{OsqpQp, OsqpQpSettings, QpInfo, QpStatus};
use handforce_solvers::qp::{ForceBound, PolyhedralQp, QpError, QpFormulation, QpObjective};

// ---------------------------------------------------------------- helpers

#[path = "support/qp_problems.rs"]
mod qp_problems;
use qp_problems::*;

/// Settings for closed-form and cross-solver checks: tight tolerances (the defaults stop at
/// 1e-4, module docs of `qp::osqp`), room for the almost linear objectives.
/// The almost linear objectives run as before the mid-range default: Ruiz scaling off
/// (it slowed them, module docs), eps 1e-7.
fn precise(objective: QpObjective) -> OsqpQpSettings {
    let formulation = QpFormulation { objective, ..Default::default() };
    let base = OsqpQpSettings { formulation, max_iter: 20_000, ..Default::default() };
    match objective {
        QpObjective::MidRange => base.with_tolerance(1e-8),
        _ => OsqpQpSettings { scaling_iterations: None, ..base.with_tolerance(1e-7) },
    }
}

fn solve(settings: OsqpQpSettings, p: &InternalForceProblem) -> (handforce_problems::Solution, QpInfo) {
    OsqpQp::new(settings).expect("valid settings").solve_with_info(p, None)
}

// ---------------------------------------------------------------- the polyhedron

#[test]
fn every_qp_feasible_point_keeps_the_true_margin() {
    let mut rng = SyntheticRng::new(11);
    // (problem, centre of the samples): the QP optimum when OSQP solves it (samples straddle
    // the boundary), and for the E = I problems also a deep interior point.
    let mut problems = vec![reference("reference-sphere3.json"), reference("reference-sphere3-twisted.json")];
    problems.extend((0..4).map(|s| {
        synthetic_problem(100 + s, SyntheticShape::new(3, (s % 3) as usize, 2 * s as usize, 4 + s as usize, 1e-3))
    }));
    let free: Vec<_> = (0..3).map(|s| free_problem(150 + s, 2, s as usize, 1, 1e-3)).collect();
    for force_bound in [ForceBound::InscribedPyramid, ForceBound::OneNorm] {
        let formulation = QpFormulation { force_bound, ..Default::default() };
        let mut centres = Vec::new();
        for p in problems.iter().chain(free.iter()) {
            let (sol, rep) = solve(OsqpQpSettings { formulation, ..Default::default() }, p);
            if rep.status == QpStatus::Solved {
                centres.push((p, sol.y, [1e-3, 1e-2, 0.1, 0.5]));
            }
        }
        for p in &free {
            centres.push((p, free_interior(p), [0.5, 1.0, 2.0, 4.0]));
        }
        let mut feasible = 0;
        for (p, centre, radii) in centres {
            let qp = PolyhedralQp::build(p, &formulation).unwrap();
            for k in 0..1000 {
                let y = &centre * rng.range(0.9, 1.5) + rng.vector(p.dim(), radii[k % 4]);
                if qp.max_row_violation(&y) == 0.0 {
                    feasible += 1;
                    let a = p.assess(&y);
                    assert!(
                        a.min_margin >= p.kappa() - 1e-9,
                        "{} ({force_bound:?}): QP-feasible y = {y} has true margin {} < kappa {}",
                        p.name(),
                        a.min_margin,
                        p.kappa()
                    );
                }
            }
        }
        assert!(feasible > 500, "{force_bound:?}: only {feasible} QP-feasible samples");
    }
}

// ---------------------------------------------------------------- optimality

#[test]
fn reference_instances_solve_with_margin_and_a_valid_kkt_certificate() {
    for name in ["reference-sphere3.json", "reference-sphere3-twisted.json"] {
        let p = reference(name);
        let (sol, rep) = solve(OsqpQpSettings::default(), &p);
        assert_eq!(rep.status, QpStatus::Solved, "{name}");
        assert_eq!(sol.status, Status::Optimal, "{name}");
        assert_eq!(sol.solver, "osqp-qp");
        assert!(sol.min_margin >= p.kappa() - 1e-6, "{name}: margin {}", sol.min_margin);
        assert_eq!(sol.objective, p.assess(&sol.y).objective, "objective is V(y)");
        let qp = PolyhedralQp::build(&p, &QpFormulation::default()).unwrap();
        assert_kkt(&qp, &sol.y, rep.duals.as_ref().unwrap(), 1e-6);
        let J = rep.objective.unwrap();
        assert!((J - qp.objective(&sol.y)).abs() < 1e-12);
        let (status, _, J_ref) = clarabel_qp(&qp);
        assert_eq!(status, clarabel::solver::SolverStatus::Solved);
        assert!((J - J_ref).abs() <= 1e-6 * (1.0 + J_ref.abs()), "{name}: OSQP J = {J}, Clarabel J = {J_ref}");
        // The QP minimiser is a feasible point of the barrier problem, so V there is no
        // smaller than the true min V recorded in the file.
        let (_, y_ref) = reference_with_optimum(name);
        assert!(sol.objective >= p.assess(&y_ref).objective);
    }
}

#[test]
fn random_instances_agree_with_clarabel_on_status_and_objective() {
    use clarabel::solver::SolverStatus as C;
    // The strongly convex objectives. Minimum squeezing (almost an LP) is checked by its
    // closed forms; on these random instances ADMM with a fixed rho interval needs more than
    // 20000 iterations for it (random/204), which is why it is no longer the default.
    for objective in [QpObjective::MidRange, QpObjective::MinForceNorm] {
        let settings = precise(objective);
        let formulation = settings.formulation;
        let (mut solved, mut infeasible) = (0, 0);
        for seed in 0..10u64 {
            let p = synthetic_problem(
                200 + seed,
                SyntheticShape::new(
                    3 + (seed % 2) as usize,
                    (seed % 3) as usize,
                    (seed % 4) as usize,
                    3 + (seed % 5) as usize,
                    1e-3,
                ),
            );
            let qp = PolyhedralQp::build(&p, &formulation).unwrap();
            let (sol, rep) = solve(settings, &p);
            let (status, _, J_ref) = clarabel_qp(&qp);
            match rep.status {
                QpStatus::Solved => {
                    solved += 1;
                    assert_eq!(status, C::Solved, "{}", p.name());
                    let J = rep.objective.unwrap();
                    assert!(
                        (J - J_ref).abs() <= 1e-6 * (1.0 + J_ref.abs()),
                        "{} {objective:?}: {J} vs {J_ref}",
                        p.name()
                    );
                    assert_kkt(&qp, &sol.y, rep.duals.as_ref().unwrap(), 1e-6);
                    assert!(sol.min_margin >= p.kappa() - 1e-6);
                }
                QpStatus::PrimalInfeasible => {
                    infeasible += 1;
                    assert!(
                        matches!(status, C::PrimalInfeasible | C::AlmostPrimalInfeasible),
                        "{}: Clarabel {status:?}",
                        p.name()
                    );
                    assert_eq!(sol.status, Status::NumericalError);
                }
                other => panic!("{} {objective:?}: unexpected {other:?}", p.name()),
            }
        }
        assert!(solved >= 5, "{objective:?}: solved {solved}, infeasible {infeasible}");
    }
}

#[test]
fn single_free_contact_matches_its_closed_form() {
    // f = f_p + y (E = I), point contact, eps = 0, f_max = 10 N. The friction rows at f_t = 0
    // give (1 - alpha) f_z >= kappa, the min-normal row f_z >= f_min + kappa. Minimum squeezing
    // and minimum norm want f_z as small as the rows allow, so
    // f* = (0, 0, max(f_min + kappa, kappa / (1 - alpha))); mid-range wants f_t = 0 and f_z at
    // the middle of [f_min, f_max] when the rows allow it, as they do here.
    for (mu, f_min) in [(0.8, 0.1), (0.3, 0.1), (0.8, 0.5)] {
        let kappa = 0.05;
        let c = point_contact(mu, f_min);
        let p = problem(vec![0.2, -0.1, 3.0], DMatrix::identity(3, 3), kappa, vec![c], vec![]);
        let alpha = 1.0 / (1.0f64 + mu * mu).sqrt();
        let lowest = (f_min + kappa).max(kappa / (1.0 - alpha));
        let middle = 0.5 * (f_min + 10.0);
        assert!(middle > lowest);
        for objective in [QpObjective::MidRange, QpObjective::MinSqueezing, QpObjective::MinForceNorm] {
            let fz = if objective == QpObjective::MidRange { middle } else { lowest };
            let (sol, rep) = solve(precise(objective), &p);
            assert_eq!(rep.status, QpStatus::Solved);
            assert!((sol.fbar[2] - fz).abs() < 1e-6, "mu {mu} {objective:?}: f = {} expected f_z = {fz}", sol.fbar);
            // f_t = 0 is forced when friction decides f_z, and chosen by the minimum norm and
            // mid-range objectives always; squeezing alone leaves f_t free when the
            // min-normal row decides.
            let friction_decides = kappa / (1.0 - alpha) > f_min + kappa;
            if friction_decides || objective != QpObjective::MinSqueezing {
                assert!(
                    sol.fbar[0].abs() < 1e-6 && sol.fbar[1].abs() < 1e-6,
                    "mu {mu} {objective:?}: f = {}",
                    sol.fbar
                );
            }
        }
    }
}

#[test]
fn tendon_only_problems_match_closed_forms() {
    let kappa = 0.05;
    let squeezing = precise(QpObjective::MinSqueezing);
    let mid = precise(QpObjective::MidRange);
    // One tendon, t = 2 + y on [t_min + kappa, t_max - kappa] = [0.15, 19.95]: min t^2/2 gives
    // t = t_min + kappa; mid-range gives the middle, 10.05, where J = 0.
    let p = problem(vec![2.0], DMatrix::from_element(1, 1, 1.0), kappa, vec![], vec![tendon(0, 0.1, 20.0)]);
    let (sol, rep) = solve(squeezing, &p);
    assert_eq!(sol.status, Status::Optimal);
    assert!((sol.fbar[0] - 0.15).abs() < 1e-7, "t = {}", sol.fbar[0]);
    assert!((sol.min_margin - kappa).abs() < 1e-7);
    assert!((rep.objective.unwrap() - 0.5 * 0.15f64.powi(2)).abs() < 1e-7);
    let (sol, rep) = solve(mid, &p);
    assert_eq!(sol.status, Status::Optimal);
    assert!((sol.fbar[0] - 10.05).abs() < 1e-6, "t = {}", sol.fbar[0]);
    // J = (reg / 2) y^2 there, y = 8.05
    assert!((rep.objective.unwrap() - 0.5e-9 * 8.05f64.powi(2)).abs() < 1e-9, "J = {:?}", rep.objective);

    // Two tendons pulling against each other: t1 = a + y, t2 = b - y. With weights w_i and
    // targets c_i, the unconstrained minimiser of (w0 (a + y - c0)^2 + w1 (b - y - c1)^2
    // + reg y^2)/2 is y = (w0 (c0 - a) + w1 (b - c1)) / (w0 + w1 + reg): w = 1, c = 0 for
    // squeezing, w = 1/r^2 and c the middle of each range for mid-range. The QP answer is its
    // clamp to the interval where both tensions stay within [t_min + kappa, t_max - kappa].
    let E = DMatrix::from_column_slice(2, 1, &[1.0, -1.0]);
    let reg = 1e-9;
    // (a, b, t_max of tendon 0, t_max of tendon 1): interior, clamped above, clamped below.
    for (a, b, m0, m1) in [(1.0, 5.0, 20.0, 20.0), (1.0, 9.0, 3.0, 20.0), (6.0, 0.5, 20.0, 2.0)] {
        let p = problem(vec![a, b], E.clone(), kappa, vec![], vec![tendon(0, 0.1, m0), tendon(1, 0.1, m1)]);
        let lo = (0.1 + kappa - a).max(b - (m1 - kappa));
        let hi = (m0 - kappa - a).min(b - (0.1 + kappa));
        assert!(lo < hi);
        let (r0, r1) = (0.5 * (m0 - 0.1), 0.5 * (m1 - 0.1));
        let (c0, c1) = (0.5 * (m0 + 0.1), 0.5 * (m1 + 0.1));
        let (w0, w1) = (1.0 / (r0 * r0), 1.0 / (r1 * r1));
        let cases = [
            (squeezing, ((b - a) / (2.0 + reg)).clamp(lo, hi)),
            (mid, ((w0 * (c0 - a) + w1 * (b - c1)) / (w0 + w1 + reg)).clamp(lo, hi)),
        ];
        for (settings, expected) in cases {
            let (sol, rep) = solve(settings, &p);
            assert_eq!(rep.status, QpStatus::Solved, "a = {a}, b = {b}");
            assert!(
                (sol.y[0] - expected).abs() < 1e-6,
                "a = {a}, b = {b} {:?}: y = {} expected {expected}",
                settings.formulation.objective,
                sol.y[0]
            );
        }
    }
}

// ---------------------------------------------------------------- statuses and plumbing

#[test]
fn qp_infeasible_but_truly_feasible_is_not_reported_infeasible() {
    // With the 1-norm bound the reference instance's QP is infeasible, while its recorded
    // optimum satisfies every true constraint with margin > kappa: QP infeasibility certifies
    // nothing about the problem, so the status is numerical_error, never infeasible.
    let (p, y_ref) = reference_with_optimum("reference-sphere3.json");
    assert!(p.assess(&y_ref).min_margin > p.kappa());
    let settings = OsqpQpSettings {
        formulation: QpFormulation { force_bound: ForceBound::OneNorm, ..Default::default() },
        ..Default::default()
    };
    let mut solver = OsqpQp::new(settings).expect("valid settings");
    let sol = solver.solve(&p, None);
    let rep = solver.last_info().unwrap();
    assert_eq!(rep.status, QpStatus::PrimalInfeasible);
    assert!(rep.status.qp_infeasible());
    assert_eq!(sol.status, Status::NumericalError);
    assert_eq!(sol.y, DVector::zeros(p.dim()), "no point: y = 0 (fbar = f_p)");
    // With a start, the start is handed back.
    let sol = solver.solve(&p, Some(&y_ref));
    assert_eq!(sol.status, Status::NumericalError);
    assert_eq!(sol.y, y_ref);

    // A tendon whose range is narrower than 2 kappa: the QP is infeasible, the true limits are not.
    let p = problem(vec![1.0], DMatrix::from_element(1, 1, 1.0), 0.05, vec![], vec![tendon(0, 1.0, 1.06)]);
    assert_eq!(p.assess(&DVector::from_element(1, 0.03)).max_violation, 0.0);
    let (sol, rep) = solve(OsqpQpSettings::default(), &p);
    assert_eq!(rep.status, QpStatus::PrimalInfeasible);
    assert_eq!(sol.status, Status::NumericalError);
}

#[test]
fn no_free_parameter_is_checked_directly() {
    let ok = problem(vec![3.0], DMatrix::zeros(1, 0), 0.05, vec![], vec![tendon(0, 0.1, 20.0)]);
    let (sol, rep) = solve(OsqpQpSettings::default(), &ok);
    assert_eq!(rep.status, QpStatus::TrivialFeasible);
    assert_eq!(sol.status, Status::Optimal);
    // J of the mid-range objective at t = 3: ((3 - 10.05) / 9.95)^2 / 2
    let J = rep.objective.unwrap();
    assert!((J - 0.5 * ((3.0 - 10.05) / 9.95f64).powi(2)).abs() < 1e-12, "J = {J}");
    let (_, rep) = solve(precise(QpObjective::MinSqueezing), &ok);
    assert_eq!(rep.objective, Some(4.5));
    let bad = problem(vec![0.12], DMatrix::zeros(1, 0), 0.05, vec![], vec![tendon(0, 0.1, 20.0)]);
    let (sol, rep) = solve(OsqpQpSettings::default(), &bad);
    assert_eq!(rep.status, QpStatus::TrivialInfeasible);
    assert_eq!(sol.status, Status::NumericalError);
}

#[test]
fn bad_settings_give_typed_errors_not_panics() {
    let p = reference("reference-sphere3.json");
    let cases: [(OsqpQpSettings, &str); 5] = [
        (OsqpQpSettings { eps_abs: f64::NAN, ..Default::default() }, "eps_abs"),
        (OsqpQpSettings { eps_abs: 0.0, eps_rel: 0.0, ..Default::default() }, "eps_abs"),
        (OsqpQpSettings { rho: 0.0, ..Default::default() }, "rho"),
        (OsqpQpSettings { max_iter: 0, ..Default::default() }, "max_iter"),
        (
            OsqpQpSettings {
                formulation: QpFormulation { regularization: -1.0, ..Default::default() },
                ..Default::default()
            },
            "regularization",
        ),
    ];
    for (settings, field) in cases {
        assert_eq!(settings.validate().map_err(|e| e.field), Err(field));
        // Refused when the solver is built, before any solve.
        assert_eq!(OsqpQp::new(settings).map(|_| ()).map_err(|e| e.field), Err(field));
    }
    // The formulation is checked again where the QP is built (it is public on its own).
    let bad = QpFormulation { regularization: f64::NAN, ..Default::default() };
    assert!(matches!(
        PolyhedralQp::build(&p, &bad),
        Err(QpError::Settings(e)) if e.field == "regularization"
    ));
    assert!(OsqpQpSettings::default().validate().is_ok());
    // A start of the wrong length is ignored, as by every solver.
    let mut solver = OsqpQp::default();
    let sol = solver.solve(&p, Some(&DVector::zeros(2)));
    assert_eq!(sol.status, Status::Optimal);
}

#[test]
fn warm_start_and_workspace_reuse_give_the_same_answer() {
    let a = reference("reference-sphere3.json");
    let b = reference("reference-sphere3-twisted.json");
    let (sa, ra) = solve(OsqpQpSettings::default(), &a);
    let (sb, rb) = solve(OsqpQpSettings::default(), &b);
    let (Ja, Jb) = (ra.objective.unwrap(), rb.objective.unwrap());
    let mut solver = OsqpQp::default();
    assert_eq!(solver.name(), "osqp-qp");
    let seq = [
        (&a, Ja, &sa, None),
        (&b, Jb, &sb, None),
        (&a, Ja, &sa, Some(&sb.y)),
        (&a, Ja, &sa, Some(&sa.y)),
        (&a, Ja, &sa, None),
    ];
    for (k, (p, J_ref, fresh, start)) in seq.into_iter().enumerate() {
        let sol = solver.solve(p, start);
        let rep = solver.last_info().unwrap();
        assert_eq!(rep.reused_workspace, k > 0, "call {k}");
        assert_eq!(sol.status, Status::Optimal, "call {k}");
        let J = rep.objective.unwrap();
        assert!((J - J_ref).abs() <= 1e-7 * (1.0 + J_ref), "call {k}: J = {J} vs {J_ref}");
        assert!((sol.objective - fresh.objective).abs() <= 1e-5 * fresh.objective, "call {k}");
        assert!(sol.setup_seconds >= 0.0 && sol.solve_seconds >= 0.0);
    }
    // Without reuse every call sets OSQP up again.
    let mut solver =
        OsqpQp::new(OsqpQpSettings { reuse_workspace: false, ..Default::default() }).expect("valid settings");
    solver.solve(&a, None);
    solver.solve(&a, None);
    assert!(!solver.last_info().unwrap().reused_workspace);
}

#[test]
fn oversized_contacts_are_refused_with_a_typed_error() {
    // 3 forces + 17 moments would need 2^19 friction rows: the problem itself refuses a
    // contact with more than one wrench's components, so no QP is ever built for it.
    let n = 20;
    let c = ContactLimits {
        name: "huge".into(),
        force: vec![0, 1, 2],
        moment: (3..n).collect(),
        normal: 2,
        mu: 0.5,
        torsion_mu: Some(0.01),
        f_min: 0.1,
        f_max: 10.0,
        weights: [1.0; 3],
    };
    let mut fp = vec![0.0; n];
    fp[2] = 2.0;
    let err = try_problem(fp, DMatrix::identity(n, 1), 0.05, vec![c], vec![]).unwrap_err();
    assert!(err.to_string().contains("contacts[0].moment"), "{err}");
    assert!(err.to_string().contains("17 indices"), "{err}");
}
