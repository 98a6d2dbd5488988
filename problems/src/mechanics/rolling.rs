//! Kinematics of rolling contact: Montana's contact equations as the paper's eqs. (14)-(15),
//! and the geometric contact of two surfaces (section II.D).
//!
//! # Setting and sign conventions
//!
//! Body `i` carries the surface `c_i(alpha_i)`, body `k` the surface `c_k(alpha_k)` (each in
//! its own body frame, see [`crate::mechanics::surface`]). At the contact the two normalized Gauss
//! frames `{C_{i,k}}` (on `i`, at `c_i(alpha_i)`) and `{C_{k,i}}` (on `k`, at `c_k(alpha_k)`)
//! share their origin and have opposite normals, `z_k = -z_i`. The angle `psi` is the one of
//! the paper: a CCW rotation by `psi` about `z_{k,i}` takes `x_{i,k}` onto `x_{k,i}`, i.e.
//!
//! ```text
//!   x_k = cos(psi) x_i - sin(psi) y_i,   y_k = -sin(psi) x_i - cos(psi) y_i,
//! ```
//!
//! so the tangent components of a vector in `{C_k}` and in `{C_i}` are related by the
//! reflection `R_psi = [[cos psi, -sin psi], [-sin psi, -cos psi]]` (Montana's `R_psi`; it is
//! symmetric and its own inverse, so the relation is the same in both directions and
//! `psi_{i,k} = psi_{k,i}`).
//!
//! The motion is the **relative twist of `k` with respect to `i`, expressed in `{C_{k,i}}`**,
//! `V = (v_x, v_y, v_z, w_x, w_y, w_z) = Ad^{-1}_{g_{B_k C_{k,i}}} (g_{B_i B_k}^{-1} d/dt
//! g_{B_i B_k})^vee` (the paper's `V_{B_i B_k}^{C_{k,i}}` of eq. 15): `(v_x, v_y, v_z)` is the
//! velocity of the material point of `k` at the contact relative to body `i`, `(w_x, w_y)`
//! the rolling and `w_z` the spin angular velocity, all along the axes of `{C_k}`. Pure
//! rolling is `v = 0, w_z = 0`; contact persists only if `v_z = 0`.
//!
//! # Montana's equations (derived for this convention)
//!
//! Differentiating the contact conditions `g_{ik} c_k = c_i` and `R_{ik} z_k = -z_i` in time,
//! with `a_i = M_i alpha_i_dot` (in `{C_i}`) and `a_k = M_k alpha_k_dot` (in `{C_k}`), gives
//! `a_i = R_psi (v_t + a_k)` and `K_i a_i = -R_psi ((w_y, -w_x) + K_k a_k)`. With the relative
//! curvature form `K_k + K~_i`, `K~_i = R_psi K_i R_psi` and `P = [[0, -1], [1, 0]]`:
//!
//! ```text
//!   alpha_k_dot = M_k^{-1}       (K_k + K~_i)^{-1} (P w_t - K~_i v_t)
//!   alpha_i_dot = M_i^{-1} R_psi (K_k + K~_i)^{-1} (P w_t + K_k  v_t)
//!   psi_dot     = w_z + T_k M_k alpha_k_dot + T_i M_i alpha_i_dot
//! ```
//!
//! with `w_t = (w_x, w_y)`, `v_t = (v_x, v_y)`. For pure rolling this is eq. (14).
//!
//! **Erratum (eq. 14 as printed):** the printed blocks `M^{-1}(K_{k,i} + K~_{i,k}) P` lack the
//! inverse of the relative curvature: they must read `M^{-1}(K_{k,i} + K~_{i,k})^{-1} P`
//! (a sphere of radius R rolling at rate w on a plane moves its contact point at `R w`, not
//! `w / R`; the tests check exactly this). The printed `psi_dot` omits the spin `w_z`, which
//! is right under the paper's pure-rolling assumption only. `P` is not defined in the paper;
//! it is the 90-degree rotation above, `P (w_x, w_y) = (-w_y, w_x)`.
//!
//! **Erratum (eq. 15 as printed):** both Jacobians must be expressed in the same frame
//! `{C_{k,i}}` (as in eq. 8); the printed `J_{PB_i}^{C_{i,k}}` would subtract components
//! in two different frames. [`relative_twist`] computes the correct quantity.
//!
//! **Line contacts.** When `K_k + K~_i` is singular (two cylinders with parallel axes, a plane
//! on a plane) the contact point is not unique along the null direction. [`contact_rates`]
//! then uses the pseudo-inverse (the contact point does not drift along the line on `i`)
//! and reports in [`ContactRates::unresolved`] the size of the component of the right-hand
//! side it could not follow (for parallel cylinders: the tilt `w` about the tangent normal to
//! the line, which breaks the line contact).

#![allow(non_snake_case)]

use nalgebra::{Matrix4, SymmetricEigen, Vector4};
use thiserror::Error;

use crate::mechanics::geometry::{adjoint, Mat3, Pose, Vec3, Vec6};
use crate::mechanics::surface::{Mat2, Surface, SurfaceError, SurfaceGeometry, Vec2};

/// What can go wrong in the contact kinematics.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RollingError {
    /// A surface could not be evaluated.
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    /// An integrator step failed (when a rolling motion is integrated with
    /// [`crate::mechanics::dynamics::lie_rk4_step`]).
    #[error(transparent)]
    Dynamics(#[from] crate::mechanics::dynamics::DynamicsError),
    /// An input is NaN or infinite.
    #[error("rolling: `{what}` is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// The contact search did not converge.
    #[error("contact_point: no convergence after {iterations} Newton iterations (residual {residual:e})")]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Final residual (max norm).
        residual: f64,
    },
    /// The search converged to a pair of points whose normals are parallel but not opposite.
    #[error("contact_point: normals are not opposite at the solution (z_i . z_k = {cosine})")]
    NotOpposed {
        /// `z_i . z_k` at the solution (should be -1).
        cosine: f64,
    },
}

/// The contact coordinates of a pair: `alpha_{i,k}` on surface `i`, `alpha_{k,i}` on
/// surface `k`, and the angle `psi_{i,k}` between the frames (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactCoordinates {
    /// `alpha_{i,k}`: coordinates of the contact point on the surface of body `i`.
    pub alpha_i: Vec2,
    /// `alpha_{k,i}`: coordinates of the contact point on the surface of body `k`.
    pub alpha_k: Vec2,
    /// `psi_{i,k}`: CCW angle about `z_{k,i}` from `x_{i,k}` to `x_{k,i}`.
    pub psi: f64,
}

impl ContactCoordinates {
    /// Bundle the coordinates.
    pub fn new(alpha_i: Vec2, alpha_k: Vec2, psi: f64) -> Self {
        Self { alpha_i, alpha_k, psi }
    }

    fn check(&self) -> Result<(), RollingError> {
        if !(self.alpha_i.iter().all(|x| x.is_finite())) {
            return Err(RollingError::NonFinite { what: "alpha_i" });
        }
        if !(self.alpha_k.iter().all(|x| x.is_finite())) {
            return Err(RollingError::NonFinite { what: "alpha_k" });
        }
        if !self.psi.is_finite() {
            return Err(RollingError::NonFinite { what: "psi" });
        }
        Ok(())
    }
}

/// Time derivatives of the contact coordinates (eq. 14 and Montana's equations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRates {
    /// `d alpha_{i,k} / dt`.
    pub alpha_i_dot: Vec2,
    /// `d alpha_{k,i} / dt`.
    pub alpha_k_dot: Vec2,
    /// `d psi_{i,k} / dt`.
    pub psi_dot: f64,
    /// Norm of the part of the right-hand side in the null space of a singular relative
    /// curvature `K_k + K~_i` (0 for a point contact; for a line contact the rate of the
    /// motion that breaks it).
    pub unresolved: f64,
}

/// Montana's `R_psi = [[cos psi, -sin psi], [-sin psi, -cos psi]]`: maps tangent components
/// in `{C_{k,i}}` to `{C_{i,k}}` and back (a reflection, its own inverse).
pub fn r_psi(psi: f64) -> Mat2 {
    let (s, c) = psi.sin_cos();
    Mat2::new(c, -s, -s, -c)
}

/// The rotation `R_{C_i C_k}` whose columns are the axes of `{C_{k,i}}` in `{C_{i,k}}`:
/// `blkdiag(R_psi, -1)`.
pub fn contact_frame_rotation(psi: f64) -> Mat3 {
    let (s, c) = psi.sin_cos();
    Mat3::new(c, -s, 0.0, -s, -c, 0.0, 0.0, 0.0, -1.0)
}

/// The angle `psi` from the two frames expressed in a common frame (columns `[x y z]`).
pub fn psi_from_frames(frame_i: &Mat3, frame_k: &Mat3) -> f64 {
    let xk = frame_k.column(0);
    let c = frame_i.column(0).dot(&xk);
    let s = -frame_i.column(1).dot(&xk);
    s.atan2(c)
}

/// The relative curvature form `K_k + K~_i`, `K~_i = R_psi K_i R_psi` (in `{C_{k,i}}`).
pub fn relative_curvature(geom_i: &SurfaceGeometry, geom_k: &SurfaceGeometry, psi: f64) -> Mat2 {
    let r = r_psi(psi);
    geom_k.K + r * geom_i.K * r
}

/// The pose `g_{B_i B_k}` that puts body `k` in contact with body `i` at the given
/// coordinates: `g_{B_i C_i} (blkdiag(R_psi, -1), 0) g_{B_k C_k}^{-1}`.
pub fn contact_pose(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    coords: &ContactCoordinates,
) -> Result<Pose, RollingError> {
    coords.check()?;
    let gi = surface_i.geometry(&coords.alpha_i)?;
    let gk = surface_k.geometry(&coords.alpha_k)?;
    let g_ck = crate::mechanics::geometry::pose(&contact_frame_rotation(coords.psi), &Vec3::zeros());
    Ok(gi.pose() * g_ck * gk.pose().inverse())
}

/// Eq. (15) done right: the relative twist `V_{B_i B_k}^{C_{k,i}}` of body `k` with respect
/// to body `i`, in the contact frame `{C_{k,i}}` fixed to `k` at pose `g_bk_c = g_{B_k C}`.
///
/// `g_p_bi`, `g_p_bk` are the poses `g_{P B_i}`, `g_{P B_k}`; `twist_i`, `twist_k` the body
/// twists `(g^{-1} g_dot)^vee = J^{B} theta_dot` of the two bodies. Returns
/// `Ad_{g_{B_k C}}^{-1} (V_k - Ad_{g_{B_i B_k}}^{-1} V_i)`, which equals
/// `J_{PB_k}^{C} theta_dot_k - J_{PB_i}^{C} theta_dot_i` with both Jacobians in the same
/// frame `{C_{k,i}}`. The rolling components `B^{(a)T} V` of a point contact are
/// [`rolling_velocity`].
pub fn relative_twist(g_p_bi: &Pose, twist_i: &Vec6, g_p_bk: &Pose, twist_k: &Vec6, g_bk_c: &Pose) -> Vec6 {
    let g_ik = g_p_bi.inverse() * g_p_bk;
    let v_ik = twist_k - adjoint(&g_ik.inverse()) * twist_i;
    adjoint(&g_bk_c.inverse()) * v_ik
}

/// `B^{(a)T} V` for a rolling point contact: the rolling components `(w_x, w_y)` of a
/// relative twist in the contact frame (eq. 15).
pub fn rolling_velocity(relative_twist: &Vec6) -> Vec2 {
    Vec2::new(relative_twist[3], relative_twist[4])
}

/// Relative eigenvalue tolerance under which the relative curvature counts as singular.
pub const CURVATURE_TOLERANCE: f64 = 1e-9;

/// Montana's contact equations for a general relative twist (module documentation): the
/// rates of `alpha_i`, `alpha_k`, `psi` when body `k` moves relative to body `i` with the
/// twist `twist = (v_x, v_y, v_z, w_x, w_y, w_z)` in `{C_{k,i}}`. `v_z` is ignored (it must be
/// zero for the contact to persist). A singular relative curvature is handled by the
/// pseudo-inverse (see [`ContactRates::unresolved`]).
pub fn contact_rates(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    coords: &ContactCoordinates,
    twist: &Vec6,
) -> Result<ContactRates, RollingError> {
    rates(surface_i, surface_k, coords, twist, false)
}

/// [`contact_rates`] for a *line* contact (the connections of kind `line-contact`): the
/// direction of the smaller relative curvature is the line itself and is never resolved,
/// however the two surfaces tilt. For two parallel cylinders a small relative tilt `d psi`
/// leaves an eigenvalue of order `kappa d psi^2` in `K_k + K~_i`, and resolving it would
/// send the contact point along the axes at a rate of order `1 / (kappa d psi)` (the rigid
/// crossed-cylinder solution; in the closed loop it ran a PIP contact point metres along
/// its axis within 0.4 s): physically the joint keeps bearing on its whole width,
/// which the line-contact wrench basis (moment about the tangent normal) already models.
pub fn line_contact_rates(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    coords: &ContactCoordinates,
    twist: &Vec6,
) -> Result<ContactRates, RollingError> {
    rates(surface_i, surface_k, coords, twist, true)
}

fn rates(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    coords: &ContactCoordinates,
    twist: &Vec6,
    line: bool,
) -> Result<ContactRates, RollingError> {
    coords.check()?;
    if !twist.iter().all(|x| x.is_finite()) {
        return Err(RollingError::NonFinite { what: "twist" });
    }
    let gi = surface_i.geometry(&coords.alpha_i)?;
    let gk = surface_k.geometry(&coords.alpha_k)?;
    let r = r_psi(coords.psi);
    let Kti = r * gi.K * r;
    let S = gk.K + Kti;
    let v_t = Vec2::new(twist[0], twist[1]);
    let p_w = Vec2::new(-twist[4], twist[3]);
    // a~ = R_psi a_i (the contact velocity on i, in {C_k}); S a~ = P w + K_k v_t
    let rhs = p_w + gk.K * v_t;
    let scale = gi.K.norm().max(gk.K.norm());
    let eig = SymmetricEigen::new(S);
    let mut a_tilde = Vec2::zeros();
    let mut unresolved2 = 0.0;
    let weakest = if eig.eigenvalues[0].abs() <= eig.eigenvalues[1].abs() { 0 } else { 1 };
    for j in 0..2 {
        let q = eig.eigenvectors.column(j).into_owned();
        let lambda = eig.eigenvalues[j];
        let proj = q.dot(&rhs);
        if lambda.abs() > CURVATURE_TOLERANCE * scale && scale > 0.0 && !(line && j == weakest) {
            a_tilde += q * (proj / lambda);
        } else {
            unresolved2 += proj * proj;
        }
    }
    let a_k = a_tilde - v_t;
    let a_i = r * a_tilde;
    let alpha_k_dot = solve_upper(&gk.M, &a_k);
    let alpha_i_dot = solve_upper(&gi.M, &a_i);
    let psi_dot = twist[5] + (gk.T * a_k)[0] + (gi.T * a_i)[0];
    Ok(ContactRates { alpha_i_dot, alpha_k_dot, psi_dot, unresolved: unresolved2.sqrt() })
}

/// Eq. (14): the rates of the contact coordinates under pure rolling with rolling velocity
/// `omega = (w_x, w_y)` of `k` relative to `i` in `{C_{k,i}}` (zero sliding and spin):
/// `alpha_k_dot = M_k^{-1} (K_k + K~_i)^{-1} P omega`,
/// `alpha_i_dot = M_i^{-1} R_psi (K_k + K~_i)^{-1} P omega`,
/// `psi_dot = T_k M_k alpha_k_dot + T_i M_i alpha_i_dot` (with the erratum's inverse).
pub fn rolling_rates(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    coords: &ContactCoordinates,
    omega: &Vec2,
) -> Result<ContactRates, RollingError> {
    let twist = Vec6::new(0.0, 0.0, 0.0, omega[0], omega[1], 0.0);
    contact_rates(surface_i, surface_k, coords, &twist)
}

/// Montana's equations driven by the motion of the two bodies: poses `g_{P B_i}`,
/// `g_{P B_k}` and body twists; the relative twist is taken in the current contact frame
/// `{C_{k,i}}` (at `alpha_k`) by [`relative_twist`]. Returns the rates and that twist.
pub fn contact_rates_from_bodies(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    coords: &ContactCoordinates,
    g_p_bi: &Pose,
    twist_i: &Vec6,
    g_p_bk: &Pose,
    twist_k: &Vec6,
) -> Result<(ContactRates, Vec6), RollingError> {
    coords.check()?;
    let gk = surface_k.geometry(&coords.alpha_k)?;
    let v = relative_twist(g_p_bi, twist_i, g_p_bk, twist_k, &gk.pose());
    Ok((contact_rates(surface_i, surface_k, coords, &v)?, v))
}

fn solve_upper(m: &Mat2, b: &Vec2) -> Vec2 {
    let y = b[1] / m[(1, 1)];
    Vec2::new((b[0] - m[(0, 1)] * y) / m[(0, 0)], y)
}

/// Options of the Newton search in [`contact_point`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Stop when the max norm of the residual (lengths in the model's unit, and the
    /// tangential components of the other normal) is below this.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 50 }
    }
}

/// The geometric contact of two surfaces found by [`contact_point`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometricContact {
    /// The contact coordinates (with `psi` from the two frames).
    pub coords: ContactCoordinates,
    /// Signed distance along `z_i` from the point on `i` to the point on `k`
    /// (0 in contact, negative when the surfaces interpenetrate).
    pub gap: f64,
    /// `c_i(alpha_i)` in the palm frame.
    pub point_i: Vec3,
    /// `c_k(alpha_k)` in the palm frame.
    pub point_k: Vec3,
    /// Surface `i` at `alpha_i` (body-`i` frame).
    pub geometry_i: SurfaceGeometry,
    /// Surface `k` at `alpha_k` (body-`k` frame).
    pub geometry_k: SurfaceGeometry,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final residual (max norm).
    pub residual: f64,
}

struct Eval {
    gi: SurfaceGeometry,
    gk: SurfaceGeometry,
    r: Vector4<f64>,
    e: Vec3,
    q: Mat3,
}

fn evaluate(
    surface_i: &dyn Surface,
    surface_k: &dyn Surface,
    g_ik: &Pose,
    x: &Vector4<f64>,
) -> Result<Eval, RollingError> {
    let gi = surface_i.geometry(&Vec2::new(x[0], x[1]))?;
    let gk = surface_k.geometry(&Vec2::new(x[2], x[3]))?;
    let rot = g_ik.rotation.to_rotation_matrix().into_inner();
    let pk = g_ik.transform_point(&gk.point.into()).coords;
    let e = gi.frame.transpose() * (pk - gi.point);
    let q = gi.frame.transpose() * rot * gk.frame;
    let r = Vector4::new(e[0], e[1], q[(0, 2)], q[(1, 2)]);
    Ok(Eval { gi, gk, r, e, q })
}

fn jacobian(ev: &Eval) -> Matrix4<f64> {
    let mut j = Matrix4::zeros();
    let (gi, gk, e) = (&ev.gi, &ev.gk, &ev.e);
    let zeta = ev.q.column(2);
    for c in 0..2 {
        // tangent displacement on i per unit alpha_i[c], in {C_i}
        let a = gi.M.column(c).into_owned();
        let ta = (gi.T * a)[0];
        let ka = gi.K * a;
        j[(0, c)] = ta * e[1] - ka[0] * e[2] - a[0];
        j[(1, c)] = -ta * e[0] - ka[1] * e[2] - a[1];
        j[(2, c)] = ta * zeta[1] - ka[0] * zeta[2];
        j[(3, c)] = -ta * zeta[0] - ka[1] * zeta[2];
        // on k: the point moves along [x_k y_k] b, the normal along [x_k y_k] K_k b
        let b = gk.M.column(c).into_owned();
        let kb = gk.K * b;
        let qt = ev.q.fixed_view::<3, 2>(0, 0);
        let dp = qt * b;
        let dz = qt * kb;
        j[(0, 2 + c)] = dp[0];
        j[(1, 2 + c)] = dp[1];
        j[(2, 2 + c)] = dz[0];
        j[(3, 2 + c)] = dz[1];
    }
    j
}

/// The geometric contact of surface `i` on body `i` (pose `g_{P B_i}`) and surface `k` on
/// body `k` (pose `g_{P B_k}`): the pair of points with opposite normals whose separation
/// is along the normal, by Newton's method on `(alpha_i, alpha_k)` from the guess.
///
/// Equations (in `{B_i}`): with `e = g_{B_i B_k} c_k - c_i`, `x_i . e = y_i . e = 0` and
/// `x_i . z_k = y_i . z_k = 0` (`z_k` rotated into `{B_i}`). The Jacobian is analytic
/// (from `M`, `K`, `T`); steps are least-squares minimum-norm (SVD), so a line contact
/// (parallel cylinders) converges to the solution nearest the guess along the line; steps
/// are halved while they do not reduce the residual's 2-norm. Converged when the max norm
/// of the residual is at most `options.tolerance`, or when no step can reduce it any more at
/// rounding level and it is at most `sqrt(tolerance)` (the reported `residual` tells). When the bodies touch, `gap` is zero
/// and the two points coincide; otherwise `gap` is their signed distance along `z_i`.
/// Returns `psi` of the solution in `(-pi, pi]`.
pub fn contact_point(
    g_p_bi: &Pose,
    surface_i: &dyn Surface,
    g_p_bk: &Pose,
    surface_k: &dyn Surface,
    guess_i: &Vec2,
    guess_k: &Vec2,
    options: &NewtonOptions,
) -> Result<GeometricContact, RollingError> {
    let g_ik = g_p_bi.inverse() * g_p_bk;
    let mut x = Vector4::new(guess_i[0], guess_i[1], guess_k[0], guess_k[1]);
    if !x.iter().all(|v| v.is_finite()) {
        return Err(RollingError::NonFinite { what: "contact guess" });
    }
    let mut ev = evaluate(surface_i, surface_k, &g_ik, &x)?;
    let mut iterations = 0;
    while ev.r.amax() > options.tolerance {
        let norm = ev.r.amax();
        if iterations >= options.max_iterations {
            return Err(RollingError::NoConvergence { iterations, residual: norm });
        }
        iterations += 1;
        let jac = jacobian(&ev);
        // bounded sweeps: nalgebra's plain svd() does not stop on non-finite entries
        let svd = jac
            .try_svd(true, true, f64::EPSILON, 1_000)
            .ok_or(RollingError::NoConvergence { iterations, residual: norm })?;
        let smax = svd.singular_values.max();
        let step = svd
            .solve(&(-ev.r), 1e-12 * smax)
            .map_err(|_| RollingError::NoConvergence { iterations, residual: norm })?;
        // at rounding level no step can improve the residual any further
        if step.norm() <= 8.0 * f64::EPSILON * (1.0 + x.norm()) {
            if norm <= options.tolerance.sqrt() {
                break;
            }
            return Err(RollingError::NoConvergence { iterations, residual: norm });
        }
        // backtracking on the 2-norm of the residual (the Newton step descends it)
        let n2 = ev.r.norm();
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial = x + step * t;
            if let Ok(te) = evaluate(surface_i, surface_k, &g_ik, &trial) {
                if te.r.norm() < n2 || te.r.amax() <= options.tolerance {
                    x = trial;
                    ev = te;
                    accepted = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !accepted {
            if norm <= options.tolerance.sqrt() {
                break;
            }
            return Err(RollingError::NoConvergence { iterations, residual: norm });
        }
    }
    let norm = ev.r.amax();
    let cosine = ev.q[(2, 2)];
    if cosine > 0.0 {
        return Err(RollingError::NotOpposed { cosine });
    }
    let psi = psi_from_frames(&Mat3::identity(), &ev.q);
    let point_i = g_p_bi.transform_point(&ev.gi.point.into()).coords;
    let point_k = g_p_bk.transform_point(&ev.gk.point.into()).coords;
    Ok(GeometricContact {
        coords: ContactCoordinates::new(Vec2::new(x[0], x[1]), Vec2::new(x[2], x[3]), psi),
        gap: ev.e[2],
        point_i,
        point_k,
        geometry_i: ev.gi,
        geometry_k: ev.gk,
        iterations,
        residual: norm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::surface::{Side, Sphere};

    #[test]
    fn r_psi_is_an_involution_and_matches_the_frame_rotation() {
        for psi in [0.0, 0.3, 1.7, -2.9] {
            let r = r_psi(psi);
            assert!((r * r - Mat2::identity()).norm() < 1e-15);
            let q = contact_frame_rotation(psi);
            assert!((q.determinant() - 1.0).abs() < 1e-15);
            assert!((psi_from_frames(&Mat3::identity(), &q) - psi).abs() < 1e-14);
            // and symmetric: psi from k's frame back to i's is the same angle
            assert!((psi_from_frames(&q, &Mat3::identity()) - psi).abs() < 1e-14);
        }
    }

    #[test]
    fn contact_pose_puts_the_points_together() {
        let a = Sphere::new(1.0, Side::Convex).unwrap();
        let b = Sphere::new(0.5, Side::Convex).unwrap();
        let c = ContactCoordinates::new(Vec2::new(0.2, 0.1), Vec2::new(-0.4, 0.3), 0.7);
        let g = contact_pose(&a, &b, &c).unwrap();
        let pi = a.point(&c.alpha_i);
        let pk = g.transform_point(&b.point(&c.alpha_k).into()).coords;
        assert!((pi - pk).norm() < 1e-14);
    }

    #[test]
    fn non_finite_input_is_an_error() {
        let a = Sphere::new(1.0, Side::Convex).unwrap();
        let c = ContactCoordinates::new(Vec2::new(0.2, f64::NAN), Vec2::zeros(), 0.0);
        assert!(matches!(rolling_rates(&a, &a, &c, &Vec2::zeros()), Err(RollingError::NonFinite { .. })));
    }
}
