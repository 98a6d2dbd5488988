//! Rigid-body dynamics in body coordinates: the paper's eq. (17) per body and its stacked
//! form eq. (20), kinetic energy, and Lie-group integrators for the simulator.
//!
//! # Conventions
//!
//! Each body `i` has a barycentric frame `{B_i}` with pose `g_i = g_{P B_i}` and body twist
//! `V_i = (v, w) = (g_i^{-1} g_i_dot)^vee` (`v` the velocity of the barycentre, `w` the
//! angular velocity, both in `{B_i}`). The velocity variable of the dynamics is this body
//! twist (the paper's `theta_dot` mapped by `J^B`; with exponential coordinates re-centred at
//! the current pose every step, `J^B = I`). Per body, in body coordinates,
//!
//! ```text
//!   F_i = M_i V_i_dot + C_i(V_i) V_i + N_i(g_i)                  (eq. 17)
//!   M_i = blkdiag(m I_3, I_B),
//!   C_i(V) = [[m w^, 0], [0, -(I_B w)^]],   so  C_i V = (w x m v, w x I_B w),
//!   N_i(g) = (-m R^T g_P, 0),
//! ```
//!
//! where `F_i` is the wrench (force, moment at the barycentre, in `{B_i}`) that the contacts
//! and tendons must supply, `F^B = Gbar fbar` of eq. (16): **`N` is minus the gravity load**
//! (`g_P` is the gravity acceleration in the palm frame, e.g. `(0, 0, -9.81)`), so `F = N`
//! holds the body still against gravity and `F = 0` lets it fall. `C` is chosen
//! skew-symmetric (`V^T C(V) V = 0` for all `V`, and `M_dot - 2C = -2C` is skew), which is the
//! passivity property of the Lagrangian form; any `C` with the same product `C V` gives the
//! same dynamics. `C V = -ad_V^T M V` (the Euler-Poincare equations on SE(3)).
//!
//! Stacked (eq. 20): `M = blkdiag(M_1..M_n)`, `C = blkdiag(C_1..C_n)`, `N = [N_1; ..; N_n]`,
//! vectors in the order body 1 `(v, w)`, body 2 `(v, w)`, ... as `F^B` of eq. (16).
//!
//! # Integrators
//!
//! [`lie_rk4_step`] is a fourth-order commutator-free Lie-group Runge-Kutta method
//! (Celledoni, Marthinsen, Owren 2003, "CF4") on `SE(3)^n x R^m`, with poses advanced by
//! right multiplication with `exp_twist` of body twists, `g <- g exp(V^ h)`; on the `R^m`
//! part it is classical RK4. [`rk4_step`] uses it for free bodies under applied wrenches;
//! [`semi_implicit_euler_step`] is the first-order `V <- V + h V_dot(g, V)`,
//! `g <- g exp(V^ h)`.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::mechanics::geometry::{exp_twist, hat, Mat3, Mat6, Pose, Vec3, Vec6};

/// What can go wrong in the dynamics layer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// Mass or inertia not physical.
    #[error("rigid body: {reason}")]
    InvalidBody {
        /// Why.
        reason: String,
    },
    /// Slices of different lengths.
    #[error("dynamics: `{what}` has {found} entries, expected {expected}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// A NaN or infinity appeared.
    #[error("dynamics: `{what}` is not finite")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// The step size is not a positive finite number.
    #[error("dynamics: step size {h} is not positive and finite")]
    Step {
        /// The step size.
        h: f64,
    },
}

#[derive(Deserialize)]
struct RigidBodySpec {
    mass: f64,
    inertia: Mat3,
}

/// Mass and barycentric inertia of one rigid body (in its frame `{B}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RigidBodySpec")]
pub struct RigidBody {
    mass: f64,
    inertia: Mat3,
    #[serde(skip_serializing)]
    inertia_inv: Mat3,
}

impl TryFrom<RigidBodySpec> for RigidBody {
    type Error = DynamicsError;
    fn try_from(s: RigidBodySpec) -> Result<Self, DynamicsError> {
        RigidBody::new(s.mass, s.inertia)
    }
}

fn invalid(reason: impl Into<String>) -> DynamicsError {
    DynamicsError::InvalidBody { reason: reason.into() }
}

fn dimensions(d: &[f64]) -> Result<(), DynamicsError> {
    match d.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        Some(x) => Err(invalid(format!("dimension {x} must be positive and finite"))),
        None => Ok(()),
    }
}

impl RigidBody {
    /// A body of mass `mass > 0` and barycentric inertia `inertia` (symmetric positive
    /// definite, principal moments obeying the triangle inequality `I1 + I2 >= I3` within
    /// 1e-9 relative).
    pub fn new(mass: f64, inertia: Mat3) -> Result<Self, DynamicsError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(invalid(format!("mass {mass} must be positive and finite")));
        }
        if !inertia.iter().all(|x| x.is_finite()) {
            return Err(invalid("inertia is not finite"));
        }
        let scale = inertia.norm();
        if (inertia - inertia.transpose()).norm() > 1e-12 * scale {
            return Err(invalid("inertia is not symmetric"));
        }
        let sym = (inertia + inertia.transpose()) * 0.5;
        let mut ev = SymmetricEigen::new(sym).eigenvalues;
        ev.as_mut_slice().sort_by(|a, b| a.total_cmp(b));
        if ev[0] <= 0.0 {
            return Err(invalid(format!("inertia is not positive definite (smallest moment {})", ev[0])));
        }
        if ev[0] + ev[1] < ev[2] * (1.0 - 1e-9) {
            return Err(invalid(format!("principal moments {:?} violate the triangle inequality", ev.as_slice())));
        }
        let inertia_inv = sym.try_inverse().ok_or_else(|| invalid("inertia is singular"))?;
        Ok(Self { mass, inertia: sym, inertia_inv })
    }

    /// A solid sphere of radius `radius`: `I = 2/5 m r^2 I_3`.
    pub fn solid_sphere(mass: f64, radius: f64) -> Result<Self, DynamicsError> {
        dimensions(&[radius])?;
        Self::new(mass, Mat3::identity() * (0.4 * mass * radius * radius))
    }

    /// A solid cylinder of radius `radius` and length `length` with its axis along `z`.
    pub fn solid_cylinder(mass: f64, radius: f64, length: f64) -> Result<Self, DynamicsError> {
        dimensions(&[radius, length])?;
        let t = mass * (3.0 * radius * radius + length * length) / 12.0;
        Self::new(mass, Mat3::from_diagonal(&Vec3::new(t, t, 0.5 * mass * radius * radius)))
    }

    /// A solid box with edge lengths `(a, b, c)` along `(x, y, z)`.
    pub fn solid_box(mass: f64, a: f64, b: f64, c: f64) -> Result<Self, DynamicsError> {
        dimensions(&[a, b, c])?;
        let k = mass / 12.0;
        Self::new(mass, Mat3::from_diagonal(&Vec3::new(k * (b * b + c * c), k * (a * a + c * c), k * (a * a + b * b))))
    }

    /// The mass `m`.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The barycentric inertia `I_B` (body frame).
    pub fn inertia(&self) -> &Mat3 {
        &self.inertia
    }

    /// `M_i = blkdiag(m I_3, I_B)` (eq. 17 per body).
    pub fn mass_matrix(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia);
        m
    }

    /// `M_i^{-1}`.
    pub fn mass_matrix_inverse(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() / self.mass));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia_inv);
        m
    }

    /// The skew-symmetric `C_i(V) = [[m w^, 0], [0, -(I_B w)^]]`, `C_i V = (w x m v, w x I_B w)`.
    pub fn coriolis_matrix(&self, twist: &Vec6) -> Mat6 {
        let w = Vec3::new(twist[3], twist[4], twist[5]);
        let mut c = Mat6::zeros();
        c.fixed_view_mut::<3, 3>(0, 0).copy_from(&(hat(&w) * self.mass));
        c.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-hat(&(self.inertia * w))));
        c
    }

    /// `C_i(V) V = (w x m v, w x I_B w)`.
    pub fn coriolis_wrench(&self, twist: &Vec6) -> Vec6 {
        let v = Vec3::new(twist[0], twist[1], twist[2]);
        let w = Vec3::new(twist[3], twist[4], twist[5]);
        let f = w.cross(&v) * self.mass;
        let m = w.cross(&(self.inertia * w));
        Vec6::new(f.x, f.y, f.z, m.x, m.y, m.z)
    }

    /// `N_i(g) = (-m R^T g_P, 0)`: minus the gravity load in body coordinates, for the
    /// gravity acceleration `gravity` in the palm frame.
    pub fn gravity_wrench(&self, pose: &Pose, gravity: &Vec3) -> Vec6 {
        let f = -(pose.rotation.inverse() * gravity) * self.mass;
        Vec6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
    }

    /// Kinetic energy `V^T M_i V / 2`.
    pub fn kinetic_energy(&self, twist: &Vec6) -> f64 {
        let v = Vec3::new(twist[0], twist[1], twist[2]);
        let w = Vec3::new(twist[3], twist[4], twist[5]);
        0.5 * (self.mass * v.norm_squared() + w.dot(&(self.inertia * w)))
    }

    /// Body momentum `M_i V = (m v, I_B w)`.
    pub fn momentum(&self, twist: &Vec6) -> Vec6 {
        self.mass_matrix() * twist
    }

    /// Eq. (17) per body: the wrench `F = M V_dot + C(V) V + N(g)` needed for the
    /// acceleration `accel` (body coordinates).
    pub fn inverse_dynamics(&self, pose: &Pose, twist: &Vec6, accel: &Vec6, gravity: &Vec3) -> Vec6 {
        self.mass_matrix() * accel + self.coriolis_wrench(twist) + self.gravity_wrench(pose, gravity)
    }

    /// The acceleration `V_dot = M^{-1} (F - C(V) V - N(g))` under the supplied wrench `F`.
    pub fn forward_dynamics(&self, pose: &Pose, twist: &Vec6, wrench: &Vec6, gravity: &Vec3) -> Vec6 {
        self.mass_matrix_inverse() * (wrench - self.coriolis_wrench(twist) - self.gravity_wrench(pose, gravity))
    }
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), DynamicsError> {
    if expected == found {
        Ok(())
    } else {
        Err(DynamicsError::Dimension { what, expected, found })
    }
}

fn block_diagonal(blocks: impl ExactSizeIterator<Item = Mat6>) -> DMatrix<f64> {
    let n = blocks.len();
    let mut m = DMatrix::zeros(6 * n, 6 * n);
    for (i, b) in blocks.enumerate() {
        m.fixed_view_mut::<6, 6>(6 * i, 6 * i).copy_from(&b);
    }
    m
}

fn stack(vs: impl ExactSizeIterator<Item = Vec6>) -> DVector<f64> {
    let n = vs.len();
    let mut out = DVector::zeros(6 * n);
    for (i, v) in vs.enumerate() {
        out.fixed_rows_mut::<6>(6 * i).copy_from(&v);
    }
    out
}

/// Stack body twists `V_1..V_n` into one `6n` vector.
pub fn stack_twists(twists: &[Vec6]) -> DVector<f64> {
    stack(twists.iter().copied())
}

/// Split a `6n` vector into `n` six-vectors; an error unless the length is a multiple of 6
/// equal to `6 n`.
pub fn split_twists(v: &DVector<f64>, n: usize) -> Result<Vec<Vec6>, DynamicsError> {
    check_len("stacked vector", 6 * n, v.len())?;
    Ok((0..n).map(|i| v.fixed_rows::<6>(6 * i).into_owned()).collect())
}

/// Eq. (20): `M = blkdiag(M_1, ..., M_n)` (6n x 6n).
pub fn mass_matrix(bodies: &[RigidBody]) -> DMatrix<f64> {
    block_diagonal(bodies.iter().map(RigidBody::mass_matrix))
}

/// Eq. (20): `C = blkdiag(C_1(V_1), ..., C_n(V_n))` (6n x 6n).
pub fn coriolis_matrix(bodies: &[RigidBody], twists: &[Vec6]) -> Result<DMatrix<f64>, DynamicsError> {
    check_len("twists", bodies.len(), twists.len())?;
    Ok(block_diagonal(bodies.iter().zip(twists).map(|(b, v)| b.coriolis_matrix(v))))
}

/// Eq. (20): `N = [N_1; ...; N_n]` (6n), minus the gravity loads.
pub fn gravity_vector(bodies: &[RigidBody], poses: &[Pose], gravity: &Vec3) -> Result<DVector<f64>, DynamicsError> {
    check_len("poses", bodies.len(), poses.len())?;
    Ok(stack(bodies.iter().zip(poses).map(|(b, g)| b.gravity_wrench(g, gravity))))
}

/// Total kinetic energy `sum_i V_i^T M_i V_i / 2`.
pub fn kinetic_energy(bodies: &[RigidBody], twists: &[Vec6]) -> Result<f64, DynamicsError> {
    check_len("twists", bodies.len(), twists.len())?;
    Ok(bodies.iter().zip(twists).map(|(b, v)| b.kinetic_energy(v)).sum())
}

/// Eq. (17) stacked: `F^B = M V_dot + C(V) V + N(g)` (6n), the wrenches needed for the
/// accelerations `accels`.
pub fn inverse_dynamics(
    bodies: &[RigidBody],
    states: &[BodyState],
    accels: &DVector<f64>,
    gravity: &Vec3,
) -> Result<DVector<f64>, DynamicsError> {
    check_len("states", bodies.len(), states.len())?;
    let a = split_twists(accels, bodies.len())?;
    Ok(stack(bodies.iter().zip(states).zip(&a).map(|((b, s), a)| b.inverse_dynamics(&s.pose, &s.twist, a, gravity))))
}

/// The accelerations `V_dot = M^{-1} (F^B - C V - N)` (6n) under the stacked wrench `F^B`.
pub fn forward_dynamics(
    bodies: &[RigidBody],
    states: &[BodyState],
    wrenches: &DVector<f64>,
    gravity: &Vec3,
) -> Result<DVector<f64>, DynamicsError> {
    check_len("states", bodies.len(), states.len())?;
    let f = split_twists(wrenches, bodies.len())?;
    Ok(stack(bodies.iter().zip(states).zip(&f).map(|((b, s), f)| b.forward_dynamics(&s.pose, &s.twist, f, gravity))))
}

/// Pose `g_{P B}` and body twist `V` of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// `g_{P B}`.
    pub pose: Pose,
    /// Body twist `(g^{-1} g_dot)^vee = (v, w)` at the barycentre.
    pub twist: Vec6,
}

/// A point of `SE(3)^n x R^m`: poses and a vector of other states (twists, contact
/// coordinates, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct LieState {
    /// The poses `g_1..g_n`.
    pub poses: Vec<Pose>,
    /// The vector part.
    pub x: DVector<f64>,
}

/// The time derivative at a [`LieState`]: body twists `g_j^{-1} g_j_dot` and `x_dot`.
#[derive(Debug, Clone, PartialEq)]
pub struct LieRate {
    /// One body twist per pose.
    pub twists: Vec<Vec6>,
    /// `dx/dt`, the length of `x`.
    pub x_dot: DVector<f64>,
}

fn advance(base: &LieState, rates: &[(&LieRate, f64)], h: f64) -> LieState {
    let poses = base
        .poses
        .iter()
        .enumerate()
        .map(|(j, g)| {
            let mut xi = Vec6::zeros();
            for (r, c) in rates {
                xi += r.twists[j] * *c;
            }
            g * exp_twist(&xi, h)
        })
        .collect();
    let mut x = base.x.clone();
    for (r, c) in rates {
        x.axpy(h * *c, &r.x_dot, 1.0);
    }
    LieState { poses, x }
}

fn check_rate(state: &LieState, r: &LieRate) -> Result<(), DynamicsError> {
    check_len("rate twists", state.poses.len(), r.twists.len())?;
    check_len("rate x_dot", state.x.len(), r.x_dot.len())?;
    if !(r.twists.iter().all(|v| v.iter().all(|e| e.is_finite())) && r.x_dot.iter().all(|e| e.is_finite())) {
        return Err(DynamicsError::NonFinite { what: "rate" });
    }
    Ok(())
}

/// One step of the fourth-order commutator-free Lie-group Runge-Kutta method CF4
/// (Celledoni, Marthinsen, Owren 2003) for `g_j_dot = g_j V_j^(t, y)`, `x_dot = f(t, y)`:
///
/// ```text
///   F1 = f(t, y)
///   Y2 = y exp(h/2 F1),                  F2 = f(t + h/2, Y2)
///   Y3 = y exp(h/2 F2),                  F3 = f(t + h/2, Y3)
///   Y4 = Y2 exp(h (F3 - F1/2)),          F4 = f(t + h, Y4)
///   y+ = y exp(h (F1/4 + F2/6 + F3/6 - F4/12)) exp(h (-F1/12 + F2/6 + F3/6 + F4/4))
/// ```
///
/// (exponentials of body twists act on the right, `exp_twist`; on the vector part `exp` is
/// translation and the scheme is classical RK4). `rate` may fail with its own error type.
pub fn lie_rk4_step<E, F>(state: &LieState, t: f64, h: f64, mut rate: F) -> Result<LieState, E>
where
    E: From<DynamicsError>,
    F: FnMut(f64, &LieState) -> Result<LieRate, E>,
{
    if !(h.is_finite() && h > 0.0) {
        return Err(DynamicsError::Step { h }.into());
    }
    let f1 = rate(t, state)?;
    check_rate(state, &f1)?;
    let y2 = advance(state, &[(&f1, 0.5)], h);
    let f2 = rate(t + 0.5 * h, &y2)?;
    check_rate(state, &f2)?;
    let y3 = advance(state, &[(&f2, 0.5)], h);
    let f3 = rate(t + 0.5 * h, &y3)?;
    check_rate(state, &f3)?;
    let y4 = advance(&y2, &[(&f3, 1.0), (&f1, -0.5)], h);
    let f4 = rate(t + h, &y4)?;
    check_rate(state, &f4)?;
    // poses: two exponentials; vector part: the classical RK4 weights (1/6, 1/3, 1/3, 1/6),
    // which is what the two translations compose to
    let a = [(&f1, 0.25), (&f2, 1.0 / 6.0), (&f3, 1.0 / 6.0), (&f4, -1.0 / 12.0)];
    let b = [(&f1, -1.0 / 12.0), (&f2, 1.0 / 6.0), (&f3, 1.0 / 6.0), (&f4, 0.25)];
    let out = advance(&advance(state, &a, h), &b, h);
    Ok(out)
}

fn states_to_lie(states: &[BodyState]) -> LieState {
    LieState { poses: states.iter().map(|s| s.pose).collect(), x: stack(states.iter().map(|s| s.twist)) }
}

fn lie_to_states(y: &LieState) -> Vec<BodyState> {
    y.poses
        .iter()
        .enumerate()
        .map(|(j, g)| BodyState { pose: *g, twist: y.x.fixed_rows::<6>(6 * j).into_owned() })
        .collect()
}

/// One RK4 step (CF4, [`lie_rk4_step`]) of free rigid bodies under the applied wrenches
/// `wrench(t, states)` (stacked `F^B`, 6n, body coordinates, as in eq. 16) and gravity
/// `gravity` (palm frame): `g_dot = g V^`, `V_dot = M^{-1}(F - C V - N)`.
pub fn rk4_step<E, W>(
    bodies: &[RigidBody],
    states: &[BodyState],
    gravity: &Vec3,
    t: f64,
    h: f64,
    mut wrench: W,
) -> Result<Vec<BodyState>, E>
where
    E: From<DynamicsError>,
    W: FnMut(f64, &[BodyState]) -> Result<DVector<f64>, E>,
{
    check_len("states", bodies.len(), states.len())?;
    let y = states_to_lie(states);
    let out = lie_rk4_step::<E, _>(&y, t, h, |t, y: &LieState| {
        let s = lie_to_states(y);
        let f = wrench(t, &s)?;
        let a = forward_dynamics(bodies, &s, &f, gravity)?;
        Ok(LieRate { twists: s.iter().map(|b| b.twist).collect(), x_dot: a })
    })?;
    Ok(lie_to_states(&out))
}

/// One semi-implicit (symplectic) Euler step: `V+ = V + h M^{-1}(F(t, g, V) - C V - N(g))`,
/// then `g+ = g exp(V+^ h)`. First order; cheaper than [`rk4_step`] (one wrench evaluation).
pub fn semi_implicit_euler_step<E, W>(
    bodies: &[RigidBody],
    states: &[BodyState],
    gravity: &Vec3,
    t: f64,
    h: f64,
    mut wrench: W,
) -> Result<Vec<BodyState>, E>
where
    E: From<DynamicsError>,
    W: FnMut(f64, &[BodyState]) -> Result<DVector<f64>, E>,
{
    check_len("states", bodies.len(), states.len())?;
    if !(h.is_finite() && h > 0.0) {
        return Err(DynamicsError::Step { h }.into());
    }
    let f = wrench(t, states)?;
    let a = forward_dynamics(bodies, states, &f, gravity)?;
    if !a.iter().all(|e| e.is_finite()) {
        return Err(DynamicsError::NonFinite { what: "acceleration" }.into());
    }
    Ok(states
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let twist = s.twist + a.fixed_rows::<6>(6 * j) * h;
            BodyState { pose: s.pose * exp_twist(&twist, h), twist }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_bodies_are_errors() {
        assert!(RigidBody::new(0.0, Mat3::identity()).is_err());
        assert!(RigidBody::new(1.0, -Mat3::identity()).is_err());
        assert!(RigidBody::new(1.0, Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 3.0))).is_err());
        let mut a = Mat3::identity();
        a[(0, 1)] = 0.5;
        assert!(RigidBody::new(1.0, a).is_err());
        assert!(RigidBody::solid_box(1.0, 0.1, 0.2, 0.3).is_ok());
        assert!(RigidBody::solid_sphere(1.0, -0.1).is_err());
        assert!(RigidBody::solid_cylinder(1.0, 0.1, f64::NAN).is_err());
    }

    #[test]
    fn coriolis_matrix_is_skew_and_matches_the_wrench() {
        let b = RigidBody::new(2.0, Mat3::new(0.3, 0.01, 0.0, 0.01, 0.2, 0.02, 0.0, 0.02, 0.25)).unwrap();
        let v = Vec6::new(0.3, -0.2, 0.5, 1.0, -0.7, 0.4);
        let c = b.coriolis_matrix(&v);
        assert!((c + c.transpose()).norm() < 1e-15);
        assert!((c * v - b.coriolis_wrench(&v)).norm() < 1e-14);
    }

    #[test]
    fn rigid_body_roundtrips_json_and_rejects_bad_inertia() {
        let b = RigidBody::solid_cylinder(0.1, 0.01, 0.05).unwrap();
        let text = serde_json::to_string(&b).unwrap();
        let back: RigidBody = serde_json::from_str(&text).unwrap();
        assert!((back.inertia() - b.inertia()).norm() < 1e-18);
        let bad = r#"{"mass": 1.0, "inertia": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 5.0]}"#;
        assert!(serde_json::from_str::<RigidBody>(bad).is_err());
    }

    #[test]
    fn step_size_and_dimension_errors() {
        let b = [RigidBody::solid_sphere(1.0, 0.1).unwrap()];
        let s = [BodyState { pose: Pose::identity(), twist: Vec6::zeros() }];
        let g = Vec3::zeros();
        let r = rk4_step::<DynamicsError, _>(&b, &s, &g, 0.0, -1.0, |_, _| Ok(DVector::zeros(6)));
        assert!(matches!(r, Err(DynamicsError::Step { .. })));
        let r = rk4_step::<DynamicsError, _>(&b, &s, &g, 0.0, 0.1, |_, _| Ok(DVector::zeros(5)));
        assert!(matches!(r, Err(DynamicsError::Dimension { .. })));
        assert!(coriolis_matrix(&b, &[]).is_err());
    }
}
