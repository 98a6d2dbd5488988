//! The data that define one internal-force problem (eq. 24), before validation.

use nalgebra::{DMatrix, DVector};

use super::{ContactLimits, TendonLimits};

/// Stiffness of the provenance record: Kbar, full or as its diagonal.
#[derive(Debug, Clone, PartialEq)]
pub enum Stiffness {
    /// diag(Kbar).
    Diagonal(DVector<f64>),
    /// Kbar in full.
    Full(DMatrix<f64>),
}

/// Where an instance came from (optional; carried through export for other tools).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Provenance {
    /// Gbar = [G T] (6n x N).
    pub grasp_matrix: Option<DMatrix<f64>>,
    /// Kbar.
    pub stiffness: Option<Stiffness>,
    /// F^B (6n).
    pub wrench: Option<DVector<f64>>,
}

/// Everything that defines one internal-force problem, before validation.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemData {
    /// Instance name, e.g. `finger/017`.
    pub name: String,
    /// f_p = G_K^R F^B (eq. 21), length N.
    pub particular: DVector<f64>,
    /// E (eq. 23), N x e, full column rank.
    pub internal_basis: DMatrix<f64>,
    /// Margin kappa > 0 (N).
    pub kappa: f64,
    /// Norm smoothing eps >= 0 (N, or N m for moments).
    pub norm_smoothing: f64,
    /// Contact limits.
    pub contacts: Vec<ContactLimits>,
    /// Tendon limits.
    pub tendons: Vec<TendonLimits>,
    /// Provenance.
    pub provenance: Provenance,
}
