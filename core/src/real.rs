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
        libm::sqrtf(self)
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
}

impl Real for f64 {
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
        libm::sqrt(self)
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
    fn floor_i32_rejects_non_finite() {
        assert_eq!(f32::NAN.floor_i32(), None);
        assert_eq!(f64::INFINITY.floor_i32(), None);
        assert_eq!((-0.5f32).floor_i32(), Some(-1));
        assert_eq!(1e30f32.floor_i32(), None);
    }
}
