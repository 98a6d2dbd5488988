//! Parametrised surfaces with their normalized Gauss frames and Montana's forms.
//!
//! (Why one file of about 650 lines: the trait, its jet-to-forms machinery and the five
//! surfaces it is checked on (sphere, cylinder, hyperboloid, quadric patch, plane) read as
//! one unit against Montana's paper; each surface is a short impl of the same trait.)
//!
//! A regular surface patch `c(alpha) : U in R^2 -> R^3` is given in the frame of the body
//! that carries it (Montana 1988, the paper's ref. \[17\], used in section II.D). At a point
//! `alpha = (u, v)` the **normalized Gauss frame** `{C}` has its origin at `c(alpha)` and axes
//!
//! * `x = c_u / |c_u|`,
//! * `z` = the unit **outward** normal (pointing out of the body's material),
//! * `y = z x x`.
//!
//! Every surface of this module is parametrised with `c_u x c_v` pointing along the outward
//! normal, so that for an orthogonal patch (`c_u . c_v = 0`) `x` and `y` are the two
//! coordinate directions and the metric is positive diagonal. Concave variants reverse one
//! coordinate (documented per surface) to keep this orientation.
//!
//! Montana's forms at `alpha`, all with respect to `{C}`:
//!
//! * **metric** `M` (2x2): `[x y]^T [c_u c_v]`, i.e. `M alpha_dot` are the components in
//!   `(x, y)` of the velocity of the point `c(alpha(t))`. For an orthogonal patch
//!   `M = diag(|c_u|, |c_v|)` (Montana's definition); for a non-orthogonal patch it is upper
//!   triangular `[[|c_u|, x.c_v], [0, y.c_v]]`. All formulas below and in
//!   [`crate::mechanics::rolling`] use `M` only through `M alpha_dot` and `M^{-1}`, so they are correct
//!   for both cases (this is the exact generalisation of Montana's equations to
//!   non-orthogonal coordinates, not an approximation).
//! * **curvature form** `K` (2x2): `K M alpha_dot = [x y]^T z_dot`, the rate of the unit
//!   normal expressed in the frame. In closed form `K = -M^{-T} II M^{-1}` with the second
//!   fundamental form `II = [[z.c_uu, z.c_uv], [z.c_uv, z.c_vv]]`, hence symmetric; it is
//!   positive definite on a convex surface (sphere of radius R: `K = I / R`), its determinant
//!   is the Gaussian curvature and half its trace the mean curvature.
//! * **torsion form** `T` (1x2): `T M alpha_dot = y . x_dot`, the rate at which the frame
//!   turns about its normal; `T = [y.c_uu, y.c_uv] M^{-1} / |c_u|`.
//!
//! The trait [`Surface`] asks an implementation only for the 2-jet of `c` (the point and its
//! first and second partial derivatives, [`SurfaceJet`]); the frame and the forms are computed
//! from it by [`Surface::geometry`]. Implementations: [`Sphere`], [`Cylinder`] (1-DoF
//! rolling joints), [`Hyperboloid`] (one sheet, circular: the 2-DoF metacarpal saddle joint,
//! orthogonal coordinates along its lines of curvature), [`QuadricPatch`] (a Monge patch
//! `z = -(kx x^2 + ky y^2)/2`: saddle, cap or bowl, non-orthogonal coordinates), [`Plane`];
//! [`Placed`] puts any surface at a pose in its body frame, [`AnySurface`] is a serialisable
//! closed sum of the concrete surfaces.

#![allow(non_snake_case)]

use std::sync::Arc;

use nalgebra::{Matrix2, RowVector2, Vector2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::mechanics::geometry::{Mat3, Pose, Vec3};

/// A 2-vector (surface coordinates `alpha = (u, v)` and tangent components).
pub type Vec2 = Vector2<f64>;
/// A 2x2 matrix (Montana's `M`, `K`, `R_psi`).
pub type Mat2 = Matrix2<f64>;
/// A 1x2 row (Montana's torsion form `T`).
pub type Row2 = RowVector2<f64>;

/// What can go wrong with a surface.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SurfaceError {
    /// A shape parameter is out of range (radius not positive, non-finite...).
    #[error("surface {surface}: parameter `{name}` = {value}: {reason}")]
    Parameter {
        /// The surface type.
        surface: &'static str,
        /// The parameter name.
        name: &'static str,
        /// The value found.
        value: f64,
        /// Why it is wrong.
        reason: &'static str,
    },
    /// The coordinates are not finite numbers.
    #[error("surface {surface}: coordinates ({u}, {v}) are not finite")]
    NonFinite {
        /// The surface type.
        surface: &'static str,
        /// First coordinate.
        u: f64,
        /// Second coordinate.
        v: f64,
    },
    /// The patch is not regular at these coordinates (`c_u x c_v` vanishes, e.g. a pole of
    /// the sphere) or outside the documented domain.
    #[error("surface {surface}: not a regular point at ({u}, {v}): {reason}")]
    Singular {
        /// The surface type.
        surface: &'static str,
        /// First coordinate.
        u: f64,
        /// Second coordinate.
        v: f64,
        /// Why.
        reason: &'static str,
    },
}

/// The point `c(alpha)` and its partial derivatives up to second order, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceJet {
    /// `c(alpha)`.
    pub c: Vec3,
    /// `dc/du`.
    pub c_u: Vec3,
    /// `dc/dv`.
    pub c_v: Vec3,
    /// `d2c/du2`.
    pub c_uu: Vec3,
    /// `d2c/dudv`.
    pub c_uv: Vec3,
    /// `d2c/dv2`.
    pub c_vv: Vec3,
}

/// The normalized Gauss frame and Montana's forms at one point of a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceGeometry {
    /// The coordinates `alpha` this was evaluated at.
    pub alpha: Vec2,
    /// The contact point `c(alpha)` in the body frame.
    pub point: Vec3,
    /// The frame axes as columns `[x y z]` (a rotation matrix) in the body frame;
    /// `z` is the outward normal.
    pub frame: Mat3,
    /// Metric form `M` (upper triangular; diagonal for orthogonal coordinates).
    pub M: Mat2,
    /// Curvature form `K` (symmetric), in the frame.
    pub K: Mat2,
    /// Torsion form `T`, in the frame.
    pub T: Row2,
}

impl SurfaceGeometry {
    /// The Gauss frame as a pose `g_{B C}` in the body frame (origin at the contact point).
    pub fn pose(&self) -> Pose {
        crate::mechanics::geometry::pose(&self.frame, &self.point)
    }

    /// Axis `x` (unit tangent along `c_u`).
    pub fn x(&self) -> Vec3 {
        self.frame.column(0).into_owned()
    }

    /// Axis `y = z x x`.
    pub fn y(&self) -> Vec3 {
        self.frame.column(1).into_owned()
    }

    /// Axis `z`, the outward unit normal.
    pub fn z(&self) -> Vec3 {
        self.frame.column(2).into_owned()
    }

    /// Gaussian curvature `det K`.
    pub fn gaussian_curvature(&self) -> f64 {
        self.K.determinant()
    }

    /// Mean curvature `tr K / 2` (positive on a convex surface).
    pub fn mean_curvature(&self) -> f64 {
        0.5 * self.K.trace()
    }
}

/// Which side of the surface the body's material lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The body lies inside (the solid ball, the solid rod, the waisted spool): the outward
    /// normal points away from the centre / axis.
    #[default]
    Convex,
    /// The body lies outside (a spherical socket, a bore): the outward normal points towards
    /// the centre / axis and the curvature form changes sign.
    Concave,
}

impl Side {
    /// `+1` for convex, `-1` for concave.
    pub fn sign(self) -> f64 {
        match self {
            Side::Convex => 1.0,
            Side::Concave => -1.0,
        }
    }
}

/// Relative tolerance under which `|c_u x c_v|` counts as zero (a singular point).
pub const REGULARITY_TOLERANCE: f64 = 1e-12;

/// The normalized Gauss frame and Montana's forms `M`, `K`, `T` from a 2-jet (see the
/// module documentation for the formulas). `name` labels errors.
pub fn geometry_from_jet(name: &'static str, alpha: &Vec2, jet: &SurfaceJet) -> Result<SurfaceGeometry, SurfaceError> {
    let (u, v) = (alpha[0], alpha[1]);
    let finite =
        [jet.c, jet.c_u, jet.c_v, jet.c_uu, jet.c_uv, jet.c_vv].iter().all(|w| w.iter().all(|e| e.is_finite()));
    if !finite {
        return Err(SurfaceError::Singular { surface: name, u, v, reason: "the parametrisation is not finite here" });
    }
    let nu = jet.c_u.norm();
    let nv = jet.c_v.norm();
    let n = jet.c_u.cross(&jet.c_v);
    let nn = n.norm();
    if nu == 0.0 || nv == 0.0 || nn <= REGULARITY_TOLERANCE * nu * nv {
        return Err(SurfaceError::Singular { surface: name, u, v, reason: "c_u x c_v vanishes" });
    }
    let z = n / nn;
    let x = jet.c_u / nu;
    let y = z.cross(&x);
    let M = Mat2::new(nu, x.dot(&jet.c_v), 0.0, y.dot(&jet.c_v));
    // M is upper triangular with a positive diagonal (y . c_v = |c_u x c_v| / |c_u| > 0)
    let Minv = Mat2::new(1.0 / M[(0, 0)], -M[(0, 1)] / (M[(0, 0)] * M[(1, 1)]), 0.0, 1.0 / M[(1, 1)]);
    let II = Mat2::new(z.dot(&jet.c_uu), z.dot(&jet.c_uv), z.dot(&jet.c_uv), z.dot(&jet.c_vv));
    let mut K = -(Minv.transpose() * II * Minv);
    // exact symmetry (the product is symmetric up to rounding)
    let off = 0.5 * (K[(0, 1)] + K[(1, 0)]);
    K[(0, 1)] = off;
    K[(1, 0)] = off;
    let T = Row2::new(y.dot(&jet.c_uu), y.dot(&jet.c_uv)) * Minv / nu;
    Ok(SurfaceGeometry { alpha: *alpha, point: jet.c, frame: Mat3::from_columns(&[x, y, z]), M, K, T })
}

/// A regular surface patch in its body's frame (Montana's `c : U -> R^3`).
///
/// Implementations supply the 2-jet of `c`, oriented so that `c_u x c_v` is the outward
/// normal; [`Surface::geometry`] derives the Gauss frame and the forms.
pub trait Surface: std::fmt::Debug + Send + Sync {
    /// A short name of the surface type (for errors).
    fn name(&self) -> &'static str;

    /// Check the shape parameters (called by [`Surface::geometry`]).
    fn validate(&self) -> Result<(), SurfaceError> {
        Ok(())
    }

    /// `c(alpha)` and its first and second partial derivatives, in the body frame.
    fn jet(&self, alpha: &Vec2) -> SurfaceJet;

    /// Whether `alpha` is inside the documented coordinate domain (default: everywhere).
    fn in_domain(&self, _alpha: &Vec2) -> bool {
        true
    }

    /// The point `c(alpha)` in the body frame.
    fn point(&self, alpha: &Vec2) -> Vec3 {
        self.jet(alpha).c
    }

    /// The Gauss frame and the forms `M`, `K`, `T` at `alpha`; an error if the parameters
    /// are invalid, `alpha` is not finite or outside the domain, or the point is singular.
    fn geometry(&self, alpha: &Vec2) -> Result<SurfaceGeometry, SurfaceError> {
        self.validate()?;
        if !(alpha[0].is_finite() && alpha[1].is_finite()) {
            return Err(SurfaceError::NonFinite { surface: self.name(), u: alpha[0], v: alpha[1] });
        }
        if !self.in_domain(alpha) {
            return Err(SurfaceError::Singular {
                surface: self.name(),
                u: alpha[0],
                v: alpha[1],
                reason: "outside the coordinate domain",
            });
        }
        geometry_from_jet(self.name(), alpha, &self.jet(alpha))
    }
}

impl<S: Surface + ?Sized> Surface for Box<S> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        (**self).validate()
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        (**self).jet(alpha)
    }
    fn in_domain(&self, alpha: &Vec2) -> bool {
        (**self).in_domain(alpha)
    }
}

impl<S: Surface + ?Sized> Surface for Arc<S> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        (**self).validate()
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        (**self).jet(alpha)
    }
    fn in_domain(&self, alpha: &Vec2) -> bool {
        (**self).in_domain(alpha)
    }
}

/// `surface` if it passes [`Surface::validate`] (the constructors' common tail).
fn validated<S: Surface>(surface: S) -> Result<S, SurfaceError> {
    surface.validate()?;
    Ok(surface)
}

fn positive(surface: &'static str, name: &'static str, value: f64) -> Result<(), SurfaceError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SurfaceError::Parameter { surface, name, value, reason: "must be a positive finite number" })
    }
}

/// A sphere of radius `radius` centred at the origin of its frame.
///
/// `c(u, v) = R (cos v cos u, cos v sin u, s sin v)` with `s = +1` (convex, a ball) or
/// `s = -1` (concave, a socket; `v` is then the latitude towards `-z`), longitude `u`,
/// latitude `v` in `(-pi/2, pi/2)` (the poles are singular). Orthogonal coordinates:
/// `M = diag(R cos v, R)`, `K = s I / R`, `T = (tan v / R, 0)` (the parallels turn about
/// the normal; computed from the jet like every other surface, not hard-coded).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sphere {
    /// Radius `R > 0`.
    pub radius: f64,
    /// Convex (ball) or concave (socket).
    #[serde(default)]
    pub side: Side,
}

impl Sphere {
    /// A sphere; an error unless `radius` is positive and finite.
    pub fn new(radius: f64, side: Side) -> Result<Self, SurfaceError> {
        validated(Self { radius, side })
    }
}

impl Surface for Sphere {
    fn name(&self) -> &'static str {
        "sphere"
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        positive("sphere", "radius", self.radius)
    }
    fn in_domain(&self, alpha: &Vec2) -> bool {
        alpha[1].abs() < std::f64::consts::FRAC_PI_2
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        let r = self.radius;
        let s = self.side.sign();
        let (su, cu) = alpha[0].sin_cos();
        let (sv, cv) = alpha[1].sin_cos();
        SurfaceJet {
            c: r * Vec3::new(cv * cu, cv * su, s * sv),
            c_u: r * Vec3::new(-cv * su, cv * cu, 0.0),
            c_v: r * Vec3::new(-sv * cu, -sv * su, s * cv),
            c_uu: r * Vec3::new(-cv * cu, -cv * su, 0.0),
            c_uv: r * Vec3::new(sv * su, -sv * cu, 0.0),
            c_vv: r * Vec3::new(-cv * cu, -cv * su, -s * sv),
        }
    }
}

/// A circular cylinder of radius `radius` about the `z` axis of its frame (place it with
/// [`Placed`] to put the axis along another body axis).
///
/// `c(u, v) = (R cos u, R sin u, s v)`, `s = +1` convex (a rod), `s = -1` concave (a bore);
/// `u` is the angle about the axis, `v` the axial coordinate (along `s z`). Orthogonal:
/// `M = diag(R, 1)`, `K = diag(s / R, 0)`, `T = 0`; `x` is circumferential, `y` axial.
/// Two cylinders with parallel axes are in line contact: their relative curvature is
/// singular along the axis (see [`crate::mechanics::rolling`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// Radius `R > 0`.
    pub radius: f64,
    /// Convex (rod) or concave (bore).
    #[serde(default)]
    pub side: Side,
}

impl Cylinder {
    /// A cylinder; an error unless `radius` is positive and finite.
    pub fn new(radius: f64, side: Side) -> Result<Self, SurfaceError> {
        validated(Self { radius, side })
    }
}

impl Surface for Cylinder {
    fn name(&self) -> &'static str {
        "cylinder"
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        positive("cylinder", "radius", self.radius)
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        let r = self.radius;
        let s = self.side.sign();
        let (su, cu) = alpha[0].sin_cos();
        SurfaceJet {
            c: Vec3::new(r * cu, r * su, s * alpha[1]),
            c_u: Vec3::new(-r * su, r * cu, 0.0),
            c_v: Vec3::new(0.0, 0.0, s),
            c_uu: Vec3::new(-r * cu, -r * su, 0.0),
            c_uv: Vec3::zeros(),
            c_vv: Vec3::zeros(),
        }
    }
}

/// A circular hyperboloid of one sheet `(x^2 + y^2)/a^2 - z^2/b^2 = 1` about the `z` axis:
/// the saddle surface of the paper's 2-DoF metacarpal ("hyperboloidic") joint.
///
/// `c(u, v) = (a cosh v cos u, a cosh v sin u, s b sinh v)`, `s = +1` convex (the body is
/// the solid inside the waist: outward normal away from the axis), `s = -1` concave (the
/// body is outside, its complement). `u` is the angle about the axis, `v` the hyperbolic
/// axial coordinate. Being a surface of revolution, the coordinates follow the lines of
/// curvature: orthogonal, `M = diag(a cosh v, sqrt(a^2 sinh^2 v + b^2 cosh^2 v))`, `K`
/// diagonal with principal curvatures of opposite signs (Gaussian curvature
/// `-1 / (a^4 b^2 (rho^2/a^4 + z^2/b^4)^2)` with `rho^2 = x^2 + y^2`); at the waist `v = 0`,
/// `K = s diag(1/a, -a/b^2)`. A saddle joint mates two convex hyperboloids with crossed
/// axes (`psi = pi/2`): the relative curvature `K_k + R_psi K_i R_psi` at the waists is
/// `diag(1/a_k - a_i/b_i^2, 1/a_i - a_k/b_k^2)`, positive definite when `b^2 > a_i a_k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hyperboloid {
    /// Waist radius `a > 0`.
    pub a: f64,
    /// Axial scale `b > 0` (asymptotic cone slope `a / b`).
    pub b: f64,
    /// Convex (solid inside the waist) or concave (its complement).
    #[serde(default)]
    pub side: Side,
}

impl Hyperboloid {
    /// A hyperboloid of one sheet; an error unless `a` and `b` are positive and finite.
    pub fn new(a: f64, b: f64, side: Side) -> Result<Self, SurfaceError> {
        validated(Self { a, b, side })
    }
}

impl Surface for Hyperboloid {
    fn name(&self) -> &'static str {
        "hyperboloid"
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        positive("hyperboloid", "a", self.a)?;
        positive("hyperboloid", "b", self.b)
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        let (a, b) = (self.a, self.b);
        let s = self.side.sign();
        let (su, cu) = alpha[0].sin_cos();
        let (sh, ch) = (alpha[1].sinh(), alpha[1].cosh());
        SurfaceJet {
            c: Vec3::new(a * ch * cu, a * ch * su, s * b * sh),
            c_u: Vec3::new(-a * ch * su, a * ch * cu, 0.0),
            c_v: Vec3::new(a * sh * cu, a * sh * su, s * b * ch),
            c_uu: Vec3::new(-a * ch * cu, -a * ch * su, 0.0),
            c_uv: Vec3::new(-a * sh * su, a * sh * cu, 0.0),
            c_vv: Vec3::new(a * ch * cu, a * ch * su, s * b * sh),
        }
    }
}

/// A quadric Monge patch `z = -(kx x^2 + ky y^2) / 2` over the `(x, y)` plane, outward normal
/// towards `+z` (the body lies below).
///
/// `c(u, v) = (u, v, -(kx u^2 + ky v^2)/2)`. At the apex `K = diag(kx, ky)`: `kx, ky > 0` a
/// convex cap, both negative a bowl, opposite signs a **saddle**. A saddle `(kx, ky)` mates a
/// complementary saddle `(kx', ky')` aligned with it (`psi = pi`, so `R_psi K R_psi = K` for
/// diagonal `K`) when the relative curvature `diag(kx + kx', ky + ky')` is positive definite,
/// e.g. `(2, -1)` on `(-1, 3)`. These coordinates are **not orthogonal** away from the axes
/// (`c_u . c_v = kx ky u v`): `M` is then upper triangular and the general formulas of the
/// module documentation apply. Gaussian curvature `kx ky / (1 + kx^2 u^2 + ky^2 v^2)^2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuadricPatch {
    /// Curvature along `x` at the apex (1/length, any sign).
    pub kx: f64,
    /// Curvature along `y` at the apex (1/length, any sign).
    pub ky: f64,
}

impl QuadricPatch {
    /// A quadric patch; an error unless both curvatures are finite.
    pub fn new(kx: f64, ky: f64) -> Result<Self, SurfaceError> {
        validated(Self { kx, ky })
    }
}

impl Surface for QuadricPatch {
    fn name(&self) -> &'static str {
        "quadric"
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        for (name, value) in [("kx", self.kx), ("ky", self.ky)] {
            if !value.is_finite() {
                return Err(SurfaceError::Parameter { surface: "quadric", name, value, reason: "must be finite" });
            }
        }
        Ok(())
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        let (u, v) = (alpha[0], alpha[1]);
        SurfaceJet {
            c: Vec3::new(u, v, -0.5 * (self.kx * u * u + self.ky * v * v)),
            c_u: Vec3::new(1.0, 0.0, -self.kx * u),
            c_v: Vec3::new(0.0, 1.0, -self.ky * v),
            c_uu: Vec3::new(0.0, 0.0, -self.kx),
            c_uv: Vec3::zeros(),
            c_vv: Vec3::new(0.0, 0.0, -self.ky),
        }
    }
}

/// The plane `z = 0` of its frame, outward normal `+z`: `c(u, v) = (u, v, 0)`, `M = I`,
/// `K = 0`, `T = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Plane;

impl Surface for Plane {
    fn name(&self) -> &'static str {
        "plane"
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        SurfaceJet {
            c: Vec3::new(alpha[0], alpha[1], 0.0),
            c_u: Vec3::x(),
            c_v: Vec3::y(),
            c_uu: Vec3::zeros(),
            c_uv: Vec3::zeros(),
            c_vv: Vec3::zeros(),
        }
    }
}

/// A surface placed at the pose `pose = g_{B S}` (its own frame `{S}` in the body frame
/// `{B}`): `c_B(alpha) = g_{B S} c_S(alpha)`. The forms are unchanged, the frame rotates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Placed<S> {
    /// `g_{B S}`.
    pub pose: Pose,
    /// The surface in its own frame.
    pub surface: S,
}

impl<S: Surface> Placed<S> {
    /// Place `surface` at `pose` in the body frame.
    pub fn new(pose: Pose, surface: S) -> Self {
        Self { pose, surface }
    }
}

impl<S: Surface> Surface for Placed<S> {
    fn name(&self) -> &'static str {
        self.surface.name()
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        self.surface.validate()
    }
    fn in_domain(&self, alpha: &Vec2) -> bool {
        self.surface.in_domain(alpha)
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        let j = self.surface.jet(alpha);
        let r = self.pose.rotation;
        SurfaceJet {
            c: self.pose.transform_point(&j.c.into()).coords,
            c_u: r * j.c_u,
            c_v: r * j.c_v,
            c_uu: r * j.c_uu,
            c_uv: r * j.c_uv,
            c_vv: r * j.c_vv,
        }
    }
}

/// Any of the concrete surfaces of this module, serialisable with a `"type"` tag
/// (`"sphere"`, `"cylinder"`, `"hyperboloid"`, `"quadric"`, `"plane"`), for hand files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum AnySurface {
    /// [`Sphere`].
    Sphere(Sphere),
    /// [`Cylinder`].
    Cylinder(Cylinder),
    /// [`Hyperboloid`].
    Hyperboloid(Hyperboloid),
    /// [`QuadricPatch`].
    Quadric(QuadricPatch),
    /// [`Plane`].
    Plane,
}

impl AnySurface {
    fn inner(&self) -> &dyn Surface {
        match self {
            AnySurface::Sphere(s) => s,
            AnySurface::Cylinder(s) => s,
            AnySurface::Hyperboloid(s) => s,
            AnySurface::Quadric(s) => s,
            AnySurface::Plane => &Plane,
        }
    }
}

impl Surface for AnySurface {
    fn name(&self) -> &'static str {
        self.inner().name()
    }
    fn validate(&self) -> Result<(), SurfaceError> {
        self.inner().validate()
    }
    fn in_domain(&self, alpha: &Vec2) -> bool {
        self.inner().in_domain(alpha)
    }
    fn jet(&self, alpha: &Vec2) -> SurfaceJet {
        self.inner().jet(alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_forms_closed_form() {
        let s = Sphere::new(2.0, Side::Convex).unwrap();
        let g = s.geometry(&Vec2::new(0.3, 0.4)).unwrap();
        assert!((g.K - Mat2::identity() / 2.0).norm() < 1e-14);
        assert!((g.M - Mat2::new(2.0 * 0.4f64.cos(), 0.0, 0.0, 2.0)).norm() < 1e-14);
        assert!((g.z() - g.point / 2.0).norm() < 1e-14);
        let c = Sphere::new(2.0, Side::Concave).unwrap();
        let g = c.geometry(&Vec2::new(0.3, 0.4)).unwrap();
        assert!((g.K + Mat2::identity() / 2.0).norm() < 1e-14);
        assert!((g.z() + g.point / 2.0).norm() < 1e-14);
        assert!(g.M[(1, 1)] > 0.0);
    }

    #[test]
    fn bad_parameters_and_singular_points_are_errors() {
        assert!(Sphere::new(-1.0, Side::Convex).is_err());
        assert!(Cylinder::new(f64::NAN, Side::Convex).is_err());
        assert!(Hyperboloid::new(1.0, 0.0, Side::Convex).is_err());
        assert!(QuadricPatch::new(f64::INFINITY, 0.0).is_err());
        let s = Sphere { radius: 1.0, side: Side::Convex };
        assert!(matches!(s.geometry(&Vec2::new(0.0, std::f64::consts::FRAC_PI_2)), Err(SurfaceError::Singular { .. })));
        assert!(matches!(s.geometry(&Vec2::new(f64::NAN, 0.0)), Err(SurfaceError::NonFinite { .. })));
        let bad = Sphere { radius: 0.0, side: Side::Convex };
        assert!(matches!(bad.geometry(&Vec2::zeros()), Err(SurfaceError::Parameter { .. })));
    }

    #[test]
    fn any_surface_roundtrips_through_json() {
        let s = AnySurface::Hyperboloid(Hyperboloid::new(1.0, 2.0, Side::Concave).unwrap());
        let text = serde_json::to_string(&s).unwrap();
        let back: AnySurface = serde_json::from_str(&text).unwrap();
        assert_eq!(s, back);
        let p: AnySurface = serde_json::from_str(r#"{"type":"plane"}"#).unwrap();
        assert_eq!(p, AnySurface::Plane);
    }
}
