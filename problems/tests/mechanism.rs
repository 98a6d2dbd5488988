//! Identities of the mechanism model and the force distribution (docs/model.md, section 5),
//! on `sphere3`, `finger` and random mechanisms. (About 680 lines: the identities, the
//! error cases and the random-mechanism property tests share the builders at the top.)

#![allow(non_snake_case)]

use handforce_problems::mechanics::connection::{Connection, ConnectionKind, ConnectionLimits, ContactFrames};
use handforce_problems::mechanics::distribution::{
    internal_basis_closed_form, internal_basis_null_space, null_space, weighted_right_inverse, Distribution,
};
use handforce_problems::mechanics::geometry::{displace_body, frame_from_normal, Mat3, Pose, Vec3, Vec6};
use handforce_problems::mechanics::mechanism::{Body, Mechanism};
use handforce_problems::mechanics::tendon::{RoutePoint, Tendon, TendonBounds};
use handforce_problems::problem::{numerical_rank, RANK_TOLERANCE};
use handforce_problems::sets::{finger, sphere3};
use handforce_problems::ProblemError;
use nalgebra::{DMatrix, DVector, Point3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LIM: ConnectionLimits =
    ConnectionLimits { mu: 0.5, torsion_mu: Some(0.01), f_min: 0.1, f_max: 50.0, weights: [1.0, 1.0, 1.0] };
const TB: TendonBounds = TendonBounds { t_min: 0.1, t_max: 50.0, weights: [1.0, 1.0] };

// ---------------------------------------------------------------- the identities

/// Singular values of `a` (independent of the library's rank helpers: nalgebra's SVD).
fn singular_values(a: &DMatrix<f64>) -> Vec<f64> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return vec![];
    }
    let sv = if a.nrows() >= a.ncols() { a.clone().svd(false, false) } else { a.transpose().svd(false, false) };
    sv.singular_values.iter().cloned().collect()
}

fn rank_of(a: &DMatrix<f64>) -> usize {
    let s = singular_values(a);
    let smax = s.iter().cloned().fold(0.0, f64::max);
    s.iter().filter(|&&x| x > RANK_TOLERANCE * smax).count()
}

/// Every identity of docs/model.md, section 5 that concerns the mechanism and the distribution.
///
/// `tol_e` bounds `||Gbar E||` and the distance of the two E projectors. The rank tolerance
/// (1e-9 relative) admits directions of E whose singular value is barely above it, whose
/// errors are then up to ~1e-16 / 1e-9 (seen: 2e-6 in one random mechanism in 13000):
/// random mechanisms get a looser `tol_e` than the built-in sets; a wrong basis would be off
/// by O(1) either way.
fn check_identities(m: &Mechanism, rng: &mut ChaCha8Rng, tol_e: f64) {
    let n6 = 6 * m.num_bodies();
    let asm = m.assemble().expect("full-rank mechanism");
    let d = &asm.distribution;
    let gbar = d.grasp_matrix();
    let kbar = d.stiffness();
    let gamma_bar = d.gamma_bar();
    let nf = gbar.ncols();
    assert_eq!(gbar.shape(), (n6, m.num_forces()));

    // Gbar f_p = F^B for random wrenches
    for _ in 0..3 {
        let w = DVector::from_fn(n6, |_, _| rng.random_range(-1.0..1.0));
        let fp = d.particular(&w).unwrap();
        let res = (gbar * &fp - &w).norm();
        assert!(res < 1e-9 * (1.0 + w.norm()), "Gbar f_p != F^B: residual {res:e}");

        // f_p minimises fbar^T Kbar^-1 fbar on {Gbar fbar = F^B}: compare with f_p + N z,
        // N = I - Gbar^T (Gbar Gbar^T)^-1 Gbar computed independently (unweighted)
        let ggt = (gbar * gbar.transpose()).cholesky().unwrap();
        let nproj = DMatrix::identity(nf, nf) - gbar.transpose() * ggt.solve(gbar);
        let energy = |f: &DVector<f64>| f.iter().zip(kbar.iter()).map(|(x, k)| x * x / k).sum::<f64>();
        let e0 = energy(&fp);
        for _ in 0..5 {
            let z = DVector::from_fn(nf, |_, _| rng.random_range(-1.0..1.0)) * fp.norm().max(1.0);
            let other = &fp + &nproj * z;
            assert!((gbar * &other - &w).norm() < 1e-8 * (1.0 + w.norm()));
            let e1 = energy(&other);
            assert!(e1 >= e0 - 1e-8 * e1.max(e0) - 1e-14, "a cheaper solution exists: {e1:e} < {e0:e}");
        }
        // stationarity: Kbar^-1 f_p lies in R(Gbar^T), i.e. N Kbar^-1 f_p = 0
        let kinv_fp = DVector::from_iterator(nf, fp.iter().zip(kbar.iter()).map(|(x, k)| x / k));
        assert!((&nproj * &kinv_fp).norm() < 1e-8 * (1.0 + kinv_fp.norm()));
    }

    // E: Gbar E = 0, orthonormal, full column rank, e = rank [Gbar^T Gammabar^T] - 6n
    let E = d.internal_basis();
    let e = E.ncols();
    if e > 0 {
        assert!((gbar * E).norm() < tol_e * (1.0 + gbar.norm()), "Gbar E != 0: {:e}", (gbar * E).norm());
        assert!((E.transpose() * E - DMatrix::identity(e, e)).norm() < 1e-10);
        assert_eq!(numerical_rank(E).unwrap(), e);
    }
    let mut stacked = DMatrix::zeros(nf, n6 + gamma_bar.nrows());
    stacked.view_mut((0, 0), (nf, n6)).copy_from(&gbar.transpose());
    stacked.view_mut((0, n6), (nf, gamma_bar.nrows())).copy_from(&gamma_bar.transpose());
    assert_eq!(e, rank_of(&stacked) - n6, "rank E");

    // both routes to E span the same space (compare the orthogonal projectors)
    let Ea = internal_basis_null_space(gbar, kbar, gamma_bar).unwrap();
    assert_eq!(Ea.ncols(), e, "route (a) rank");
    let pa = &Ea * Ea.transpose();
    let pb = E * E.transpose();
    assert!((&pa - &pb).norm() < tol_e, "the two E routes differ: {:e}", (pa - pb).norm());

    check_connection_columns(m);
    check_tendon_columns(m);
    check_relative_displacement(m, rng);

    // the problem built from the assembly carries the same data
    let w = DVector::from_fn(n6, |_, _| rng.random_range(-1.0..1.0));
    let p = asm.problem("test", &w, &sphere3::SETTINGS).unwrap();
    assert_eq!(p.len(), nf);
    assert_eq!(p.dim(), e);
    assert_eq!(p.contacts().len(), m.connections().len());
    assert_eq!(p.tendons().len(), m.num_tendons());
    for (c, lim) in p.contacts().iter().enumerate() {
        let o = m.connection_offset(c);
        assert_eq!(lim.force, vec![o, o + 1, o + 2]);
        assert_eq!(lim.normal, o + 2);
        assert_eq!(lim.moment.len(), m.connections()[c].kind.friction_moments().len());
    }
    for (j, t) in p.tendons().iter().enumerate() {
        assert_eq!(t.index, m.num_connection_components() + j);
    }
    let prov = &p.data().provenance;
    assert_eq!(prov.grasp_matrix.as_ref(), Some(gbar));
    assert_eq!(prov.wrench.as_ref(), Some(&w));
}

/// G columns against the wrench of a unit contact force computed by hand: the unit
/// component in C, rotated to P, moment `p x f` about the origin of P, then moved to the
/// barycenter and rotated into B_i (and the opposite on the other body).
fn check_connection_columns(m: &Mechanism) {
    let poses = m.poses();
    let g = m.connection_matrix();
    for (c, conn) in m.connections().iter().enumerate() {
        let gc = poses[conn.other] * conn.frames.on_other;
        let rc = gc.rotation;
        let pc = gc.translation.vector;
        for (j, &row) in conn.kind.selected_rows().iter().enumerate() {
            let mut fc = Vec3::zeros();
            let mut mc = Vec3::zeros();
            if row < 3 {
                fc[row] = 1.0;
            } else {
                mc[row - 3] = 1.0;
            }
            let fp = rc * fc;
            let mp = pc.cross(&fp) + rc * mc;
            let col = g.column(m.connection_offset(c) + j);
            for i in 1..=m.num_bodies() {
                let gi = poses[i];
                let sign = if i == conn.body {
                    1.0
                } else if i == conn.other {
                    -1.0
                } else {
                    0.0
                };
                let fb = gi.rotation.inverse() * fp * sign;
                let mb = gi.rotation.inverse() * (mp - gi.translation.vector.cross(&fp)) * sign;
                for a in 0..3 {
                    assert!((col[6 * (i - 1) + a] - fb[a]).abs() < 1e-12, "G force row");
                    assert!((col[6 * (i - 1) + 3 + a] - mb[a]).abs() < 1e-12, "G moment row");
                }
            }
        }
    }
}

/// T columns: (a) against a central finite difference of the tendon length under body-twist
/// displacements (T = -dL/dx), (b) against the wrench computed directly in body coordinates.
fn check_tendon_columns(m: &Mechanism) {
    let t = m.tendon_matrix();
    let h = 1e-6;
    for (j, tendon) in m.tendons().iter().enumerate() {
        for i in 1..=m.num_bodies() {
            for a in 0..6 {
                let mut xi = Vec6::zeros();
                xi[a] = 1.0;
                let mut plus = m.poses().to_vec();
                let mut minus = m.poses().to_vec();
                plus[i] = displace_body(&plus[i], &xi, h);
                minus[i] = displace_body(&minus[i], &xi, -h);
                let dl = (tendon.length(&plus) - tendon.length(&minus)) / (2.0 * h);
                let tij = t[(6 * (i - 1) + a, j)];
                assert!((tij + dl).abs() < 1e-6 * (1.0 + dl.abs()), "T vs -dL/dx: {tij} vs {}", -dl);
            }
            // direct: in B_i, f = R^T sum of unit vectors, m = p_local x f
            let pw = tendon.world_points(m.poses());
            let rot = m.poses()[i].rotation;
            let mut w = Vec6::zeros();
            for (k, rp) in tendon.route.iter().enumerate() {
                if rp.body != i {
                    continue;
                }
                let mut u = Vec3::zeros();
                if k > 0 {
                    u += (pw[k - 1] - pw[k]).normalize();
                }
                if k + 1 < pw.len() {
                    u += (pw[k + 1] - pw[k]).normalize();
                }
                let fb = rot.inverse() * u;
                let mb = rp.point.cross(&fb);
                w += Vec6::new(fb.x, fb.y, fb.z, mb.x, mb.y, mb.z);
            }
            for a in 0..6 {
                assert!((t[(6 * (i - 1) + a, j)] - w[a]).abs() < 1e-12, "T^B_ij direct");
            }
        }
    }
}

/// Eq. (8) against a finite difference of the relative pose of the two contact frames (each
/// carried by its body), and `dC = -G^T dx`.
fn check_relative_displacement(m: &Mechanism, rng: &mut ChaCha8Rng) {
    let g = m.connection_matrix();
    let n = m.num_bodies();
    let dx: Vec<Vec6> = (0..=n).map(|_| Vec6::from_fn(|_, _| rng.random_range(-1.0..1.0))).collect();
    let dx_all = DVector::from_iterator(6 * n, (1..=n).flat_map(|i| dx[i].iter().cloned().collect::<Vec<_>>()));
    let gtdx = g.transpose() * dx_all;
    let h = 1e-6;
    for (c, conn) in m.connections().iter().enumerate() {
        let zero = Vec6::zeros();
        let dk = if conn.other == 0 { &zero } else { &dx[conn.other] };
        let dc = conn.relative_displacement(m.poses(), &dx[conn.body], dk);
        for j in 0..dc.len() {
            assert!((dc[j] + gtdx[m.connection_offset(c) + j]).abs() < 1e-10, "dC != -G^T dx");
        }
        // the frame C_{k,i} at the current configuration, carried once by i and once by k
        let gpc = conn.force_frame(m.poses());
        let c_in_i = m.poses()[conn.body].inverse() * gpc;
        let rel = |s: f64| {
            let gi = displace_body(&m.poses()[conn.body], &dx[conn.body], s) * c_in_i;
            let gk = if conn.other == 0 {
                gpc
            } else {
                displace_body(&m.poses()[conn.other], &dx[conn.other], s) * conn.frames.on_other
            };
            let r = gi.inverse() * gk;
            let v = r.translation.vector;
            let w = r.rotation.scaled_axis();
            Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z)
        };
        let fd = (rel(h) - rel(-h)) / (2.0 * h);
        for (j, &row) in conn.kind.selected_rows().iter().enumerate() {
            assert!((dc[j] - fd[row]).abs() < 1e-6 * (1.0 + fd[row].abs()), "eq. (8) vs finite difference");
        }
    }
}

// ---------------------------------------------------------------- the two sets

#[test]
fn sphere3_identities() {
    let m = sphere3::mechanism(&sphere3::sphere_pose()).unwrap();
    assert_eq!((m.num_bodies(), m.num_forces(), m.num_motors()), (1, 12, 12));
    check_identities(&m, &mut ChaCha8Rng::seed_from_u64(1), 1e-9);
    assert_eq!(m.assemble().unwrap().distribution.dim(), 6);
}

#[test]
fn finger_identities() {
    let m = finger::mechanism().unwrap();
    assert_eq!((m.num_bodies(), m.num_connection_components(), m.num_tendons()), (3, 17, 8));
    assert_eq!(m.gamma(), DMatrix::identity(8, 8));
    check_identities(&m, &mut ChaCha8Rng::seed_from_u64(2), 1e-9);
    let asm = m.assemble().unwrap();
    assert_eq!(numerical_rank(asm.distribution.grasp_matrix()).unwrap(), 18);
    assert_eq!(asm.distribution.dim(), 7, "e = 25 - 18");
}

/// `align_basis` undoes any turn of E within its span: E turned by a random orthogonal Q
/// (sign flips included) and aligned to the original E is that E again; the span and f_p
/// stay; a basis of another shape is left alone.
#[test]
fn aligned_basis_is_the_nearest_in_its_span() {
    let asm = finger::mechanism().unwrap().assemble().unwrap();
    let e0 = asm.distribution.internal_basis().clone();
    let e = e0.ncols();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let q = DMatrix::from_fn(e, e, |_, _| rng.random_range(-1.0..1.0)).qr().q();
    let mut flipped = q.clone();
    flipped.column_mut(0).neg_mut();
    for turn in [q, flipped] {
        let mut d = asm.distribution.clone();
        let turned = &e0 * &turn;
        // a distribution whose E is `turned`: align the original to `turned`, then back
        assert!(d.align_basis(&turned).unwrap());
        assert!((d.internal_basis() - &turned).norm() < 1e-12, "aligned to the turned basis");
        assert!(d.align_basis(&e0).unwrap());
        assert!((d.internal_basis() - &e0).norm() < 1e-12, "and back");
        let wrench = DVector::from_fn(d.grasp_matrix().nrows(), |i, _| (i as f64 * 0.7).sin());
        assert_eq!(d.particular(&wrench).unwrap(), asm.distribution.particular(&wrench).unwrap());
    }
    // near a basis, E^T E_prev of the aligned E is symmetric positive definite
    let nearby = &e0 + DMatrix::from_fn(e0.nrows(), e, |_, _| rng.random_range(-1e-3..1e-3));
    let mut d = asm.distribution.clone();
    d.align_basis(&nearby).unwrap();
    let m = d.internal_basis().transpose() * &nearby;
    assert!((&m - m.transpose()).norm() < 1e-12 * m.norm(), "symmetric");
    assert!(m.symmetric_eigenvalues().min() > 0.0, "positive definite");
    assert!((d.internal_basis() - &nearby).norm() <= (&e0 - &nearby).norm(), "no farther than before");
    let projector = |b: &DMatrix<f64>| b * b.transpose();
    assert!((projector(d.internal_basis()) - projector(&e0)).norm() < 1e-12, "the same span");
    // another shape: nothing to align to
    let mut d = asm.distribution.clone();
    assert!(!d.align_basis(&DMatrix::zeros(e0.nrows(), e - 1)).unwrap());
    assert_eq!(d.internal_basis(), &e0);
}

/// The reference instance `shared/data/reference-sphere3.json` (computed outside handforce):
/// its grasp matrix and f_p under the sphere's weight, at the identity pose.
fn box_body(pose: Pose) -> Body {
    Body::new("box", 1.0, Mat3::identity() * 1e-3, pose)
}

#[test]
fn a_body_resting_on_the_ground_is_compressed() {
    // four point contacts under a box: each carries a quarter of the weight as f_z > 0
    let pose = Pose::from_parts(
        Vector3::new(0.1, 0.2, 0.05).into(),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.7)),
    );
    let poses = [Pose::identity(), pose];
    let mut conns = Vec::new();
    for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let corner = pose * Point3::new(0.05 * a, 0.05 * b, -0.05);
        let g = frame_from_normal(&corner.coords, &Vec3::z(), &Vec3::x()).unwrap();
        let frames = ContactFrames::from_world(&g, 1, 0, &poses).unwrap();
        conns.push(Connection::new("corner", ConnectionKind::PointContact, 1, 0, frames, vec![1e4; 3], LIM));
    }
    let m = Mechanism::new(vec![box_body(pose)], conns, vec![]).unwrap();
    let fp = m.assemble().unwrap().distribution.particular(&m.gravity_wrench(&Vec3::new(0.0, 0.0, -9.81))).unwrap();
    for c in 0..4 {
        assert!((fp[3 * c + 2] - 9.81 / 4.0).abs() < 1e-9, "f_z = {}", fp[3 * c + 2]);
        assert!(fp[3 * c].abs() < 1e-9 && fp[3 * c + 1].abs() < 1e-9);
    }
}

#[test]
fn a_stack_of_two_bodies_has_compressive_connections() {
    // body 2 rests on body 1 which rests on the ground, both welded (Gbar square: unique
    // solution): f_z(2 on 1) = m2 g, f_z(1 on ground) = (m1 + m2) g
    let p1 = Pose::from_parts(
        Vector3::new(0.0, 0.0, 0.05).into(),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.2, 0.1, 0.5)),
    );
    let p2 = Pose::from_parts(
        Vector3::new(0.01, 0.0, 0.15).into(),
        UnitQuaternion::from_scaled_axis(Vector3::new(-0.3, 0.4, 0.0)),
    );
    let poses = [Pose::identity(), p1, p2];
    let g0 = frame_from_normal(&Vec3::new(0.0, 0.0, 0.0), &Vec3::z(), &Vec3::x()).unwrap();
    let g1 = frame_from_normal(&Vec3::new(0.0, 0.0, 0.1), &Vec3::z(), &Vec3::y()).unwrap();
    let k6 = vec![1e4, 1e4, 1e4, 1.0, 1.0, 1.0];
    let conns = vec![
        Connection::new(
            "ground",
            ConnectionKind::Rigid,
            1,
            0,
            ContactFrames::from_world(&g0, 1, 0, &poses).unwrap(),
            k6.clone(),
            LIM,
        ),
        Connection::new(
            "stack",
            ConnectionKind::Rigid,
            2,
            1,
            ContactFrames::from_world(&g1, 2, 1, &poses).unwrap(),
            k6,
            LIM,
        ),
    ];
    let bodies = vec![
        Body::new("lower", 2.0, Mat3::identity() * 1e-3, p1),
        Body::new("upper", 0.5, Mat3::identity() * 1e-3, p2),
    ];
    let m = Mechanism::new(bodies, conns, vec![]).unwrap();
    let fp = m.assemble().unwrap().distribution.particular(&m.gravity_wrench(&Vec3::new(0.0, 0.0, -9.81))).unwrap();
    assert!((fp[2] - 2.5 * 9.81).abs() < 1e-9, "ground f_z = {}", fp[2]);
    assert!((fp[8] - 0.5 * 9.81).abs() < 1e-9, "stack f_z = {}", fp[8]);
}

#[test]
fn rank_deficient_grasp_matrix_is_a_typed_error() {
    let pose = Pose::identity();
    let poses = [Pose::identity(), pose];
    let g = frame_from_normal(&Vec3::new(0.0, 0.0, -0.05), &Vec3::z(), &Vec3::x()).unwrap();
    let frames = ContactFrames::from_world(&g, 1, 0, &poses).unwrap();
    let c = Connection::new("one", ConnectionKind::SoftFinger, 1, 0, frames, vec![1e4, 1e4, 1e4, 1.0], LIM);
    let m = Mechanism::new(vec![box_body(pose)], vec![c], vec![]).unwrap();
    match m.assemble().as_ref().map_err(ProblemError::innermost) {
        Err(ProblemError::RankDeficient { field, rank, expected, .. }) => {
            assert_eq!((field.as_str(), *rank, *expected), ("grasp_matrix", 4, 6));
        }
        other => panic!("expected RankDeficient, got {other:?}"),
    }
    // directly, including an all-zero Gbar
    let z = DMatrix::zeros(6, 8);
    assert!(matches!(
        weighted_right_inverse(&z, &DVector::from_element(8, 1.0)),
        Err(ProblemError::RankDeficient { rank: 0, .. })
    ));
    assert!(matches!(
        Distribution::new(z, DVector::from_element(8, 1.0), DMatrix::zeros(0, 8)),
        Err(ProblemError::RankDeficient { .. })
    ));
    // a body with no connection at all
    let m = Mechanism::new(vec![box_body(pose)], vec![], vec![]).unwrap();
    assert!(matches!(
        m.assemble().as_ref().map_err(ProblemError::innermost),
        Err(ProblemError::RankDeficient { rank: 0, .. })
    ));
}

#[test]
fn invalid_mechanisms_are_typed_errors() {
    let pose = Pose::identity();
    let poses = [Pose::identity(), pose];
    let g = frame_from_normal(&Vec3::new(0.0, 0.0, -0.05), &Vec3::z(), &Vec3::x()).unwrap();
    let frames = ContactFrames::from_world(&g, 1, 0, &poses).unwrap();
    let good = Connection::new("c", ConnectionKind::PointContact, 1, 0, frames, vec![1e4; 3], LIM);
    let field = |r: Result<Mechanism, ProblemError>| match r {
        Err(ProblemError::Invalid { field, .. })
        | Err(ProblemError::Dimension { field, .. })
        | Err(ProblemError::NonFinite { field, .. }) => field,
        other => panic!("expected an error, got {other:?}"),
    };
    let mut b = box_body(pose);
    b.mass = 0.0;
    assert_eq!(field(Mechanism::new(vec![b], vec![], vec![])), "bodies[0].mass");
    let mut b = box_body(pose);
    b.inertia[(0, 1)] = 1.0;
    assert_eq!(field(Mechanism::new(vec![b], vec![], vec![])), "bodies[0].inertia");
    let mut c = good.clone();
    c.stiffness = vec![1.0; 4];
    assert_eq!(field(Mechanism::new(vec![box_body(pose)], vec![c], vec![])), "connections[0].stiffness");
    let mut c = good.clone();
    c.stiffness[1] = -1.0;
    assert_eq!(field(Mechanism::new(vec![box_body(pose)], vec![c], vec![])), "connections[0].stiffness[1]");
    let mut c = good.clone();
    c.frames.on_body = Pose::identity();
    assert_eq!(field(Mechanism::new(vec![box_body(pose)], vec![c], vec![])), "connections[0].frames");
    let mut c = good.clone();
    c.other = 1;
    assert_eq!(field(Mechanism::new(vec![box_body(pose)], vec![c], vec![])), "connections[0].other");
    let mut c = good.clone();
    c.kind = ConnectionKind::SoftFinger;
    c.stiffness = vec![1.0; 4];
    c.limits.torsion_mu = None;
    assert_eq!(field(Mechanism::new(vec![box_body(pose)], vec![c], vec![])), "connections[0].limits.torsion_mu");
    let mut c = good.clone();
    c.limits.f_min = 100.0;
    assert_eq!(field(Mechanism::new(vec![box_body(pose)], vec![c], vec![])), "connections[0].limits.f_min");
    let b2 = Body::new("b2", 1.0, Mat3::identity(), Pose::identity());
    let poses2 = [Pose::identity(), pose, Pose::identity()];
    let frames2 = ContactFrames::from_world(&g, 1, 2, &poses2).unwrap();
    let c = Connection::new("c", ConnectionKind::PointContact, 1, 2, frames2, vec![1e4; 3], LIM).with_actuation();
    assert_eq!(field(Mechanism::new(vec![box_body(pose), b2], vec![c], vec![])), "connections[0].actuated");
    let tendon = |route: Vec<RoutePoint>, motor| Tendon::new("t", route, 1e3, TB, motor);
    let p = Vec3::new(0.0, 0.0, 0.01);
    assert_eq!(
        field(Mechanism::new(vec![box_body(pose)], vec![], vec![tendon(vec![RoutePoint::new(1, p)], None)])),
        "tendons[0].route"
    );
    assert_eq!(
        field(Mechanism::new(
            vec![box_body(pose)],
            vec![],
            vec![tendon(vec![RoutePoint::new(0, p), RoutePoint::new(1, p * 2.0)], None)]
        )),
        "tendons[0].route[0].body"
    );
    assert_eq!(
        field(Mechanism::new(
            vec![box_body(pose)],
            vec![],
            vec![tendon(vec![RoutePoint::new(1, p), RoutePoint::new(0, p)], None)]
        )),
        "tendons[0].route[1]"
    );
    assert_eq!(
        field(Mechanism::new(
            vec![box_body(pose)],
            vec![],
            vec![tendon(vec![RoutePoint::new(1, p), RoutePoint::new(1, p * 2.0)], Some(0))]
        )),
        "tendons[0].motor"
    );
    assert_eq!(
        field(Mechanism::new(
            vec![box_body(pose)],
            vec![],
            vec![tendon(vec![RoutePoint::new(1, p), RoutePoint::new(0, p * 3.0)], Some(1))]
        )),
        "tendons"
    );
    // a wrench of the wrong length
    let m = sphere3::mechanism(&Pose::identity()).unwrap();
    let asm = m.assemble().unwrap();
    assert!(matches!(asm.distribution.particular(&DVector::zeros(5)), Err(ProblemError::Dimension { .. })));
    assert!(matches!(
        asm.distribution.particular(&DVector::from_element(6, f64::NAN)),
        Err(ProblemError::NonFinite { .. })
    ));
}

// ---------------------------------------------------------------- eq. (38)

/// The paper's eq. (38): the sheath direction normalised by its own norm.
fn eq38_force(ph: &Vec3, pi: &Vec3, pk: &Vec3) -> Vec3 {
    let s = ph + pk - pi * 2.0;
    s / s.norm()
}

#[test]
fn sheath_force_is_the_sum_of_unit_pulls_not_eq38() {
    // a tendon attached on the ground at a, through a sheath on the body at b, to a motor at c
    let pose = Pose::from_parts(
        Vector3::new(0.01, 0.02, 0.03).into(),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.2, 0.3)),
    );
    let poses = vec![Pose::identity(), pose];
    let b_local = Vec3::new(0.01, -0.005, 0.002);
    let b = (pose * Point3::from(b_local)).coords;
    for (a, c, equal) in [
        (b + Vec3::new(-0.03, 0.0, 0.01), b + Vec3::new(0.01, 0.0, 0.08), false),
        (b + Vec3::new(-0.03, 0.0, 0.04), b + Vec3::new(0.04, 0.0, 0.03), true),
    ] {
        // route: body attachment elsewhere is required first; use body, sheath, ground
        let t = Tendon::new(
            "t",
            vec![
                RoutePoint::new(1, b_local + Vec3::new(0.0, 0.0, -0.01)),
                RoutePoint::new(0, a),
                RoutePoint::new(1, b_local),
                RoutePoint::new(0, c),
            ],
            1e3,
            TB,
            Some(0),
        );
        // the sheath's own contribution: total minus the attachment's (one unit vector)
        let w = t.wrench_palm(1, &poses);
        let att = (pose * Point3::from(b_local + Vec3::new(0.0, 0.0, -0.01))).coords;
        let u_att = (a - att).normalize();
        let sheath = Vec3::new(w[0], w[1], w[2]) - u_att;
        let unit_sum = (a - b).normalize() + (c - b).normalize();
        assert!((sheath - unit_sum).norm() < 1e-12);
        let paper = eq38_force(&a, &b, &c);
        let differs = (paper - unit_sum).norm() > 1e-3;
        if equal {
            // equal segment lengths: eq. (38) is the right direction, but unit length
            assert!(((a - b).norm() - (c - b).norm()).abs() < 1e-12);
            assert!((paper.normalize() - unit_sum.normalize()).norm() < 1e-12);
        } else {
            assert!(differs, "eq. (38) would agree here");
            assert!((paper.normalize() - unit_sum.normalize()).norm() > 1e-3, "direction differs too");
        }
    }
}

// ---------------------------------------------------------------- random mechanisms

fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(Vector3::new(
        rng.random_range(-3.0..3.0),
        rng.random_range(-3.0..3.0),
        rng.random_range(-3.0..3.0),
    ))
}

fn random_vec(rng: &mut ChaCha8Rng, r: f64) -> Vec3 {
    Vec3::new(rng.random_range(-r..r), rng.random_range(-r..r), rng.random_range(-r..r))
}

/// A random mechanism: 1-3 bodies with random poses, 1-4 connections per body (to the ground
/// or to another body, random kind, frame and stiffness, ground ones sometimes actuated),
/// 0-4 tendons with random routes, some ending on a ground motor.
fn random_mechanism(seed: u64) -> Mechanism {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(1..=3usize);
    let bodies: Vec<Body> = (0..n)
        .map(|i| {
            let a = random_vec(&mut rng, 1.0);
            let inertia = Mat3::from_diagonal(&Vec3::new(1.0 + a.x.abs(), 1.0 + a.y.abs(), 1.0 + a.z.abs())) * 1e-4;
            let pose = Pose::from_parts(random_vec(&mut rng, 0.1).into(), random_rotation(&mut rng));
            Body::new(format!("b{i}"), rng.random_range(0.01..1.0), inertia, pose)
        })
        .collect();
    let mut poses = vec![Pose::identity()];
    poses.extend(bodies.iter().map(|b| b.pose));
    let kinds =
        [ConnectionKind::PointContact, ConnectionKind::SoftFinger, ConnectionKind::LineContact, ConnectionKind::Rigid];
    let mut conns = Vec::new();
    for i in 1..=n {
        for _ in 0..rng.random_range(1..=4usize) {
            let mut other = rng.random_range(0..=n);
            if other == i {
                other = 0;
            }
            let kind = kinds[rng.random_range(0..4usize)];
            let origin = poses[i].translation.vector + random_vec(&mut rng, 0.05);
            let g = Pose::from_parts(origin.into(), random_rotation(&mut rng));
            let frames = ContactFrames::from_world(&g, i, other, &poses).unwrap();
            let stiffness: Vec<f64> = kind
                .selected_rows()
                .iter()
                .map(|&r| if r < 3 { rng.random_range(1e2..1e5) } else { rng.random_range(0.1..10.0) })
                .collect();
            let mut c = Connection::new(format!("c{}", conns.len()), kind, i, other, frames, stiffness, LIM);
            if other == 0 && rng.random_bool(0.5) {
                c = c.with_actuation();
            }
            conns.push(c);
        }
    }
    let mut tendons = Vec::new();
    let mut motors = 0;
    for j in 0..rng.random_range(0..=4usize) {
        let len = rng.random_range(2..=5usize);
        let mut route = Vec::new();
        for k in 0..len {
            let body = if k == 0 { rng.random_range(1..=n) } else { rng.random_range(0..=n) };
            let p = if body == 0 { random_vec(&mut rng, 0.15) } else { random_vec(&mut rng, 0.04) };
            route.push(RoutePoint::new(body, p));
        }
        let motor = if route.last().unwrap().body == 0 && rng.random_bool(0.7) {
            motors += 1;
            Some(motors - 1)
        } else {
            None
        };
        tendons.push(Tendon::new(format!("t{j}"), route, rng.random_range(1e2..1e5), TB, motor));
    }
    Mechanism::new(bodies, conns, tendons).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn random_mechanisms_keep_the_identities(seed in any::<u64>()) {
        let m = random_mechanism(seed);
        let gbar = m.grasp_matrix();
        let s = singular_values(&gbar);
        let smax = s.iter().cloned().fold(0.0, f64::max);
        let rank = s.iter().filter(|&&x| x > RANK_TOLERANCE * smax).count();
        match m.assemble().as_ref().map_err(ProblemError::innermost) {
            Err(ProblemError::RankDeficient { field, rank: r, expected, .. }) => {
                prop_assert_eq!(field.as_str(), "grasp_matrix");
                prop_assert_eq!(*expected, 6 * m.num_bodies());
                prop_assert!(rank < *expected && *r == rank);
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
            Ok(_) => {
                prop_assert_eq!(rank, 6 * m.num_bodies());
                // the identities' tolerances assume a reasonably conditioned Gbar
                if well_conditioned(&m) {
                    check_identities(&m, &mut ChaCha8Rng::seed_from_u64(seed ^ 0xABCD), 1e-4);
                }
            }
        }
    }
}

/// Whether the identities are checked on this random mechanism: full rank, and a
/// stiffness-weighted `Gbar Kbar^(1/2)` conditioned well enough (< 1e4, so that
/// `Gbar Kbar Gbar^T` has condition < 1e8) for the identities' fixed tolerances.
fn well_conditioned(m: &Mechanism) -> bool {
    let mut gk = m.grasp_matrix();
    for (j, k) in m.stiffness().iter().enumerate() {
        gk.column_mut(j).scale_mut(k.sqrt());
    }
    let s = singular_values(&gk);
    let smax = s.iter().cloned().fold(0.0, f64::max);
    let smin = s.iter().cloned().fold(f64::INFINITY, f64::min);
    s.len() == gk.nrows() && smin > 1e-4 * smax
}

#[test]
fn random_mechanisms_are_mostly_full_rank() {
    // guard against a generator that only exercises the error branch or skips the identities
    let seeds = 0..60u64;
    let n = seeds.clone().count();
    let mechs: Vec<Mechanism> = seeds.map(random_mechanism).collect();
    let full = mechs.iter().filter(|m| m.assemble().is_ok()).count();
    let checked = mechs.iter().filter(|m| m.assemble().is_ok() && well_conditioned(m)).count();
    let deficient = mechs
        .iter()
        .filter(|m| {
            matches!(m.assemble().as_ref().map_err(ProblemError::innermost), Err(ProblemError::RankDeficient { .. }))
        })
        .count();
    let with_e = mechs.iter().filter(|m| m.assemble().map(|a| a.distribution.dim() > 0).unwrap_or(false)).count();
    let with_tendons = mechs.iter().filter(|m| m.num_tendons() > 0 && m.assemble().is_ok()).count();
    eprintln!("{n} random mechanisms: {full} full rank, {checked} checked, {deficient} deficient, {with_e} with e > 0, {with_tendons} with tendons");
    assert!(checked * 2 >= n, "only {checked} of {n} random mechanisms are checked");
    assert!(deficient >= 1, "the rank-deficient branch is never exercised");
    assert!(with_e * 3 >= n && with_tendons * 3 >= n);
}

#[test]
fn null_space_is_orthonormal_and_annihilated() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (m, n, r) in [(3usize, 7usize, 3usize), (4, 9, 2), (5, 5, 5), (6, 10, 0)] {
        // a random m x n matrix of rank r
        let a = DMatrix::from_fn(m, r, |_, _| rng.random_range(-1.0..1.0))
            * DMatrix::from_fn(r, n, |_, _| rng.random_range(-1.0..1.0));
        let ns = null_space(&a).unwrap();
        assert_eq!(ns.ncols(), n - r);
        if ns.ncols() > 0 {
            assert!((&a * &ns).norm() < 1e-12);
            assert!((ns.transpose() * &ns - DMatrix::identity(n - r, n - r)).norm() < 1e-12);
        }
    }
    // closed form with no motors: E is empty
    let m = sphere3::mechanism(&Pose::identity()).unwrap();
    let d = m.assemble().unwrap().distribution;
    let e =
        internal_basis_closed_form(d.grasp_matrix(), d.stiffness(), &DMatrix::zeros(0, 12), d.right_inverse()).unwrap();
    assert_eq!(e.ncols(), 0);
}
