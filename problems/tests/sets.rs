//! The built-in sets that need no solver (`sphere3`, `finger`): deterministic, mostly
//! feasible with the infeasible instances overloaded as documented, the sphere3 grasp
//! against the reference instance, and the finger's tendons pulling the right way.

use handforce_problems::mechanics::geometry::{Pose, Vec3};
use handforce_problems::sets::{finger, sphere3};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

#[test]
fn sphere3_matches_the_reference_instance() {
    #[rustfmt::skip]
    const G_REF: [[f64; 12]; 6] = [
        [0.0, 0.2955202066613396, -0.9553364891256061, 0.0, 0.8660254037844388, -0.14776010333066975, 0.47766824456280277, 0.0, -0.8660254037844384, -0.14776010333066994, 0.4776682445628035, 0.0],
        [-1.0, 0.0, 0.0, 0.0, 0.4999999999999998, 0.25592800630034745, -0.827345668745011, 0.0, 0.5000000000000004, -0.2559280063003473, 0.8273456687450107, 0.0],
        [0.0, 0.9553364891256061, 0.2955202066613396, 0.0, 0.0, 0.955336489125606, 0.2955202066613396, 0.0, 0.0, 0.9553364891256061, 0.2955202066613396, 0.0],
        [-0.008865606199840186, 0.0, 0.0, -0.9553364891256061, 0.004432803099920091, 0.025980762113533156, 0.0, 0.47766824456280277, 0.004432803099920097, -0.02598076211353315, 0.0, 0.4776682445628035],
        [0.0, -0.03, 0.0, 0.0, -0.007677840189010421, 0.014999999999999989, 0.0, -0.827345668745011, 0.007677840189010418, 0.015000000000000013, 0.0, 0.8273456687450107],
        [-0.028660094673768177, 0.0, 0.0, 0.2955202066613396, -0.028660094673768177, 0.0, 0.0, 0.2955202066613396, -0.028660094673768177, 0.0, 0.0, 0.2955202066613396],
    ];
    const FP_REF: [f64; 4] = [0.0, 0.3123950319440732, 0.09663510757825805, 0.0];
    let m = sphere3::mechanism(&Pose::identity()).unwrap();
    let g = m.grasp_matrix();
    let gref = DMatrix::from_fn(6, 12, |r, c| G_REF[r][c]);
    assert!((&g - &gref).norm() < 1e-12, "G differs from the reference");
    let k = m.stiffness();
    assert_eq!(k.as_slice(), &[1e4, 1e4, 1e4, 1.0, 1e4, 1e4, 1e4, 1.0, 1e4, 1e4, 1e4, 1.0]);
    // f_p under the weight: the same at the identity pose and at the set's rotated pose
    for pose in [Pose::identity(), sphere3::sphere_pose()] {
        let m = sphere3::mechanism(&pose).unwrap();
        let fp = m.assemble().unwrap().distribution.particular(&m.gravity_wrench(&Vec3::new(0.0, 0.0, -9.81))).unwrap();
        for c in 0..3 {
            for j in 0..4 {
                assert!((fp[4 * c + j] - FP_REF[j]).abs() < 1e-12, "f_p differs from the reference");
            }
        }
    }
}

/// Damped Newton on V (a test-only loop; the real solvers live elsewhere).
fn newton_minimiser(p: &handforce_problems::InternalForceProblem) -> DVector<f64> {
    let e = p.dim();
    let mut y = DVector::zeros(e);
    let mut ws = p.workspace();
    let mut g = DVector::zeros(e);
    let mut h = DMatrix::zeros(e, e);
    for _ in 0..200 {
        let v = p.value_grad_hess(&y, &mut ws, &mut g, &mut h);
        let step = match h.clone().cholesky() {
            Some(c) => c.solve(&g),
            None => g.clone(),
        };
        let dec = g.dot(&step);
        if dec < 1e-16 {
            break;
        }
        let mut a = 1.0;
        loop {
            let yn = &y - &step * a;
            if p.value(&yn, &mut ws) <= v - 1e-4 * a * dec || a < 1e-12 {
                y = yn;
                break;
            }
            a *= 0.5;
        }
    }
    y
}

fn check_set(set: &[handforce_problems::InternalForceProblem], prefix: &str, feasible: usize, infeasible: usize) {
    assert_eq!(set.len(), feasible + infeasible);
    let mut ok = 0;
    for (k, p) in set.iter().enumerate() {
        if k < feasible {
            assert_eq!(p.name(), format!("{prefix}/{k:03}"));
            if p.assess(&newton_minimiser(p)).max_violation == 0.0 {
                ok += 1;
            }
        } else {
            assert_eq!(p.name(), format!("{prefix}/infeasible-{:02}", k - feasible));
            // sanity: the barrier minimiser of an infeasible instance violates something
            assert!(p.assess(&newton_minimiser(p)).max_violation > 0.0);
        }
    }
    assert!(ok * 100 >= 95 * feasible, "{prefix}: only {ok} of {feasible} instances feasible");
}

#[test]
fn sphere3_set_is_deterministic_and_mostly_feasible() {
    let t = std::time::Instant::now();
    let set = sphere3::instances().unwrap();
    let built = t.elapsed();
    assert!(set.len() >= 103);
    let again = sphere3::instances().unwrap();
    for (a, b) in set.iter().zip(&again) {
        assert_eq!(a.data(), b.data());
    }
    check_set(&set, "sphere3", sphere3::FEASIBLE, sphere3::INFEASIBLE);
    // the infeasibility certificate of the module docs: |net force| > 3 f_max
    let m = sphere3::mechanism(&sphere3::sphere_pose()).unwrap();
    let rot = m.bodies()[0].pose.rotation;
    for p in &set[sphere3::FEASIBLE..] {
        let w = p.data().provenance.wrench.as_ref().unwrap();
        let f = rot * Vec3::new(w[0], w[1], w[2]);
        assert!(f.norm() > 3.0 * sphere3::LIMITS.f_max + 5.0, "{}: |F| = {}", p.name(), f.norm());
    }
    eprintln!("sphere3 built in {built:?}");
}

#[test]
fn finger_set_is_deterministic_and_mostly_feasible() {
    let set = finger::instances().unwrap();
    assert!(set.len() >= 103);
    assert!(set.iter().all(|p| p.dim() == 7));
    let again = finger::instances().unwrap();
    for (a, b) in set.iter().zip(&again) {
        assert_eq!(a.data(), b.data());
    }
    check_set(&set, "finger", finger::FEASIBLE, finger::INFEASIBLE);

    // the infeasibility certificate of the module docs
    let m = finger::mechanism().unwrap();
    let d = finger::finger_direction();
    assert!(d.z.abs() < 1e-15, "d is horizontal");
    for t in m.tendons() {
        let u = t.net_force_on_bodies(m.poses());
        assert!(u.dot(&d) < 0.0, "{}: the palm sheath is not proximal", t.name);
        assert!((u.norm() - 1.0).abs() < 1e-12, "{}: one body-to-ground segment", t.name);
    }
    let grounded: Vec<_> = m.connections().iter().filter(|c| c.other == 0).collect();
    assert_eq!(grounded.len(), 2);
    let bound: f64 = grounded.iter().map(|c| c.limits.f_max).sum();
    for p in &set[finger::FEASIBLE..] {
        let w = p.data().provenance.wrench.as_ref().unwrap();
        let mut total = Vec3::zeros();
        for (i, b) in m.bodies().iter().enumerate() {
            total += b.pose.rotation * Vec3::new(w[6 * i], w[6 * i + 1], w[6 * i + 2]);
        }
        assert!(total.dot(&d) > bound + 10.0, "{}: d . F = {}", p.name(), total.dot(&d));
    }
    // and the regular instances press the pad: its f_p normal force is positive
    for p in &set[..finger::FEASIBLE] {
        let pad = &p.contacts()[finger::PAD];
        assert!(p.particular()[pad.normal] > 0.5);
    }
}

#[test]
fn finger_tendons_flex_and_extend_their_joints() {
    // tendon 2j-1 flexes joint j (moment about +lateral on phalanx j, about its contact
    // point, is positive), tendon 2j extends it
    let m = finger::mechanism().unwrap();
    let lateral = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), finger::ABDUCTION) * Vec3::y();
    for j in 0..3 {
        let conn = &m.connections()[j];
        let q = conn.force_frame(m.poses()).translation.vector;
        for (k, sign) in [(2 * j, 1.0), (2 * j + 1, -1.0)] {
            let t = &m.tendons()[k];
            // wrench on the distal bodies j+1..3 together, moment about the contact point
            let mut moment = Vec3::zeros();
            for i in (j + 1)..=3 {
                let w = t.wrench_palm(i, m.poses());
                let f = Vec3::new(w[0], w[1], w[2]);
                moment += Vec3::new(w[3], w[4], w[5]) - q.cross(&f);
            }
            assert!(sign * moment.dot(&lateral) > 1e-3, "{} at joint {j}: {}", t.name, moment.dot(&lateral));
        }
    }
}

// ---------------------------------------------------------------- signs and errors
