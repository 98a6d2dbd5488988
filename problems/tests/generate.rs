//! The hand generator (`hand::generate`): every admissible (n, p) validates and builds, the
//! paper's counts and file come back for n = p = 3, bad counts are typed errors, and the
//! geometry keeps the pads apart.

use handforce_problems::hand::file::HandFile;
use handforce_problems::hand::generate::{self, GenerateError, PAD_SPACING};
use handforce_problems::hand::{Hand, PAPER_TOML};
use handforce_problems::ProblemError;

#[test]
fn every_admissible_hand_validates_builds_and_has_the_paper_pattern() {
    for n in generate::FINGERS {
        for p in generate::PHALANGES {
            let hand = Hand::generated(n, p).unwrap_or_else(|e| panic!("n = {n}, p = {p}: {e}"));
            assert_eq!(hand.fingers.len(), n);
            assert_eq!(hand.num_bodies(), n * p + 1, "phalanges and the object");
            assert_eq!(hand.connections.len(), n * (p + 1), "MCP, p - 1 rolling joints, the pad");
            assert_eq!(hand.tendons.len(), n * (2 * p + 2));
            // the nominal grasp assembles (Gbar of full rank) and E is non-trivial
            let asm = hand.mechanism(&hand.nominal).unwrap().assemble().unwrap();
            let e = asm.distribution.internal_basis().ncols();
            assert!(e > 0, "n = {n}, p = {p}");
            // c = 3 (point contact), 5 per line contact, 4 (soft finger): N = n (3 + 5 (p-1) + 4 + 2p + 2)
            assert_eq!(asm.distribution.internal_basis().nrows(), n * (3 + 5 * (p - 1) + 4 + 2 * p + 2));
            // the mass of each finger is the paper finger's 37 g
            let finger_mass: f64 = hand.fingers[0].bodies.iter().map(|&b| hand.bodies[b - 1].rigid.mass()).sum();
            assert!((finger_mass - 0.037).abs() < 2e-4, "n = {n}, p = {p}: {finger_mass}");
        }
    }
}

#[test]
fn three_by_three_is_the_paper_hand_up_to_names_and_rounding() {
    let paper: HandFile = toml::from_str(PAPER_TOML).unwrap();
    let mut generated = generate::generate(3, 3).unwrap();
    // documented differences: names, description, template name, last bits of sin/cos
    assert_eq!(generated.finger_types.len(), 1);
    let template = generated.finger_types.remove("finger").unwrap();
    generated.finger_types.insert("paper".into(), template);
    for (g, p) in generated.fingers.iter_mut().zip(&paper.fingers) {
        for (x, y) in g.base.iter_mut().zip(p.base).chain(g.dorsal.iter_mut().zip(p.dorsal)) {
            assert!((*x - y).abs() < 1e-15, "{} {x} {y}", g.name);
            *x = y;
        }
        g.finger_type = "paper".into();
    }
    generated.name = paper.name.clone();
    generated.description = paper.description.clone();
    assert_eq!(generated, paper);
    // and the built hands agree in their counts and problem size
    let (g, p) = (Hand::generated(3, 3).unwrap(), Hand::paper().unwrap());
    assert_eq!((g.num_bodies(), g.connections.len(), g.tendons.len()), (10, 12, 24));
    assert_eq!((p.num_bodies(), p.connections.len(), p.tendons.len()), (10, 12, 24));
    let e = |h: &Hand| h.mechanism(&h.nominal).unwrap().assemble().unwrap().distribution.internal_basis().ncols();
    assert_eq!(e(&g), 15);
    assert_eq!(e(&p), 15);
}

#[test]
fn counts_out_of_range_are_typed_errors() {
    assert_eq!(generate::generate(1, 3).unwrap_err(), GenerateError::Fingers(1));
    assert_eq!(generate::generate(11, 3).unwrap_err(), GenerateError::Fingers(11));
    assert_eq!(generate::generate(3, 1).unwrap_err(), GenerateError::Phalanges(1));
    assert_eq!(generate::generate(3, 5).unwrap_err(), GenerateError::Phalanges(5));
    assert_eq!(generate::generate(0, 0).unwrap_err(), GenerateError::Fingers(0));
    match Hand::generated(12, 3) {
        Err(ProblemError::Invalid { field, .. }) => assert_eq!(field, "fingers"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn neighbouring_pads_keep_their_distance_and_phalanges_keep_the_finger_length() {
    for n in generate::FINGERS {
        let hand = Hand::generated(n, 3).unwrap();
        // pad contact points on the object, at the nominal grasp: neighbours are at least
        // PAD_SPACING apart (less 1 mm: the contacts sit slightly off the equator)
        let points: Vec<_> = hand
            .fingers
            .iter()
            .map(|f| {
                let c = *f.connections.last().unwrap();
                let frame = hand.connection_frame(c, &hand.nominal.contacts[c]).unwrap();
                let pose = hand.nominal.poses[hand.object - 1];
                pose * nalgebra::Point3::from(frame.force_frame.translation.vector)
            })
            .collect();
        for k in 0..n {
            let d = (points[k] - points[(k + 1) % n]).norm();
            assert!(d > PAD_SPACING - 1e-3, "n = {n}: pads {k} and {} are {d} m apart", (k + 1) % n);
        }
    }
    for p in generate::PHALANGES {
        let file = generate::generate(3, p).unwrap();
        let template = &file.finger_types["finger"];
        assert_eq!(template.phalanges.len(), p);
        assert_eq!(template.tendons.len(), 2 * p + 2);
        // every route ends on the palm and starts on a phalanx of the finger
        for t in &template.tendons {
            assert_eq!(t.route.last().unwrap().body, "palm");
            assert!(t.route[0].body.starts_with('p') && t.route[0].body != "palm");
        }
        // the pad sits on the last phalanx
        assert_eq!(template.pad.body, format!("p{p}"));
    }
}
