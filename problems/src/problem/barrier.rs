//! The scalar barrier of eqs. (28)-(29), with the erratum of docs/model.md (section 2) applied.
//!
//! The paper prints `(2 sigma)^-1` inside the admissible set; the coefficients it gives,
//! `a = 3/(2 kappa^4)`, `b = 4/kappa^3`, `c = 3/kappa^2`, match value, slope and curvature
//! at `sigma = -kappa` only for `phi(sigma) = 1/(2 sigma^2)`, which is what is used here
//! (as in SynGrasp's `SGVcost.m` and Pisa's softgrasp):
//!
//! ```text
//! phi(s) = 1 / (2 s^2)          for s < -kappa      (inside Omega)
//! phi(s) = a s^2 + b s + c      for s >= -kappa     (C2 quadratic extension)
//! ```
//!
//! `phi` is convex, increasing and twice continuously differentiable on all of R.

use super::lanes::{Lanes, Simd};

/// Value, first and second derivative of the barrier at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarrierValue {
    /// phi(s)
    pub value: f64,
    /// phi'(s)
    pub slope: f64,
    /// phi''(s)
    pub curvature: f64,
}

/// The barrier of eqs. (28)-(29) for one margin `kappa > 0` (newtons).
///
/// ```
/// use handforce_problems::problem::barrier::Barrier;
/// let phi = Barrier::new(0.1);
/// // inside Omega the barrier is 1/(2 s^2)
/// assert!((phi.eval(-1.0).value - 0.5).abs() < 1e-15);
/// // continuous at -kappa
/// let k = 0.1;
/// assert!((phi.eval(-k - 1e-12).value - phi.eval(-k).value).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Barrier {
    kappa: f64,
    a: f64,
    b: f64,
    c: f64,
}

impl Barrier {
    /// Barrier with margin `kappa`; `a, b, c` are the coefficients printed under eq. (30).
    pub fn new(kappa: f64) -> Self {
        let k2 = kappa * kappa;
        Self { kappa, a: 3.0 / (2.0 * k2 * k2), b: 4.0 / (k2 * kappa), c: 3.0 / k2 }
    }

    /// The margin kappa.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// phi(s), phi'(s), phi''(s) (one lane of [`Self::eval_lanes`]).
    #[inline]
    pub fn eval(&self, s: f64) -> BarrierValue {
        let (value, slope, curvature) = self.eval_lanes(Lanes::splat(s));
        BarrierValue { value: value.lane(0), slope: slope.lane(0), curvature: curvature.lane(0) }
    }

    /// `(phi, phi', phi'')` in every lane: both pieces are computed and each lane keeps its
    /// own (`1/(2 s^2)` below `-kappa`, the quadratic extension from there), so that W
    /// constraints share one division.
    #[inline(always)]
    pub fn eval_lanes<S: Simd>(&self, s: S) -> (S, S, S) {
        let inside = s.lt(S::splat(-self.kappa));
        let inv = S::splat(1.0) / s;
        let inv2 = inv * inv;
        let (a, b, c) = (S::splat(self.a), S::splat(self.b), S::splat(self.c));
        let two_a = S::splat(2.0) * a;
        (
            S::select(inside, S::splat(0.5) * inv2, (a * s + b) * s + c),
            S::select(inside, -inv2 * inv, two_a * s + b),
            S::select(inside, S::splat(3.0) * inv2 * inv2, two_a),
        )
    }

    /// phi(s) only (one lane of [`Self::value_lanes`]).
    #[inline]
    pub fn value(&self, s: f64) -> f64 {
        self.value_lanes(Lanes::splat(s)).lane(0)
    }

    /// phi in every lane, each lane keeping its own piece as in [`Self::eval_lanes`].
    #[inline(always)]
    pub fn value_lanes<S: Simd>(&self, s: S) -> S {
        let inside = s.lt(S::splat(-self.kappa));
        let (a, b, c) = (S::splat(self.a), S::splat(self.b), S::splat(self.c));
        S::select(inside, S::splat(0.5) / (s * s), (a * s + b) * s + c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c2_at_minus_kappa() {
        for &kappa in &[1e-3, 0.01, 0.05, 1.0] {
            let phi = Barrier::new(kappa);
            let inside = phi.eval(-kappa * (1.0 + 1e-12));
            let outside = phi.eval(-kappa);
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
            assert!(rel(inside.value, outside.value) < 1e-9);
            assert!(rel(inside.slope, outside.slope) < 1e-9);
            assert!(rel(inside.curvature, outside.curvature) < 1e-9);
            // closed forms at -kappa
            assert!(rel(outside.value, 0.5 / (kappa * kappa)) < 1e-12);
            assert!(rel(outside.slope, 1.0 / kappa.powi(3)) < 1e-12);
            assert!(rel(outside.curvature, 3.0 / kappa.powi(4)) < 1e-12);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let phi = Barrier::new(0.05);
        for &s in &[-3.0f64, -0.4, -0.051, -0.03, 0.0, 0.7] {
            let h = 1e-6 * (1.0f64).max(s.abs());
            let fd1 = (phi.value(s + h) - phi.value(s - h)) / (2.0 * h);
            let fd2 = (phi.eval(s + h).slope - phi.eval(s - h).slope) / (2.0 * h);
            let v = phi.eval(s);
            assert!((fd1 - v.slope).abs() <= 1e-6 * v.slope.abs().max(1.0), "s={s}");
            assert!((fd2 - v.curvature).abs() <= 1e-5 * v.curvature.abs().max(1.0), "s={s}");
        }
    }

    #[test]
    fn convex_and_increasing_everywhere() {
        let phi = Barrier::new(0.05);
        let mut s = -10.0;
        while s < 10.0 {
            let v = phi.eval(s);
            assert!(v.slope > 0.0 && v.curvature > 0.0 && v.value > 0.0, "s={s}");
            s += 0.0137;
        }
    }
}
