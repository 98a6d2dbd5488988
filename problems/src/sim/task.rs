//! The manipulation task of section VI.B and the control of section V: the reference
//! ellipse, the overall reference trajectory by differential inverse kinematics (eq. 33),
//! and the computed-torque law (eq. 34).
//!
//! # Reference
//!
//! The object's barycenter runs once around an ellipse in the plane spanned by
//! `axis_a`, `axis_b` (the hand file's `[task]`), starting and ending at its nominal
//! position `p0` (its top: the object swings `a` either way along `e_a` and dips `2 b`
//! along `-e_b`, so no finger has to reach more than `a` beyond its nominal grasp) with
//! constant orientation:
//! `p(t) = p0 + a sin phi e_a + b (cos phi - 1) e_b`, `phi = 2 pi s(t / T)`, where
//! `s(x) = 10 x^3 - 15 x^4 + 6 x^5` is the quintic smoothstep (zero velocity and acceleration
//! at both ends, so the hand starts and ends at rest; the paper does not say how its ellipse
//! is timed).
//!
//! # Differential inverse kinematics (eq. 33)
//!
//! Every connection constrains the relative twist of its bodies: `B^T V_rel = 0` in its
//! force frame, which for all connections together reads `G^T V = 0` with G the connection
//! matrix of eq. (13) (see [`crate::mechanics::connection::Connection::relative_displacement`]). Split
//! `V = (V_h, V_o)` into the hand's bodies and the object. Given the object's twist `V_o`,
//! [`differential_ik`] returns the hand twist of least kinetic energy that keeps every
//! constraint velocity at zero:
//!
//! ```text
//!   min V_h^T M_h V_h   s.t.  G_h^T V_h = -G_o^T V_o
//!   V_h = -M_h^-1 G_h (G_h^T M_h^-1 G_h)^+ G_o^T V_o          (= B(t) V_o, eq. 33)
//! ```
//!
//! (Cholesky of `G_h^T M_h^-1 G_h`, with an SVD pseudo-inverse if it is singular.)
//!
//! Rolling contacts are nonholonomic: integrated over one revolution of the object, the
//! least-energy solution alone lets the fingers drift along the hand's redundancy (the pads
//! roll along the object; about 30 degrees of contact latitude per revolution for the paper's
//! hand). A standard redundancy resolution adds, *inside the null space of the constraints*,
//! a posture term pulling each hand body towards its nominal pose: with
//! `V_pref = -k_posture e_h` (the [`pose_error`] to `hand.nominal`),
//! `V_h = V_pref - M_h^-1 G_h (G_h^T M_h^-1 G_h)^+ (G_o^T V_o + G_h^T V_pref)`, which still
//! satisfies `G_h^T V_h + G_o^T V_o = 0` exactly (`posture_gain = 0` gives the pure
//! least-energy solution). The
//! kinetic-energy metric makes the choice over the hand's redundancy independent of the
//! frames. That choice is narrow: in the paper's hand the constraints leave each finger one
//! self-motion (rolling the pad along the object in the flexion plane), while the finger's
//! axial spin, left free by the MCP point contact, is set by the object's motion. So a
//! closed object path does not bring the fingers back (about 20 degrees of spin on a
//! 10 x 6 mm ellipse), whatever the posture gain (0, 50 and 200 1/s give the same reference
//! to within a degree). The contact coordinates follow by Montana's equations
//! ([`crate::mechanics::rolling::contact_rates`]); [`reference_trajectory`] integrates both with
//! [`crate::mechanics::dynamics::lie_rk4_step`], one step per control tick.
//!
//! # Computed torque (eq. 34)
//!
//! `F^B = M (Vdot^r - K_v edot - K_p e) + C(V) V + N(g)` per body, with `K_p, K_v` = `kp`,
//! `kv` on the object and `kp_hand`, `kv_hand` on the hand's bodies (lower: for the reason
//! above the fingers' errors to their reference fight the object's), the configuration
//! error `e = (R^T (p - p^r), log(R^{r T} R))` (body frame) and
//! `edot = V - Ad_{g^{-1} g^r} V^r`. `Vdot^r` is the object's analytic acceleration and, for
//! the hand's bodies, the central difference of the reference twists between ticks.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, UnitQuaternion};

use crate::error::ProblemError;
use crate::hand::{Hand, HandState, TaskSettings};
use crate::mechanics::dynamics::{inverse_dynamics, lie_rk4_step, BodyState, LieRate, LieState, RigidBody};
use crate::mechanics::geometry::{adjoint, Pose, Vec3, Vec6};
use crate::mechanics::rolling::ContactCoordinates;
use crate::mechanics::surface::Vec2;

/// Bound on the sweeps of the SVD fallback of the differential IK (nalgebra's `try_svd`).
const SVD_MAX_ITERATIONS: usize = 1_000;
/// The reference ellipse of the object's barycenter (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Start (and end) point `p0` (palm frame).
    pub start: Vec3,
    /// Unit direction of the first semi-axis.
    pub axis_a: Vec3,
    /// Unit direction of the second semi-axis.
    pub axis_b: Vec3,
    /// Semi-axes (m).
    pub semi_axes: [f64; 2],
    /// Period T (s).
    pub duration: f64,
    /// The constant orientation `R` of the object.
    pub rotation: UnitQuaternion<f64>,
}

impl Ellipse {
    /// The ellipse of `task` starting at the pose `start` (its translation is `p0`, its
    /// rotation the constant orientation).
    pub fn new(task: &TaskSettings, start: &Pose) -> Self {
        Self {
            start: start.translation.vector,
            axis_a: task.axis_a,
            axis_b: task.axis_b,
            semi_axes: task.semi_axes,
            duration: task.duration,
            rotation: start.rotation,
        }
    }

    /// `(phi, phi_dot, phi_ddot)` at time t (clamped to [0, T]).
    pub fn phase(&self, t: f64) -> (f64, f64, f64) {
        let T = self.duration;
        let x = (t / T).clamp(0.0, 1.0);
        let tau = std::f64::consts::TAU;
        let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
        let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / T;
        let dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (T * T);
        (tau * s, tau * ds, tau * dds)
    }

    /// `p(t)`.
    pub fn position(&self, t: f64) -> Vec3 {
        let (phi, _, _) = self.phase(t);
        let [a, b] = self.semi_axes;
        self.start + self.axis_a * (a * phi.sin()) + self.axis_b * (b * (phi.cos() - 1.0))
    }

    /// `p_dot(t)`.
    pub fn velocity(&self, t: f64) -> Vec3 {
        let (phi, dphi, _) = self.phase(t);
        let [a, b] = self.semi_axes;
        (self.axis_a * (a * phi.cos()) + self.axis_b * (-b * phi.sin())) * dphi
    }

    /// `p_ddot(t)`.
    pub fn acceleration(&self, t: f64) -> Vec3 {
        let (phi, dphi, ddphi) = self.phase(t);
        let [a, b] = self.semi_axes;
        let tangent = self.axis_a * (a * phi.cos()) + self.axis_b * (-b * phi.sin());
        let normal = self.axis_a * (-a * phi.sin()) + self.axis_b * (-b * phi.cos());
        tangent * ddphi + normal * (dphi * dphi)
    }

    /// The object's reference pose at t.
    pub fn pose(&self, t: f64) -> Pose {
        Pose::from_parts(self.position(t).into(), self.rotation)
    }

    /// The object's reference body twist `(R^T p_dot, 0)` (constant orientation).
    pub fn twist(&self, t: f64) -> Vec6 {
        let v = self.rotation.inverse() * self.velocity(t);
        Vec6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0)
    }

    /// Its time derivative `(R^T p_ddot, 0)`.
    pub fn twist_rate(&self, t: f64) -> Vec6 {
        let a = self.rotation.inverse() * self.acceleration(t);
        Vec6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0)
    }
}

/// `G^T V` at `state`: the constrained relative velocity of every connection (its rows,
/// eq. 8 per unit time, with the sign of [`crate::mechanics::connection`]: `-B^T V_rel`).
pub fn constraint_velocity(
    hand: &Hand,
    state: &HandState,
    twists: &DVector<f64>,
) -> Result<DVector<f64>, ProblemError> {
    let mech = hand.mechanism(state)?;
    Ok(mech.connection_matrix().transpose() * twists)
}

/// Eq. (33): the twists of all bodies (6n, body coordinates, object included) that move
/// the object with the body twist `object_twist` and keep every constraint velocity zero,
/// minimising the hand's kinetic energy (module documentation).
pub fn differential_ik(
    hand: &Hand,
    state: &HandState,
    object_twist: &Vec6,
    posture_gain: f64,
) -> Result<DVector<f64>, ProblemError> {
    Embedding::new(hand, state)?.twists(hand, state, object_twist, posture_gain)
}

/// The matrix `B` of eq. (33) at one state, factored once: the hand rows and the object rows
/// of the connection matrix G and the inverse mass matrix of the hand's bodies.
struct Embedding {
    n: usize,
    o: usize,
    hand_rows: Vec<usize>,
    Go: DMatrix<f64>,
    Gh: DMatrix<f64>,
    MiGh: DMatrix<f64>,
    A: DMatrix<f64>,
}

impl Embedding {
    fn new(hand: &Hand, state: &HandState) -> Result<Self, ProblemError> {
        let n = hand.num_bodies();
        let o = hand.object - 1;
        let mech = hand.mechanism(state)?;
        let G = mech.connection_matrix();
        let s = G.ncols();
        let nh = 6 * (n - 1);
        // rows of the hand's bodies (all but the object) and of the object
        let hand_rows: Vec<usize> = (0..6 * n).filter(|r| r / 6 != o).collect();
        let Gh = DMatrix::from_fn(nh, s, |r, c| G[(hand_rows[r], c)]);
        let Go = G.rows(6 * o, 6).into_owned();
        let mut full_minv = DMatrix::zeros(nh, nh);
        for (row, i) in (0..n).filter(|&i| i != o).enumerate() {
            let mi = hand.bodies[i].rigid.mass_matrix_inverse();
            full_minv.view_mut((6 * row, 6 * row), (6, 6)).copy_from(&mi);
        }
        let MiGh = &full_minv * &Gh;
        let A = Gh.transpose() * &MiGh;
        Ok(Self { n, o, hand_rows, Go, Gh, MiGh, A })
    }

    /// `V = (V_h, object_twist)` with `V_h = V_pref - M_h^-1 G_h (G_h^T M_h^-1 G_h)^+
    /// (G_o^T V_o + G_h^T V_pref)`, `V_pref = -posture_gain e_h` (module documentation).
    /// Linear in `object_twist` when `posture_gain = 0` (then it maps accelerations too).
    fn twists(
        &self,
        hand: &Hand,
        state: &HandState,
        object_twist: &Vec6,
        posture_gain: f64,
    ) -> Result<DVector<f64>, ProblemError> {
        let nh = self.hand_rows.len();
        let mut Vpref = DVector::zeros(nh);
        if posture_gain > 0.0 {
            for (row, i) in (0..self.n).filter(|&i| i != self.o).enumerate() {
                let e = pose_error(&state.poses[i], &hand.nominal.poses[i]);
                Vpref.fixed_rows_mut::<6>(6 * row).copy_from(&(e * -posture_gain));
            }
        }
        let rhs = -(self.Go.transpose() * object_twist) - self.Gh.transpose() * &Vpref;
        let lambda = match self.A.clone().cholesky() {
            Some(ch) => ch.solve(&rhs),
            // nalgebra's plain svd() iterates without a bound (it hung on a hand file with an
            // absurd inertia): try_svd stops after SVD_MAX_ITERATIONS sweeps
            None => self
                .A
                .clone()
                .try_svd(true, true, f64::EPSILON, SVD_MAX_ITERATIONS)
                .ok_or_else(|| {
                    ProblemError::invalid("differential_ik", "the constraint system's SVD did not converge")
                })?
                .solve(&rhs, 1e-12)
                .map_err(|e| ProblemError::invalid("differential_ik", e))?,
        };
        let Vh = &self.MiGh * lambda + Vpref;
        let mut V = DVector::zeros(6 * self.n);
        for (r, &hr) in self.hand_rows.iter().enumerate() {
            V[hr] = Vh[r];
        }
        V.rows_mut(6 * self.o, 6).copy_from(object_twist);
        Ok(V)
    }
}

/// The overall reference trajectory sampled at the control ticks.
#[derive(Debug, Clone)]
pub struct Reference {
    /// The ellipse.
    pub ellipse: Ellipse,
    /// Tick period (s).
    pub dt: f64,
    /// The reference state (poses, twists from eq. 33, contact coordinates) at each tick.
    pub states: Vec<HandState>,
    /// The reference body accelerations `Vdot^r` (6n) at each tick.
    pub accels: Vec<DVector<f64>>,
}

/// Montana's rates of every connection's coordinates at `state` for the twists `twists`
/// (packed as `[alpha_i, alpha_k, psi]` per connection).
pub(crate) fn coordinate_rates(hand: &Hand, state: &HandState) -> Result<DVector<f64>, ProblemError> {
    let poses = state.poses_with_ground();
    let twists = state.twists_with_ground();
    let mut out = DVector::zeros(5 * hand.connections.len());
    for (c, conn) in hand.connections.iter().enumerate() {
        let fr = hand.connection_frame(c, &state.contacts[c])?;
        let (vs, _) = hand.connection_twist(c, &poses, &twists, &fr);
        let r = conn.contact_rates(c, &state.contacts[c], &vs)?;
        out.fixed_rows_mut::<5>(5 * c).copy_from_slice(&[
            r.alpha_i_dot[0],
            r.alpha_i_dot[1],
            r.alpha_k_dot[0],
            r.alpha_k_dot[1],
            r.psi_dot,
        ]);
    }
    Ok(out)
}

pub(crate) fn unpack_coords(x: &DVector<f64>, offset: usize, m: usize) -> Vec<ContactCoordinates> {
    (0..m)
        .map(|c| {
            let b = offset + 5 * c;
            ContactCoordinates::new(Vec2::new(x[b], x[b + 1]), Vec2::new(x[b + 2], x[b + 3]), x[b + 4])
        })
        .collect()
}

pub(crate) fn pack_coords(coords: &[ContactCoordinates], x: &mut DVector<f64>, offset: usize) {
    for (c, cc) in coords.iter().enumerate() {
        let b = offset + 5 * c;
        x[b] = cc.alpha_i[0];
        x[b + 1] = cc.alpha_i[1];
        x[b + 2] = cc.alpha_k[0];
        x[b + 3] = cc.alpha_k[1];
        x[b + 4] = cc.psi;
    }
}

fn split6(v: &DVector<f64>) -> Vec<Vec6> {
    (0..v.len() / 6).map(|i| v.fixed_rows::<6>(6 * i).into_owned()).collect()
}

/// Integrate eq. (33) from the nominal grasp: `ticks` samples `dt` apart (one CF4 step of
/// [`lie_rk4_step`] per tick, poses on SE(3), contact coordinates by Montana's equations).
pub fn reference_trajectory(hand: &Hand, ellipse: &Ellipse, ticks: usize, dt: f64) -> Result<Reference, ProblemError> {
    let m = hand.connections.len();
    let mut y = LieState { poses: hand.nominal.poses.clone(), x: DVector::zeros(5 * m) };
    pack_coords(&hand.nominal.contacts, &mut y.x, 0);
    let state_of = |y: &LieState, t: f64| -> Result<HandState, ProblemError> {
        let mut st = HandState { poses: y.poses.clone(), twists: Vec::new(), contacts: unpack_coords(&y.x, 0, m) };
        let v = differential_ik(hand, &st, &ellipse.twist(t), hand.control.posture_gain)?;
        st.twists = split6(&v);
        Ok(st)
    };
    let mut states = Vec::with_capacity(ticks + 1);
    for k in 0..=ticks {
        let t = k as f64 * dt;
        let at = |e: ProblemError| e.in_context(&format!("reference motion, tick {k}, t = {t:.4} s"));
        states.push(state_of(&y, t).map_err(at)?);
        if k == ticks {
            break;
        }
        y = lie_rk4_step::<ProblemError, _>(&y, t, dt, |t, y| {
            let st = state_of(y, t)?;
            let x_dot = coordinate_rates(hand, &st)?;
            Ok(LieRate { twists: st.twists, x_dot })
        })
        .map_err(at)?;
    }
    let n = hand.num_bodies();
    let o = hand.object - 1;
    let mut accels = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let (a, b, h) = if k == 0 { (0, 1, dt) } else { (k - 1, k + 1, 2.0 * dt) };
        let mut acc = DVector::zeros(6 * n);
        for i in 0..n {
            let d = (states[b].twists[i] - states[a].twists[i]) / h;
            acc.fixed_rows_mut::<6>(6 * i).copy_from(&d);
        }
        acc.fixed_rows_mut::<6>(6 * o).copy_from(&ellipse.twist_rate(k as f64 * dt));
        accels.push(acc);
    }
    states.truncate(ticks);
    Ok(Reference { ellipse: *ellipse, dt, states, accels })
}

/// The configuration error `e = (R^T (p - p^r), log(R^{rT} R))` of one body (body frame).
pub fn pose_error(actual: &Pose, reference: &Pose) -> Vec6 {
    let p = actual.rotation.inverse() * (actual.translation.vector - reference.translation.vector);
    let w = (reference.rotation.inverse() * actual.rotation).scaled_axis();
    Vec6::new(p.x, p.y, p.z, w.x, w.y, w.z)
}

/// Eq. (34): `F^B = M (Vdot^r - K_v edot - K_p e) + C(V) V + N(g)` (6n) for the actual
/// state `actual`, the reference state `reference` with accelerations `reference_accel`,
/// and the gains of `hand.control`: `kp`, `kv` on the object, `kp_hand`, `kv_hand` on every
/// other body (block-diagonal K_p, K_v).
pub fn computed_torque(
    hand: &Hand,
    bodies: &[RigidBody],
    actual: &HandState,
    reference: &HandState,
    reference_accel: &DVector<f64>,
) -> Result<DVector<f64>, ProblemError> {
    let n = hand.num_bodies();
    let c = &hand.control;
    let mut a = DVector::zeros(6 * n);
    let mut states = Vec::with_capacity(n);
    for i in 0..n {
        let g = actual.poses[i];
        let gr = reference.poses[i];
        let e = pose_error(&g, &gr);
        let edot = actual.twists[i] - adjoint(&(g.inverse() * gr)) * reference.twists[i];
        let (kp, kv) = if i + 1 == hand.object { (c.kp, c.kv) } else { (c.kp_hand, c.kv_hand) };
        let ai = reference_accel.fixed_rows::<6>(6 * i) - edot * kv - e * kp;
        a.fixed_rows_mut::<6>(6 * i).copy_from(&ai);
        states.push(BodyState { pose: g, twist: actual.twists[i] });
    }
    Ok(inverse_dynamics(bodies, &states, &a, &hand.gravity)?)
}
