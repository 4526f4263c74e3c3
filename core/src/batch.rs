//! Pair batches: the pair loops of one particle in three phases, so that the arithmetic runs
//! over whole lanes of pairs at once.
//!
//! A particle's scan of the 3×3 cells ([`crate::grid::for_each_near`]) collects the pairs inside
//! the support into a [`Pairs`] batch, in the order it meets them. When the batch is full (and
//! at the end) it is evaluated:
//!
//! 1. *gather*: the neighbours' fields are copied into contiguous lanes;
//! 2. *lanes*: every pair term is computed over the lanes with no branch (a condition is a
//!    select), on contiguous arrays of a fixed capacity, which the compiler turns into SIMD
//!    instructions where the target has them;
//! 3. *sum*: the terms are added to the particle's sums one pair after another, in the scan's
//!    order.
//!
//! Each term is the same expression, evaluated in the same order of operations, as in a loop
//! that handles one pair at a time, and each sum meets its terms in the same order: the results
//! are the same bits (the tests compare them with such a loop). Where a term does not apply
//! (a separating pair's artificial viscosity, an unmeasured pair's share of the wall force) the
//! lane adds `+0`, which leaves a sum that started at `+0` unchanged, bit for bit.
//!
//! Lanes beyond a batch's count hold a previous batch's pairs (or zeros): they are computed and
//! never summed.

use crate::real::Real;

/// Pairs per batch: the lanes evaluated together, and the stack a batch takes.
pub(crate) const BATCH: usize = 32;
/// The lane block: the number of pairs evaluated is rounded up to a multiple of this.
const LANES: usize = 8;

/// Pairs of one particle met by the scan, waiting to be evaluated.
pub(crate) struct Pairs<R> {
    pub n: usize,
    pub j: [u32; BATCH],
    pub xij: [R; BATCH],
    pub yij: [R; BATCH],
    pub r2: [R; BATCH],
}

impl<R: Real> Pairs<R> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Self {
            n: 0,
            j: [0; BATCH],
            xij: [R::ZERO; BATCH],
            yij: [R::ZERO; BATCH],
            r2: [R::ZERO; BATCH],
        }
    }

    /// Adds a pair; `true` when the batch is then full.
    #[inline(always)]
    pub(crate) fn push(&mut self, j: u32, xij: R, yij: R, r2: R) -> bool {
        let k = self.n;
        if k < BATCH {
            self.j[k] = j;
            self.xij[k] = xij;
            self.yij[k] = yij;
            self.r2[k] = r2;
            self.n = k + 1;
        }
        self.n >= BATCH
    }

    /// Lanes to evaluate: the count rounded up to whole lane blocks.
    #[inline(always)]
    pub(crate) fn lanes(&self) -> usize {
        let m = self.n.div_ceil(LANES) * LANES;
        if m > BATCH {
            BATCH
        } else {
            m
        }
    }

    /// The pairs in the batch, as a count no larger than [`BATCH`].
    #[inline(always)]
    pub(crate) fn len(&self) -> usize {
        if self.n > BATCH {
            BATCH
        } else {
            self.n
        }
    }
}

/// Lanes of values, one per pair of a batch.
pub(crate) type Lane<R> = [R; BATCH];

/// A lane of zeros.
#[inline(always)]
pub(crate) fn lane<R: Real>() -> Lane<R> {
    [R::ZERO; BATCH]
}

/// `(∂W/∂x, ∂W/∂y)` from `dW/dr`, 0 at r = 0, as a select: the quotient is computed in both
/// cases and kept only for `r > 0`.
#[inline(always)]
pub(crate) fn grad_select<R: Real>(xij: R, yij: R, r: R, dw: R) -> (R, R) {
    let s = dw / r;
    let pos = r > R::ZERO;
    (
        if pos { s * xij } else { R::ZERO },
        if pos { s * yij } else { R::ZERO },
    )
}
