//! Batched fast Fourier and sine transforms for the grid reference solvers.
//!
//! The transforms work on *batches*: `lanes` independent sequences of the same length stored
//! interleaved, element `p` of lane `l` at index `p * lanes + l`. Every butterfly then runs over
//! a contiguous run of `lanes` numbers, which the compiler vectorises; on a row-major grid the
//! lanes are the grid columns and the transform runs along the rows (the y direction).
//!
//! Lengths that are powers of two use an iterative radix-2 transform; any other length uses
//! Bluestein's chirp-z algorithm on top of a radix-2 transform, so every length is `O(m log m)`.

use std::f64::consts::PI;

/// A batched in-place complex DFT, `X_k = Σ_p x_p exp(-2πi p k / len)`, split real/imaginary storage.
#[derive(Clone, Debug)]
pub(crate) struct BatchFft {
    len: usize,
    plan: Plan,
}

#[derive(Clone, Debug)]
enum Plan {
    Radix2(Radix2),
    Bluestein(Box<Bluestein>),
}

/// Twiddles and bit-reversal permutation of a power-of-two length.
#[derive(Clone, Debug)]
struct Radix2 {
    len: usize,
    /// `exp(-2πi j / len)` for `j < len / 2`.
    tw_re: Vec<f64>,
    tw_im: Vec<f64>,
    bitrev: Vec<usize>,
}

/// Chirp-z plan for an arbitrary length `len` using a power-of-two convolution of length `inner.len`.
#[derive(Clone, Debug)]
struct Bluestein {
    inner: Radix2,
    /// `exp(-iπ p² / len)` for `p < len`.
    chirp_re: Vec<f64>,
    chirp_im: Vec<f64>,
    /// DFT of the convolution kernel `conj(chirp)`, wrapped to the inner length, divided by that length.
    kern_re: Vec<f64>,
    kern_im: Vec<f64>,
    /// Scratch, `inner.len * lanes` numbers, grown on demand.
    work_re: Vec<f64>,
    work_im: Vec<f64>,
}

impl Radix2 {
    fn new(len: usize) -> Self {
        debug_assert!(len.is_power_of_two());
        let half = len / 2;
        let mut tw_re = Vec::with_capacity(half);
        let mut tw_im = Vec::with_capacity(half);
        for j in 0..half {
            let a = -2.0 * PI * j as f64 / len as f64;
            tw_re.push(a.cos());
            tw_im.push(a.sin());
        }
        let bits = len.trailing_zeros();
        let bitrev = (0..len)
            .map(|p| {
                if bits == 0 {
                    0
                } else {
                    p.reverse_bits() >> (usize::BITS - bits)
                }
            })
            .collect();
        Radix2 {
            len,
            tw_re,
            tw_im,
            bitrev,
        }
    }

    /// Forward transform of `lanes` interleaved sequences held in `re`, `im` (`len * lanes` each).
    fn run(&self, re: &mut [f64], im: &mut [f64], lanes: usize) {
        let n = self.len;
        if n < 2 || lanes == 0 {
            return;
        }
        for p in 0..n {
            let q = self.bitrev[p];
            if q > p {
                swap_rows(re, p, q, lanes);
                swap_rows(im, p, q, lanes);
            }
        }
        let mut half = 1;
        while half < n {
            let stride = n / (2 * half);
            for start in (0..n).step_by(2 * half) {
                for k in 0..half {
                    let wr = self.tw_re[k * stride];
                    let wi = self.tw_im[k * stride];
                    let p = start + k;
                    let q = p + half;
                    let (re_lo, re_hi) = re.split_at_mut(q * lanes);
                    let (im_lo, im_hi) = im.split_at_mut(q * lanes);
                    let ap = &mut re_lo[p * lanes..(p + 1) * lanes];
                    let bp = &mut im_lo[p * lanes..(p + 1) * lanes];
                    let aq = &mut re_hi[..lanes];
                    let bq = &mut im_hi[..lanes];
                    if k == 0 {
                        for (((xr, xi), yr), yi) in ap
                            .iter_mut()
                            .zip(bp.iter_mut())
                            .zip(aq.iter_mut())
                            .zip(bq.iter_mut())
                        {
                            let (tr, ti) = (*yr, *yi);
                            *yr = *xr - tr;
                            *yi = *xi - ti;
                            *xr += tr;
                            *xi += ti;
                        }
                    } else {
                        for (((xr, xi), yr), yi) in ap
                            .iter_mut()
                            .zip(bp.iter_mut())
                            .zip(aq.iter_mut())
                            .zip(bq.iter_mut())
                        {
                            let tr = wr * *yr - wi * *yi;
                            let ti = wr * *yi + wi * *yr;
                            *yr = *xr - tr;
                            *yi = *xi - ti;
                            *xr += tr;
                            *xi += ti;
                        }
                    }
                }
            }
            half *= 2;
        }
    }
}

fn swap_rows(a: &mut [f64], p: usize, q: usize, lanes: usize) {
    let (lo, hi) = a.split_at_mut(q * lanes);
    lo[p * lanes..(p + 1) * lanes].swap_with_slice(&mut hi[..lanes]);
}

impl BatchFft {
    /// A plan for sequences of length `len` (any `len >= 1`).
    pub(crate) fn new(len: usize) -> Self {
        let len = len.max(1);
        let plan = if len.is_power_of_two() {
            Plan::Radix2(Radix2::new(len))
        } else {
            let inner_len = (2 * len - 1).next_power_of_two();
            let inner = Radix2::new(inner_len);
            let mut chirp_re = Vec::with_capacity(len);
            let mut chirp_im = Vec::with_capacity(len);
            let two_len = 2 * len as u128;
            for p in 0..len {
                // p² mod 2·len keeps the angle small and exact for large p.
                let sq = ((p as u128 * p as u128) % two_len) as f64;
                let a = -PI * sq / len as f64;
                chirp_re.push(a.cos());
                chirp_im.push(a.sin());
            }
            let mut kern_re = vec![0.0; inner_len];
            let mut kern_im = vec![0.0; inner_len];
            for p in 0..len {
                kern_re[p] = chirp_re[p];
                kern_im[p] = -chirp_im[p];
                if p > 0 {
                    kern_re[inner_len - p] = chirp_re[p];
                    kern_im[inner_len - p] = -chirp_im[p];
                }
            }
            inner.run(&mut kern_re, &mut kern_im, 1);
            let scale = 1.0 / inner_len as f64;
            kern_re.iter_mut().for_each(|x| *x *= scale);
            kern_im.iter_mut().for_each(|x| *x *= scale);
            Plan::Bluestein(Box::new(Bluestein {
                inner,
                chirp_re,
                chirp_im,
                kern_re,
                kern_im,
                work_re: Vec::new(),
                work_im: Vec::new(),
            }))
        };
        BatchFft { len, plan }
    }

    /// The sequence length.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// In-place forward DFT of `lanes` interleaved sequences; `re` and `im` hold `len * lanes` numbers.
    pub(crate) fn forward(&mut self, re: &mut [f64], im: &mut [f64], lanes: usize) {
        debug_assert!(re.len() >= self.len * lanes && im.len() >= self.len * lanes);
        match &mut self.plan {
            Plan::Radix2(r) => r.run(re, im, lanes),
            Plan::Bluestein(b) => b.run(self.len, re, im, lanes),
        }
    }
}

impl Bluestein {
    fn run(&mut self, len: usize, re: &mut [f64], im: &mut [f64], lanes: usize) {
        let m = self.inner.len;
        let size = m * lanes;
        self.work_re.clear();
        self.work_re.resize(size, 0.0);
        self.work_im.clear();
        self.work_im.resize(size, 0.0);
        // a_p = x_p · chirp_p
        for p in 0..len {
            let (cr, ci) = (self.chirp_re[p], self.chirp_im[p]);
            let src = p * lanes..(p + 1) * lanes;
            let (xr, xi) = (&re[src.clone()], &im[src.clone()]);
            let (wr, wi) = (&mut self.work_re[src.clone()], &mut self.work_im[src]);
            for (((a, b), x), y) in wr.iter_mut().zip(wi.iter_mut()).zip(xr).zip(xi) {
                *a = x * cr - y * ci;
                *b = x * ci + y * cr;
            }
        }
        self.inner.run(&mut self.work_re, &mut self.work_im, lanes);
        // Multiply by the kernel's DFT and conjugate, so that a second forward transform
        // followed by a conjugation is the inverse transform (the 1/m is in the kernel).
        for p in 0..m {
            let (kr, ki) = (self.kern_re[p], self.kern_im[p]);
            let r = p * lanes..(p + 1) * lanes;
            let (wr, wi) = (&mut self.work_re[r.clone()], &mut self.work_im[r]);
            for (a, b) in wr.iter_mut().zip(wi.iter_mut()) {
                let (x, y) = (*a, *b);
                *a = x * kr - y * ki;
                *b = -(x * ki + y * kr);
            }
        }
        self.inner.run(&mut self.work_re, &mut self.work_im, lanes);
        // X_k = chirp_k · conj(work_k)
        for p in 0..len {
            let (cr, ci) = (self.chirp_re[p], self.chirp_im[p]);
            let r = p * lanes..(p + 1) * lanes;
            let (wr, wi) = (&self.work_re[r.clone()], &self.work_im[r.clone()]);
            let (xr, xi) = (&mut re[r.clone()], &mut im[r]);
            for (((a, b), x), y) in xr.iter_mut().zip(xi.iter_mut()).zip(wr).zip(wi) {
                let (cx, cy) = (*x, -*y);
                *a = cx * cr - cy * ci;
                *b = cx * ci + cy * cr;
            }
        }
    }
}

/// Batched discrete sine transform of type I along the rows of a row-major block:
/// `S_k = Σ_{j=1}^{m} x_j sin(π j k / (m + 1))` for `k = 1..=m`, applied to every row of `m`
/// contiguous numbers.
///
/// DST-I is its own inverse up to the factor `2 / (m + 1)`. Two real rows share one complex
/// transform of length `2 (m + 1)` (one as the real, one as the imaginary part of an odd
/// sequence); the rows are the lanes of the batched FFT, so packing transposes the block.
#[derive(Clone, Debug)]
pub(crate) struct SineTransform {
    m: usize,
    rows: usize,
    lanes: usize,
    fft: BatchFft,
    re: Vec<f64>,
    im: Vec<f64>,
}

impl SineTransform {
    /// A transform of `rows` rows of `m` numbers each (`m >= 1`).
    pub(crate) fn new(m: usize, rows: usize) -> Self {
        let lanes = rows.div_ceil(2);
        let fft = BatchFft::new(2 * (m + 1));
        let size = fft.len() * lanes;
        SineTransform {
            m,
            rows,
            lanes,
            fft,
            re: vec![0.0; size],
            im: vec![0.0; size],
        }
    }

    /// Transforms every row of `data` (`rows * m` numbers, row-major) in place.
    pub(crate) fn apply(&mut self, data: &mut [f64]) {
        let (m, rows, lanes) = (self.m, self.rows, self.lanes);
        debug_assert_eq!(data.len(), m * rows);
        let len = 2 * (m + 1);
        // Entries 0 and m + 1 of the odd extension are zero; all others are written below,
        // except the imaginary part of an unpaired last row.
        self.re[..lanes].iter_mut().for_each(|x| *x = 0.0);
        self.im[..lanes].iter_mut().for_each(|x| *x = 0.0);
        self.re[(m + 1) * lanes..(m + 2) * lanes]
            .iter_mut()
            .for_each(|x| *x = 0.0);
        self.im[(m + 1) * lanes..(m + 2) * lanes]
            .iter_mut()
            .for_each(|x| *x = 0.0);
        if rows % 2 == 1 {
            for p in 0..len {
                self.im[p * lanes + lanes - 1] = 0.0;
            }
        }
        // Pack (a transpose), in blocks of BLOCK lanes so that each write fills cache lines.
        for l0 in (0..lanes).step_by(BLOCK) {
            let l1 = (l0 + BLOCK).min(lanes);
            for i in 0..m {
                let (lo, hi) = ((i + 1) * lanes, (len - 1 - i) * lanes);
                for l in l0..l1 {
                    let a = data[2 * l * m + i];
                    self.re[lo + l] = a;
                    self.re[hi + l] = -a;
                    if 2 * l + 1 < rows {
                        let b = data[(2 * l + 1) * m + i];
                        self.im[lo + l] = b;
                        self.im[hi + l] = -b;
                    }
                }
            }
        }
        self.fft.forward(&mut self.re, &mut self.im, lanes);
        // For a real odd sequence a, DFT(a)_k = -2i S_k; so with z = a + i b,
        // Z_k = 2 Sb_k - 2i Sa_k.
        for l0 in (0..lanes).step_by(BLOCK) {
            let l1 = (l0 + BLOCK).min(lanes);
            for k in 0..m {
                let src = (k + 1) * lanes;
                for l in l0..l1 {
                    data[2 * l * m + k] = -0.5 * self.im[src + l];
                    if 2 * l + 1 < rows {
                        data[(2 * l + 1) * m + k] = 0.5 * self.re[src + l];
                    }
                }
            }
        }
    }
}

/// Lanes packed or unpacked together (one cache line of f64).
const BLOCK: usize = 8;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn naive_dft(x_re: &[f64], x_im: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = x_re.len();
        let mut out_re = vec![0.0; n];
        let mut out_im = vec![0.0; n];
        for k in 0..n {
            for p in 0..n {
                let a = -2.0 * PI * ((p * k) % n) as f64 / n as f64;
                out_re[k] += x_re[p] * a.cos() - x_im[p] * a.sin();
                out_im[k] += x_re[p] * a.sin() + x_im[p] * a.cos();
            }
        }
        (out_re, out_im)
    }

    fn pseudo_random(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn batched_fft_matches_naive_dft() {
        for &len in &[1usize, 2, 8, 16, 3, 6, 7, 30, 34, 100] {
            let lanes = 3;
            let re0 = pseudo_random(len as u64, len * lanes);
            let im0 = pseudo_random(len as u64 + 99, len * lanes);
            let (mut re, mut im) = (re0.clone(), im0.clone());
            let mut fft = BatchFft::new(len);
            fft.forward(&mut re, &mut im, lanes);
            for l in 0..lanes {
                let xr: Vec<f64> = (0..len).map(|p| re0[p * lanes + l]).collect();
                let xi: Vec<f64> = (0..len).map(|p| im0[p * lanes + l]).collect();
                let (er, ei) = naive_dft(&xr, &xi);
                for k in 0..len {
                    let d = (er[k] - re[k * lanes + l]).hypot(ei[k] - im[k * lanes + l]);
                    assert!(d < 1e-10 * len as f64, "len {len} lane {l} k {k}: {d}");
                }
            }
        }
    }

    #[test]
    fn sine_transform_matches_definition_and_inverts() {
        for &(m, rows) in &[(7usize, 5usize), (15, 4), (9, 1), (10, 3)] {
            let x = pseudo_random((m * 31 + rows) as u64, m * rows);
            let mut s = x.clone();
            let mut t = SineTransform::new(m, rows);
            // Twice, so that stale scratch would show.
            for _ in 0..2 {
                s.copy_from_slice(&x);
                t.apply(&mut s);
            }
            for r in 0..rows {
                for k in 1..=m {
                    let want: f64 = (1..=m)
                        .map(|j| x[r * m + j - 1] * (PI * (j * k) as f64 / (m + 1) as f64).sin())
                        .sum();
                    assert!(
                        (want - s[r * m + k - 1]).abs() < 1e-11,
                        "m {m} k {k} row {r}"
                    );
                }
            }
            t.apply(&mut s);
            let scale = 2.0 / (m + 1) as f64;
            for (a, b) in x.iter().zip(&s) {
                assert!((a - scale * b).abs() < 1e-12);
            }
        }
    }
}
