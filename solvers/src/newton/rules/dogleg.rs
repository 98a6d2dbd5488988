//! `newton-tr`: trust-region Newton with the dogleg subproblem solver.

use nalgebra::DVector;

use handforce_problems::InternalForceProblem;

use super::super::linalg::quadratic_form;
use super::super::{floor_stop, NewtonPoint, NewtonWorkspace, Step, StepRule};
use crate::settings::{open_interval, positive, SettingsError};

/// Trust-region Newton (Nocedal and Wright, alg. 4.1) with the dogleg step (section 4.1):
/// the model `m(p) = V + g^T p + p^T H p / 2` is minimised along the path from the Cauchy
/// point to the Newton point inside `||p|| <= Delta`. Since H is positive definite here
/// (V is strictly convex when E has full column rank), the dogleg is well defined.
///
/// When the radius has shrunk below `1e-14 (1 + ||y||)` the model no longer predicts a
/// measurable decrease (the floating-point floor): the solve ends, converged if
/// `lambda^2/2 <= 1e-8 max(1, |V|)`, otherwise a numerical error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dogleg {
    /// Initial radius (units of y, newtons for an orthonormal E), > 0. Default 1.
    pub initial_radius: f64,
    /// Largest radius, >= the initial one. Default 1e4.
    pub max_radius: f64,
    /// Accept a step when actual / predicted reduction exceeds eta, in [0, 1/4). Default 1e-4.
    pub eta: f64,
}

impl Default for Dogleg {
    fn default() -> Self {
        Self { initial_radius: 1.0, max_radius: 1e4, eta: 1e-4 }
    }
}

impl Dogleg {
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
}

impl StepRule for Dogleg {
    /// The radius Delta.
    type State = f64;

    fn validate(&self) -> Result<(), SettingsError> {
        positive("initial_radius", self.initial_radius)?;
        positive("max_radius", self.max_radius)?;
        if self.max_radius < self.initial_radius {
            return Err(SettingsError::new(
                "max_radius",
                format!("must be >= initial_radius = {}, found {}", self.initial_radius, self.max_radius),
            ));
        }
        if self.eta == 0.0 {
            return Ok(());
        }
        open_interval("eta", self.eta, 0.0, 0.25)
    }

    fn start(&self) -> f64 {
        self.initial_radius
    }

    fn step(
        &self,
        delta: &mut f64,
        ws: &mut NewtonWorkspace,
        problem: &InternalForceProblem,
        y: &mut DVector<f64>,
        pt: NewtonPoint,
    ) -> Step {
        let pn = Self::dogleg(ws, *delta);
        let predicted = -(ws.g.dot(&ws.p) + 0.5 * quadratic_form(&ws.H, &ws.p));
        ws.trial.copy_from(y);
        ws.trial += &ws.p;
        let v = problem.value(&ws.trial, &mut ws.cost);
        let actual = pt.value - v;
        let rho = if predicted > 0.0 && v.is_finite() { actual / predicted } else { -1.0 };
        if rho < 0.25 {
            *delta = 0.25 * pn;
        } else if rho > 0.75 && pn >= 0.99 * *delta {
            *delta = (2.0 * *delta).min(self.max_radius);
        }
        if rho > self.eta {
            y.copy_from(&ws.trial);
            Step::Taken
        } else if *delta <= 1e-14 * (1.0 + y.norm()) {
            floor_stop(pt)
        } else {
            Step::Rejected
        }
    }

    fn describe(&self) -> Vec<(&'static str, String)> {
        vec![
            ("initial_radius", self.initial_radius.to_string()),
            ("max_radius", format!("{:e}", self.max_radius)),
            ("eta", self.eta.to_string()),
        ]
    }
}
