//! The scalar type the kernel is written in.
//!
//! Every stage function is generic over [`Real`], so the same code runs in `f32` (the product),
//! `f64` (the rounding cross-check used by the tests) and, later, fixed-point or approximate-math
//! backends. The trait asks only for what the equations use: the four operations, comparison,
//! `sqrt`, and conversions for constants and output. Integer powers are written out with
//! [`powi`], never `powf`, so results do not depend on a `pow` implementation.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number type the kernel can compute in.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Send
    + Sync
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Bytes per value, for the memory report.
    const BYTES: usize;
    /// Converts a constant (rounding to nearest).
    fn from_f64(v: f64) -> Self;
    /// Converts for output.
    fn to_f64(self) -> f64;
    /// Square root (libm, correctly rounded for the IEEE types).
    fn sqrt(self) -> Self;
    /// `true` unless NaN or infinite.
    fn is_finite(self) -> bool;
    /// The bit pattern hashed by the state digest; every NaN hashes as the same canonical NaN,
    /// because x86 and ARM produce different NaN payloads.
    fn digest_bits(self) -> u64;
    /// `floor(self)` as an `i32`, or `None` when not finite or out of `i32` range.
    fn floor_i32(self) -> Option<i32>;
    /// [`Real::floor_i32`] of a value known to be `>= 0`: there it is the truncation, which
    /// needs no rounding call.
    #[inline(always)]
    fn floor_nonneg_i32(self) -> Option<i32> {
        self.floor_i32()
    }
    /// The exact bit pattern (NaN payloads included), for checkpoints.
    fn to_bits64(self) -> u64;
    /// Inverse of [`Real::to_bits64`].
    fn from_bits64(bits: u64) -> Self;

    /// Absolute value.
    #[inline(always)]
    fn abs(self) -> Self {
        if self < Self::ZERO {
            -self
        } else {
            self
        }
    }
    /// The larger of two values (`self` when either is NaN).
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if o > self {
            o
        } else {
            self
        }
    }
    /// The smaller of two values (`self` when either is NaN).
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if o < self {
            o
        } else {
            self
        }
    }
}

/// `x^n` by repeated squaring; the sequence of multiplications depends only on `n`.
#[inline]
pub fn powi<R: Real>(x: R, n: u32) -> R {
    let mut result = R::ONE;
    let mut base = x;
    let mut e = n;
    while e > 0 {
        if e & 1 == 1 {
            result *= base;
        }
        e >>= 1;
        if e > 0 {
            base *= base;
        }
    }
    result
}

impl Real for f32 {
    fn to_bits64(self) -> u64 {
        self.to_bits() as u64
    }
    fn from_bits64(bits: u64) -> Self {
        f32::from_bits(bits as u32)
    }
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const BYTES: usize = 4;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        #[cfg(feature = "std")]
        return f32::sqrt(self);
        #[cfg(not(feature = "std"))]
        return libm::sqrtf(self);
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn digest_bits(self) -> u64 {
        if self.is_nan() {
            0x7fc0_0000
        } else {
            self.to_bits() as u64
        }
    }
    #[inline(always)]
    fn floor_i32(self) -> Option<i32> {
        let f = libm::floorf(self);
        if (-2_147_483_648.0..2_147_483_648.0).contains(&f) {
            Some(f as i32)
        } else {
            None
        }
    }
    #[inline(always)]
    fn floor_nonneg_i32(self) -> Option<i32> {
        // for 0 <= x < 2^31 the truncation `as` does is the floor (NaN fails the range test)
        if (0.0..2_147_483_648.0).contains(&self) {
            Some(self as i32)
        } else {
            self.floor_i32()
        }
    }
}

impl Real for f64 {
    fn to_bits64(self) -> u64 {
        self.to_bits()
    }
    fn from_bits64(bits: u64) -> Self {
        f64::from_bits(bits)
    }
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const BYTES: usize = 8;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        #[cfg(feature = "std")]
        return f64::sqrt(self);
        #[cfg(not(feature = "std"))]
        return libm::sqrt(self);
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn digest_bits(self) -> u64 {
        if self.is_nan() {
            0x7ff8_0000_0000_0000
        } else {
            self.to_bits()
        }
    }
    #[inline(always)]
    fn floor_i32(self) -> Option<i32> {
        let f = libm::floor(self);
        if (-2_147_483_648.0..2_147_483_648.0).contains(&f) {
            Some(f as i32)
        } else {
            None
        }
    }
    #[inline(always)]
    fn floor_nonneg_i32(self) -> Option<i32> {
        // for 0 <= x < 2^31 the truncation `as` does is the floor (NaN fails the range test)
        if (0.0..2_147_483_648.0).contains(&self) {
            Some(self as i32)
        } else {
            self.floor_i32()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powi_matches_repeated_multiplication() {
        for n in 0..16u32 {
            let mut expect = 1.0f64;
            for _ in 0..n {
                expect *= 1.1;
            }
            let got = powi(1.1f64, n);
            assert!((got - expect).abs() <= 1e-12 * expect, "n={n}");
        }
        assert_eq!(powi(2.0f32, 10), 1024.0);
    }

    #[test]
    fn nan_digest_is_canonical() {
        let a = f32::from_bits(0xffc0_0000);
        let b = f32::from_bits(0x7fc0_0000);
        assert_eq!(a.digest_bits(), b.digest_bits());
    }

    #[test]
    fn floor_nonneg_i32_is_floor_i32() {
        let special = [0.0f64, -0.0, 0.5, 0.999_999_9, 1.0, 7.25, 2_147_483_520.0, 2_147_483_648.0, 3e9, f64::NAN, f64::INFINITY];
        for x in special.into_iter().chain((0..100_000).map(|k| k as f64 * 0.013_7)) {
            assert_eq!((x as f32).floor_nonneg_i32(), (x as f32).floor_i32(), "{x}");
            assert_eq!(x.floor_nonneg_i32(), x.floor_i32(), "{x}");
        }
    }

    #[test]
    fn floor_i32_rejects_non_finite() {
        assert_eq!(f32::NAN.floor_i32(), None);
        assert_eq!(f64::INFINITY.floor_i32(), None);
        assert_eq!((-0.5f32).floor_i32(), Some(-1));
        assert_eq!(1e30f32.floor_i32(), None);
    }
}

/// Implements the arithmetic operator traits for a newtype over a scalar, through `$op`.
#[cfg(any(feature = "micromath", feature = "fixed"))]
macro_rules! newtype_ops {
    ($t:ident, $add:expr, $sub:expr, $mul:expr, $div:expr, $neg:expr) => {
        impl Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, o: $t) -> $t {
                $t(($add)(self.0, o.0))
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, o: $t) -> $t {
                $t(($sub)(self.0, o.0))
            }
        }
        impl Mul for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, o: $t) -> $t {
                $t(($mul)(self.0, o.0))
            }
        }
        impl Div for $t {
            type Output = $t;
            #[inline(always)]
            fn div(self, o: $t) -> $t {
                $t(($div)(self.0, o.0))
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                $t(($neg)(self.0))
            }
        }
        impl AddAssign for $t {
            #[inline(always)]
            fn add_assign(&mut self, o: $t) {
                *self = *self + o;
            }
        }
        impl SubAssign for $t {
            #[inline(always)]
            fn sub_assign(&mut self, o: $t) {
                *self = *self - o;
            }
        }
        impl MulAssign for $t {
            #[inline(always)]
            fn mul_assign(&mut self, o: $t) {
                *self = *self * o;
            }
        }
    };
}

/// `f32` whose square root is micromath's fast approximation instead of libm's correctly
/// rounded one (feature `micromath`). Everything else is plain f32 arithmetic.
#[cfg(feature = "micromath")]
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct Approx32(pub f32);

#[cfg(feature = "micromath")]
newtype_ops!(Approx32, |a: f32, b: f32| a + b, |a: f32, b: f32| a - b, |a: f32, b: f32| a * b, |a: f32, b: f32| a / b, |a: f32| -a);

#[cfg(feature = "micromath")]
impl Real for Approx32 {
    fn to_bits64(self) -> u64 {
        self.0.to_bits() as u64
    }
    fn from_bits64(bits: u64) -> Self {
        Approx32(f32::from_bits(bits as u32))
    }
    const ZERO: Self = Approx32(0.0);
    const ONE: Self = Approx32(1.0);
    const BYTES: usize = 4;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        Approx32(v as f32)
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self.0 as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Approx32(micromath::F32Ext::sqrt(self.0))
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        self.0.is_finite()
    }
    #[inline(always)]
    fn digest_bits(self) -> u64 {
        self.0.digest_bits()
    }
    #[inline(always)]
    fn floor_i32(self) -> Option<i32> {
        self.0.floor_i32()
    }
}

/// I32F32 fixed point (feature `fixed`): 32 integer and 32 fraction bits, range ±2.1e9,
/// resolution 2.3e-10. Arithmetic saturates instead of wrapping or panicking, division by zero
/// gives the saturated value of the dividend's sign, and a saturated value counts as
/// non-finite, so an overflow shows in the step report like an IEEE infinity. A scene must be
/// non-dimensionalised so its values fit (the host scales lengths by h, velocities by a
/// reference speed and masses by ρ0 dx²).
#[cfg(feature = "fixed")]
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct Fix(pub fixed::types::I32F32);

#[cfg(feature = "fixed")]
mod fix_ops {
    use fixed::types::I32F32;

    pub(super) fn div(a: I32F32, b: I32F32) -> I32F32 {
        match a.checked_div(b) {
            Some(q) => q,
            None => {
                if (a < I32F32::ZERO) != (b < I32F32::ZERO) {
                    I32F32::MIN
                } else {
                    I32F32::MAX
                }
            }
        }
    }
}

#[cfg(feature = "fixed")]
newtype_ops!(
    Fix,
    |a: fixed::types::I32F32, b| a.saturating_add(b),
    |a: fixed::types::I32F32, b| a.saturating_sub(b),
    |a: fixed::types::I32F32, b| a.saturating_mul(b),
    fix_ops::div,
    |a: fixed::types::I32F32| a.saturating_neg()
);

#[cfg(feature = "fixed")]
impl Real for Fix {
    fn to_bits64(self) -> u64 {
        self.0.to_bits() as u64
    }
    fn from_bits64(bits: u64) -> Self {
        Fix(fixed::types::I32F32::from_bits(bits as i64))
    }
    const ZERO: Self = Fix(fixed::types::I32F32::ZERO);
    const ONE: Self = Fix(fixed::types::I32F32::ONE);
    const BYTES: usize = 8;
    fn from_f64(v: f64) -> Self {
        if v.is_nan() {
            Fix(fixed::types::I32F32::ZERO)
        } else {
            Fix(fixed::types::I32F32::saturating_from_num(v))
        }
    }
    fn to_f64(self) -> f64 {
        self.0.to_num::<f64>()
    }
    fn sqrt(self) -> Self {
        if self.0 <= fixed::types::I32F32::ZERO {
            Fix(fixed::types::I32F32::ZERO)
        } else {
            Fix(self.0.sqrt())
        }
    }
    fn is_finite(self) -> bool {
        self.0 != fixed::types::I32F32::MAX && self.0 != fixed::types::I32F32::MIN
    }
    fn digest_bits(self) -> u64 {
        self.0.to_bits() as u64
    }
    fn floor_i32(self) -> Option<i32> {
        let f = self.0.floor().to_num::<i64>();
        i32::try_from(f).ok()
    }
}

#[cfg(all(test, feature = "fixed"))]
mod fixed_tests {
    use super::*;

    #[test]
    fn saturates_instead_of_panicking() {
        let big = Fix::from_f64(2.0e9);
        assert!(!(big * big).is_finite());
        assert!(!(Fix::ONE / Fix::ZERO).is_finite());
        assert_eq!(Fix::from_f64(f64::NAN), Fix::ZERO);
        assert!((Fix::from_f64(2.0).sqrt().to_f64() - core::f64::consts::SQRT_2).abs() < 1e-9);
        assert_eq!(Fix::from_f64(-1.5).floor_i32(), Some(-2));
    }
}

#[cfg(all(test, feature = "micromath"))]
mod micromath_tests {
    use super::*;

    #[test]
    fn approximate_sqrt_is_used() {
        let r = Approx32(2.0).sqrt().0;
        assert!((r - core::f32::consts::SQRT_2).abs() < 0.1, "{r}");
    }
}
