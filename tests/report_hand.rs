//! The report's motion figures for a hand that is not the paper's: a two-finger hand of the
//! generated family whose hand file names its tendons in words, simulated for a few ticks
//! and drawn through the same path as a recording (`report::trajectory_data`).

mod common;
use common::tmpdir;

use handforce::report::trajectory_data;
use handforce::report::{write_report, ReportInputs};
use handforce_problems::hand::{generate::generate_toml, Hand};
use handforce_problems::sim::{simulate, SimulationOptions};
use handforce_solvers::newton::NewtonLineSearch;

/// The names the hand file gives the six tendons of its finger type (2 phalanges: flexor and
/// extensor of each joint, then the ab- and adductor), in the generator's order t1..t6.
const TENDON_NAMES: [&str; 6] = ["mcp-flex", "mcp-ext", "ip-flex", "ip-ext", "abduct", "adduct"];

fn two_finger_hand() -> Hand {
    let mut text = generate_toml(2, 2).unwrap();
    for (k, name) in TENDON_NAMES.iter().enumerate() {
        let from = format!("name = \"t{}\"", k + 1);
        assert_eq!(text.matches(&from).count(), 1, "{from} once in the finger type");
        text = text.replace(&from, &format!("name = \"{name}\""));
    }
    Hand::from_toml_str(&text).unwrap()
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("</text>")
        .filter_map(|chunk| chunk.rfind("<text").map(|at| &chunk[at..]))
        .filter_map(|tag| tag.split_once('>').map(|(_, text)| text.trim().to_string()))
        .collect()
}

#[test]
fn a_two_finger_hand_gets_a_tension_panel_per_finger_with_its_tendon_names() {
    let hand = two_finger_hand();
    assert_eq!(hand.fingers.len(), 2);
    let mut opts = SimulationOptions::from_hand(&hand);
    opts.duration = 5.0 / opts.rate_hz;
    opts.check_reference = false;
    let rec = simulate(&hand, &mut NewtonLineSearch::default(), &opts, &mut |_, _| {}).unwrap();
    let trajectory = trajectory_data(&hand, &rec, 2);
    let dir = tmpdir("report-two-fingers");
    let inputs = ReportInputs { trajectory: Some(trajectory), ..Default::default() };
    let files = write_report(&dir, &inputs).unwrap();
    for file in ["fig_tensions.svg", "fig_contact_margins.svg"] {
        assert!(files.figures.iter().any(|f| f.file == file), "{file} not drawn: {:?}", files.skipped);
        let texts = svg_texts(&std::fs::read_to_string(dir.join(file)).unwrap());
        assert_eq!(texts.iter().filter(|t| *t == "time [s]").count(), 2, "{file}: one panel per finger: {texts:?}");
        for f in &hand.fingers {
            assert!(texts.contains(&f.name), "{file}: no panel {}: {texts:?}", f.name);
        }
    }
    // every tendon by the hand file's name, once in each finger's legend
    let texts = svg_texts(&std::fs::read_to_string(dir.join("fig_tensions.svg")).unwrap());
    for name in TENDON_NAMES {
        assert_eq!(texts.iter().filter(|t| *t == name).count(), 2, "{name}: {texts:?}");
    }
    assert!(!texts.iter().any(|t| t.starts_with("tendon ") || t.starts_with("t1")), "{texts:?}");
    // the connections by theirs: the joints mcp, ip and the pad of each finger
    let texts = svg_texts(&std::fs::read_to_string(dir.join("fig_contact_margins.svg")).unwrap());
    for name in ["mcp", "ip", "pad"] {
        assert_eq!(texts.iter().filter(|t| *t == name).count(), 2, "{name}: {texts:?}");
    }
}
