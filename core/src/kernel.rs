//! Smoothing kernels (2-D).
//!
//! Each kernel is a zero-sized type implementing [`Kernel`]; a scene picks one with
//! [`KernelKind`] and the step is monomorphised for it, so the pair loops contain no dispatch.
//! A kernel is evaluated on `q = r/h` with constants precomputed per scene in
//! [`KernelConsts`], so the inner loop has no division and no `powf`.
//!
//! Gradients follow the paper's Eq. 6: `∇_i W_ij = (x_ij / r_ij) dW/dr`, defined as 0 at
//! `r_ij = 0` (every `dW/dr` below vanishes at `q = 0`, and the pair code multiplies by
//! `1/r` only when `r > 0`).

use crate::real::Real;

/// π, for the normalisations.
const PI: f64 = core::f64::consts::PI;

/// A 2-D smoothing kernel `W(r, h)`.
pub trait Kernel {
    /// Support radius in units of h.
    const SUPPORT: f64;
    /// 2-D normalisation `a_2` times `h²`.
    const NORM_H2: f64;
    /// `(W, dW/dq)` divided by the normalisation, at `q = r/h`; both 0 for `q >= SUPPORT`.
    fn shape<R: Real>(q: R) -> (R, R);
}

/// Quintic spline of Morris (1997), the paper's Eq. 7, support 3h, `a_2 = 7/(478 π h²)`.
///
/// `W = a_2 [(3-q)^5 - 6(2-q)^5 + 15(1-q)^5]`, the last terms dropping out for `q >= 1` and
/// `q >= 2`. The paper prints the 1-D factor as `120/h`; it must be `1/(120 h)` for the
/// kernel to integrate to 1, and the paper's "κ = 2" is the cubic spline's support, not this
/// kernel's (SPEC §1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Quintic;

impl Kernel for Quintic {
    const SUPPORT: f64 = 3.0;
    const NORM_H2: f64 = 7.0 / (478.0 * PI);
    #[inline(always)]
    fn shape<R: Real>(q: R) -> (R, R) {
        let one = R::ONE;
        let two = R::from_f64(2.0);
        let three = R::from_f64(3.0);
        // branch-free: a term whose factor would be negative is a select of +0, and adding or
        // subtracting +0 leaves a non-zero value's bits unchanged (the partial sums here are
        // never zero for q < 3), so this has the bits of the three-piece form with branches
        let a = three - q;
        let b = if q < two { two - q } else { R::ZERO };
        let c = if q < one { one - q } else { R::ZERO };
        let (a2, b2, c2) = (a * a, b * b, c * c);
        let (a4, b4, c4) = (a2 * a2, b2 * b2, c2 * c2);
        let mut w = a4 * a;
        let mut dw = R::from_f64(-5.0) * a4;
        w -= R::from_f64(6.0) * b4 * b;
        dw += R::from_f64(30.0) * b4;
        w += R::from_f64(15.0) * c4 * c;
        dw -= R::from_f64(75.0) * c4;
        // `q >= 3` (not `q < 3`) so that a NaN distance stays NaN
        if q >= three {
            (R::ZERO, R::ZERO)
        } else {
            (w, dw)
        }
    }
}

/// Cubic spline of Monaghan & Lattanzio (1985), support 2h, `a_2 = 15/(7 π h²)`, in the
/// form of Liu & Liu (2003) (`skf = 1`): `2/3 - q² + q³/2` for `q < 1`, `(2-q)³/6` for
/// `1 <= q < 2`.
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const SUPPORT: f64 = 2.0;
    const NORM_H2: f64 = 15.0 / (7.0 * PI);
    #[inline(always)]
    fn shape<R: Real>(q: R) -> (R, R) {
        let two = R::from_f64(2.0);
        let half = R::from_f64(0.5);
        // both pieces, then selects (no branch in a pair loop)
        let b = two - q;
        let outer = (b * b * b * R::from_f64(1.0 / 6.0), -(b * b) * half);
        let q2 = q * q;
        let inner = (
            R::from_f64(2.0 / 3.0) - q2 + half * q2 * q,
            R::from_f64(-2.0) * q + R::from_f64(1.5) * q2,
        );
        let piece = if q >= R::ONE { outer } else { inner };
        if q >= two {
            (R::ZERO, R::ZERO)
        } else {
            piece
        }
    }
}

/// Wendland C2 (Wendland 1995), 2-D, support 2h, `a_2 = 7/(4 π h²)`:
/// `W = a_2 (1 - q/2)^4 (2q + 1)`, `dW/dq = -5 a_2 q (1 - q/2)^3`.
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const SUPPORT: f64 = 2.0;
    const NORM_H2: f64 = 7.0 / (4.0 * PI);
    #[inline(always)]
    fn shape<R: Real>(q: R) -> (R, R) {
        let two = R::from_f64(2.0);
        let a = R::ONE - R::from_f64(0.5) * q;
        let a3 = a * a * a;
        let v = (a3 * a * (two * q + R::ONE), R::from_f64(-5.0) * q * a3);
        if q >= two {
            (R::ZERO, R::ZERO)
        } else {
            v
        }
    }
}

/// The kernel a scene asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum KernelKind {
    /// [`Quintic`] (the paper's).
    #[default]
    Quintic,
    /// [`CubicSpline`] (Liu & Liu's).
    CubicSpline,
    /// [`WendlandC2`].
    WendlandC2,
}

impl KernelKind {
    /// Support radius in units of h.
    pub const fn support(self) -> f64 {
        match self {
            KernelKind::Quintic => Quintic::SUPPORT,
            KernelKind::CubicSpline => CubicSpline::SUPPORT,
            KernelKind::WendlandC2 => WendlandC2::SUPPORT,
        }
    }
}

/// Per-scene kernel constants, so that evaluation needs no division.
#[derive(Clone, Copy, Debug, Default)]
pub struct KernelConsts<R> {
    /// `1/h`.
    pub inv_h: R,
    /// `a_2 = NORM_H2 / h²`.
    pub norm: R,
    /// `a_2 / h`, the factor of `dW/dq` giving `dW/dr`.
    pub norm_dr: R,
    /// Support radius `κ h`.
    pub support: R,
    /// `(κ h)²`.
    pub support2: R,
}

impl<R: Real> KernelConsts<R> {
    /// Constants of kernel `K` at smoothing length `h`.
    pub fn new<K: Kernel>(h: f64) -> Self {
        let norm = K::NORM_H2 / (h * h);
        let support = K::SUPPORT * h;
        Self {
            inv_h: R::from_f64(1.0 / h),
            norm: R::from_f64(norm),
            norm_dr: R::from_f64(norm / h),
            support: R::from_f64(support),
            support2: R::from_f64(support * support),
        }
    }

    /// `(W(r), dW/dr(r))`.
    #[inline(always)]
    pub fn eval<K: Kernel>(&self, r: R) -> (R, R) {
        let (w, dw) = K::shape(r * self.inv_h);
        (w * self.norm, dw * self.norm_dr)
    }
}

/// `W(r, h)` and `dW/dr` in `f64` for the host (interpolation, probes).
pub fn eval_f64(kind: KernelKind, r: f64, h: f64) -> (f64, f64) {
    match kind {
        KernelKind::Quintic => KernelConsts::<f64>::new::<Quintic>(h).eval::<Quintic>(r),
        KernelKind::CubicSpline => {
            KernelConsts::<f64>::new::<CubicSpline>(h).eval::<CubicSpline>(r)
        }
        KernelKind::WendlandC2 => KernelConsts::<f64>::new::<WendlandC2>(h).eval::<WendlandC2>(r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sums over a lattice of spacing `dx` around the origin: ∫W, ∫x W, ∫x ∂W/∂x, ∫y ∂W/∂x.
    fn moments<K: Kernel>(h: f64, dx: f64) -> [f64; 4] {
        let k = KernelConsts::<f64>::new::<K>(h);
        let n = (K::SUPPORT * h / dx).ceil() as i64 + 1;
        let mut m = [0.0; 4];
        for i in -n..=n {
            for j in -n..=n {
                // offset lattice so that no point sits exactly on r = 0 bias
                let x = (i as f64 + 0.5) * dx;
                let y = (j as f64 + 0.5) * dx;
                let r = (x * x + y * y).sqrt();
                let (w, dw) = k.eval::<K>(r);
                let dwdx = if r > 0.0 { x / r * dw } else { 0.0 };
                let a = dx * dx;
                m[0] += w * a;
                m[1] += x * w * a;
                m[2] += x * dwdx * a;
                m[3] += y * dwdx * a;
            }
        }
        m
    }

    fn check_moments<K: Kernel>() {
        let m = moments::<K>(1.0, 0.01);
        assert!((m[0] - 1.0).abs() < 1e-4, "integral {}", m[0]);
        assert!(m[1].abs() < 1e-9, "first moment {}", m[1]);
        assert!((m[2] + 1.0).abs() < 1e-4, "x dW/dx {}", m[2]);
        assert!(m[3].abs() < 1e-9, "y dW/dx {}", m[3]);
        // zero at and beyond the support, continuous up to it
        let k = KernelConsts::<f64>::new::<K>(1.0);
        assert_eq!(k.eval::<K>(K::SUPPORT), (0.0, 0.0));
        assert_eq!(k.eval::<K>(K::SUPPORT + 0.5), (0.0, 0.0));
        let (w, dw) = k.eval::<K>(K::SUPPORT - 1e-6);
        assert!(w.abs() < 1e-9 && dw.abs() < 1e-6);
        assert_eq!(k.eval::<K>(0.0).1, 0.0);
    }

    #[test]
    fn quintic_moments() {
        check_moments::<Quintic>();
    }
    #[test]
    fn cubic_moments() {
        check_moments::<CubicSpline>();
    }
    #[test]
    fn wendland_moments() {
        check_moments::<WendlandC2>();
    }

    #[test]
    fn derivative_matches_finite_difference() {
        fn fd<K: Kernel>() {
            let k = KernelConsts::<f64>::new::<K>(1.3);
            let mut r = 0.05;
            while r < K::SUPPORT * 1.3 {
                let e = 1e-6;
                let num = (k.eval::<K>(r + e).0 - k.eval::<K>(r - e).0) / (2.0 * e);
                let ana = k.eval::<K>(r).1;
                assert!(
                    (num - ana).abs() < 1e-6 * (1.0 + ana.abs()),
                    "r={r} {num} {ana}"
                );
                r += 0.0371;
            }
        }
        fd::<Quintic>();
        fd::<CubicSpline>();
        fd::<WendlandC2>();
    }

    #[test]
    fn f32_and_f64_agree() {
        let k32 = KernelConsts::<f32>::new::<Quintic>(2.5e-5);
        let k64 = KernelConsts::<f64>::new::<Quintic>(2.5e-5);
        for i in 0..100 {
            let r = i as f64 * 7.5e-5 / 100.0;
            let (w32, _) = k32.eval::<Quintic>(r as f32);
            let (w64, _) = k64.eval::<Quintic>(r);
            assert!(((w32 as f64) - w64).abs() <= 1e-5 * k64.eval::<Quintic>(0.0).0);
        }
    }

    /// The kernels' branch-free forms have the bits of the piecewise forms with branches.
    #[test]
    fn branch_free_shapes_have_the_bits_of_the_piecewise_forms() {
        fn quintic<R: Real>(q: R) -> (R, R) {
            let (one, two, three) = (R::ONE, R::from_f64(2.0), R::from_f64(3.0));
            if q >= three {
                return (R::ZERO, R::ZERO);
            }
            let a = three - q;
            let a4 = (a * a) * (a * a);
            let mut w = a4 * a;
            let mut dw = R::from_f64(-5.0) * a4;
            if q < two {
                let b = two - q;
                let b4 = (b * b) * (b * b);
                w -= R::from_f64(6.0) * b4 * b;
                dw += R::from_f64(30.0) * b4;
                if q < one {
                    let c = one - q;
                    let c4 = (c * c) * (c * c);
                    w += R::from_f64(15.0) * c4 * c;
                    dw -= R::from_f64(75.0) * c4;
                }
            }
            (w, dw)
        }
        fn cubic<R: Real>(q: R) -> (R, R) {
            let (two, half) = (R::from_f64(2.0), R::from_f64(0.5));
            if q >= two {
                (R::ZERO, R::ZERO)
            } else if q >= R::ONE {
                let b = two - q;
                (b * b * b * R::from_f64(1.0 / 6.0), -(b * b) * half)
            } else {
                let q2 = q * q;
                (R::from_f64(2.0 / 3.0) - q2 + half * q2 * q, R::from_f64(-2.0) * q + R::from_f64(1.5) * q2)
            }
        }
        fn wendland<R: Real>(q: R) -> (R, R) {
            let two = R::from_f64(2.0);
            if q >= two {
                return (R::ZERO, R::ZERO);
            }
            let a = R::ONE - R::from_f64(0.5) * q;
            let a3 = a * a * a;
            (a3 * a * (two * q + R::ONE), R::from_f64(-5.0) * q * a3)
        }
        fn same<R: Real>(q: R) {
            let b = |(w, d): (R, R)| (w.to_bits64(), d.to_bits64());
            assert_eq!(b(Quintic::shape(q)), b(quintic(q)), "quintic at {q:?}");
            assert_eq!(b(CubicSpline::shape(q)), b(cubic(q)), "cubic at {q:?}");
            assert_eq!(b(WendlandC2::shape(q)), b(wendland(q)), "wendland at {q:?}");
        }
        // every f32 from 0 to 3.25 in steps of 2^-20 (the breaks 1, 2, 3 are on this grid),
        // and the f32 neighbours of each break
        let mut q = 0.0f32;
        while q < 3.25 {
            same(q);
            same(q as f64);
            q += 1.0 / 1048576.0;
        }
        for brk in [1.0f32, 2.0, 3.0] {
            let mut lo = brk;
            let mut hi = brk;
            for _ in 0..64 {
                lo = f32::from_bits(lo.to_bits() - 1);
                hi = f32::from_bits(hi.to_bits() + 1);
                same(lo);
                same(hi);
            }
        }
        same(f32::INFINITY);
        same(0.0f64);
    }
}
