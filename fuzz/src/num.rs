//! Numbers from fuzzer bytes.

use arbitrary::Arbitrary;

/// `lo..=hi` linearly from a `u16`.
pub fn lin(u: u16, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (u as f64 / u16::MAX as f64)
}

/// `lo..=hi` log-uniformly from a `u16` (`lo, hi > 0`).
pub fn log(u: u16, lo: f64, hi: f64) -> f64 {
    lo * (hi / lo).powf(u as f64 / u16::MAX as f64)
}

/// `-1..=1` from an `i16`.
pub fn signed(i: i16) -> f64 {
    i as f64 / -(i16::MIN as f64)
}

/// A parameter: usually drawn from a typical range, sometimes any `f64` bit pattern
/// (NaN, infinities, subnormals, negative values), which validation must refuse or the core
/// must survive.
#[derive(Arbitrary, Clone, Copy, Debug)]
pub enum Num {
    /// From the caller's typical range.
    Typical(u16),
    /// Any bits.
    Raw(f64),
}

impl Num {
    /// Log-uniform in `lo..=hi` (typical) or the raw value.
    pub fn log(self, lo: f64, hi: f64) -> f64 {
        match self {
            Num::Typical(u) => log(u, lo, hi),
            Num::Raw(v) => v,
        }
    }
    /// Linear in `lo..=hi` (typical) or the raw value.
    pub fn lin(self, lo: f64, hi: f64) -> f64 {
        match self {
            Num::Typical(u) => lin(u, lo, hi),
            Num::Raw(v) => v,
        }
    }
}
