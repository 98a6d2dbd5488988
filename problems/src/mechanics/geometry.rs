//! Rigid-body geometry on SE(3) in the conventions of Murray, Li and Sastry (the paper's
//! ref. \[16\]): twists are `(v, w)`, wrenches are `(f, m)`, both as 6-vectors; poses are
//! `nalgebra::Isometry3`.

use nalgebra::{Isometry3, Matrix3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};

/// A 3-vector.
pub type Vec3 = Vector3<f64>;
/// A 3x3 matrix.
pub type Mat3 = Matrix3<f64>;
/// A twist `(v, w)` or a wrench `(f, m)`.
pub type Vec6 = Vector6<f64>;
/// A 6x6 matrix (adjoints, inertias).
pub type Mat6 = Matrix6<f64>;
/// A pose in SE(3).
pub type Pose = Isometry3<f64>;

/// The skew matrix `w^` with `w^ x = w x x`.
pub fn hat(w: &Vec3) -> Mat3 {
    Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Inverse of [`hat`] (reads the skew part).
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5
}

/// Build a pose from a rotation matrix and a translation.
pub fn pose(r: &Mat3, p: &Vec3) -> Pose {
    let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*r));
    Isometry3::from_parts(Translation3::from(*p), rot)
}

/// `exp(xi^ theta)` for the twist `xi = (v, w)` (Murray, Prop. 2.9); any `w`, not only unit.
pub fn exp_twist(xi: &Vec6, theta: f64) -> Pose {
    let v = Vec3::new(xi[0], xi[1], xi[2]) * theta;
    let w = Vec3::new(xi[3], xi[4], xi[5]) * theta;
    let angle = w.norm();
    let rot = UnitQuaternion::from_scaled_axis(w);
    // V = I + (1 - cos a)/a^2 w^ + (a - sin a)/a^3 w^2 maps v to the translation
    let wh = hat(&w);
    let (c1, c2) = if angle < 1e-8 {
        (0.5 - angle * angle / 24.0, 1.0 / 6.0 - angle * angle / 120.0)
    } else {
        let a2 = angle * angle;
        ((1.0 - angle.cos()) / a2, (angle - angle.sin()) / (a2 * angle))
    };
    let vmat = Mat3::identity() + wh * c1 + wh * wh * c2;
    Isometry3::from_parts(Translation3::from(vmat * v), rot)
}

/// The product of exponentials of eq. (1): `g(theta) = prod_j exp(xi_j^ theta_j) g(0)`.
pub fn product_of_exponentials(xis: &[Vec6], theta: &[f64], g0: &Pose) -> Pose {
    assert_eq!(xis.len(), theta.len(), "product_of_exponentials: one angle per twist");
    let mut g = Pose::identity();
    for (xi, &th) in xis.iter().zip(theta) {
        g *= exp_twist(xi, th);
    }
    g * g0
}

/// The adjoint `Ad_g = [R  p^ R; 0  R]` mapping twists in frame B to frame A for `g = g_AB`.
pub fn adjoint(g: &Pose) -> Mat6 {
    let r = g.rotation.to_rotation_matrix().into_inner();
    let p = g.translation.vector;
    let mut ad = Mat6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    ad.fixed_view_mut::<3, 3>(0, 3).copy_from(&(hat(&p) * r));
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    ad
}

/// `Ad_g^{-T} = [R 0; p^ R  R]`: for `g = g_AB` it maps wrench components in B to A
/// (eqs. 2 and 10: `G_ki = Ad_{g_{B_i C}}^{-T} B`).
pub fn wrench_transform(g: &Pose) -> Mat6 {
    let r = g.rotation.to_rotation_matrix().into_inner();
    let p = g.translation.vector;
    let mut m = Mat6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(hat(&p) * r));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    m
}

/// A contact frame (normalized Gauss frame) at `origin` with `z` along `normal` and `x` along
/// the part of `tangent_hint` orthogonal to it (`y = z x x`, right handed).
///
/// Returns `None` when `normal` is not a finite non-zero vector or `tangent_hint` is
/// (numerically) parallel to it.
pub fn frame_from_normal(origin: &Vec3, normal: &Vec3, tangent_hint: &Vec3) -> Option<Pose> {
    let nn = normal.norm();
    if !(nn.is_finite() && nn > 0.0 && origin.iter().all(|v| v.is_finite())) {
        return None;
    }
    let z = normal / nn;
    let t = tangent_hint - z * z.dot(tangent_hint);
    let tn = t.norm();
    if tn.is_nan() || tn <= 1e-9 * tangent_hint.norm().max(f64::MIN_POSITIVE) {
        return None;
    }
    let x = t / tn;
    let y = z.cross(&x);
    Some(pose(&Mat3::from_columns(&[x, y, z]), origin))
}

/// The Gauss frame of the mating surface at the same point: `g * Rot_x(pi)`, i.e. the same
/// origin and `x` axis with `y` and `z` reversed (the outward normals of two touching
/// surfaces are opposite; the angle `psi` between the `x` axes is 0).
pub fn opposite_frame(g: &Pose) -> Pose {
    let flip = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    g * flip
}

/// `g exp(xi^ theta)`: the pose after the body-twist displacement `xi theta` (the twist in
/// the body's own frame, right multiplication), the displacement coordinates of the
/// mechanism model (where the body Jacobian `J^B` of eqs. 6, 8, 19 is the identity).
pub fn displace_body(g: &Pose, xi: &Vec6, theta: f64) -> Pose {
    g * exp_twist(xi, theta)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_pose() -> Pose {
        exp_twist(&Vec6::new(0.1, -0.3, 0.2, 0.4, -0.2, 0.9), 0.7)
    }

    #[test]
    fn pose_keeps_half_turns() {
        // nalgebra's iterative UnitQuaternion::from_matrix returns the identity for this one
        let r = Mat3::from_diagonal(&Vec3::new(-1.0, 1.0, -1.0));
        let g = pose(&r, &Vec3::new(0.1, 0.2, 0.3));
        assert!((g.rotation.to_rotation_matrix().into_inner() - r).norm() < 1e-14);
        assert!((g.translation.vector - Vec3::new(0.1, 0.2, 0.3)).norm() < 1e-15);
    }

    #[test]
    fn hat_vee_roundtrip_and_cross_product() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.5, 0.1, 0.7);
        assert!((hat(&a) * b - a.cross(&b)).norm() < 1e-15);
        assert!((vee(&hat(&a)) - a).norm() < 1e-15);
    }

    #[test]
    fn exp_of_pure_translation_and_rotation() {
        let g = exp_twist(&Vec6::new(1.0, 2.0, 3.0, 0.0, 0.0, 0.0), 0.5);
        assert!((g.translation.vector - Vec3::new(0.5, 1.0, 1.5)).norm() < 1e-15);
        // rotation about z through the point q = (1, 0, 0): v = -w x q
        let w = Vec3::z();
        let q = Vec3::x();
        let v = -w.cross(&q);
        let g = exp_twist(&Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z), std::f64::consts::PI);
        // the origin rotates about q by pi: lands at (2, 0, 0)
        assert!((g.translation.vector - Vec3::new(2.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn exp_matches_numerical_integration() {
        // d/dt g = xi^ g  for a spatial twist; check exp against small steps
        let xi = Vec6::new(0.2, 0.1, -0.4, 0.5, 0.3, -0.2);
        let exact = exp_twist(&xi, 1.0);
        let mut g = Pose::identity();
        let n = 20000;
        for _ in 0..n {
            g = exp_twist(&xi, 1.0 / n as f64) * g;
        }
        assert!((g.translation.vector - exact.translation.vector).norm() < 1e-10);
        assert!(g.rotation.angle_to(&exact.rotation) < 1e-10);
    }

    #[test]
    fn adjoint_transforms_twists_and_wrench_transform_keeps_power() {
        let g = sample_pose();
        let twist_b = Vec6::new(0.3, -0.1, 0.2, 0.05, 0.4, -0.3);
        let wrench_b = Vec6::new(1.0, 2.0, -0.5, 0.1, 0.0, 0.3);
        let twist_a = adjoint(&g) * twist_b;
        let wrench_a = wrench_transform(&g) * wrench_b;
        // power is frame independent
        assert!((twist_a.dot(&wrench_a) - twist_b.dot(&wrench_b)).abs() < 1e-13);
        // Ad_{g^-1} = Ad_g^-1
        let id = adjoint(&g) * adjoint(&g.inverse());
        assert!((id - Mat6::identity()).norm() < 1e-13);
    }

    #[test]
    fn product_of_exponentials_composes() {
        let xis = [Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0), Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)];
        let g0 = sample_pose();
        let g = product_of_exponentials(&xis, &[0.3, 0.2], &g0);
        let expect = exp_twist(&xis[0], 0.3) * exp_twist(&xis[1], 0.2) * g0;
        assert!((g.to_homogeneous() - expect.to_homogeneous()).norm() < 1e-14);
    }
}
