//! `newton-tr`: trust-region Newton with the dogleg subproblem solver.

use nalgebra::DVector;

use handforce_problems::{InternalForceProblem, Outcome};

use super::linalg::quadratic_form;
use super::{decrement_small, impl_force_solver, NewtonReport, NewtonWorkspace};

/// Settings of [`NewtonTrustRegion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrustRegionSettings {
    /// Initial radius (units of y, newtons for an orthonormal E). Default 1.
    pub initial_radius: f64,
    /// Largest radius. Default 1e4.
    pub max_radius: f64,
    /// Accept a step when actual / predicted reduction exceeds eta. Default 1e-4.
    pub eta: f64,
    /// Stop when `lambda^2 / 2 <= tolerance * max(1, |V|)`. Default 1e-12.
    pub tolerance: f64,
    /// Iteration limit (accepted and rejected steps). Default 200.
    pub max_iterations: usize,
}

impl Default for TrustRegionSettings {
    fn default() -> Self {
        Self { initial_radius: 1.0, max_radius: 1e4, eta: 1e-4, tolerance: 1e-12, max_iterations: 200 }
    }
}

/// Trust-region Newton (Nocedal and Wright, alg. 4.1) with the dogleg step (section 4.1):
/// the model `m(p) = V + g^T p + p^T H p / 2` is minimised along the path from the Cauchy
/// point to the Newton point inside `||p|| <= Delta`. Since H is positive definite here
/// (V is strictly convex when E has full column rank), the dogleg is well defined.
#[derive(Debug, Clone, Default)]
pub struct NewtonTrustRegion {
    /// Settings.
    pub settings: TrustRegionSettings,
    workspace: Option<NewtonWorkspace>,
}

impl NewtonTrustRegion {
    /// Registry name.
    pub const NAME: &'static str = "newton-tr";

    /// A solver with the given settings.
    pub fn new(settings: TrustRegionSettings) -> Self {
        Self { settings, workspace: None }
    }

    /// Write the dogleg step for radius `delta` into `ws.p`; returns its norm.
    fn dogleg(ws: &mut NewtonWorkspace, delta: f64) -> f64 {
        let dn = ws.d.norm();
        if dn <= delta {
            ws.p.copy_from(&ws.d);
            return dn;
        }
        let gg = ws.g.dot(&ws.g);
        let ghg = quadratic_form(&ws.H, &ws.g);
        let gn = gg.sqrt();
        // Cauchy point pU = alpha g, alpha = -g.g / g^T H g
        let alpha = if ghg > 0.0 { -gg / ghg } else { -delta / gn };
        if alpha.abs() * gn >= delta {
            ws.p.copy_from(&ws.g);
            ws.p *= -delta / gn;
            return delta;
        }
        // p(tau) = pU + tau (d - pU), ||p(tau)|| = delta
        let gd = ws.g.dot(&ws.d);
        let dd = dn * dn;
        let a = dd - 2.0 * alpha * gd + alpha * alpha * gg;
        let b = 2.0 * (alpha * gd - alpha * alpha * gg);
        let c = alpha * alpha * gg - delta * delta;
        let tau = ((-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a)).clamp(0.0, 1.0);
        ws.p.copy_from(&ws.g);
        ws.p *= (1.0 - tau) * alpha;
        ws.p.axpy(tau, &ws.d, 1.0);
        delta
    }

    /// Iterate from `y` (overwritten with the result). Allocates nothing.
    pub fn solve_in_place(
        settings: &TrustRegionSettings,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
    ) -> NewtonReport {
        let fail = NewtonReport::failed;
        let Some(mut pt) = ws.newton_point(problem, y) else {
            return fail(0);
        };
        let mut delta = settings.initial_radius;
        let mut k = 0;
        loop {
            let report = |outcome, k| NewtonReport { outcome, iterations: k, value: pt.value, lambda2: pt.lambda2 };
            if decrement_small(pt.lambda2, pt.value, settings.tolerance) {
                return report(Outcome::Converged, k);
            }
            if k == settings.max_iterations {
                return report(Outcome::MaxIterations, k);
            }
            k += 1;
            let pn = Self::dogleg(ws, delta);
            let predicted = -(ws.g.dot(&ws.p) + 0.5 * quadratic_form(&ws.H, &ws.p));
            ws.trial.copy_from(y);
            ws.trial += &ws.p;
            let v = problem.value(&ws.trial, &mut ws.cost);
            let actual = pt.value - v;
            let rho = if predicted > 0.0 && v.is_finite() { actual / predicted } else { -1.0 };
            if rho < 0.25 {
                delta = 0.25 * pn;
            } else if rho > 0.75 && pn >= 0.99 * delta {
                delta = (2.0 * delta).min(settings.max_radius);
            }
            if rho > settings.eta {
                y.copy_from(&ws.trial);
                match ws.newton_point(problem, y) {
                    Some(p) => pt = p,
                    None => return fail(k),
                }
            } else if delta <= 1e-14 * (1.0 + y.norm()) {
                // The model no longer predicts a measurable decrease: floating-point floor.
                let outcome = if decrement_small(pt.lambda2, pt.value, 1e-8) {
                    Outcome::Converged
                } else {
                    Outcome::NumericalError
                };
                return report(outcome, k);
            }
        }
    }
}

impl_force_solver!(NewtonTrustRegion);
