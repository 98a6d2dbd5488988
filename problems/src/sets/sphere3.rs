//! `sphere3`: a sphere held by three soft-finger contacts, under gravity and seeded random
//! disturbance wrenches.
//!
//! # The mechanism
//!
//! One body (n = 1): a sphere of radius [`RADIUS`] and mass [`MASS`] (inertia `2/5 m r^2`),
//! at the pose [`sphere_pose`] (its body frame is rotated with respect to P on purpose, so
//! that the set exercises the frame transformations; the physics does not depend on it).
//! Three fingertips touch it at azimuths 0, 120, 240 degrees and latitude [`LATITUDE`]
//! (slightly below the equator, so the normal forces also lift). Each fingertip is a
//! ground connection of kind soft finger (c = 4: fx, fy, fz, mz) whose frame `C_{0,1}` has
//! `z` along the inward normal of the sphere (the fingertip's outward normal, so `f_z > 0`
//! squeezes), `x` horizontal; it is **actuated** (a stiffly servoed fingertip): its 4
//! components get virtual motors, so `Gammabar = I_12` and `E` spans `N(Gbar)`, e = 12 - 6 = 6.
//! Stiffness 1e4 N/m (forces) and 1 N m/rad (torsion). Limits: mu 0.8, mu_t 0.005 m,
//! f_min 0.1 N, f_max 10 N, unit weights; kappa 0.05 N, norm smoothing 1e-3.
//! This is the geometry of `shared/data/reference-sphere3.json` (tested).
//!
//! # The instances
//!
//! `F^B = -(weight) - (disturbance)`, the disturbance a force uniform in the ball of radius
//! [`DISTURBANCE_FORCE`] and a couple uniform in the ball of radius [`DISTURBANCE_MOMENT`]
//! at the center (ChaCha8, seed [`SEED`]): [`FEASIBLE`] instances `sphere3/000`...
//!
//! Then [`INFEASIBLE`] instances `sphere3/infeasible-00`... whose disturbance is a force of
//! 40 + 5 k N (k = 0, 1, ...) in a seeded random direction. **They are infeasible for
//! sure**: the force rows of `Gbar fbar = F^B`, rotated to P, say `sum_c f_c = F` (the net
//! force F of F^B, |F| >= 40 - 0.981 N), while the max-force row of Table I bounds each
//! `||f_c|| <= ||f_c||_eps <= f_max = 10` N, so `|F| <= sum_c ||f_c|| <= 30 N < 39 N`.

use nalgebra::{DVector, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::ProblemError;
use crate::mechanics::connection::{Connection, ConnectionKind, ConnectionLimits, ContactFrames};
use crate::mechanics::geometry::{frame_from_normal, Mat3, Pose, Vec3};
use crate::mechanics::mechanism::{Body, Mechanism, ProblemSettings};
use crate::problem::InternalForceProblem;

/// Sphere radius (m).
pub const RADIUS: f64 = 0.03;
/// Sphere mass (kg).
pub const MASS: f64 = 0.1;
/// Latitude of the three contacts (rad, negative = below the equator).
pub const LATITUDE: f64 = -0.3;
/// Gravity (m/s^2), along -z of P.
pub const GRAVITY: f64 = 9.81;
/// Radius of the ball of disturbance forces (N).
pub const DISTURBANCE_FORCE: f64 = 2.0;
/// Radius of the ball of disturbance couples (N m).
pub const DISTURBANCE_MOMENT: f64 = 0.02;
/// Number of regular instances.
pub const FEASIBLE: usize = 100;
/// Number of certainly infeasible instances.
pub const INFEASIBLE: usize = 4;
/// Seed of the ChaCha8 generator.
pub const SEED: u64 = 0x5EED_0003;

/// Problem settings of the set.
pub const SETTINGS: ProblemSettings = ProblemSettings { kappa: 0.05, norm_smoothing: 1e-3 };

/// Contact limits of every fingertip.
pub const LIMITS: ConnectionLimits =
    ConnectionLimits { mu: 0.8, torsion_mu: Some(0.005), f_min: 0.1, f_max: 10.0, weights: [1.0, 1.0, 1.0] };

/// The pose of the sphere in the set: center (0.02, -0.01, 0.12) m, body frame rotated.
pub fn sphere_pose() -> Pose {
    Pose::from_parts(
        Vector3::new(0.02, -0.01, 0.12).into(),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.5, 0.8)),
    )
}

/// The sphere with its three actuated soft-finger contacts, the sphere at `pose` (the
/// contact points are placed about its center with P's orientation: azimuths 0, 120, 240
/// degrees, latitude [`LATITUDE`]).
pub fn mechanism(pose: &Pose) -> Result<Mechanism, ProblemError> {
    let inertia = Mat3::identity() * (0.4 * MASS * RADIUS * RADIUS);
    let bodies = vec![Body::new("sphere", MASS, inertia, *pose)];
    let poses = [Pose::identity(), *pose];
    let center = pose.translation.vector;
    let mut connections = Vec::new();
    for k in 0..3 {
        let az = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
        let n = Vec3::new(LATITUDE.cos() * az.cos(), LATITUDE.cos() * az.sin(), LATITUDE.sin());
        let origin = center + n * RADIUS;
        // z: the fingertip's outward normal (into the sphere); x horizontal, n x e_z
        let g_pc = frame_from_normal(&origin, &(-n), &n.cross(&Vec3::z()))
            .ok_or_else(|| ProblemError::invalid("sphere3", "degenerate contact frame"))?;
        let frames = ContactFrames::from_world(&g_pc, 1, 0, &poses)?;
        connections.push(
            Connection::new(
                format!("contact{}", k + 1),
                ConnectionKind::SoftFinger,
                1,
                0,
                frames,
                vec![1e4, 1e4, 1e4, 1.0],
                LIMITS,
            )
            .with_actuation(),
        );
    }
    Mechanism::new(bodies, connections, Vec::new())
}

/// A point uniform in the ball of radius `r`.
fn in_ball(rng: &mut ChaCha8Rng, r: f64) -> Vec3 {
    loop {
        let v = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if v.norm_squared() <= 1.0 {
            return v * r;
        }
    }
}

/// A unit vector uniform on the sphere.
fn direction(rng: &mut ChaCha8Rng) -> Vec3 {
    loop {
        let v = in_ball(rng, 1.0);
        let n = v.norm();
        if n > 1e-3 {
            return v / n;
        }
    }
}

/// F^B for a disturbance force `force` and couple `couple` (P coordinates) at the center.
fn wrench(m: &Mechanism, force: &Vec3, couple: &Vec3) -> Result<DVector<f64>, ProblemError> {
    let center = m.bodies()[0].pose.translation.vector;
    let mut w = m.gravity_wrench(&Vec3::new(0.0, 0.0, -GRAVITY));
    let load = m.load_wrench(1, &center, force, couple)?;
    for i in 0..6 {
        w[i] -= load[i];
    }
    Ok(w)
}

/// The instances of the set (see the module docs), in order: `sphere3/000`..`sphere3/099`,
/// then `sphere3/infeasible-00`..`sphere3/infeasible-03`.
pub fn instances() -> Result<Vec<InternalForceProblem>, ProblemError> {
    let mech = mechanism(&sphere_pose())?;
    let asm = mech.assemble()?;
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut out = Vec::with_capacity(FEASIBLE + INFEASIBLE);
    for k in 0..FEASIBLE {
        let f = in_ball(&mut rng, DISTURBANCE_FORCE);
        let c = in_ball(&mut rng, DISTURBANCE_MOMENT);
        out.push(asm.problem(format!("sphere3/{k:03}"), &wrench(&mech, &f, &c)?, &SETTINGS)?);
    }
    for k in 0..INFEASIBLE {
        let f = direction(&mut rng) * (40.0 + 5.0 * k as f64);
        let c = in_ball(&mut rng, DISTURBANCE_MOMENT);
        out.push(asm.problem(format!("sphere3/infeasible-{k:02}"), &wrench(&mech, &f, &c)?, &SETTINGS)?);
    }
    Ok(out)
}
