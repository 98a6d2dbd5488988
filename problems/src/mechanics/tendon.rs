//! Tendons (paper section II.B, eqs. 2-7, appendix eqs. 37-38).
//!
//! # Conventions
//!
//! A tendon is a route: an ordered list of [`RoutePoint`]s, each fixed to a body (`body >= 1`,
//! `point` in `B_body` coordinates) or to the ground (`body = 0`, `point` in palm coordinates
//! P). The first point is an attachment on a body; interior points are sheaths (or idle
//! pulleys, frictionless: the tension `t` is uniform along the tendon); the last point is an
//! attachment on a body or, on the ground, a motor (`motor = Some(m)`) or a fixed anchor.
//!
//! Under tension `t` the tendon pulls each of its points towards its neighbours on the route.
//! The wrench on body i per unit tension, in palm coordinates, is
//!
//! ```text
//! T_ij^P = sum over route points a on body i of (u_a, p_a x u_a),
//! u_a = sum over the neighbours b of a of (p_b - p_a) / ||p_b - p_a||,
//! ```
//!
//! and `T_ij^{B_i} = Ad_{g_{B_i P}}^{-T} T_ij^P` (eq. 2). This is `-d(length)/d(dx_i)`: the
//! derivative of the tendon length under a body-twist displacement `dx_i` of body i, so
//! power balance holds exactly (`t dL = -t T^T dx`).
//!
//! **Erratum of eq. (38).** For a sheath between neighbours h and k the paper normalises
//! `p_h + p_k - 2 p_i` by its own norm. That is the (normalised) sum of the two unit pull
//! directions only when both segments have the same length; in general the force on the
//! sheath is `t (u_ih + u_ik)` with `u` the *unit* vectors towards the neighbours, whose
//! modulus is not 1 (it is `2 cos(half the wrap angle)`). We implement the physically right
//! sum of unit vectors; eq. (37) (an attachment, one neighbour) is the special case with one
//! term. The moment part `p_i x (sum)` is as in (37)-(38). Consecutive route points on the
//! same body contribute opposite forces along their common segment and so cancel, as they
//! must.

use crate::error::ProblemError;
use crate::mechanics::geometry::{wrench_transform, Pose, Vec3, Vec6};
use crate::problem::TendonLimits;

/// One point of a tendon route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoutePoint {
    /// The body it is fixed to (0 = ground).
    pub body: usize,
    /// Coordinates in `B_body` (in P for the ground), metres.
    pub point: Vec3,
}

impl RoutePoint {
    /// A point fixed to body `body` at `point` (body coordinates; palm coordinates for 0).
    pub fn new(body: usize, point: Vec3) -> Self {
        Self { body, point }
    }

    /// Its position in palm coordinates for the poses `poses` (`poses[0]` = ground).
    pub fn world(&self, poses: &[Pose]) -> Vec3 {
        world_point(self, poses)
    }
}

/// Tension bounds and weights of one tendon (Table II).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TendonBounds {
    /// Minimum tension t_min (N).
    pub t_min: f64,
    /// Maximum tension t_max (N).
    pub t_max: f64,
    /// Weights of [max tension, min tension] in eq. (30).
    pub weights: [f64; 2],
}

/// One tendon: route, stiffness, bounds and motor.
#[derive(Debug, Clone, PartialEq)]
pub struct Tendon {
    /// Name, e.g. `finger/t1`.
    pub name: String,
    /// The route (at least two points), see the module docs.
    pub route: Vec<RoutePoint>,
    /// Stiffness k_j > 0 (N/m) of eq. (7).
    pub stiffness: f64,
    /// Bounds of Table II.
    pub bounds: TendonBounds,
    /// The motor pulling the last (ground) point, if any: row `m` of Gamma (eq. 5).
    pub motor: Option<usize>,
}

impl Tendon {
    /// A tendon (validated by [`crate::mechanics::mechanism::Mechanism::new`]).
    pub fn new(
        name: impl Into<String>,
        route: Vec<RoutePoint>,
        stiffness: f64,
        bounds: TendonBounds,
        motor: Option<usize>,
    ) -> Self {
        Self { name: name.into(), route, stiffness, bounds, motor }
    }

    /// The route points in palm coordinates.
    pub fn world_points(&self, poses: &[Pose]) -> Vec<Vec3> {
        self.route.iter().map(|p| world_point(p, poses)).collect()
    }

    /// The length of the route (sum of the segment lengths).
    pub fn length(&self, poses: &[Pose]) -> f64 {
        let p = self.world_points(poses);
        p.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// `T_ij^P` (6-vector, palm coordinates, moment about the origin of P): the wrench of a
    /// unit tension on body `body`; zero when the route does not touch it. See the module
    /// docs for the erratum of eq. (38).
    pub fn wrench_palm(&self, body: usize, poses: &[Pose]) -> Vec6 {
        let p = self.world_points(poses);
        let mut w = Vec6::zeros();
        for (a, rp) in self.route.iter().enumerate() {
            if rp.body != body {
                continue;
            }
            let mut u = Vec3::zeros();
            if a > 0 {
                u += (p[a - 1] - p[a]).normalize();
            }
            if a + 1 < p.len() {
                u += (p[a + 1] - p[a]).normalize();
            }
            let m = p[a].cross(&u);
            w += Vec6::new(u.x, u.y, u.z, m.x, m.y, m.z);
        }
        w
    }

    /// `T_ij^{B_i} = Ad_{g_{B_i P}}^{-T} T_ij^P` (eq. 2): the same wrench in `B_body`
    /// coordinates (moment about the barycenter).
    pub fn wrench_body(&self, body: usize, poses: &[Pose]) -> Vec6 {
        wrench_transform(&poses[body].inverse()) * self.wrench_palm(body, poses)
    }

    /// The net force per unit tension the tendon exerts on the bodies together (palm
    /// coordinates): the sum of the unit vectors of its body-to-ground segments, pointing to
    /// the ground point (segments between two body points cancel in the sum).
    pub fn net_force_on_bodies(&self, poses: &[Pose]) -> Vec3 {
        let p = self.world_points(poses);
        let mut f = Vec3::zeros();
        for a in 0..p.len().saturating_sub(1) {
            let (ba, bb) = (self.route[a].body, self.route[a + 1].body);
            if ba != 0 && bb == 0 {
                f += (p[a + 1] - p[a]).normalize();
            } else if ba == 0 && bb != 0 {
                f += (p[a] - p[a + 1]).normalize();
            }
        }
        f
    }

    /// The tendon's row of Table II for fbar, with its tension at `index`.
    pub fn tendon_limits(&self, index: usize) -> TendonLimits {
        TendonLimits {
            name: self.name.clone(),
            index,
            t_min: self.bounds.t_min,
            t_max: self.bounds.t_max,
            weights: self.bounds.weights,
        }
    }

    /// Check the route (>= 2 points, first on a body, bodies in range, finite points, no two
    /// consecutive points closer than 1e-9 m at `poses`), the stiffness, the bounds and the
    /// motor (only on a route that ends on the ground). `index` is used in field paths.
    pub fn validate(&self, index: usize, poses: &[Pose]) -> Result<(), ProblemError> {
        let f = |name: &str| format!("tendons[{index}].{name}");
        let n = poses.len().saturating_sub(1);
        if self.route.len() < 2 {
            return Err(ProblemError::invalid(f("route"), "needs at least two points"));
        }
        if self.route[0].body == 0 {
            return Err(ProblemError::invalid(f("route[0].body"), "the first point must be an attachment on a body"));
        }
        for (a, rp) in self.route.iter().enumerate() {
            if rp.body > n {
                return Err(ProblemError::invalid(
                    format!("tendons[{index}].route[{a}].body"),
                    format!("must be 0 (ground) or a body in 1..={n}, found {}", rp.body),
                ));
            }
            for v in rp.point.iter() {
                if !v.is_finite() {
                    return Err(ProblemError::NonFinite {
                        field: format!("tendons[{index}].route[{a}].point"),
                        value: *v,
                    });
                }
            }
        }
        let p = self.world_points(poses);
        for a in 1..p.len() {
            let d = (p[a] - p[a - 1]).norm();
            if d.is_nan() || d <= 1e-9 {
                return Err(ProblemError::invalid(
                    format!("tendons[{index}].route[{a}]"),
                    format!("coincides with the previous route point (distance {d:e} m)"),
                ));
            }
        }
        if !self.stiffness.is_finite() {
            return Err(ProblemError::NonFinite { field: f("stiffness"), value: self.stiffness });
        }
        if self.stiffness <= 0.0 {
            return Err(ProblemError::invalid(f("stiffness"), format!("must be > 0, found {}", self.stiffness)));
        }
        let b = &self.bounds;
        for (name, v) in [("t_min", b.t_min), ("t_max", b.t_max)] {
            if !v.is_finite() {
                return Err(ProblemError::NonFinite { field: f(&format!("bounds.{name}")), value: v });
            }
        }
        if b.t_min > b.t_max {
            return Err(ProblemError::invalid(
                f("bounds.t_min"),
                format!("t_min = {} exceeds t_max = {}", b.t_min, b.t_max),
            ));
        }
        for (j, w) in b.weights.iter().enumerate() {
            if !w.is_finite() || *w <= 0.0 {
                return Err(ProblemError::invalid(
                    format!("tendons[{index}].bounds.weights[{j}]"),
                    format!("must be finite and > 0, found {w}"),
                ));
            }
        }
        if self.motor.is_some() && self.route.last().map(|p| p.body) != Some(0) {
            return Err(ProblemError::invalid(f("motor"), "a motor pulls a route that ends on the ground"));
        }
        Ok(())
    }
}

fn world_point(p: &RoutePoint, poses: &[Pose]) -> Vec3 {
    (poses[p.body] * nalgebra::Point3::from(p.point)).coords
}
