//! The serde shape of a hand file (TOML), before validation. See the [`crate::hand`] module
//! documentation for the meaning of every field; [`crate::hand::Hand::from_toml_str`] turns
//! a [`HandFile`] into a validated [`crate::hand::Hand`]. The types also serialise, so that a
//! program can write a hand file ([`crate::hand::generate`] does) and read it back through the
//! same parse and validation.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandFile {
    /// Must be `"handforce.hand"`.
    pub format: String,
    /// Must be 1.
    pub version: i64,
    /// Name of the hand (e.g. `paper`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Gravity and other world data.
    pub world: WorldSpec,
    /// Settings of the internal-force problems (kappa, eps).
    pub problem: ProblemSpec,
    /// Control law and integration.
    pub control: ControlSpec,
    /// The reference ellipse.
    pub task: TaskSpec,
    /// The manipulated object (a sphere).
    pub object: ObjectSpec,
    /// Finger templates by name (a `BTreeMap`: deterministic order).
    pub finger_types: BTreeMap<String, FingerTypeSpec>,
    /// The fingers, in body order.
    pub fingers: Vec<FingerSpec>,
}

/// `[world]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Gravity acceleration in the palm frame (m/s^2).
    pub gravity: [f64; 3],
}

/// `[problem]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// Margin kappa > 0 (N) of eqs. (27)-(29).
    pub kappa: f64,
    /// Norm smoothing eps >= 0 of `||x||_eps`.
    pub norm_smoothing: f64,
}

/// `[control]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// Control rate (Hz): one force distribution per tick.
    pub rate_hz: f64,
    /// Integration steps per control tick (step = 1 / (rate_hz substeps)).
    pub substeps: usize,
    /// Proportional gain Kp (1/s^2) of eq. (34) on the object's pose error.
    pub kp: f64,
    /// Derivative gain Kv (1/s) of eq. (34) on the object's twist error.
    pub kv: f64,
    /// Kp (1/s^2) on the pose errors of the hand's bodies (default: `kp`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp_hand: Option<f64>,
    /// Kv (1/s) on the twist errors of the hand's bodies (default: `kv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kv_hand: Option<f64>,
    /// Gain (1/s) of the null-space posture term of the differential IK (>= 0).
    pub posture_gain: f64,
}

/// `[task]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Duration of one revolution (s).
    pub duration_s: f64,
    /// Semi-axes (a along `axis_a`, b along `axis_b`), metres.
    pub semi_axes_m: [f64; 2],
    /// Direction of the first semi-axis (palm frame; horizontal for the paper).
    pub axis_a: [f64; 3],
    /// Direction of the second semi-axis (palm frame; vertical for the paper).
    pub axis_b: [f64; 3],
}

/// `[object]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Body name.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Sphere radius (m); the inertia is the solid sphere's unless `inertia` is given.
    pub radius: f64,
    /// Principal moments (kg m^2), optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[f64; 3]>,
    /// Barycenter at the nominal grasp (palm frame, m).
    pub centre: [f64; 3],
    /// Constant roll-pitch-yaw of the object (degrees, `Rz(yaw) Ry(pitch) Rx(roll)`).
    pub rpy_deg: [f64; 3],
}

/// `[finger_types.<name>]`: one finger, in its finger frame F (x distal, z dorsal, y = z x x,
/// origin at the base point) and the phalanges' body frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerTypeSpec {
    /// The phalanges, proximal to distal (a chain).
    pub phalanges: Vec<PhalanxSpec>,
    /// The joints: joint j joins phalanx j (distal) to phalanx j-1, or to the palm for j = 0.
    pub joints: Vec<JointSpec>,
    /// The fingerpad on the last phalanx, touching the object.
    pub pad: PadSpec,
    /// The tendons.
    pub tendons: Vec<TendonSpec>,
}

/// One phalanx.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhalanxSpec {
    /// Local name (`p1`); the body is `<finger>/<name>`.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Principal moments about the barycentric axes (kg m^2).
    pub inertia: [f64; 3],
}

/// A surface in a body frame (the palm's surfaces in the finger frame F).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// `sphere`, `cylinder`, `hyperboloid` or `plane`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Radius (sphere, cylinder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Waist radius (hyperboloid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// Axial scale (hyperboloid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    /// `convex` (default) or `concave`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub side: Option<String>,
    /// Origin of the surface's own frame.
    pub origin: [f64; 3],
    /// Its z axis (the axis of revolution; the pole axis of a sphere; the normal of a plane).
    pub axis: [f64; 3],
    /// Its x axis before orthogonalisation (where `u = 0`).
    pub reference: [f64; 3],
}

/// Table I data of one connection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Friction coefficient mu > 0.
    pub mu: f64,
    /// Torsional friction mu_t (m), for kinds that transmit moments.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion_mu: Option<f64>,
    /// Minimum normal force (N).
    pub f_min: f64,
    /// Maximum force modulus (N).
    pub f_max: f64,
    /// Weights [max force, min normal, friction].
    pub weights: [f64; 3],
}

/// One joint between consecutive phalanges (or palm and the first phalanx).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Local name (`mcp`); the connection is `<finger>/<name>`.
    pub name: String,
    /// `point-contact`, `soft-finger`, `line-contact` or `rigid`.
    pub kind: String,
    /// Surface on the proximal body (palm: in F coordinates).
    pub proximal_surface: SurfaceSpec,
    /// Surface on the distal body.
    pub distal_surface: SurfaceSpec,
    /// psi (degrees) at the home configuration, where both surfaces touch at `alpha = 0`.
    pub home_psi_deg: f64,
    /// Rolling directions (w_x, w_y) in the contact frame, one per degree of freedom.
    pub rolling: Vec<[f64; 2]>,
    /// Stiffness diagonal (c entries).
    pub stiffness: Vec<f64>,
    /// Damping diagonal (c entries, >= 0) of the simulator's contact springs.
    pub damping: Vec<f64>,
    /// Table I limits.
    pub limits: LimitsSpec,
}

/// The fingerpad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PadSpec {
    /// Local name (`pad`).
    pub name: String,
    /// The phalanx carrying it (local name).
    pub body: String,
    /// `soft-finger` (or another kind).
    pub kind: String,
    /// The pad surface on that phalanx.
    pub surface: SurfaceSpec,
    /// Stiffness diagonal.
    pub stiffness: Vec<f64>,
    /// Damping diagonal.
    pub damping: Vec<f64>,
    /// Table I limits.
    pub limits: LimitsSpec,
}

/// One route point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteSpec {
    /// `palm` or a phalanx of this finger (local name).
    pub body: String,
    /// Coordinates in that body's frame (palm: finger frame F), metres.
    pub point: [f64; 3],
}

/// One tendon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonSpec {
    /// Local name (`t1`); the tendon is `<finger>/<name>`.
    pub name: String,
    /// Route: attachment, sheaths, and last a palm point where its motor pulls.
    pub route: Vec<RouteSpec>,
    /// Stiffness (N/m).
    pub stiffness: f64,
    /// Minimum tension (N).
    pub t_min: f64,
    /// Maximum tension (N).
    pub t_max: f64,
    /// Weights [max tension, min tension].
    pub weights: [f64; 2],
}

/// One finger instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// Name (`finger1`).
    pub name: String,
    /// A key of `finger_types`.
    #[serde(rename = "type")]
    pub finger_type: String,
    /// Base point (origin of F) in the palm frame.
    pub base: [f64; 3],
    /// Distal direction x_F at zero angles (palm frame; orthogonalised against `dorsal`).
    pub distal: [f64; 3],
    /// Dorsal direction z_F (palm frame).
    pub dorsal: [f64; 3],
    /// Nominal angles (degrees), one list per joint, one entry per rolling direction.
    pub angles_deg: Vec<Vec<f64>>,
    /// Direction in angle space along which the grasp is closed onto the object.
    pub grip: Vec<Vec<f64>>,
}
