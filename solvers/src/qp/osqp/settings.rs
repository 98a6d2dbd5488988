//! [`OsqpQpSettings`]: OSQP's settings as `osqp-qp` uses them, range-checked at construction.

use crate::qp::QpFormulation;
use crate::settings::{nonnegative, positive, SettingsError};

/// Settings of [`OsqpQp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OsqpQpSettings {
    /// OSQP's absolute tolerance `eps_abs`: rows in N, the dual residual in units of J (per
    /// unit of the whitened x). Default 1e-4 (module docs: the sweep).
    pub eps_abs: f64,
    /// OSQP's relative tolerance `eps_rel`. Default 1e-4.
    pub eps_rel: f64,
    /// OSQP's initial ADMM step rho. Default 0.1 (OSQP's own).
    pub rho: f64,
    /// Iterations of OSQP's Ruiz equilibration of the KKT matrix; `None` (or 0) turns it off.
    /// Default 10 (OSQP's own).
    pub scaling_iterations: Option<u32>,
    /// Adapt rho every this many ADMM iterations (OSQP's `adaptive_rho_interval`); `None`
    /// keeps rho fixed. Set explicitly: OSQP 0.6 is built with profiling, and its automatic
    /// interval depends on the measured setup time, which makes iteration counts vary from
    /// run to run. Default every 25 iterations.
    pub adaptive_rho_interval: Option<u32>,
    /// Check the termination criteria every this many iterations (OSQP's `check_termination`,
    /// so iteration counts are multiples of it). Default 25 (OSQP's own).
    pub check_termination: u32,
    /// OSQP's ADMM iteration limit. Default 4000.
    pub max_iter: u32,
    /// Polish the ADMM solution (solve the KKT system of the guessed active set). Default on.
    pub polish: bool,
    /// The QP itself: force bound, objective, regularisation.
    pub formulation: QpFormulation,
    /// Keep OSQP's workspace between calls and update it in place when the dimensions match.
    /// Default on.
    pub reuse_workspace: bool,
    /// Solve in whitened variables `x = L^T y`, `P = L L^T` (module docs); falls back to y
    /// when P is not numerically positive definite or badly conditioned (`Whitened::new`).
    /// Default on.
    pub whiten: bool,
}

impl Default for OsqpQpSettings {
    fn default() -> Self {
        Self {
            eps_abs: 1e-4,
            eps_rel: 1e-4,
            rho: 0.1,
            scaling_iterations: Some(10),
            adaptive_rho_interval: Some(25),
            check_termination: 25,
            max_iter: 4000,
            polish: true,
            formulation: QpFormulation::default(),
            reuse_workspace: true,
            whiten: true,
        }
    }
}

impl OsqpQpSettings {
    /// These settings with `eps_abs = eps_rel = tol` (the tolerance knob of
    /// [`crate::registry::SolverEntry::with_tolerance`]).
    pub fn with_tolerance(self, tol: f64) -> Self {
        Self { eps_abs: tol, eps_rel: tol, ..self }
    }

    /// Check every setting: tolerances finite and >= 0, not both zero; `rho` finite and > 0;
    /// `formulation.regularization` finite and >= 0; the iteration counts within OSQP's C
    /// `int` (and >= 1 where 0 has no meaning). The error names the setting that failed.
    pub fn validate(&self) -> Result<(), SettingsError> {
        nonnegative("eps_abs", self.eps_abs)?;
        nonnegative("eps_rel", self.eps_rel)?;
        if self.eps_abs == 0.0 && self.eps_rel == 0.0 {
            return Err(SettingsError::new("eps_abs", "eps_abs and eps_rel cannot both be 0"));
        }
        nonnegative("regularization", self.formulation.regularization)?;
        positive("rho", self.rho)?;
        let c_int = |field: &'static str, v: Option<u32>, zero_ok: bool| match v {
            Some(k) if k > i32::MAX as u32 || (k == 0 && !zero_ok) => Err(SettingsError::new(
                field,
                format!("must be in {}..={}, found {k}", if zero_ok { 0 } else { 1 }, i32::MAX),
            )),
            _ => Ok(()),
        };
        c_int("scaling_iterations", self.scaling_iterations, true)?;
        c_int("adaptive_rho_interval", self.adaptive_rho_interval, false)?;
        c_int("check_termination", Some(self.check_termination), false)?;
        // OSQP takes max_iter as a C int: larger values panic on 32-bit targets.
        c_int("max_iter", Some(self.max_iter), false)?;
        Ok(())
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        let f = &self.formulation;
        vec![
            ("objective", format!("{:?}, regularisation {:e}", f.objective, f.regularization)),
            ("force bound", format!("{:?}", f.force_bound)),
            ("eps_abs / eps_rel", format!("{:e} / {:e}", self.eps_abs, self.eps_rel)),
            ("rho", self.rho.to_string()),
            ("adaptive rho", self.adaptive_rho_interval.map_or("off".into(), |k| format!("every {k} iterations"))),
            ("scaling", self.scaling_iterations.map_or("off".into(), |k| format!("{k} Ruiz passes"))),
            ("check termination", format!("every {} iterations", self.check_termination)),
            ("max_iter", self.max_iter.to_string()),
            ("polish", self.polish.to_string()),
            ("reuse workspace", self.reuse_workspace.to_string()),
            ("variables", if self.whiten { "whitened, x = L^T y (P = L L^T)" } else { "y" }.into()),
            ("warm start", "primal from the start, duals of the previous call when its rows match".into()),
        ]
    }

    pub(super) fn osqp(&self) -> ::osqp::Settings {
        ::osqp::Settings::default()
            .verbose(false)
            .eps_abs(self.eps_abs)
            .eps_rel(self.eps_rel)
            .rho(self.rho)
            .scaling(self.scaling_iterations.filter(|&k| k > 0))
            .adaptive_rho(self.adaptive_rho_interval.is_some())
            .adaptive_rho_interval(self.adaptive_rho_interval)
            .check_termination(Some(self.check_termination))
            .max_iter(self.max_iter)
            .polish(self.polish)
            .warm_start(true)
    }
}
