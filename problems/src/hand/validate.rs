//! From a parsed [`HandFile`] to a validated [`Hand`]: template expansion and checks with
//! field paths naming the flat entry (`bodies[i] (name)`, `connections[c] (name)`,
//! `tendons[j] (name)`).

use nalgebra::{Point3, Rotation3, UnitQuaternion};

use super::file::{
    ControlSpec, FingerSpec, FingerTypeSpec, HandFile, LimitsSpec, ObjectSpec, ProblemSpec, SurfaceSpec, TaskSpec,
    TendonSpec,
};
use super::{Control, Finger, Hand, HandBody, HandConnection, TaskSettings};
use crate::error::ProblemError;
use crate::mechanics::connection::{ConnectionKind, ConnectionLimits};
use crate::mechanics::dynamics::RigidBody;
use crate::mechanics::geometry::{Mat3, Pose, Vec3};
use crate::mechanics::mechanism::ProblemSettings;
use crate::mechanics::surface::{AnySurface, Cylinder, Hyperboloid, Placed, Side, Sphere, Surface, Vec2};
use crate::mechanics::tendon::{RoutePoint, Tendon, TendonBounds};
use crate::number::fmt_num;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn inv(field: impl Into<String>, reason: impl Into<String>) -> ProblemError {
    ProblemError::invalid(field, reason)
}

fn finite(field: &str, v: f64) -> Result<(), ProblemError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ProblemError::NonFinite { field: field.to_string(), value: v })
    }
}

fn positive(field: &str, v: f64) -> Result<(), ProblemError> {
    finite(field, v)?;
    if v <= 0.0 {
        return Err(inv(field, format!("must be > 0, found {}", fmt_num(v, None))));
    }
    Ok(())
}

fn vec3(field: &str, v: &[f64; 3]) -> Result<Vec3, ProblemError> {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

fn unit(field: &str, v: &[f64; 3]) -> Result<Vec3, ProblemError> {
    let u = vec3(field, v)?;
    let n = u.norm();
    if n <= 1e-12 {
        return Err(inv(field, "must be a non-zero direction"));
    }
    Ok(u / n)
}

/// A right-handed frame with z along `z` and x along the part of `x` orthogonal to it.
fn frame(field: &str, origin: Vec3, z: &[f64; 3], x: &[f64; 3]) -> Result<Pose, ProblemError> {
    let z = unit(&format!("{field}.axis"), z)?;
    let xr = vec3(&format!("{field}.reference"), x)?;
    let xo = xr - z * z.dot(&xr);
    if xo.norm() <= 1e-9 * xr.norm().max(1e-300) {
        return Err(inv(format!("{field}.reference"), "must not be parallel to the axis"));
    }
    let xo = xo.normalize();
    let y = z.cross(&xo);
    Ok(crate::mechanics::geometry::pose(&Mat3::from_columns(&[xo, y, z]), &origin))
}

fn kind(field: &str, s: &str) -> Result<ConnectionKind, ProblemError> {
    Ok(match s {
        "point-contact" => ConnectionKind::PointContact,
        "soft-finger" => ConnectionKind::SoftFinger,
        "line-contact" => ConnectionKind::LineContact,
        "rigid" => ConnectionKind::Rigid,
        _ => {
            return Err(inv(
                field,
                format!("unknown kind {s:?} (known: point-contact, soft-finger, line-contact, rigid)"),
            ))
        }
    })
}

fn surface(field: &str, s: &SurfaceSpec, placement: &Pose) -> Result<Placed<AnySurface>, ProblemError> {
    let side = match s.side.as_deref() {
        None | Some("convex") => Side::Convex,
        Some("concave") => Side::Concave,
        Some(other) => return Err(inv(format!("{field}.side"), format!("must be convex or concave, found {other:?}"))),
    };
    let need = |name: &str, v: Option<f64>| -> Result<f64, ProblemError> {
        let f = format!("{field}.{name}");
        let v = v.ok_or_else(|| inv(&f, format!("required for a {}", s.kind)))?;
        positive(&f, v)?;
        Ok(v)
    };
    let any = match s.kind.as_str() {
        "sphere" => AnySurface::Sphere(Sphere { radius: need("radius", s.radius)?, side }),
        "cylinder" => AnySurface::Cylinder(Cylinder { radius: need("radius", s.radius)?, side }),
        "hyperboloid" => AnySurface::Hyperboloid(Hyperboloid { a: need("a", s.a)?, b: need("b", s.b)?, side }),
        "plane" => AnySurface::Plane,
        other => {
            return Err(inv(
                format!("{field}.type"),
                format!("unknown surface {other:?} (known: sphere, cylinder, hyperboloid, plane)"),
            ))
        }
    };
    any.validate().map_err(|e| ProblemError::from(e).in_field(field))?;
    let origin = vec3(&format!("{field}.origin"), &s.origin)?;
    let local = frame(field, origin, &s.axis, &s.reference)?;
    Ok(Placed::new(placement * local, any))
}

fn limits(field: &str, l: &LimitsSpec, kind: ConnectionKind) -> Result<ConnectionLimits, ProblemError> {
    let f = |n: &str| format!("{field}.limits.{n}");
    positive(&f("mu"), l.mu)?;
    finite(&f("f_min"), l.f_min)?;
    finite(&f("f_max"), l.f_max)?;
    if l.f_min < 0.0 {
        return Err(inv(f("f_min"), format!("must be >= 0, found {}", fmt_num(l.f_min, None))));
    }
    if l.f_max <= l.f_min {
        return Err(inv(
            f("f_max"),
            format!("must exceed f_min = {}, found {}", fmt_num(l.f_min, None), fmt_num(l.f_max, None)),
        ));
    }
    if !kind.friction_moments().is_empty() {
        match l.torsion_mu {
            Some(t) => positive(&f("torsion_mu"), t)?,
            None => return Err(inv(f("torsion_mu"), format!("required for a {}", kind.name()))),
        }
    }
    for (i, w) in l.weights.iter().enumerate() {
        positive(&format!("{field}.limits.weights[{i}]"), *w)?;
    }
    Ok(ConnectionLimits { mu: l.mu, torsion_mu: l.torsion_mu, f_min: l.f_min, f_max: l.f_max, weights: l.weights })
}

fn springs(field: &str, kind: ConnectionKind, k: &[f64], d: &[f64]) -> Result<(), ProblemError> {
    let c = kind.components();
    for (name, v) in [("stiffness", k), ("damping", d)] {
        if v.len() != c {
            return Err(ProblemError::Dimension {
                field: format!("{field}.{name}"),
                expected: format!("{c} entries (a {} has c = {c})", kind.name()),
                found: format!("{} entries", v.len()),
            });
        }
    }
    for (j, v) in k.iter().enumerate() {
        positive(&format!("{field}.stiffness[{j}]"), *v)?;
    }
    for (j, v) in d.iter().enumerate() {
        let f = format!("{field}.damping[{j}]");
        finite(&f, *v)?;
        if *v < 0.0 {
            return Err(inv(f, format!("must be >= 0, found {}", fmt_num(*v, None))));
        }
    }
    Ok(())
}

fn inertia_matrix(field: &str, m: &[f64; 3]) -> Result<Mat3, ProblemError> {
    for (i, v) in m.iter().enumerate() {
        positive(&format!("{field}[{i}]"), *v)?;
    }
    Ok(Mat3::from_diagonal(&Vec3::new(m[0], m[1], m[2])))
}

fn rigid(field: &str, mass: f64, inertia: Mat3) -> Result<RigidBody, ProblemError> {
    positive(&format!("{field}.mass"), mass)?;
    RigidBody::new(mass, inertia).map_err(|e| ProblemError::from(e).in_field(format!("{field}.inertia")))
}

/// The bodies, connections and tendons of the hand, filled finger by finger.
#[derive(Default)]
struct Parts {
    bodies: Vec<HandBody>,
    connections: Vec<HandConnection>,
    tendons: Vec<Tendon>,
}

/// What the names inside one finger type mean for one finger: its phalanges are the bodies
/// `first..` (1-based, the palm is 0) and its frame F sits at `g_PF` in the palm.
struct FingerScope<'a> {
    spec: &'a FingerSpec,
    ty: &'a FingerTypeSpec,
    /// `fingers[i] (name)`.
    path: String,
    first: usize,
    names: Vec<String>,
    g_PF: Pose,
}

impl FingerScope<'_> {
    /// The body index of a phalanx name of this finger, or of `palm`.
    fn resolve(&self, name: &str) -> Option<usize> {
        if name == "palm" {
            Some(0)
        } else {
            self.names.iter().position(|n| n == name).map(|j| self.first + j)
        }
    }
}

/// Expand, validate and build (see the module documentation of [`crate::hand`]). The checks
/// run in file order, so the first error is the same whatever the number of mistakes.
pub(super) fn build_hand(file: &HandFile) -> Result<Hand, ProblemError> {
    header(file)?;
    let gravity = vec3("world.gravity", &file.world.gravity)?;
    let settings = problem_settings(&file.problem)?;
    let control = control(&file.control)?;
    let task = task(&file.task)?;
    let object = object_index(file)?;
    let mut parts = Parts::default();
    let mut fingers: Vec<Finger> = Vec::new();
    for (fi, f) in file.fingers.iter().enumerate() {
        let finger = finger(file, fi, f, object, &fingers, &mut parts)?;
        fingers.push(finger);
    }
    let (object_centre, object_rotation) = object_body(&file.object, object, &mut parts)?;
    unique_body_names(&parts.bodies)?;

    let mut hand = Hand {
        name: file.name.clone(),
        description: file.description.clone(),
        gravity,
        settings,
        bodies: parts.bodies,
        connections: parts.connections,
        tendons: parts.tendons,
        object,
        object_radius: file.object.radius,
        fingers,
        control,
        task,
        nominal: super::HandState::default(),
        object_centre,
        object_rotation,
    };
    hand.nominal = hand.nominal_grasp()?;
    no_interpenetration(&hand)?;
    // the mechanism at the nominal grasp must be valid and assemble (rank Gbar = 6n)
    let mech = hand.mechanism(&hand.nominal)?;
    mech.assemble()?;
    Ok(hand)
}

/// `format` and `version`.
fn header(file: &HandFile) -> Result<(), ProblemError> {
    if file.format != "handforce.hand" {
        return Err(inv("format", format!("expected \"handforce.hand\", found {:?}", file.format)));
    }
    if file.version != 1 {
        return Err(inv("version", format!("expected 1, found {}", file.version)));
    }
    Ok(())
}

/// `[problem]`: kappa and the norm smoothing.
fn problem_settings(p: &ProblemSpec) -> Result<ProblemSettings, ProblemError> {
    positive("problem.kappa", p.kappa)?;
    finite("problem.norm_smoothing", p.norm_smoothing)?;
    if p.norm_smoothing < 0.0 {
        return Err(inv("problem.norm_smoothing", "must be >= 0"));
    }
    Ok(ProblemSettings { kappa: p.kappa, norm_smoothing: p.norm_smoothing })
}

/// `[control]`: rate, substeps and gains (the hand's gains default to the object's).
fn control(c: &ControlSpec) -> Result<Control, ProblemError> {
    positive("control.rate_hz", c.rate_hz)?;
    crate::bounds::positive_up_to("control.rate_hz", c.rate_hz, crate::bounds::MAX_RATE_HZ)?;
    crate::bounds::count("control.substeps", c.substeps, crate::bounds::MAX_SUBSTEPS)?;
    if c.substeps == 0 {
        return Err(inv("control.substeps", "must be >= 1"));
    }
    positive("control.kp", c.kp)?;
    positive("control.kv", c.kv)?;
    if let Some(k) = c.kp_hand {
        positive("control.kp_hand", k)?;
    }
    if let Some(k) = c.kv_hand {
        positive("control.kv_hand", k)?;
    }
    finite("control.posture_gain", c.posture_gain)?;
    if c.posture_gain < 0.0 {
        return Err(inv("control.posture_gain", format!("must be >= 0, found {}", fmt_num(c.posture_gain, None))));
    }
    Ok(Control {
        rate_hz: c.rate_hz,
        substeps: c.substeps,
        kp: c.kp,
        kv: c.kv,
        kp_hand: c.kp_hand.unwrap_or(c.kp),
        kv_hand: c.kv_hand.unwrap_or(c.kv),
        posture_gain: c.posture_gain,
    })
}

/// `[task]`: the ellipse (duration, semi-axes, two orthogonal unit axes).
fn task(t: &TaskSpec) -> Result<TaskSettings, ProblemError> {
    positive("task.duration_s", t.duration_s)?;
    crate::bounds::positive_up_to("task.duration_s", t.duration_s, crate::bounds::MAX_DURATION_S)?;
    positive("task.semi_axes_m[0]", t.semi_axes_m[0])?;
    positive("task.semi_axes_m[1]", t.semi_axes_m[1])?;
    let axis_a = unit("task.axis_a", &t.axis_a)?;
    let axis_b = unit("task.axis_b", &t.axis_b)?;
    if axis_a.dot(&axis_b).abs() > 1e-9 {
        return Err(inv("task.axis_b", "must be orthogonal to task.axis_a"));
    }
    Ok(TaskSettings { duration: t.duration_s, semi_axes: t.semi_axes_m, axis_a, axis_b })
}

/// The object's body index (it comes after every phalanx): at least one finger, every
/// finger of a known type.
fn object_index(file: &HandFile) -> Result<usize, ProblemError> {
    if file.fingers.is_empty() {
        return Err(inv("fingers", "a hand needs at least one finger"));
    }
    let mut n_phalanges = 0;
    for (fi, f) in file.fingers.iter().enumerate() {
        let ty = file.finger_types.get(&f.finger_type).ok_or_else(|| {
            inv(
                format!("fingers[{fi}] ({}).type", f.name),
                format!(
                    "unknown finger type {:?} (known: {})",
                    f.finger_type,
                    file.finger_types.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        n_phalanges += ty.phalanges.len();
    }
    Ok(n_phalanges + 1)
}

/// One finger (`fingers[fi]`, after the fingers `done`): its name, its type's shape, its
/// frame, then its phalanges, joints, pad and tendons, added to `parts`.
fn finger(
    file: &HandFile,
    fi: usize,
    f: &FingerSpec,
    object: usize,
    done: &[Finger],
    parts: &mut Parts,
) -> Result<Finger, ProblemError> {
    let path = format!("fingers[{fi}] ({})", f.name);
    if f.name.is_empty() || f.name.contains('/') {
        return Err(inv(format!("{path}.name"), "must be non-empty and contain no '/'"));
    }
    if done.iter().any(|g| g.name == f.name) {
        return Err(inv(format!("{path}.name"), format!("duplicate finger name {:?}", f.name)));
    }
    let ty = &file.finger_types[&f.finger_type];
    finger_type_shape(&f.finger_type, ty)?;
    let base = vec3(&format!("{path}.base"), &f.base)?;
    // frame() builds z = dorsal, x = distal orthogonalised: the finger frame F
    let g_PF = frame(&path, base, &f.dorsal, &f.distal).map_err(|e| match e {
        ProblemError::Invalid { reason, .. } => inv(format!("{path}.distal"), reason),
        other => other,
    })?;
    let mut finger = Finger {
        name: f.name.clone(),
        bodies: Vec::new(),
        connections: Vec::new(),
        tendons: Vec::new(),
        angles: Vec::new(),
        grip: Vec::new(),
    };
    let mut scope = FingerScope { spec: f, ty, path, first: parts.bodies.len() + 1, names: Vec::new(), g_PF };
    phalanges(&mut scope, &mut finger, parts)?;
    joints(&scope, &mut finger, parts)?;
    pad(&scope, file.object.radius, object, &mut finger, parts)?;
    finger_tendons(&scope, &mut finger, parts)?;
    Ok(finger)
}

/// A finger type has phalanges and one joint per phalanx.
fn finger_type_shape(name: &str, ty: &FingerTypeSpec) -> Result<(), ProblemError> {
    if ty.phalanges.is_empty() {
        return Err(inv(format!("finger_types.{name}.phalanges"), "needs at least one phalanx"));
    }
    if ty.joints.len() != ty.phalanges.len() {
        return Err(inv(
            format!("finger_types.{name}.joints"),
            format!("needs one joint per phalanx ({}), found {}", ty.phalanges.len(), ty.joints.len()),
        ));
    }
    Ok(())
}

/// The finger's phalanges as bodies `finger/phalanx`, each name once and none `palm`.
fn phalanges(scope: &mut FingerScope, finger: &mut Finger, parts: &mut Parts) -> Result<(), ProblemError> {
    for p in &scope.ty.phalanges {
        let idx = parts.bodies.len();
        let name = format!("{}/{}", scope.spec.name, p.name);
        if scope.names.contains(&p.name) || p.name == "palm" {
            return Err(inv(format!("bodies[{idx}] ({name}).name"), "duplicate or reserved phalanx name"));
        }
        let field = format!("bodies[{idx}] ({name})");
        let inertia = inertia_matrix(&format!("{field}.inertia"), &p.inertia)?;
        let rb = rigid(&field, p.mass, inertia)?;
        scope.names.push(p.name.clone());
        finger.bodies.push(idx + 1);
        parts.bodies.push(HandBody { name, rigid: rb });
    }
    Ok(())
}

/// The finger's joints as connections `finger/joint`, each phalanx rolling on the one
/// before (the first on the palm, placed at the finger frame), with the finger's nominal
/// angles and grip directions, one entry per rolling direction.
fn joints(scope: &FingerScope, finger: &mut Finger, parts: &mut Parts) -> Result<(), ProblemError> {
    let (f, ty, fpath) = (scope.spec, scope.ty, &scope.path);
    let identity = Pose::identity();
    if f.angles_deg.len() != ty.joints.len() {
        return Err(inv(format!("{fpath}.angles_deg"), format!("needs one list per joint ({})", ty.joints.len())));
    }
    if f.grip.len() != ty.joints.len() {
        return Err(inv(format!("{fpath}.grip"), format!("needs one list per joint ({})", ty.joints.len())));
    }
    for (j, js) in ty.joints.iter().enumerate() {
        let cidx = parts.connections.len();
        let name = format!("{}/{}", f.name, js.name);
        let field = format!("connections[{cidx}] ({name})");
        let k = kind(&format!("{field}.kind"), &js.kind)?;
        springs(&field, k, &js.stiffness, &js.damping)?;
        let lim = limits(&field, &js.limits, k)?;
        let prox_place = if j == 0 { scope.g_PF } else { identity };
        let surface_other = surface(&format!("{field}.proximal_surface"), &js.proximal_surface, &prox_place)?;
        let surface_body = surface(&format!("{field}.distal_surface"), &js.distal_surface, &identity)?;
        finite(&format!("{field}.home_psi_deg"), js.home_psi_deg)?;
        let rolling = rolling_directions(&field, &js.rolling)?;
        for (what, list) in [("angles_deg", &f.angles_deg[j]), ("grip", &f.grip[j])] {
            if list.len() != rolling.len() {
                return Err(inv(
                    format!("{fpath}.{what}[{j}]"),
                    format!("needs {} entries (the rolling directions of {name})", rolling.len()),
                ));
            }
            for (d, v) in list.iter().enumerate() {
                finite(&format!("{fpath}.{what}[{j}][{d}]"), *v)?;
            }
        }
        finger.angles.push(f.angles_deg[j].iter().map(|a| a * DEG).collect());
        finger.grip.push(f.grip[j].clone());
        finger.connections.push(cidx);
        parts.connections.push(HandConnection {
            name,
            kind: k,
            body: scope.first + j,
            other: if j == 0 { 0 } else { scope.first + j - 1 },
            surface_body,
            surface_other,
            stiffness: js.stiffness.clone(),
            damping: js.damping.clone(),
            limits: lim,
            home_psi: js.home_psi_deg * DEG,
            rolling,
        });
    }
    Ok(())
}

/// A joint's rolling directions: at least one, each finite and non-zero.
fn rolling_directions(field: &str, list: &[[f64; 2]]) -> Result<Vec<Vec2>, ProblemError> {
    if list.is_empty() {
        return Err(inv(format!("{field}.rolling"), "needs at least one rolling direction"));
    }
    let mut rolling = Vec::new();
    for (d, r) in list.iter().enumerate() {
        let v = Vec2::new(r[0], r[1]);
        if !v.iter().all(|x| x.is_finite()) || v.norm() == 0.0 {
            return Err(inv(format!("{field}.rolling[{d}]"), "must be a finite non-zero direction"));
        }
        rolling.push(v);
    }
    Ok(rolling)
}

/// The finger's pad as the connection `finger/pad` between one of its phalanges and the
/// object (body `object`, a sphere of `radius`; its surface is placed with the object).
fn pad(
    scope: &FingerScope,
    radius: f64,
    object: usize,
    finger: &mut Finger,
    parts: &mut Parts,
) -> Result<(), ProblemError> {
    let (f, pad) = (scope.spec, &scope.ty.pad);
    let identity = Pose::identity();
    let cidx = parts.connections.len();
    let name = format!("{}/{}", f.name, pad.name);
    let field = format!("connections[{cidx}] ({name})");
    let k = kind(&format!("{field}.kind"), &pad.kind)?;
    let body = match scope.resolve(&pad.body) {
        Some(b) if b > 0 => b,
        _ => {
            return Err(inv(
                format!("{field}.body"),
                format!("unknown body \"{}/{}\" (the pad must be on a phalanx of {})", f.name, pad.body, f.name),
            ))
        }
    };
    springs(&field, k, &pad.stiffness, &pad.damping)?;
    let lim = limits(&field, &pad.limits, k)?;
    let surface_body = surface(&format!("{field}.surface"), &pad.surface, &identity)?;
    let object_surface =
        Placed::new(identity, AnySurface::Sphere(Sphere { radius: radius.max(f64::MIN_POSITIVE), side: Side::Convex }));
    finger.connections.push(cidx);
    parts.connections.push(HandConnection {
        name,
        kind: k,
        body,
        other: object,
        surface_body,
        surface_other: object_surface,
        stiffness: pad.stiffness.clone(),
        damping: pad.damping.clone(),
        limits: lim,
        home_psi: 0.0,
        rolling: Vec::new(),
    });
    Ok(())
}

/// The finger's tendons `finger/tendon`: routes from an attachment on a phalanx to the
/// palm (palm points given in the finger frame), stiffness and tension bounds.
fn finger_tendons(scope: &FingerScope, finger: &mut Finger, parts: &mut Parts) -> Result<(), ProblemError> {
    for ts in &scope.ty.tendons {
        let tidx = parts.tendons.len();
        let name = format!("{}/{}", scope.spec.name, ts.name);
        let field = format!("tendons[{tidx}] ({name})");
        let route = route(scope, &field, ts)?;
        positive(&format!("{field}.stiffness"), ts.stiffness)?;
        finite(&format!("{field}.t_min"), ts.t_min)?;
        finite(&format!("{field}.t_max"), ts.t_max)?;
        if ts.t_min < 0.0 {
            return Err(inv(format!("{field}.t_min"), format!("must be >= 0, found {}", fmt_num(ts.t_min, None))));
        }
        if ts.t_max <= ts.t_min {
            return Err(inv(
                format!("{field}.t_max"),
                format!("must exceed t_min = {}, found {}", fmt_num(ts.t_min, None), fmt_num(ts.t_max, None)),
            ));
        }
        for (i, w) in ts.weights.iter().enumerate() {
            positive(&format!("{field}.weights[{i}]"), *w)?;
        }
        finger.tendons.push(tidx);
        let bounds = TendonBounds { t_min: ts.t_min, t_max: ts.t_max, weights: ts.weights };
        parts.tendons.push(Tendon::new(name, route, ts.stiffness, bounds, Some(tidx)));
    }
    Ok(())
}

/// A tendon's route: two points or more, the first on a phalanx, the last on the palm.
fn route(scope: &FingerScope, field: &str, ts: &TendonSpec) -> Result<Vec<RoutePoint>, ProblemError> {
    if ts.route.len() < 2 {
        return Err(inv(format!("{field}.route"), "needs at least two points"));
    }
    let mut route = Vec::new();
    for (a, rp) in ts.route.iter().enumerate() {
        let b = scope.resolve(&rp.body).ok_or_else(|| {
            let known = scope.names.iter().map(|n| format!("{}/{n}", scope.spec.name)).collect::<Vec<_>>().join(", ");
            inv(
                format!("{field}.route[{a}].body"),
                format!("unknown body \"{}/{}\" (known: palm, {known})", scope.spec.name, rp.body),
            )
        })?;
        let p = vec3(&format!("{field}.route[{a}].point"), &rp.point)?;
        let p = if b == 0 { (scope.g_PF * Point3::from(p)).coords } else { p };
        route.push(RoutePoint::new(b, p));
    }
    if route[0].body == 0 {
        return Err(inv(format!("{field}.route[0].body"), "the first point must be an attachment on a phalanx"));
    }
    if route.last().map(|p| p.body) != Some(0) {
        return Err(inv(
            format!("{field}.route[{}].body", route.len() - 1),
            "the last point must be on the palm (where the motor pulls)",
        ));
    }
    Ok(route)
}

/// The object as the last body (index `object`) and its start pose; the pads' object
/// surfaces get its radius.
fn object_body(o: &ObjectSpec, object: usize, parts: &mut Parts) -> Result<(Vec3, UnitQuaternion<f64>), ProblemError> {
    let oidx = parts.bodies.len();
    let ofield = format!("bodies[{oidx}] ({})", o.name);
    positive("object.mass", o.mass).map_err(|e| rename(e, "object.mass", &format!("{ofield}.mass")))?;
    positive("object.radius", o.radius)?;
    let inertia = match &o.inertia {
        Some(m) => inertia_matrix("object.inertia", m)?,
        None => Mat3::identity() * (0.4 * o.mass * o.radius * o.radius),
    };
    let rb = rigid("object", o.mass, inertia)?;
    parts.bodies.push(HandBody { name: o.name.clone(), rigid: rb });
    let centre = vec3("object.centre", &o.centre)?;
    let rpy = vec3("object.rpy_deg", &o.rpy_deg)? * DEG;
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z));
    for conn in parts.connections.iter_mut().filter(|c| c.other == object) {
        conn.surface_other =
            Placed::new(Pose::identity(), AnySurface::Sphere(Sphere { radius: o.radius, side: Side::Convex }));
    }
    Ok((centre, rot))
}

/// No two bodies share a name.
fn unique_body_names(bodies: &[HandBody]) -> Result<(), ProblemError> {
    for (i, b) in bodies.iter().enumerate() {
        if bodies[..i].iter().any(|a| a.name == b.name) {
            return Err(inv(format!("bodies[{i}] ({}).name", b.name), "duplicate body name"));
        }
    }
    Ok(())
}

/// How far two bodies may overlap at the start pose (m): the contact model's tolerance, far
/// above the penalty springs' compression (a 10 N normal force on a 1e5 N/m spring is 0.1 mm).
pub const INTERPENETRATION_TOLERANCE: f64 = 1e-4;

/// At the nominal grasp no two fingerpads overlap (a finger placed where another is, or
/// fingers crossing at the start, would otherwise run without a word): the error names the
/// two pads and by how much they interpenetrate. The declared contacts themselves touch by
/// construction ([`super::Hand::nominal_grasp`] closes every finger until its pad touches).
fn no_interpenetration(hand: &Hand) -> Result<(), ProblemError> {
    let poses = hand.nominal.poses_with_ground();
    let pads: Vec<(String, Vec3, f64)> = hand
        .fingers
        .iter()
        .filter_map(|f| {
            let conn = &hand.connections[*f.connections.last()?];
            let AnySurface::Sphere(sphere) = &conn.surface_body.surface else { return None };
            let centre = (poses[conn.body] * conn.surface_body.pose).translation.vector;
            Some((hand.bodies[conn.body - 1].name.clone(), centre, sphere.radius))
        })
        .collect();
    for (i, (a, ca, ra)) in pads.iter().enumerate() {
        for (b, cb, rb) in &pads[..i] {
            let depth = ra + rb - (ca - cb).norm();
            if depth > INTERPENETRATION_TOLERANCE {
                return Err(inv(
                    "fingers",
                    format!(
                        "the pads of {b} and {a} interpenetrate by {} mm at the start pose",
                        fmt_num(1e3 * depth, None)
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn rename(e: ProblemError, from: &str, to: &str) -> ProblemError {
    match e {
        ProblemError::Invalid { field, reason } if field == from => ProblemError::Invalid { field: to.into(), reason },
        ProblemError::NonFinite { field, value } if field == from => {
            ProblemError::NonFinite { field: to.into(), value }
        }
        other => other,
    }
}
