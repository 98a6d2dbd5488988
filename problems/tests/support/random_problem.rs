//! Random internal-force problems for the tests of both crates (`problems/tests/conic.rs`,
//! `solvers/tests/clarabel.rs` include this file with `#[path]`): one generator, so the
//! conic-form checks and the Clarabel checks run on the same family of instances.
#![allow(dead_code, non_snake_case)]

use handforce_problems::{ContactLimits, InternalForceProblem, ProblemData, Provenance, TendonLimits};
use nalgebra::{DMatrix, DVector};

/// xorshift64*: a tiny deterministic generator (no dependency on the `rand` API).
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    /// n numbers uniform in (-scale, scale).
    pub fn vector(&mut self, n: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.range(-scale, scale))
    }
}

/// `n_contacts` soft-finger (or point, without moments) contacts and `n_tendons` tendons,
/// random f_p and E.
pub fn random_problem(
    seed: u64,
    n_contacts: usize,
    moments: bool,
    n_tendons: usize,
    e: usize,
    eps: f64,
) -> InternalForceProblem {
    let mut rng = Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1);
    let per = if moments { 4 } else { 3 };
    let n = per * n_contacts + n_tendons;
    let mut fp = DVector::zeros(n);
    let mut contacts = Vec::new();
    for c in 0..n_contacts {
        let o = per * c;
        fp[o] = rng.range(-0.5, 0.5);
        fp[o + 1] = rng.range(-0.5, 0.5);
        fp[o + 2] = rng.range(0.3, 3.0);
        if moments {
            fp[o + 3] = rng.range(-0.004, 0.004);
        }
        contacts.push(ContactLimits {
            name: format!("c{c}"),
            force: vec![o, o + 1, o + 2],
            moment: if moments { vec![o + 3] } else { vec![] },
            normal: o + 2,
            mu: 0.8,
            torsion_mu: if moments { Some(0.005) } else { None },
            f_min: 0.1,
            f_max: 10.0,
            weights: [rng.range(0.5, 2.0), rng.range(0.5, 2.0), rng.range(0.5, 2.0)],
        });
    }
    let mut tendons = Vec::new();
    for h in 0..n_tendons {
        let ix = per * n_contacts + h;
        fp[ix] = rng.range(0.5, 3.0);
        tendons.push(TendonLimits {
            name: format!("t{h}"),
            index: ix,
            t_min: 0.1,
            t_max: 5.0,
            weights: [rng.range(0.5, 2.0), rng.range(0.5, 2.0)],
        });
    }
    let E = DMatrix::from_fn(n, e, |_, _| rng.range(-0.5, 0.5));
    problem(&format!("random/{seed}"), fp, E, eps, contacts, tendons)
}

/// A problem from its parts with kappa = 0.05 (the margin of every test instance here).
pub fn problem(
    name: &str,
    fp: DVector<f64>,
    E: DMatrix<f64>,
    eps: f64,
    contacts: Vec<ContactLimits>,
    tendons: Vec<TendonLimits>,
) -> InternalForceProblem {
    InternalForceProblem::new(ProblemData {
        name: name.into(),
        particular: fp,
        internal_basis: E,
        kappa: 0.05,
        norm_smoothing: eps,
        contacts,
        tendons,
        provenance: Provenance::default(),
    })
    .expect("valid problem")
}
