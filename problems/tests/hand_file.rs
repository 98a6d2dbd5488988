//! The hand file: the paper's hand loads and is geometrically consistent; bad files give
//! errors that name the field and the body or tendon.

use handforce_problems::hand::{Hand, PAPER_TOML};
use handforce_problems::mechanics::connection::ConnectionKind;
use handforce_problems::mechanics::rolling::{contact_point, NewtonOptions};
use handforce_problems::ProblemError;

fn load_with(from: &str, to: &str) -> Result<Hand, ProblemError> {
    assert!(PAPER_TOML.contains(from), "test edit {from:?} not found in paper.toml");
    Hand::from_toml_str(&PAPER_TOML.replacen(from, to, 1))
}

fn expect_error(from: &str, to: &str, needles: &[&str]) {
    let err = match load_with(from, to) {
        Ok(_) => panic!("edit {from:?} -> {to:?} was accepted"),
        Err(e) => e.to_string(),
    };
    for n in needles {
        assert!(err.contains(n), "error {err:?} does not mention {n:?}");
    }
}

#[test]
fn paper_hand_has_the_papers_topology() {
    let h = Hand::paper().unwrap();
    assert_eq!(h.num_bodies(), 10);
    assert_eq!(h.fingers.len(), 3);
    assert_eq!(h.tendons.len(), 24);
    assert_eq!(h.connections.len(), 12);
    for (f, finger) in h.fingers.iter().enumerate() {
        let k = f + 1;
        let kinds: Vec<ConnectionKind> = finger.connections.iter().map(|&c| h.connections[c].kind).collect();
        assert_eq!(
            kinds,
            [
                ConnectionKind::PointContact,
                ConnectionKind::LineContact,
                ConnectionKind::LineContact,
                ConnectionKind::SoftFinger
            ]
        );
        let names: Vec<&str> = finger.connections.iter().map(|&c| h.connections[c].name.as_str()).collect();
        assert_eq!(
            names,
            [format!("finger{k}/mcp"), format!("finger{k}/pip"), format!("finger{k}/dip"), format!("finger{k}/pad")]
        );
        for j in 1..=8 {
            assert!(h.tendon_index(&format!("finger{k}/t{j}")).is_some());
        }
        // the MCP joins the palm, the pad the object
        assert_eq!(h.connections[finger.connections[0]].other, 0);
        assert_eq!(h.connections[finger.connections[3]].other, h.object);
    }
    let mech = h.mechanism(&h.nominal).unwrap();
    assert_eq!(mech.num_connection_components(), 3 * (3 + 5 + 5 + 4));
    // Gamma = identity (24 motors)
    let gamma = mech.gamma();
    assert_eq!(gamma.shape(), (24, 24));
    assert!((gamma - nalgebra::DMatrix::<f64>::identity(24, 24)).norm() == 0.0);
    let asm = mech.assemble().unwrap();
    // internal forces: N(Gbar) has dimension 75 - 60 = 15 and the motors reach all of it
    assert_eq!(asm.distribution.dim(), 15);
}

#[test]
fn nominal_grasp_touches_at_every_connection() {
    // an independent check of the pure-rolling placement and the pad search: the geometric
    // contact of every pair of surfaces at the nominal poses has zero gap and the recorded
    // coordinates
    let h = Hand::paper().unwrap();
    let poses = h.nominal.poses_with_ground();
    for (c, conn) in h.connections.iter().enumerate() {
        let cc = h.nominal.contacts[c];
        let guess_i = cc.alpha_i + handforce_problems::mechanics::surface::Vec2::new(0.02, -0.01);
        let guess_k = cc.alpha_k + handforce_problems::mechanics::surface::Vec2::new(-0.01, 0.02);
        let g = contact_point(
            &poses[conn.body],
            &conn.surface_body,
            &poses[conn.other],
            &conn.surface_other,
            &guess_i,
            &guess_k,
            &NewtonOptions::default(),
        )
        .unwrap();
        assert!(g.gap.abs() < 1e-9, "{}: gap {}", conn.name, g.gap);
        assert!((g.point_i - g.point_k).norm() < 1e-9, "{}", conn.name);
        if conn.kind != ConnectionKind::LineContact {
            // a line contact's point is not unique along the line; the others are
            assert!((g.coords.alpha_i - cc.alpha_i).norm() < 1e-6, "{}", conn.name);
            assert!((g.coords.alpha_k - cc.alpha_k).norm() < 1e-6, "{}", conn.name);
        }
    }
}

#[test]
fn bad_files_name_the_field_and_the_body_or_tendon() {
    // tendon routed through a body that does not exist
    expect_error(
        r#"{ body = "p2", point = [0.009, 0.0, 0.004] },"#,
        r#"{ body = "p4", point = [0.009, 0.0, 0.004] },"#,
        &["tendons[5] (finger1/t6).route[1].body", r#"unknown body "finger1/p4""#],
    );
    // the pad on an unknown body
    expect_error(r#"body = "p3""#, r#"body = "p7""#, &["(finger1/pad).body", r#"unknown body "finger1/p7""#]);
    // non-positive masses
    expect_error(
        "{ name = \"p2\", mass = 0.010,",
        "{ name = \"p2\", mass = -0.010,",
        &["bodies[1] (finger1/p2).mass", "> 0"],
    );
    expect_error("mass = 0.03 ", "mass = 0.0 ", &["bodies[9] (object).mass"]);
    // non-positive stiffness (a joint and a tendon)
    expect_error(
        "stiffness = [2.0e4, 2.0e4, 2.0e4, 2.0, 2.0]",
        "stiffness = [2.0e4, 2.0e4, 2.0e4, 0.0, 2.0]",
        &["connections[1] (finger1/pip).stiffness[3]", "> 0"],
    );
    expect_error("stiffness = 1.0e4", "stiffness = -1.0e4", &["tendons[0] (finger1/t1).stiffness"]);
    // a stiffness list of the wrong length
    expect_error(
        "stiffness = [2.0e4, 2.0e4, 2.0e4]",
        "stiffness = [2.0e4, 2.0e4]",
        &["connections[0] (finger1/mcp).stiffness"],
    );
    // mu <= 0
    expect_error("limits = { mu = 0.8,", "limits = { mu = 0.0,", &["connections[3] (finger1/pad).limits.mu"]);
    expect_error(
        "limits = { mu = 0.5, f_min",
        "limits = { mu = -0.5, f_min",
        &["connections[0] (finger1/mcp).limits.mu"],
    );
    // unknown finger type, unknown surface, missing torsion_mu
    expect_error(
        "type = \"paper\"\nbase",
        "type = \"human\"\nbase",
        &["fingers[0] (finger1).type", "unknown finger type"],
    );
    expect_error(
        "{ type = \"cylinder\", radius = 0.005, origin = [0.015",
        "{ type = \"cone\", radius = 0.005, origin = [0.015",
        &["(finger1/pip).proximal_surface.type"],
    );
    expect_error(
        ", torsion_mu = 0.005, f_min = 1.0",
        ", f_min = 1.0",
        &["(finger1/pad).limits.torsion_mu", "required"],
    );
    // t_max below t_min, a route that does not end on the palm
    expect_error("t_max = 40.0", "t_max = 0.05", &["tendons[0] (finger1/t1).t_max"]);
    expect_error(
        r#"{ body = "palm", point = [-0.006, 0.0, -0.010] } ]"#,
        r#"{ body = "p1", point = [-0.006, 0.0, -0.010] } ]"#,
        &["tendons[0] (finger1/t1).route[1].body", "palm"],
    );
    // non-positive hand gains; without them the hand's bodies take the object's gains
    expect_error("kp_hand = 1000.0 ", "kp_hand = 0.0 ", &["control.kp_hand", "> 0"]);
    expect_error("kv_hand = 63.2 ", "kv_hand = -1.0 ", &["control.kv_hand", "> 0"]);
    let same = load_with("kp_hand = 1000.0 ", "").unwrap();
    assert_eq!(same.control.kp_hand, same.control.kp);
    // format, version, unknown keys, bad TOML
    expect_error("format = \"handforce.hand\"", "format = \"hand\"", &["format"]);
    expect_error("version = 1", "version = 2", &["version"]);
    assert!(matches!(load_with("[world]", "[world]\ncolour = 3"), Err(ProblemError::Malformed { .. })));
    assert!(matches!(Hand::from_toml_str("format = "), Err(ProblemError::Malformed { .. })));
}

#[test]
fn a_hand_file_with_another_finger_count_loads() {
    // two fingers only: drop the third finger's table
    let cut = PAPER_TOML.find("[[fingers]]\nname = \"finger3\"").unwrap();
    let text = &PAPER_TOML[..cut];
    match Hand::from_toml_str(text) {
        Ok(h) => {
            assert_eq!(h.fingers.len(), 2);
            assert_eq!(h.num_bodies(), 7);
            assert_eq!(h.tendons.len(), 16);
        }
        // two opposed pads at 120 degrees may not assemble (rank of Gbar); the error must
        // then be a typed one naming the matrix, never a panic
        Err(e) => assert!(e.to_string().contains("grasp_matrix"), "{e}"),
    }
}

#[test]
fn missing_file_is_an_io_error() {
    let e = Hand::from_path(std::path::Path::new("/nonexistent/hand.toml")).unwrap_err();
    assert!(matches!(e, ProblemError::Io { .. }));
}
