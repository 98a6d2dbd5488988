//! A parametric hand: `n` fingers (2..=10) of `p` phalanges (2..=4) round a sphere, with the
//! joint and tendon pattern of the paper's hand (`problems/hands/paper.toml`, section VI.A),
//! written as a hand file ([`HandFile`]) that goes through the same parse, validation and
//! build as any other ([`crate::hand::Hand::from_toml_str`]).
//!
//! # The pattern (as in `paper.toml` for p = 3)
//!
//! - MCP: the saddle point contact (hyperboloid on hyperboloid, c = 3) of the paper, 2 DoF
//!   (flexion, abduction); then p - 1 cylindrical rolling joints (line contact, c = 5),
//!   named `pip`, `ip2`, ..., `dip` (`ip` when p = 2); a spherical pad (r = 7 mm) in
//!   soft-finger contact with the object on the last phalanx (c = 4).
//! - Tendons, per finger `2p + 2` (each with its own motor): for flexion joint j = 1..p
//!   (the MCP first) a flexor `t(2j-1)` on the palmar side and an extensor `t(2j)` on the
//!   dorsal side, attached to phalanx j and running through two sheaths on every phalanx
//!   before it and one on the palm; `t2`, the MCP extensor, crosses the back of the joint
//!   obliquely (it holds the finger's axial spin, left free by the point contact); then the
//!   abductor `t(2p+1)` and the adductor `t(2p+2)` on the lateral sides of p1.
//!   `t_max`: 40 N for the flexors, 20 N for `t2` and the ab/adductors, 10 N for the other
//!   extensors; every other tendon, joint and pad datum is the paper file's.
//!
//! # Geometry and masses for p != 3
//!
//! Every per-phalanx number of the paper file (length, mass, the distance of a tendon
//! attachment and of the sheaths from the phalanx's ends, the flexor and extensor moment
//! arms, the radius and nominal flexion of the joint at the phalanx's base) is a value at the
//! phalanx's relative position `t = (j - 1) / (p - 1)` along the finger, interpolated
//! piecewise linearly between the paper's p1, p2, p3 at `t = 0, 1/2, 1` (so p = 3 gives the
//! paper's numbers). Then lengths and masses are rescaled so that the finger keeps the
//! paper finger's 82 mm and 37 g, and the interphalangeal flexions so that they keep its
//! 40 degrees (MCP 15 degrees as in the paper). Inertias are those of solid cylinders of
//! radius 8 mm, as in the paper file. Examples: p = 2: 56.6 / 25.4 mm, 27.4 / 9.6 g;
//! p = 4: 30.0 / 22.0 / 16.5 / 13.5 mm, 15.0 / 10.0 / 6.8 / 5.3 g.
//!
//! # Fingers round the object
//!
//! Finger k (1-based) stands on the palm circle at the angle `2 pi (k - 1) / n`, pointing up,
//! its palmar side towards the centre, as the paper's three. The object is the paper's ball
//! (30 g, centre 75 mm above the palm; the mass is kept for every n) with radius
//! [`object_radius`]: 25 mm, or larger when the pads would crowd, so that the contact
//! points of neighbouring pads are at least [`PAD_SPACING`] apart (a 16 mm wide finger and
//! clearance); the palm circle grows with it (`55 mm + (R - 25 mm)`), so each finger meets
//! the ball as the paper's do. Each finger is then closed onto the ball along its grip.
//!
//! # Differences from `paper.toml` for n = 3, p = 3
//!
//! The name, the description, the template's name (`finger` instead of `paper`), and the
//! base points and dorsal directions of fingers 2 and 3, computed with `sin`/`cos` and so
//! equal to the file's up to the last bits (e.g. `-0.4999999999999998` for `-0.5`);
//! everything else is the same value (`tests/generate.rs` checks it).
//!
//! ```
//! use handforce_problems::hand::{generate, Hand};
//! let text = generate::generate_toml(6, 4).unwrap();
//! let hand = Hand::from_toml_str(&text).unwrap();
//! assert_eq!(hand.fingers.len(), 6);
//! assert_eq!(hand.tendons.len(), 6 * 10);
//! assert!(generate::generate(11, 3).is_err());
//! ```

use std::collections::BTreeMap;
use std::ops::RangeInclusive;

use super::file::{
    ControlSpec, FingerSpec, FingerTypeSpec, HandFile, JointSpec, LimitsSpec, ObjectSpec, PadSpec, PhalanxSpec,
    ProblemSpec, RouteSpec, SurfaceSpec, TaskSpec, TendonSpec, WorldSpec,
};
use crate::error::ProblemError;

/// Admissible finger counts.
pub const FINGERS: RangeInclusive<usize> = 2..=10;

/// Admissible phalanx counts.
pub const PHALANGES: RangeInclusive<usize> = 2..=4;

/// Smallest distance (m) between the pad contact points of neighbouring fingers on the
/// object's equator: a finger is 16 mm wide (the paper's phalanges are cylinders of radius
/// 8 mm), plus 4 mm of clearance.
pub const PAD_SPACING: f64 = 0.020;

/// A request outside the generator's ranges.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GenerateError {
    /// The finger count is outside [`FINGERS`].
    #[error("fingers: {0} is outside 2..=10")]
    Fingers(usize),
    /// The phalanx count is outside [`PHALANGES`].
    #[error("phalanges: {0} is outside 2..=4")]
    Phalanges(usize),
}

impl From<GenerateError> for ProblemError {
    fn from(e: GenerateError) -> Self {
        match e {
            GenerateError::Fingers(n) => ProblemError::invalid("fingers", format!("{n} is outside 2..=10")),
            GenerateError::Phalanges(p) => ProblemError::invalid("phalanges", format!("{p} is outside 2..=4")),
        }
    }
}

// The paper file's per-phalanx values at t = 0, 1/2, 1 (p1, p2, p3 of paper.toml), metres,
// kilograms and degrees.
/// Phalanx lengths (40 / 24 / 18 mm).
const LENGTH: [f64; 3] = [0.040, 0.024, 0.018];
/// Phalanx masses (20 / 10 / 7 g).
const MASS: [f64; 3] = [0.020, 0.010, 0.007];
/// Tendon attachment, from the phalanx's proximal end.
const ATTACH: [f64; 3] = [0.008, 0.006, 0.005];
/// Proximal sheath, from the proximal end (the last phalanx has none).
const SHEATH_PROXIMAL: [f64; 3] = [0.006, 0.003, 0.003];
/// Distal sheath, from the distal end (the last phalanx has none).
const SHEATH_DISTAL: [f64; 3] = [0.004, 0.003, 0.003];
/// Flexor moment arm (palmar, z < 0).
const FLEXOR_ARM: [f64; 3] = [-0.006, -0.005, -0.004];
/// Extensor moment arm (dorsal).
const EXTENSOR_ARM: [f64; 3] = [0.005, 0.004, 0.0035];
/// Radius of the cylindrical joint at the phalanx's base (p1's base is the MCP: unused).
const JOINT_RADIUS: [f64; 3] = [0.005, 0.005, 0.004];
/// Nominal flexion of the joint at the phalanx's base (degrees; p1: unused).
const JOINT_FLEXION: [f64; 3] = [25.0, 25.0, 15.0];
/// Finger length and mass (the sums of the paper's) and the interphalangeal flexion kept for
/// every p.
const FINGER_LENGTH: f64 = 0.082;
const FINGER_MASS: f64 = 0.037;
const IP_FLEXION_DEG: f64 = 40.0;
/// Radius (m) of the cylinders whose inertias the phalanges have.
const PHALANX_RADIUS: f64 = 0.008;
/// The paper's ball radius and palm circle (m).
const PAPER_OBJECT_RADIUS: f64 = 0.025;
const PAPER_PALM_RADIUS: f64 = 0.055;

/// The paper value `table` at the relative position `t` in [0, 1], piecewise linear between
/// t = 0, 1/2, 1.
fn at(table: [f64; 3], t: f64) -> f64 {
    if t <= 0.5 {
        table[0] + (table[1] - table[0]) * (t / 0.5)
    } else {
        table[1] + (table[2] - table[1]) * ((t - 0.5) / 0.5)
    }
}

/// `x` rounded to `digits` decimals (keeps the file readable: `-0.012`, not
/// `-0.011999999999999999`).
fn round(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

/// `x` rounded to 3 significant digits.
fn sig3(x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let d = 2 - x.abs().log10().floor() as i32;
    round(x, d)
}

/// Radius (m) of the ball held by `fingers` fingers: the paper's 25 mm, or
/// `PAD_SPACING / (2 sin(pi / n))` rounded up to 0.1 mm when larger (n = 8: 26.2 mm,
/// n = 10: 32.4 mm).
///
/// ```
/// use handforce_problems::hand::generate::object_radius;
/// assert_eq!(object_radius(3), 0.025);
/// assert!((object_radius(10) - 0.0324).abs() < 1e-12);
/// ```
pub fn object_radius(fingers: usize) -> f64 {
    let n = fingers.max(2) as f64;
    let needed = PAD_SPACING / (2.0 * (std::f64::consts::PI / n).sin());
    if needed <= PAPER_OBJECT_RADIUS {
        PAPER_OBJECT_RADIUS
    } else {
        (needed * 1e4).ceil() / 1e4
    }
}

/// The per-phalanx data of a finger of `p` phalanges (module documentation).
struct Phalanges {
    t: Vec<f64>,
    length: Vec<f64>,
    mass: Vec<f64>,
}

impl Phalanges {
    fn new(p: usize) -> Self {
        let t: Vec<f64> = (0..p).map(|j| j as f64 / (p - 1) as f64).collect();
        let raw_l: Vec<f64> = t.iter().map(|&t| at(LENGTH, t)).collect();
        let raw_m: Vec<f64> = t.iter().map(|&t| at(MASS, t)).collect();
        let (sl, sm) = (raw_l.iter().sum::<f64>(), raw_m.iter().sum::<f64>());
        let length = raw_l.iter().map(|l| round(l * FINGER_LENGTH / sl, 4)).collect();
        let mass = raw_m.iter().map(|m| round(m * FINGER_MASS / sm, 4)).collect();
        Self { t, length, mass }
    }

    fn name(j: usize) -> String {
        format!("p{}", j + 1)
    }

    /// x of a point `d` from the proximal end of phalanx j (barycentric frame, x distal).
    fn x_from_base(&self, j: usize, d: f64) -> f64 {
        round(-self.length[j] / 2.0 + d, 5)
    }

    /// x of a point `d` from the distal end of phalanx j.
    fn x_from_tip(&self, j: usize, d: f64) -> f64 {
        round(self.length[j] / 2.0 - d, 5)
    }
}

fn surface(kind: &str, origin: [f64; 3], axis: [f64; 3], reference: [f64; 3]) -> SurfaceSpec {
    SurfaceSpec { kind: kind.into(), radius: None, a: None, b: None, side: None, origin, axis, reference }
}

fn cylinder(radius: f64, x: f64, reference: f64) -> SurfaceSpec {
    SurfaceSpec { radius: Some(radius), ..surface("cylinder", [x, 0.0, 0.0], [0.0, 1.0, 0.0], [reference, 0.0, 0.0]) }
}

fn hyperboloid(a: f64, b: f64, x: f64, axis: [f64; 3], reference: f64) -> SurfaceSpec {
    SurfaceSpec { a: Some(a), b: Some(b), ..surface("hyperboloid", [x, 0.0, 0.0], axis, [reference, 0.0, 0.0]) }
}

fn joint_limits(torsion_mu: Option<f64>) -> LimitsSpec {
    LimitsSpec { mu: 0.5, torsion_mu, f_min: 0.2, f_max: 100.0, weights: [1.0, 1.0, 1.0] }
}

/// The name of the cylindrical joint at the base of phalanx `j` (1..p-1).
fn joint_name(j: usize, p: usize) -> String {
    match (j, p) {
        (_, 2) => "ip".into(),
        (1, _) => "pip".into(),
        (j, p) if j == p - 1 => "dip".into(),
        (j, _) => format!("ip{j}"),
    }
}

fn finger_type(p: usize) -> FingerTypeSpec {
    let ph = Phalanges::new(p);
    let phalanges = (0..p)
        .map(|j| {
            let (m, l, r) = (ph.mass[j], ph.length[j], PHALANX_RADIUS);
            let axial = sig3(m * r * r / 2.0);
            let transverse = sig3(m * (3.0 * r * r + l * l) / 12.0);
            PhalanxSpec { name: Phalanges::name(j), mass: m, inertia: [axial, transverse, transverse] }
        })
        .collect();
    let mut joints = vec![JointSpec {
        name: "mcp".into(),
        kind: "point-contact".into(),
        proximal_surface: hyperboloid(0.008, 0.012, -0.008, [0.0, 1.0, 0.0], 1.0),
        distal_surface: hyperboloid(0.006, 0.010, ph.x_from_base(0, 0.006), [0.0, 0.0, 1.0], -1.0),
        home_psi_deg: 90.0,
        rolling: vec![[0.0, -1.0], [1.0, 0.0]],
        stiffness: vec![2.0e4; 3],
        damping: vec![10.0; 3],
        limits: joint_limits(None),
    }];
    for j in 1..p {
        let r = at(JOINT_RADIUS, ph.t[j]);
        joints.push(JointSpec {
            name: joint_name(j, p),
            kind: "line-contact".into(),
            proximal_surface: cylinder(r, ph.x_from_tip(j - 1, r), 1.0),
            distal_surface: cylinder(r, ph.x_from_base(j, r), -1.0),
            home_psi_deg: 180.0,
            rolling: vec![[0.0, -1.0]],
            stiffness: vec![2.0e4, 2.0e4, 2.0e4, 2.0, 2.0],
            damping: vec![10.0, 10.0, 10.0, 5e-4, 5e-4],
            limits: joint_limits(Some(0.004)),
        });
    }
    let last = p - 1;
    let pad = PadSpec {
        name: "pad".into(),
        body: Phalanges::name(last),
        kind: "soft-finger".into(),
        surface: SurfaceSpec {
            radius: Some(0.007),
            ..surface("sphere", [ph.x_from_tip(last, 0.007), 0.0, -0.002], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0])
        },
        stiffness: vec![5.0e3, 5.0e3, 5.0e3, 0.5],
        damping: vec![5.0, 5.0, 5.0, 2e-4],
        limits: LimitsSpec { mu: 0.8, torsion_mu: Some(0.005), f_min: 1.0, f_max: 30.0, weights: [1.0, 1.0, 1.0] },
    };
    let point = |body: String, point: [f64; 3]| RouteSpec { body, point };
    let tendon = |name: String, route: Vec<RouteSpec>, t_max: f64| TendonSpec {
        name,
        route,
        stiffness: 1.0e4,
        t_min: 0.1,
        t_max,
        weights: [1.0, 1.0],
    };
    let mut tendons = Vec::with_capacity(2 * p + 2);
    for j in 0..p {
        for flexor in [true, false] {
            let arm = |t: f64| if flexor { at(FLEXOR_ARM, t) } else { at(EXTENSOR_ARM, t) };
            // the MCP extensor crosses the joint obliquely: -2 mm lateral on p1, +2 mm at the palm
            let oblique = if j == 0 && !flexor { 0.002 } else { 0.0 };
            let mut route =
                vec![point(Phalanges::name(j), [ph.x_from_base(j, at(ATTACH, ph.t[j])), -oblique, arm(ph.t[j])])];
            for k in (0..j).rev() {
                let z = arm(ph.t[k]);
                route.push(point(Phalanges::name(k), [ph.x_from_tip(k, at(SHEATH_DISTAL, ph.t[k])), 0.0, z]));
                route.push(point(Phalanges::name(k), [ph.x_from_base(k, at(SHEATH_PROXIMAL, ph.t[k])), 0.0, z]));
            }
            route.push(point("palm".into(), [-0.006, oblique, if flexor { -0.010 } else { 0.008 }]));
            let t_max = match (flexor, j) {
                (true, _) => 40.0,
                (false, 0) => 20.0,
                (false, _) => 10.0,
            };
            tendons.push(tendon(format!("t{}", 2 * j + if flexor { 1 } else { 2 }), route, t_max));
        }
    }
    for side in [1.0, -1.0] {
        // abductor: lateral +y, dorsal; adductor: lateral -y, palmar
        let route = vec![
            point(Phalanges::name(0), [ph.x_from_base(0, 0.010), side * 0.006, side * 0.003]),
            point("palm".into(), [-0.008, side * 0.009, side * 0.008]),
        ];
        tendons.push(tendon(format!("t{}", tendons.len() + 1), route, 20.0));
    }
    FingerTypeSpec { phalanges, joints, pad, tendons }
}

/// The nominal flexions (degrees) of the cylindrical joints of a finger of `p` phalanges,
/// summing to 40 degrees.
fn ip_flexions(p: usize) -> Vec<f64> {
    let t: Vec<f64> = (1..p).map(|j| j as f64 / (p - 1) as f64).collect();
    let raw: Vec<f64> = t.iter().map(|&t| at(JOINT_FLEXION, t)).collect();
    let sum: f64 = raw.iter().sum();
    raw.iter().map(|a| round(a * IP_FLEXION_DEG / sum, 2)).collect()
}

/// The hand file of `fingers` fingers of `phalanges` phalanges (module documentation), with
/// the paper file's world, problem, control and task sections.
pub fn generate(fingers: usize, phalanges: usize) -> Result<HandFile, GenerateError> {
    if !FINGERS.contains(&fingers) {
        return Err(GenerateError::Fingers(fingers));
    }
    if !PHALANGES.contains(&phalanges) {
        return Err(GenerateError::Phalanges(phalanges));
    }
    let radius = object_radius(fingers);
    let palm = round(PAPER_PALM_RADIUS + (radius - PAPER_OBJECT_RADIUS), 5);
    let mut angles = vec![vec![15.0, 0.0]];
    angles.extend(ip_flexions(phalanges).into_iter().map(|a| vec![a]));
    let mut grip = vec![vec![1.0, 0.0]];
    grip.extend((1..phalanges).map(|_| vec![1.0]));
    let fingers_list = (0..fingers)
        .map(|k| {
            let (s, c) = (2.0 * std::f64::consts::PI * k as f64 / fingers as f64).sin_cos();
            FingerSpec {
                name: format!("finger{}", k + 1),
                finger_type: "finger".into(),
                base: [palm * c, palm * s, 0.0],
                distal: [0.0, 0.0, 1.0],
                dorsal: [c, s, 0.0],
                angles_deg: angles.clone(),
                grip: grip.clone(),
            }
        })
        .collect();
    Ok(HandFile {
        format: "handforce.hand".into(),
        version: 1,
        name: format!("f{fingers}-p{phalanges}"),
        description: format!(
            "{fingers} fingers of {phalanges} phalanges (the paper's joint and tendon pattern, {} tendons each) \
             holding a sphere of radius {} mm",
            2 * phalanges + 2,
            round(radius * 1e3, 1)
        ),
        world: WorldSpec { gravity: [0.0, 0.0, -9.81] },
        problem: ProblemSpec { kappa: 0.01, norm_smoothing: 1e-3 },
        control: ControlSpec {
            rate_hz: 500.0,
            substeps: 8,
            kp: 10000.0,
            kv: 200.0,
            kp_hand: Some(1000.0),
            kv_hand: Some(63.2),
            posture_gain: 5.0,
        },
        task: TaskSpec {
            duration_s: 3.0,
            semi_axes_m: [0.005, 0.003],
            axis_a: [1.0, 0.0, 0.0],
            axis_b: [0.0, 0.0, 1.0],
        },
        object: ObjectSpec {
            name: "object".into(),
            mass: 0.03,
            radius,
            inertia: None,
            centre: [0.0, 0.0, 0.075],
            rpy_deg: [0.0, 0.0, 0.0],
        },
        finger_types: BTreeMap::from([("finger".to_string(), finger_type(phalanges))]),
        fingers: fingers_list,
    })
}

/// `file` as hand-file text (TOML through serde), after a comment naming its origin.
pub fn to_toml(file: &HandFile) -> String {
    let body = toml::to_string(file).expect("a hand file has only tables, strings, numbers and arrays");
    format!(
        "# {}\n# Written by handforce_problems::hand::generate (the paper's pattern, module documentation \
         there); units: m, kg, N, s, degrees.\n\n{body}",
        file.description
    )
}

/// [`generate`] as hand-file text ([`to_toml`]).
pub fn generate_toml(fingers: usize, phalanges: usize) -> Result<String, GenerateError> {
    generate(fingers, phalanges).map(|f| to_toml(&f))
}
