//! The open benchmark: a recording is a problem set, every verb takes the same targets,
//! outside answers are scored with the same yardstick and shown in the report, and a round
//! trip through an exported file and an outside solve (Clarabel's own JSON loader standing
//! in for the outside solver) comes back scored.

mod common;

use std::path::Path;

use common::{assert_usage_error, bin, stderr, tmpdir};
use serde_json::Value;

fn run_ok(args: &[&str]) -> String {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    String::from_utf8(o.stdout).unwrap()
}

fn json_lines(text: &str) -> Vec<Value> {
    text.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_recording_is_a_problem_set_for_every_verb() {
    let dir = tmpdir("open-recording");
    let run = dir.join("grasp");
    run_ok(&["record", "--duration", "0.2", "--out", s(&run)]);
    let text = std::fs::read_to_string(run.join("problems.jsonl")).unwrap();
    let lines: Vec<Value> = json_lines(&text);
    assert_eq!(lines.len(), 100);
    assert_eq!(lines[0]["name"], "grasp/t0000");
    assert_eq!(lines[99]["name"], "grasp/t0099");
    assert_eq!(lines[7]["format"], "handforce.instance");
    // the same command gives the same bytes
    let again = dir.join("again/grasp");
    run_ok(&["record", "--duration", "0.2", "--out", s(&again)]);
    assert_eq!(text, std::fs::read_to_string(again.join("problems.jsonl")).unwrap());

    // solve, bench, export take the folder
    let solved = json_lines(&run_ok(&["solve", s(&run), "--solver", "newton-ls", "--json"]));
    assert_eq!(solved.len(), 100);
    assert!(solved.iter().all(|r| r["status"] == "optimal"), "the default run is feasible at every tick");
    let bench_out = dir.join("bench");
    let rows = json_lines(&run_ok(&[
        "bench",
        "--sets",
        s(&run),
        "--solvers",
        "newton-ls",
        "--repeat",
        "1",
        "--limit",
        "5",
        "--json",
        "--out",
        s(&bench_out),
    ]));
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|r| r["set"] == "grasp"), "the set is named after the folder");
    let cbf = dir.join("cbf");
    run_ok(&["export", s(&run), "--format", "cbf", "--out", s(&cbf)]);
    assert_eq!(std::fs::read_dir(&cbf).unwrap().count(), 100);

    // answers taken from solve --json itself score the same
    let answers = dir.join("answers.jsonl");
    std::fs::write(&answers, run_ok(&["solve", s(&run), "--solver", "newton-ls", "--json"])).unwrap();
    let scored = json_lines(&run_ok(&["score", s(&answers), "--sets", s(&run), "--json"]));
    assert_eq!(scored.len(), 100);
    for (a, b) in solved.iter().zip(&scored) {
        assert_eq!(a["instance"], b["instance"]);
        assert_eq!(a["objective"], b["objective"], "{}", a["instance"]);
        assert_eq!(a["max_violation"], b["max_violation"]);
        assert_eq!(a["status"], b["status"]);
        assert!(b["gap"].as_f64().unwrap().abs() <= 1e-9, "{}", b["gap"]);
    }

    // the report of finger and the recording, with the answers as an outside solver
    let renamed = dir.join("mine.jsonl");
    let text = std::fs::read_to_string(&answers).unwrap().replace("\"solver\":\"newton-ls\"", "\"solver\":\"mine\"");
    std::fs::write(&renamed, text).unwrap();
    let report = dir.join("report");
    run_ok(&[
        "report",
        "--sets",
        &format!("finger,{}", s(&run)),
        "--external",
        s(&renamed),
        "--solvers",
        "newton-ls",
        "--repeat",
        "1",
        "--limit",
        "10",
        "--out",
        s(&report),
    ]);
    let index = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(index.contains("mine (outside)</td>"), "the outside solver has a row of its own");
    let plotted = std::fs::read_dir(&report)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .filter(|p| std::fs::read_to_string(p).unwrap().contains("mine (outside)"))
        .count();
    assert!(plotted >= 3, "{plotted} plots name the outside solver");
    for fig in ["fig_snapshots.svg", "fig_tracking_error.svg", "fig_tensions.svg", "fig_contact_margins.svg"] {
        assert!(report.join(fig).is_file(), "motion figure {fig} of the recording");
    }
    assert!(index.contains("recording"), "the title names the recording");
}

#[test]
fn targets_that_are_not_problem_sets_are_named() {
    let dir = tmpdir("open-bad-targets");
    let run = dir.join("short");
    run_ok(&["record", "--duration", "0.02", "--out", s(&run)]);
    // a folder of instance files and a .jsonl file are targets too
    let files = dir.join("files");
    run_ok(&["export", s(&run), "--out", s(&files)]);
    assert_eq!(json_lines(&run_ok(&["solve", s(&files), "--json"])).len(), 10);
    let jsonl = run.join("problems.jsonl");
    assert_eq!(json_lines(&run_ok(&["solve", s(&jsonl), "--json"])).len(), 10);
    // one instance of the recording by its own name, the folder given by its path
    let one = json_lines(&run_ok(&["solve", &format!("{}/t0003", s(&run)), "--json"]));
    assert_eq!(one.len(), 1);
    assert_eq!(one[0]["instance"], "short/t0003");
    let o = bin().args(["solve", &format!("{}/t0099", s(&run))]).output().unwrap();
    assert_usage_error(&o, &["short/t0099", "its first is \"short/t0000\""]);
    // commas and several arguments
    let both = json_lines(&run_ok(&["solve", &format!("{},finger/003", s(&files)), "sphere3/001", "--json"]));
    assert_eq!(both.len(), 12);
    // truncated in the middle of its last line
    let text = std::fs::read_to_string(&jsonl).unwrap();
    let cut = dir.join("cut/problems.jsonl");
    std::fs::create_dir_all(cut.parent().unwrap()).unwrap();
    std::fs::write(&cut, &text[..text.len() - 200]).unwrap();
    let o = bin().args(["solve", s(cut.parent().unwrap())]).output().unwrap();
    assert_usage_error(&o, &["problems.jsonl", "line 10"]);
    // an old recording: states but no problems
    std::fs::remove_file(&jsonl).unwrap();
    let o = bin().args(["bench", "--sets", s(&run), "--out", s(&dir.join("b"))]).output().unwrap();
    assert_usage_error(&o, &["problems.jsonl", "record it again"]);
    // neither a set nor a path
    let o = bin().args(["solve", "no-such-set"]).output().unwrap();
    assert_usage_error(&o, &["\"no-such-set\"", "neither a problem set"]);
    let o = bin().args(["solve", ","]).output().unwrap();
    assert_usage_error(&o, &["no target"]);
}

#[test]
fn bad_answers_are_errors_or_error_rows_never_optimal() {
    let dir = tmpdir("open-bad-answers");
    let good = json_lines(&run_ok(&["solve", "finger/001", "--json"]));
    let y = good[0]["y"].clone();
    let short: Vec<Value> = y.as_array().unwrap()[1..].to_vec();
    let mut with_null = y.clone();
    with_null[0] = Value::Null;
    let rows = [
        serde_json::json!({"instance": "finger/001", "solver": "a", "y": short}),
        serde_json::json!({"instance": "finger/001", "solver": "b", "y": with_null}),
        serde_json::json!({"instance": "finger/999", "solver": "c", "y": y}),
        serde_json::json!({"instance": "finger/001", "solver": "d", "y": y, "status": "great"}),
        // newton-ls's y holds every limit: it refutes a claim of infeasibility
        serde_json::json!({"instance": "finger/001", "solver": "e", "y": y, "status": "infeasible"}),
        serde_json::json!({"instance": "finger/001", "solver": "f", "y": y, "status": "max_iterations"}),
        // the right point, but the digest of another version of the instance
        serde_json::json!({"instance": "finger/001", "solver": "g", "y": y, "instance_digest": "fnv1a64:0123456789abcdef"}),
    ];
    assert_eq!(good[0]["status"], "optimal");
    let answers = dir.join("answers.jsonl");
    std::fs::write(&answers, rows.iter().map(|r| r.to_string() + "\n").collect::<String>()).unwrap();
    let out = json_lines(&run_ok(&["score", s(&answers), "--sets", "finger", "--json"]));
    assert_eq!(out.len(), 7);
    for (k, want) in [
        (0, "entries"),
        (1, "y[0]"),
        (2, "none of the targets"),
        (3, "\"great\""),
        (4, "claims infeasible"),
        (6, "another version of instance \"finger/001\""),
    ] {
        assert!(out[k]["status"].is_null(), "row {k}: {}", out[k]);
        assert!(out[k]["error"].as_str().unwrap().contains(want), "row {k}: {}", out[k]);
    }
    assert_eq!(out[5]["status"], "max_iterations", "the outside claim is kept, not upgraded to optimal");
    // bench --external shows each answer error and counts the answers it drops
    let o = bin()
        .args(["bench", "--sets", "finger", "--limit", "2", "--repeat", "1", "--solvers", "newton-ls"])
        .args(["--external", s(&answers), "--out", s(&dir.join("bench"))])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    for want in [
        "line 1: solver \"a\"",
        "line 2: solver \"b\"",
        "line 4",
        "line 5",
        "1 of 7 answers dropped",
        "finger/999",
        "1 of 7 answers are for another version of their instance",
        "6 of 7 answers carry no instance_digest",
    ] {
        assert!(err.contains(want), "bench stderr should say {want:?}: {err}");
    }
    // every row an error: the rows, then exit code 3
    std::fs::write(&answers, format!("{}\n{}\n", rows[0], rows[2])).unwrap();
    let o = bin().args(["score", s(&answers), "--sets", "finger", "--json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(json_lines(&String::from_utf8_lossy(&o.stdout)).len(), 2, "the rows are printed");
    assert!(String::from_utf8_lossy(&o.stderr).contains("none of the 2 answers could be judged"));
    // an empty file, and a second answer of a solver for the same instance, are errors
    std::fs::write(&answers, "\n  \n").unwrap();
    let o = bin().args(["score", s(&answers), "--sets", "finger"]).output().unwrap();
    assert_usage_error(&o, &["answers.jsonl", "no answers"]);
    std::fs::write(&answers, format!("{}\n{}\n{}\n", rows[5], rows[1], rows[5])).unwrap();
    let o = bin().args(["score", s(&answers), "--sets", "finger"]).output().unwrap();
    assert_usage_error(&o, &["answers.jsonl", "line 3", "\"f\"", "finger/001", "line 1"]);
    // a malformed line and a missing key stop with the line and the key named
    std::fs::write(&answers, format!("{}\n{{\"instance\": \"finger/001\", \"solver\"\n", rows[4])).unwrap();
    let o = bin().args(["score", s(&answers), "--sets", "finger"]).output().unwrap();
    assert_usage_error(&o, &["answers.jsonl", "line 2"]);
    std::fs::write(&answers, "{\"instance\": \"finger/001\", \"solver\": \"x\"}\n").unwrap();
    let o = bin().args(["score", s(&answers), "--sets", "finger"]).output().unwrap();
    assert_usage_error(&o, &["line 1", "`y`"]);
}

/// The round trip of the README's "Bring your own solver": export Clarabel's JSON, solve it
/// outside handforce (here with Clarabel's own loader), write the answers, score them, and
/// show them in the report.
#[test]
fn an_exported_instance_solved_outside_comes_back_scored() {
    use clarabel::solver::{DefaultSolver, IPSolver, SolverJSONReadWrite};
    let dir = tmpdir("open-round-trip");
    let exported = dir.join("exported");
    run_ok(&["export", "sphere3/000", "sphere3/001", "--format", "clarabel-json", "--out", s(&exported)]);
    let mut answers = String::new();
    for (name, e) in [("sphere3/000", "sphere3_000"), ("sphere3/001", "sphere3_001")] {
        let mut file = std::fs::File::open(exported.join(format!("{e}.clarabel.json"))).unwrap();
        let mut solver = DefaultSolver::<f64>::load_from_file(&mut file, None).unwrap();
        solver.solve();
        // the metadata says which variables are y and which version of the instance this is
        let text = std::fs::read_to_string(exported.join(format!("{e}.clarabel.json"))).unwrap();
        let meta: Value = serde_json::from_str::<Value>(&text).unwrap()["handforce"].clone();
        assert_eq!(meta["instance"], name);
        let y: Vec<f64> = meta["y_indices"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| solver.solution.x[i.as_u64().unwrap() as usize])
            .collect();
        let dim = json_lines(&run_ok(&["solve", name, "--json"]))[0]["y"].as_array().unwrap().len();
        assert_eq!(y.len(), dim);
        answers.push_str(&format!(
            "{}\n",
            serde_json::json!({"instance": name, "instance_digest": meta["instance_digest"], "solver": "clarabel-file",
                               "y": y, "solve_seconds": solver.solution.solve_time})
        ));
    }
    let path = dir.join("answers.jsonl");
    std::fs::write(&path, answers).unwrap();
    let scored = json_lines(&run_ok(&["score", s(&path), "--sets", "sphere3", "--json"]));
    for r in &scored {
        assert_eq!(r["status"], "optimal", "{r}");
        assert!(r["gap"].as_f64().unwrap().abs() <= 1e-6, "{r}");
    }
    let report = dir.join("report");
    run_ok(&[
        "report",
        "--sets",
        "sphere3",
        "--limit",
        "2",
        "--solvers",
        "newton-ls",
        "--repeat",
        "1",
        "--external",
        s(&path),
        "--out",
        s(&report),
    ]);
    assert!(std::fs::read_to_string(report.join("index.html")).unwrap().contains("clarabel-file (outside)"));
}

/// The committed answers of outside solvers (`reports/outside-answers.jsonl`, and
/// `reports/daqp-hot-start.jsonl` along the motion) are for the instances this build
/// records: `score` finds every answer's instance at the version it was exported at (its
/// digest), and judges every hot-start answer optimal, as `hot_start.py --check` did when
/// they were written. The recorder drives the plant with newton-ls, so a change to its answers
/// in their last bits changes the recorded ticks after it; this test says so instead of the
/// report's warning alone.
#[test]
fn the_committed_outside_answers_are_for_this_builds_instances() {
    let root = env!("CARGO_MANIFEST_DIR");
    let hot = format!("{root}/reports/daqp-hot-start.jsonl");
    let rows = json_lines(&run_ok(&["score", &hot, "--sets", "paper-ellipse", "--json"]));
    assert_eq!(rows.len(), 600);
    for r in &rows {
        assert_eq!(r["status"], "optimal", "{r}");
    }
    let outside = format!("{root}/reports/outside-answers.jsonl");
    let sets = "sphere3,finger,paper-ellipse,scale-f2,scale-f3,scale-f4,scale-f6,scale-f8,scale-f10";
    let o = bin().args(["score", &outside, "--sets", sets, "--json"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let rows = json_lines(&text);
    assert!(rows.len() >= 1000, "{} rows; {}", rows.len(), stderr(&o));
    for r in &rows {
        let reason = r["error"].as_str().unwrap_or("");
        assert!(!reason.contains("another version"), "{r}");
    }
}
