//! `bfgs`: the quasi-Newton baseline on V (eq. 30), BFGS with an Armijo line search.
//!
//! BFGS (Nocedal and Wright, alg. 6.1) keeps an estimate `B` of the inverse Hessian and
//! moves along `d = -B g` with the backtracking search of `newton-ls` ([`Armijo::search`]),
//! updating
//!
//! ```text
//! B+ = B + (s^T r + r^T B r) s s^T / (s^T r)^2 - (B r s^T + s r^T B) / (s^T r),
//! s = y+ - y,  r = g+ - g,
//! ```
//!
//! when the curvature condition `s^T r > 0` holds (it does for the strictly convex V; an
//! update that would lose positive definiteness is skipped). `B` starts as the identity,
//! rescaled after the first step by `s^T r / r^T r` (Nocedal and Wright, eq. 6.20). It stops
//! when both the quasi-Newton decrement `g^T B g / 2` and `g^T g / 2` are at most
//! `tolerance max(1, |V|)`. The first alone is no certificate on the barrier: B can
//! underestimate H^-1 along g by orders of magnitude (a decrement of 5e-12 with |g| = 1e-2
//! and a gap of 1e-3 on the paper's ticks), so the gradient itself must be small too. Since
//! neither bounds the gap to V* the way Newton's decrement does, `bfgs` is not counted among
//! the exact solvers. When no step decreases V measurably (the floating-point floor), the
//! same test at the looser floor tolerance of the Newton solvers decides between converged
//! and a numerical error.
//!
//! What it shows: how many iterations the curvature of V is worth (superlinear against
//! quadratic convergence). Each iteration evaluates V and its gradient only
//! (`InternalForceProblem::value_grad`), never the Hessian.
//!
//! The cold start is the centre start of the Newton solvers (the projection of the forces
//! at the middle of every limit, or y = 0 when V is lower there). The workspace is kept
//! between solves: a solve allocates nothing.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::CostWorkspace;
use handforce_problems::{take_start, ForceSolver, InternalForceProblem, Outcome, Run, RunLimits};

use crate::newton::{decrement_small, Armijo, FLOOR_TOLERANCE};
use crate::registry::Registered;
use crate::settings::{at_least_one, positive, SettingsError};

/// Settings of [`Bfgs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BfgsSettings {
    /// Stop when `g^T B g / 2` and `g^T g / 2` are `<= tolerance * max(1, |V|)` (finite,
    /// > 0). Default 1e-12.
    pub tolerance: f64,
    /// Iteration limit (>= 1). Default 2000.
    pub max_iterations: usize,
    /// The line search. Default `newton-ls`'s.
    pub line_search: Armijo,
}

impl Default for BfgsSettings {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 2000, line_search: Armijo::default() }
    }
}

impl BfgsSettings {
    /// Check every setting.
    pub fn validate(&self) -> Result<(), SettingsError> {
        positive("tolerance", self.tolerance)?;
        at_least_one("max_iterations", self.max_iterations)?;
        crate::newton::StepRule::validate(&self.line_search)
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let mut out = vec![
            ("stop", format!("g^T B g/2 and g^T g/2 <= {:e} max(1, |V|)", self.tolerance)),
            ("max_iterations", self.max_iterations.to_string()),
            ("B_0", "identity, rescaled by s^T r / r^T r after the first step".into()),
        ];
        out.extend(crate::newton::StepRule::describe(&self.line_search));
        out
    }
}

/// Scratch for one problem structure.
#[derive(Debug, Clone)]
struct Workspace {
    cost: CostWorkspace,
    g: DVector<f64>,
    g_new: DVector<f64>,
    /// The inverse-Hessian estimate.
    B: DMatrix<f64>,
    d: DVector<f64>,
    trial: DVector<f64>,
    s: DVector<f64>,
    r: DVector<f64>,
    Br: DVector<f64>,
    /// Scratch of the centre start (length N).
    fbar: DVector<f64>,
}

impl Workspace {
    fn new(problem: &InternalForceProblem) -> Self {
        let e = problem.dim();
        let v = || DVector::zeros(e);
        Self {
            cost: problem.workspace(),
            g: v(),
            g_new: v(),
            B: DMatrix::zeros(e, e),
            d: v(),
            trial: v(),
            s: v(),
            r: v(),
            Br: v(),
            fbar: DVector::zeros(problem.len()),
        }
    }

    fn fits(&self, problem: &InternalForceProblem) -> bool {
        self.g.len() == problem.dim() && self.fbar.len() == problem.len() && self.cost.fits(problem)
    }

    /// The BFGS update of `B` with `s`, `r` (`sr = s^T r > 0`), in place.
    fn update(&mut self, sr: f64) {
        self.Br.gemv(1.0, &self.B, &self.r, 0.0);
        let rBr = self.r.dot(&self.Br);
        let a = (sr + rBr) / (sr * sr);
        let e = self.B.nrows();
        for j in 0..e {
            for i in 0..e {
                self.B[(i, j)] +=
                    a * self.s[i] * self.s[j] - (self.Br[i] * self.s[j] + self.s[i] * self.Br[j]) / sr;
            }
        }
    }
}

/// `bfgs`: quasi-Newton on V (module docs).
#[derive(Debug, Clone, Default)]
pub struct Bfgs {
    settings: BfgsSettings,
    ws: Option<Workspace>,
    y: DVector<f64>,
    cold: bool,
}

impl Bfgs {
    /// A solver with `settings`, checked.
    pub fn new(settings: BfgsSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self { settings, ..Self::default() })
    }
}

impl Registered for Bfgs {
    const NAME: &'static str = "bfgs";
    const DESCRIPTION: &'static str = "BFGS on V with the Armijo line search (quasi-Newton baseline)";
    const EXACT: bool = false;
    const HAS_TOLERANCE: bool = true;
    fn settings() -> Vec<(&'static str, String)> {
        BfgsSettings::default().describe()
    }
    fn at_tolerance(tolerance: f64) -> Result<Self, SettingsError> {
        Self::new(BfgsSettings { tolerance, ..Default::default() })
    }
}

impl ForceSolver for Bfgs {
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&DVector<f64>>) {
        if !self.ws.as_ref().is_some_and(|ws| ws.fits(problem)) {
            self.ws = Some(Workspace::new(problem));
        }
        self.cold = take_start(&mut self.y, problem, start);
    }

    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        let Some(ws) = self.ws.as_mut() else {
            return Run::new(Outcome::NumericalError, 0);
        };
        let y = &mut self.y;
        if self.cold {
            y.fill(0.0);
            if problem.centre_start_into(&mut ws.fbar, &mut ws.trial)
                && problem.value(&ws.trial, &mut ws.cost) < problem.value(y, &mut ws.cost)
            {
                y.copy_from(&ws.trial);
            }
        }
        ws.B.fill_with_identity();
        let max_iterations = limits.iterations(self.settings.max_iterations);
        let mut v = problem.value_grad(y, &mut ws.cost, &mut ws.g);
        for k in 0..=max_iterations {
            ws.d.gemv(-1.0, &ws.B, &ws.g, 0.0);
            let decrement = -ws.g.dot(&ws.d);
            if !v.is_finite() || !decrement.is_finite() {
                return Run::new(Outcome::NumericalError, k);
            }
            // the family's decrement test, on the quasi-Newton decrement and on g^T g
            let small = |tolerance: f64| {
                decrement_small(decrement, v, tolerance) && decrement_small(ws.g.norm_squared(), v, tolerance)
            };
            if small(self.settings.tolerance) {
                return Run::new(Outcome::Converged, k);
            }
            if k == max_iterations {
                return Run::new(Outcome::MaxIterations, k);
            }
            if limits.deadline.expired() {
                return Run::new(Outcome::TimeLimit, k);
            }
            let search = &self.settings.line_search;
            if search.search(problem, y, &ws.d, v, decrement, &mut ws.trial, &mut ws.cost).is_none() {
                // no step decreases V measurably: the floating-point floor, or a bad direction
                let floor = small(FLOOR_TOLERANCE);
                return Run::new(if floor { Outcome::Converged } else { Outcome::NumericalError }, k + 1);
            }
            v = problem.value_grad(&ws.trial, &mut ws.cost, &mut ws.g_new);
            ws.s.copy_from(&ws.trial);
            ws.s -= &*y;
            ws.r.copy_from(&ws.g_new);
            ws.r -= &ws.g;
            let sr = ws.s.dot(&ws.r);
            if sr > 1e-12 * ws.s.norm() * ws.r.norm() {
                if k == 0 {
                    ws.B *= sr / ws.r.norm_squared();
                }
                ws.update(sr);
            }
            y.copy_from(&ws.trial);
            ws.g.copy_from(&ws.g_new);
        }
        Run::new(Outcome::MaxIterations, max_iterations)
    }

    fn y(&self) -> &DVector<f64> {
        &self.y
    }

    fn counts_allocations(&self) -> bool {
        true
    }
}
