//! The generated hands end to end: `handforce hand` writes a file that `record` runs, the
//! scale sets are listed, and the smallest, `scale-f2`, is every tick of that run (the same
//! bytes), feasible at every tick.

use handforce::sets::{self, scale};
use handforce_problems::problem::instance::to_json;
use handforce_problems::ForceSolver;
use handforce_problems::Status;
use handforce_solvers::newton::NewtonLineSearch;
use serde_json::Value;

mod common;
use common::{assert_usage_error, bin, stderr, tmpdir};

#[test]
fn problems_lists_the_six_scale_sets() {
    let o = bin().arg("problems").output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<String> = String::from_utf8(o.stdout).unwrap().lines().map(String::from).collect();
    for n in [2, 3, 4, 6, 8, 10] {
        assert!(names.contains(&format!("scale-f{n}")), "{names:?}");
    }
}

#[test]
fn hand_verb_rejects_counts_out_of_range() {
    let dir = tmpdir("hand-bad");
    for (f, p, needle) in [("1", "3", "fingers"), ("11", "3", "fingers"), ("3", "5", "phalanges")] {
        let out = dir.join("h.toml");
        let o = bin().args(["hand", "--fingers", f, "--phalanges", p, "--out"]).arg(&out).output().unwrap();
        assert_usage_error(&o, &[needle]);
        assert!(!out.exists(), "nothing is written for a bad count");
    }
}

/// `handforce hand --fingers 2` then `handforce record --hand` for the set's 0.2 s: the
/// recording's problems are the bytes of `scale-f2`, and every tick is optimal.
#[test]
fn scale_f2_is_the_recorded_run_of_the_generated_hand_and_feasible() {
    let dir = tmpdir("scale-f2");
    let hand_file = dir.join("hand2.toml");
    let o = bin().args(["hand", "--fingers", "2", "--phalanges", "3", "--out"]).arg(&hand_file).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = bin()
        .args(["record", "--duration", "0.2", "--hand"])
        .arg(&hand_file)
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["ticks"], 100);
    assert_eq!(summary["lost_contacts"], 0, "{summary}");

    let set = sets::load("scale-f2").unwrap();
    assert_eq!(set.len(), scale::TICKS);
    assert!(set.len() >= 100);
    assert_eq!(set[0].name(), "scale-f2/t0000");
    let lines: Vec<Value> = std::fs::read_to_string(dir.join("run/problems.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), set.len());
    for (k, (line, p)) in lines.iter().zip(&set).enumerate() {
        let mut mine = to_json(p);
        mine["name"] = line["name"].clone();
        assert_eq!(mine.to_string(), line.to_string(), "tick {k}");
    }
    // 8 bodies (2 x 3 phalanges and the ball) -> e = 7 n - 6 = 8
    assert_eq!(set[0].dim(), 8);
    // feasible: every tick of the run optimal, and every instance solved again cold
    let (_, rec) = scale::recording(0).unwrap();
    assert!(rec.ticks.iter().all(|t| t.status == Status::Optimal));
    let mut newton = NewtonLineSearch::default();
    for p in &set {
        let s = newton.solve(p, None);
        assert_eq!(s.status, Status::Optimal, "{}", p.name());
        assert!(s.min_margin > p.kappa(), "{}: {}", p.name(), s.min_margin);
    }
    // a moving hand: the problems change along the run
    assert!((set[0].particular() - set[99].particular()).norm() > 1e-4);
}
