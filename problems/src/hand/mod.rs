//! Hand description files: the paper's hand (section VI.A) as data, not code.
//!
//! A hand file is TOML ([`file::HandFile`]). The default, `problems/hands/paper.toml`, is
//! embedded in the crate ([`PAPER_TOML`], [`Hand::paper`]); every number the paper leaves
//! open lives there with a comment saying where it comes from. A user can describe another
//! hand (other finger count, other routing, other surfaces) without recompiling and load it
//! with [`Hand::from_path`]. [`generate`] writes the hand files of a family of bigger (and
//! smaller) hands with the paper's pattern: 2 to 10 fingers of 2 to 4 phalanges
//! ([`Hand::generated`]).
//!
//! # Model
//!
//! - Ground = the palm frame P (body 0). Bodies 1..n are the phalanges finger by finger
//!   (proximal to distal), then the object (a sphere) last. Body frames: barycentric; a
//!   phalanx has x along the bone (distal), y lateral, z dorsal.
//! - Each finger instance (`[[fingers]]`) places a template (`[finger_types.<name>]`) at its
//!   finger frame F: origin `base`, x = `distal`, z = `dorsal` (orthogonalised), y = z x x.
//!   Palm-side surfaces and palm route points of the template are in F coordinates.
//! - Joint j of a finger joins phalanx j (the connection's `body` i, distal) to phalanx j-1
//!   (`other` k; the palm for j = 0). The force `f` is the one of the proximal body on the
//!   distal one, in the frame `C_{k,i}` on the proximal surface (see [`crate::mechanics::connection`]).
//!   The pad joins the last phalanx (i) and the object (k): `f` is the force of the object
//!   on the pad, in the frame on the object's surface. f_z > 0 is compressive.
//! - Every connection carries two surfaces ([`crate::mechanics::surface`]); the contact point is given
//!   by the contact coordinates `(alpha_i, alpha_k, psi)` ([`crate::mechanics::rolling`]). The force
//!   frame `C_{k,i}` is the Gauss frame of the proximal (k) surface at `alpha_k`; for a line
//!   contact it is turned by +90 degrees about z so that x runs along the contact line (the
//!   Gauss frame's y, the axial direction of a cylinder), as [`crate::mechanics::connection`] requires.
//! - A joint's nominal configuration is reached from its *home* (both surfaces touching at
//!   `alpha = 0` with angle `home_psi_deg`) by pure rolling: Montana's eq. (14)
//!   ([`crate::mechanics::rolling::rolling_rates`]) integrated with the rolling velocity
//!   `sum_d angle_d * rolling_d` over unit time. The nominal grasp closes each finger along
//!   its `grip` direction in angle space until the pad touches the object (1-D Newton on the
//!   pad-centre distance), then finds the pad contact with [`crate::mechanics::rolling::contact_point`].
//!
//! # Fields (all lengths in metres, masses kg, forces N, angles degrees)
//!
//! | table | fields |
//! |---|---|
//! | top | `format = "handforce.hand"`, `version = 1`, `name`, `description` |
//! | `[world]` | `gravity` (palm frame) |
//! | `[problem]` | `kappa` (> 0), `norm_smoothing` (>= 0) |
//! | `[control]` | `rate_hz`, `substeps` (integration steps per tick), `kp`, `kv` (eq. 34, on the object), `kp_hand`, `kv_hand` (optional, on the hand's bodies; default `kp`, `kv`), `posture_gain` (differential IK) |
//! | `[task]` | `duration_s`, `semi_axes_m = [a, b]`, `axis_a`, `axis_b` (the ellipse plane) |
//! | `[object]` | `name`, `mass`, `radius`, `inertia` (optional principal moments), `centre`, `rpy_deg` |
//! | `[finger_types.X]` | `phalanges = [{name, mass, inertia}]`, `joints = [...]`, `pad = {...}`, `tendons = [...]` |
//! | joint | `name`, `kind` (`point-contact`, `soft-finger`, `line-contact`, `rigid`), `proximal_surface`, `distal_surface`, `home_psi_deg`, `rolling = [[wx, wy], ...]`, `stiffness`, `damping`, `limits` |
//! | surface | `type` (`sphere`, `cylinder`, `hyperboloid`, `plane`), `radius` / `a`, `b`, `side` (`convex`, `concave`), `origin`, `axis` (its z), `reference` (its x) |
//! | limits | `mu`, `torsion_mu`, `f_min`, `f_max`, `weights = [max force, min normal, friction]` |
//! | pad | `name`, `body` (a phalanx), `kind`, `surface`, `stiffness`, `damping`, `limits` |
//! | tendon | `name`, `route = [{body, point}]` (body `palm` or a phalanx; last point on the palm, its motor), `stiffness`, `t_min`, `t_max`, `weights = [max, min]` |
//! | `[[fingers]]` | `name`, `type`, `base`, `distal`, `dorsal`, `angles_deg` (per joint, per rolling direction), `grip` (same shape) |
//!
//! Every tendon gets its own motor (Gamma = identity), numbered in tendon order.
//!
//! # Validation
//!
//! [`Hand::from_toml_str`] expands the templates into flat lists and checks them; errors
//! are [`ProblemError`]s whose field path names the flat entry, e.g.
//! `tendons[13] (finger2/t6).route[1].body: unknown body "finger2/p4"`,
//! `bodies[4] (finger2/p2).mass: must be > 0`, `connections[2] (finger1/dip).limits.mu`.
//! Then the nominal grasp is built and the mechanism there is validated by
//! [`crate::mechanics::mechanism::Mechanism::new`] and assembled (rank of Gbar, basis E).

#![allow(non_snake_case)]

mod build;
pub mod file;
pub mod generate;
mod validate;

pub use build::{ConnectionFrame, HandState};

use nalgebra::UnitQuaternion;

use crate::error::ProblemError;
use crate::mechanics::connection::{ConnectionKind, ConnectionLimits};
use crate::mechanics::dynamics::RigidBody;
use crate::mechanics::geometry::Vec3;
use crate::mechanics::mechanism::ProblemSettings;
use crate::mechanics::surface::{AnySurface, Placed, Vec2};
use crate::mechanics::tendon::Tendon;

/// The paper's hand file (`problems/hands/paper.toml`), embedded.
pub const PAPER_TOML: &str = include_str!("../../hands/paper.toml");

/// One rigid body of the hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandBody {
    /// Full name (`finger1/p2`, `object`).
    pub name: String,
    /// Mass and inertia.
    pub rigid: RigidBody,
}

/// One connection (joint or pad) with its surfaces and simulator springs.
#[derive(Debug, Clone, PartialEq)]
pub struct HandConnection {
    /// Full name (`finger1/pip`).
    pub name: String,
    /// Kind (c and B).
    pub kind: ConnectionKind,
    /// i: the distal body (the pad's phalanx for a pad).
    pub body: usize,
    /// k: the proximal body (0 = palm; the object for a pad).
    pub other: usize,
    /// The surface on i, in `B_i`.
    pub surface_body: Placed<AnySurface>,
    /// The surface on k, in `B_k` (palm frame for the ground).
    pub surface_other: Placed<AnySurface>,
    /// Diagonal stiffness (c).
    pub stiffness: Vec<f64>,
    /// Diagonal damping of the simulator's springs (c, >= 0).
    pub damping: Vec<f64>,
    /// Table I limits.
    pub limits: ConnectionLimits,
    /// psi at home (rad).
    pub home_psi: f64,
    /// Rolling directions (one per degree of freedom), empty for a pad.
    pub rolling: Vec<Vec2>,
}

impl HandConnection {
    /// Montana's rates of this connection's contact coordinates under the relative twist
    /// `twist` (in its contact frame): [`crate::mechanics::rolling::line_contact_rates`] for a line
    /// contact (the contact point never runs along the line), else
    /// [`crate::mechanics::rolling::contact_rates`]. `index` only names the connection in errors.
    pub fn contact_rates(
        &self,
        index: usize,
        coords: &crate::mechanics::rolling::ContactCoordinates,
        twist: &crate::mechanics::geometry::Vec6,
    ) -> Result<crate::mechanics::rolling::ContactRates, ProblemError> {
        let rates = match self.kind {
            ConnectionKind::LineContact => crate::mechanics::rolling::line_contact_rates,
            _ => crate::mechanics::rolling::contact_rates,
        };
        rates(&self.surface_body, &self.surface_other, coords, twist)
            .map_err(|e| ProblemError::from(e).in_field(format!("connections[{index}] ({})", self.name)))
    }
}

/// One finger: the indices of its bodies, connections and tendons.
#[derive(Debug, Clone, PartialEq)]
pub struct Finger {
    /// Name.
    pub name: String,
    /// Body indices (1-based), proximal to distal.
    pub bodies: Vec<usize>,
    /// Connection indices: the joints, then the pad.
    pub connections: Vec<usize>,
    /// Tendon indices.
    pub tendons: Vec<usize>,
    /// Nominal angles (rad), per joint, per rolling direction.
    pub angles: Vec<Vec<f64>>,
    /// Grip direction (same shape).
    pub grip: Vec<Vec<f64>>,
}

/// Control settings (eq. 34 and the simulator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Integration steps per tick.
    pub substeps: usize,
    /// Kp (1/s^2) on the object's pose error (eq. 34).
    pub kp: f64,
    /// Kv (1/s) on the object's twist error.
    pub kv: f64,
    /// Kp (1/s^2) on the hand's bodies. Lower than `kp` in the paper's hand: the rolling
    /// contacts do not return the fingers to the reference posture when the object returns to
    /// its reference (nonholonomy), so stiff hand gains fight the object's.
    pub kp_hand: f64,
    /// Kv (1/s) on the hand's bodies.
    pub kv_hand: f64,
    /// Gain (1/s) of the null-space posture term of the differential IK
    /// ([`crate::sim::task::differential_ik`]).
    pub posture_gain: f64,
}

/// The reference task: an ellipse of the object's barycenter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSettings {
    /// Duration (s).
    pub duration: f64,
    /// Semi-axes (m).
    pub semi_axes: [f64; 2],
    /// Unit direction of the first semi-axis.
    pub axis_a: Vec3,
    /// Unit direction of the second semi-axis (orthogonal to `axis_a`).
    pub axis_b: Vec3,
}

/// A validated hand (see the module documentation).
#[derive(Debug, Clone)]
pub struct Hand {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Gravity (palm frame).
    pub gravity: Vec3,
    /// kappa and eps.
    pub settings: ProblemSettings,
    /// Bodies 1..n (`bodies[i - 1]` is body i).
    pub bodies: Vec<HandBody>,
    /// Connections, in fbar order.
    pub connections: Vec<HandConnection>,
    /// Tendons, in fbar order (motor j = tendon j).
    pub tendons: Vec<Tendon>,
    /// Body index of the object.
    pub object: usize,
    /// Object radius (m).
    pub object_radius: f64,
    /// Fingers.
    pub fingers: Vec<Finger>,
    /// Control settings.
    pub control: Control,
    /// Task settings.
    pub task: TaskSettings,
    /// The nominal grasp (at rest).
    pub nominal: HandState,
    pub(crate) object_centre: Vec3,
    pub(crate) object_rotation: UnitQuaternion<f64>,
}

impl Hand {
    /// Parse, validate and build the nominal grasp of a hand file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, ProblemError> {
        let malformed =
            |path: String, e: &dyn std::fmt::Display| ProblemError::Malformed { path, message: one_line(e) };
        let de = toml::Deserializer::parse(text).map_err(|e| malformed(String::new(), &e))?;
        let file: file::HandFile =
            serde_path_to_error::deserialize(de).map_err(|e| malformed(e.path().to_string(), e.inner()))?;
        validate::build_hand(&file)
    }

    /// Read a hand file.
    pub fn from_path(path: &std::path::Path) -> Result<Self, ProblemError> {
        let text = crate::io::read_text(path).map_err(|e| ProblemError::io(path, e))?;
        Self::from_toml_str(&text).map_err(|e| e.in_file(path, None))
    }

    /// The hand of `fingers` fingers of `phalanges` phalanges with the paper's pattern:
    /// [`generate::generate_toml`] read back through [`Hand::from_toml_str`] (the same parse,
    /// validation and build as a user's file). Out-of-range counts are
    /// [`ProblemError::Invalid`] naming `fingers` or `phalanges`.
    pub fn generated(fingers: usize, phalanges: usize) -> Result<Self, ProblemError> {
        Self::from_toml_str(&generate::generate_toml(fingers, phalanges)?)
    }

    /// The paper's hand ([`PAPER_TOML`]).
    pub fn paper() -> Result<Self, ProblemError> {
        Self::from_toml_str(PAPER_TOML)
    }

    /// n, the number of bodies.
    pub fn num_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// The rigid bodies (mass, inertia) in body order, for [`crate::mechanics::dynamics`].
    pub fn rigid_bodies(&self) -> Vec<RigidBody> {
        self.bodies.iter().map(|b| b.rigid.clone()).collect()
    }

    /// Index of the finger named `name`.
    pub fn finger(&self, name: &str) -> Option<&Finger> {
        self.fingers.iter().find(|f| f.name == name)
    }

    /// Index of the tendon named `name`.
    pub fn tendon_index(&self, name: &str) -> Option<usize> {
        self.tendons.iter().position(|t| t.name == name)
    }
}

fn one_line(e: &dyn std::fmt::Display) -> String {
    e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}
