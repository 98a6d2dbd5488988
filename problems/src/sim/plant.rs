//! The simulated plant: the hand's bodies under the penalty springs of the connections
//! (eq. 9, unilateral, with slip), the tendon drive (eq. 7 with the motors held during a
//! tick) and gravity, as the rates of the state integrated by the closed loop (see
//! [`crate::sim::closed_loop`]).

#![allow(non_snake_case)]

use nalgebra::DVector;

use super::recording::ContactEvents;
use crate::error::ProblemError;
use crate::hand::{Hand, HandState};
use crate::mechanics::dynamics::{forward_dynamics, BodyState, LieRate, LieState, RigidBody};
use crate::mechanics::geometry::{wrench_transform, Vec6};
use crate::sim::task::unpack_coords;

/// Layout of the simulator's vector state.
pub(super) struct Layout {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) coords: usize,
    pub(super) springs: Vec<usize>,
    pub(super) len: usize,
}

impl Layout {
    pub(super) fn new(hand: &Hand) -> Self {
        let n = hand.num_bodies();
        let m = hand.connections.len();
        let coords = 6 * n;
        let mut springs = Vec::with_capacity(m);
        let mut o = coords + 5 * m;
        for c in &hand.connections {
            springs.push(o);
            o += c.kind.components();
        }
        Self { n, m, coords, springs, len: o }
    }

    pub(super) fn state(&self, y: &LieState) -> HandState {
        HandState {
            poses: y.poses.clone(),
            twists: (0..self.n).map(|i| y.x.fixed_rows::<6>(6 * i).into_owned()).collect(),
            contacts: unpack_coords(&y.x, self.coords, self.m),
        }
    }
}

/// The spring force (eq. 9 with damping, unilateral) of connection `c` for the state `s`
/// and its rate `sdot`.
fn spring_force(hand: &Hand, c: usize, s: &[f64], sdot: &[f64]) -> DVector<f64> {
    let conn = &hand.connections[c];
    let k = conn.kind.components();
    let nz = conn.kind.normal_component();
    let mut f = DVector::zeros(k);
    if s[nz] <= 0.0 {
        return f;
    }
    for j in 0..k {
        f[j] = conn.stiffness[j] * s[j] + conn.damping[j] * sdot[j];
    }
    f[nz] = f[nz].max(0.0);
    f
}

/// The tendon drive of one tick: commanded tensions and the route lengths at the tick.
pub(super) struct Drive {
    command: DVector<f64>,
    lengths: Vec<f64>,
}

impl Drive {
    pub(super) fn new(hand: &Hand, command: DVector<f64>, poses: &[crate::mechanics::geometry::Pose]) -> Self {
        Self { command, lengths: hand.tendons.iter().map(|t| t.length(poses)).collect() }
    }

    /// Eq. (7) with the motors held: `max(0, t^cmd + k (L - L_tick))`.
    fn tension(&self, hand: &Hand, j: usize, poses: &[crate::mechanics::geometry::Pose]) -> f64 {
        let t = &hand.tendons[j];
        (self.command[j] + t.stiffness * (t.length(poses) - self.lengths[j])).max(0.0)
    }
}

/// Actual contact forces and the rates of the vector state at `y` under the tendon drive.
pub(super) fn evaluate(
    hand: &Hand,
    bodies: &[RigidBody],
    lay: &Layout,
    drive: &Drive,
    y: &LieState,
    rates: bool,
) -> Result<(DVector<f64>, Option<LieRate>), ProblemError> {
    let st = lay.state(y);
    let poses = st.poses_with_ground();
    let twists = st.twists_with_ground();
    let mut F = DVector::zeros(6 * lay.n);
    let mut x_dot = DVector::zeros(lay.len);
    let s_total: usize = hand.connections.iter().map(|c| c.kind.components()).sum();
    let mut forces = DVector::zeros(s_total);
    let mut off = 0;
    for (c, conn) in hand.connections.iter().enumerate() {
        let fr = hand.connection_frame(c, &st.contacts[c])?;
        let (vs, vf) = hand.connection_twist(c, &poses, &twists, &fr);
        let rows = conn.kind.selected_rows();
        let k = rows.len();
        let so = lay.springs[c];
        let s: Vec<f64> = (0..k).map(|j| y.x[so + j]).collect();
        let sdot: Vec<f64> = rows.iter().map(|&r| vf[r]).collect();
        let f = spring_force(hand, c, &s, &sdot);
        forces.rows_mut(off, k).copy_from(&f);
        off += k;
        if !rates {
            continue;
        }
        let r = conn.contact_rates(c, &st.contacts[c], &vs)?;
        let b = lay.coords + 5 * c;
        x_dot[b] = r.alpha_i_dot[0];
        x_dot[b + 1] = r.alpha_i_dot[1];
        x_dot[b + 2] = r.alpha_k_dot[0];
        x_dot[b + 3] = r.alpha_k_dot[1];
        x_dot[b + 4] = r.psi_dot;
        for j in 0..k {
            x_dot[so + j] = sdot[j];
        }
        let mut w = Vec6::zeros();
        for (j, &r) in rows.iter().enumerate() {
            w[r] = f[j];
        }
        let (i, kk) = (conn.body, conn.other);
        let g_BkC = fr.force_frame;
        let g_BiC = poses[i].inverse() * poses[kk] * g_BkC;
        let wi = wrench_transform(&g_BiC) * w;
        for a in 0..6 {
            F[6 * (i - 1) + a] += wi[a];
        }
        if kk != 0 {
            let wk = wrench_transform(&g_BkC) * w;
            for a in 0..6 {
                F[6 * (kk - 1) + a] -= wk[a];
            }
        }
    }
    if !rates {
        return Ok((forces, None));
    }
    for (j, tendon) in hand.tendons.iter().enumerate() {
        let t = drive.tension(hand, j, &poses);
        let mut seen: Vec<usize> = Vec::with_capacity(4);
        for rp in &tendon.route {
            if rp.body == 0 || seen.contains(&rp.body) {
                continue;
            }
            seen.push(rp.body);
            let w = tendon.wrench_body(rp.body, &poses);
            for a in 0..6 {
                F[6 * (rp.body - 1) + a] += w[a] * t;
            }
        }
    }
    let bs: Vec<BodyState> = (0..lay.n).map(|i| BodyState { pose: st.poses[i], twist: st.twists[i] }).collect();
    let acc = forward_dynamics(bodies, &bs, &F, &hand.gravity)?;
    x_dot.rows_mut(0, 6 * lay.n).copy_from(&acc);
    Ok((forces, Some(LieRate { twists: st.twists, x_dot })))
}

/// Separation and slip handling after a step (module documentation); updates `events`.
pub(super) fn contact_events(hand: &Hand, lay: &Layout, y: &mut LieState, time: f64, events: &mut [ContactEvents]) {
    for (c, conn) in hand.connections.iter().enumerate() {
        let so = lay.springs[c];
        let k = conn.kind.components();
        let nz = conn.kind.normal_component();
        let sz = y.x[so + nz];
        if sz <= 0.0 {
            for j in (0..k).filter(|&j| j != nz) {
                y.x[so + j] = 0.0;
            }
            let e = &mut events[c];
            e.separations += 1;
            e.first_separation_s.get_or_insert(time);
            continue;
        }
        let fz = conn.stiffness[nz] * sz;
        let ft = ((conn.stiffness[0] * y.x[so]).powi(2) + (conn.stiffness[1] * y.x[so + 1]).powi(2)).sqrt();
        let cap = conn.limits.mu * fz;
        if ft > cap {
            let scale = cap / ft;
            y.x[so] *= scale;
            y.x[so + 1] *= scale;
            let e = &mut events[c];
            e.slips += 1;
            e.first_slip_s.get_or_insert(time);
        }
    }
}
