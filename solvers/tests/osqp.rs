//! Tests of the OSQP QP baseline (`osqp-qp`, feature `osqp`).
//!
//! What is checked, and against what:
//! - the 1-norm rows with halved sign combinations define the same polyhedron as the full
//!   2^nf expansion written out here from Table I (membership at random points);
//! - every QP-feasible point, for both force bounds, keeps every true constraint with margin
//!   kappa (the problem's own evaluator, `assess`), at random points around the optimum;
//! - the chord slope against the norm at the pyramid vertex, and the classical friction
//!   pyramid at m = 0;
//! - optimality: a KKT certificate checked here (stationarity, signs, complementarity),
//!   the QP objective against Clarabel on the same QP, closed forms for tendon-only problems;
//! - statuses: a QP-infeasible instance whose true problem is feasible maps to
//!   `numerical_error` (not `infeasible`), bad settings, e = 0, warm start and reuse.
#![cfg(feature = "osqp")]
#![allow(non_snake_case)]

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::instance::read_instance;
use handforce_problems::problem::ConstraintKind;
use handforce_problems::{
    ContactLimits, ForceSolver, InternalForceProblem, ProblemData, Provenance, Status, TendonLimits,
};
use handforce_solvers::osqp_qp::{
    chord_slope, ForceBound, OsqpQp, OsqpQpError, OsqpQpSettings, PolyhedralQp, QpFormulation, QpObjective, QpReport,
    QpRowKind, QpStatus,
};

// ---------------------------------------------------------------- helpers

fn reference(name: &str) -> InternalForceProblem {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/tests/data").join(name);
    read_instance(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).problem
}

fn reference_with_optimum(name: &str) -> (InternalForceProblem, DVector<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/tests/data").join(name);
    let inst = read_instance(&path).unwrap();
    let y = DVector::from_vec(inst.reference.expect("reference_optimum").y);
    (inst.problem, y)
}

/// The generator and problem builder shared with the conic-form and Clarabel tests (this
/// file keeps its own random family: its ranges suit the polyhedral approximations).
#[path = "../../problems/tests/support/random_problem.rs"]
mod support;
use support::Rng;

/// A random problem: `contacts` contacts with 3 forces and `moments` moments each, `tendons`
/// tendons, E with orthonormal columns, f_p around a comfortable grasp.
fn random_problem(
    seed: u64,
    contacts: usize,
    moments: usize,
    tendons: usize,
    e: usize,
    eps: f64,
) -> InternalForceProblem {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ seed.wrapping_mul(0x1000_0000_01B3));
    let per = 3 + moments;
    let n = contacts * per + tendons;
    let mut fp = DVector::zeros(n);
    let mut cl = Vec::new();
    for c in 0..contacts {
        let o = c * per;
        fp[o] = rng.range(-0.3, 0.3);
        fp[o + 1] = rng.range(-0.3, 0.3);
        fp[o + 2] = rng.range(1.0, 3.0);
        for k in 0..moments {
            fp[o + 3 + k] = rng.range(-1e-3, 1e-3);
        }
        cl.push(ContactLimits {
            name: format!("c{c}"),
            force: vec![o, o + 1, o + 2],
            moment: (o + 3..o + per).collect(),
            normal: o + 2,
            mu: rng.range(0.4, 1.0),
            torsion_mu: (moments > 0).then(|| rng.range(0.005, 0.02)),
            f_min: 0.1,
            f_max: 10.0,
            weights: [1.0, 1.0, 1.0],
        });
    }
    let mut tl = Vec::new();
    for h in 0..tendons {
        let i = contacts * per + h;
        fp[i] = rng.range(1.0, 5.0);
        tl.push(TendonLimits { name: format!("t{h}"), index: i, t_min: 0.1, t_max: 20.0, weights: [1.0, 1.0] });
    }
    let raw = DMatrix::from_fn(n, e, |_, _| rng.range(-1.0, 1.0));
    let E = raw.qr().q().columns(0, e).into_owned();
    support::problem(&format!("random/{seed}"), fp, E, eps, cl, tl)
}

/// Like [`random_problem`] but with E = I (every component of fbar free), so that the
/// polyhedra are large: `y = f - f_p` reaches any force.
fn free_problem(seed: u64, contacts: usize, moments: usize, tendons: usize, eps: f64) -> InternalForceProblem {
    let base = random_problem(seed, contacts, moments, tendons, 1, eps);
    let mut data = base.data().clone();
    data.internal_basis = DMatrix::identity(base.len(), base.len());
    data.name = format!("free/{seed}");
    InternalForceProblem::new(data).unwrap()
}

/// For a [`free_problem`]: the y giving every contact f = (0, 0, 5) with zero moments and
/// every tendon t = 5, deep inside both polyhedra.
fn free_interior(p: &InternalForceProblem) -> DVector<f64> {
    let mut f = DVector::zeros(p.len());
    for c in p.contacts() {
        f[c.normal] = 5.0;
    }
    for t in p.tendons() {
        f[t.index] = 5.0;
    }
    f - p.particular()
}

/// A problem from explicit data with unit weights.
fn problem(
    fp: Vec<f64>,
    E: DMatrix<f64>,
    kappa: f64,
    contacts: Vec<ContactLimits>,
    tendons: Vec<TendonLimits>,
) -> InternalForceProblem {
    InternalForceProblem::new(ProblemData {
        name: "hand-built".into(),
        particular: DVector::from_vec(fp),
        internal_basis: E,
        kappa,
        norm_smoothing: 0.0,
        contacts,
        tendons,
        provenance: Provenance::default(),
    })
    .unwrap()
}

/// One point contact on fbar[0..3] (normal fbar[2]), f_max = 10 N, unit weights.
fn point_contact(mu: f64, f_min: f64) -> ContactLimits {
    ContactLimits {
        name: "c".into(),
        force: vec![0, 1, 2],
        moment: vec![],
        normal: 2,
        mu,
        torsion_mu: None,
        f_min,
        f_max: 10.0,
        weights: [1.0; 3],
    }
}

fn tendon(index: usize, t_min: f64, t_max: f64) -> TendonLimits {
    TendonLimits { name: format!("t{index}"), index, t_min, t_max, weights: [1.0, 1.0] }
}

/// The 1-norm rows written out in full from Table I: every sign of every force component
/// (the normal one included) and every moment sign; true when all hold at y.
fn full_one_norm_rows_hold(problem: &InternalForceProblem, y: &DVector<f64>, slack: f64) -> bool {
    let f = problem.fbar(y);
    let kappa = problem.kappa();
    let eps = problem.norm_smoothing();
    for c in problem.contacts() {
        for row in c.table_one() {
            let nf = if row.alpha != 0.0 { c.force.len() } else { 0 };
            let nm = if row.beta != 0.0 { c.moment.len() } else { 0 };
            for sf in 0..1usize << nf {
                for sm in 0..1usize << nm {
                    let sgn = |p: usize, j: usize| if (p >> j) & 1 == 1 { -1.0 } else { 1.0 };
                    let mut v = row.gamma * f[c.normal] + row.delta;
                    if nf > 0 {
                        v += row.alpha * (eps + (0..nf).map(|j| sgn(sf, j) * f[c.force[j]]).sum::<f64>());
                    }
                    if nm > 0 {
                        v += row.beta * (eps + (0..nm).map(|j| sgn(sm, j) * f[c.moment[j]]).sum::<f64>());
                    }
                    if v > -kappa + slack {
                        return false;
                    }
                }
            }
        }
    }
    problem.tendons().iter().all(|t| {
        let x = f[t.index];
        x <= t.t_max - kappa + slack && x >= t.t_min + kappa - slack
    })
}

/// Check a KKT certificate of `min 1/2 y'Py + q'y s.t. Ay <= u` at (y, lambda): primal and
/// dual feasibility, stationarity `P y + q + A' lambda = 0`, complementarity.
fn assert_kkt(qp: &PolyhedralQp, y: &DVector<f64>, lambda: &DVector<f64>, tol: f64) {
    let excess = qp.row_excess(y);
    let scale = 1.0 + lambda.amax();
    assert!(excess.max() <= tol, "primal infeasible: max excess {}", excess.max());
    assert!(lambda.min() >= -tol * scale, "negative multiplier {}", lambda.min());
    let stationarity = &qp.P * y + &qp.q + qp.A.transpose() * lambda;
    assert!(stationarity.amax() <= tol * scale, "stationarity residual {}", stationarity.amax());
    for r in 0..qp.num_rows() {
        let c = lambda[r].max(0.0) * excess[r].abs();
        assert!(c <= tol * scale, "complementarity at row {r}: lambda {} excess {}", lambda[r], excess[r]);
    }
}

/// The same QP solved by Clarabel (an interior-point method): status, y and J.
fn clarabel_qp(qp: &PolyhedralQp) -> (clarabel::solver::SolverStatus, DVector<f64>, f64) {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
    let rows =
        |M: &DMatrix<f64>| -> Vec<Vec<f64>> { (0..M.nrows()).map(|i| M.row(i).iter().copied().collect()).collect() };
    let P = CscMatrix::from(rows(&qp.P).iter().map(|r| r.iter())).to_triu();
    let A = CscMatrix::from(rows(&qp.A).iter().map(|r| r.iter()));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(qp.num_rows())];
    let mut solver = DefaultSolver::new(&P, qp.q.as_slice(), &A, qp.u.as_slice(), &cones, settings).unwrap();
    solver.solve();
    let y = DVector::from_vec(solver.solution.x.clone());
    let J = qp.objective(&y);
    (solver.solution.status, y, J)
}

fn solve(settings: OsqpQpSettings, p: &InternalForceProblem) -> (handforce_problems::Solution, QpReport) {
    OsqpQp::new(settings).solve_with_report(p, None)
}

// ---------------------------------------------------------------- the polyhedron

#[test]
fn halved_one_norm_rows_define_the_full_expansion_polyhedron() {
    let mut rng = Rng(7);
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
fn every_qp_feasible_point_keeps_the_true_margin() {
    let mut rng = Rng(11);
    // (problem, centre of the samples): the QP optimum when OSQP solves it (samples straddle
    // the boundary), and for the E = I problems also a deep interior point.
    let mut problems = vec![reference("reference-sphere3.json"), reference("reference-sphere3-twisted.json")];
    problems.extend((0..4).map(|s| random_problem(100 + s, 3, (s % 3) as usize, 2 * s as usize, 4 + s as usize, 1e-3)));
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
    for objective in [QpObjective::MinSqueezing, QpObjective::MinForceNorm] {
        let formulation = QpFormulation { objective, ..Default::default() };
        let settings = OsqpQpSettings { formulation, ..Default::default() };
        let (mut solved, mut infeasible) = (0, 0);
        for seed in 0..10u64 {
            let p = random_problem(
                200 + seed,
                3 + (seed % 2) as usize,
                (seed % 3) as usize,
                (seed % 4) as usize,
                3 + (seed % 5) as usize,
                1e-3,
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
    // f = f_p + y (E = I), point contact, eps = 0. Both objectives want f_t = 0 and f_z as
    // small as the rows allow: the friction rows at f_t = 0 give (1 - alpha) f_z >= kappa,
    // the min-normal row f_z >= f_min + kappa; so f* = (0, 0, max(f_min + kappa, kappa / (1 - alpha))).
    for (mu, f_min) in [(0.8, 0.1), (0.3, 0.1), (0.8, 0.5)] {
        let kappa = 0.05;
        let c = point_contact(mu, f_min);
        let p = problem(vec![0.2, -0.1, 3.0], DMatrix::identity(3, 3), kappa, vec![c], vec![]);
        let alpha = 1.0 / (1.0f64 + mu * mu).sqrt();
        let fz = (f_min + kappa).max(kappa / (1.0 - alpha));
        for objective in [QpObjective::MinSqueezing, QpObjective::MinForceNorm] {
            let settings =
                OsqpQpSettings { formulation: QpFormulation { objective, ..Default::default() }, ..Default::default() };
            let (sol, rep) = solve(settings, &p);
            assert_eq!(rep.status, QpStatus::Solved);
            assert!((sol.fbar[2] - fz).abs() < 1e-6, "mu {mu} {objective:?}: f = {} expected f_z = {fz}", sol.fbar);
            // f_t = 0 is forced when friction decides f_z, and chosen by the minimum norm
            // objective always; squeezing alone leaves f_t free when the min-normal row decides.
            let friction_decides = kappa / (1.0 - alpha) > f_min + kappa;
            if friction_decides || objective == QpObjective::MinForceNorm {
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
    // One tendon, t = 2 + y: min t^2/2 on [t_min + kappa, t_max - kappa] gives t = t_min + kappa.
    let p = problem(vec![2.0], DMatrix::from_element(1, 1, 1.0), kappa, vec![], vec![tendon(0, 0.1, 20.0)]);
    let (sol, rep) = solve(OsqpQpSettings::default(), &p);
    assert_eq!(sol.status, Status::Optimal);
    assert!((sol.fbar[0] - 0.15).abs() < 1e-7, "t = {}", sol.fbar[0]);
    assert!((sol.min_margin - kappa).abs() < 1e-7);
    assert!((rep.objective.unwrap() - 0.5 * 0.15f64.powi(2)).abs() < 1e-7);

    // Two tendons pulling against each other: t1 = a + y, t2 = b - y. The unconstrained
    // minimiser of ((a+y)^2 + (b-y)^2 + reg y^2)/2 is y = (b - a)/(2 + reg); the QP answer is
    // its clamp to the interval where both tensions stay within [t_min + kappa, t_max - kappa].
    let E = DMatrix::from_column_slice(2, 1, &[1.0, -1.0]);
    // (a, b, t_max of tendon 0, t_max of tendon 1): interior, clamped above, clamped below.
    for (a, b, m0, m1) in [(1.0, 5.0, 20.0, 20.0), (1.0, 9.0, 3.0, 20.0), (6.0, 0.5, 20.0, 2.0)] {
        let p = problem(vec![a, b], E.clone(), kappa, vec![], vec![tendon(0, 0.1, m0), tendon(1, 0.1, m1)]);
        let reg = 1e-9;
        let lo = (0.1 + kappa - a).max(b - (m1 - kappa));
        let hi = (m0 - kappa - a).min(b - (0.1 + kappa));
        assert!(lo < hi);
        let expected = ((b - a) / (2.0 + reg)).clamp(lo, hi);
        let (sol, rep) = solve(OsqpQpSettings::default(), &p);
        assert_eq!(rep.status, QpStatus::Solved, "a = {a}, b = {b}");
        assert!((sol.y[0] - expected).abs() < 1e-6, "a = {a}, b = {b}: y = {} expected {expected}", sol.y[0]);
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
    let mut solver = OsqpQp::new(settings);
    let sol = solver.solve(&p, None);
    let rep = solver.last_report().unwrap();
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
        assert!(matches!(settings.validate(), Err(OsqpQpError::Settings { field: f, .. }) if f == field));
        let (sol, rep) = solve(settings, &p);
        assert_eq!(sol.status, Status::NumericalError);
        assert!(
            matches!(rep.status, QpStatus::Failed(OsqpQpError::Settings { field: f, .. }) if f == field),
            "{:?}",
            rep.status
        );
    }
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
        let rep = solver.last_report().unwrap();
        assert_eq!(rep.reused_workspace, k > 0, "call {k}");
        assert_eq!(sol.status, Status::Optimal, "call {k}");
        let J = rep.objective.unwrap();
        assert!((J - J_ref).abs() <= 1e-7 * (1.0 + J_ref), "call {k}: J = {J} vs {J_ref}");
        assert!((sol.objective - fresh.objective).abs() <= 1e-5 * fresh.objective, "call {k}");
        assert!(sol.setup_seconds >= 0.0 && sol.solve_seconds >= 0.0);
    }
    // Without reuse every call sets OSQP up again.
    let mut solver = OsqpQp::new(OsqpQpSettings { reuse_workspace: false, ..Default::default() });
    solver.solve(&a, None);
    solver.solve(&a, None);
    assert!(!solver.last_report().unwrap().reused_workspace);
}

#[test]
fn oversized_contacts_are_refused_with_a_typed_error() {
    // 3 forces + 17 moments: 2^19 friction rows, over the limit.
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
    let p = problem(fp, DMatrix::identity(n, 1), 0.05, vec![c], vec![]);
    assert!(matches!(
        PolyhedralQp::build(&p, &QpFormulation::default()),
        Err(OsqpQpError::TooManyRows { exponent: 19, .. })
    ));
    let (sol, rep) = solve(OsqpQpSettings::default(), &p);
    assert_eq!(sol.status, Status::NumericalError);
    assert!(matches!(rep.status, QpStatus::Failed(OsqpQpError::TooManyRows { .. })));
}
