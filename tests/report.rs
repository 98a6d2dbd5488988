//! The generated report on small synthetic inputs: files, references, determinism, the
//! performance-profile arithmetic, and log axes fed zeros and negatives.

mod common;
use common::tmpdir;

use std::f64::consts::TAU;
use std::path::Path;

use handforce::bench::{summarise, BenchRecord};
use handforce::report::plots::{render_boxes, render_xy, Axis, BoxChart, BoxGroup, Line, XyChart};
use handforce::report::{
    solver_margins_from_records, write_report, NamedSeries, PerformanceProfile, ReportError, ReportFiles, ReportInputs,
    Segment, SegmentKind, Snapshot, Sphere, SphereKind, TickAxis, TrajectoryData,
};
use plotters::style::RGBColor;

#[allow(clippy::too_many_arguments)]
fn rec(
    set: &str,
    index: usize,
    dim: usize,
    solver: &str,
    status: &str,
    us: f64,
    objective: f64,
    iterations: usize,
) -> BenchRecord {
    BenchRecord {
        set: set.to_string(),
        instance: format!("{set}/{index:03}"),
        index,
        dim,
        len: 3 * dim,
        constraints: 2 * dim,
        solver: solver.to_string(),
        status: serde_json::from_value(serde_json::json!(status)).expect("a status name"),
        objective,
        gap: f64::NAN,
        max_violation: if status == "violated" { 0.25 } else { 0.0 },
        min_margin: if status == "violated" { -0.25 } else { 0.1 + 0.01 * index as f64 },
        iterations,
        setup_seconds: 1e-6,
        solve_seconds: us * 1e-6,
        after_seconds: 0.0,
        tolerance: None,
        allocations: None,
        flops: None,
        passes: None,
        y: vec![0.0; dim],
    }
}

/// Fill `gap` the way the bench does: relative to the smallest finite V on the instance.
fn with_gaps(mut r: Vec<BenchRecord>) -> Vec<BenchRecord> {
    let keys: Vec<(String, usize)> = r.iter().map(|x| (x.set.clone(), x.index)).collect();
    for k in &keys {
        let best = r
            .iter()
            .filter(|x| (&x.set, x.index) == (&k.0, k.1))
            .map(|x| x.objective)
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        for x in r.iter_mut().filter(|x| (&x.set, x.index) == (&k.0, k.1)) {
            x.gap =
                if x.objective.is_finite() { ((x.objective - best) / best.abs().max(1.0)).max(0.0) } else { f64::NAN };
        }
    }
    r
}

/// Two sets; newton-tr takes exactly half of newton-ls's time on sphere3, clarabel-socp
/// four times; one violated and one numerical_error answer.
fn records() -> Vec<BenchRecord> {
    let mut r = Vec::new();
    for i in 0..6 {
        let base = 10.0 + i as f64;
        r.push(rec("sphere3", i, 6, "newton-ls", "optimal", base, 2.0 + i as f64, 6));
        r.push(rec("sphere3", i, 6, "newton-tr", "optimal", base / 2.0, 2.0 + i as f64 + 1e-10, 8));
        r.push(rec("sphere3", i, 6, "clarabel-socp", "optimal", base * 4.0, 2.0 + i as f64, 14));
    }
    for i in 0..10 {
        let base = 30.0 + i as f64;
        let (st, obj) = if i == 4 { ("violated", 9.0) } else { ("optimal", 5.0) };
        r.push(rec("paper-ellipse", i, 12, "newton-ls", "optimal", base, 5.0, 7));
        r.push(rec("paper-ellipse", i, 12, "newton-tr", st, base * 0.8, obj, 9));
        let (st, obj) = if i == 7 { ("numerical_error", f64::NAN) } else { ("optimal", 5.0 + 1e-12) };
        r.push(rec("paper-ellipse", i, 12, "clarabel-socp", st, base * 3.0, obj, 16));
    }
    with_gaps(r)
}

/// A warm pass over the first 9 paper-ellipse ticks: newton-ls ten times faster than cold,
/// with 2 us of work after its answers on ticks 3 and 6; newton-tr over the 1 kHz budget,
/// clarabel-socp failing once.
fn warm_records() -> Vec<BenchRecord> {
    let mut r = Vec::new();
    for i in 0..9 {
        r.push(rec("paper-ellipse", i, 12, "newton-ls", "optimal", 3.0 + 0.1 * i as f64, 5.0, 2));
        if i == 3 || i == 6 {
            r.last_mut().unwrap().after_seconds = 2e-6;
        }
        r.push(rec("paper-ellipse", i, 12, "newton-tr", "optimal", 2000.0 + i as f64, 5.0, 3));
        let st = if i == 2 { "numerical_error" } else { "optimal" };
        r.push(rec("paper-ellipse", i, 12, "clarabel-socp", st, 50.0, 5.0, 16));
    }
    r
}

/// A hot-start file's answers on the first 7 paper-ellipse ticks: daqp cold 5 us on every
/// tick (one answer violated), daqp-hot 1.0 .. 1.6 us.
fn hot_records() -> Vec<BenchRecord> {
    let mut r = Vec::new();
    for i in 0..7 {
        let st = if i == 4 { "violated" } else { "optimal" };
        r.push(rec("paper-ellipse", i, 12, "daqp (outside)", st, 5.0, 6.0, 4));
        r.push(rec("paper-ellipse", i, 12, "daqp-hot (outside)", "optimal", 1.0 + 0.1 * i as f64, 6.0, 1));
    }
    r
}

/// The tendons of the synthetic motion, (finger, name): two fingers that differ.
const TENDONS: [(&str, &str); 5] =
    [("left", "close"), ("left", "open"), ("right", "close"), ("right", "open"), ("right", "twist")];

/// The connections of the synthetic motion, (finger, name).
const CONNECTIONS: [(&str, &str); 4] = [("left", "base"), ("left", "pad"), ("right", "base"), ("right", "pad")];

fn trajectory() -> TrajectoryData {
    let n = 40;
    let time_s: Vec<f64> = (0..n).map(|k| 3.0 * k as f64 / (n - 1) as f64).collect();
    let c = [0.0, 0.05, 0.12];
    let reference_m: Vec<[f64; 3]> = time_s
        .iter()
        .map(|t| [c[0] + 0.02 * (TAU * t / 3.0).cos(), c[1], c[2] + 0.01 * (TAU * t / 3.0).sin()])
        .collect();
    let actual_m: Vec<[f64; 3]> = reference_m.iter().map(|p| [p[0] + 2e-4, p[1], p[2] - 1e-4]).collect();
    // a gripper of two fingers that differ: two tendons on the left, three on the right
    let series = |group: &str, name: &str, values: Vec<f64>| NamedSeries {
        group: group.to_string(),
        name: name.to_string(),
        values,
    };
    let tensions = TENDONS
        .iter()
        .enumerate()
        .map(|(k, (group, name))| {
            series(group, name, time_s.iter().map(|t| 0.5 + k as f64 * 0.1 + 0.2 * t.sin()).collect())
        })
        .collect();
    let contact_margins_n = CONNECTIONS
        .iter()
        .enumerate()
        .map(|(k, (group, name))| series(group, name, time_s.iter().map(|t| 1.0 + k as f64 - 0.1 * t).collect()))
        .collect();
    let snapshots = [0.0, 1.0, 2.0, 3.0]
        .iter()
        .map(|&t| {
            let o = [c[0] + 0.02 * (TAU * t / 3.0).cos(), c[1], c[2] + 0.01 * (TAU * t / 3.0).sin()];
            let mut segments = Vec::new();
            let mut spheres = vec![Sphere { center_m: o, radius_m: 0.03, kind: SphereKind::Object }];
            for f in 0..3 {
                let a = TAU * f as f64 / 3.0;
                let base = [0.06 * a.cos(), 0.05 + 0.06 * a.sin(), 0.0];
                let mid = [0.5 * (base[0] + o[0]), 0.5 * (base[1] + o[1]), 0.06];
                let pad = [o[0] + 0.04 * a.cos(), o[1] + 0.04 * a.sin(), o[2]];
                segments.push(Segment { a_m: base, b_m: mid, kind: SegmentKind::Link });
                segments.push(Segment { a_m: mid, b_m: pad, kind: SegmentKind::Link });
                segments.push(Segment { a_m: [base[0], base[1], -0.05], b_m: mid, kind: SegmentKind::Tendon });
                spheres.push(Sphere { center_m: pad, radius_m: 0.01, kind: SphereKind::Fingerpad });
            }
            Snapshot { time_s: t, segments, spheres }
        })
        .collect();
    // the reference motion: feasible, then below zero after t = 5/3 s
    let reference_margin_n: Vec<f64> = time_s.iter().map(|t| 0.5 - 0.3 * t).collect();
    let reference_limit =
        reference_margin_n.iter().map(|&m| if m > 0.2 { "pad friction" } else { "t7 min tension" }.into()).collect();
    TrajectoryData {
        reference_margin_n,
        reference_limit,
        time_s,
        reference_m,
        actual_m,
        plane: None,
        tensions,
        tension_min_n: Some(0.1),
        flexor_ratio: Some(9.5),
        flexor_finger: "third finger".into(),
        contact_margins_n,
        snapshots,
        view: Default::default(),
    }
}

fn inputs(with_trajectory: bool) -> ReportInputs {
    let records = records();
    let trajectory = if with_trajectory { Some(trajectory()) } else { None };
    // paper-ellipse has 10 ticks; time them 0.1 s apart
    let times: Vec<f64> = (0..10).map(|k| 0.1 * k as f64).collect();
    ReportInputs {
        title: "synthetic <report> & test".into(),
        configuration: vec![("hand".into(), "paper.json".into()), ("repeat".into(), "3".into())],
        versions: vec![("handforce".into(), "0.1.0".into())],
        machine: "2 cores, test machine".into(),
        summary: summarise(&records),
        solver_margins: solver_margins_from_records(&records, "paper-ellipse", Some(&times)),
        records,
        warm_records: warm_records(),
        hot_records: hot_records(),
        trajectory,
        throughput: ["newton-ls", "newton-tr"]
            .iter()
            .flat_map(|s| {
                [1usize, 2].map(|t| handforce::bench::Throughput {
                    set: "paper-ellipse".into(),
                    solver: s.to_string(),
                    threads: t,
                    instances: 10,
                    wall_seconds: 0.01 / t as f64,
                })
            })
            .collect(),
        precision_records: precision_records(),
        solvers: handforce_solvers::registry::BUILTIN.to_vec(),
        options: Default::default(),
        dynamic: Some(dynamic()),
        budget: Some(budget()),
        overview: None,
        outside_solvers: Vec::new(),
    }
}

/// Ten ticks of a converged run and a flow run whose gap decays from 1e-3.
fn dynamic() -> handforce::report::DynamicData {
    use handforce::report::{DynamicData, DynamicRun};
    let run = |label: &str, gap: Vec<f64>, t1: f64| DynamicRun {
        label: label.into(),
        gap,
        tensions_n: vec![vec![t1; 10], vec![t1 / 2.0; 10]],
        tracking_rms_m: 1e-4,
        min_margin_n: 0.4,
        within_limits_ticks: 10,
    };
    DynamicData {
        time_s: (0..10).map(|k| 0.002 * k as f64).collect(),
        tendons: vec!["finger3/t1".into(), "finger3/t3".into()],
        runs: vec![
            run("converged newton-ls", Vec::new(), 6.0),
            run("flow, zeta = 400 1/s", (0..10).map(|k| 1e-3 / (1 + k) as f64).collect(), 6.5),
        ],
    }
}

/// Two solvers on 10 ticks at two budgets: newton-ls within every limit at both (gap 1e-4,
/// then 1e-8), clarabel-socp outside the barrier's domain on 4 ticks at 1 iteration (V
/// infinite, violation 2 N) and within limits at the converged run.
fn budget() -> handforce::report::BudgetData {
    use handforce::report::{BudgetData, BudgetRuns, BudgetSeries};
    let series = |solver: &str, gap: Vec<f64>, violation: Vec<f64>| BudgetSeries {
        solver: solver.into(),
        margin_n: violation.iter().map(|v| if *v > 0.0 { -v } else { 0.3 }).collect(),
        solve_s: vec![1e-5; gap.len()],
        iterations: vec![1; gap.len()],
        gap,
        violation_n: violation,
    };
    let socp_gap: Vec<f64> = (0..10).map(|k| if k < 4 { f64::NAN } else { 0.5 }).collect();
    let socp_viol: Vec<f64> = (0..10).map(|k| if k < 4 { 2.0 } else { 0.0 }).collect();
    BudgetData {
        set: "paper-ellipse".into(),
        time_s: (0..10).map(|k| 0.002 * k as f64).collect(),
        budgets: vec![
            BudgetRuns {
                label: "converged".into(),
                series: vec![
                    series("newton-ls", vec![0.0; 10], vec![0.0; 10]),
                    series("clarabel-socp", vec![1e-13; 10], vec![0.0; 10]),
                ],
            },
            BudgetRuns {
                label: "1 iteration".into(),
                series: vec![
                    series("newton-ls", vec![1e-4; 10], vec![0.0; 10]),
                    series("clarabel-socp", socp_gap, socp_viol),
                ],
            },
            BudgetRuns {
                label: "2 iterations".into(),
                series: vec![series("newton-ls", vec![1e-8; 10], vec![0.0; 10])],
            },
        ],
    }
}

/// A sweep on sphere3: newton-ls closes its gap as the tolerance tightens (1e-5, then 1e-9,
/// and slower), clarabel-margin minimises something else (gap 0.3 at both tolerances).
fn precision_records() -> Vec<BenchRecord> {
    let mut out = Vec::new();
    for (tol, gap_ls, us) in [(1e-4, 1e-5, 40.0), (1e-8, 1e-9, 60.0)] {
        for index in 0..3 {
            for (solver, gap, us) in [("newton-ls", gap_ls, us), ("clarabel-margin", 0.3, 500.0)] {
                let mut r = rec("sphere3", index, 4, solver, "optimal", us, 1.0 + gap, 10);
                r.tolerance = Some(tol);
                r.gap = gap;
                out.push(r);
            }
        }
    }
    out
}

fn svg_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    v.sort();
    v
}

#[test]
fn writes_every_figure_referenced_by_both_indexes() {
    let dir = tmpdir("report-full");
    let files = write_report(&dir, &inputs(true)).unwrap();
    assert!(files.skipped.is_empty(), "{:?}", files.skipped);
    let svgs = svg_files(&dir);
    assert!(svgs.len() >= 8, "{svgs:?}");
    assert_eq!(svgs.len(), files.figures.len());
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    for f in &files.figures {
        let svg = std::fs::read_to_string(dir.join(&f.file)).unwrap();
        let head = svg.trim_start();
        assert!(head.starts_with("<svg") || head.starts_with("<?xml"), "{}", f.file);
        assert!(svg.trim_end().ends_with("</svg>"), "{}", f.file);
        assert_eq!(svg.matches("<svg").count(), 1, "{}", f.file);
        assert!(svg.contains("<text"), "{}", f.file);
        // the title is drawn as text (the SVG backend escapes only &, <, >)
        let first_words: String = f.title.split(' ').take(2).collect::<Vec<_>>().join(" ");
        assert!(svg.contains(&first_words), "{}: no '{first_words}'", f.file);
        assert!(html.contains(&format!("<img src=\"{}\"", f.file)), "{} not in index.html", f.file);
        assert!(md.contains(&format!("]({})", f.file)), "{} not in index.md", f.file);
        assert!(!f.caption.is_empty());
    }
    // the paper's figures are all there
    for name in [
        "fig_snapshots.svg",
        "fig_trajectory_plane.svg",
        "fig_tracking_error.svg",
        "fig_tensions.svg",
        "fig_performance_profile.svg",
        "fig_solve_time_sphere3.svg",
        "fig_solve_time_paper-ellipse.svg",
        "fig_iterations.svg",
        "fig_gap.svg",
        "fig_margin_trajectory.svg",
        "fig_contact_margins.svg",
        "fig_growth.svg",
        "fig_throughput.svg",
        "fig_work_precision_gap_sphere3.svg",
        "fig_work_precision_margin_sphere3.svg",
        "fig_flow_gap.svg",
        "fig_flow_tensions.svg",
        "fig_budget_gap.svg",
    ] {
        assert!(svgs.contains(&name.to_string()), "missing {name}: {svgs:?}");
    }
    // the budgets: one panel per budget but the converged run, a row per solver with the
    // ticks within every limit and the median of the finite gaps, the off-domain ticks counted
    let svg = std::fs::read_to_string(dir.join("fig_budget_gap.svg")).unwrap();
    assert!(svg.contains("budget: 1 iteration") && svg.contains("budget: 2 iterations"));
    assert!(!svg.contains("budget: converged"));
    assert!(caption(&files, "fig_budget_gap.svg").contains("10 consecutive ticks of paper-ellipse after its first"));
    assert!(md.contains("Every solver on a per-tick budget"), "{md}");
    assert!(md.contains("| converged: within limits | converged: median gap | 1 iteration: within limits |"), "{md}");
    assert!(md.contains("newton-ls | 10/10 | 0 | 10/10 | 0.0001 | 10/10 | 1e-8 |"), "{md}");
    assert!(md.contains("clarabel-socp | 10/10 | 1e-13 | 6/10 | 0.5 (4 off) | - | - |"), "{md}");
    // the dynamic-optimisation figures state the settled gap and every run's facts
    let gap = caption(&files, "fig_flow_gap.svg");
    assert!(gap.contains("flow, zeta = 400 1/s"), "{}", gap);
    let ten = caption(&files, "fig_flow_tensions.svg");
    assert!(ten.contains("10 of 10 ticks within every limit"), "{}", ten);
    // the work-precision gap figure draws the minimiser of V and says why the other is left out
    let wp = caption(&files, "fig_work_precision_gap_sphere3.svg");
    assert!(wp.contains("newton-ls: gap 1e-5 at 40 us (tolerance 1e-4) to 1e-9 at 60 us (1e-8)"), "{}", wp);
    assert!(wp.contains("minimise another objective") && wp.contains("clarabel-margin"));
    assert!(wp.contains("first 3 instances of sphere3"), "{}", wp);
    // the title is escaped, configuration/versions/machine are shown
    assert!(html.contains("synthetic &lt;report&gt; &amp; test"));
    assert!(html.contains("paper.json") && html.contains("0.1.0") && html.contains("2 cores, test machine"));
    assert!(md.contains("| hand | paper.json |"));
    // the opening paragraph: newton-tr takes half of newton-ls's median on sphere3
    // (medians 12.5 and 6.25 us, by construction), and the violated / failed answers
    let found = files.findings.join(" ");
    // one table, not a sentence per set: set, fastest, its median, against the reference,
    // the faster solvers that did not answer every instance
    assert!(!found.contains("is fastest by median"), "{found}");
    assert!(md.contains("| sphere3 | newton-tr | 6.25 us | 0.5x the median of newton-ls (12.5 us) | - |"), "{md}");
    // answers other than optimal: counted in the opening, per solver in a table
    assert!(found.contains("2 of 3 solvers returned answers other than optimal, 2 in all"), "{found}");
    assert!(md.contains("| newton-tr | 1 violated | 0.25 |"), "{md}");
    assert!(md.contains("| clarabel-socp | 1 numerical_error | - |"), "{md}");
    // on paper-ellipse only newton-ls answered every instance; newton-tr (0.8x) is faster
    // but has a violated answer
    assert!(md.contains("| paper-ellipse | newton-ls | "), "{md}");
    assert!(md.contains(" | newton-tr (0.8x) |"), "{md}");
    // exact solvers: worst relative difference 1e-10 (newton-tr on sphere3) < 1e-6
    assert!(found.contains("agree on all"), "{found}");
    // at matched accuracy only newton-ls's 1e-8 rows qualify (gap 1e-9; 1e-5 at 1e-4 does
    // not, clarabel-margin's 0.3 never does)
    assert!(md.contains("| sphere3 | 3 | newton-ls | 1e-8 | 60 us | - |"), "{md}");
    assert!(html.contains(&files.findings[0]), "{}", files.findings[0]);
    assert!(files.findings[0].contains("48 (solver, instance) results"), "{}", files.findings[0]);
}

#[test]
fn the_output_is_deterministic() {
    let (a, b) = (tmpdir("report-det-a"), tmpdir("report-det-b"));
    write_report(&a, &inputs(true)).unwrap();
    write_report(&b, &inputs(true)).unwrap();
    let names = svg_files(&a);
    assert_eq!(names, svg_files(&b));
    for n in names.iter().map(String::as_str).chain(["index.html", "index.md"]) {
        assert_eq!(std::fs::read(a.join(n)).unwrap(), std::fs::read(b.join(n)).unwrap(), "{n} differs");
    }
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn missing_trajectory_is_skipped_and_said() {
    let dir = tmpdir("report-notraj");
    let mut inp = inputs(false);
    inp.solver_margins = None;
    let files = write_report(&dir, &inp).unwrap();
    let svgs = svg_files(&dir);
    // the motion figures and the margins along the trajectory (not the work-precision ones,
    // nor the dynamic-optimisation runs, which have data of their own)
    let motion = |n: &&String| !n.starts_with("fig_work_precision") && !n.starts_with("fig_flow");
    assert!(!svgs
        .iter()
        .filter(motion)
        .any(|n| n.contains("snapshots") || n.contains("tensions") || n.contains("margin")));
    assert!(svgs.contains(&"fig_performance_profile.svg".to_string()));
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("Not drawn"));
    for s in &files.skipped {
        assert!(html.contains(&s.title.replace('\'', "&#39;")), "{} not listed", s.title);
    }
    let titles: Vec<&str> = files.skipped.iter().map(|s| s.title.as_str()).collect();
    assert!(titles.iter().any(|t| t.contains("Fig. 3")) && titles.iter().any(|t| t.contains("Figs. 5-6")));
    assert!(titles.iter().any(|t| t.contains("margin per solver")));
}

#[test]
fn nothing_at_all_still_writes_an_index() {
    let dir = tmpdir("report-empty");
    let files = write_report(&dir, &ReportInputs::default()).unwrap();
    assert!(files.figures.is_empty());
    assert!(files.index_html.exists() && files.index_md.exists());
}

fn timed(set: &str, index: usize, solver: &str, status: &str, seconds: f64) -> BenchRecord {
    let mut r = rec(set, index, 4, solver, status, 0.0, 1.0, 1);
    r.solve_seconds = seconds;
    r
}

#[test]
fn performance_profile_by_hand() {
    // A: 1, 2, 4 s; B: 2, 1 s, failed. Best: 1, 1, 4.
    // ratios A: 1, 2, 1 -> rho_A(1) = 2/3, rho_A(2) = 1
    // ratios B: 2, 1, inf -> rho_B(1) = 1/3, rho_B(2) = 2/3, never more
    let r = vec![
        timed("s", 0, "A", "optimal", 1.0),
        timed("s", 0, "B", "optimal", 2.0),
        timed("s", 1, "A", "optimal", 2.0),
        timed("s", 1, "B", "optimal", 1.0),
        timed("s", 2, "A", "optimal", 4.0),
        timed("s", 2, "B", "max_iterations", 0.5),
    ];
    let p = PerformanceProfile::from_records(&r, 1e-9);
    let (a, b) = (p.solver_index("A").unwrap(), p.solver_index("B").unwrap());
    let close = |x: f64, y: f64| (x - y).abs() < 1e-12;
    assert!(close(p.rho(a, 1.0), 2.0 / 3.0));
    assert!(close(p.rho(a, 1.999), 2.0 / 3.0));
    assert!(close(p.rho(a, 2.0), 1.0));
    assert!(close(p.rho(b, 1.0), 1.0 / 3.0));
    assert!(close(p.rho(b, 2.0), 2.0 / 3.0));
    assert!(close(p.rho(b, 1e300), 2.0 / 3.0));
    assert!(close(p.rho(b, f64::INFINITY), 2.0 / 3.0), "a failed solve is never within tau");
    assert!(p.ratios[b][2].is_infinite());
    assert_eq!(p.max_finite_ratio(), 2.0);
    assert_eq!(p.unsolved_instances(), 0);
    // the step curve ends at the fraction solved
    assert_eq!(p.curve(b, 4.0).last().copied(), Some((4.0, 2.0 / 3.0)));
    assert_eq!(p.curve(a, 4.0)[0], (1.0, 2.0 / 3.0));
}

#[test]
fn certificates_count_only_when_not_contradicted() {
    // instance 0: A certifies infeasible, B finds an optimum -> A failed.
    // instance 1: both certify infeasible -> both succeed, A faster.
    // instance 2: nobody finds a feasible y; B returns V's minimiser (violated) -> B succeeds.
    // instance 3: A returns violated while B finds an optimum -> A failed.
    // instance 4: every solver fails -> unsolved, counts against everyone.
    let r = vec![
        timed("s", 0, "A", "infeasible", 1.0),
        timed("s", 0, "B", "optimal", 3.0),
        timed("s", 1, "A", "infeasible", 1.0),
        timed("s", 1, "B", "infeasible", 4.0),
        timed("s", 2, "A", "numerical_error", 1.0),
        timed("s", 2, "B", "violated", 1.0),
        timed("s", 3, "A", "violated", 1.0),
        timed("s", 3, "B", "optimal", 2.0),
        timed("s", 4, "A", "numerical_error", 1.0),
        timed("s", 4, "B", "max_iterations", 1.0),
    ];
    let p = PerformanceProfile::from_records(&r, 1e-9);
    let (a, b) = (p.solver_index("A").unwrap(), p.solver_index("B").unwrap());
    assert_eq!(p.ratios[a], vec![f64::INFINITY, 1.0, f64::INFINITY, f64::INFINITY, f64::INFINITY]);
    assert_eq!(p.ratios[b], vec![1.0, 4.0, 1.0, 1.0, f64::INFINITY]);
    assert_eq!(p.unsolved_instances(), 1);
    assert!((p.rho(b, 10.0) - 4.0 / 5.0).abs() < 1e-12);
}

#[test]
fn zero_times_use_the_floor() {
    let r = vec![timed("s", 0, "A", "optimal", 0.0), timed("s", 0, "B", "optimal", 2e-9)];
    let p = PerformanceProfile::from_records(&r, 1e-9);
    assert_eq!(p.ratios[0][0], 1.0);
    assert!((p.ratios[1][0] - 2.0).abs() < 1e-12);
}

#[test]
fn log_axes_take_zero_negative_and_nan_without_panicking() {
    let mut c = XyChart::new("log-log with bad values", Axis::log10("x [1]", 1e-3), Axis::log10("y [s]", 1e-16));
    c.lines.push(Line::new(
        "bad",
        RGBColor(0, 0, 0),
        vec![(0.0, 0.0), (-1.0, 5.0), (1.0, -2.0), (f64::NAN, 1.0), (2.0, f64::INFINITY), (10.0, 1e-3), (100.0, 1.0)],
    ));
    let (svg, clamps) = render_xy(&c, (400, 300), "test").unwrap();
    assert!(svg.contains("<text"));
    assert_eq!(clamps.x.clamped, 2, "0 and -1 on x");
    assert_eq!(clamps.y.clamped, 2, "0 and -2 on y");
    assert_eq!(clamps.x.dropped + clamps.y.dropped, 2, "NaN and inf");
    assert!(clamps.note("sizes", "times").contains("drawn at"));
    // only non-positive values at all
    let mut c = XyChart::new("all zero", Axis::linear("x [1]"), Axis::log10("y [s]", 1e-9));
    c.lines.push(Line::new("zeros", RGBColor(0, 0, 0), vec![(0.0, 0.0), (1.0, -1.0)]));
    render_xy(&c, (400, 300), "test").unwrap();
    // empty lines
    let mut c = XyChart::new("empty", Axis::log2("tau", 1.0), Axis::log10("y", 1e-9));
    c.lines.push(Line::new("none", RGBColor(0, 0, 0), Vec::new()));
    render_xy(&c, (400, 300), "test").unwrap();
    // boxes of zeros on a log axis
    let b = BoxChart {
        title: "gaps".into(),
        categories: vec!["a".into(), "b".into()],
        x_label: "set".into(),
        y: Axis::log10("gap", 1e-16),
        groups: vec![BoxGroup {
            label: "s".into(),
            color: RGBColor(0, 0, 0),
            values: vec![vec![0.0, 0.0, -1.0], vec![]],
        }],
        hlines: Vec::new(),
    };
    let (svg, clamp) = render_boxes(&b, (400, 300), "test").unwrap();
    assert!(svg.contains("<text"));
    assert_eq!(clamp.clamped, 3);
}

#[test]
fn report_with_zero_times_and_gaps_says_so() {
    let dir = tmpdir("report-zeros");
    let mut inp = inputs(false);
    for r in inp.records.iter_mut() {
        r.solve_seconds = 0.0;
    }
    inp.summary.clear(); // recomputed from the records
    let files = write_report(&dir, &inp).unwrap();
    let gap = caption(&files, "fig_gap.svg");
    assert!(gap.contains("drawn at 1e-16"), "{}", gap);
    let t = caption(&files, "fig_solve_time_sphere3.svg");
    assert!(t.contains("drawn at"), "{}", t);
}

#[test]
fn inconsistent_trajectory_is_a_typed_error() {
    let mut inp = inputs(true);
    inp.trajectory.as_mut().unwrap().tensions[2].values.pop();
    match write_report(&tmpdir("report-bad"), &inp) {
        Err(ReportError::Input { field, .. }) => assert_eq!(field, "trajectory.tensions[2] (right/close)"),
        other => panic!("expected an input error, got {other:?}"),
    }
    let mut inp = inputs(true);
    inp.trajectory.as_mut().unwrap().reference_margin_n.pop();
    match write_report(&tmpdir("report-bad-reference"), &inp) {
        Err(ReportError::Input { field, .. }) => assert_eq!(field, "trajectory.reference_margin_n"),
        other => panic!("expected an input error, got {other:?}"),
    }
    let mut inp = inputs(true);
    inp.trajectory.as_mut().unwrap().reference_limit.pop();
    match write_report(&tmpdir("report-bad-limit"), &inp) {
        Err(ReportError::Input { field, .. }) => assert_eq!(field, "trajectory.reference_limit"),
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// Where the reference motion stays feasible, the caption gives its lowest margin and the
/// limit that sets it.
#[test]
fn contact_margin_caption_names_the_tightest_reference_limit() {
    let dir = tmpdir("report-reference-tight");
    let mut inp = inputs(true);
    let t = inp.trajectory.as_mut().unwrap();
    let k = 7;
    for (j, m) in t.reference_margin_n.iter_mut().enumerate() {
        *m = if j == k { 0.125 } else { 0.5 };
    }
    t.reference_limit[k] = "finger2/pad friction".into();
    let at = t.time_s[k];
    let files = write_report(&dir, &inp).unwrap();
    let f = caption(&files, "fig_contact_margins.svg");
    let expect =
        format!("lowest 0.125 N at t = {} s (finger2/pad friction)", handforce_problems::number::fmt_num(at, Some(3)));
    assert!(f.contains("stays positive"), "{}", f);
    assert!(f.contains(&expect), "{} / {expect}", f);
}

/// The contact-margin caption says where the reference motion itself becomes infeasible.
#[test]
fn contact_margin_caption_names_where_the_reference_fails() {
    let dir = tmpdir("report-reference-caption");
    let files = write_report(&dir, &inputs(true)).unwrap();
    let f = caption(&files, "fig_contact_margins.svg");
    // 0.5 - 0.3 t < 0 from t = 5/3 s; the first tick past it is 66/39 = 1.692 s
    assert!(f.contains("no controller"), "{}", f);
    assert!(f.contains("t = 1.69 s (t7 min tension)"), "{}", f);
}

/// The controller's view: cold against warm medians on the warm pass's ticks, and which
/// solvers fit a 1 kHz period, in the caption and in the opening paragraph.
#[test]
fn warm_start_figure_compares_with_the_cold_run_and_the_budget() {
    let dir = tmpdir("report-warm");
    let files = write_report(&dir, &inputs(true)).unwrap();
    let f = caption(&files, "fig_warm_start.svg");
    let svg = std::fs::read_to_string(dir.join("fig_warm_start.svg")).unwrap();
    assert!(svg.contains("1 kHz period (1000 us)"), "the budget line is in the legend");
    // 9 ticks: cold newton-ls 30..38 us (median 34, 7 iterations), warm 3.0..3.8 (median 3.4,
    // the nearest-rank 99th percentile 3.8, 2 iterations); with 2 us after ticks 3 and 6, a
    // tick's work is 3.0 .. 5.6 us, mean (30.6 + 4) / 9 = 3.84 us
    assert!(f.contains("first 9 consecutive ticks of paper-ellipse"), "{}", f);
    assert!(f.contains("newton-ls 34 -> 3.4 us, 99th percentile 3.8 us (7 -> 2 iterations)"), "{}", f);
    assert!(f.contains("newton-ls on 2 of 9 ticks (a tick's whole work: mean 3.84 us, 99th percentile 5.6 us)"), "{f}");
    assert!(svg.contains("warm, with the work after the answer"), "the third box is in the legend");
    assert!(f.contains("optimal on every tick: newton-ls ("), "{}", f);
    assert!(!f.contains("every tick: newton-ls (3.8 us), newton-tr"), "{}", f);
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    assert!(md.contains("newton-ls is fastest among the solvers optimal on every tick: median 3.4 us"), "{md}");
    assert!(md.contains("99th 3.8 us (34 us cold); with the work after 2 of its answers"), "{md}");
    assert!(md.contains("a tick's whole work averages 3.84 us."), "{md}");
    assert!(md.contains("at the 95th percentile: newton-ls."), "{md}");
    // the paper's flexor claim, as the run measured it
    assert!(
        md.contains("tendons 1 and 3 carry a median 9.5 times the mean of tendons 2 and 4-8 (third finger;"),
        "{md}"
    );
    // without a warm pass the figure is listed as not drawn
    let mut inp = inputs(true);
    inp.warm_records.clear();
    let files = write_report(&tmpdir("report-no-warm"), &inp).unwrap();
    assert!(files.figures.iter().all(|f| f.file != "fig_warm_start.svg"));
    assert!(files.skipped.iter().any(|s| s.reason.contains("warm")), "{:?}", files.skipped);
}

#[test]
fn margins_follow_instance_order_and_times() {
    let mut r = records();
    r.reverse();
    let times: Vec<f64> = (0..10).map(|k| 0.1 * k as f64).collect();
    let m = solver_margins_from_records(&r, "paper-ellipse", Some(&times)).unwrap();
    assert_eq!(m.x_axis, TickAxis::TimeS);
    let tr = m.series.iter().find(|s| s.solver == "newton-tr").unwrap();
    assert_eq!(tr.x, times);
    assert_eq!(tr.min_margin_n[4], -0.25);
    assert!((tr.min_margin_n[9] - 0.19).abs() < 1e-12);
    // too few times: indices
    let m = solver_margins_from_records(&r, "paper-ellipse", Some(&times[..3])).unwrap();
    assert_eq!(m.x_axis, TickAxis::Index);
    assert_eq!(m.series[0].x[9], 9.0);
    assert!(solver_margins_from_records(&r, "nope", None).is_none());
}

/// A report written into the folder of an earlier one keeps none of its figures, and with
/// one problem size the cost-of-growth figures are not drawn but listed as not drawn.
#[test]
fn a_reused_folder_keeps_only_this_reports_figures() {
    let dir = tmpdir("report-reused");
    write_report(&dir, &inputs(true)).unwrap();
    assert!(dir.join("fig_snapshots.svg").is_file() && dir.join("fig_growth.svg").is_file());
    let mut one = inputs(false);
    one.solver_margins = None;
    for list in [&mut one.records, &mut one.warm_records, &mut one.precision_records] {
        list.retain(|r| r.set == "sphere3");
    }
    let files = write_report(&dir, &one).unwrap();
    let mut written: Vec<String> = files.figures.iter().map(|f| f.file.clone()).collect();
    written.sort();
    assert_eq!(svg_files(&dir), written, "only this report's figures are in the folder");
    assert!(!dir.join("fig_snapshots.svg").exists() && !dir.join("fig_growth.svg").exists());
    let skipped: Vec<&str> = files.skipped.iter().map(|s| s.title.as_str()).collect();
    for title in ["median solve time vs problem size", "median iterations vs problem size"] {
        assert!(skipped.iter().any(|t| t.contains(title)), "{title} not listed: {skipped:?}");
    }
    assert!(files.skipped.iter().any(|s| s.reason.contains("only one problem size")));
}

/// The caption of the figure `file` of a written report.
fn caption<'a>(files: &'a ReportFiles, file: &str) -> &'a str {
    &files.figures.iter().find(|f| f.file == file).unwrap_or_else(|| panic!("no {file}: {:?}", files.skipped)).caption
}

/// The text of every `<text>` element of an SVG, unescaped as far as these labels need.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("</text>")
        .filter_map(|chunk| chunk.rfind("<text").map(|at| &chunk[at..]))
        .filter_map(|tag| tag.split_once('>').map(|(_, text)| text.trim().replace("&amp;", "&")))
        .collect()
}

/// The section of a Markdown page under `heading`, up to the next heading of its level.
fn md_section<'a>(md: &'a str, heading: &str) -> &'a str {
    let start = md.find(heading).unwrap_or_else(|| panic!("no {heading:?} in {md}"));
    let body = &md[start + heading.len()..];
    &body[..body.find("\n## ").unwrap_or(body.len())]
}

/// Small multiples for any hand: one panel per finger of the hand (here two that differ), the
/// tendons and connections labelled by their names, never by number.
#[test]
fn tensions_and_contact_margins_are_drawn_one_panel_per_finger() {
    let dir = tmpdir("report-panels");
    let files = write_report(&dir, &inputs(true)).unwrap();
    for (file, series) in [("fig_tensions.svg", &TENDONS[..]), ("fig_contact_margins.svg", &CONNECTIONS[..])] {
        let texts = svg_texts(&std::fs::read_to_string(dir.join(file)).unwrap());
        // a panel per finger, titled by the finger, with its own time axis
        assert_eq!(texts.iter().filter(|t| *t == "time [s]").count(), 2, "{file}: {texts:?}");
        for finger in ["left", "right"] {
            assert_eq!(texts.iter().filter(|t| *t == finger).count(), 1, "{file}: panel {finger}: {texts:?}");
        }
        // each series in the legend of its finger's panel, by name: a name as often as fingers have it
        for (_, name) in series {
            let fingers = series.iter().filter(|(_, n)| n == name).count();
            assert_eq!(texts.iter().filter(|t| t == name).count(), fingers, "{file}: {name}: {texts:?}");
        }
        assert!(!texts.iter().any(|t| t.starts_with("tendon ")), "{file}: tendons by number: {texts:?}");
        let f = caption(&files, file);
        assert!(f.contains("one panel per finger of the hand file (left, right)"), "{}", f);
    }
    // tension k of TENDONS is 0.5 + 0.1 k + 0.2 sin t, t in [0, 3]: smallest at t = 0, the
    // first tendon of each finger
    let f = caption(&files, "fig_tensions.svg");
    assert!(f.contains("Smallest per finger: left/close 0.5 N at t = 0 s; right/close 0.7 N at t = 0 s."), "{}", f);
    // the paper's split by tendon number is gone
    assert!(files.figures.iter().all(|f| !f.file.starts_with("fig_tensions_")), "{:?}", files.figures);
}

/// What holds per set is said once: the opening's bullets name at most one set each and no
/// two begin alike; the matched-accuracy comparison is one table with a row per set, the
/// passes of the solvers that solve in passes a table among the details.
#[test]
fn the_opening_has_no_sentence_repeated_per_set() {
    let dir = tmpdir("report-opening");
    let mut inp = inputs(true);
    // clarabel-socp solves in 2 or 3 passes, alternately, on both sets
    for r in inp.records.iter_mut().filter(|r| r.solver == "clarabel-socp") {
        r.passes = Some(2 + r.index % 2);
    }
    // the same sweep on a second set
    let second: Vec<BenchRecord> = precision_records()
        .into_iter()
        .map(|mut r| {
            r.set = "paper-ellipse".into();
            r.instance = format!("paper-ellipse/{:03}", r.index);
            r
        })
        .collect();
    inp.precision_records.extend(second);
    write_report(&dir, &inp).unwrap();
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    let opening = md_section(&md, "## What was run and what it found");
    let bullets: Vec<&str> = opening.lines().filter(|l| l.starts_with("- ")).collect();
    assert!(bullets.len() >= 3, "{opening}");
    for b in &bullets {
        let named = ["sphere3", "paper-ellipse"].iter().filter(|s| b.contains(*s)).count();
        assert!(named <= 1, "a bullet names {named} sets: {b}");
    }
    let start = |b: &str| b.split_whitespace().take(4).collect::<Vec<_>>().join(" ");
    for (k, a) in bullets.iter().enumerate() {
        for b in &bullets[k + 1..] {
            assert_ne!(start(a), start(b), "two bullets begin alike:\n{a}\n{b}");
        }
    }
    // matched accuracy: one sentence, a row per set (newton-ls qualifies at 1e-8 only, 60 us;
    // clarabel-margin's gap 0.3 never does)
    assert_eq!(opening.matches("At matched accuracy").count(), 1, "{opening}");
    for set in ["sphere3", "paper-ellipse"] {
        assert!(opening.contains(&format!("| {set} | 3 | newton-ls | 1e-8 | 60 us | - |")), "{opening}");
    }
    // passes: not in the opening; among the details, per set: median of 2, 3, 2, 3, ... = 2.5,
    // at most 3, 14 iterations on sphere3 and 16 on paper-ellipse (the records' counts)
    assert!(!opening.contains("passes"), "{opening}");
    let details = md_section(&md, "## Summary");
    assert!(details.contains("| clarabel-socp | sphere3 | 2.5 | 3 | 14 |"), "{details}");
    assert!(details.contains("| clarabel-socp | paper-ellipse | 2.5 | 3 | 16 |"), "{details}");
}

/// The QP route along the motion (`ReportInputs::hot_records`, a hot-start file's answers):
/// each outside solver `S` cold and `S-hot` hot-started, paired, drawn against the warm pass
/// on the ticks both solved, with the judge's optimal counts; the opening paragraph gives the
/// fastest warm solver's ratio to the hot-started median. Without the file the figure is
/// listed as not drawn.
#[test]
fn hot_start_figure_pairs_the_outside_solver_with_the_warm_pass() {
    let inp = inputs(true);
    assert_eq!(inp.hot_records.len(), 14, "the answers of `hot_records`");
    let dir = tmpdir("report-hot");
    let files = write_report(&dir, &inp).unwrap();
    let f = caption(&files, "fig_hot_start.svg");
    // daqp: cold 5 us on every tick, one answer violated; hot 1.0 .. 1.6 us (median 1.3, the
    // nearest-rank 99th percentile 1.6); newton-ls warm on ticks 0..6: 3.0 .. 3.6 (median 3.3)
    assert!(
        f.contains("daqp (outside) cold 5 us (6 of 7 judged optimal), hot-started 1.3 us, 99th percentile 1.6 us (7 of 7 optimal)"),
        "{f}"
    );
    assert!(
        f.contains("newton-ls warm 3.3 us, 99th percentile 3.6 us, on 7 ticks, 2.54x daqp (outside)'s hot median"),
        "{f}"
    );
    // clarabel-socp failed a warm tick: not drawn against the outside solver
    assert!(!f.contains("clarabel-socp warm"), "{f}");
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    assert!(
        md.contains("daqp (outside) hot-started 1.3 us (7 of 7 answers judged optimal; 5 us cold), newton-ls warm 3.3 us: 2.54x on the same 7 ticks"),
        "{md}"
    );
    let svg = std::fs::read_to_string(dir.join("fig_hot_start.svg")).unwrap();
    assert!(svg_texts(&svg).iter().any(|t| t == "daqp (outside)"), "the outside solver in the legend");
    // without a hot-start file
    let mut inp = inputs(true);
    inp.hot_records.clear();
    let files = write_report(&tmpdir("report-no-hot"), &inp).unwrap();
    assert!(files.figures.iter().all(|f| f.file != "fig_hot_start.svg"));
    assert!(files.skipped.iter().any(|s| s.reason.contains("hot-start")), "{:?}", files.skipped);
}
