//! [`ClarabelSettings`]: Clarabel's tolerances and iteration limit, and handforce's
//! certificate check, range-checked at construction.

use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder};

use crate::settings::{at_least_one, positive, SettingsError};

/// Clarabel's tolerances and handforce's certificate, shared by `clarabel-socp` and
/// `clarabel-margin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClarabelSettings {
    /// Clarabel's `max_iter` (per pass).
    pub max_iter: u32,
    /// Clarabel's `tol_gap_abs`.
    pub tol_gap_abs: f64,
    /// Clarabel's `tol_gap_rel`.
    pub tol_gap_rel: f64,
    /// Clarabel's `tol_feas`.
    pub tol_feas: f64,
    /// Clarabel's `equilibrate_enable`.
    pub equilibrate: bool,
    /// Clarabel's `max_step_fraction`.
    pub max_step_fraction: f64,
    /// Clarabel's `static_regularization_constant`.
    pub static_regularization: f64,
    /// Clarabel's `iterative_refinement_reltol` and `iterative_refinement_abstol`.
    pub refinement_tolerance: f64,
    /// A run is converged when handforce's value at the returned y and Clarabel's dual
    /// objective agree to this, relative to `max(1, |value|)`.
    pub certificate_gap: f64,
    /// ... and Clarabel's relative dual residual is at most this (so that the dual
    /// objective is a lower bound).
    pub certificate_dual_residual: f64,
}

impl Default for ClarabelSettings {
    /// Gap and feasibility tolerances 1e-10, 200 iterations, equilibration on (Ruiz, default
    /// passes), step fraction 0.95 (Clarabel's 0.99 stalls in the last iterations on some
    /// sphere3 instances: AlmostSolved with V off by 3e-9 and y by 1.6e-5), static
    /// regularisation 1e-8 and refinement tolerance 1e-13 (Clarabel's defaults),
    /// certificate gap 1e-8 with dual residual at most 1e-10.
    fn default() -> Self {
        Self {
            max_iter: 200,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            equilibrate: true,
            max_step_fraction: 0.95,
            static_regularization: 1e-8,
            refinement_tolerance: 1e-13,
            certificate_gap: 1e-8,
            certificate_dual_residual: 1e-10,
        }
    }
}

impl ClarabelSettings {
    /// Clarabel's settings: these tolerances, `verbose(false)`, presolve off and structural
    /// zeros kept (`presolve_enable = false`, `input_sparse_dropzeros = false`: what
    /// Clarabel's data updates need, see [`ClarabelCache`](super::ClarabelCache); the forms here have no infinite
    /// bounds for presolve to remove), everything else default. [`ClarabelCache`](super::ClarabelCache) turns
    /// `input_sparse_dropzeros` on for a one-off (cold) build, which is never updated.
    pub fn to_clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.tol_gap_abs)
            .tol_gap_rel(self.tol_gap_rel)
            .tol_feas(self.tol_feas)
            .equilibrate_enable(self.equilibrate)
            .max_step_fraction(self.max_step_fraction)
            .static_regularization_constant(self.static_regularization)
            .iterative_refinement_reltol(self.refinement_tolerance)
            .iterative_refinement_abstol(self.refinement_tolerance)
            .build()
            .expect("every DefaultSettings field has a default")
    }

    /// Clarabel's own defaults for its tolerances and steps (`tol_gap_abs = tol_gap_rel =
    /// tol_feas = 1e-8`, `max_step_fraction` 0.99, refinement 1e-13), 200 iterations, and a
    /// certificate at 1e-6 (gap) and 1e-6 (dual residual), in reach at those tolerances: what
    /// a practitioner gets from `DefaultSettings::default()`.
    pub fn clarabel_defaults() -> Self {
        Self {
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            max_step_fraction: 0.99,
            certificate_gap: 1e-6,
            certificate_dual_residual: 1e-6,
            ..Self::default()
        }
    }

    /// Check every setting: tolerances and the regularisation finite and > 0, the step
    /// fraction in (0, 1], `max_iter >= 1`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        positive("tol_gap_abs", self.tol_gap_abs)?;
        positive("tol_gap_rel", self.tol_gap_rel)?;
        positive("tol_feas", self.tol_feas)?;
        positive("static_regularization", self.static_regularization)?;
        positive("refinement_tolerance", self.refinement_tolerance)?;
        positive("certificate_gap", self.certificate_gap)?;
        positive("certificate_dual_residual", self.certificate_dual_residual)?;
        if !(self.max_step_fraction > 0.0 && self.max_step_fraction <= 1.0) {
            return Err(SettingsError::new(
                "max_step_fraction",
                format!("must be in (0, 1], found {}", self.max_step_fraction),
            ));
        }
        at_least_one("max_iter", self.max_iter as usize)
    }

    /// The same settings at accuracy `tol`, for work-precision sweeps: gap and feasibility
    /// tolerances `tol`, and a certificate that such a run can meet (gap `max(current,
    /// 100 tol)`, dual residual `max(current, tol)`). The factor 100: Clarabel's tolerances
    /// hold in its equilibrated, cost-scaled problem; measured on `finger` at tol 1e-4, V at
    /// the returned y and the dual objective differ by up to 1.3e-3 relative (with y as good
    /// as newton-ls's to 1e-6), which a certificate at 10 tol rejected on 10 of 30 instances.
    pub fn at_accuracy(&self, tol: f64) -> Self {
        Self {
            certificate_gap: self.certificate_gap.max(100.0 * tol),
            certificate_dual_residual: self.certificate_dual_residual.max(tol),
            ..self.with_tolerance(tol)
        }
    }

    /// The same settings with gap and feasibility tolerances `tol`.
    pub fn with_tolerance(&self, tol: f64) -> Self {
        Self { tol_gap_abs: tol, tol_gap_rel: tol, tol_feas: tol, ..*self }
    }

    /// Every setting as `name = value` pairs, for settings tables.
    pub fn describe(&self) -> Vec<(&'static str, String)> {
        vec![
            (
                "tol_gap_abs / tol_gap_rel / tol_feas",
                format!("{:e} / {:e} / {:e}", self.tol_gap_abs, self.tol_gap_rel, self.tol_feas),
            ),
            ("max_iter", self.max_iter.to_string()),
            ("equilibrate", self.equilibrate.to_string()),
            ("max_step_fraction", self.max_step_fraction.to_string()),
            ("static_regularization", format!("{:e}", self.static_regularization)),
            ("refinement tolerance", format!("{:e}", self.refinement_tolerance)),
            (
                "presolve / reuse",
                "presolve off; a warm solve updates the kept Clarabel solver (update_P/q/A/b) when the structure is the same"
                    .into(),
            ),
            (
                "certificate",
                format!(
                    "|V(y) - dual| <= {:e} max(1, |V|), dual residual <= {:e}",
                    self.certificate_gap, self.certificate_dual_residual
                ),
            ),
        ]
    }
}
