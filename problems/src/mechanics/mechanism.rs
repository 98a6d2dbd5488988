//! The general mechanism of section II: rigid bodies, connections, tendons and motors,
//! assembled into `Gbar = [G T]`, `Kbar = blkdiag(K_c, K_t)` and `Gammabar` (eqs. 4, 5, 13,
//! 16, 19), and turned into [`InternalForceProblem`]s (section IV).
//!
//! # Conventions
//!
//! - Bodies are numbered 1..=n in the order given; 0 is the ground (the palm frame P).
//!   Body i has its barycentric frame `B_i` at pose `g_PBi`; its inertia is about the
//!   barycenter in `B_i` coordinates.
//! - Displacements are **body twists** at the current configuration:
//!   `g_PBi -> g_PBi exp(dx_i^)`, `dx_i = (v, w)` in `B_i`. So the body Jacobians of eqs. (6),
//!   (8), (19) are identities, `J^B = I`, and `dtheta` of the paper reads `dx`.
//! - Wrenches are `(f, m)` in `B_i` coordinates with the moment about the barycenter,
//!   stacked body by body (6n). `F^B` is the wrench that the connections and tendons must
//!   exert on the bodies (eqs. 16-17: `F^B = M ddtheta + C dtheta + N`); for a body at rest
//!   under gravity it is minus its weight ([`Mechanism::gravity_wrench`]), and an external
//!   load enters with a minus sign ([`Mechanism::load_wrench`]).
//! - fbar = [f; t]: the connections' components first (connection by connection, each in the
//!   order of [`crate::mechanics::connection::ConnectionKind::selected_rows`]), then the r tendon
//!   tensions (s + r = N).
//! - Motors: tendon motors are rows 0..q_t of `Gammabar = [0 Gamma]` (eq. 5, 19), numbered
//!   by [`Tendon::motor`]; then every component of every actuated ground connection gets a
//!   virtual motor (one row of `Gammabar` with a 1 at that component), in connection order.
//!   An actuated ground connection models a stiffly servoed finger tip whose ground-side
//!   frame the motors displace; without it a hand holding an object through fingertips
//!   modelled as ground would have no active internal forces (`E` empty).

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, Point3};

use crate::error::ProblemError;
use crate::mechanics::connection::Connection;
use crate::mechanics::distribution::Distribution;
use crate::mechanics::geometry::{Mat3, Mat6, Pose, Vec3, Vec6};
use crate::mechanics::tendon::Tendon;
use crate::problem::{ContactLimits, InternalForceProblem, ProblemData, Provenance, Stiffness, TendonLimits};

/// One rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name, e.g. `phalanx1`.
    pub name: String,
    /// Mass (kg) > 0.
    pub mass: f64,
    /// Inertia about the barycenter in `B_i` coordinates (kg m^2), symmetric positive definite.
    pub inertia: Mat3,
    /// `g_PBi`, the pose of the barycentric frame.
    pub pose: Pose,
}

impl Body {
    /// A body.
    pub fn new(name: impl Into<String>, mass: f64, inertia: Mat3, pose: Pose) -> Self {
        Self { name: name.into(), mass, inertia, pose }
    }

    /// The generalized inertia `blkdiag(m I, I_B)` in body-twist coordinates (the block
    /// `M_i` of eq. 20 at the current configuration).
    pub fn spatial_inertia(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia);
        m
    }
}

/// Settings of the internal-force problems built from a mechanism.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProblemSettings {
    /// Margin kappa > 0 (N).
    pub kappa: f64,
    /// eps of `||x||_eps` (>= 0).
    pub norm_smoothing: f64,
}

/// A validated mechanism: bodies, connections and tendons at one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    bodies: Vec<Body>,
    connections: Vec<Connection>,
    tendons: Vec<Tendon>,
    poses: Vec<Pose>,
    offsets: Vec<usize>,
    tendon_motors: usize,
}

fn finite_pose(g: &Pose) -> bool {
    g.translation.vector.iter().all(|v| v.is_finite()) && g.rotation.coords.iter().all(|v| v.is_finite())
}

impl Mechanism {
    /// Validate and build: at least one body; masses > 0; inertias symmetric positive definite;
    /// finite poses; every connection and tendon valid ([`Connection::validate`],
    /// [`Tendon::validate`]); tendon motors numbered 0..q_t without gaps.
    pub fn new(bodies: Vec<Body>, connections: Vec<Connection>, tendons: Vec<Tendon>) -> Result<Self, ProblemError> {
        if bodies.is_empty() {
            return Err(ProblemError::invalid("bodies", "a mechanism needs at least one body"));
        }
        for (i, b) in bodies.iter().enumerate() {
            let f = |name: &str| format!("bodies[{i}].{name}");
            if !b.mass.is_finite() {
                return Err(ProblemError::NonFinite { field: f("mass"), value: b.mass });
            }
            if b.mass <= 0.0 {
                return Err(ProblemError::invalid(f("mass"), format!("must be > 0, found {}", b.mass)));
            }
            if let Some(v) = b.inertia.iter().find(|v| !v.is_finite()) {
                return Err(ProblemError::NonFinite { field: f("inertia"), value: *v });
            }
            let asym = (b.inertia - b.inertia.transpose()).norm();
            if asym > 1e-12 * b.inertia.norm().max(f64::MIN_POSITIVE) {
                return Err(ProblemError::invalid(f("inertia"), "must be symmetric"));
            }
            let eig = b.inertia.symmetric_eigenvalues();
            if eig.iter().any(|&l| l <= 0.0) {
                return Err(ProblemError::invalid(f("inertia"), "must be positive definite"));
            }
            if !finite_pose(&b.pose) {
                return Err(ProblemError::invalid(f("pose"), "has non-finite entries"));
            }
        }
        let mut poses = Vec::with_capacity(bodies.len() + 1);
        poses.push(Pose::identity());
        poses.extend(bodies.iter().map(|b| b.pose));
        for (c, conn) in connections.iter().enumerate() {
            conn.validate(c, &poses)?;
        }
        for (j, t) in tendons.iter().enumerate() {
            t.validate(j, &poses)?;
        }
        let used: Vec<usize> = tendons.iter().filter_map(|t| t.motor).collect();
        let q_t = used.iter().map(|m| m + 1).max().unwrap_or(0);
        for m in 0..q_t {
            if !used.contains(&m) {
                return Err(ProblemError::invalid(
                    "tendons",
                    format!("motors must be numbered 0..{q_t} without gaps: no tendon uses motor {m}"),
                ));
            }
        }
        let mut offsets = Vec::with_capacity(connections.len());
        let mut s = 0;
        for conn in &connections {
            offsets.push(s);
            s += conn.components();
        }
        Ok(Self { bodies, connections, tendons, poses, offsets, tendon_motors: q_t })
    }

    /// The bodies (body i is `bodies()[i - 1]`).
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// The connections, in fbar order.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }
    /// The tendons, in fbar order.
    pub fn tendons(&self) -> &[Tendon] {
        &self.tendons
    }
    /// `[identity (ground), g_PB1, ..., g_PBn]`: the pose slice every connection and tendon
    /// function takes.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }
    /// n.
    pub fn num_bodies(&self) -> usize {
        self.bodies.len()
    }
    /// s, the number of connection components (length of f, eq. 12).
    pub fn num_connection_components(&self) -> usize {
        self.connections.iter().map(|c| c.components()).sum()
    }
    /// r, the number of tendons.
    pub fn num_tendons(&self) -> usize {
        self.tendons.len()
    }
    /// N = s + r, the length of fbar.
    pub fn num_forces(&self) -> usize {
        self.num_connection_components() + self.num_tendons()
    }
    /// q_t, the number of tendon motors (rows of Gamma).
    pub fn num_tendon_motors(&self) -> usize {
        self.tendon_motors
    }
    /// q, the rows of Gammabar: tendon motors plus one virtual motor per actuated component.
    pub fn num_motors(&self) -> usize {
        self.tendon_motors + self.connections.iter().filter(|c| c.actuated).map(|c| c.components()).sum::<usize>()
    }
    /// Index in fbar of the first component of connection `c`.
    pub fn connection_offset(&self, c: usize) -> usize {
        self.offsets[c]
    }
    /// Index in fbar of the tension of tendon `j`.
    pub fn tendon_index(&self, j: usize) -> usize {
        self.num_connection_components() + j
    }

    /// G (6n x s), eqs. (10)-(13): connection c's columns hold `G_ki` in the rows of its
    /// `body` and the reaction in the rows of its `other` (unless it is the ground).
    pub fn connection_matrix(&self) -> DMatrix<f64> {
        let n = self.num_bodies();
        let mut g = DMatrix::zeros(6 * n, self.num_connection_components());
        for (c, conn) in self.connections.iter().enumerate() {
            let o = self.offsets[c];
            let w = conn.wrench_on_body(&self.poses);
            g.view_mut((6 * (conn.body - 1), o), (6, w.ncols())).copy_from(&w);
            if let Some(r) = conn.wrench_on_other(&self.poses) {
                g.view_mut((6 * (conn.other - 1), o), (6, r.ncols())).copy_from(&r);
            }
        }
        g
    }

    /// T (6n x r), eqs. (2)-(4): column j stacks `T_ij^{B_i}` of tendon j for every body.
    pub fn tendon_matrix(&self) -> DMatrix<f64> {
        let n = self.num_bodies();
        let mut t = DMatrix::zeros(6 * n, self.num_tendons());
        for (j, tendon) in self.tendons.iter().enumerate() {
            for i in 1..=n {
                if tendon.route.iter().any(|p| p.body == i) {
                    let w = tendon.wrench_body(i, &self.poses);
                    t.view_mut((6 * (i - 1), j), (6, 1)).copy_from(&w);
                }
            }
        }
        t
    }

    /// Gbar = [G T] (6n x (s + r)), eq. (16).
    pub fn grasp_matrix(&self) -> DMatrix<f64> {
        let g = self.connection_matrix();
        let t = self.tendon_matrix();
        let mut out = DMatrix::zeros(g.nrows(), g.ncols() + t.ncols());
        out.view_mut((0, 0), g.shape()).copy_from(&g);
        out.view_mut((0, g.ncols()), t.shape()).copy_from(&t);
        out
    }

    /// Gamma (q_t x r), eq. (5): `Gamma[m, j] = 1` when tendon j is pulled by motor m.
    pub fn gamma(&self) -> DMatrix<f64> {
        let mut g = DMatrix::zeros(self.tendon_motors, self.num_tendons());
        for (j, t) in self.tendons.iter().enumerate() {
            if let Some(m) = t.motor {
                g[(m, j)] = 1.0;
            }
        }
        g
    }

    /// Gammabar (q x (s + r)): `[0 Gamma]` (eq. 19) followed by one row per component of each
    /// actuated ground connection (see the module docs).
    pub fn gamma_bar(&self) -> DMatrix<f64> {
        let s = self.num_connection_components();
        let mut g = DMatrix::zeros(self.num_motors(), self.num_forces());
        let gamma = self.gamma();
        g.view_mut((0, s), gamma.shape()).copy_from(&gamma);
        let mut row = self.tendon_motors;
        for (c, conn) in self.connections.iter().enumerate() {
            if conn.actuated {
                for k in 0..conn.components() {
                    g[(row, self.offsets[c] + k)] = 1.0;
                    row += 1;
                }
            }
        }
        g
    }

    /// diag(Kbar) = [diag K_c; diag K_t] (N), eqs. (7), (9), (19).
    pub fn stiffness(&self) -> DVector<f64> {
        let it = self
            .connections
            .iter()
            .flat_map(|c| c.stiffness.iter().cloned())
            .chain(self.tendons.iter().map(|t| t.stiffness));
        DVector::from_iterator(self.num_forces(), it)
    }

    /// The contact blocks of Table I with their fbar indices.
    pub fn contact_limits(&self) -> Vec<ContactLimits> {
        self.connections.iter().zip(&self.offsets).map(|(c, &o)| c.contact_limits(o)).collect()
    }

    /// The tendon rows of Table II with their fbar indices.
    pub fn tendon_limits(&self) -> Vec<TendonLimits> {
        let s = self.num_connection_components();
        self.tendons.iter().enumerate().map(|(j, t)| t.tendon_limits(s + j)).collect()
    }

    /// F^B that holds every body at rest against gravity `g` (palm coordinates, e.g.
    /// `(0, 0, -9.81)`): body i gets `(-m_i R_i^T g, 0)` (the weight acts at the barycenter).
    pub fn gravity_wrench(&self, g: &Vec3) -> DVector<f64> {
        let mut w = DVector::zeros(6 * self.num_bodies());
        for (i, b) in self.bodies.iter().enumerate() {
            let f = b.pose.rotation.inverse() * (-g * b.mass);
            w.fixed_rows_mut::<3>(6 * i).copy_from(&f);
        }
        w
    }

    /// The wrench, in `B_body` coordinates, of a force `force` and a couple `couple` (both in
    /// palm coordinates) applied at the point `point` (palm coordinates) of body `body`.
    /// An external load enters F^B with a minus sign: `F^B = gravity_wrench - load`.
    pub fn load_wrench(&self, body: usize, point: &Vec3, force: &Vec3, couple: &Vec3) -> Result<Vec6, ProblemError> {
        if body == 0 || body > self.num_bodies() {
            return Err(ProblemError::invalid(
                "body",
                format!("must be a body in 1..={}, found {body}", self.num_bodies()),
            ));
        }
        let g = self.poses[body];
        let p = g.inverse() * Point3::from(*point);
        let f = g.rotation.inverse() * force;
        let m = p.coords.cross(&f) + g.rotation.inverse() * couple;
        Ok(Vec6::new(f.x, f.y, f.z, m.x, m.y, m.z))
    }

    /// Assemble Gbar, Kbar, Gammabar and the distribution (G_K^R, E). Errors with
    /// [`ProblemError::RankDeficient`] (`grasp_matrix`) when Gbar has rank < 6n.
    /// The error says which bodies move in the motions nothing resists
    /// ([`Mechanism::unheld_motions`]).
    pub fn assemble(&self) -> Result<Assembly, ProblemError> {
        let distribution = match Distribution::new(self.grasp_matrix(), self.stiffness(), self.gamma_bar()) {
            Err(e @ ProblemError::RankDeficient { .. }) => {
                return Err(match self.unheld_motions() {
                    Ok(what) if !what.is_empty() => e.in_context(&format!("nothing holds {what}")),
                    _ => e,
                })
            }
            other => other?,
        };
        Ok(Assembly { distribution, contacts: self.contact_limits(), tendons: self.tendon_limits() })
    }

    /// The body motions no connection or tendon resists (the left null space of Gbar), in
    /// words: how many, and per body the coordinates of its twist (body frame) they move,
    /// e.g. `1 motion, which moves finger1/p3 (rotation about x)`. Empty when Gbar has full
    /// row rank.
    pub fn unheld_motions(&self) -> Result<String, ProblemError> {
        const COORDINATES: [&str; 6] = [
            "translation along x",
            "translation along y",
            "translation along z",
            "rotation about x",
            "rotation about y",
            "rotation about z",
        ];
        let w = super::distribution::left_null_space(&self.grasp_matrix())?;
        if w.ncols() == 0 {
            return Ok(String::new());
        }
        // the diagonal of the projector on the null space: how much of each coordinate moves
        let moved = |row: usize| w.row(row).norm_squared();
        let mut bodies = Vec::new();
        for (b, body) in self.bodies.iter().enumerate() {
            let coords: Vec<&str> = (0..6).filter(|&c| moved(6 * b + c) > 0.05).map(|c| COORDINATES[c]).collect();
            if !coords.is_empty() {
                bodies.push(format!("{} ({})", body.name, coords.join(", ")));
            }
        }
        let k = w.ncols();
        let (plural, verb) = if k == 1 { ("", "moves") } else { ("s", "move") };
        Ok(format!("{k} motion{plural}, which {verb} {}", bodies.join("; ")))
    }
}

/// An assembled mechanism: its distribution and the limits of every contact and tendon,
/// ready to build one [`InternalForceProblem`] per wrench.
#[derive(Debug, Clone, PartialEq)]
pub struct Assembly {
    /// Gbar, Kbar, Gammabar, G_K^R and E.
    pub distribution: Distribution,
    /// Table I blocks (fbar indices).
    pub contacts: Vec<ContactLimits>,
    /// Table II rows (fbar indices).
    pub tendons: Vec<TendonLimits>,
}

impl Assembly {
    /// The problem of section IV for the wrench `wrench` = F^B: `f_p = G_K^R F^B` (eq. 21),
    /// `E` (eq. 23), the limits, `settings`, and the provenance (Gbar, diag(Kbar), F^B).
    pub fn problem(
        &self,
        name: impl Into<String>,
        wrench: &DVector<f64>,
        settings: &ProblemSettings,
    ) -> Result<InternalForceProblem, ProblemError> {
        let d = &self.distribution;
        let particular = d.particular(wrench)?;
        InternalForceProblem::new(ProblemData {
            name: name.into(),
            particular,
            internal_basis: d.internal_basis().clone(),
            kappa: settings.kappa,
            norm_smoothing: settings.norm_smoothing,
            contacts: self.contacts.clone(),
            tendons: self.tendons.clone(),
            provenance: Provenance {
                grasp_matrix: Some(d.grasp_matrix().clone()),
                stiffness: Some(Stiffness::Diagonal(d.stiffness().clone())),
                wrench: Some(wrench.clone()),
            },
        })
    }
}
