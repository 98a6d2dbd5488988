//! [`Simd`]: [`W`] doubles computed lane by lane, each lane exactly as the scalar
//! expression would be (no multiply-add is fused, no sum is reordered), so that the local pass
//! can evaluate W contacts (or tendons) of the same shape at once and still give the bits of
//! one at a time. Two implementations: [`Lanes`], an array for any CPU, and on x86-64 `Avx`,
//! one AVX vector (`vaddpd`, `vdivpd`, `vsqrtpd`, a compare and a blend for a select) for the
//! functions compiled with AVX2.
//!
//! Why: the barrier work of one contact is a chain of dependent scalar operations (a square
//! root for the norm, a division for `1/||f||`, one per constraint for `phi`, one per pivot of
//! the local factor), each waiting for the last; W independent contacts in the lanes of one
//! vector share that wait.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes of a [`Simd`] type: one AVX vector of doubles.
pub const W: usize = 4;

/// W doubles operated on lane by lane: what the local pass is written in, once, and
/// compiled for two implementations, [`Lanes`] (an array: every CPU) and, on x86-64, `Avx` (one
/// AVX vector, for the functions compiled with AVX2).
pub trait Simd:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A condition per lane, for [`Simd::select`].
    type Mask: Copy;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// The lanes of `a`.
    fn from_array(a: [f64; W]) -> Self;
    /// Every lane, in order.
    fn to_array(self) -> [f64; W];
    /// Lane by lane, `a` where `mask` holds and `b` where it does not.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// `self < other`, lane by lane.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self != other`, lane by lane (true where either is NaN).
    fn ne(self, other: Self) -> Self::Mask;
    /// [`f64::max`] lane by lane (a NaN lane takes the other operand).
    fn max(self, other: Self) -> Self;
    /// [`f64::sqrt`] lane by lane.
    fn sqrt(self) -> Self;
    /// [`f64::abs`] lane by lane.
    fn abs(self) -> Self;
    /// Both conditions, lane by lane.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Whether `mask` holds in any lane.
    fn any(mask: Self::Mask) -> bool;

    /// Lane `l` is `f(l)`.
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self::from_array(std::array::from_fn(f))
    }
    /// Lane `l`.
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.to_array()[l]
    }
    /// `self > other`, lane by lane.
    #[inline(always)]
    fn gt(self, other: Self) -> Self::Mask {
        other.lt(self)
    }
    /// The largest lane by [`f64::max`], from `-inf`: NaN lanes are passed over (`-inf` when
    /// every lane is NaN).
    #[inline(always)]
    fn max_lane(self) -> f64 {
        self.to_array().iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
    }
    /// Whether each lane is finite.
    #[inline(always)]
    fn finite(self) -> Self::Mask {
        self.abs().lt(Self::splat(f64::INFINITY))
    }
}

/// W doubles in an array, for any CPU.
///
/// ```
/// use handforce_problems::problem::lanes::{Lanes, Simd};
/// let a = Lanes([1.0, 2.0, 3.0, 4.0]);
/// let b = Lanes::splat(2.0);
/// assert_eq!((a * b + a).0, [3.0, 6.0, 9.0, 12.0]);
/// assert_eq!(Lanes::select(a.lt(b), a, b).0, [1.0, 2.0, 2.0, 2.0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lanes(pub [f64; W]);

impl Lanes {
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(std::array::from_fn(|l| f(self.0[l], other.0[l])))
    }
}

impl Simd for Lanes {
    type Mask = [bool; W];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; W])
    }
    #[inline(always)]
    fn from_array(a: [f64; W]) -> Self {
        Self(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; W] {
        self.0
    }
    #[inline(always)]
    fn select(mask: [bool; W], a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|l| if mask[l] { a.0[l] } else { b.0[l] }))
    }
    #[inline(always)]
    fn lt(self, other: Self) -> [bool; W] {
        std::array::from_fn(|l| self.0[l] < other.0[l])
    }
    #[inline(always)]
    fn ne(self, other: Self) -> [bool; W] {
        std::array::from_fn(|l| self.0[l] != other.0[l])
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, f64::max)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn and(a: [bool; W], b: [bool; W]) -> [bool; W] {
        std::array::from_fn(|l| a[l] && b[l])
    }
    #[inline(always)]
    fn any(mask: [bool; W]) -> bool {
        mask.contains(&true)
    }
}

macro_rules! lane_ops {
    ($t:ty, $zip:expr, $neg:expr) => {
        impl Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, other: $t) -> $t {
                $zip(self, other, Op::Add)
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, other: $t) -> $t {
                $zip(self, other, Op::Sub)
            }
        }
        impl Mul for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, other: $t) -> $t {
                $zip(self, other, Op::Mul)
            }
        }
        impl Div for $t {
            type Output = $t;
            #[inline(always)]
            fn div(self, other: $t) -> $t {
                $zip(self, other, Op::Div)
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                $neg(self)
            }
        }
    };
}

/// The four arithmetic operations, for [`lane_ops`].
#[derive(Clone, Copy)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
}

impl Op {
    #[inline(always)]
    fn scalar(self, a: f64, b: f64) -> f64 {
        match self {
            Op::Add => a + b,
            Op::Sub => a - b,
            Op::Mul => a * b,
            Op::Div => a / b,
        }
    }
}

lane_ops!(Lanes, |a: Lanes, b: Lanes, op: Op| a.zip(b, |x, y| op.scalar(x, y)), |a: Lanes| Lanes(a.0.map(|x: f64| -x)));

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Avx;

/// x86-64: one AVX vector.
#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    use super::{Op, Simd, W};

    /// W doubles in one AVX vector (`__m256d`), with the AVX instructions for each operation
    /// (a compare and a blend for a select).
    ///
    /// **Only inside a function compiled with AVX** (`#[target_feature(enable = "avx2")]`,
    /// entered after a run-time check): its methods are inlined there and their intrinsics
    /// with them; anywhere else they would be calls to AVX code.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Avx(__m256d);

    // SAFETY (every `unsafe` block below): an `Avx` exists only inside functions compiled
    // with AVX, on a CPU that has it (see the type's documentation).
    impl Simd for Avx {
        type Mask = Avx;

        #[inline(always)]
        fn splat(v: f64) -> Self {
            Self(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn from_array(a: [f64; W]) -> Self {
            Self(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; W] {
            let mut a = [0.0; W];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn select(mask: Avx, a: Self, b: Self) -> Self {
            Self(unsafe { _mm256_blendv_pd(b.0, a.0, mask.0) })
        }
        #[inline(always)]
        fn lt(self, other: Self) -> Avx {
            Self(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, other.0) })
        }
        #[inline(always)]
        fn ne(self, other: Self) -> Avx {
            Self(unsafe { _mm256_cmp_pd::<_CMP_NEQ_UQ>(self.0, other.0) })
        }
        /// `vmaxpd(a, b)` is b where either is NaN, so the lanes where b is NaN take a.
        #[inline(always)]
        fn max(self, other: Self) -> Self {
            let m = Self(unsafe { _mm256_max_pd(self.0, other.0) });
            let b_nan = Self(unsafe { _mm256_cmp_pd::<_CMP_UNORD_Q>(other.0, other.0) });
            Self::select(b_nan, self, m)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Self(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn and(a: Avx, b: Avx) -> Avx {
            Self(unsafe { _mm256_and_pd(a.0, b.0) })
        }
        #[inline(always)]
        fn any(mask: Avx) -> bool {
            unsafe { _mm256_movemask_pd(mask.0) != 0 }
        }
    }

    #[inline(always)]
    fn zip(a: Avx, b: Avx, op: Op) -> Avx {
        Avx(unsafe {
            match op {
                Op::Add => _mm256_add_pd(a.0, b.0),
                Op::Sub => _mm256_sub_pd(a.0, b.0),
                Op::Mul => _mm256_mul_pd(a.0, b.0),
                Op::Div => _mm256_div_pd(a.0, b.0),
            }
        })
    }

    #[inline(always)]
    fn neg(a: Avx) -> Avx {
        Avx(unsafe { _mm256_xor_pd(a.0, _mm256_set1_pd(-0.0)) })
    }

    lane_ops!(Avx, zip, neg);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation of `S` gives, in each lane, the bits of the scalar operation, signed
    /// zeros and infinities included (a NaN where the scalar gives a NaN: its sign and
    /// payload differ between the hardware and the compiler's constant folding).
    #[inline(always)]
    fn each_lane_is_the_scalar_operation<S: Simd>() {
        let (x, y) = ([1.5, -0.0, f64::INFINITY, f64::NAN], [3.0, 0.0, 2.0, 1.0]);
        let (a, b) = (S::from_array(x), S::from_array(y));
        let same = |v: S, f: &dyn Fn(usize) -> f64| {
            for l in 0..W {
                let (got, want) = (v.lane(l), f(l));
                assert!(got.to_bits() == want.to_bits() || got.is_nan() && want.is_nan(), "lane {l}: {got} {want}");
            }
        };
        same(a + b, &|l| x[l] + y[l]);
        same(a - b, &|l| x[l] - y[l]);
        same(a * b, &|l| x[l] * y[l]);
        same(a / b, &|l| x[l] / y[l]);
        same(-a, &|l| -x[l]);
        same(a.sqrt(), &|l| x[l].sqrt());
        // (not at -0 against 0: f64::max may return either, and so may the vector max)
        let w = [2.0f64, 5.0, -1.0, 4.0];
        let z = S::from_array(w);
        same(z.max(b), &|l| w[l].max(y[l]));
        same(a.max(z), &|l| x[l].max(w[l]));
        same(z.max(a), &|l| w[l].max(x[l]));
        same(a.abs(), &|l| x[l].abs());
        same(S::from_fn(|l| x[l] * 2.0), &|l| x[l] * 2.0);
        assert_eq!(a.max_lane(), f64::INFINITY);
        assert_eq!(S::from_array([f64::NAN, -3.0, 2.5, f64::NAN]).max_lane(), 2.5);
        assert_eq!(S::splat(f64::NAN).max_lane(), f64::NEG_INFINITY);
        let pick = |m: S::Mask| S::select(m, S::splat(1.0), S::splat(0.0)).to_array();
        assert_eq!(pick(a.lt(b)), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(pick(a.gt(b)), [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(pick(a.ne(b)), [1.0, 0.0, 1.0, 1.0]);
        assert_eq!(pick(a.finite()), [1.0, 1.0, 0.0, 0.0]);
        assert_eq!(pick(S::and(a.ne(b), a.finite())), [1.0, 0.0, 0.0, 0.0]);
        assert!(S::any(a.ne(b)) && !S::any(a.gt(S::splat(f64::INFINITY))));
        same(S::select(a.finite(), a, b), &|l| if l < 2 { x[l] } else { y[l] });
    }

    #[test]
    fn array_lanes_are_scalar_operations() {
        each_lane_is_the_scalar_operation::<Lanes>();
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx_checks() {
        each_lane_is_the_scalar_operation::<Avx>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_lanes_are_scalar_operations() {
        if crate::problem::kernels::avx2_fma() {
            // SAFETY: the CPU has the features.
            unsafe { avx_checks() };
        }
    }
}
