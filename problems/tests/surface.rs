//! Surfaces: Gauss frames, M, K, T against finite differences and closed-form curvatures,
//! and exact poses from rotation matrices.
#![allow(non_snake_case)]

use std::f64::consts::PI;

use handforce_problems::mechanics::geometry::{exp_twist, Mat3, Pose, Vec3, Vec6};
use handforce_problems::mechanics::surface::{
    AnySurface, Cylinder, Hyperboloid, Mat2, Placed, Plane, QuadricPatch, Side, Sphere, Surface, Vec2,
};

// ---------------------------------------------------------------------------------------
// surfaces
// ---------------------------------------------------------------------------------------

fn fd_tangents(s: &dyn Surface, a: &Vec2, h: f64) -> (Vec3, Vec3) {
    let du = Vec2::new(h, 0.0);
    let dv = Vec2::new(0.0, h);
    let tu = (s.point(&(a + du)) - s.point(&(a - du))) / (2.0 * h);
    let tv = (s.point(&(a + dv)) - s.point(&(a - dv))) / (2.0 * h);
    (tu, tv)
}

/// Frame `[x y z]` from finite differences of the point only.
fn fd_frame(s: &dyn Surface, a: &Vec2) -> Mat3 {
    let (tu, tv) = fd_tangents(s, a, 1e-5);
    let z = tu.cross(&tv).normalize();
    let x = tu.normalize();
    Mat3::from_columns(&[x, z.cross(&x), z])
}

struct FdForms {
    frame: Mat3,
    M: Mat2,
    K: Mat2,
    T: [f64; 2],
}

fn fd_forms(s: &dyn Surface, a: &Vec2) -> FdForms {
    let frame = fd_frame(s, a);
    let (tu, tv) = fd_tangents(s, a, 1e-5);
    let x = frame.column(0).into_owned();
    let y = frame.column(1).into_owned();
    let M = Mat2::new(x.dot(&tu), x.dot(&tv), y.dot(&tu), y.dot(&tv));
    let h = 1e-4;
    let mut dz = [Vec3::zeros(); 2];
    let mut dx = [Vec3::zeros(); 2];
    for (j, d) in [Vec2::new(h, 0.0), Vec2::new(0.0, h)].iter().enumerate() {
        let fp = fd_frame(s, &(a + d));
        let fm = fd_frame(s, &(a - d));
        dz[j] = (fp.column(2) - fm.column(2)) / (2.0 * h);
        dx[j] = (fp.column(0) - fm.column(0)) / (2.0 * h);
    }
    let Minv = M.try_inverse().unwrap();
    let KM = Mat2::new(x.dot(&dz[0]), x.dot(&dz[1]), y.dot(&dz[0]), y.dot(&dz[1]));
    let K = KM * Minv;
    let TM = nalgebra::RowVector2::new(y.dot(&dx[0]), y.dot(&dx[1]));
    let T = TM * Minv;
    FdForms { frame, M, K, T: [T[0], T[1]] }
}

/// Check frame, M, K, T of `s` at `a` against finite differences; returns the geometry.
fn check_forms(label: &str, s: &dyn Surface, a: &Vec2) -> handforce_problems::mechanics::surface::SurfaceGeometry {
    let g = s.geometry(a).unwrap_or_else(|e| panic!("{label}: {e}"));
    let fd = fd_forms(s, a);
    let scale_k = 1.0 + g.K.norm();
    assert!((g.point - s.point(a)).norm() < 1e-15);
    assert!((g.frame - fd.frame).norm() < 1e-8, "{label} frame at {a:?}\n{}\n{}", g.frame, fd.frame);
    assert!((g.frame.transpose() * g.frame - Mat3::identity()).norm() < 1e-13, "{label}: frame not orthonormal");
    assert!((g.frame.determinant() - 1.0).abs() < 1e-13, "{label}: frame not right handed");
    assert!((g.M - fd.M).norm() < 1e-8 * (1.0 + g.M.norm()), "{label} M at {a:?}: {} vs {}", g.M, fd.M);
    assert!((g.K - fd.K).norm() < 2e-6 * scale_k, "{label} K at {a:?}: {} vs {}", g.K, fd.K);
    // the finite-difference curvature form is symmetric: the theory, not the code's symmetrisation
    assert!((fd.K[(0, 1)] - fd.K[(1, 0)]).abs() < 2e-6 * scale_k, "{label}: K not symmetric {}", fd.K);
    let dT = ((g.T[0] - fd.T[0]).powi(2) + (g.T[1] - fd.T[1]).powi(2)).sqrt();
    assert!(dT < 2e-6 * (1.0 + g.T.norm() + scale_k), "{label} T at {a:?}: {} vs {:?}", g.T, fd.T);
    g
}

fn placement() -> Pose {
    exp_twist(&Vec6::new(0.3, -0.2, 0.5, 0.4, 0.9, -0.6), 1.0)
}

#[test]
fn sphere_forms_and_curvatures() {
    for &r in &[0.7, 2.5] {
        for side in [Side::Convex, Side::Concave] {
            let s = Sphere::new(r, side).unwrap();
            for a in [Vec2::new(0.0, 0.0), Vec2::new(0.7, -0.4), Vec2::new(-2.0, 1.1)] {
                let g = check_forms("sphere", &s, &a);
                let sg = side.sign();
                assert!((g.gaussian_curvature() - 1.0 / (r * r)).abs() < 1e-12);
                assert!((g.mean_curvature() - sg / r).abs() < 1e-12);
                // outward normal: away from the centre for a ball, towards it for a socket
                assert!((g.z() - g.point * (sg / r)).norm() < 1e-12);
                // M = diag(R cos v, R), T = (tan v / R, 0)
                assert!((g.M - Mat2::new(r * a[1].cos(), 0.0, 0.0, r)).norm() < 1e-12);
                assert!((g.T[0] - a[1].tan() / r).abs() < 1e-12 && g.T[1].abs() < 1e-12);
            }
        }
    }
}

#[test]
fn cylinder_forms_and_curvatures() {
    for side in [Side::Convex, Side::Concave] {
        let s = Cylinder::new(0.4, side).unwrap();
        for a in [Vec2::new(0.0, 0.0), Vec2::new(1.3, -0.4), Vec2::new(-2.0, 3.0)] {
            let g = check_forms("cylinder", &s, &a);
            assert!(g.gaussian_curvature().abs() < 1e-12);
            assert!((g.mean_curvature() - side.sign() / 0.8).abs() < 1e-12);
            let radial = Vec3::new(g.point.x, g.point.y, 0.0) / 0.4;
            assert!((g.z() - radial * side.sign()).norm() < 1e-12);
            // y is the axial direction
            assert!((g.y().cross(&Vec3::z())).norm() < 1e-12);
        }
        // placed with its axis along the body's x axis and offset
        let p = Placed::new(placement(), s);
        for a in [Vec2::new(0.2, 0.1), Vec2::new(-1.0, 0.5)] {
            check_forms("placed cylinder", &p, &a);
        }
    }
}

/// Closed forms for the circular hyperboloid of one sheet (a surface of revolution with
/// profile rho(z) = a sqrt(1 + z^2/b^2)).
fn hyperboloid_closed_form(a: f64, b: f64, p: &Vec3) -> (f64, f64) {
    let rho2 = p.x * p.x + p.y * p.y;
    let z = p.z;
    let gauss = -1.0 / (a.powi(4) * b * b * (rho2 / a.powi(4) + z * z / b.powi(4)).powi(2));
    let rho = rho2.sqrt();
    let r1 = a * a * z / (b * b * rho); // rho'(z)
    let r2 = a * a / (b * b * rho) - a * a * z * r1 / (b * b * rho2); // rho''(z)
    let k_parallel = 1.0 / (rho * (1.0 + r1 * r1).sqrt());
    let k_meridian = -r2 / (1.0 + r1 * r1).powf(1.5);
    (gauss, 0.5 * (k_parallel + k_meridian))
}

#[test]
fn hyperboloid_forms_and_curvatures() {
    let (a, b) = (0.9, 1.7);
    for side in [Side::Convex, Side::Concave] {
        let s = Hyperboloid::new(a, b, side).unwrap();
        for al in [Vec2::new(0.0, 0.0), Vec2::new(0.8, 0.5), Vec2::new(-2.5, -0.9)] {
            let g = check_forms("hyperboloid", &s, &al);
            let (gauss, mean) = hyperboloid_closed_form(a, b, &g.point);
            assert!(gauss < 0.0, "a saddle has negative Gaussian curvature");
            assert!((g.gaussian_curvature() - gauss).abs() < 1e-12, "{} vs {gauss}", g.gaussian_curvature());
            assert!((g.mean_curvature() - side.sign() * mean).abs() < 1e-12);
            // orthogonal coordinates: diagonal M and K (lines of curvature)
            assert!(g.M[(0, 1)].abs() < 1e-12 && g.K[(0, 1)].abs() < 1e-12);
            let radial = Vec3::new(g.point.x, g.point.y, 0.0);
            assert!(g.z().dot(&radial) * side.sign() > 0.0);
        }
        let waist = s.geometry(&Vec2::zeros()).unwrap();
        let sg = side.sign();
        assert!((waist.K - Mat2::new(sg / a, 0.0, 0.0, -sg * a / (b * b))).norm() < 1e-12);
    }
}

#[test]
fn quadric_patch_forms_and_curvatures_non_orthogonal() {
    for (kx, ky) in [(2.0, -1.0), (-0.5, 3.0), (1.5, 0.7)] {
        let s = QuadricPatch::new(kx, ky).unwrap();
        for a in [Vec2::new(0.0, 0.0), Vec2::new(0.3, -0.2), Vec2::new(-0.6, 0.45)] {
            let g = check_forms("quadric", &s, &a);
            let (u, v) = (a[0], a[1]);
            let w = 1.0 + kx * kx * u * u + ky * ky * v * v;
            assert!((g.gaussian_curvature() - kx * ky / (w * w)).abs() < 1e-12);
            // mean curvature of the Monge patch h = -(kx u^2 + ky v^2)/2 (outward normal up)
            let (hu, hv) = (-kx * u, -ky * v);
            let (huu, hvv) = (-kx, -ky);
            let mean = -((1.0 + hv * hv) * huu + (1.0 + hu * hu) * hvv) / (2.0 * w.powf(1.5));
            assert!((g.mean_curvature() - mean).abs() < 1e-12);
            if kx * ky < 0.0 {
                assert!(g.gaussian_curvature() < 0.0);
            }
        }
        // away from the axes the coordinates are not orthogonal: M is not diagonal
        let g = s.geometry(&Vec2::new(0.3, -0.2)).unwrap();
        assert!(g.M[(0, 1)].abs() > 1e-3);
        let apex = s.geometry(&Vec2::zeros()).unwrap();
        assert!((apex.K - Mat2::new(kx, 0.0, 0.0, ky)).norm() < 1e-14);
    }
}

#[test]
fn plane_and_placed_and_any_surfaces() {
    let g = check_forms("plane", &Plane, &Vec2::new(0.3, 2.0));
    assert!(g.K.norm() == 0.0 && g.T.norm() == 0.0 && (g.M - Mat2::identity()).norm() == 0.0);
    let any: Vec<AnySurface> = vec![
        AnySurface::Sphere(Sphere::new(1.2, Side::Concave).unwrap()),
        AnySurface::Hyperboloid(Hyperboloid::new(0.5, 0.8, Side::Convex).unwrap()),
        AnySurface::Quadric(QuadricPatch::new(1.0, -2.0).unwrap()),
    ];
    for s in any {
        let placed = Placed::new(placement(), s.clone());
        let a = Vec2::new(0.2, -0.3);
        let gp = check_forms("placed any", &placed, &a);
        let g0 = s.geometry(&a).unwrap();
        // placing a surface changes neither M nor K nor T
        assert!((gp.M - g0.M).norm() < 1e-13 && (gp.K - g0.K).norm() < 1e-13 && (gp.T - g0.T).norm() < 1e-13);
        let boxed: Box<dyn Surface> = Box::new(placed);
        assert!((boxed.geometry(&a).unwrap().frame - gp.frame).norm() == 0.0);
    }
}

// ---------------------------------------------------------------------------------------
// eq. (15): the relative twist
// ---------------------------------------------------------------------------------------

#[test]
fn pose_from_rotation_is_exact_for_half_turns() {
    use handforce_problems::mechanics::geometry::pose as pose_from_rotation;
    use handforce_problems::mechanics::rolling::contact_frame_rotation;
    for psi in [PI, PI - 1e-3, 0.0, 2.0] {
        let r = contact_frame_rotation(psi);
        let g = pose_from_rotation(&r, &Vec3::new(1.0, 2.0, 3.0));
        let back = g.rotation.to_rotation_matrix().into_inner();
        assert!((back - r).norm() < 1e-14, "psi {psi}: {back}");
    }
}
