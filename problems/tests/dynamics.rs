//! Rigid-body dynamics of eqs. (17), (20): M, C, N against independent computations
//! (finite differences of the kinetic energy and of the spatial momentum, the
//! Euler-Poincare form), conservation laws and power balance along integrated motions, the
//! sign of N (free fall), and the orders of the integrators.

#![allow(non_snake_case)]

use handforce_problems::mechanics::dynamics::{
    coriolis_matrix, forward_dynamics, gravity_vector, inverse_dynamics, kinetic_energy, lie_rk4_step, mass_matrix,
    rk4_step, semi_implicit_euler_step, stack_twists, BodyState, DynamicsError, LieRate, LieState, RigidBody,
};
use handforce_problems::mechanics::geometry::{exp_twist, hat, vee, wrench_transform, Mat3, Mat6, Pose, Vec3, Vec6};
use nalgebra::{DVector, Matrix4};

fn tumbling_body() -> RigidBody {
    // an asymmetric body with products of inertia (principal moments distinct)
    RigidBody::new(0.8, Mat3::new(0.012, 0.001, -0.0005, 0.001, 0.02, 0.0008, -0.0005, 0.0008, 0.027)).unwrap()
}

fn sample_pose() -> Pose {
    exp_twist(&Vec6::new(0.2, -0.3, 0.1, 0.5, -0.9, 0.4), 1.0)
}

const GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.81);

/// `ad_V = [[w^, v^], [0, w^]]`, built independently of the library.
fn ad(v: &Vec6) -> Mat6 {
    let lin = Vec3::new(v[0], v[1], v[2]);
    let ang = Vec3::new(v[3], v[4], v[5]);
    let mut m = Mat6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&hat(&ang));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&hat(&lin));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&hat(&ang));
    m
}

#[test]
fn mass_matrix_matches_the_kinetic_energy_of_a_finite_difference_motion() {
    // T = m |p_dot|^2 / 2 + w_s^T (R I R^T) w_s / 2 with p_dot and w_s (spatial) from finite
    // differences of the pose along g(t) = g0 exp(V t)
    let b = tumbling_body();
    let g0 = sample_pose();
    for v in [Vec6::new(0.3, -0.2, 0.5, 1.2, -0.4, 0.7), Vec6::new(-1.0, 0.1, 0.0, 0.0, 2.0, -0.3)] {
        let h = 1e-6;
        let gp = (g0 * exp_twist(&v, h)).to_homogeneous();
        let gm = (g0 * exp_twist(&v, -h)).to_homogeneous();
        let gdot = (gp - gm) / (2.0 * h);
        let r = g0.rotation.to_rotation_matrix().into_inner();
        let pdot = Vec3::new(gdot[(0, 3)], gdot[(1, 3)], gdot[(2, 3)]);
        let rdot = gdot.fixed_view::<3, 3>(0, 0).into_owned();
        let ws = vee(&(rdot * r.transpose()));
        let t_fd = 0.5 * b.mass() * pdot.norm_squared() + 0.5 * ws.dot(&(r * b.inertia() * r.transpose() * ws));
        assert!((t_fd - b.kinetic_energy(&v)).abs() < 1e-9, "{t_fd} vs {}", b.kinetic_energy(&v));
        assert!((0.5 * v.dot(&(b.mass_matrix() * v)) - b.kinetic_energy(&v)).abs() < 1e-15);
    }
}

#[test]
fn coriolis_term_matches_the_rate_of_the_spatial_momentum() {
    // along g(t) = g0 exp(V t) with V constant (V_dot = 0) the wrench needed in body
    // coordinates is the rate of the spatial momentum h_s = Ad_{g^-1}^T M V mapped back:
    // F_b = Ad_g^T d/dt h_s = C(V) V
    let b = tumbling_body();
    let g0 = sample_pose();
    let v = Vec6::new(0.3, -0.2, 0.5, 1.2, -0.4, 0.7);
    let hs = |t: f64| wrench_transform(&(g0 * exp_twist(&v, t))) * (b.mass_matrix() * v);
    let h = 1e-5;
    let dhs = (hs(h) - hs(-h)) / (2.0 * h);
    let f_b = wrench_transform(&g0).try_inverse().unwrap() * dhs;
    assert!((f_b - b.coriolis_wrench(&v)).norm() < 1e-8, "{f_b} vs {}", b.coriolis_wrench(&v));
    assert!((b.coriolis_matrix(&v) * v - f_b).norm() < 1e-8);
    // the Euler-Poincare form: C(V) V = -ad_V^T M V
    assert!((b.coriolis_wrench(&v) + ad(&v).transpose() * b.mass_matrix() * v).norm() < 1e-14);
    // and the inverse dynamics with V_dot = 0, no gravity, is that wrench
    let f = b.inverse_dynamics(&g0, &v, &Vec6::zeros(), &Vec3::zeros());
    assert!((f - f_b).norm() < 1e-8);
}

#[test]
fn gravity_term_is_minus_the_load() {
    let b = tumbling_body();
    let g0 = sample_pose();
    let n = b.gravity_wrench(&g0, &GRAVITY);
    // expressed back in the palm frame, N is the force holding the body up: -m g, no moment
    let n_palm = wrench_transform(&g0) * n;
    let expect = -GRAVITY * b.mass();
    assert!((Vec3::new(n_palm[0], n_palm[1], n_palm[2]) - expect).norm() < 1e-14);
    // the moment about the palm origin is p x (-m g): the force acts at the barycentre
    let m_palm = Vec3::new(n_palm[3], n_palm[4], n_palm[5]);
    assert!((m_palm - g0.translation.vector.cross(&expect)).norm() < 1e-14);
    // F = N holds the body still: zero acceleration
    let s = [BodyState { pose: g0, twist: Vec6::zeros() }];
    let acc =
        forward_dynamics(std::slice::from_ref(&b), &s, &DVector::from_column_slice(n.as_slice()), &GRAVITY).unwrap();
    assert!(acc.norm() < 1e-14);
}

/// A free fall with F = 0: the barycentre follows the parabola of g, a sphere keeps
/// spinning at constant body rate.
#[test]
fn free_fall_is_a_parabola() {
    let b = RigidBody::solid_sphere(0.3, 0.02).unwrap();
    let g0 = sample_pose();
    let v0 = Vec6::new(0.4, -0.1, 0.3, 2.0, -1.0, 0.5);
    let mut s = vec![BodyState { pose: g0, twist: v0 }];
    let (h, n) = (1e-3, 500);
    for k in 0..n {
        s = rk4_step::<DynamicsError, _>(std::slice::from_ref(&b), &s, &GRAVITY, k as f64 * h, h, |_, _| {
            Ok(DVector::zeros(6))
        })
        .unwrap();
    }
    let t = h * n as f64;
    let p0 = g0.translation.vector;
    let vs0 = g0.rotation * Vec3::new(v0[0], v0[1], v0[2]);
    let p = p0 + vs0 * t + GRAVITY * (0.5 * t * t);
    assert!((s[0].pose.translation.vector - p).norm() < 1e-10, "{} vs {p}", s[0].pose.translation.vector);
    let r = g0 * exp_twist(&Vec6::new(0.0, 0.0, 0.0, v0[3], v0[4], v0[5]), t);
    assert!(s[0].pose.rotation.angle_to(&r.rotation) < 1e-10);
    // the spatial velocity of the barycentre is vs0 + g t
    let vs = s[0].pose.rotation * Vec3::new(s[0].twist[0], s[0].twist[1], s[0].twist[2]);
    assert!((vs - (vs0 + GRAVITY * t)).norm() < 1e-10);
}

/// With F = N (gravity compensated) the motion is torque free: kinetic energy, the
/// magnitude of the body angular momentum and the whole spatial momentum are conserved.
#[test]
fn torque_free_motion_conserves_energy_and_momentum() {
    let b = tumbling_body();
    let g0 = sample_pose();
    // close to the intermediate axis: a tumbling motion
    let v0 = Vec6::new(0.2, 0.1, -0.3, 0.05, 6.0, 0.1);
    let bodies = [b.clone()];
    let mut s = vec![BodyState { pose: g0, twist: v0 }];
    let e0 = b.kinetic_energy(&v0);
    let l0 = (b.inertia() * Vec3::new(v0[3], v0[4], v0[5])).norm();
    let hs0 = wrench_transform(&g0) * b.momentum(&v0);
    let (h, n) = (1e-3, 3000);
    let mut max_w_change: f64 = 0.0;
    for k in 0..n {
        s = rk4_step::<DynamicsError, _>(&bodies, &s, &GRAVITY, k as f64 * h, h, |_, st| {
            gravity_vector(&bodies, &[st[0].pose], &GRAVITY)
        })
        .unwrap();
        max_w_change = max_w_change
            .max((Vec3::new(s[0].twist[3], s[0].twist[4], s[0].twist[5]) - Vec3::new(v0[3], v0[4], v0[5])).norm());
    }
    let v = s[0].twist;
    assert!(max_w_change > 1.0, "the test motion should tumble ({max_w_change})");
    assert!((b.kinetic_energy(&v) - e0).abs() < 1e-9 * e0, "{} vs {e0}", b.kinetic_energy(&v));
    let l = (b.inertia() * Vec3::new(v[3], v[4], v[5])).norm();
    assert!((l - l0).abs() < 1e-9 * l0);
    let hs = wrench_transform(&s[0].pose) * b.momentum(&v);
    assert!((hs - hs0).norm() < 1e-9 * hs0.norm(), "{hs} vs {hs0}");
}

/// Power balance along a forced motion: T(t) - T(0) = int V . (F - N) dt (integrated as an
/// extra state with the same RK4).
#[test]
fn power_balance_holds_along_a_forced_motion() {
    let bodies = [tumbling_body(), RigidBody::solid_box(0.5, 0.3, 0.5, 0.2).unwrap()];
    let force = |t: f64, j: usize| {
        let s = (j + 1) as f64;
        Vec6::new(0.5 * (s * t).sin(), 0.3, -0.2 * t, 0.01 * (2.0 * t).cos(), -0.02 * s, 0.015 * t)
    };
    let states0 = [
        BodyState { pose: sample_pose(), twist: Vec6::new(0.3, -0.2, 0.5, 1.2, -0.4, 0.7) },
        BodyState {
            pose: exp_twist(&Vec6::new(0.0, 0.1, 0.2, -0.3, 0.2, 0.1), 1.0),
            twist: Vec6::new(-0.1, 0.2, 0.0, 0.5, 2.0, -1.0),
        },
    ];
    let mut x = stack_twists(&states0.iter().map(|s| s.twist).collect::<Vec<_>>()).as_slice().to_vec();
    x.push(0.0); // work done by F - N
    let mut y = LieState { poses: states0.iter().map(|s| s.pose).collect(), x: DVector::from_vec(x) };
    let e0 = kinetic_energy(&bodies, &states0.iter().map(|s| s.twist).collect::<Vec<_>>()).unwrap();
    let h = 2e-3;
    for k in 0..500 {
        y = lie_rk4_step::<DynamicsError, _>(&y, k as f64 * h, h, |t, y| {
            let st: Vec<BodyState> = (0..2)
                .map(|j| BodyState { pose: y.poses[j], twist: y.x.fixed_rows::<6>(6 * j).into_owned() })
                .collect();
            let f = DVector::from_iterator(12, (0..2).flat_map(|j| force(t, j).iter().copied().collect::<Vec<_>>()));
            let a = forward_dynamics(&bodies, &st, &f, &GRAVITY)?;
            let nv = gravity_vector(&bodies, &y.poses, &GRAVITY)?;
            let v = y.x.rows(0, 12).into_owned();
            let power = v.dot(&(&f - nv));
            let mut xd = a.as_slice().to_vec();
            xd.push(power);
            Ok(LieRate { twists: st.iter().map(|s| s.twist).collect(), x_dot: DVector::from_vec(xd) })
        })
        .unwrap();
    }
    let twists: Vec<Vec6> = (0..2).map(|j| y.x.fixed_rows::<6>(6 * j).into_owned()).collect();
    let e1 = kinetic_energy(&bodies, &twists).unwrap();
    let work = y.x[12];
    assert!((e1 - e0).abs() > 0.1, "the test should change the energy ({e0} -> {e1})");
    assert!((e1 - e0 - work).abs() < 1e-9, "dT = {} vs work {work}", e1 - e0);
}

#[test]
fn stacked_matrices_are_block_diagonal_and_invert_the_dynamics() {
    let bodies = [
        tumbling_body(),
        RigidBody::solid_sphere(0.2, 0.015).unwrap(),
        RigidBody::solid_cylinder(0.1, 0.01, 0.04).unwrap(),
    ];
    let twists = [
        Vec6::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6),
        Vec6::new(-0.3, 0.0, 0.2, 1.0, -1.0, 0.5),
        Vec6::new(0.0, 0.1, 0.0, 0.0, 0.0, 3.0),
    ];
    let poses = [sample_pose(), Pose::identity(), exp_twist(&Vec6::new(0.0, 0.0, 0.1, 0.3, 0.0, 0.0), 1.0)];
    let M = mass_matrix(&bodies);
    let C = coriolis_matrix(&bodies, &twists).unwrap();
    let N = gravity_vector(&bodies, &poses, &GRAVITY).unwrap();
    assert_eq!((M.nrows(), M.ncols(), C.nrows(), N.len()), (18, 18, 18, 18));
    for (i, b) in bodies.iter().enumerate() {
        assert!((M.fixed_view::<6, 6>(6 * i, 6 * i) - b.mass_matrix()).norm() == 0.0);
        assert!((C.fixed_view::<6, 6>(6 * i, 6 * i) - b.coriolis_matrix(&twists[i])).norm() == 0.0);
        assert!((N.fixed_rows::<6>(6 * i) - b.gravity_wrench(&poses[i], &GRAVITY)).norm() == 0.0);
        for j in 0..3 {
            if i != j {
                assert!(
                    M.fixed_view::<6, 6>(6 * i, 6 * j).norm() == 0.0
                        && C.fixed_view::<6, 6>(6 * i, 6 * j).norm() == 0.0
                );
            }
        }
    }
    // V^T C V = 0 for the stacked C (power balance)
    let v = stack_twists(&twists);
    assert!(v.dot(&(&C * &v)).abs() < 1e-14);
    // forward and inverse dynamics are inverse maps: F = M a + C V + N
    let states: Vec<BodyState> = poses.iter().zip(&twists).map(|(g, t)| BodyState { pose: *g, twist: *t }).collect();
    let a = DVector::from_fn(18, |i, _| ((i as f64) * 0.7).sin());
    let f = inverse_dynamics(&bodies, &states, &a, &GRAVITY).unwrap();
    assert!((&f - (&M * &a + &C * &v + &N)).norm() < 1e-14);
    let back = forward_dynamics(&bodies, &states, &f, &GRAVITY).unwrap();
    assert!((back - &a).norm() < 1e-12);
    // dimension errors are typed
    assert!(matches!(inverse_dynamics(&bodies, &states[..2], &a, &GRAVITY), Err(DynamicsError::Dimension { .. })));
    assert!(matches!(
        forward_dynamics(&bodies, &states, &DVector::zeros(17), &GRAVITY),
        Err(DynamicsError::Dimension { .. })
    ));
}

fn pose_error(a: &Pose, b: &Pose) -> f64 {
    let d: Matrix4<f64> = a.to_homogeneous() - b.to_homogeneous();
    d.norm()
}

/// RK4 (CF4) is fourth order and semi-implicit Euler first order on a tumbling body under
/// gravity and a state-dependent wrench.
#[test]
fn integrators_converge_at_their_orders() {
    let bodies = [tumbling_body()];
    let s0 = vec![BodyState { pose: sample_pose(), twist: Vec6::new(0.2, 0.1, -0.3, 0.5, 4.0, 1.0) }];
    let wrench = |_t: f64, s: &[BodyState]| -> Result<DVector<f64>, DynamicsError> {
        // a damper and a spring towards the origin, in body coordinates
        let p_b = s[0].pose.inverse_transform_vector(&s[0].pose.translation.vector);
        let mut f = -s[0].twist * 0.05;
        f[0] -= 2.0 * p_b.x;
        f[1] -= 2.0 * p_b.y;
        f[2] -= 2.0 * p_b.z;
        Ok(DVector::from_column_slice(f.as_slice()))
    };
    let t_end = 0.5;
    let run = |n: usize, rk: bool| {
        let h = t_end / n as f64;
        let mut s = s0.clone();
        for k in 0..n {
            s = if rk {
                rk4_step(&bodies, &s, &GRAVITY, k as f64 * h, h, wrench).unwrap()
            } else {
                semi_implicit_euler_step(&bodies, &s, &GRAVITY, k as f64 * h, h, wrench).unwrap()
            };
        }
        s[0]
    };
    let reference = run(4000, true);
    let err = |s: &BodyState| pose_error(&s.pose, &reference.pose) + (s.twist - reference.twist).norm();
    let r4 = err(&run(25, true)) / err(&run(50, true));
    assert!(r4 > 13.0 && r4 < 19.0, "RK4 error ratio {r4}");
    let r1 = err(&run(200, false)) / err(&run(400, false));
    assert!(r1 > 1.7 && r1 < 2.3, "semi-implicit Euler error ratio {r1}");
}
