//! No input crashes, aborts or hangs handforce, and no output is left half-written: one test
//! per cause found by a hostile user (each failed on the code before its fix: a hang, an
//! abort, a panic, or a run "without a word").

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{assert_usage_error, bench, bin, stderr, tmpdir};
use handforce_problems::hand::PAPER_TOML;
use serde_json::Value;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// An instance file of `finger/001` with `edit` applied to its JSON.
fn edited_instance(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> std::path::PathBuf {
    let exported = dir.join("exported");
    let o = bin().args(["export", "finger/001", "--out", s(&exported)]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(exported.join("finger_001.json")).unwrap()).unwrap();
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

#[test]
fn a_contact_with_a_hundred_thousand_indices_is_refused_not_allocated() {
    let dir = tmpdir("rel-indices");
    let path = edited_instance(&dir, "huge.json", |v| {
        v["contacts"][0]["moment"] = Value::Array((0..100_000).map(|_| Value::from(3)).collect());
    });
    let o = bin().args(["solve", s(&path)]).output().unwrap();
    assert_usage_error(&o, &["contacts[0].moment", "at most 3"]);
}

#[test]
fn absurd_numbers_end_in_a_status_or_an_error_at_once() {
    let dir = tmpdir("rel-absurd");
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit); 3] = [
        ("weights", |v| v["contacts"][1]["weights"] = serde_json::json!([1e300, 1e300, 1e300])),
        ("torsion", |v| {
            for c in v["contacts"].as_array_mut().unwrap() {
                if !c["moment"].as_array().unwrap().is_empty() {
                    c["torsion_mu"] = Value::from(1e-150);
                }
            }
        }),
        ("particular", |v| v["particular"][0] = Value::from(1e100)),
    ];
    for (name, edit) in cases {
        let path = edited_instance(&dir, &format!("{name}.json"), edit);
        let start = Instant::now();
        let o =
            bin().args(["solve", s(&path), "--solver", "newton-ls,newton-tr,newton-flow", "--json"]).output().unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(start.elapsed() < Duration::from_secs(30), "{name}: {:?}", start.elapsed());
        for line in String::from_utf8(o.stdout).unwrap().lines() {
            let r: Value = serde_json::from_str(line).unwrap();
            if r["status"] == "optimal" {
                assert_eq!(r["max_violation"], 0.0, "{name}: {r}");
            }
        }
    }
    // a subnormal friction coefficient is accepted as data (mu > 0) and its number prints short
    let path = edited_instance(&dir, "subnormal.json", |v| v["contacts"][0]["mu"] = Value::from(-1e-310));
    let o = bin().args(["solve", s(&path)]).output().unwrap();
    assert_usage_error(&o, &["contacts[0].mu", "-1e-310"]);
    assert!(stderr(&o).len() < 300, "{}", stderr(&o));
}

#[test]
fn numbers_on_the_command_line_have_ranges() {
    let dir = tmpdir("rel-cli");
    let out = s(&dir);
    for (args, flag) in [
        (vec!["bench", "--repeat", "18446744073709551615", "--out", out], "--repeat"),
        (vec!["bench", "--repeat", "4294967296", "--out", out], "--repeat"),
        (vec!["report", "--repeat", "0", "--out", out], "--repeat"),
        (vec!["bench", "--limit", "0", "--out", out], "--limit"),
        (vec!["record", "--rate", "18446744073709551615", "--out", out], "--rate"),
        (vec!["record", "--rate", "1e9", "--out", out], "--rate"),
        (vec!["record", "--duration", "1e9", "--out", out], "--duration"),
        (vec!["record", "--duration", "1e300", "--out", out], "--duration"),
        (vec!["record", "--duration", "NaN", "--out", out], "--duration"),
    ] {
        let o = bin().args(&args).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag) && (err.contains("must be") || err.contains("is not in")), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // a hand file asking for unbounded work
    for (from, to, field) in [
        ("substeps = 8 ", "substeps = 1000000000 ", "control.substeps"),
        ("rate_hz = 500.0 ", "rate_hz = 1e9 ", "control.rate_hz"),
    ] {
        let hand = dir.join("hand.toml");
        std::fs::write(&hand, PAPER_TOML.replacen(from, to, 1)).unwrap();
        let o = bin().args(["record", "--hand", s(&hand), "--out", s(&dir.join("run"))]).output().unwrap();
        assert_usage_error(&o, &[field]);
    }
}

#[test]
fn empty_or_repeated_solver_lists() {
    let dir = tmpdir("rel-lists");
    for spec in ["", ",", " , "] {
        let o = bin().args(["solve", "finger/001", "--solver", spec]).output().unwrap();
        assert_usage_error(&o, &["no solver named"]);
        let o = bin().args(["bench", "--sets", "finger", "--solvers", spec, "--out", s(&dir)]).output().unwrap();
        assert_usage_error(&o, &["no solver named"]);
    }
    let o = bench("finger", 2, "newton-ls,newton-ls").args(["--json", "--out", s(&dir)]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8(o.stdout).unwrap().lines().count(), 2, "one row per instance, not two");
}

#[test]
fn special_files_are_refused_at_once() {
    let dir = tmpdir("rel-special");
    let start = Instant::now();
    let o = bin().args(["record", "--hand", "/dev/zero", "--out", s(&dir.join("a"))]).output().unwrap();
    assert_usage_error(&o, &["/dev/zero", "not a regular file"]);
    let fifo = dir.join("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false);
    if made {
        let o = bin().args(["record", "--hand", s(&fifo), "--out", s(&dir.join("b"))]).output().unwrap();
        assert_usage_error(&o, &["fifo", "not a regular file"]);
        let o = bin().args(["solve", s(&fifo)]).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    }
    assert!(start.elapsed() < Duration::from_secs(20));
}

#[test]
fn hand_files_that_describe_an_impossible_hand() {
    let dir = tmpdir("rel-hands");
    // finger2 placed where finger1 is
    let twins = PAPER_TOML.replacen(
        "base = [-0.0275, 0.04763139720814412, 0.0]\ndistal = [0.0, 0.0, 1.0]\ndorsal = [-0.5, 0.8660254037844386, 0.0]",
        "base = [0.055, 0.0, 0.0]\ndistal = [0.0, 0.0, 1.0]\ndorsal = [1.0, 0.0, 0.0]",
        1,
    );
    assert_ne!(twins, PAPER_TOML);
    let path = dir.join("twins.toml");
    std::fs::write(&path, twins).unwrap();
    let o =
        bin().args(["record", "--hand", s(&path), "--duration", "0.01", "--out", s(&dir.join("t"))]).output().unwrap();
    assert_usage_error(&o, &["finger1/p3", "finger2/p3", "interpenetrate"]);
    // an absurd inertia (the differential IK's SVD never converged)
    let heavy = PAPER_TOML.replacen(
        "{ name = \"p1\", mass = 0.020, inertia = [6.4e-7, 2.99e-6, 2.99e-6] }",
        "{ name = \"p1\", mass = 0.020, inertia = [1e300, 1e300, 1e300] }",
        1,
    );
    assert_ne!(heavy, PAPER_TOML);
    let path = dir.join("heavy.toml");
    std::fs::write(&path, heavy).unwrap();
    let start = Instant::now();
    let o =
        bin().args(["record", "--hand", s(&path), "--duration", "0.01", "--out", s(&dir.join("h"))]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(start.elapsed() < Duration::from_secs(60));
    // a TOML type error names the field
    let path = dir.join("typo.toml");
    std::fs::write(&path, PAPER_TOML.replacen("gravity = [0.0, 0.0, -9.81]", "gravity = \"down\"", 1)).unwrap();
    let o = bin().args(["record", "--hand", s(&path), "--out", s(&dir.join("g"))]).output().unwrap();
    assert_usage_error(&o, &["typo.toml", "world.gravity"]);
}

#[test]
fn a_bad_file_among_several_is_named() {
    let dir = tmpdir("rel-several");
    let good = edited_instance(&dir, "good.json", |_| {});
    let bad = edited_instance(&dir, "bad.json", |v| v["kappa"] = Value::from(-1.0));
    let o = bin().args(["solve", s(&good), s(&bad)]).output().unwrap();
    assert_usage_error(&o, &["bad.json", "kappa"]);
}

/// A `record` killed in the middle of a run into the folder of an earlier, complete run
/// leaves no `summary.json` that disagrees with `states.jsonl`: the new run removes the old
/// summary before it starts and writes its own last, and every file is replaced whole.
#[test]
fn a_killed_record_never_looks_complete() {
    let dir = tmpdir("rel-killed");
    let run = dir.join("run");
    let o = bin().args(["record", "--duration", "0.1", "--out", s(&run)]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut child = bin().args(["record", "--duration", "3", "--out", s(&run)]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(700));
    child.kill().unwrap();
    child.wait().unwrap();
    let states = std::fs::read_to_string(run.join("states.jsonl")).unwrap();
    assert!(states.ends_with('\n'), "states.jsonl is whole");
    if let Ok(summary) = std::fs::read_to_string(run.join("summary.json")) {
        let v: Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(v["ticks"].as_u64().unwrap() as usize, states.lines().count(), "summary and states agree");
    }
    assert!(
        std::fs::read_dir(&run).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains(".tmp-")),
        "a staging file of a killed run may stay, but none is named like a final file"
    );
}

/// On a full disk (a 256 KiB tmpfs; skipped where this process may not mount one) export
/// and record exit 2 naming the file, and nothing truncated stays under a final name.
#[test]
fn a_full_disk_leaves_nothing_truncated() {
    let dir = tmpdir("rel-full");
    let mnt = dir.join("tmpfs");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs", s(&mnt)])
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!("a_full_disk_leaves_nothing_truncated: cannot mount a tmpfs here, skipped");
        return;
    }
    let o = bin().args(["export", "finger", "--format", "cbf", "--out", s(&mnt.join("cbf"))]).output().unwrap();
    assert_usage_error(&o, &["No space left"]);
    for e in std::fs::read_dir(mnt.join("cbf")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(!p.file_name().unwrap().to_string_lossy().starts_with('.'), "staging file left: {}", p.display());
        assert!(text.ends_with('\n') && text.contains("\nOBJACOORD\n"), "truncated: {}", p.display());
    }
    let o = bin().args(["record", "--duration", "0.3", "--out", s(&mnt.join("rec"))]).output().unwrap();
    assert_usage_error(&o, &["No space left"]);
    assert!(!mnt.join("rec/summary.json").exists(), "a failed run does not look complete");
    for e in std::fs::read_dir(mnt.join("rec")).unwrap() {
        let p = e.unwrap().path();
        assert!(!p.file_name().unwrap().to_string_lossy().starts_with('.'), "staging file left: {}", p.display());
    }
    let _ = Command::new("umount").arg(&mnt).status();
}
