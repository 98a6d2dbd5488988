//! `finger`: one three-phalanx, eight-tendon finger with rolling joints (the finger of the
//! paper's Fig. 2) pressing its pad on a fixed surface, under gravity and seeded random pad
//! loads.
//!
//! # The mechanism (human index-finger scale)
//!
//! P: x forward (distal at zero angles), y lateral, z up (dorsal); gravity along -z; the
//! surface is the horizontal plane under the pad. Bodies 1..3 are the phalanges
//! ([`LENGTHS`], [`MASSES`], inertia of a solid cylinder of radius 8 mm); each body frame has
//! x along the bone (distal), y lateral, z dorsal, origin at mid-length. The finger is
//! abducted by [`ABDUCTION`] about z and flexed by [`FLEXION`] at MCP, PIP and DIP (flexion
//! = positive rotation about the lateral axis, bending the finger down).
//!
//! Rolling joints: the head of the proximal bone (metacarpal head radius 8 mm, phalanx-1 head
//! 5 mm, phalanx-2 head 4 mm) touches the flat base of the distal bone; the contact point is
//! head center + radius * (distal bone axis) and the normal is the distal bone's axis, so the
//! force of the proximal bone on the distal one is `f_z > 0` when the joint is compressed.
//!
//! | connection | kind | body / other | frame C_{k,i} |
//! |---|---|---|---|
//! | `finger/mcp` | point contact (saddle joint, c = 3) | phalanx 1 / ground | z = axis of phalanx 1 |
//! | `finger/pip` | line contact (c = 5) | phalanx 2 / phalanx 1 | z = axis of phalanx 2, x = lateral (the contact line) |
//! | `finger/dip` | line contact (c = 5) | phalanx 3 / phalanx 2 | z = axis of phalanx 3, x = lateral |
//! | `finger/pad` | soft finger (c = 4), not actuated | phalanx 3 / ground | z = up (surface normal), x = finger direction |
//!
//! The pad is a sphere of radius 6 mm on the palmar side of phalanx 3 (center 12 mm from the
//! base, 4 mm palmar); it touches the surface at its lowest point.
//!
//! Joint limits (the joints are unilateral): mu 0.5, mu_t 4 mm (the line contacts' moments
//! about y and z; half the width of a 8 mm joint), f_min 0.1 N, f_max [`JOINT_F_MAX`];
//! stiffness 5e4 N/m and 5 N m/rad. Pad: mu 0.8, mu_t 5 mm, f_min 0.1 N, f_max
//! [`PAD_F_MAX`], stiffness 1e4 N/m and 1 N m/rad.
//!
//! Tendons (stiffness 2e4 N/m, t_min 0.1 N, t_max 50 N, each pulled by its own motor, so
//! Gamma = I_8), routed through sheaths to motors in the forearm (x = -0.15 m):
//! tendons 1, 3, 5 flex MCP, PIP, DIP (palmar side, 6/5/4 mm below the bone axis of phalanx
//! 1/2/3), tendons 2, 4, 6 extend them (dorsal side); the tendon of joint j attaches on
//! phalanx j, 4 mm from its base, and passes through two sheaths (3 mm from each end) on each
//! proximal phalanx and one palm sheath behind the metacarpal head. Tendons 7 and 8
//! (ab/adduction) run on the two lateral sides (6 mm) and attach on phalanx 1, 8 mm from its
//! base.
//!
//! Counts: s = 3 + 5 + 5 + 4 = 17, r = 8, N = 25, 6n = 18. The closed chain
//! palm-finger-surface has one mobility left by the contacts, which the tendons control, so
//! rank Gbar = 18, rank E = rank [Gbar^T Gammabar^T] - 18 = 7 (tested).
//!
//! # The instances
//!
//! `F^B = -(weights of the phalanges) - (pad load)`. The pad load is an external force at the
//! pad's contact point pushing the fingertip onto the surface: a normal part P uniform in
//! [1, 5] N and a tangential part uniform in the disc of radius 0.25 P (ChaCha8, seed
//! [`SEED`]): [`FEASIBLE`] instances `finger/000`...
//!
//! Then [`INFEASIBLE`] instances `finger/infeasible-00`..., whose pad load also pulls the
//! fingertip back towards the palm: `load = pressing - X d`, `d` the horizontal finger
//! direction `Rz(abduction) e_x`, `X = 150 + 25 k` N, `pressing` as above (its component
//! along `d` is at most 0.25 * 5 = 1.25 N). **They are infeasible for sure**: sum the force
//! rows of `Gbar fbar = F^B` over the bodies (in P) and project on `d`. The joints pip and dip
//! are internal (action and reaction cancel) and gravity is vertical (`d . g = 0`), so
//! `X - d . pressing = d . f_mcp + d . f_pad + sum_j t_j (d . u_j)` with `u_j` the unit
//! direction of tendon j's segment from its last body point to its palm sheath. Every palm
//! sheath lies proximal of that point (`d . u_j < 0`, tested) and `t_j >= t_min > 0`, so the
//! tendons only subtract, while `|d . f| <= ||f|| <= ||f||_eps <= f_max` (Table I, k = 1).
//! Hence `X - 1.25 < JOINT_F_MAX + PAD_F_MAX = 120` N, a contradiction since `X >= 150` N.

use nalgebra::{DVector, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::ProblemError;
use crate::mechanics::connection::{Connection, ConnectionKind, ConnectionLimits, ContactFrames};
use crate::mechanics::geometry::{frame_from_normal, Mat3, Pose, Vec3};
use crate::mechanics::mechanism::{Body, Mechanism, ProblemSettings};
use crate::mechanics::tendon::{RoutePoint, Tendon, TendonBounds};
use crate::problem::InternalForceProblem;

/// Phalanx lengths (m): proximal, middle, distal.
pub const LENGTHS: [f64; 3] = [0.045, 0.025, 0.020];
/// Phalanx masses (kg).
pub const MASSES: [f64; 3] = [0.020, 0.010, 0.008];
/// Flexion of MCP, PIP, DIP (rad): 20, 30, 15 degrees.
pub const FLEXION: [f64; 3] = [20.0 * DEG, 30.0 * DEG, 15.0 * DEG];
/// Abduction of the MCP about the vertical (rad): 5 degrees.
pub const ABDUCTION: f64 = 5.0 * DEG;
/// Radii of the rolling heads: metacarpal, phalanx 1, phalanx 2 (m).
pub const HEAD_RADII: [f64; 3] = [0.008, 0.005, 0.004];
/// Palmar/dorsal offset of the flexor/extensor routes on phalanx 1, 2, 3 (m).
pub const MOMENT_ARMS: [f64; 3] = [0.006, 0.005, 0.004];
/// Lateral offset of the ab/adduction tendons (m).
pub const LATERAL_ARM: f64 = 0.006;
/// Pad radius (m).
pub const PAD_RADIUS: f64 = 0.006;
/// f_max of the joints (N).
pub const JOINT_F_MAX: f64 = 100.0;
/// f_max of the pad (N).
pub const PAD_F_MAX: f64 = 20.0;
/// Gravity (m/s^2), along -z of P.
pub const GRAVITY: f64 = 9.81;
/// Number of regular instances.
pub const FEASIBLE: usize = 100;
/// Number of certainly infeasible instances.
pub const INFEASIBLE: usize = 3;
/// Seed of the ChaCha8 generator.
pub const SEED: u64 = 0xF1_6E_70;
/// Problem settings of the set.
pub const SETTINGS: ProblemSettings = ProblemSettings { kappa: 0.05, norm_smoothing: 1e-3 };
/// Index of the pad among the connections.
pub const PAD: usize = 3;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Limits of the three joints.
pub const JOINT_LIMITS: ConnectionLimits =
    ConnectionLimits { mu: 0.5, torsion_mu: Some(0.004), f_min: 0.1, f_max: JOINT_F_MAX, weights: [1.0, 1.0, 1.0] };
/// Limits of the pad.
pub const PAD_LIMITS: ConnectionLimits =
    ConnectionLimits { mu: 0.8, torsion_mu: Some(0.005), f_min: 0.1, f_max: PAD_F_MAX, weights: [1.0, 1.0, 1.0] };
/// Bounds of every tendon.
pub const TENDON_BOUNDS: TendonBounds = TendonBounds { t_min: 0.1, t_max: 50.0, weights: [1.0, 1.0] };

/// The horizontal finger direction `d = Rz(abduction) e_x` (P coordinates).
pub fn finger_direction() -> Vec3 {
    Rotation3::from_axis_angle(&Vector3::z_axis(), ABDUCTION) * Vec3::x()
}

fn cylinder_inertia(m: f64, l: f64) -> Mat3 {
    let r: f64 = 0.008;
    let ia = 0.5 * m * r * r;
    let it = m * (3.0 * r * r + l * l) / 12.0;
    Mat3::from_diagonal(&Vec3::new(ia, it, it))
}

fn err(reason: &str) -> ProblemError {
    ProblemError::invalid("finger", reason)
}

/// The finger mechanism described in the module docs.
pub fn mechanism() -> Result<Mechanism, ProblemError> {
    let abd = Rotation3::from_axis_angle(&Vector3::z_axis(), ABDUCTION);
    let lateral = abd * Vec3::y();
    let mut phi = 0.0;
    let mut rots = Vec::new();
    for th in FLEXION {
        phi += th;
        rots.push(abd * Rotation3::from_axis_angle(&Vector3::y_axis(), phi));
    }
    let axis = |j: usize| rots[j] * Vec3::x();
    // metacarpal head center: the MCP contact is at the origin at zero angles
    let c0 = Vec3::new(-HEAD_RADII[0], 0.0, 0.0);
    let mut contact = Vec::new(); // q_1, q_2, q_3
    let mut poses = vec![Pose::identity()];
    let mut head = c0;
    for j in 0..3 {
        let q = head + axis(j) * HEAD_RADII[j];
        contact.push(q);
        let center = q + axis(j) * (0.5 * LENGTHS[j]);
        poses.push(Pose::from_parts(center.into(), rots[j].into()));
        if j < 2 {
            head = q + axis(j) * (LENGTHS[j] - HEAD_RADII[j + 1]);
        }
    }
    let bodies: Vec<Body> = (0..3)
        .map(|j| {
            Body::new(format!("phalanx{}", j + 1), MASSES[j], cylinder_inertia(MASSES[j], LENGTHS[j]), poses[j + 1])
        })
        .collect();

    let joint = |name: &str, kind, j: usize| -> Result<Connection, ProblemError> {
        let g = frame_from_normal(&contact[j], &axis(j), &lateral).ok_or_else(|| err("degenerate joint frame"))?;
        let frames = ContactFrames::from_world(&g, j + 1, j, &poses)?;
        let stiffness = if kind == ConnectionKind::PointContact { vec![5e4; 3] } else { vec![5e4, 5e4, 5e4, 5.0, 5.0] };
        Ok(Connection::new(name, kind, j + 1, j, frames, stiffness, JOINT_LIMITS))
    };
    let mut connections = vec![
        joint("finger/mcp", ConnectionKind::PointContact, 0)?,
        joint("finger/pip", ConnectionKind::LineContact, 1)?,
        joint("finger/dip", ConnectionKind::LineContact, 2)?,
    ];
    // pad: sphere on the palmar side of phalanx 3, touching the plane below it
    let pad_center = poses[3] * nalgebra::Point3::new(0.5 * LENGTHS[2] - 0.008, 0.0, -0.004);
    let pad_point = pad_center.coords - Vec3::z() * PAD_RADIUS;
    let g =
        frame_from_normal(&pad_point, &Vec3::z(), &finger_direction()).ok_or_else(|| err("degenerate pad frame"))?;
    let frames = ContactFrames::from_world(&g, 3, 0, &poses)?;
    connections.push(Connection::new(
        "finger/pad",
        ConnectionKind::SoftFinger,
        3,
        0,
        frames,
        vec![1e4, 1e4, 1e4, 1.0],
        PAD_LIMITS,
    ));

    // tendons: body-local route points, palm sheaths and motors in P
    let end = 0.003;
    let flexor_route = |j: usize, side: f64| -> Vec<RoutePoint> {
        let mut r = vec![RoutePoint::new(j + 1, Vec3::new(-0.5 * LENGTHS[j] + 0.004, 0.0, side * MOMENT_ARMS[j]))];
        for m in (0..j).rev() {
            let h = side * MOMENT_ARMS[m];
            r.push(RoutePoint::new(m + 1, Vec3::new(0.5 * LENGTHS[m] - end, 0.0, h)));
            r.push(RoutePoint::new(m + 1, Vec3::new(-0.5 * LENGTHS[m] + end, 0.0, h)));
        }
        r.push(RoutePoint::new(0, Vec3::new(-0.012, 0.0, side * 0.009)));
        r.push(RoutePoint::new(0, Vec3::new(-0.15, 0.0, side * 0.012)));
        r
    };
    let mut tendons = Vec::new();
    for j in 0..3 {
        for (k, side) in [(0usize, -1.0), (1, 1.0)] {
            let idx = 2 * j + k;
            tendons.push(Tendon::new(
                format!("finger/t{}", idx + 1),
                flexor_route(j, side),
                2e4,
                TENDON_BOUNDS,
                Some(idx),
            ));
        }
    }
    for (k, side) in [(6usize, 1.0), (7, -1.0)] {
        let route = vec![
            RoutePoint::new(1, Vec3::new(-0.5 * LENGTHS[0] + 0.008, side * LATERAL_ARM, 0.0)),
            RoutePoint::new(0, Vec3::new(-0.010, side * 0.009, 0.0)),
            RoutePoint::new(0, Vec3::new(-0.15, side * 0.010, 0.0)),
        ];
        tendons.push(Tendon::new(format!("finger/t{}", k + 1), route, 2e4, TENDON_BOUNDS, Some(k)));
    }
    Mechanism::new(bodies, connections, tendons)
}

/// The pad's contact point (P coordinates) of the mechanism.
pub fn pad_point(m: &Mechanism) -> Vec3 {
    m.connections()[PAD].force_frame(m.poses()).translation.vector
}

/// F^B for an external force `load` (P coordinates) at the pad's contact point.
pub fn pad_wrench(m: &Mechanism, load: &Vec3) -> Result<DVector<f64>, ProblemError> {
    let mut w = m.gravity_wrench(&Vec3::new(0.0, 0.0, -GRAVITY));
    let l = m.load_wrench(3, &pad_point(m), load, &Vec3::zeros())?;
    for i in 0..6 {
        w[12 + i] -= l[i];
    }
    Ok(w)
}

fn pressing_load(rng: &mut ChaCha8Rng) -> Vec3 {
    let p = rng.random_range(1.0..5.0);
    let (tx, ty) = loop {
        let (a, b): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if a * a + b * b <= 1.0 {
            break (a, b);
        }
    };
    Vec3::new(0.25 * p * tx, 0.25 * p * ty, -p)
}

/// The instances of the set (see the module docs): `finger/000`..`finger/099`, then
/// `finger/infeasible-00`..`finger/infeasible-02`.
pub fn instances() -> Result<Vec<InternalForceProblem>, ProblemError> {
    let mech = mechanism()?;
    let asm = mech.assemble()?;
    if asm.distribution.dim() == 0 {
        return Err(err("the internal-force basis E is empty"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut out = Vec::with_capacity(FEASIBLE + INFEASIBLE);
    for k in 0..FEASIBLE {
        let load = pressing_load(&mut rng);
        out.push(asm.problem(format!("finger/{k:03}"), &pad_wrench(&mech, &load)?, &SETTINGS)?);
    }
    for k in 0..INFEASIBLE {
        let load = pressing_load(&mut rng) - finger_direction() * (150.0 + 25.0 * k as f64);
        out.push(asm.problem(format!("finger/infeasible-{k:02}"), &pad_wrench(&mech, &load)?, &SETTINGS)?);
    }
    Ok(out)
}
