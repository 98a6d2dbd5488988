//! The paper's hand end to end with the real `newton-ls` solver: the nominal problem, the
//! tendon wrenches, Montana's update against geometry, the differential IK, computed
//! torque at rest, and a short closed-loop run.

use handforce_problems::hand::{Hand, HandState};
use handforce_problems::mechanics::dynamics::RigidBody;
use handforce_problems::mechanics::geometry::{displace_body, exp_twist, Vec3, Vec6};
use handforce_problems::mechanics::rolling::{contact_point, NewtonOptions};
use handforce_problems::mechanics::surface::Surface;
use handforce_problems::sim::task::{
    computed_torque, constraint_velocity, differential_ik, reference_trajectory, Ellipse,
};
use handforce_problems::sim::{simulate, SimulationOptions};
use handforce_problems::{ForceSolver, Status};
use handforce_solvers::newton::NewtonLineSearch;
use nalgebra::{DMatrix, DVector};

fn hand() -> Hand {
    Hand::paper().expect("the embedded paper hand loads")
}

#[test]
fn nominal_grasp_is_feasible_with_newton_ls() {
    let h = hand();
    let mech = h.mechanism(&h.nominal).unwrap();
    let asm = mech.assemble().unwrap();
    let wrench = mech.gravity_wrench(&h.gravity);
    let p = asm.problem("paper/nominal", &wrench, &h.settings).unwrap();
    let sol = NewtonLineSearch::default().solve(&p, None);
    assert_eq!(sol.status, Status::Optimal, "{sol:?}");
    assert_eq!(sol.max_violation, 0.0);
    assert!(sol.min_margin > h.settings.kappa);
    // Gbar fbar = F^B
    let r = asm.distribution.grasp_matrix() * &sol.fbar - &wrench;
    assert!(r.norm() < 1e-9 * (1.0 + wrench.norm()), "{}", r.norm());
}

#[test]
fn tendon_wrenches_match_finite_differences_of_length() {
    // T_ij^{B_i} = -dL_j / d(dx_i) for body twists dx_i (tendon module convention)
    let h = hand();
    let poses = h.nominal.poses_with_ground();
    let dirs = [Vec6::new(0.3, -0.2, 0.5, 1.0, -0.7, 0.4), Vec6::new(-0.4, 0.1, 0.2, -0.3, 0.8, 0.6)];
    for name in ["finger3/t1", "finger3/t5", "finger3/t6", "finger2/t7", "finger1/t8"] {
        let tendon = &h.tendons[h.tendon_index(name).unwrap()];
        let mut bodies: Vec<usize> = tendon.route.iter().map(|p| p.body).filter(|&b| b > 0).collect();
        bodies.dedup();
        for &b in &bodies {
            for d in &dirs {
                let eps = 1e-7;
                let mut plus = poses.clone();
                plus[b] = displace_body(&poses[b], d, eps);
                let mut minus = poses.clone();
                minus[b] = displace_body(&poses[b], d, -eps);
                let fd = (tendon.length(&plus) - tendon.length(&minus)) / (2.0 * eps);
                let w = tendon.wrench_body(b, &poses);
                assert!((fd + w.dot(d)).abs() < 1e-6 * (1.0 + fd.abs()), "{name} body {b}: {fd} vs {}", -w.dot(d));
            }
        }
    }
}

#[test]
fn montana_update_follows_the_geometric_contact_on_the_saddle_and_cylinders() {
    // integrate the reference (poses by eq. 33, contact coordinates by Montana's equations)
    // for 0.6 s; then re-find every contact geometrically from the poses alone
    let h = hand();
    let e = Ellipse::new(&h.task, &h.nominal.poses[h.object - 1]);
    let r = reference_trajectory(&h, &e, 300, 0.002).unwrap();
    let last = r.states.last().unwrap();
    let poses = last.poses_with_ground();
    let mut moved = 0.0f64;
    for (c, conn) in h.connections.iter().enumerate() {
        let cc = last.contacts[c];
        moved = moved.max((cc.alpha_k - h.nominal.contacts[c].alpha_k).norm());
        let g = contact_point(
            &poses[conn.body],
            &conn.surface_body,
            &poses[conn.other],
            &conn.surface_other,
            &cc.alpha_i,
            &cc.alpha_k,
            &NewtonOptions::default(),
        )
        .unwrap();
        // the surfaces still touch where Montana put the contact
        assert!(g.gap.abs() < 2e-7, "{}: gap {:e}", conn.name, g.gap);
        let pi = poses[conn.body] * nalgebra::Point3::from(conn.surface_body.point(&cc.alpha_i));
        let pk = poses[conn.other] * nalgebra::Point3::from(conn.surface_other.point(&cc.alpha_k));
        assert!((pi - pk).norm() < 2e-7, "{}: Montana's points are {:e} m apart", conn.name, (pi - pk).norm());
        assert!((g.point_k - pk.coords).norm() < 2e-6, "{}", conn.name);
    }
    assert!(moved > 1e-3, "the contacts did not roll ({moved})");
}

#[test]
fn differential_ik_keeps_every_constraint_velocity_at_zero() {
    let h = hand();
    let e = Ellipse::new(&h.task, &h.nominal.poses[h.object - 1]);
    let r = reference_trajectory(&h, &e, 100, 0.005).unwrap();
    for k in [0usize, 40, 99] {
        let state = &r.states[k];
        let vo = Vec6::new(0.01, -0.02, 0.03, 0.2, -0.1, 0.3);
        for gain in [0.0, 5.0] {
            let v = differential_ik(&h, state, &vo, gain).unwrap();
            let gtv = constraint_velocity(&h, state, &v).unwrap();
            assert!(gtv.norm() < 1e-10 * (1.0 + v.norm()), "tick {k}: |G^T V| = {:e}", gtv.norm());
            // the object moves as asked
            let o = 6 * (h.object - 1);
            assert!((v.fixed_rows::<6>(o) - vo).norm() == 0.0);
        }
        // and the hand is not simply frozen: moving the object moves the fingers
        let v = differential_ik(&h, state, &vo, 0.0).unwrap();
        assert!(v.rows(0, 6 * (h.object - 1)).norm() > 1e-3);
    }
}

#[test]
fn computed_torque_at_rest_is_the_gravity_hold() {
    // zero error, zero velocity, zero reference acceleration: eq. (34) reduces to F = N,
    // which the mechanism computes independently as minus the weights
    let h = hand();
    let bodies: Vec<RigidBody> = h.rigid_bodies();
    let state: HandState = h.nominal.clone();
    let f = computed_torque(&h, &bodies, &state, &state, &DVector::zeros(6 * h.num_bodies())).unwrap();
    let mech = h.mechanism(&state).unwrap();
    let n = mech.gravity_wrench(&h.gravity);
    assert!((f - n).norm() < 1e-12);
    // a position error produces a restoring term -M Kp e
    let mut displaced = state.clone();
    let o = h.object - 1;
    displaced.poses[o].translation.vector += Vec3::new(1e-3, 0.0, 0.0);
    let f = computed_torque(&h, &bodies, &displaced, &state, &DVector::zeros(6 * h.num_bodies())).unwrap();
    let m = bodies[o].mass();
    let dx = displaced.poses[o].rotation.inverse() * Vec3::new(1e-3, 0.0, 0.0);
    let expect = mech.gravity_wrench(&h.gravity)[6 * o] - m * h.control.kp * dx.x;
    assert!((f[6 * o] - expect).abs() < 1e-12);
}

/// The closed loop keeps E continuous: each tick's basis is the one of its span nearest the
/// previous tick's (`Distribution::align_basis`), so `E_k^T E_(k-1)` is symmetric positive
/// definite and close to I, where the SVD's own basis of the same span flips and turns.
#[test]
fn closed_loop_bases_turn_with_their_span_only() {
    let h = hand();
    let mut opts = SimulationOptions::from_hand(&h);
    opts.duration = 0.04;
    opts.keep_problems = true;
    opts.check_reference = false;
    let rec = simulate(&h, &mut NewtonLineSearch::default(), &opts, &mut |_, _| {}).unwrap();
    let projector = |b: &DMatrix<f64>| b * b.transpose();
    let mut unaligned_jump = 0.0f64;
    for (k, (p, t)) in rec.problems.iter().zip(&rec.ticks).enumerate() {
        let own = h.mechanism(&t.state).unwrap().assemble().unwrap();
        let svd_basis = own.distribution.internal_basis();
        assert!((projector(p.internal_basis()) - projector(svd_basis)).norm() < 1e-9, "tick {k}: the same span");
        if k == 0 {
            assert_eq!(p.internal_basis(), svd_basis, "the first tick keeps the SVD's basis");
            continue;
        }
        let previous = rec.problems[k - 1].internal_basis();
        let m = p.internal_basis().transpose() * previous;
        assert!((&m - m.transpose()).norm() < 1e-9, "tick {k}: E_k^T E_(k-1) symmetric");
        assert!(m.symmetric_eigenvalues().min() > 0.9, "tick {k}: and near I");
        let jump = (p.internal_basis() - previous).norm();
        assert!(jump <= (svd_basis - previous).norm() + 1e-12, "tick {k}: no farther than the SVD's basis");
        unaligned_jump = unaligned_jump.max((svd_basis - previous).norm());
    }
    // (the SVD's basis does jump along this motion: the alignment is not a no-op)
    assert!(unaligned_jump > 0.5, "{unaligned_jump}");
}

#[test]
fn short_closed_loop_run_tracks_and_keeps_every_constraint() {
    let h = hand();
    let mut opts = SimulationOptions::from_hand(&h);
    opts.duration = 0.1;
    opts.keep_problems = true;
    let mut solver = NewtonLineSearch::default();
    let mut calls = 0;
    let rec = simulate(&h, &mut solver, &opts, &mut |k, total| {
        calls += 1;
        assert!(k <= total);
    })
    .unwrap();
    assert_eq!(rec.ticks.len(), 50);
    assert_eq!(calls, 50);
    assert_eq!(rec.problems.len(), 50);
    let s = rec.summary(&h);
    assert_eq!(s.optimal_ticks, 50, "{s:?}");
    assert_eq!(s.max_violation, 0.0);
    assert!(s.min_tension_n >= 0.1, "{s:?}");
    assert_eq!(s.lost_contacts, 0, "{s:?}");
    assert!(s.tracking_max_m < 0.1 * h.task.semi_axes[1], "{s:?}");
    // the object moved along the ellipse (it is not the reference copied)
    let last = rec.ticks.last().unwrap();
    let start = h.nominal.poses[h.object - 1].translation.vector;
    assert!((last.reference_object - start).norm() > 1e-6);
    assert!((last.state.poses[h.object - 1].translation.vector - last.reference_object).norm() > 0.0);
    // the springs carry what the distribution planned, to within the dynamics of one tick
    let rel = (&last.contact_forces - &last.planned_contact_forces).norm() / last.planned_contact_forces.norm();
    assert!(rel < 0.05, "actual vs planned contact forces differ by {rel}");
    // third finger: flexors 1 and 3 well above the antagonists (the paper's Figs. 5-6)
    assert!(s.flexor_ratios["finger3"] >= 5.0, "{s:?}");
    assert_eq!(s.flexor_ratios.len(), 3, "every finger of the paper's hand: {s:?}");
    // the reference motion admits a distribution at every tick, and while the loop tracks
    // it that closely its margin is the run's own (same problem, up to the tracking error)
    assert_eq!(rec.reference.len(), 50);
    assert_eq!(s.reference_optimal_ticks, Some(50), "{s:?}");
    assert_eq!(s.reference_first_infeasible_s, None);
    for (t, r) in rec.ticks.iter().zip(&rec.reference) {
        assert_eq!(t.time, r.time);
        assert!((t.min_margin - r.min_margin).abs() < 0.01, "t = {}: {} vs {}", t.time, t.min_margin, r.min_margin);
        // the tightest limits start at the distribution's own smallest margin, in order
        assert_eq!(r.tightest.len(), 5);
        assert!((r.tightest[0].margin_n - r.min_margin).abs() < 1e-9, "{:?} vs {}", r.tightest[0], r.min_margin);
        assert!(r.tightest.windows(2).all(|w| w[0].margin_n <= w[1].margin_n));
    }
    // the summary names them at the reference state with the smallest margin
    let worst = rec.reference.iter().map(|r| r.min_margin).fold(f64::INFINITY, f64::min);
    let at = s.reference_tightest_s.expect("reference checked");
    let there = rec.reference.iter().find(|r| r.time == at).unwrap();
    assert_eq!(there.min_margin, worst);
    assert_eq!(s.reference_tightest_limits, there.tightest);
}

/// Moment arms `r = -dL/dtheta` (m) of every tendon of `finger` at the nominal grasp, about
/// the finger's five joint coordinates: the MCP's spin, flexion and abduction (about p1's
/// x, y, z through the MCP contact point), then PIP and DIP flexion (about p2's and p3's
/// y through their contact points). Central differences of the route length.
fn moment_arms(h: &Hand, finger: usize) -> Vec<[f64; 5]> {
    let f = &h.fingers[finger];
    let poses = h.nominal.poses_with_ground();
    let contact_point = |c: usize| {
        let fr = h.connection_frame(c, &h.nominal.contacts[c]).unwrap();
        (poses[h.connections[c].other] * fr.surface_frame).translation.vector
    };
    let axis = |b: usize, v: Vec3| poses[b].rotation * v;
    let (b, c) = (&f.bodies, &f.connections);
    let dofs = [
        (axis(b[0], Vec3::x()), contact_point(c[0]), &b[..]),
        (axis(b[0], Vec3::y()), contact_point(c[0]), &b[..]),
        (axis(b[0], Vec3::z()), contact_point(c[0]), &b[..]),
        (axis(b[1], Vec3::y()), contact_point(c[1]), &b[1..]),
        (axis(b[2], Vec3::y()), contact_point(c[2]), &b[2..]),
    ];
    f.tendons
        .iter()
        .map(|&t| {
            let tendon = &h.tendons[t];
            let mut r = [0.0; 5];
            for (d, (w, q, moved)) in dofs.iter().enumerate() {
                let v = -w.cross(q);
                let xi = Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z);
                let length = |th: f64| {
                    let mut ps = poses.clone();
                    for &m in moved.iter() {
                        ps[m] = exp_twist(&xi, th) * ps[m];
                    }
                    tendon.length(&ps)
                };
                let e = 1e-6;
                r[d] = -(length(e) - length(-e)) / (2.0 * e);
            }
            r
        })
        .collect()
}

/// The MCP point contact leaves the finger's spin free, so the tendon net must pull both ways
/// about all five joint coordinates, spin included (0.5 mm is a tenth of a typical arm):
/// with 7 and 8 alone both turned the finger the same way and the nominal margin halved.
#[test]
fn every_finger_pulls_both_ways_about_each_joint_coordinate() {
    let h = hand();
    for (k, f) in h.fingers.iter().enumerate() {
        let arms = moment_arms(&h, k);
        assert_eq!(arms.len(), 8);
        for d in 0..5 {
            let most = arms.iter().map(|r| r[d]).fold(f64::NEG_INFINITY, f64::max);
            let least = arms.iter().map(|r| r[d]).fold(f64::INFINITY, f64::min);
            assert!(most > 5e-4 && least < -5e-4, "{} coordinate {d}: arms {least} .. {most} m", f.name);
        }
        let m = nalgebra::DMatrix::from_fn(5, 8, |d, t| arms[t][d]);
        assert_eq!(handforce_problems::problem::numerical_rank(&m).unwrap(), 5, "{}", f.name);
    }
}

/// Issue 3's acceptance on the default run, from the `paper-ellipse` instances themselves
/// (each solved again here with newton-ls, warm-started from the previous tick) and from the
/// recording behind them: tracking RMS under 10% of the smaller semi-axis, every tension at
/// or above the paper's t_min = 0.1 N, every Table I and II constraint holding at every tick,
/// flexors 1 and 3 of the third finger at least 5 times the others (median), no contact lost.
#[test]
fn default_run_reproduces_the_papers_results() {
    use handforce::sets::paper_ellipse;
    let (h, rec) = paper_ellipse::recording().unwrap();
    let s = rec.summary(h);
    let smaller = h.task.semi_axes[0].min(h.task.semi_axes[1]);
    assert!(s.tracking_rms_m < 0.1 * smaller, "{s:?}");
    assert_eq!(s.lost_contacts, 0, "{s:?}");
    let problems = paper_ellipse::instances().unwrap();
    assert!(problems.len() >= 1000);
    let mut solver = NewtonLineSearch::default();
    let mut previous: Option<DVector<f64>> = None;
    let mut ratios = Vec::with_capacity(problems.len());
    for p in &problems {
        let start = previous.as_ref().and_then(|f| p.warm_start_from(f));
        let sol = solver.solve(p, start.as_ref());
        assert_eq!(sol.status, Status::Optimal, "{}", p.name());
        assert_eq!(sol.max_violation, 0.0, "{}", p.name());
        assert!(sol.min_margin > 0.0, "{}", p.name());
        for t in p.tendons() {
            assert!(sol.fbar[t.index] >= 0.1, "{} {}: {}", p.name(), t.name, sol.fbar[t.index]);
        }
        let tension = |j: usize| {
            let t = p.tendons().iter().find(|t| t.name == format!("finger3/t{j}")).expect("finger3 tendons");
            sol.fbar[t.index]
        };
        let flexors = (tension(1) + tension(3)) / 2.0;
        let others = [2, 4, 5, 6, 7, 8].iter().map(|&j| tension(j)).sum::<f64>() / 6.0;
        ratios.push(flexors / others);
        previous = Some(sol.fbar.clone());
    }
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    assert!(median >= 5.0, "median flexor ratio {median}");
}
