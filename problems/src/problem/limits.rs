//! The limits of Tables I and II: what each contact and tendon must satisfy, the
//! coefficients of eqs. (25)-(26), and the names of the constraints.

/// Limits and weights of one contact (one connection of Table I).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLimits {
    /// Name, e.g. `finger1/pad`.
    pub name: String,
    /// Indices in fbar of the force components (fx, fy, fz).
    pub force: Vec<usize>,
    /// Indices in fbar of the moment components that enter the `beta` term (may be empty).
    pub moment: Vec<usize>,
    /// Index in fbar of the compressive normal force `f_z` (one of `force`).
    pub normal: usize,
    /// Coulomb friction coefficient mu > 0.
    pub mu: f64,
    /// Torsional friction coefficient mu_t (a length, metres); `None` when `moment` is empty.
    pub torsion_mu: Option<f64>,
    /// Minimum normal force (N).
    pub f_min: f64,
    /// Maximum force modulus (N).
    pub f_max: f64,
    /// Weights of the three constraints [max force, min normal, friction] in eq. (30).
    pub weights: [f64; 3],
}

/// Limits and weights of one tendon (Table II).
#[derive(Debug, Clone, PartialEq)]
pub struct TendonLimits {
    /// Name, e.g. `finger3/t1`.
    pub name: String,
    /// Index of the tension in fbar.
    pub index: usize,
    /// Minimum tension (N).
    pub t_min: f64,
    /// Maximum tension (N).
    pub t_max: f64,
    /// Weights of [max tension, min tension] in eq. (30).
    pub weights: [f64; 2],
}

/// Coefficients of one row of Table I: `sigma = alpha ||f|| + beta ||m|| + gamma f_z + delta` (eq. 25).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaCoefficients {
    /// Coefficient of the force norm.
    pub alpha: f64,
    /// Coefficient of the moment norm.
    pub beta: f64,
    /// Coefficient of the normal force.
    pub gamma: f64,
    /// Constant term.
    pub delta: f64,
}

/// Coefficients of one row of Table II: `nu = rho t + eta` (eq. 26).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NuCoefficients {
    /// Coefficient of the tension.
    pub rho: f64,
    /// Constant term.
    pub eta: f64,
}

impl SigmaCoefficients {
    /// sigma (eq. 25) at the force norm `nf`, the moment norm `nm` and the normal force
    /// `normal` (N).
    #[inline(always)]
    pub fn at(&self, nf: f64, nm: f64, normal: f64) -> f64 {
        self.alpha * nf + self.beta * nm + self.gamma * normal + self.delta
    }
}

impl NuCoefficients {
    /// nu (eq. 26) at the tension `t` (N).
    #[inline(always)]
    pub fn at(&self, t: f64) -> f64 {
        self.rho * t + self.eta
    }
}

impl ContactLimits {
    /// Table I rows k = 1 (max force), 2 (min normal force), 3 (friction cone with torsion).
    pub fn table_one(&self) -> [SigmaCoefficients; 3] {
        let beta = match (self.moment.is_empty(), self.torsion_mu) {
            (false, Some(mt)) => 1.0 / mt,
            _ => 0.0,
        };
        [
            SigmaCoefficients { alpha: 1.0, beta: 0.0, gamma: 0.0, delta: -self.f_max },
            SigmaCoefficients { alpha: 0.0, beta: 0.0, gamma: -1.0, delta: self.f_min },
            SigmaCoefficients { alpha: 1.0 / (1.0 + self.mu * self.mu).sqrt(), beta, gamma: -1.0, delta: 0.0 },
        ]
    }
}

impl TendonLimits {
    /// Table II rows l = 1 (max tension), 2 (min tension).
    pub fn table_two(&self) -> [NuCoefficients; 2] {
        [NuCoefficients { rho: 1.0, eta: -self.t_max }, NuCoefficients { rho: -1.0, eta: self.t_min }]
    }
}

/// Which constraint a row of [`InternalForceProblem::constraint_values`](super::InternalForceProblem::constraint_values) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConstraintKind {
    /// Table I, k = 1.
    MaxForce,
    /// Table I, k = 2.
    MinNormal,
    /// Table I, k = 3.
    Friction,
    /// Table II, l = 1.
    MaxTension,
    /// Table II, l = 2.
    MinTension,
}

impl ConstraintKind {
    /// A short lowercase name: `max force`, `min normal force`, `friction`, `max tension`,
    /// `min tension`.
    pub fn label(self) -> &'static str {
        match self {
            Self::MaxForce => "max force",
            Self::MinNormal => "min normal force",
            Self::Friction => "friction",
            Self::MaxTension => "max tension",
            Self::MinTension => "min tension",
        }
    }
}

/// One constraint and its margin at some y: which limit binds first.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TightLimit {
    /// The contact or tendon and the row, e.g. `finger3/pad friction`.
    pub limit: String,
    /// Its margin `-sigma` (or `-nu`), N: negative when the limit is violated.
    pub margin_n: f64,
}
