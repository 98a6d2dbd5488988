//! The relative twist of eq. (15), the geometric contact search, and Montana's contact
//! equations (eq. 14) against the geometric contact along integrated rolling motions.
#![allow(non_snake_case)]

use std::f64::consts::{FRAC_PI_2, PI};

use handforce_problems::mechanics::dynamics::{lie_rk4_step, DynamicsError, LieRate, LieState};
use handforce_problems::mechanics::geometry::{adjoint, exp_twist, vee, Pose, Vec3, Vec6};
use handforce_problems::mechanics::rolling::{
    contact_point, contact_pose, contact_rates, contact_rates_from_bodies, relative_curvature, relative_twist,
    rolling_rates, ContactCoordinates, NewtonOptions, RollingError,
};
use handforce_problems::mechanics::surface::{
    Cylinder, Hyperboloid, Mat2, Placed, Plane, QuadricPatch, Side, Sphere, Surface, Vec2,
};
use nalgebra::{DVector, Matrix4};

/// A generic placement of a surface in its body (the one `surface.rs` uses).
fn placement() -> Pose {
    exp_twist(&Vec6::new(0.3, -0.2, 0.5, 0.4, 0.9, -0.6), 1.0)
}

fn twist_of(h: &Matrix4<f64>) -> Vec6 {
    let w = vee(&h.fixed_view::<3, 3>(0, 0).into_owned());
    Vec6::new(h[(0, 3)], h[(1, 3)], h[(2, 3)], w.x, w.y, w.z)
}

#[test]
fn relative_twist_matches_finite_differences() {
    let g_pi = exp_twist(&Vec6::new(0.1, 0.4, -0.3, 0.7, 0.1, -0.5), 1.0);
    let g_pk = exp_twist(&Vec6::new(-0.6, 0.2, 0.5, -0.3, 0.8, 0.2), 1.0);
    let v_i = Vec6::new(0.3, -0.1, 0.2, 0.5, -0.4, 0.9);
    let v_k = Vec6::new(-0.2, 0.6, 0.1, -0.7, 0.3, 0.2);
    let g_kc = exp_twist(&Vec6::new(0.05, 0.02, -0.04, 0.3, -1.1, 0.6), 1.0);
    let rel = relative_twist(&g_pi, &v_i, &g_pk, &v_k, &g_kc);
    let g_ik = |t: f64| ((g_pi * exp_twist(&v_i, t)).inverse() * (g_pk * exp_twist(&v_k, t))).to_homogeneous();
    let h = 1e-5;
    let gdot = (g_ik(h) - g_ik(-h)) / (2.0 * h);
    let body = twist_of(&(g_ik(0.0).try_inverse().unwrap() * gdot));
    let expect = adjoint(&g_kc.inverse()) * body;
    assert!((rel - expect).norm() < 1e-8, "{rel} vs {expect}");
    // the linear part is the velocity of k's material point at the contact origin relative to i
    let point = |t: f64| {
        let gk = g_pk * exp_twist(&v_k, t);
        let gi = g_pi * exp_twist(&v_i, t);
        (gi.inverse() * gk * g_kc).translation.vector
    };
    let vel_i = (point(h) - point(-h)) / (2.0 * h);
    let r_ic = (g_pi.inverse() * g_pk * g_kc).rotation;
    let vel_c = r_ic.inverse() * vel_i;
    assert!((vel_c - Vec3::new(rel[0], rel[1], rel[2])).norm() < 1e-8);
}

// ---------------------------------------------------------------------------------------
// the geometric contact
// ---------------------------------------------------------------------------------------

/// A pair of surfaces with an initial contact.
struct Pair {
    name: &'static str,
    si: Box<dyn Surface>,
    sk: Box<dyn Surface>,
    c0: ContactCoordinates,
    line_contact: bool,
    /// scale of the test motions (keeps the relative curvature positive definite)
    reach: f64,
}

fn pairs() -> Vec<Pair> {
    vec![
        Pair {
            name: "sphere on plane",
            si: Box::new(Plane),
            sk: Box::new(Sphere::new(0.7, Side::Convex).unwrap()),
            c0: ContactCoordinates::new(Vec2::new(0.1, -0.2), Vec2::new(0.3, -0.2), 0.4),
            line_contact: false,
            reach: 1.0,
        },
        Pair {
            name: "sphere on sphere",
            si: Box::new(Sphere::new(1.0, Side::Convex).unwrap()),
            sk: Box::new(Sphere::new(0.5, Side::Convex).unwrap()),
            c0: ContactCoordinates::new(Vec2::new(0.2, 0.1), Vec2::new(-0.4, 0.3), 0.7),
            line_contact: false,
            reach: 1.0,
        },
        Pair {
            name: "sphere in socket",
            si: Box::new(Placed::new(placement(), Sphere::new(2.0, Side::Concave).unwrap())),
            sk: Box::new(Sphere::new(0.6, Side::Convex).unwrap()),
            c0: ContactCoordinates::new(Vec2::new(0.5, -0.2), Vec2::new(0.1, 0.2), -1.2),
            line_contact: false,
            reach: 1.0,
        },
        Pair {
            name: "hyperboloid saddle pair (crossed axes)",
            si: Box::new(Hyperboloid::new(1.0, 3.0, Side::Convex).unwrap()),
            sk: Box::new(Placed::new(placement(), Hyperboloid::new(0.8, 2.5, Side::Convex).unwrap())),
            c0: ContactCoordinates::new(Vec2::new(0.05, 0.02), Vec2::new(-0.03, 0.04), FRAC_PI_2 + 0.05),
            line_contact: false,
            reach: 1.0,
        },
        Pair {
            name: "quadric saddle on complementary saddle",
            si: Box::new(QuadricPatch::new(2.0, -0.5).unwrap()),
            sk: Box::new(QuadricPatch::new(-0.5, 2.0).unwrap()),
            c0: ContactCoordinates::new(Vec2::new(0.1, -0.05), Vec2::new(-0.04, 0.08), PI - 0.1),
            line_contact: false,
            reach: 0.4,
        },
        Pair {
            name: "cylinder on cylinder (parallel axes)",
            si: Box::new(Cylinder::new(1.0, Side::Convex).unwrap()),
            sk: Box::new(Placed::new(placement(), Cylinder::new(0.4, Side::Convex).unwrap())),
            c0: ContactCoordinates::new(Vec2::new(0.3, 0.2), Vec2::new(-0.5, 0.1), PI),
            line_contact: true,
            reach: 1.0,
        },
    ]
}

fn palm_pose_i() -> Pose {
    exp_twist(&Vec6::new(0.2, -0.1, 0.3, -0.4, 0.2, 0.3), 1.0)
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn contact_point_recovers_a_known_contact_and_measures_the_gap() {
    let opts = NewtonOptions::default();
    for p in pairs() {
        let g_pi = palm_pose_i();
        let g_pk = g_pi * contact_pose(&*p.si, &*p.sk, &p.c0).unwrap();
        let guess_i = p.c0.alpha_i + Vec2::new(0.03, -0.02);
        let guess_k = p.c0.alpha_k + Vec2::new(-0.02, 0.03);
        let gc = contact_point(&g_pi, &*p.si, &g_pk, &*p.sk, &guess_i, &guess_k, &opts)
            .unwrap_or_else(|e| panic!("{}: {e}", p.name));
        assert!((gc.point_i - gc.point_k).norm() < 1e-11, "{}", p.name);
        assert!(gc.gap.abs() < 1e-11);
        assert!(wrap(gc.coords.psi - p.c0.psi).abs() < 1e-10, "{}: psi {} vs {}", p.name, gc.coords.psi, p.c0.psi);
        if !p.line_contact {
            assert!((gc.coords.alpha_i - p.c0.alpha_i).norm() < 1e-10, "{}", p.name);
            assert!((gc.coords.alpha_k - p.c0.alpha_k).norm() < 1e-10, "{}", p.name);
        } else {
            // along the line of contact the solution is the one nearest the guess
            let expect_i = g_pi.transform_point(&p.si.point(&gc.coords.alpha_i).into()).coords;
            assert!((expect_i - gc.point_i).norm() < 1e-14);
            assert!((gc.coords.alpha_i[0] - p.c0.alpha_i[0]).abs() < 1e-10);
        }
        // lift k off along the normal of i: the same points, gap = lift
        let lift = 0.01;
        let n_palm = g_pi.rotation * gc.geometry_i.z();
        let g_lift =
            Pose::from_parts(nalgebra::Translation3::from(n_palm * lift), nalgebra::UnitQuaternion::identity()) * g_pk;
        let gl = contact_point(&g_pi, &*p.si, &g_lift, &*p.sk, &guess_i, &guess_k, &opts).unwrap();
        assert!((gl.gap - lift).abs() < 1e-11, "{}: gap {}", p.name, gl.gap);
        assert!((gl.point_i - gc.point_i).norm() < 1e-9);
    }
}

#[test]
fn contact_point_reports_bad_input() {
    let s = Sphere::new(1.0, Side::Convex).unwrap();
    let g = Pose::identity();
    let r = contact_point(&g, &s, &g, &s, &Vec2::new(f64::NAN, 0.0), &Vec2::zeros(), &NewtonOptions::default());
    assert!(matches!(r, Err(RollingError::NonFinite { .. })));
    let few = NewtonOptions { tolerance: 1e-12, max_iterations: 1 };
    let gk = exp_twist(&Vec6::new(2.0, 0.3, 0.1, 0.0, 0.0, 0.0), 1.0);
    let r = contact_point(&g, &s, &gk, &s, &Vec2::new(0.5, 0.5), &Vec2::new(2.5, -0.4), &few);
    assert!(matches!(r, Err(RollingError::NoConvergence { .. })), "{r:?}");
}

// ---------------------------------------------------------------------------------------
// Montana's equations
// ---------------------------------------------------------------------------------------

/// Montana's rates against a central finite difference of the geometric contact under the
/// motion of both bodies (sliding, spin and rolling all present).
#[test]
fn contact_rates_match_the_derivative_of_the_geometric_contact() {
    let opts = NewtonOptions::default();
    for p in pairs() {
        let g_pi = palm_pose_i();
        let g_pk = g_pi * contact_pose(&*p.si, &*p.sk, &p.c0).unwrap();
        let gk = p.sk.geometry(&p.c0.alpha_k).unwrap();
        // relative twist in C_k with v_z = 0; for the line contact: roll about the axis (y)
        // and slide, the motions that keep the line contact
        let v_c = if p.line_contact {
            Vec6::new(0.2, -0.3, 0.0, 0.0, 0.8, 0.0)
        } else {
            Vec6::new(0.2, -0.3, 0.0, 0.6, -0.4, 0.5)
        };
        let v_i = Vec6::new(0.1, 0.2, -0.3, 0.3, -0.2, 0.4);
        // body twist of k giving the relative twist v_c: V_k = Ad_{g_kc} v_c + Ad_{g_ik^-1} V_i
        let g_ik = g_pi.inverse() * g_pk;
        let v_k = adjoint(&gk.pose()) * v_c + adjoint(&g_ik.inverse()) * v_i;
        let (rates, rel) = contact_rates_from_bodies(&*p.si, &*p.sk, &p.c0, &g_pi, &v_i, &g_pk, &v_k).unwrap();
        assert!((rel - v_c).norm() < 1e-12);
        assert!(rates.unresolved < 1e-12, "{}: unresolved {}", p.name, rates.unresolved);
        let at = |t: f64| {
            contact_point(
                &(g_pi * exp_twist(&v_i, t)),
                &*p.si,
                &(g_pk * exp_twist(&v_k, t)),
                &*p.sk,
                &p.c0.alpha_i,
                &p.c0.alpha_k,
                &opts,
            )
            .unwrap()
        };
        let h = 1e-5;
        let (cp, cm) = (at(h), at(-h));
        let da_i = (cp.coords.alpha_i - cm.coords.alpha_i) / (2.0 * h);
        let da_k = (cp.coords.alpha_k - cm.coords.alpha_k) / (2.0 * h);
        let dpsi = wrap(cp.coords.psi - cm.coords.psi) / (2.0 * h);
        let tol = 1e-6;
        if p.line_contact {
            // along the line the geometric contact is indeterminate: compare the
            // circumferential coordinates and the sliding of the palm-frame contact point
            assert!((da_i[0] - rates.alpha_i_dot[0]).abs() < tol, "{}: {da_i} vs {}", p.name, rates.alpha_i_dot);
            assert!((da_k[0] - rates.alpha_k_dot[0]).abs() < tol, "{}: {da_k} vs {}", p.name, rates.alpha_k_dot);
            assert!((da_k[1] - da_i[1] - (rates.alpha_k_dot[1] - rates.alpha_i_dot[1])).abs() < tol);
        } else {
            assert!((da_i - rates.alpha_i_dot).norm() < tol, "{}: {da_i} vs {}", p.name, rates.alpha_i_dot);
            assert!((da_k - rates.alpha_k_dot).norm() < tol, "{}: {da_k} vs {}", p.name, rates.alpha_k_dot);
        }
        assert!((dpsi - rates.psi_dot).abs() < tol, "{}: psi_dot {dpsi} vs {}", p.name, rates.psi_dot);
    }
}

/// The paper's form (14) with the erratum's inverse, written out independently of the
/// library's elimination.
#[test]
fn rolling_rates_are_equation_14_with_the_inverse() {
    for p in pairs().into_iter().filter(|p| !p.line_contact) {
        let gi = p.si.geometry(&p.c0.alpha_i).unwrap();
        let gk = p.sk.geometry(&p.c0.alpha_k).unwrap();
        let psi = p.c0.psi;
        let (s, c) = psi.sin_cos();
        let R = Mat2::new(c, -s, -s, -c);
        let Kt = R * gi.K * R;
        let S = relative_curvature(&gi, &gk, psi);
        assert!((S - (gk.K + Kt)).norm() < 1e-14);
        let P = Mat2::new(0.0, -1.0, 1.0, 0.0);
        let w = Vec2::new(0.3, -0.7);
        let Sinv = (gk.K + Kt).try_inverse().unwrap();
        let ak = gk.M.try_inverse().unwrap() * Sinv * P * w;
        let ai = gi.M.try_inverse().unwrap() * R * Sinv * P * w;
        let psid = (gk.T * gk.M * ak)[0] + (gi.T * gi.M * ai)[0];
        let r = rolling_rates(&*p.si, &*p.sk, &p.c0, &w).unwrap();
        assert!((r.alpha_k_dot - ak).norm() < 1e-12 && (r.alpha_i_dot - ai).norm() < 1e-12, "{}", p.name);
        assert!((r.psi_dot - psid).abs() < 1e-12);
        // and the general form reduces to it for pure rolling
        let g = contact_rates(&*p.si, &*p.sk, &p.c0, &Vec6::new(0.0, 0.0, 0.0, w[0], w[1], 0.0)).unwrap();
        assert_eq!(g, r);
    }
}

/// Integrate a rolling motion: the pose of k (body twist from the relative twist in the
/// current contact frame) together with Montana's equations for alpha, psi, by the CF4
/// Lie-group RK4; returns the final state after checking the contact along the way.
fn roll(p: &Pair, twist_c: &dyn Fn(f64) -> Vec6, t_end: f64, steps: usize) -> (Pose, Pose, ContactCoordinates, f64) {
    let g_pi = palm_pose_i();
    let g_pk0 = g_pi * contact_pose(&*p.si, &*p.sk, &p.c0).unwrap();
    let x0 = DVector::from_vec(vec![p.c0.alpha_i[0], p.c0.alpha_i[1], p.c0.alpha_k[0], p.c0.alpha_k[1], p.c0.psi]);
    let mut y = LieState { poses: vec![g_pk0], x: x0 };
    let coords_of = |x: &DVector<f64>| ContactCoordinates::new(Vec2::new(x[0], x[1]), Vec2::new(x[2], x[3]), x[4]);
    let h = t_end / steps as f64;
    let opts = NewtonOptions::default();
    let mut worst: f64 = 0.0;
    let start = g_pi.transform_point(&p.si.point(&p.c0.alpha_i).into()).coords;
    let start_k = p.sk.point(&p.c0.alpha_k);
    let mut travelled: f64 = 0.0;
    let mut min_curvature = f64::INFINITY;
    for step in 0..steps {
        let t = step as f64 * h;
        y = lie_rk4_step::<RollingError, _>(&y, t, h, |t, y| {
            let c = coords_of(&y.x);
            let vc = twist_c(t) * p.reach;
            let gk = p.sk.geometry(&c.alpha_k)?;
            let r = contact_rates(&*p.si, &*p.sk, &c, &vc)?;
            Ok(LieRate {
                twists: vec![adjoint(&gk.pose()) * vc],
                x_dot: DVector::from_vec(vec![
                    r.alpha_i_dot[0],
                    r.alpha_i_dot[1],
                    r.alpha_k_dot[0],
                    r.alpha_k_dot[1],
                    r.psi_dot,
                ]),
            })
        })
        .unwrap_or_else(|e| panic!("{}: {e}", p.name));
        if (step + 1) % (steps / 10) == 0 {
            let c = coords_of(&y.x);
            let g_pk = y.poses[0];
            let gc = contact_point(&g_pi, &*p.si, &g_pk, &*p.sk, &c.alpha_i, &c.alpha_k, &opts)
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
            let pi = g_pi.transform_point(&p.si.point(&c.alpha_i).into()).coords;
            let pk = g_pk.transform_point(&p.sk.point(&c.alpha_k).into()).coords;
            let e = (pi - gc.point_i)
                .norm()
                .max((pk - gc.point_i).norm())
                .max(gc.gap.abs())
                .max(wrap(c.psi - gc.coords.psi).abs());
            let e = if p.line_contact {
                e.max((c.alpha_i[0] - gc.coords.alpha_i[0]).abs())
            } else {
                e.max((c.alpha_i - gc.coords.alpha_i).norm()).max((c.alpha_k - gc.coords.alpha_k).norm())
            };
            worst = worst.max(e);
            travelled = travelled.max((pi - start).norm()).max((p.sk.point(&c.alpha_k) - start_k).norm());
            let S = relative_curvature(&gc.geometry_i, &gc.geometry_k, gc.coords.psi);
            min_curvature = min_curvature.min(S.symmetric_eigenvalues().min());
        }
    }
    // a test motion must keep a point contact regular (K_k + K~_i positive definite):
    // where it turns singular the surfaces osculate and Montana's rates blow up
    if !p.line_contact {
        assert!(min_curvature > 0.1, "{}: the test motion reaches a degenerate contact ({min_curvature})", p.name);
    }
    eprintln!(
        "{}: contact travelled {travelled:.3}, drift {worst:.1e}, min eig(K_k + K~_i) {min_curvature:.3}",
        p.name
    );
    assert!(worst < 1e-8, "{}: contact drift {worst:e}", p.name);
    assert!(travelled > 0.05 * p.reach, "{}: the contact point hardly moved ({travelled})", p.name);
    (g_pi, y.poses[0], coords_of(&y.x), worst)
}

/// The key test: pure rolling (v = 0, w_z = 0) keeps Montana's coordinates on the
/// geometric contact point for every pair, over a finite motion.
#[test]
fn pure_rolling_tracks_the_geometric_contact() {
    for p in pairs() {
        let tw: Box<dyn Fn(f64) -> Vec6> = if p.line_contact {
            Box::new(|t: f64| Vec6::new(0.0, 0.0, 0.0, 0.0, 0.9 * (1.0 + 0.5 * t), 0.0))
        } else {
            Box::new(|t: f64| Vec6::new(0.0, 0.0, 0.0, 0.5 * (2.0 * t).cos(), 0.4 + 0.3 * t, 0.0))
        };
        let (_, _, _, worst) = roll(&p, &*tw, 1.0, 400);
        assert!(worst < 1e-8);
    }
}

/// Montana's general equations with sliding and spin also keep the contact.
#[test]
fn rolling_with_sliding_and_spin_tracks_the_geometric_contact() {
    for p in pairs() {
        let tw: Box<dyn Fn(f64) -> Vec6> = if p.line_contact {
            Box::new(|t: f64| Vec6::new(0.3 * t, 0.2, 0.0, 0.0, 0.7, 0.0))
        } else {
            Box::new(|t: f64| Vec6::new(0.1 + 0.1 * t, -0.15, 0.0, 0.3, -0.2 * t, 0.3))
        };
        roll(&p, &*tw, 1.0, 400);
    }
}

/// A sphere of radius R rolling on a plane about its contact x axis at constant rate w:
/// the contact point moves R w t on the plane and w t along a meridian of the sphere, the
/// centre stays at height R, and psi stays constant.
#[test]
fn sphere_rolling_on_a_plane_closed_form() {
    let r = 0.35;
    let w = 1.3;
    let p = Pair {
        name: "sphere on plane, closed form",
        si: Box::new(Plane),
        sk: Box::new(Sphere::new(r, Side::Convex).unwrap()),
        c0: ContactCoordinates::new(Vec2::new(0.2, -0.1), Vec2::new(0.4, 0.0), 0.3),
        line_contact: false,
        reach: 1.0,
    };
    let t_end = 1.0;
    let (g_pi, g_pk, c, _) = roll(&p, &|_t| Vec6::new(0.0, 0.0, 0.0, w, 0.0, 0.0), t_end, 400);
    let angle = w * t_end;
    // on the plane: distance R * angle from the start
    assert!(((c.alpha_i - p.c0.alpha_i).norm() - r * angle).abs() < 1e-10);
    // on the sphere: along the meridian u = const, latitude = angle (y is north)
    assert!((c.alpha_k - Vec2::new(0.4, angle)).norm() < 1e-10, "{}", c.alpha_k);
    assert!((c.psi - p.c0.psi).abs() < 1e-10);
    // the centre is at height R above the plane and moved R * angle
    let centre0 = g_pi.inverse() * (g_pi * contact_pose(&*p.si, &*p.sk, &p.c0).unwrap());
    let centre1 = g_pi.inverse() * g_pk;
    assert!((centre1.translation.vector.z - r).abs() < 1e-10);
    assert!(((centre1.translation.vector - centre0.translation.vector).norm() - r * angle).abs() < 1e-10);
    // and the sphere turned by the angle about a horizontal axis
    let turned = centre0.rotation.angle_to(&centre1.rotation);
    assert!((turned - angle).abs() < 1e-10);
}

/// Two cylinders with parallel axes rolling without slip: equal arc lengths on both, the
/// contact stays on the same generatrix (no axial drift), and nothing is left unresolved.
#[test]
fn cylinder_on_cylinder_rolls_without_slip() {
    let (ri, rk) = (1.0, 0.4);
    let p = Pair {
        name: "cylinders, closed form",
        si: Box::new(Cylinder::new(ri, Side::Convex).unwrap()),
        sk: Box::new(Cylinder::new(rk, Side::Convex).unwrap()),
        c0: ContactCoordinates::new(Vec2::new(0.3, 0.2), Vec2::new(-0.5, 0.1), PI),
        line_contact: true,
        reach: 1.0,
    };
    let w = 0.8;
    let (g_pi, g_pk, c, _) = roll(&p, &|_t| Vec6::new(0.0, 0.0, 0.0, 0.0, w, 0.0), 1.0, 400);
    let du_i = c.alpha_i[0] - p.c0.alpha_i[0];
    let du_k = c.alpha_k[0] - p.c0.alpha_k[0];
    assert!((ri * du_i.abs() - rk * du_k.abs()).abs() < 1e-10, "{du_i} {du_k}");
    // rolling (k over i) turns k by (1/ri + 1/rk) * arc = w t relative to i
    assert!(((ri * du_i).abs() * (1.0 / ri + 1.0 / rk) - w).abs() < 1e-10);
    assert!((c.alpha_i[1] - p.c0.alpha_i[1]).abs() < 1e-12 && (c.alpha_k[1] - p.c0.alpha_k[1]).abs() < 1e-12);
    // the axis of k stays at distance ri + rk from the axis of i
    let g_ik = g_pi.inverse() * g_pk;
    let axis_k = g_ik.translation.vector;
    assert!(((axis_k.x * axis_k.x + axis_k.y * axis_k.y).sqrt() - (ri + rk)).abs() < 1e-10);
    let coords = ContactCoordinates::new(c.alpha_i, c.alpha_k, c.psi);
    // a tilt (rotation about the circumferential tangent x) breaks the line contact
    let r = rolling_rates(&*p.si, &*p.sk, &coords, &Vec2::new(0.5, 0.0)).unwrap();
    assert!((r.unresolved - 0.5).abs() < 1e-12);
}

/// The lie_rk4 integration of the rolling motion is fourth order.
#[test]
fn rolling_integration_converges_at_fourth_order() {
    let p = &pairs()[3];
    let tw = |t: f64| Vec6::new(0.0, 0.0, 0.0, 0.5 * (2.0 * t).cos(), 0.4 + 0.3 * t, 0.0);
    let run = |steps: usize| {
        let g_pi = palm_pose_i();
        let g0 = g_pi * contact_pose(&*p.si, &*p.sk, &p.c0).unwrap();
        let x0 = DVector::from_vec(vec![p.c0.alpha_i[0], p.c0.alpha_i[1], p.c0.alpha_k[0], p.c0.alpha_k[1], p.c0.psi]);
        let mut y = LieState { poses: vec![g0], x: x0 };
        let h = 1.0 / steps as f64;
        for s in 0..steps {
            y = lie_rk4_step::<RollingError, _>(&y, s as f64 * h, h, |t, y| {
                let c = ContactCoordinates::new(Vec2::new(y.x[0], y.x[1]), Vec2::new(y.x[2], y.x[3]), y.x[4]);
                let gk = p.sk.geometry(&c.alpha_k)?;
                let r = contact_rates(&*p.si, &*p.sk, &c, &tw(t))?;
                Ok(LieRate {
                    twists: vec![adjoint(&gk.pose()) * tw(t)],
                    x_dot: DVector::from_vec(vec![
                        r.alpha_i_dot[0],
                        r.alpha_i_dot[1],
                        r.alpha_k_dot[0],
                        r.alpha_k_dot[1],
                        r.psi_dot,
                    ]),
                })
            })
            .unwrap();
        }
        y
    };
    let reference = run(640);
    let err = |y: &LieState| {
        (y.poses[0].translation.vector - reference.poses[0].translation.vector).norm() + (&y.x - &reference.x).norm()
    };
    let (e1, e2) = (err(&run(20)), err(&run(40)));
    let ratio = e1 / e2;
    assert!(ratio > 12.0 && ratio < 20.0, "error ratio {ratio} ({e1:e}, {e2:e})");
    // the integrator's own errors convert into the caller's error type
    assert!(matches!(RollingError::from(DynamicsError::Step { h: 0.0 }), RollingError::Dynamics(_)));
}

/// The exact rotation-to-pose conversion handles rotations by pi (the contact frame of
/// `psi = pi`), which an iterative polar decomposition started at the identity does not.
/// Two parallel cylinders, tilted by a small `d psi`: the relative curvature keeps an
/// eigenvalue of order `kappa d psi^2` whose eigenvector leans by `d psi / 2` towards the
/// rolling, and resolving it (plain `contact_rates`) sends the contact point along the axes
/// at a rate of order `1 / (kappa d psi)` (m per rad of rolling: 0.5 m at 0.01 rad here). A line contact holds
/// the axial coordinate and follows the rolling exactly as the untilted pair does.
#[test]
fn line_contact_rates_hold_the_point_on_the_line_under_a_small_tilt() {
    use handforce_problems::mechanics::rolling::line_contact_rates;
    let si = Cylinder::new(0.005, Side::Convex).unwrap();
    let sk = Cylinder::new(0.005, Side::Convex).unwrap();
    let roll = Vec6::new(0.0, 0.0, 0.0, 0.0, -1.0, 0.0);
    let straight = ContactCoordinates::new(Vec2::new(0.0, 0.0), Vec2::new(0.0, 0.0), PI);
    let exact = line_contact_rates(&si, &sk, &straight, &roll).unwrap();
    // rolling about the axis moves both contact points round the circumference only
    assert!(exact.alpha_i_dot[1].abs() < 1e-12 && exact.alpha_k_dot[1].abs() < 1e-12);
    assert!(exact.alpha_k_dot[0].abs() > 0.1);
    for tilt in [1e-2, 1e-3, 1e-4] {
        let c = ContactCoordinates::new(Vec2::new(0.0, 0.0), Vec2::new(0.0, 0.0), PI + tilt);
        let plain = contact_rates(&si, &sk, &c, &roll).unwrap();
        let line = line_contact_rates(&si, &sk, &c, &roll).unwrap();
        // plain Montana resolves the near-null direction: the axial rate explodes as tilt -> 0
        assert!(plain.alpha_k_dot[1].abs() > 0.25 / (200.0 * tilt), "tilt {tilt}: {plain:?}");
        // the line contact keeps the point on the line and rolls as the untilted pair does
        // (what is left is the lean of the eigenvector, tilt / 800 here: 4e4 times smaller)
        assert!(line.alpha_k_dot[1].abs() < 1e-2 * tilt, "tilt {tilt}: {line:?}");
        assert!((line.alpha_k_dot[0] - exact.alpha_k_dot[0]).abs() < 1e-2 * exact.alpha_k_dot[0].abs());
        assert!(line.unresolved.is_finite());
    }
}
