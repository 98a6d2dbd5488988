//! Synthetic internal-force problems with seeded random data, for property tests and for
//! exercising solvers on shapes the built-in sets do not have (line contacts with two
//! moments, many tendons, no smoothing). They come from no mechanism: f_p and E are random.
//! This is the one random-problem generator of the workspace's tests; [`SyntheticRng`] is
//! the one source of the random points and scales they draw.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::problem::{ContactLimits, InternalForceProblem, ProblemData, Provenance, TendonLimits};

/// Seeded uniform numbers, the same on every platform (ChaCha8).
#[derive(Debug, Clone)]
pub struct SyntheticRng(ChaCha8Rng);

impl SyntheticRng {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }

    /// Uniform in [a, b) (a < b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        self.0.random_range(a..b)
    }

    /// `n` numbers uniform in [-scale, scale).
    pub fn vector(&mut self, n: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.range(-scale, scale))
    }
}

/// Shape of a synthetic problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticShape {
    /// Number of contacts (each 3 force components).
    pub contacts: usize,
    /// Moment components per contact (0 point contact, 1 soft finger, 2 line contact).
    pub moments: usize,
    /// Number of tendons.
    pub tendons: usize,
    /// e, the number of free parameters (clamped to N).
    pub free: usize,
    /// eps of the norm smoothing.
    pub norm_smoothing: f64,
}

impl SyntheticShape {
    /// `contacts` contacts of 3 forces and `moments` moments each, `tendons` tendons, `free`
    /// columns of E, smoothing `norm_smoothing`.
    pub fn new(contacts: usize, moments: usize, tendons: usize, free: usize, norm_smoothing: f64) -> Self {
        Self { contacts, moments, tendons, free, norm_smoothing }
    }
}

/// A random problem of the given shape; the same seed gives the same problem on every
/// platform (ChaCha8). The particular solution is centred on a comfortable grasp (normal
/// forces ~2 N, tendons ~3 N) so that most such problems are feasible.
pub fn synthetic_problem(seed: u64, shape: SyntheticShape) -> InternalForceProblem {
    let mut rng = SyntheticRng::new(seed);
    let per = 3 + shape.moments;
    let n = shape.contacts * per + shape.tendons;
    let e = shape.free.min(n).max(1);
    let mut fp = DVector::zeros(n);
    let mut contacts = Vec::new();
    for c in 0..shape.contacts {
        let o = c * per;
        fp[o] = rng.range(-0.3, 0.3);
        fp[o + 1] = rng.range(-0.3, 0.3);
        fp[o + 2] = rng.range(1.0, 3.0);
        for m in 0..shape.moments {
            fp[o + 3 + m] = rng.range(-1e-3, 1e-3);
        }
        contacts.push(ContactLimits {
            name: format!("contact{c}"),
            force: vec![o, o + 1, o + 2],
            moment: (o + 3..o + per).collect(),
            normal: o + 2,
            mu: rng.range(0.4, 1.0),
            torsion_mu: if shape.moments > 0 { Some(rng.range(0.005, 0.02)) } else { None },
            f_min: 0.1,
            f_max: 10.0,
            weights: [rng.range(0.5, 2.0), rng.range(0.5, 2.0), rng.range(0.5, 2.0)],
        });
    }
    let mut tendons = Vec::new();
    for h in 0..shape.tendons {
        let i = shape.contacts * per + h;
        fp[i] = rng.range(1.0, 5.0);
        tendons.push(TendonLimits {
            name: format!("t{h}"),
            index: i,
            t_min: 0.1,
            t_max: 20.0,
            weights: [rng.range(0.5, 2.0), rng.range(0.5, 2.0)],
        });
    }
    let raw = DMatrix::from_fn(n, e, |_, _| rng.range(-1.0, 1.0));
    // orthonormal columns, like the bases the mechanism produces
    let q = raw.qr().q().columns(0, e).into_owned();
    InternalForceProblem::new(ProblemData {
        name: format!("synthetic/{seed}"),
        particular: fp,
        internal_basis: q,
        kappa: 0.05,
        norm_smoothing: shape.norm_smoothing,
        contacts,
        tendons,
        provenance: Provenance::default(),
    })
    .expect("synthetic data is valid by construction")
}
