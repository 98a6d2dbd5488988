//! `handforce record` and the `paper-ellipse` set: the files and keys the README documents,
//! bad hand files and arguments (exit code 2, one line naming the field), and the set's
//! reproducibility.

use handforce::sets;
use handforce_problems::hand::{Hand, PAPER_TOML};
use handforce_problems::problem::instance::to_json;
use handforce_problems::sim::{simulate, SimulationOptions};
use handforce_solvers::registry::Registry;
use serde_json::Value;

mod common;
use common::{assert_usage_error, bin, stderr, tmpdir};

#[test]
fn record_writes_the_documented_files_and_keys() {
    let dir = tmpdir("short");
    let summary_path = dir.join("copy/summary.json");
    let o = bin()
        .args(["record", "--duration", "0.05", "--out"])
        .arg(dir.join("run"))
        .arg("--summary-json")
        .arg(&summary_path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run/layout.json")).unwrap()).unwrap();
    let bodies = layout["bodies"].as_array().unwrap().len();
    let connections = layout["connections"].as_array().unwrap();
    let tendons = layout["tendons"].as_array().unwrap();
    assert_eq!(bodies, 10, "3 x 3 phalanges and the object");
    assert_eq!(connections.len(), 12);
    assert_eq!(tendons.len(), 24);
    assert_eq!(tendons[16], "finger3/t1");
    let components: u64 = connections.iter().map(|c| c["components"].as_u64().unwrap()).sum();
    let text = std::fs::read_to_string(dir.join("run/states.jsonl")).unwrap();
    let ticks: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(ticks.len(), 25, "0.05 s at the hand file's 500 Hz");
    for (k, t) in ticks.iter().enumerate() {
        assert_eq!(t["tick"], k);
        assert_eq!(t["poses"].as_array().unwrap().len(), bodies);
        assert_eq!(t["poses"][0].as_array().unwrap().len(), 7);
        assert_eq!(t["twists"].as_array().unwrap().len(), bodies);
        assert_eq!(t["contacts"].as_array().unwrap().len(), connections.len());
        assert_eq!(t["wrench"].as_array().unwrap().len(), 6 * bodies);
        assert_eq!(t["tensions_n"].as_array().unwrap().len(), tendons.len());
        assert_eq!(t["motor_forces_n"].as_array().unwrap().len(), tendons.len());
        assert_eq!(t["planned_contact_forces"].as_array().unwrap().len() as u64, components);
        assert_eq!(t["contact_forces"].as_array().unwrap().len() as u64, components);
        assert_eq!(t["connection_margins_n"].as_array().unwrap().len(), connections.len());
        for key in ["time_s", "reference_object_m", "status", "iterations", "objective", "max_violation", "min_margin"]
        {
            assert!(!t[key].is_null(), "tick {k} has no {key}");
        }
        // the pose is a unit quaternion, the time the tick's
        let q: Vec<f64> = t["poses"][3].as_array().unwrap()[3..].iter().map(|x| x.as_f64().unwrap()).collect();
        assert!((q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9);
        assert!((t["time_s"].as_f64().unwrap() - k as f64 * 0.002).abs() < 1e-12);
    }
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(&summary_path).unwrap()).unwrap();
    for key in [
        "ticks",
        "ellipse_semi_axes_m",
        "tracking_rms_m",
        "tracking_max_m",
        "min_tension_n",
        "min_contact_margin_n",
        "reference_min_margin_n",
    ] {
        assert!(!summary[key].is_null(), "summary has no {key}");
    }
    assert_eq!(summary["ticks"], 25);
    assert_eq!(summary["lost_contacts"], 0, "{summary}");
    let paper = Hand::paper().unwrap();
    assert_eq!(summary["ellipse_semi_axes_m"], serde_json::json!(paper.task.semi_axes));
    // the copy is the folder's summary
    assert_eq!(
        std::fs::read_to_string(dir.join("run/summary.json")).unwrap(),
        std::fs::read_to_string(&summary_path).unwrap()
    );
    // the min tension of the summary is the smallest tension in the states
    let min_t = ticks
        .iter()
        .flat_map(|t| t["tensions_n"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(summary["min_tension_n"].as_f64().unwrap(), min_t);
}

#[test]
fn bad_hand_files_and_arguments_exit_with_code_2() {
    let dir = tmpdir("bad");
    let cases: [(&str, &str, &[&str]); 4] = [
        ("limits = { mu = 0.8,", "limits = { mu = 0.0,", &["connections[3] (finger1/pad).limits.mu"]),
        (
            r#"{ body = "p2", point = [0.009, 0.0, 0.004] },"#,
            r#"{ body = "p4", point = [0.009, 0.0, 0.004] },"#,
            &["tendons[5] (finger1/t6).route[1].body", "finger1/p4", "known: palm, finger1/p1, finger1/p2, finger1/p3"],
        ),
        ("{ name = \"p2\", mass = 0.010,", "{ name = \"p2\", mass = -0.010,", &["bodies[1] (finger1/p2).mass"]),
        ("stiffness = 1.0e4", "stiffness = 0.0", &["tendons[0] (finger1/t1).stiffness"]),
    ];
    for (k, (from, to, needles)) in cases.iter().enumerate() {
        assert!(PAPER_TOML.contains(from), "{from}");
        let path = dir.join(format!("bad{k}.toml"));
        std::fs::write(&path, PAPER_TOML.replacen(from, to, 1)).unwrap();
        let o = bin().args(["record", "--out"]).arg(dir.join("out")).arg("--hand").arg(&path).output().unwrap();
        assert_usage_error(&o, needles);
    }
    // a valid hand that cannot follow the task: with a soft-finger MCP the fingers have 4
    // DoF and, with soft-finger pads, leave the object 3 mobile DoF; the reference motion
    // runs a pad contact off its coordinates, and the error says where it happened
    let mut four_dof = PAPER_TOML.to_string();
    for (from, to) in [
        ("kind = \"point-contact\"", "kind = \"soft-finger\""),
        ("stiffness = [2.0e4, 2.0e4, 2.0e4]  ", "stiffness = [2.0e4, 2.0e4, 2.0e4, 2.0]  "),
        ("damping = [10.0, 10.0, 10.0]  ", "damping = [10.0, 10.0, 10.0, 5e-4]  "),
        ("limits = { mu = 0.5, f_min = 0.2,", "limits = { mu = 0.5, torsion_mu = 0.004, f_min = 0.2,"),
    ] {
        assert!(four_dof.contains(from), "{from}");
        four_dof = four_dof.replacen(from, to, 1);
    }
    let path = dir.join("four-dof.toml");
    std::fs::write(&path, four_dof).unwrap();
    let o = bin()
        .args(["record", "--duration", "2", "--out"])
        .arg(dir.join("out"))
        .arg("--hand")
        .arg(&path)
        .output()
        .unwrap();
    assert_usage_error(&o, &["/pad)", "reference motion, tick", "t = "]);
    let o = bin().args(["record", "--rate", "0", "--out"]).arg(dir.join("out")).output().unwrap();
    assert_usage_error(&o, &["--rate", "(0, 100000]"]);
    let o = bin().args(["record", "--solver", "simplex", "--out"]).arg(dir.join("out")).output().unwrap();
    assert_usage_error(&o, &["simplex"]);
    let o = bin().args(["record", "--hand", "/nonexistent/hand.toml", "--out"]).arg(dir.join("out")).output().unwrap();
    assert_usage_error(&o, &["/nonexistent/hand.toml"]);
}

/// The set is every tick of the default run (at least 1000), and the same bytes as a fresh
/// simulation of the same ticks.
#[test]
fn paper_ellipse_is_every_tick_of_the_default_run_reproducibly() {
    let set = sets::load("paper-ellipse").unwrap();
    let hand = Hand::paper().unwrap();
    let options = SimulationOptions::from_hand(&hand);
    assert_eq!(set.len(), options.ticks());
    assert!(set.len() >= 1000);
    assert_eq!(set[0].name(), "paper-ellipse/t0000");
    assert_eq!(set[1499].name(), "paper-ellipse/t1499");
    // a second load gives the same instances
    let again = sets::load("paper-ellipse").unwrap();
    assert_eq!(to_json(&set[700]).to_string(), to_json(&again[700]).to_string());
    // an independent run of the first ticks gives the same bytes
    let mut short = options;
    short.duration = 40.0 / options.rate_hz;
    short.keep_problems = true;
    // with the registry's newton-ls, the solver `handforce record` uses by default
    let mut solver = Registry::builtin().create("newton-ls").unwrap();
    let rec = simulate(&hand, solver.as_mut(), &short, &mut |_, _| {}).unwrap();
    assert_eq!(rec.problems.len(), 40);
    for (k, p) in rec.problems.iter().enumerate() {
        let mut a = to_json(p);
        let b = to_json(&set[k]);
        a["name"] = b["name"].clone();
        assert_eq!(a.to_string(), b.to_string(), "tick {k}");
    }
    // the instances are the problems of a moving hand: the particular solutions change
    let d = (set[1].particular() - set[600].particular()).norm();
    assert!(d > 1e-3, "{d}");
}

/// A design that cannot keep its limits (pads with mu = 0.1) records every file, says on
/// stderr how many ticks were not optimal and where the worst was, and `--strict` turns
/// that into exit code 3.
#[test]
fn ticks_that_are_not_optimal_are_reported_and_strict_fails() {
    let dir = tmpdir("strict");
    let path = dir.join("slippery.toml");
    let from = "limits = { mu = 0.8,";
    assert!(PAPER_TOML.contains(from));
    std::fs::write(&path, PAPER_TOML.replacen(from, "limits = { mu = 0.1,", 1)).unwrap();
    let record = |out: &str, strict: bool| {
        let mut c = bin();
        c.args(["record", "--duration", "0.02", "--hand"]).arg(&path).arg("--out").arg(dir.join(out));
        if strict {
            c.arg("--strict");
        }
        c.output().unwrap()
    };
    let o = record("loose", false);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(0), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("loose/summary.json")).unwrap()).unwrap();
    let ticks = summary["ticks"].as_u64().unwrap();
    let bad = ticks - summary["optimal_ticks"].as_u64().unwrap();
    assert!(bad > 0, "mu = 0.1 cannot hold the ball: {summary}");
    assert!(err.contains(&format!("{bad} of {ticks} ticks not optimal")), "{err}");
    let worst = &summary["worst_tick"];
    assert!(err.contains(&format!("worst at tick {}", worst["tick"])), "{err}");
    assert_ne!(worst["status"], "optimal");
    let o = record("strict", true);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("strict/summary.json").is_file(), "--strict still writes everything");
    // the paper's hand: every tick optimal, no warning, --strict passes
    let o = bin().args(["record", "--duration", "0.02", "--strict", "--out"]).arg(dir.join("paper")).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("not optimal"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("paper/summary.json")).unwrap()).unwrap();
    assert!(summary["worst_tick"].is_null());
}

/// A hand whose tendons cannot hold every joint (only t1 and t2 per finger: nothing resists
/// the PIP and DIP flexion) is an error that names the motions nothing holds.
#[test]
fn a_rank_deficient_hand_names_what_nothing_holds() {
    let dir = tmpdir("rank");
    let marker = "[[finger_types.paper.tendons]]";
    let mut parts: Vec<&str> = PAPER_TOML.split(marker).collect();
    let last = parts.pop().unwrap();
    let (t8, tail) = last.split_at(last.find("# ----").unwrap());
    parts.push(t8);
    let kept: String = parts[1..]
        .iter()
        .filter(|p| p.contains("name = \"t1\"") || p.contains("name = \"t2\""))
        .map(|p| format!("{marker}{p}"))
        .collect();
    assert_eq!(kept.matches(marker).count(), 2);
    let path = dir.join("two-tendons.toml");
    std::fs::write(&path, format!("{}{kept}{tail}", parts[0])).unwrap();
    let o = bin().args(["record", "--out"]).arg(dir.join("out")).arg("--hand").arg(&path).output().unwrap();
    // per finger one motion of p2 and p3 about their joint axes (y) that no tendon resists
    assert_usage_error(
        &o,
        &["grasp_matrix", "nothing holds", "finger1/p2 (rotation about y)", "finger3/p3 (rotation about y)"],
    );
}
