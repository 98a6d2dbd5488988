//! Configurations of a [`Hand`]: pure-rolling joint placement, the nominal grasp, the
//! contact frames and the [`Mechanism`] at a state.

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector5};

use super::Hand;
use crate::error::ProblemError;
use crate::mechanics::connection::{Connection, ConnectionKind, ContactFrames};
use crate::mechanics::geometry::{adjoint, Pose, Vec3, Vec6};
use crate::mechanics::mechanism::{Body, Mechanism};
use crate::mechanics::rolling::{
    contact_point, contact_pose, relative_twist, rolling_rates, ContactCoordinates, NewtonOptions,
};
use crate::mechanics::surface::{Surface, Vec2};

/// The state of every body and contact: poses `g_PBi`, body twists, and the contact
/// coordinates of every connection.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HandState {
    /// `g_PBi` for bodies 1..n (`poses[i - 1]`).
    pub poses: Vec<Pose>,
    /// Body twists `(v, w)` for bodies 1..n.
    pub twists: Vec<Vec6>,
    /// Contact coordinates `(alpha_i, alpha_k, psi)` per connection.
    pub contacts: Vec<ContactCoordinates>,
}

impl HandState {
    /// `[identity (the palm), g_PB1, ..., g_PBn]`, the slice of [`crate::mechanics::mechanism`].
    pub fn poses_with_ground(&self) -> Vec<Pose> {
        let mut p = Vec::with_capacity(self.poses.len() + 1);
        p.push(Pose::identity());
        p.extend_from_slice(&self.poses);
        p
    }

    /// `[0, V_1, ..., V_n]`.
    pub fn twists_with_ground(&self) -> Vec<Vec6> {
        let mut v = Vec::with_capacity(self.twists.len() + 1);
        v.push(Vec6::zeros());
        v.extend_from_slice(&self.twists);
        v
    }
}

/// The frames of one connection at its contact coordinates, in the proximal body `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConnectionFrame {
    /// `g_{B_k S}`: the Gauss frame of k's surface at `alpha_k` (Montana's `C_{k,i}`).
    pub surface_frame: Pose,
    /// `g_{B_k C}`: the force frame of f (the Gauss frame; for a line contact turned by +90
    /// degrees about z so that x runs along the contact line).
    pub force_frame: Pose,
}

fn rz90() -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
    )
}

fn unpack(x: &Vector5<f64>) -> ContactCoordinates {
    ContactCoordinates::new(Vec2::new(x[0], x[1]), Vec2::new(x[2], x[3]), x[4])
}

fn rolling_err(field: &str, e: impl Into<ProblemError>) -> ProblemError {
    e.into().in_field(field)
}

/// Coarse grid search for the coordinates of the point of `surface` (on a body at `g`)
/// nearest to `target` (palm frame): the starting guess of [`contact_point`].
fn nearest_coords(surface: &dyn Surface, g: &Pose, target: &Vec3) -> Vec2 {
    let local = g.inverse() * Point3::from(*target);
    let mut best = (f64::INFINITY, Vec2::zeros());
    for iu in 0..48 {
        let u = -std::f64::consts::PI + (iu as f64 + 0.5) * std::f64::consts::PI / 24.0;
        for iv in 0..21 {
            let v = -1.25 + iv as f64 * 0.125;
            let a = Vec2::new(u, v);
            if !surface.in_domain(&a) {
                continue;
            }
            let d = (surface.point(&a) - local.coords).norm();
            if d < best.0 {
                best = (d, a);
            }
        }
    }
    best.1
}

impl Hand {
    /// The frames of connection `c` at the contact coordinates `coords`.
    pub fn connection_frame(&self, c: usize, coords: &ContactCoordinates) -> Result<ConnectionFrame, ProblemError> {
        let conn = &self.connections[c];
        let geom = conn
            .surface_other
            .geometry(&coords.alpha_k)
            .map_err(|e| rolling_err(&format!("connections[{c}] ({}).alpha_k", conn.name), e))?;
        let surface_frame = geom.pose();
        let force_frame = if conn.kind == ConnectionKind::LineContact { surface_frame * rz90() } else { surface_frame };
        Ok(ConnectionFrame { surface_frame, force_frame })
    }

    /// The relative twist of `k` with respect to `i` at connection `c`, in the surface frame
    /// `C_{k,i}` ([`crate::mechanics::rolling::relative_twist`], eq. 15 done right) and in the force
    /// frame (what eq. 8 constrains): `(surface, force)`.
    pub fn connection_twist(&self, c: usize, poses: &[Pose], twists: &[Vec6], frame: &ConnectionFrame) -> (Vec6, Vec6) {
        let conn = &self.connections[c];
        let (i, k) = (conn.body, conn.other);
        let vs = relative_twist(&poses[i], &twists[i], &poses[k], &twists[k], &frame.surface_frame);
        let vf = if conn.kind == ConnectionKind::LineContact { adjoint(&rz90().inverse()) * vs } else { vs };
        (vs, vf)
    }

    /// Pure rolling of joint `c` from its home by the angles `angles` (rad, one per rolling
    /// direction): Montana's eq. (14) integrated by RK4 (32 steps) with the constant rolling
    /// velocity `sum_d angles_d rolling_d` over unit time.
    pub fn roll_joint(&self, c: usize, angles: &[f64]) -> Result<ContactCoordinates, ProblemError> {
        let conn = &self.connections[c];
        let mut omega = Vec2::zeros();
        for (a, r) in angles.iter().zip(&conn.rolling) {
            omega += r * *a;
        }
        let field = format!("connections[{c}] ({})", conn.name);
        let rate = |x: &Vector5<f64>| -> Result<Vector5<f64>, ProblemError> {
            let r = rolling_rates(&conn.surface_body, &conn.surface_other, &unpack(x), &omega)
                .map_err(|e| rolling_err(&field, e))?;
            Ok(Vector5::new(r.alpha_i_dot[0], r.alpha_i_dot[1], r.alpha_k_dot[0], r.alpha_k_dot[1], r.psi_dot))
        };
        let mut x = Vector5::new(0.0, 0.0, 0.0, 0.0, conn.home_psi);
        let steps = 32;
        let h = 1.0 / steps as f64;
        for _ in 0..steps {
            let k1 = rate(&x)?;
            let k2 = rate(&(x + k1 * (0.5 * h)))?;
            let k3 = rate(&(x + k2 * (0.5 * h)))?;
            let k4 = rate(&(x + k3 * h))?;
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        Ok(unpack(&x))
    }

    /// Poses of finger `f`'s phalanges (proximal to distal) and its joints' contact
    /// coordinates at the joint angles `angles` (rad, per joint, per rolling direction).
    pub fn finger_configuration(
        &self,
        f: usize,
        angles: &[Vec<f64>],
    ) -> Result<(Vec<Pose>, Vec<ContactCoordinates>), ProblemError> {
        let finger = &self.fingers[f];
        let mut poses = Vec::new();
        let mut coords = Vec::new();
        let mut g_prox = Pose::identity();
        for (j, &c) in finger.connections[..finger.bodies.len()].iter().enumerate() {
            let conn = &self.connections[c];
            let cc = self.roll_joint(c, &angles[j])?;
            let g_ik = contact_pose(&conn.surface_body, &conn.surface_other, &cc)
                .map_err(|e| rolling_err(&format!("connections[{c}] ({})", conn.name), e))?;
            let g = g_prox * g_ik.inverse();
            poses.push(g);
            coords.push(cc);
            g_prox = g;
        }
        Ok((poses, coords))
    }

    fn object_pose(&self) -> Pose {
        Pose::from_parts(Translation3::from(self.object_centre), self.object_rotation)
    }

    /// The geometric contact of finger `f`'s pad with the object for the finger poses
    /// `poses` and the object pose `g_obj`, from a coarse-grid guess.
    fn pad_contact(
        &self,
        f: usize,
        poses: &[Pose],
        g_obj: &Pose,
    ) -> Result<crate::mechanics::rolling::GeometricContact, ProblemError> {
        let finger = &self.fingers[f];
        let c = *finger.connections.last().expect("a finger has a pad");
        let conn = &self.connections[c];
        let j = finger.bodies.iter().position(|&b| b == conn.body).expect("pad on a phalanx");
        let g_pad = poses[j];
        let gi = nearest_coords(&conn.surface_body, &g_pad, &g_obj.translation.vector);
        let pad_point = g_pad * Point3::from(conn.surface_body.point(&gi));
        let gk = nearest_coords(&conn.surface_other, g_obj, &pad_point.coords);
        let opts = NewtonOptions { tolerance: 1e-13, max_iterations: 100 };
        contact_point(&g_pad, &conn.surface_body, g_obj, &conn.surface_other, &gi, &gk, &opts)
            .map_err(|e| rolling_err(&format!("connections[{c}] ({})", conn.name), e))
    }

    /// The nominal grasp: every finger closed along its `grip` until its pad touches the
    /// object at its nominal pose (secant iteration on the contact gap), at rest.
    pub(crate) fn nominal_grasp(&self) -> Result<HandState, ProblemError> {
        let n = self.num_bodies();
        let mut poses = vec![Pose::identity(); n];
        let mut contacts = vec![ContactCoordinates::new(Vec2::zeros(), Vec2::zeros(), 0.0); self.connections.len()];
        let g_obj = self.object_pose();
        poses[self.object - 1] = g_obj;
        for (f, finger) in self.fingers.iter().enumerate() {
            let field = format!("fingers[{f}] ({}).grip", finger.name);
            let angles_at = |s: f64| -> Vec<Vec<f64>> {
                finger
                    .angles
                    .iter()
                    .zip(&finger.grip)
                    .map(|(a, g)| a.iter().zip(g).map(|(a, g)| a + s * g * std::f64::consts::PI / 180.0).collect())
                    .collect()
            };
            let gap = |s: f64| -> Result<f64, ProblemError> {
                let (p, _) = self.finger_configuration(f, &angles_at(s))?;
                Ok(self.pad_contact(f, &p, &g_obj)?.gap)
            };
            // secant on the gap (degrees of grip)
            let (mut s0, mut s1) = (0.0, 1.0);
            let (mut g0, mut g1) = (gap(s0)?, gap(s1)?);
            let mut converged = false;
            for _ in 0..60 {
                if g1.abs() < 1e-12 {
                    converged = true;
                    break;
                }
                let d = g1 - g0;
                if d == 0.0 || !d.is_finite() {
                    break;
                }
                let s2 = s1 - g1 * (s1 - s0) / d;
                let s2 = s2.clamp(s1 - 20.0, s1 + 20.0);
                s0 = s1;
                g0 = g1;
                s1 = s2;
                g1 = gap(s1)?;
            }
            if !converged {
                return Err(ProblemError::invalid(
                    field,
                    if g1 < 0.0 {
                        format!(
                            "the pad overlaps the object ({:e} m inside it where moving along the grip direction \
                             stopped): open the finger's angles_deg, or move the finger base and the object apart",
                            -g1
                        )
                    } else {
                        format!("the pad does not reach the object along the grip direction (gap {g1:e} m)")
                    },
                ));
            }
            let (p, cc) = self.finger_configuration(f, &angles_at(s1))?;
            let pad = self.pad_contact(f, &p, &g_obj)?;
            for (j, &b) in finger.bodies.iter().enumerate() {
                poses[b - 1] = p[j];
            }
            for (j, &c) in finger.connections[..finger.bodies.len()].iter().enumerate() {
                contacts[c] = cc[j];
            }
            contacts[*finger.connections.last().expect("pad")] = pad.coords;
        }
        Ok(HandState { poses, twists: vec![Vec6::zeros(); n], contacts })
    }

    /// The mechanism of section II at `state`: bodies at their poses, every connection's
    /// force frame `C_{k,i}` at its contact coordinates, the tendons.
    pub fn mechanism(&self, state: &HandState) -> Result<Mechanism, ProblemError> {
        let poses = state.poses_with_ground();
        if state.poses.len() != self.num_bodies() || state.contacts.len() != self.connections.len() {
            return Err(ProblemError::Dimension {
                field: "state".into(),
                expected: format!("{} poses and {} contacts", self.num_bodies(), self.connections.len()),
                found: format!("{} poses and {} contacts", state.poses.len(), state.contacts.len()),
            });
        }
        let bodies = self
            .bodies
            .iter()
            .zip(&state.poses)
            .map(|(b, g)| Body::new(b.name.clone(), b.rigid.mass(), *b.rigid.inertia(), *g))
            .collect();
        let mut connections = Vec::with_capacity(self.connections.len());
        for (c, conn) in self.connections.iter().enumerate() {
            let fr = self.connection_frame(c, &state.contacts[c])?;
            let g_PC = poses[conn.other] * fr.force_frame;
            let frames = ContactFrames::from_world(&g_PC, conn.body, conn.other, &poses)?;
            connections.push(Connection::new(
                conn.name.clone(),
                conn.kind,
                conn.body,
                conn.other,
                frames,
                conn.stiffness.clone(),
                conn.limits,
            ));
        }
        Mechanism::new(bodies, connections, self.tendons.clone())
    }
}
