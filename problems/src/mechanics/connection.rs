//! Connections between two bodies or a body and the ground (paper section II.C, eqs. 8-13).
//!
//! # Conventions
//!
//! - A connection joins `body` = i (>= 1) and `other` = k (0 = the ground/environment, or
//!   another body). Its force vector `f` (c components) is the force **exerted by k on i**,
//!   expressed in the contact frame `C_{k,i}` (fixed to k), exactly as in eq. (9).
//! - `C_{k,i}` and `C_{i,k}` are normalized Gauss frames: origin at the common contact point,
//!   x, y tangent, z the outward normal of the surface they belong to. So `z` of `C_{k,i}`
//!   points from k into i, and **`f_z > 0` is compressive** (k pushes i away): the sign the
//!   min-normal-force row of Table I needs (docs/model.md, section 2.4).
//! - Wrenches are `(f, m)` (force first). The wrench basis `B` (6 x c, eqs. 8, 10) selects
//!   the constrained directions; the components of `f` are, in this order:
//!
//!   | kind | c | components of `f` | enter the `beta` term of eq. (25) |
//!   |---|---|---|---|
//!   | [`ConnectionKind::PointContact`] | 3 | fx fy fz | none |
//!   | [`ConnectionKind::SoftFinger`] | 4 | fx fy fz mz | mz |
//!   | [`ConnectionKind::LineContact`] | 5 | fx fy fz my mz | my mz |
//!   | [`ConnectionKind::Rigid`] | 6 | fx fy fz mx my mz | mx my mz |
//!
//!   A line contact has its contact line along the x axis of `C_{k,i}`: rolling about x is
//!   its one free rotation.
//! - The wrench on i, in `B_i` coordinates, is `G_ki f` with `G_ki = Ad_{g_{B_i C_{k,i}}}^{-T} B`
//!   (eq. 10); the reaction on k, in `B_k` coordinates, is `-Ad_{g_{B_k C_{k,i}}}^{-T} B f`.
//!   Each connection appears once in the global `f` (eq. 12).
//! - Displacements are body twists at the current configuration (`g_PBi -> g_PBi exp(dx_i^)`),
//!   so the body Jacobians of eq. (8) are identities and
//!   `dC = B^T (Ad_{g_{C B_k}} dx_k - Ad_{g_{C B_i}} dx_i)`.
//! - Pose slices (`poses`) are indexed by body number: `poses[0]` is the ground (the palm
//!   frame P, the identity), `poses[i] = g_PBi`.
//!
//! An `actuated` ground connection has its ground-side frame displaced by motors (a stiffly
//! servoed finger tip): each of its c components gets a virtual motor in `Gammabar`
//! (see [`crate::mechanics::mechanism`]).

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use crate::error::ProblemError;
use crate::mechanics::geometry::{adjoint, opposite_frame, wrench_transform, Pose, Vec3, Vec6};
use crate::problem::ContactLimits;

/// The type of a connection: which relative motions it constrains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConnectionKind {
    /// Frictional point contact: forces only (c = 3).
    PointContact,
    /// Soft finger: forces and the moment about the normal z (c = 4).
    SoftFinger,
    /// Line contact along the frame's x axis: forces and moments about y and z (c = 5).
    LineContact,
    /// Rigid (welded) connection: the full wrench (c = 6).
    Rigid,
}

impl ConnectionKind {
    /// The rows of the wrench `(fx, fy, fz, mx, my, mz)` selected by `B`, in the order of `f`.
    pub fn selected_rows(self) -> &'static [usize] {
        match self {
            Self::PointContact => &[0, 1, 2],
            Self::SoftFinger => &[0, 1, 2, 5],
            Self::LineContact => &[0, 1, 2, 4, 5],
            Self::Rigid => &[0, 1, 2, 3, 4, 5],
        }
    }

    /// c, the number of constrained directions (components of `f`).
    pub fn components(self) -> usize {
        self.selected_rows().len()
    }

    /// The wrench basis `B` (6 x c) of eqs. (8) and (10), in the contact frame.
    pub fn wrench_basis(self) -> DMatrix<f64> {
        let rows = self.selected_rows();
        DMatrix::from_fn(6, rows.len(), |r, j| if rows[j] == r { 1.0 } else { 0.0 })
    }

    /// Positions within `f` of the moment components that enter the `beta ||m||` term of the
    /// friction row of Table I (eq. 25). Empty for a point contact.
    pub fn friction_moments(self) -> &'static [usize] {
        match self {
            Self::PointContact => &[],
            Self::SoftFinger => &[3],
            Self::LineContact => &[3, 4],
            Self::Rigid => &[3, 4, 5],
        }
    }

    /// Position within `f` of the normal (compressive) force `f_z`.
    pub fn normal_component(self) -> usize {
        2
    }

    /// A short lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Self::PointContact => "point-contact",
            Self::SoftFinger => "soft-finger",
            Self::LineContact => "line-contact",
            Self::Rigid => "rigid",
        }
    }
}

/// Limits and weights of one connection (one block of Table I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConnectionLimits {
    /// Coulomb friction coefficient mu > 0.
    pub mu: f64,
    /// Torsional friction coefficient mu_t (a length, m) of `beta = 1/mu_t`; required for
    /// kinds with moment components, ignored for a point contact.
    pub torsion_mu: Option<f64>,
    /// Minimum compressive normal force f_min (N).
    pub f_min: f64,
    /// Maximum force modulus f_max (N).
    pub f_max: f64,
    /// Weights of [max force, min normal, friction] in eq. (30).
    pub weights: [f64; 3],
}

/// The two Gauss frames of a connection at the current configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFrames {
    /// `g_{B_i C_{i,k}}`: the frame on `body` (z its outward normal, pointing into `other`).
    pub on_body: Pose,
    /// `g_{B_k C_{k,i}}` (`g_{P C_{k,i}}` for the ground): the frame on `other`, in which
    /// `f` is expressed (z its outward normal, pointing into `body`).
    pub on_other: Pose,
}

impl ContactFrames {
    /// Both frames from `C_{k,i}` given in palm coordinates (`g_{P C_{k,i}}`), with
    /// `C_{i,k}` = [`opposite_frame`] (same origin and x axis, psi = 0).
    ///
    /// `poses[0]` is the ground; errors when `body` or `other` has no pose.
    pub fn from_world(g_PC: &Pose, body: usize, other: usize, poses: &[Pose]) -> Result<Self, ProblemError> {
        let get = |ix: usize, field: &str| {
            poses.get(ix).copied().ok_or_else(|| {
                ProblemError::invalid(field, format!("body index {ix} has no pose ({} poses)", poses.len()))
            })
        };
        let gi = get(body, "body")?;
        let gk = get(other, "other")?;
        Ok(Self { on_body: gi.inverse() * opposite_frame(g_PC), on_other: gk.inverse() * g_PC })
    }
}

/// One connection of the mechanism (a joint or a contact), see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Name, e.g. `finger/pip`.
    pub name: String,
    /// Kind (sets c and B).
    pub kind: ConnectionKind,
    /// i >= 1: the body `f` acts on.
    pub body: usize,
    /// k: the body (or 0 = ground) exerting `f`; `other != body`.
    pub other: usize,
    /// The two Gauss frames.
    pub frames: ContactFrames,
    /// Diagonal of the contact stiffness K_{i,k} (c entries > 0; N/m for forces, N m/rad for
    /// moments), eq. (9).
    pub stiffness: Vec<f64>,
    /// Limits of Table I.
    pub limits: ConnectionLimits,
    /// Ground connection whose ground-side frame is displaced by motors: its c components
    /// get virtual motors in `Gammabar`. Only allowed when `other == 0`.
    pub actuated: bool,
}

fn pose_is_finite(g: &Pose) -> bool {
    g.translation.vector.iter().all(|v| v.is_finite()) && g.rotation.coords.iter().all(|v| v.is_finite())
}

impl Connection {
    /// A non-actuated connection (validated by [`crate::mechanics::mechanism::Mechanism::new`]).
    pub fn new(
        name: impl Into<String>,
        kind: ConnectionKind,
        body: usize,
        other: usize,
        frames: ContactFrames,
        stiffness: Vec<f64>,
        limits: ConnectionLimits,
    ) -> Self {
        Self { name: name.into(), kind, body, other, frames, stiffness, limits, actuated: false }
    }

    /// The same connection, declared actuated (see [`Connection::actuated`]).
    pub fn with_actuation(mut self) -> Self {
        self.actuated = true;
        self
    }

    /// c.
    pub fn components(&self) -> usize {
        self.kind.components()
    }

    /// `g_{P C_{k,i}}`: the force frame in palm coordinates.
    pub fn force_frame(&self, poses: &[Pose]) -> Pose {
        poses[self.other] * self.frames.on_other
    }

    /// `g_{P C_{i,k}}`: the body-side Gauss frame in palm coordinates.
    pub fn body_frame(&self, poses: &[Pose]) -> Pose {
        poses[self.body] * self.frames.on_body
    }

    /// `G_ki = Ad_{g_{B_i C_{k,i}}}^{-T} B` (eq. 10), 6 x c: the wrench on `body` in `B_i`
    /// coordinates per unit component of `f`.
    pub fn wrench_on_body(&self, poses: &[Pose]) -> DMatrix<f64> {
        let g_BiC = poses[self.body].inverse() * self.force_frame(poses);
        to_dmatrix6(&wrench_transform(&g_BiC)) * self.kind.wrench_basis()
    }

    /// The reaction on `other` in `B_k` coordinates, `-Ad_{g_{B_k C_{k,i}}}^{-T} B` (6 x c);
    /// `None` for a ground connection (the ground is not in F^B).
    pub fn wrench_on_other(&self, _poses: &[Pose]) -> Option<DMatrix<f64>> {
        if self.other == 0 {
            return None;
        }
        Some(-to_dmatrix6(&wrench_transform(&self.frames.on_other)) * self.kind.wrench_basis())
    }

    /// The constrained relative displacement of eq. (8), `dC = B^T (Ad_{g_{C B_k}} dx_k -
    /// Ad_{g_{C B_i}} dx_i)` in `C_{k,i}` coordinates, for body-twist displacements `dx_body`
    /// of i and `dx_other` of k (ignored for the ground). Equals `-G^T dx` restricted to this
    /// connection (the stiffness law `f = K dC` is restoring).
    pub fn relative_displacement(&self, poses: &[Pose], dx_body: &Vec6, dx_other: &Vec6) -> DVector<f64> {
        let g_PC = self.force_frame(poses);
        let g_CBi = g_PC.inverse() * poses[self.body];
        let mut rel = -(adjoint(&g_CBi) * dx_body);
        if self.other != 0 {
            let g_CBk = self.frames.on_other.inverse();
            rel += adjoint(&g_CBk) * dx_other;
        }
        let rows = self.kind.selected_rows();
        DVector::from_iterator(rows.len(), rows.iter().map(|&r| rel[r]))
    }

    /// The contact's block of Table I for fbar, with its components starting at `offset`.
    pub fn contact_limits(&self, offset: usize) -> ContactLimits {
        let moments = self.kind.friction_moments();
        ContactLimits {
            name: self.name.clone(),
            force: vec![offset, offset + 1, offset + 2],
            moment: moments.iter().map(|m| offset + m).collect(),
            normal: offset + self.kind.normal_component(),
            mu: self.limits.mu,
            torsion_mu: if moments.is_empty() { None } else { self.limits.torsion_mu },
            f_min: self.limits.f_min,
            f_max: self.limits.f_max,
            weights: self.limits.weights,
        }
    }

    /// Check indices, stiffness, limits and the consistency of the two frames (same origin
    /// within `1e-9 (1 + |origin|)` m, opposite normals within `1e-9`) at `poses`
    /// (`poses.len() = n + 1`). `index` is used in the error's field path.
    pub fn validate(&self, index: usize, poses: &[Pose]) -> Result<(), ProblemError> {
        let f = |name: &str| format!("connections[{index}].{name}");
        let n = poses.len().saturating_sub(1);
        if self.body == 0 || self.body > n {
            return Err(ProblemError::invalid(f("body"), format!("must be a body in 1..={n}, found {}", self.body)));
        }
        if self.other > n {
            return Err(ProblemError::invalid(
                f("other"),
                format!("must be 0 (ground) or a body in 1..={n}, found {}", self.other),
            ));
        }
        if self.other == self.body {
            return Err(ProblemError::invalid(f("other"), "a connection must join two different bodies"));
        }
        if self.actuated && self.other != 0 {
            return Err(ProblemError::invalid(f("actuated"), "only a ground connection (other = 0) can be actuated"));
        }
        let c = self.components();
        if self.stiffness.len() != c {
            return Err(ProblemError::Dimension {
                field: f("stiffness"),
                expected: format!("{c} entries (a {} has c = {c})", self.kind.name()),
                found: format!("{} entries", self.stiffness.len()),
            });
        }
        for (j, k) in self.stiffness.iter().enumerate() {
            if !k.is_finite() {
                return Err(ProblemError::NonFinite {
                    field: format!("connections[{index}].stiffness[{j}]"),
                    value: *k,
                });
            }
            if *k <= 0.0 {
                return Err(ProblemError::invalid(
                    format!("connections[{index}].stiffness[{j}]"),
                    format!("must be > 0, found {k}"),
                ));
            }
        }
        let l = &self.limits;
        for (name, v) in [("mu", l.mu), ("f_min", l.f_min), ("f_max", l.f_max)] {
            if !v.is_finite() {
                return Err(ProblemError::NonFinite { field: f(&format!("limits.{name}")), value: v });
            }
        }
        if l.mu <= 0.0 {
            return Err(ProblemError::invalid(f("limits.mu"), format!("must be > 0, found {}", l.mu)));
        }
        if l.f_min > l.f_max {
            return Err(ProblemError::invalid(
                f("limits.f_min"),
                format!("f_min = {} exceeds f_max = {}", l.f_min, l.f_max),
            ));
        }
        if !self.kind.friction_moments().is_empty() {
            match l.torsion_mu {
                Some(mt) if !mt.is_finite() => {
                    return Err(ProblemError::NonFinite { field: f("limits.torsion_mu"), value: mt })
                }
                Some(mt) if mt <= 0.0 => {
                    return Err(ProblemError::invalid(f("limits.torsion_mu"), format!("must be > 0, found {mt}")))
                }
                Some(_) => {}
                None => {
                    return Err(ProblemError::invalid(
                        f("limits.torsion_mu"),
                        format!("required for a {} (it transmits moments)", self.kind.name()),
                    ))
                }
            }
        }
        for (j, w) in l.weights.iter().enumerate() {
            if !w.is_finite() || *w <= 0.0 {
                return Err(ProblemError::invalid(
                    format!("connections[{index}].limits.weights[{j}]"),
                    format!("must be finite and > 0, found {w}"),
                ));
            }
        }
        if !pose_is_finite(&self.frames.on_body) || !pose_is_finite(&self.frames.on_other) {
            return Err(ProblemError::invalid(f("frames"), "frame pose has non-finite entries"));
        }
        let gk = self.force_frame(poses);
        let gi = self.body_frame(poses);
        let ok = gk.translation.vector;
        let gap = (gi.translation.vector - ok).norm();
        if gap > 1e-9 * (1.0 + ok.norm()) {
            return Err(ProblemError::invalid(
                f("frames"),
                format!("the two contact frames do not share their origin (gap {gap:e} m)"),
            ));
        }
        let zk: Vec3 = gk.rotation * Vec3::z();
        let zi: Vec3 = gi.rotation * Vec3::z();
        if zk.dot(&zi) > -1.0 + 1e-9 {
            return Err(ProblemError::invalid(
                f("frames"),
                format!("the two outward normals are not opposite (cosine {})", zk.dot(&zi)),
            ));
        }
        Ok(())
    }
}

fn to_dmatrix6(m: &crate::mechanics::geometry::Mat6) -> DMatrix<f64> {
    DMatrix::from_fn(6, 6, |r, c| m[(r, c)])
}
