//! The Newton family on the golden reference instances and on synthetic problems: the
//! exact variants agree with each other and with the outside optimum; the flow reaches its
//! documented neighbourhood; statuses are honest.

use handforce_problems::problem::instance::read_instance;
use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
use handforce_problems::{Deadline, InternalForceProblem, Outcome, RunLimits};
use handforce_problems::{ForceSolver, Status};
use handforce_solvers::newton::{
    Armijo, Dogleg, FixedStep, FlowSettings, LineSearchSettings, Newton, NewtonFlow, NewtonInfo, NewtonLineSearch,
    NewtonSettings, NewtonTrustRegion, NewtonWorkspace, ReuseFactor, StepRule,
};
use nalgebra::DVector;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../problems/tests/data").join(name)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn golden_reference_objective() {
    for f in ["reference-sphere3.json", "reference-sphere3-twisted.json"] {
        let inst = read_instance(&data(f)).unwrap();
        let r = inst.reference.clone().unwrap();
        let yr = DVector::from_column_slice(&r.y);
        let mut exact: Vec<Box<dyn ForceSolver>> =
            vec![Box::new(NewtonLineSearch::default()), Box::new(NewtonTrustRegion::default())];
        for s in exact.iter_mut() {
            let sol = s.solve(&inst.problem, None);
            assert_eq!(sol.status, Status::Optimal, "{f} {}", s.name());
            assert!(rel(sol.objective, r.objective) <= 1e-7, "{f} {}: {} vs {}", s.name(), sol.objective, r.objective);
            // the minimiser is unique (V strictly convex): y agrees too
            assert!(
                (&sol.y - &yr).norm() <= 1e-5 * yr.norm().max(1.0),
                "{f} {}: y off by {}",
                s.name(),
                (&sol.y - &yr).norm()
            );
            // objective is V at y: recomputed independently
            assert_eq!(sol.objective, inst.problem.assess(&sol.y).objective);
        }
        let flow = NewtonFlow::default().solve(&inst.problem, None);
        assert_eq!(flow.status, Status::Optimal, "{f} flow");
        let tol = FlowSettings::default().tolerance;
        assert!(
            flow.objective - r.objective <= 10.0 * tol * r.objective.max(1.0),
            "{f} flow gap {}",
            flow.objective - r.objective
        );
    }
}

fn shapes() -> Vec<SyntheticShape> {
    let mut v = Vec::new();
    for (contacts, moments, tendons, free) in [(3, 1, 0, 6), (2, 2, 4, 5), (1, 0, 6, 4), (4, 1, 3, 9), (3, 2, 8, 12)] {
        for smooth in [1e-3, 1e-4] {
            v.push(SyntheticShape { contacts, moments, tendons, free, norm_smoothing: smooth });
        }
    }
    v
}

#[test]
fn exact_variants_agree_on_synthetic_problems() {
    for (i, shape) in shapes().into_iter().enumerate() {
        for seed in 0..10u64 {
            let p = synthetic_problem(1000 * i as u64 + seed, shape);
            let ls = NewtonLineSearch::default().solve(&p, None);
            let tr = NewtonTrustRegion::default().solve(&p, None);
            let flow = NewtonFlow::default().solve(&p, None);
            for s in [&ls, &tr] {
                assert!(
                    matches!(s.status, Status::Optimal | Status::Violated),
                    "{} {}: {:?}",
                    p.name(),
                    s.solver,
                    s.status
                );
            }
            assert!(rel(ls.objective, tr.objective) <= 1e-9, "{}: ls {} tr {}", p.name(), ls.objective, tr.objective);
            assert!((&ls.y - &tr.y).norm() <= 1e-5 * ls.y.norm().max(1.0), "{}: y differ", p.name());
            assert!(ls.status == tr.status, "{}: {:?} vs {:?}", p.name(), ls.status, tr.status);
            if matches!(flow.status, Status::Optimal | Status::Violated) {
                assert!(flow.objective - ls.objective <= 1e-8 * ls.objective.max(1.0), "{}: flow gap", p.name());
            }
        }
    }
}

#[test]
fn optimal_never_with_violation_and_warm_start_is_used() {
    let shape = SyntheticShape { contacts: 3, moments: 1, tendons: 4, free: 7, norm_smoothing: 1e-3 };
    let mut ls = NewtonLineSearch::default();
    for seed in 0..40u64 {
        let p = synthetic_problem(seed, shape);
        let cold = ls.solve(&p, None);
        if cold.status == Status::Optimal {
            assert_eq!(cold.max_violation, 0.0);
            assert!(cold.min_margin >= 0.0);
        }
        if cold.status == Status::Violated {
            assert!(cold.max_violation > 0.0);
        }
        // warm start at the optimum: converged at once
        let warm = ls.solve(&p, Some(&cold.y));
        assert!(warm.iterations <= 1, "warm start took {} iterations", warm.iterations);
        assert!(rel(warm.objective, cold.objective) <= 1e-12);
    }
}

#[test]
fn flow_with_too_few_iterations_reports_max_iterations() {
    let p = synthetic_problem(7, SyntheticShape { contacts: 3, moments: 1, tendons: 2, free: 6, norm_smoothing: 1e-3 });
    let mut flow = NewtonFlow::new(FlowSettings {
        tolerance: 1e-12,
        max_iterations: 3,
        rule: FixedStep { zeta: 0.1 },
        ..Default::default()
    })
    .unwrap();
    let s = flow.solve(&p, None);
    assert_eq!(s.status, Status::MaxIterations);
    assert_eq!(s.iterations, 3);
}

/// Model notes §2.3: without smoothing the norm of a vanishing torsion moment is not
/// differentiable at the optimum and Newton may stall. That must surface as an explicit
/// non-optimal status, never as a silent `optimal` at a wrong point.
#[test]
fn no_smoothing_with_zero_torsion_is_reported_not_hidden() {
    let p =
        synthetic_problem(1000, SyntheticShape { contacts: 3, moments: 1, tendons: 0, free: 6, norm_smoothing: 0.0 });
    let smooth =
        synthetic_problem(1000, SyntheticShape { contacts: 3, moments: 1, tendons: 0, free: 6, norm_smoothing: 1e-6 });
    let reference = NewtonLineSearch::default().solve(&smooth, None);
    for s in [NewtonLineSearch::default().solve(&p, None), NewtonTrustRegion::default().solve(&p, None)] {
        match s.status {
            Status::Optimal => {
                assert!(rel(s.objective, reference.objective) <= 1e-4, "{} optimal at a wrong V", s.solver)
            }
            other => {
                assert!(matches!(other, Status::NumericalError | Status::MaxIterations), "{}: {other:?}", s.solver)
            }
        }
    }
}

/// Absurd but valid data: weights of 1e303 on a tendon whose tension sits at the barrier's
/// knee (`nu = -kappa`), where V and g are finite but `w phi''(-kappa) = 1e303 * 3 / kappa^4`
/// overflows the Hessian to infinity. The diagonal shift used to grow without end there
/// (`shift > 1e-2 * scale` never holds when `scale` is infinite); now every Newton variant
/// stops at once with `numerical_error`.
#[test]
fn an_overflowing_hessian_ends_the_solve() {
    use handforce_problems::{ProblemData, Provenance, TendonLimits};
    let kappa = 0.05;
    let p = handforce_problems::InternalForceProblem::new(ProblemData {
        name: "overflow".into(),
        particular: DVector::from_vec(vec![0.1 + kappa]),
        internal_basis: nalgebra::DMatrix::identity(1, 1),
        kappa,
        norm_smoothing: 0.0,
        contacts: vec![],
        tendons: vec![TendonLimits { name: "t".into(), index: 0, t_min: 0.1, t_max: 10.0, weights: [1e303; 2] }],
        provenance: Provenance::default(),
    })
    .unwrap();
    let solvers: Vec<Box<dyn ForceSolver>> = vec![
        Box::new(NewtonLineSearch::default()),
        Box::new(NewtonTrustRegion::default()),
        Box::new(NewtonFlow::default()),
    ];
    // started at y = 0, where phi'' overflows (the cold start, in the middle of the limits,
    // is far enough inside for a finite Hessian: it converges)
    let zero = DVector::zeros(1);
    for mut s in solvers {
        let sol = s.solve(&p, Some(&zero));
        assert_eq!(sol.status, Status::NumericalError, "{}", s.name());
        assert_eq!(sol.iterations, 0, "{}", s.name());
        assert!(s.solve(&p, None).objective.is_finite(), "{} cold", s.name());
    }
}

/// Uniform numbers in [-0.5, 0.5) from `seed` (a 64-bit linear congruential generator:
/// reproducible, no dependency).
fn uniform_from(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// `solve_in_place` of `settings` from `y0`: the report and the final y.
fn solve_from<R: StepRule>(
    settings: &NewtonSettings<R>,
    p: &InternalForceProblem,
    y0: &DVector<f64>,
) -> (NewtonInfo, DVector<f64>) {
    let mut ws = NewtonWorkspace::new(p);
    let mut y = y0.clone();
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let r = Newton::solve_in_place(settings, &mut ws, p, &mut y, &limits);
    (r, y)
}

/// The full-step stop's guarantee (`NewtonSettings::full_step_stop`): whenever a solve ends
/// on it, `V(y) - V* <= lambda^2 / 2 <= tolerance * max(1, |V|)` (the certified bound),
/// with V* from a solve without the stop driven to the floating-point floor (tolerance
/// 1e-16, below V's rounding noise), or the lower V of the two. Checked on cold solves and on warm ones
/// (the optimum moved by a relative 1e-4 .. 1e-2, like a neighbouring tick) for newton-ls
/// and newton-tr over the synthetic shapes; the stop must fire on most warm solves, and
/// after chord steps on a quarter of those, so that the check is not vacuous.
#[test]
fn full_step_stop_bounds_the_gap_to_the_optimum() {
    let floor =
        LineSearchSettings { tolerance: 1e-16, max_iterations: 200, full_step_stop: false, ..Default::default() };
    let ls = LineSearchSettings::default();
    let tr = NewtonSettings::<Dogleg>::default();
    assert!(ls.full_step_stop && tr.full_step_stop);
    let (mut solves, mut certified, mut chorded) = (0, 0, 0);
    let mut uniform = uniform_from(0x9e37_79b9_7f4a_7c15u64);
    for (i, shape) in shapes().into_iter().enumerate() {
        for seed in 0..6u64 {
            let p = synthetic_problem(500 + 1000 * i as u64 + seed, shape);
            let zero = DVector::zeros(p.dim());
            let (fr, ystar) = solve_from(&floor, &p, &zero);
            // at the floor: converged, or wandering in V's rounding noise until the limit
            assert!(0.5 * fr.lambda2 <= 1e-14 * fr.value.max(1.0), "{}: floor solve {fr:?}", p.name());
            let mut starts = vec![zero.clone()];
            for size in [1e-4, 1e-3, 1e-2] {
                let scale = size * ystar.norm().max(1.0) / (p.dim() as f64).sqrt();
                starts.push(DVector::from_fn(p.dim(), |j, _| ystar[j] + scale * uniform()));
            }
            for (k, y0) in starts.iter().enumerate() {
                let (rl, yl) = solve_from(&ls, &p, y0);
                let (rt, yt) = solve_from(&tr, &p, y0);
                for (name, r, y, tol) in [("ls", rl, yl, ls.tolerance), ("tr", rt, yt, tr.tolerance)] {
                    assert_eq!(r.outcome, Outcome::Converged, "{} start {k} {name}", p.name());
                    let v = p.assess(&y).objective;
                    let vstar = fr.value.min(v);
                    let gap = v - vstar;
                    // the noise of V itself: x = f_p + E y and the barrier's quadratic branch
                    // cancel, so two converged answers of one problem differ in V by up to
                    // 3e-14 relative here (synthetic/500: 15.820206641095849 and ...346)
                    let rounding = 1e-13 * v.abs().max(1.0);
                    assert!(gap <= tol * vstar.abs().max(1.0) + rounding, "{} start {k} {name}: gap {gap:e}", p.name());
                    solves += 1;
                    // ended on the full-step stop: as many iterations as H evaluations (the
                    // last step was not followed by one); its bound holds
                    if r.iterations == r.evaluations {
                        certified += 1;
                        chorded += usize::from(r.chord_steps > 0);
                        assert!(
                            gap <= 0.5 * r.lambda2 + rounding,
                            "{} start {k} {name}: gap {gap:e} above the certified {:e} (V = {v:e}, lambda2 = {:e})",
                            p.name(),
                            0.5 * r.lambda2,
                            r.lambda2
                        );
                    }
                }
            }
        }
    }
    assert!(certified * 2 >= solves, "the full-step stop ended only {certified} of {solves} solves");
    // the chord steps' bound is checked above too, not vacuously
    eprintln!("{certified} of {solves} certified, {chorded} after chord steps");
    assert!(chorded * 4 >= certified, "only {chorded} of {certified} certified solves took a chord step");
}

/// `p` moved as a neighbouring control tick moves: f_p by a relative `size` (random
/// directions), the internal basis turned within its span by a rotation of angle about
/// `100 size` (a basis computed afresh each tick turns more than the forces move), tilted out
/// of its span by `size` and orthonormalised again, and one of its columns flipped in sign
/// every other step (such a basis has no preferred sign either).
fn drifted(
    p: &InternalForceProblem,
    size: f64,
    step: usize,
    uniform: &mut impl FnMut() -> f64,
) -> InternalForceProblem {
    use nalgebra::DMatrix;
    let mut data = p.data().clone();
    let (n, e) = data.internal_basis.shape();
    let scale = size * data.particular.norm().max(1.0) / (n as f64).sqrt();
    data.particular.iter_mut().for_each(|v| *v += scale * uniform());
    let turn = DMatrix::from_fn(e, e, |_, _| 100.0 * size * uniform());
    let rotation = (DMatrix::identity(e, e) + (&turn - turn.transpose())).qr().q();
    let tilt = DMatrix::from_fn(n, e, |_, _| size * uniform());
    let mut basis = (&data.internal_basis * rotation + tilt).qr().q();
    if step % 2 == 1 {
        let j = step % e;
        basis.column_mut(j).neg_mut();
    }
    data.internal_basis = basis;
    data.name = format!("{}/drift{step}", p.name());
    InternalForceProblem::new(data).expect("a drifted problem")
}

/// The kept factor's guarantee (`NewtonSettings::reuse_factor`): a warm chain on one
/// workspace, each problem a drift of the one before (`drifted`: f_p, a turned and tilted
/// basis with flipped signs, the forces by a relative 1e-6 .. 1e-4) and each solve started from the
/// previous answer's forces projected on the new basis. Whenever a solve ends on the kept
/// factor (no evaluation of H), `V(y) - V* <= lambda^2 / 2 <= tolerance * max(1, |V|)`,
/// with V* from a solve driven to the floating-point floor; the solve is optimal and as close
/// to V* as a solve with the factor formed afresh. The kept factor must end at least a third
/// of the solves, and some after chord steps, so that the check is not vacuous. The same
/// chain with the factor kept as it is (`ReuseFactor::SameBasis`, the default, the wrong
/// choice for bases that flip) keeps the same guarantee wherever it certifies, and never
/// tries the factor across a sign flip (`BASIS_DRIFT`).
#[test]
fn kept_factor_bounds_the_gap_to_the_optimum() {
    let floor =
        LineSearchSettings { tolerance: 1e-16, max_iterations: 200, full_step_stop: false, ..Default::default() };
    let ls = LineSearchSettings { reuse_factor: ReuseFactor::ChangeOfBasis, ..Default::default() };
    let same = LineSearchSettings { reuse_factor: ReuseFactor::SameBasis, ..Default::default() };
    let fresh = LineSearchSettings { reuse_factor: ReuseFactor::Off, ..Default::default() };
    assert_eq!(
        (
            LineSearchSettings::default().reuse_factor,
            NewtonSettings::<Dogleg>::default().reuse_factor,
            FlowSettings::default().reuse_factor
        ),
        (ReuseFactor::SameBasis, ReuseFactor::SameBasis, ReuseFactor::Off)
    );
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let mut uniform = uniform_from(0x2545_f491_4f6c_dd1du64);
    let (mut solves, mut kept, mut chorded, mut kept_same) = (0, 0, 0, 0);
    for (i, shape) in shapes().into_iter().enumerate() {
        for (s, size) in [1e-6, 1e-5, 1e-4].into_iter().enumerate() {
            let mut p = synthetic_problem(700 + 100 * i as u64 + s as u64, shape);
            let mut ws = NewtonWorkspace::new(&p);
            let mut ws_same = NewtonWorkspace::new(&p);
            let mut y = DVector::zeros(p.dim());
            let first = Newton::solve_in_place(&ls, &mut ws, &p, &mut y, &limits);
            assert_eq!(first.outcome, Outcome::Converged, "{}", p.name());
            Newton::solve_in_place(&same, &mut ws_same, &p, &mut y.clone(), &limits);
            for step in 1..=8 {
                let fbar = p.particular() + p.internal_basis() * &y;
                p = drifted(&p, size, step, &mut uniform);
                let y0 = p.warm_start_from(&fbar).expect("projection");
                y.copy_from(&y0);
                let r = Newton::solve_in_place(&ls, &mut ws, &p, &mut y, &limits);
                assert_eq!(r.outcome, Outcome::Converged, "{} {r:?}", p.name());
                let (fr, _) = solve_from(&floor, &p, &DVector::zeros(p.dim()));
                let (rf, yf) = solve_from(&fresh, &p, &y0);
                let v = p.assess(&y).objective;
                let vstar = fr.value.min(v).min(p.assess(&yf).objective);
                let gap = v - vstar;
                let rounding = 1e-13 * v.abs().max(1.0);
                assert_eq!(rf.outcome, Outcome::Converged, "{}", p.name());
                assert!(gap <= ls.tolerance * vstar.abs().max(1.0) + rounding, "{}: gap {gap:e}", p.name());
                solves += 1;
                let mut ys = y0.clone();
                let rs = Newton::solve_in_place(&same, &mut ws_same, &p, &mut ys, &limits);
                let vs = p.assess(&ys).objective;
                assert_eq!(rs.outcome, Outcome::Converged, "{} same basis {rs:?}", p.name());
                let gap_same = vs - vstar.min(vs);
                assert!(
                    gap_same <= ls.tolerance * vstar.abs().max(1.0) + rounding,
                    "{}: same basis gap {gap_same:e}",
                    p.name()
                );
                if rs.evaluations == 0 {
                    // a flipped column moves the basis far past BASIS_DRIFT: H is formed
                    assert!(step % 2 == 0, "{}: the same basis kept across a sign flip", p.name());
                    kept_same += 1;
                    assert!(gap_same <= 0.5 * rs.lambda2 + rounding, "{}: same basis, gap {gap_same:e}", p.name());
                }
                if r.evaluations == 0 {
                    kept += 1;
                    chorded += usize::from(r.chord_steps > 0);
                    assert_eq!(r.iterations, 1, "{}", p.name());
                    assert!(
                        gap <= 0.5 * r.lambda2 + rounding,
                        "{}: gap {gap:e} above the certified {:e} (V = {v:e})",
                        p.name(),
                        0.5 * r.lambda2
                    );
                }
            }
        }
    }
    eprintln!(
        "{kept} of {solves} ended on the kept factor, {chorded} after chord steps; {kept_same} with the same basis"
    );
    assert!(kept * 3 >= solves, "the kept factor ended only {kept} of {solves} solves");
    assert!(chorded > 0, "no solve on the kept factor took a chord step");
}

/// The work after the answer (`Newton::refresh_in_place`, `ForceSolver::prepare_next`): on
/// warm chains of drifting synthetic problems (`drifted` by a relative 1e-7 .. 1e-5, no sign
/// flips: the default
/// `ReuseFactor::SameBasis`), it evaluates H exactly after the solves that were certified on
/// a kept factor and forgot it as stale, and never after a cold solve, after a solve that
/// formed H, or without the kept factor (`ReuseFactor::Off`). With it, every solve that
/// ends on the kept factor keeps the certified bound `V(y) - V* <= lambda^2 / 2` against V*
/// from a solve driven to the floating-point floor, and its answers are those of the chain
/// without it to the tolerance; the solves after a refresh start on the fresh factor, so
/// fewer solves form H than in the same chain without refreshes. Not vacuous: refreshes
/// happen, and the solves after them end on the kept factor.
#[test]
fn the_refresh_after_the_answer_keeps_the_guarantee_and_spares_the_next_solve() {
    let floor =
        LineSearchSettings { tolerance: 1e-16, max_iterations: 200, full_step_stop: false, ..Default::default() };
    let ls = LineSearchSettings::default();
    let off = LineSearchSettings { reuse_factor: ReuseFactor::Off, ..Default::default() };
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let mut uniform = uniform_from(0x9e37_79b9_7f4a_7c15u64);
    let (mut solves, mut refreshes, mut kept_after_refresh) = (0, 0, 0);
    let (mut formed_with, mut formed_without) = (0, 0);
    for (i, shape) in shapes().into_iter().enumerate() {
        for (s, size) in [1e-7, 3e-7, 1e-6, 1e-5].into_iter().enumerate() {
            let mut p = synthetic_problem(900 + 100 * i as u64 + s as u64, shape);
            let (mut ws, mut ws_plain, mut ws_off) =
                (NewtonWorkspace::new(&p), NewtonWorkspace::new(&p), NewtonWorkspace::new(&p));
            let mut y = DVector::zeros(p.dim());
            let first = Newton::solve_in_place(&ls, &mut ws, &p, &mut y, &limits);
            assert_eq!(first.outcome, Outcome::Converged, "{}", p.name());
            // nothing is due after a cold solve (it formed H), nor ever without the kept factor
            assert!(!Newton::refresh_in_place(&ls, &mut ws, &p, &y), "{}: a refresh after a cold solve", p.name());
            let mut y_plain = y.clone();
            Newton::solve_in_place(&ls, &mut ws_plain, &p, &mut y_plain.clone(), &limits);
            Newton::solve_in_place(&off, &mut ws_off, &p, &mut y.clone(), &limits);
            let mut refreshed = false;
            for step in 1..=12 {
                let fbar = p.particular() + p.internal_basis() * &y;
                let fbar_plain = p.particular() + p.internal_basis() * &y_plain;
                // even steps only: `drifted` flips a column on odd ones
                p = drifted(&p, size, 2 * step, &mut uniform);
                let y0 = p.warm_start_from(&fbar).expect("projection");
                y.copy_from(&y0);
                let r = Newton::solve_in_place(&ls, &mut ws, &p, &mut y, &limits);
                assert_eq!(r.outcome, Outcome::Converged, "{} {r:?}", p.name());
                solves += 1;
                formed_with += usize::from(r.evaluations > 0);
                if refreshed && r.evaluations == 0 {
                    kept_after_refresh += 1;
                }
                let (fr, _) = solve_from(&floor, &p, &DVector::zeros(p.dim()));
                let v = p.assess(&y).objective;
                let vstar = fr.value.min(v);
                let rounding = 1e-13 * v.abs().max(1.0);
                assert!(
                    v - vstar <= ls.tolerance * vstar.abs().max(1.0) + rounding,
                    "{}: gap {:e}",
                    p.name(),
                    v - vstar
                );
                if r.evaluations == 0 {
                    assert!(
                        v - vstar <= 0.5 * r.lambda2 + rounding,
                        "{}: gap {:e} above the certified",
                        p.name(),
                        v - vstar
                    );
                }
                let answer = y.clone();
                refreshed = Newton::refresh_in_place(&ls, &mut ws, &p, &y);
                assert_eq!(y, answer, "{}: the refresh moved the answer", p.name());
                if refreshed {
                    assert_eq!(r.evaluations, 0, "{}: a refresh after a solve that formed H", p.name());
                    refreshes += 1;
                }
                // the same chain without refreshes, and without the kept factor
                y_plain = p.warm_start_from(&fbar_plain).expect("projection");
                let rp = Newton::solve_in_place(&ls, &mut ws_plain, &p, &mut y_plain, &limits);
                assert_eq!(rp.outcome, Outcome::Converged, "{} {rp:?}", p.name());
                formed_without += usize::from(rp.evaluations > 0);
                let vp = p.assess(&y_plain).objective;
                assert!((v - vp).abs() <= 2.0 * ls.tolerance * vstar.abs().max(1.0) + rounding, "{}", p.name());
                let mut yo = y0.clone();
                Newton::solve_in_place(&off, &mut ws_off, &p, &mut yo, &limits);
                assert!(
                    !Newton::refresh_in_place(&off, &mut ws_off, &p, &yo),
                    "{}: a refresh without the kept factor",
                    p.name()
                );
            }
        }
    }
    eprintln!(
        "{refreshes} refreshes in {solves} solves, {kept_after_refresh} of the solves after them on the kept factor; \
         H formed in {formed_with} solves with refreshes, {formed_without} without"
    );
    assert!(refreshes > 0, "no refresh in {solves} solves");
    assert!(kept_after_refresh * 2 > refreshes, "{kept_after_refresh} of {refreshes} solves after a refresh kept it");
    assert!(formed_with < formed_without, "H formed in {formed_with} solves with refreshes, {formed_without} without");
}

/// Near the floating-point floor the rounding of V is not read as a stale factor: a warm
/// solve started so near y* that the decrement `lambda^2 / 2` is 3e-14 of |V| (the
/// neighbourhood the quadratic predictor reaches on the recorded motion), on the factor
/// kept from the cold solve of the same problem, must end on that factor (no evaluation of
/// H) and keep it (no refresh due), with the certified bound against V* from a solve driven
/// to the floor. There the departure of V from its quadratic model is a few ulps of V,
/// which, divided by `lambda^2`, had read as a cubic term of 0.1 to 0.3: the factor was
/// forgotten as stale, or the solve formed H, on a step whose contraction was far below.
#[test]
fn the_rounding_of_v_near_the_floor_keeps_the_factor() {
    let floor =
        LineSearchSettings { tolerance: 1e-16, max_iterations: 200, full_step_stop: false, ..Default::default() };
    let ls = LineSearchSettings::default();
    let limits = RunLimits { deadline: Deadline::after(60.0), max_iterations: None };
    let mut uniform = uniform_from(0x6a09_e667_f3bc_c908u64);
    // the start's own decrement, with its own Hessian
    let decrement = |p: &InternalForceProblem, y: &DVector<f64>| {
        let mut cost = p.workspace();
        let (mut g, mut h) = (DVector::zeros(p.dim()), nalgebra::DMatrix::zeros(p.dim(), p.dim()));
        let v = p.value_grad_hess(y, &mut cost, &mut g, &mut h);
        let chol = h.cholesky().expect("H positive definite near y*");
        (v, g.dot(&chol.solve(&g)))
    };
    let (mut solves, mut kept, mut refreshed) = (0, 0, 0);
    for (i, shape) in shapes().into_iter().enumerate() {
        let p = synthetic_problem(1300 + i as u64, shape);
        let (fr, ystar) = solve_from(&floor, &p, &DVector::zeros(p.dim()));
        let mut ws = NewtonWorkspace::new(&p);
        let mut y = DVector::zeros(p.dim());
        let cold = Newton::solve_in_place(&ls, &mut ws, &p, &mut y, &limits);
        assert_eq!(cold.outcome, Outcome::Converged, "{}", p.name());
        for k in 0..6 {
            let u = DVector::from_fn(p.dim(), |_, _| uniform());
            let (v, l2) = decrement(&p, &(&ystar + &u * 1e-6));
            // lambda^2 grows as the square of the distance from y*
            let scale = 1e-6 * (3e-14 * 2.0 * v.abs().max(1.0) / l2).sqrt();
            let y0 = &ystar + &u * scale;
            let (v0, l0) = decrement(&p, &y0);
            let relative = 0.5 * l0 / v0.abs().max(1.0);
            assert!((1e-14..1e-13).contains(&relative), "{} start {k}: decrement {relative:e}", p.name());
            y.copy_from(&y0);
            let r = Newton::solve_in_place(&ls, &mut ws, &p, &mut y, &limits);
            assert_eq!(r.outcome, Outcome::Converged, "{} start {k}: {r:?}", p.name());
            let v = p.assess(&y).objective;
            let gap = v - fr.value.min(v);
            let rounding = 1e-13 * v.abs().max(1.0);
            assert!(gap <= ls.tolerance * v.abs().max(1.0) + rounding, "{} start {k}: gap {gap:e}", p.name());
            solves += 1;
            if r.evaluations == 0 {
                kept += 1;
                assert!(gap <= 0.5 * r.lambda2 + rounding, "{} start {k}: gap {gap:e} above the certified", p.name());
            }
            refreshed += usize::from(Newton::refresh_in_place(&ls, &mut ws, &p, &y));
        }
    }
    eprintln!("{kept} of {solves} near the floor ended on the kept factor, {refreshed} refreshed");
    assert_eq!((kept, refreshed), (solves, 0), "near the floor: {kept} of {solves} kept, {refreshed} refreshed");
}

/// The flow keeps the paper's damped steps (no full-step stop at zeta < 1), and turning the
/// stop off gives the loop of before: every iteration is followed by an evaluation of H.
#[test]
fn full_step_stop_applies_to_full_steps_only() {
    assert!(!FixedStep::default().takes_full_steps() && FixedStep { zeta: 1.0 }.takes_full_steps());
    assert!(Armijo::default().takes_full_steps() && Dogleg::default().takes_full_steps());
    let shape = SyntheticShape { contacts: 3, moments: 1, tendons: 4, free: 7, norm_smoothing: 1e-3 };
    let off = LineSearchSettings { full_step_stop: false, ..Default::default() };
    for seed in 0..10u64 {
        let p = synthetic_problem(seed, shape);
        let zero = DVector::zeros(p.dim());
        let (r, _) = solve_from(&off, &p, &zero);
        assert_eq!(r.evaluations, r.iterations + 1, "{}", p.name());
        let (f, _) = solve_from(&FlowSettings::default(), &p, &zero);
        assert!(f.outcome != Outcome::Converged || f.evaluations == f.iterations + 1, "{}", p.name());
    }
}
