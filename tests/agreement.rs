//! The acceptance test of the core: on every instance of the built-in sets `sphere3` and
//! `finger`, every solver the registry marks exact agrees with newton-ls, the paper's flow
//! reaches its documented neighbourhood, statuses are honest, and the infeasible instances
//! are certified. A solver registered from outside the crate (one file, one table row)
//! takes part in the same check, the bench and the report.

mod common;

use handforce::bench::{run_set, BenchConfig};
use handforce::progress::Silent;
use handforce::report::{write_report, ReportInputs};
use handforce::sets;
use handforce_problems::{ForceSolver, InternalForceProblem, RunLimits, Solution, Status};
use handforce_solvers::newton::{FlowSettings, LineSearchSettings, NewtonLineSearch, NewtonWorkspace};
use handforce_solvers::registry::{Registry, PALETTE};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn solve_all(registry: &Registry, p: &InternalForceProblem, names: &[&str]) -> Vec<Solution> {
    names.iter().map(|n| registry.create(n).unwrap().solve(p, None)).collect()
}

/// The agreement check on the set `name` with the solvers of `registry`: newton-ls as the
/// reference, every other exact entry against it, newton-flow and clarabel-margin by their
/// own contracts.
fn check_set(name: &str, registry: &Registry) {
    let exact_names: Vec<&str> =
        registry.entries().iter().filter(|e| e.exact && e.name != "newton-ls").map(|e| e.name).collect();
    assert!(exact_names.contains(&"newton-tr") && exact_names.contains(&"clarabel-socp"), "{exact_names:?}");
    let problems = sets::load(name).unwrap();
    assert!(problems.len() >= 100, "{name}: {} instances", problems.len());
    let infeasible: Vec<&InternalForceProblem> = problems.iter().filter(|p| p.name().contains("infeasible")).collect();
    assert!(infeasible.len() >= 3, "{name}: needs infeasible instances named as such");
    let mut feasible_certified = 0;
    let mut nominal = 0;
    for p in &problems {
        let mut names = vec!["newton-ls", "newton-flow", "clarabel-margin"];
        names.extend(&exact_names);
        let s = solve_all(registry, p, &names);
        let (ls, flow, margin) = (&s[0], &s[1], &s[2]);
        let others = &s[3..];
        for sol in &s {
            if sol.status == Status::Optimal {
                assert_eq!(sol.max_violation, 0.0, "{} {} optimal with a violation", p.name(), sol.solver);
            }
            assert_eq!(sol.objective, p.assess(&sol.y).objective, "objective is V at y");
        }
        // every exact solver answers every instance, the grossly overloaded `*/infeasible-*`
        // ones (V ~ 1e8..5e9) included (clarabel-socp scales its objective there)
        let mut exact: Vec<&Solution> = vec![ls];
        exact.extend(others.iter());
        for exact in exact.iter().copied() {
            assert!(
                matches!(exact.status, Status::Optimal | Status::Violated),
                "{} {}: {:?}",
                p.name(),
                exact.solver,
                exact.status
            );
        }
        let ynorm = ls.y.norm().max(1.0);
        for other in exact.iter().copied().skip(1) {
            assert!(
                rel(other.objective, ls.objective) <= 1e-7,
                "{} {}: V {} vs newton-ls {}",
                p.name(),
                other.solver,
                other.objective,
                ls.objective
            );
            assert!(
                (&other.y - &ls.y).norm() <= 1e-5 * ynorm,
                "{} {}: |y - y_ls| = {:e}",
                p.name(),
                other.solver,
                (&other.y - &ls.y).norm()
            );
        }
        let flow_tol = FlowSettings::default().tolerance;
        assert!(
            matches!(flow.status, Status::Optimal | Status::Violated),
            "{} newton-flow: {:?}",
            p.name(),
            flow.status
        );
        assert!(
            flow.objective - ls.objective <= 10.0 * flow_tol * ls.objective.abs().max(1.0),
            "{} newton-flow outside its neighbourhood: {} vs {}",
            p.name(),
            flow.objective,
            ls.objective
        );
        if p.name().contains("infeasible") {
            assert_eq!(margin.status, Status::Infeasible, "{}: clarabel-margin must certify", p.name());
            assert_eq!(ls.status, Status::Violated, "{}: V's minimiser violates a limit", p.name());
        } else {
            nominal += 1;
            if margin.min_margin > 0.0 && margin.status == Status::Optimal {
                feasible_certified += 1;
            }
            // the margin solver maximises the smallest margin: nobody beats it
            assert!(
                margin.min_margin >= ls.min_margin - 1e-6,
                "{}: margin {} < ls {}",
                p.name(),
                margin.min_margin,
                ls.min_margin
            );
        }
    }
    assert!(
        feasible_certified * 10 >= nominal * 9,
        "{name}: only {feasible_certified} of {nominal} nominal instances are feasible"
    );
}

#[test]
fn sphere3_solvers_agree() {
    check_set("sphere3", &Registry::builtin());
}

#[test]
fn finger_solvers_agree() {
    check_set("finger", &Registry::builtin());
}

#[test]
fn a_registered_solver_joins_every_table() {
    let registry = Registry::builtin().with(common::COPY).unwrap();
    assert_eq!(registry.names().last(), Some(&"newton-ls-copy"));
    assert_eq!(registry.resolve("all").unwrap().len(), Registry::builtin().names().len() + 1);
    // the agreement check: it is exact, so it must match newton-ls on every instance
    check_set("sphere3", &registry);
    // the bench and the report
    let problems: Vec<_> = sets::load("sphere3").unwrap().into_iter().take(5).collect();
    let config = BenchConfig { solvers: vec!["newton-ls".into(), "newton-ls-copy".into()], ..Default::default() };
    let records = run_set("sphere3", &problems, &config, &registry, &mut Silent).unwrap();
    assert_eq!(records.iter().filter(|r| r.solver == "newton-ls-copy").count(), 5);
    let dir = common::tmpdir("registered-solver");
    let inputs = ReportInputs { records, solvers: registry.entries().to_vec(), ..Default::default() };
    let files = write_report(&dir, &inputs).unwrap();
    let index = std::fs::read_to_string(&files.index_html).unwrap();
    assert!(index.contains("newton-ls-copy</td>"), "summary table row");
    let [r, g, b] = PALETTE[registry.entries().len() - 1];
    assert!(index.contains(&format!("background:#{r:02x}{g:02x}{b:02x}")), "its colour in the tables");
    assert!(index.contains("<td>same as</td><td>newton-ls</td>"), "its settings row");
    let plotted = files
        .figures
        .iter()
        .filter(|f| std::fs::read_to_string(&*dir.join(&f.file)).unwrap().contains("newton-ls-copy"))
        .count();
    assert!(plotted >= 3, "only {plotted} figures name the registered solver");
    assert!(
        files.findings.iter().any(|f| f.contains("exact solvers") && f.contains("newton-ls-copy")),
        "the agreement sentence names it: {:?}",
        files.findings
    );
}

/// Along the recorded trajectory (every 10th tick of `paper-ellipse`, 150 instances): the
/// max-margin SOCP answers every instance (`optimal` or `infeasible`, Clarabel stalls
/// `AlmostSolved` on many and the certificate must accept those), its margin bounds the
/// margin of newton-ls's answer from above, the two agree on which ticks are feasible, and
/// every one is.
#[test]
fn paper_ellipse_margin_bounds_the_barrier_answer_and_agrees_on_feasibility() {
    let all = sets::load("paper-ellipse").unwrap();
    let (mut feasible, mut infeasible) = (0, 0);
    let registry = Registry::builtin();
    for p in all.iter().step_by(10) {
        let s = solve_all(&registry, p, &["newton-ls", "clarabel-margin"]);
        let (ls, margin) = (&s[0], &s[1]);
        assert!(
            matches!(margin.status, Status::Optimal | Status::Infeasible),
            "{}: clarabel-margin {:?}",
            p.name(),
            margin.status
        );
        assert!(margin.min_margin >= ls.min_margin - 1e-6, "{}: {} < {}", p.name(), margin.min_margin, ls.min_margin);
        match margin.status {
            Status::Optimal => {
                feasible += 1;
                // a strictly feasible y exists: newton-ls finds one unless the margin is
                // below the barrier's kappa (there V's quadratic extension may win)
                if margin.min_margin > 2.0 * p.kappa() {
                    assert_eq!(ls.status, Status::Optimal, "{}: margin {}", p.name(), margin.min_margin);
                }
            }
            _ => {
                infeasible += 1;
                assert_ne!(ls.status, Status::Optimal, "{}: optimal on a certified-infeasible tick", p.name());
            }
        }
    }
    // the default run keeps a feasible distribution at every tick (issue 3); the certified
    // infeasible side of this test runs on the synthetic sets' infeasible instances
    assert_eq!((feasible, infeasible), (150, 0), "{feasible} feasible, {infeasible} infeasible");
}

/// The cold start's continuation (`NewtonSettings::cold_continuation`, on by default for
/// newton-ls and newton-tr) changes the path, never the answer: on every 10th tick of
/// `paper-ellipse`, every `scale-f4` instance and every `sphere3` instance (the infeasible
/// ones included), each of the two ends with the same status and V as without it (relative
/// 1e-12), and it takes fewer cold iterations: on paper-ellipse a median of at most 12 for
/// newton-ls (17 without) and fewer than without for both, summed over every set.
#[test]
fn cold_continuation_changes_the_path_not_the_answer() {
    use handforce_solvers::newton::{Newton, NewtonSettings, StepRule, TrustRegionSettings};
    fn cold<R: StepRule>(settings: NewtonSettings<R>, p: &InternalForceProblem) -> Solution
    where
        Newton<R>: ForceSolver,
    {
        Newton::new(settings).unwrap().solve(p, None)
    }
    fn compare<R: StepRule>(on: NewtonSettings<R>, problems: &[InternalForceProblem]) -> (Vec<usize>, usize, usize)
    where
        Newton<R>: ForceSolver,
    {
        assert!(on.cold_continuation);
        let off = NewtonSettings { cold_continuation: false, ..on };
        let (mut with, mut total_with, mut total_without) = (Vec::new(), 0, 0);
        for p in problems {
            let (a, b) = (cold(on, p), cold(off, p));
            assert_eq!(a.status, b.status, "{}", p.name());
            assert!(rel(a.objective, b.objective) <= 1e-12, "{}: V {} vs {}", p.name(), a.objective, b.objective);
            with.push(a.iterations);
            (total_with, total_without) = (total_with + a.iterations, total_without + b.iterations);
        }
        with.sort_unstable();
        (with, total_with, total_without)
    }
    let paper: Vec<InternalForceProblem> = sets::load("paper-ellipse").unwrap().into_iter().step_by(10).collect();
    let mut others = sets::load("scale-f4").unwrap();
    others.extend(sets::load("sphere3").unwrap());
    let (with, on, off) = compare(LineSearchSettings::default(), &paper);
    assert!(with[with.len() / 2] <= 12, "newton-ls cold median {} on paper-ellipse", with[with.len() / 2]);
    assert!(on < off, "newton-ls on paper-ellipse: {on} iterations with the continuation, {off} without");
    for (name, (_, on, off)) in [
        ("newton-ls", compare(LineSearchSettings::default(), &others)),
        ("newton-tr", compare(TrustRegionSettings::default(), &paper)),
        ("newton-tr", compare(TrustRegionSettings::default(), &others)),
    ] {
        assert!(on < off, "{name}: {on} iterations with the continuation, {off} without");
    }
}

/// The predictor (`Start::Predicted`, `bench --warm --predict`) on the first 300 ticks of
/// `paper-ellipse`: newton-ls started from the quadratic `3 f[k-1] - 3 f[k-2] + f[k-3]`
/// (the three previous answers' forces, projected) or the secant `2 f[k-1] - f[k-2]` ends
/// optimal with the V of a cold solve (relative 1e-12) and stops after one iteration, one
/// evaluation of V, g and H and the full step's certificate without a chord step, on at
/// least 95% of the ticks, where the previous answer alone needs a chord step or a second
/// iteration on most. The quadratic starts nearer V* than the secant on most ticks. An
/// `earlier` of another length falls back to the secant exactly, a `before` of another
/// length to the previous answer.
#[test]
fn the_predictor_makes_a_warm_tick_one_newton_iteration() {
    use handforce_problems::{Harness, SolveLimits, Start};
    use handforce_solvers::newton::ReuseFactor;
    let ticks: Vec<InternalForceProblem> = sets::load("paper-ellipse").unwrap().into_iter().take(300).collect();
    // the predictor alone: every solve forms H (no state carried from one solve to the next)
    let settings = LineSearchSettings { reuse_factor: ReuseFactor::Off, ..Default::default() };
    let mut solver = NewtonLineSearch::new(settings).unwrap();
    let mut harness = Harness::new(SolveLimits::default());
    let cold: Vec<Solution> = ticks.iter().map(|p| harness.solve(&mut solver, p, Start::Cold)).collect();
    // one Newton system and the full step alone, from the start `y0`
    let limits = RunLimits { deadline: handforce_problems::Deadline::after(60.0), max_iterations: None };
    let one_step = |p: &InternalForceProblem, fbar: &nalgebra::DVector<f64>| {
        let mut y = p.warm_start_from(fbar).expect("projection");
        let info = NewtonLineSearch::solve_in_place(&settings, &mut NewtonWorkspace::new(p), p, &mut y, &limits);
        info.iterations <= 1 && info.chord_steps == 0
    };
    let start_gap = |p: &InternalForceProblem, fbar: &nalgebra::DVector<f64>, best: f64| {
        p.assess(&p.warm_start_from(fbar).expect("projection")).objective - best
    };
    let (mut one_quadratic, mut one_secant, mut one_previous, mut nearer) = (0, 0, 0, 0);
    for k in 3..ticks.len() {
        let (last, before, earlier, p) = (&cold[k - 1].fbar, &cold[k - 2].fbar, &cold[k - 3].fbar, &ticks[k]);
        let quadratic = harness.solve(&mut solver, p, Start::Predicted { last, before, earlier: Some(earlier) });
        let secant = harness.solve(&mut solver, p, Start::Predicted { last, before, earlier: None });
        let previous = harness.solve(&mut solver, p, Start::Forces(last));
        for warm in [&quadratic, &secant] {
            assert_eq!(warm.status, Status::Optimal, "{}", p.name());
            assert!(rel(warm.objective, cold[k].objective) <= 1e-12, "{}", p.name());
        }
        let (quadratic_forces, secant_forces) = (last * 3.0 - before * 3.0 + earlier, last * 2.0 - before);
        one_quadratic += usize::from(one_step(p, &quadratic_forces));
        one_secant += usize::from(one_step(p, &secant_forces));
        one_previous += usize::from(one_step(p, last));
        let best = cold[k].objective;
        nearer += usize::from(start_gap(p, &quadratic_forces, best) < start_gap(p, &secant_forces, best));
        let short = nalgebra::DVector::zeros(before.len() - 1);
        let no_earlier = harness.solve(&mut solver, p, Start::Predicted { last, before, earlier: Some(&short) });
        assert_eq!((no_earlier.iterations, &no_earlier.y), (secant.iterations, &secant.y), "{}", p.name());
        let fallback = harness.solve(&mut solver, p, Start::Predicted { last, before: &short, earlier: Some(earlier) });
        assert_eq!((fallback.iterations, &fallback.y), (previous.iterations, &previous.y), "{}", p.name());
    }
    let n = ticks.len() - 3;
    eprintln!("one step: {one_quadratic} quadratic, {one_secant} secant, {one_previous} previous of {n}; quadratic nearer on {nearer}");
    assert!(one_quadratic * 100 >= 95 * n, "one iteration, no chord step, on {one_quadratic} of {n} quadratic ticks");
    assert!(one_secant * 100 >= 95 * n, "one iteration, no chord step, on {one_secant} of {n} secant ticks");
    assert!(
        one_previous * 2 < n,
        "one iteration, no chord step, on {one_previous} of {n} ticks from the previous answer"
    );
    assert!(nearer * 4 >= 3 * n, "the quadratic starts nearer V* than the secant on only {nearer} of {n} ticks");
}

/// The kept factor (`NewtonSettings::reuse_factor`) along the first 300 ticks of
/// `paper-ellipse`, as a controller runs it: one newton-ls workspace for the whole motion,
/// each tick started from the predictor of its own previous answers (quadratic from the
/// fourth tick). In both modes every tick ends converged with the V of a cold solve
/// (relative 1e-12), and those that end on the kept factor (no evaluation of H) within their
/// certified bound; at least half of them do. The set's bases are aligned along the motion,
/// so `SameBasis` (the default) needs no change of basis, and it rarely needs a chord step.
#[test]
fn a_kept_factor_carries_the_warm_ticks() {
    use handforce_problems::{Harness, Outcome, SolveLimits, Start};
    use handforce_solvers::newton::ReuseFactor;
    let ticks: Vec<InternalForceProblem> = sets::load("paper-ellipse").unwrap().into_iter().take(300).collect();
    let mut harness = Harness::new(SolveLimits::default());
    let mut reference = NewtonLineSearch::default();
    let cold: Vec<f64> = ticks.iter().map(|p| harness.solve(&mut reference, p, Start::Cold).objective).collect();
    assert_eq!(LineSearchSettings::default().reuse_factor, ReuseFactor::SameBasis);
    let limits = RunLimits { deadline: handforce_problems::Deadline::after(60.0), max_iterations: None };
    for mode in [ReuseFactor::ChangeOfBasis, ReuseFactor::SameBasis] {
        let settings = LineSearchSettings { reuse_factor: mode, ..Default::default() };
        let mut ws = NewtonWorkspace::new(&ticks[0]);
        let mut answers: Vec<nalgebra::DVector<f64>> = Vec::new();
        let (mut kept, mut chorded) = (0, 0);
        for (k, p) in ticks.iter().enumerate() {
            let forces = match k {
                0 => p.particular().clone(),
                1 => answers[0].clone(),
                2 => &answers[1] * 2.0 - &answers[0],
                _ => &answers[k - 1] * 3.0 - &answers[k - 2] * 3.0 + &answers[k - 3],
            };
            let mut y = p.warm_start_from(&forces).unwrap();
            let info = NewtonLineSearch::solve_in_place(&settings, &mut ws, p, &mut y, &limits);
            assert_eq!(info.outcome, Outcome::Converged, "{mode:?} {}", p.name());
            let v = p.assess(&y).objective;
            assert!(rel(v, cold[k]) <= 1e-12, "{mode:?} {}: {v} against {} cold", p.name(), cold[k]);
            if info.evaluations == 0 {
                assert!(v - cold[k] <= 0.5 * info.lambda2 + 1e-14 * v.abs(), "{mode:?} {}: above its bound", p.name());
                kept += 1;
                chorded += usize::from(info.chord_steps > 0);
            }
            answers.push(p.particular() + p.internal_basis() * &y);
        }
        eprintln!("{mode:?}: {kept} of {} ticks on the kept factor, {chorded} after chord steps", ticks.len());
        assert!(kept * 2 >= ticks.len(), "{mode:?}: only {kept} of {} ticks ended on the kept factor", ticks.len());
        if mode == ReuseFactor::SameBasis {
            assert!(chorded * 10 <= kept, "{mode:?}: {chorded} of {kept} kept ticks needed a chord step");
        }
    }
}

/// The size of the exact conic form of min V on the paper's hand (rustdoc of `ConicForm`):
/// the all-cone form the exporters write, and the form with the squares in P that
/// clarabel-socp solves, which has the size CVXPY 1.9.3 builds for the same model
/// (`benches/outside/cvxpy_form.py`: 372 variables, 849 rows, 190 cones).
#[test]
fn paper_ellipse_conic_form_sizes() {
    use handforce_problems::problem::conic::{ConicForm, SquareOfV, TermScale};
    let all = sets::load("paper-ellipse").unwrap();
    let p = &all[0];
    let size = |f: &ConicForm| (f.num_vars(), f.num_rows(), f.cones.len(), f.P_diagonal.len());
    assert_eq!(size(&ConicForm::min_v(p).unwrap()), (456, 1101, 274, 0));
    let scales = vec![TermScale::uniform(p.kappa()); p.num_constraints()];
    assert_eq!(size(&ConicForm::min_v_with(p, &scales, SquareOfV::Objective).unwrap()), (372, 849, 190, 84));
}

/// The basis sketch (`InternalForceProblem::sketch_distance2`) sees what the kept factor's
/// gate must: every column of sampled paper-ellipse ticks and of synthetic problems, flipped
/// alone, reads at least a tenth of its exact distance (the gate would pass it below a
/// hundredth) and far above the gate
/// (`BASIS_DRIFT`); consecutive ticks of the aligned motion read below the gate, as their
/// exact distance does.
#[test]
fn the_basis_sketch_sees_every_flipped_column() {
    use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticShape};
    use handforce_solvers::newton::BASIS_DRIFT;
    let ticks = sets::load("paper-ellipse").unwrap();
    let mut problems: Vec<InternalForceProblem> = ticks.iter().step_by(150).cloned().collect();
    let shape = SyntheticShape { contacts: 3, moments: 1, tendons: 4, free: 6, norm_smoothing: 1e-3 };
    problems.extend((0..10).map(|s| synthetic_problem(s, shape)));
    let mut worst: f64 = f64::INFINITY;
    for p in &problems {
        let gate = BASIS_DRIFT * BASIS_DRIFT * p.dim() as f64;
        assert_eq!(p.sketch_distance2(p.basis_sketch()), 0.0);
        for j in 0..p.dim() {
            let mut data = p.data().clone();
            data.internal_basis.column_mut(j).neg_mut();
            let q = InternalForceProblem::new(data).unwrap();
            let exact = p.basis_distance2(q.stacked_basis());
            let sketched = p.sketch_distance2(q.basis_sketch());
            assert!(exact > 100.0 * gate, "column {j}: exact {exact}");
            assert!(sketched >= 0.1 * exact, "column {j}: sketched {sketched}, exact {exact}");
            worst = worst.min(sketched / exact);
        }
    }
    assert!(worst.is_finite());
    for pair in ticks.windows(2).step_by(7) {
        let gate = BASIS_DRIFT * BASIS_DRIFT * pair[1].dim() as f64;
        let exact = pair[1].basis_distance2(pair[0].stacked_basis());
        let sketched = pair[1].sketch_distance2(pair[0].basis_sketch());
        assert!(exact <= gate && sketched <= gate, "exact {exact}, sketched {sketched}, gate {gate}");
    }
}
