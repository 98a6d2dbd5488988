//! The command line as a user meets it: listing, solving, exporting, and bad input that
//! must exit with code 2 and one line naming the field, never a panic.

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;

mod common;
use common::{bench, bin, json_lines, stderr, tmpdir};

fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/tests/data/reference-sphere3.json")
}

/// Write a mutated copy of the reference instance and run `solve` on it.
fn solve_mutated(tag: &str, mutate: impl FnOnce(&mut Value)) -> Output {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(reference()).unwrap()).unwrap();
    mutate(&mut v);
    let dir = tmpdir(tag);
    let path = dir.join("bad.json");
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    bin().args(["solve", path.to_str().unwrap(), "--solver", "newton-ls"]).output().unwrap()
}

fn assert_usage_error(o: &Output, needle: &str) {
    common::assert_usage_error(o, &[needle]);
}

#[test]
fn problems_lists_the_sets() {
    let o = bin().arg("problems").output().unwrap();
    assert!(o.status.success());
    let names: Vec<String> = String::from_utf8_lossy(&o.stdout).lines().map(String::from).collect();
    assert!(names.contains(&"sphere3".to_string()) && names.contains(&"finger".to_string()), "{names:?}");
}

#[test]
fn solve_json_has_the_documented_keys() {
    let lines = json_lines(bin().args(["solve", reference().to_str().unwrap(), "--solver", "all", "--json"]));
    let solvers = String::from_utf8_lossy(&bin().arg("solvers").output().unwrap().stdout).lines().count();
    assert_eq!(lines.len(), solvers, "one object per solver");
    for l in &lines {
        for key in [
            "instance",
            "solver",
            "status",
            "objective",
            "max_violation",
            "min_margin",
            "iterations",
            "setup_seconds",
            "solve_seconds",
            "y",
        ] {
            assert!(l.get(key).is_some(), "missing {key} in {l}");
        }
        assert_eq!(l["instance"], "reference/sphere3");
        assert_eq!(l["y"].as_array().unwrap().len(), 6);
    }
}

#[test]
fn export_then_solve_gives_the_same_answer() {
    let dir = tmpdir("export");
    let o = bin()
        .args(["export", reference().to_str().unwrap(), "--format", "json", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let file = dir.join("reference_sphere3.json");
    assert!(file.is_file(), "named after the instance with / replaced by _");
    let solve = |p: &Path| -> f64 {
        let o = bin().args(["solve", p.to_str().unwrap(), "--json"]).output().unwrap();
        let v: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().next().unwrap()).unwrap();
        v["objective"].as_f64().unwrap()
    };
    assert_eq!(solve(&file), solve(&reference()));
}

#[test]
fn unknown_set_and_solver() {
    assert_usage_error(&bin().args(["solve", "no-such-set"]).output().unwrap(), "no-such-set");
    assert_usage_error(
        &bin().args(["solve", reference().to_str().unwrap(), "--solver", "simplex"]).output().unwrap(),
        "simplex",
    );
    assert_usage_error(&bin().args(["export", "no-such-set", "--out", "/tmp"]).output().unwrap(), "no-such-set");
}

#[test]
fn unwritable_out() {
    let dir = tmpdir("unwritable");
    let blocker = dir.join("file");
    std::fs::write(&blocker, "x").unwrap();
    let out = blocker.join("sub");
    let o = bin().args(["export", reference().to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert_usage_error(&o, "sub");
}

#[test]
fn malformed_json() {
    let dir = tmpdir("malformed");
    let path = dir.join("m.json");
    std::fs::write(&path, "{\"format\": \"handforce.instance\", \"version\": 1, ").unwrap();
    let o = bin().args(["solve", path.to_str().unwrap()]).output().unwrap();
    assert_usage_error(&o, "malformed");
}

#[test]
fn wrong_format_and_version() {
    assert_usage_error(&solve_mutated("fmt", |v| v["format"] = "other.thing".into()), "format");
    assert_usage_error(&solve_mutated("ver", |v| v["version"] = 2.into()), "version");
}

#[test]
fn non_finite_numbers_name_the_field() {
    // Python's json writes NaN/Infinity as bare tokens; they must be caught with the field
    let text = std::fs::read_to_string(reference()).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["particular"][3] = Value::String("@@NAN@@".into());
    v["kappa"] = Value::String("@@INF@@".into());
    let s = serde_json::to_string(&v).unwrap().replace("\"@@NAN@@\"", "NaN");
    let dir = tmpdir("nan");
    let p1 = dir.join("nan.json");
    std::fs::write(&p1, s.replace("\"@@INF@@\"", "0.05")).unwrap();
    assert_usage_error(&bin().args(["solve", p1.to_str().unwrap()]).output().unwrap(), "particular[3]");
    let s2 = serde_json::to_string(&v).unwrap().replace("\"@@NAN@@\"", "0.0").replace("\"@@INF@@\"", "Infinity");
    let p2 = dir.join("inf.json");
    std::fs::write(&p2, s2).unwrap();
    assert_usage_error(&bin().args(["solve", p2.to_str().unwrap()]).output().unwrap(), "kappa");
}

#[test]
fn bad_values_name_the_field() {
    assert_usage_error(&solve_mutated("idx", |v| v["contacts"][0]["force"][1] = 99.into()), "contacts[0].force[1]");
    assert_usage_error(&solve_mutated("neg", |v| v["contacts"][1]["normal"] = (-1).into()), "contacts[1].normal");
    assert_usage_error(&solve_mutated("fmin", |v| v["contacts"][2]["f_min"] = 50.0.into()), "contacts[2].f_min");
    assert_usage_error(&solve_mutated("mu", |v| v["contacts"][0]["mu"] = 0.0.into()), "contacts[0].mu");
    assert_usage_error(&solve_mutated("kappa", |v| v["kappa"] = (-0.1).into()), "kappa");
    assert_usage_error(
        &solve_mutated("rows", |v| {
            v["internal_basis"].as_array_mut().unwrap().pop();
        }),
        "internal_basis",
    );
    assert_usage_error(
        &solve_mutated("cols", |v| {
            v["internal_basis"][4].as_array_mut().unwrap().pop();
        }),
        "internal_basis[4]",
    );
    assert_usage_error(
        &solve_mutated("plen", |v| {
            v["particular"].as_array_mut().unwrap().pop();
        }),
        "internal_basis",
    );
    assert_usage_error(&solve_mutated("type", |v| v["contacts"][0]["mu"] = "high".into()), "contacts[0].mu");
    assert_usage_error(
        &solve_mutated("missing", |v| {
            v.as_object_mut().unwrap().remove("kappa");
        }),
        "kappa",
    );
    assert_usage_error(
        &solve_mutated("wrench", |v| {
            v["wrench"].as_array_mut().unwrap().pop();
        }),
        "wrench",
    );
    // a rank-deficient basis: two equal columns
    assert_usage_error(
        &solve_mutated("rank", |v| {
            for row in v["internal_basis"].as_array_mut().unwrap() {
                let a = row[0].clone();
                row[1] = a;
            }
        }),
        "rank",
    );
}

#[test]
fn export_conic_formats_one_file_per_instance() {
    for (format, ext) in [("cbf", "cbf"), ("clarabel-json", "clarabel.json")] {
        let dir = tmpdir(format);
        let o = bin()
            .args(["export", reference().to_str().unwrap(), "--format", format, "--out", dir.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{format}: {}", stderr(&o));
        let file = dir.join(format!("reference_sphere3.{ext}"));
        let text = std::fs::read_to_string(&file).unwrap();
        match format {
            "cbf" => assert!(text.starts_with("VER\n3\n"), "{text:.40}"),
            _ => assert!(serde_json::from_str::<Value>(&text).is_ok()),
        }
    }
    // clap's own usage errors: exit code 2 and the offending value named
    let o = bin().args(["export", reference().to_str().unwrap(), "--format", "mps", "--out", "/tmp"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mps"), "{}", stderr(&o));
}

/// The main job on a small configuration: index.html and index.md reference at least 8 SVG
/// plots, every one of which exists (the trajectory figures come from the default run); with
/// the committed hot-start answers (`--hot-start`), DAQP along the motion is drawn against the
/// warm pass on the ticks both solved.
#[test]
fn report_on_a_small_configuration_writes_every_plot_the_index_references() {
    let dir = tmpdir("report");
    let hot = concat!(env!("CARGO_MANIFEST_DIR"), "/reports/daqp-hot-start.jsonl");
    let o = bin()
        .args(["report", "--sets", "sphere3,finger,paper-ellipse", "--limit", "6", "--repeat", "1"])
        .args(["--solvers", "newton-ls,newton-tr,clarabel-socp", "--hot-start", hot, "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("index.html"));
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    let svgs: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    assert!(svgs.len() >= 8, "{svgs:?}");
    for s in &svgs {
        assert!(html.contains(s.as_str()) && md.contains(s.as_str()), "{s} is not referenced");
        let text = std::fs::read_to_string(dir.join(s)).unwrap();
        assert!(text.starts_with("<svg") || text.starts_with("<?xml"), "{s}");
    }
    // DAQP cold and hot on the 6 ticks of the run, every answer judged optimal
    assert!(md.contains("Against the QP route along the motion"), "{md}");
    assert!(md.contains("(6 of 6 answers judged optimal;"), "{md}");
    // the paper's trajectory figures are there
    for f in [
        "fig_hot_start.svg",
        "fig_trajectory_plane.svg",
        "fig_tensions.svg",
        "fig_contact_margins.svg",
        "fig_snapshots.svg",
    ] {
        assert!(svgs.iter().any(|s| s == f), "{f} missing from {svgs:?}");
    }
}

/// Run from a folder that holds a committed report (`reports/`), neither `report` nor
/// `bench` without `--out` writes into it: `report` writes under `target/`, `bench` no file.
#[test]
fn report_and_bench_by_default_leave_the_committed_report_alone() {
    let root = tmpdir("defaults");
    let committed = root.join("reports");
    std::fs::create_dir_all(&committed).unwrap();
    for name in ["index.md", "fig_tensions_1_3.svg"] {
        std::fs::write(committed.join(name), "committed").unwrap();
    }
    let listing = |dir: &Path| -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
        v.sort();
        v
    };
    let o = bench("finger", 2, "newton-ls").current_dir(&root).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(listing(&root), ["reports"], "bench wrote files without --out");
    let o = bin()
        .args(["report", "--sets", "finger", "--limit", "2", "--repeat", "1", "--solvers", "newton-ls"])
        .current_dir(&root)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(root.join("target/report/index.html").is_file(), "{:?}", listing(&root));
    assert_eq!(listing(&committed), ["fig_tensions_1_3.svg", "index.md"]);
    for name in ["index.md", "fig_tensions_1_3.svg"] {
        assert_eq!(std::fs::read_to_string(committed.join(name)).unwrap(), "committed", "{name}");
    }
}

#[test]
fn report_bad_arguments_exit_with_code_2() {
    let dir = tmpdir("report-bad");
    let o = bin().args(["report", "--sets", "nosuchset", "--out"]).arg(&dir).output().unwrap();
    assert_usage_error(&o, "nosuchset");
    let o = bin().args(["report", "--solvers", "simplex", "--out"]).arg(&dir).output().unwrap();
    assert_usage_error(&o, "simplex");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = bin().args(["report", "--out"]).arg(&file).output().unwrap();
    assert_usage_error(&o, "a-file");
}

/// `bench --threads 2` solves the chunks in parallel and gives the same answers, in the
/// same order, as one thread; a thread count out of its range is refused.
#[test]
fn bench_with_two_threads_gives_the_same_answers() {
    let dir = tmpdir("threads");
    let run = |threads: &str| {
        json_lines(
            bench("finger", 12, "newton-ls,clarabel-margin")
                .args(["--json", "--threads", threads, "--out"])
                .arg(dir.join(threads)),
        )
    };
    let (one, two) = (run("1"), run("2"));
    assert_eq!(one.len(), 24);
    for (a, b) in one.iter().zip(&two) {
        for key in ["instance", "solver", "status", "objective", "y", "index"] {
            assert_eq!(a[key], b[key], "{key}");
        }
    }
    let o = bin().args(["bench", "--threads", "0", "--out"]).arg(dir.join("z")).output().unwrap();
    assert_usage_error(&o, "--threads");
}

/// `bench --warm` repeats each tick from the state the previous tick left (the kept factor
/// of newton-ls and newton-tr, `ForceSolver::save_state`): three repeats report the same
/// answers and iterations as one, where a repeat that started from its own earlier repeat's
/// factor (a factor of the same problem) would end on another point, its y and V different
/// in the last bits.
#[test]
fn bench_repeats_start_from_the_previous_ticks_state() {
    let dir = tmpdir("repeats");
    let run = |repeat: &str| {
        json_lines(
            bin()
                .args(["bench", "--sets", "paper-ellipse", "--limit", "100", "--solvers", "newton-ls,newton-tr"])
                .args(["--warm", "--predict", "--json", "--repeat", repeat, "--out"])
                .arg(dir.join(repeat)),
        )
    };
    let (one, three) = (run("1"), run("3"));
    assert_eq!(one.len(), 200);
    for (a, b) in one.iter().zip(&three) {
        for key in ["instance", "solver", "status", "objective", "y", "iterations"] {
            assert_eq!(a[key], b[key], "{key} of {} {}", a["solver"], a["instance"]);
        }
    }
}

#[test]
fn a_tolerance_sweep_tags_rows_and_tighter_tolerances_close_the_gap() {
    let dir = tmpdir("tolerances");
    let rows = json_lines(
        bin()
            .args([
                "bench",
                "--sets",
                "sphere3",
                "--limit",
                "6",
                "--repeat",
                "1",
                "--solvers",
                "newton-ls,clarabel-socp",
            ])
            .args(["--tolerances", "1e-3,1e-10", "--json", "--out"])
            .arg(&dir),
    );
    assert_eq!(rows.len(), 2 * 2 * 6);
    let gaps = |solver: &str, tol: f64| -> Vec<f64> {
        rows.iter()
            .filter(|r| r["solver"] == solver && r["tolerance"].as_f64() == Some(tol))
            .map(|r| r["gap"].as_f64().unwrap())
            .collect()
    };
    for solver in ["newton-ls", "clarabel-socp"] {
        let (loose, tight) = (gaps(solver, 1e-3), gaps(solver, 1e-10));
        assert_eq!((loose.len(), tight.len()), (6, 6), "{solver}");
        // the stopping tests bound the gap: lambda^2/2 ~ V - V* for Newton, the duality gap
        // (relative, after Clarabel's scaling) for Clarabel
        assert!(tight.iter().all(|&g| g <= 1e-8), "{solver} at 1e-10: {tight:?}");
        assert!(loose.iter().all(|&g| g <= 1e-1), "{solver} at 1e-3: {loose:?}");
        assert!(loose.iter().sum::<f64>() > tight.iter().sum::<f64>(), "{solver}: {loose:?} vs {tight:?}");
    }
    // Newton rows count allocations in the timed solve; Clarabel's do not count
    for r in &rows {
        let expected = if r["solver"] == "newton-ls" { serde_json::json!(0) } else { serde_json::Value::Null };
        assert_eq!(r["allocations"], expected, "{}", r["solver"]);
    }
    for bad in ["0", "1e-20", "nan", ",", "2"] {
        let o = bin().args(["bench", "--tolerances", bad, "--out"]).arg(dir.join("z")).output().unwrap();
        assert_usage_error(&o, "--tolerances");
    }
}

/// Errors that say what to do: the missing argument named, the formats listed, a negative
/// number a range error, both spellings of the solver option, a file where a folder is
/// needed named as such.
#[test]
fn argument_errors_say_what_to_do() {
    let dir = tmpdir("say-what");
    let o = bin().args(["solve", "--solver", "newton-ls"]).output().unwrap();
    assert_usage_error(&o, "<TARGETS>");
    let o = bin().args(["export", "finger/001", "--format", "cbv", "--out"]).arg(dir.join("x")).output().unwrap();
    common::assert_usage_error(&o, &["cbv", "json", "cbf", "clarabel-json"]);
    let o = bin().args(["export", "finger/001", "--format", "CBF", "--out"]).arg(dir.join("cbf")).output().unwrap();
    assert!(o.status.success(), "formats are case-insensitive: {}", stderr(&o));
    assert!(dir.join("cbf/finger_001.cbf").is_file());
    let o = bin().args(["record", "--duration", "-1", "--out"]).arg(dir.join("r")).output().unwrap();
    common::assert_usage_error(&o, &["--duration", "-1", "(0, 3600]"]);
    let o = bin().args(["bench", "--sets", "finger", "--limit", "-3"]).output().unwrap();
    common::assert_usage_error(&o, &["--limit", "-3"]);
    // the predictor extrapolates warm starts: without --warm there is nothing to extrapolate
    let o = bin().args(["bench", "--sets", "finger", "--limit", "3", "--predict"]).output().unwrap();
    common::assert_usage_error(&o, &["required", "--warm"]);
    // --solver and --solvers are one option everywhere
    for (verb, spelling) in [("solve", "--solvers"), ("bench", "--solver")] {
        let mut c = bin();
        c.args([verb]);
        if verb == "solve" {
            c.arg("finger/001");
        } else {
            c.args(["--sets", "finger", "--limit", "1", "--repeat", "1"]);
        }
        let o = c.args([spelling, "newton-tr"]).output().unwrap();
        assert!(o.status.success(), "{verb} {spelling}: {}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("newton-tr"), "{verb} {spelling}");
    }
    // an --out that is a file
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = bin().args(["export", "finger/001", "--out"]).arg(&file).output().unwrap();
    common::assert_usage_error(&o, &["a-file is a file, not a folder"]);
    let o = bin().args(["export", "finger/001", "--out"]).arg(file.join("below")).output().unwrap();
    common::assert_usage_error(&o, &["a-file/below: cannot be an output folder", "a-file is a file, not a folder"]);
    // export --limit
    let o = bin().args(["export", "finger", "sphere3", "--limit", "2", "--out"]).arg(dir.join("two")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> =
        std::fs::read_dir(dir.join("two")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    names.sort();
    assert_eq!(names, ["finger_000.json", "finger_001.json", "sphere3_000.json", "sphere3_001.json"]);
}

/// A solver of handforce that this build leaves out names the feature that builds it.
#[cfg(not(feature = "osqp"))]
#[test]
fn a_solver_behind_a_feature_names_the_feature() {
    let o = bin().args(["solve", "finger/001", "--solver", "osqp-qp"]).output().unwrap();
    common::assert_usage_error(&o, &["osqp-qp", "feature `osqp`"]);
}

/// A reader that stops reading (`solve ... | head -1`) ends the run quietly.
#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    use std::io::{BufRead, BufReader};
    // far more output than a pipe buffers, so that the writer meets the closed pipe
    let targets = vec!["finger"; 40];
    let mut child = bin()
        .arg("solve")
        .args(&targets)
        .args(["--solver", "all", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    assert!(first.starts_with('{'), "{first}");
    // the reader is dropped here: the pipe is closed
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "nothing on stderr: {err}");
}
