//! Pair batches: the pair loops of one particle in three phases, so that the arithmetic runs
//! over whole lanes of pairs at once.
//!
//! A particle's scan of the 3×3 cells ([`scan`], in the order of [`crate::grid::for_each_near`])
//! collects the pairs inside the support into a [`Pairs`] batch, in the order it meets them.
//! When the batch is nearly full (and at the end) it is evaluated:
//!
//! 1. *gather*: the neighbours' fields are copied into contiguous lanes;
//! 2. *lanes*: every pair term is computed over the lanes with no branch (a condition is a
//!    select), on contiguous arrays of a fixed capacity, which the compiler turns into SIMD
//!    instructions where the target has them;
//! 3. *sum*: the terms are added to the particle's sums one pair after another, in the scan's
//!    order, skipping the pairs that are not summed (i itself in the force loop, walls that are
//!    not sources).
//!
//! Each term is the same expression, evaluated in the same order of operations, as in a loop
//! that handles one pair at a time, and each sum meets its terms in the same order: the results
//! are the same bits (the tests compare them with such a loop). Where a term does not apply
//! (a separating pair's artificial viscosity, an unmeasured pair's share of the wall force) the
//! lane adds `+0`, which leaves a sum that started at `+0` unchanged, bit for bit.
//!
//! Lanes beyond a batch's count hold a previous batch's pairs (or zeros): they are computed and
//! never summed.

use core::sync::atomic::{AtomicU32, Ordering::Relaxed};

use crate::grid::{Bins, Grid};
use crate::real::Real;

/// Pairs per batch: the lanes evaluated together, and the stack a batch takes.
#[cfg(target_pointer_width = "64")]
pub(crate) const BATCH: usize = 64;
/// Pairs per batch: the lanes evaluated together, and the stack a batch takes.
#[cfg(not(target_pointer_width = "64"))]
pub(crate) const BATCH: usize = 16;
/// Candidates whose distances the scan computes together; a batch is evaluated once fewer than
/// this many slots are left.
const CHUNK: usize = BATCH / 4;
/// The lane block: the number of pairs evaluated is rounded up to a multiple of this.
const LANES: usize = 8;

/// Pairs of one particle met by the scan, waiting to be evaluated: `k` is the neighbour's
/// place in the cell order (`bins.sorted[k]` is its index).
pub(crate) struct Pairs<R> {
    pub n: usize,
    pub k: [u32; BATCH],
    pub xij: [R; BATCH],
    pub yij: [R; BATCH],
    pub r2: [R; BATCH],
}

impl<R: Real> Pairs<R> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Self {
            n: 0,
            k: [0; BATCH],
            xij: [R::ZERO; BATCH],
            yij: [R::ZERO; BATCH],
            r2: [R::ZERO; BATCH],
        }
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

/// The positions a scan reads.
#[derive(Clone, Copy)]
pub(crate) enum Near<'a, R> {
    /// Copies in cell order (`x[k]` is the position of `bins.sorted[k]`): read contiguously.
    CellOrder { x: &'a [R], y: &'a [R] },
    /// The positions in index order, read through `bins.sorted`.
    Indexed { x: &'a [R], y: &'a [R] },
}

/// Scans the 3×3 cells around `(xi, yi)` in the order of [`crate::grid::for_each_near`] and
/// collects every particle with `r² < cut²` (i itself included, at r = 0) into `b`, calling
/// `eval(b)` whenever the batch is nearly full and once at the end; `eval` must empty it.
///
/// `near` gives the positions (the world's copy in cell order, or the positions read through
/// the index). A row of the stencil is one contiguous run of the cell order (two where it wraps
/// around a periodic x axis); each run is read in chunks: the distances of a chunk are computed
/// together, then the pairs inside the support are kept in order. `x_ij = x_i - (x_j + shift)` and `r²` are the
/// expressions of [`crate::grid::for_each_near`], so the pairs and their values are the same bits.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn scan<R: Real, F: FnMut(&mut Pairs<R>)>(
    grid: &Grid<R>,
    bins: &Bins<'_>,
    near: Near<'_, R>,
    xi: R,
    yi: R,
    cut2: R,
    b: &mut Pairs<R>,
    eval: F,
) {
    scan_coded::<R, F, false>(grid, bins, near, xi, yi, cut2, b, eval)
}

/// [`scan`]; with `CODE`, each pair's `k` also carries the periodic shift of its run in its top
/// bits ([`SHIFT_BITS`]), as the pair list stores it (`k` must then be below [`LIST_MAX`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn scan_coded<R: Real, F: FnMut(&mut Pairs<R>), const CODE: bool>(
    grid: &Grid<R>,
    bins: &Bins<'_>,
    near: Near<'_, R>,
    xi: R,
    yi: R,
    cut2: R,
    b: &mut Pairs<R>,
    mut eval: F,
) {
    if let Some((cx, cy)) = grid.cell_xy(xi, yi) {
        let [nx, ny] = grid.dims();
        let (cx, nx) = (cx as usize, nx as usize);
        let mut run = |row: usize, lo: usize, hi: usize, sx: R, sy: R, code: u32| {
            // cells lo..=hi of the row
            let (Some(&s), Some(&e)) = (bins.start.get(row + lo), bins.start.get(row + hi + 1)) else {
                return;
            };
            let (s, e) = (s as usize, e as usize);
            if e <= s {
                return;
            }
            let mut at = s;
            while at < e {
                let len = (e - at).min(CHUNK);
                let mut dx = [R::ZERO; CHUNK];
                let mut dy = [R::ZERO; CHUNK];
                let mut d2 = [R::ZERO; CHUNK];
                match near {
                    Near::CellOrder { x, y } => {
                        let (Some(xc), Some(yc)) = (x.get(at..at + len), y.get(at..at + len)) else {
                            return;
                        };
                        for ((((xj, yj), dx), dy), d2) in
                            xc.iter().zip(yc).zip(dx.iter_mut()).zip(dy.iter_mut()).zip(d2.iter_mut())
                        {
                            *dx = xi - (*xj + sx);
                            *dy = yi - (*yj + sy);
                            *d2 = *dx * *dx + *dy * *dy;
                        }
                    }
                    Near::Indexed { x, y } => {
                        let Some(ids) = bins.sorted.get(at..at + len) else {
                            return;
                        };
                        let n = x.len().min(y.len());
                        let (x, y) = (&x[..n], &y[..n]);
                        for (((j, dx), dy), d2) in ids.iter().zip(dx.iter_mut()).zip(dy.iter_mut()).zip(d2.iter_mut()) {
                            let j = *j as usize;
                            if j < n {
                                *dx = xi - (x[j] + sx);
                                *dy = yi - (y[j] + sy);
                                *d2 = *dx * *dx + *dy * *dy;
                            }
                        }
                    }
                }
                // keep the pairs inside the support, in order, without a branch: every
                // candidate is written at the next free slot, which advances only for a pair kept
                // (`b.n <= BATCH - CHUNK` here, so every slot written is inside the batch)
                let mut n = b.n;
                for t in 0..len {
                    let m = n & (BATCH - 1);
                    b.k[m] = if CODE { (at + t) as u32 | code } else { (at + t) as u32 };
                    b.xij[m] = dx[t];
                    b.yij[m] = dy[t];
                    b.r2[m] = d2[t];
                    // not `r2 >= cut2`: the stages' rejection (a NaN distance is kept, as there)
                    #[allow(clippy::neg_cmp_op_on_partial_ord)]
                    let keep = !(d2[t] >= cut2);
                    n += usize::from(keep);
                }
                b.n = n;
                at += len;
                if b.n > BATCH - CHUNK {
                    eval(b);
                }
            }
        };
        for dy in -1i32..=1 {
            let mut ky = cy as i32 + dy;
            let mut sy = R::ZERO;
            let mut code_y = 0u32;
            if ky < 0 || ky >= ny as i32 {
                if !grid.periodic(1) {
                    continue;
                }
                if ky < 0 {
                    ky += ny as i32;
                    sy = -grid.extent(1);
                    code_y = SHIFT_Y_MINUS;
                } else {
                    ky -= ny as i32;
                    sy = grid.extent(1);
                    code_y = SHIFT_Y_PLUS;
                }
            }
            let row = ky as usize * nx;
            let lo = cx.saturating_sub(1);
            let hi = if cx + 1 < nx { cx + 1 } else { nx - 1 };
            if grid.periodic(0) {
                // the stencil's left cell across the lower bound, the row, its right cell across
                // the upper bound: in the order dx = -1, 0, 1 (a periodic axis has >= 3 cells)
                if cx == 0 {
                    run(row, nx - 1, nx - 1, -grid.extent(0), sy, code_y | SHIFT_X_MINUS);
                }
                run(row, lo, hi, R::ZERO, sy, code_y);
                if cx + 1 >= nx {
                    run(row, 0, 0, grid.extent(0), sy, code_y | SHIFT_X_PLUS);
                }
            } else {
                run(row, lo, hi, R::ZERO, sy, code_y);
            }
        }
    }
    eval(b);
}

/// The top bits of a pair list entry: the periodic shift of the neighbour's image.
pub(crate) const SHIFT_BITS: u32 = 4;
/// Cell-order slots a pair list can name (the entries' low bits).
pub(crate) const LIST_MAX: usize = 1 << (32 - SHIFT_BITS);
const SLOT_MASK: u32 = (LIST_MAX - 1) as u32;
const SHIFT_X_MINUS: u32 = 1 << 28;
const SHIFT_X_PLUS: u32 = 2 << 28;
const SHIFT_Y_MINUS: u32 = 4 << 28;
const SHIFT_Y_PLUS: u32 = 8 << 28;
/// A row's count when its particle's pairs are not in the list (too many, or a kind of particle
/// scanned once per step): every pass scans it.
pub(crate) const NOT_LISTED: u32 = u32::MAX;
/// A row's count before the first pass of the step that reads it: that pass scans and fills it.
pub(crate) const UNRECORDED: u32 = u32::MAX - 1;

/// The pair list of one step: for each particle a row of `pairs + 1` entries, its pair count
/// (or [`NOT_LISTED`], [`UNRECORDED`]) and then its pairs in the scan's order, each the
/// neighbour's cell-order slot with the periodic shift of its image in the top bits. The step
/// marks the rows after the binning ([`mark`]); the first pass that reads a particle's pairs
/// scans and fills its row, the later ones read it ([`List::pairs`]). The positions do not
/// change between the passes, so the pairs and their order are those of a fresh scan, and so
/// are the bits. A row is written only by the pass's work on its own particle, so any split of
/// a pass over threads fills the same rows; the passes of a step do not overlap.
#[derive(Clone, Copy)]
pub(crate) struct List<'a> {
    pub rows: &'a [AtomicU32],
    /// Pairs per row (0: no list).
    pub pairs: usize,
}

impl List<'_> {
    /// No list: every pass scans.
    pub(crate) const NONE: List<'static> = List { rows: &[], pairs: 0 };

    /// Particle i's row, if the list has one.
    #[inline(always)]
    fn row(&self, i: usize) -> Option<&[AtomicU32]> {
        if self.pairs == 0 {
            return None;
        }
        let w = self.pairs + 1;
        self.rows.get(i * w..(i + 1) * w)
    }

    /// Particle i's pairs into `b`, calling `eval` as [`scan`] does: read from the list where
    /// it holds them; else scanned, and recorded into i's row if it is not yet filled. The same
    /// pairs in the same order with the same values (`x_ij`, `y_ij`, `r²` are [`scan`]'s
    /// expressions, and `eval` sees [`scan`]'s `k`), so every sum meets the same terms in the
    /// same order.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn pairs<R: Real, F: FnMut(&mut Pairs<R>)>(
        &self,
        grid: &Grid<R>,
        bins: &Bins<'_>,
        near: Near<'_, R>,
        i: usize,
        xi: R,
        yi: R,
        cut2: R,
        b: &mut Pairs<R>,
        mut eval: F,
    ) {
        let Some((head, entries)) = self.row(i).and_then(|r| r.split_first()) else {
            scan(grid, bins, near, xi, yi, cut2, b, eval);
            return;
        };
        let count = head.load(Relaxed);
        if count == UNRECORDED {
            // the first pass to read the row: scan with the shifts coded into `k`, copy each
            // batch's pairs into the row, then hand `eval` the batch with the codes taken off
            let mut n = 0usize;
            scan_coded::<R, _, true>(grid, bins, near, xi, yi, cut2, b, |b| {
                let len = b.len();
                for k in &mut b.k[..len] {
                    if let Some(slot) = entries.get(n) {
                        slot.store(*k, Relaxed);
                    }
                    n += 1;
                    *k &= SLOT_MASK;
                }
                eval(b);
            });
            head.store(if n <= entries.len() { n as u32 } else { NOT_LISTED }, Relaxed);
            return;
        }
        // a row not listed ([`NOT_LISTED`] is longer than any row) is scanned
        let Some(row) = entries.get(..count as usize) else {
            scan(grid, bins, near, xi, yi, cut2, b, eval);
            return;
        };
        let (ex, ey) = (grid.extent(0), grid.extent(1));
        let sxs = [R::ZERO, -ex, ex, R::ZERO];
        let sys = [R::ZERO, -ey, ey, R::ZERO];
        for e in row {
            let e = e.load(Relaxed);
            let k = (e & SLOT_MASK) as usize;
            let s = e >> 28;
            let (sx, sy) = (sxs[(s & 3) as usize], sys[(s >> 2) as usize]);
            let (xj, yj) = match near {
                Near::CellOrder { x, y } => match (x.get(k), y.get(k)) {
                    (Some(&xj), Some(&yj)) => (xj, yj),
                    _ => continue,
                },
                Near::Indexed { x, y } => {
                    let j = bins.sorted.get(k).map_or(usize::MAX, |&j| j as usize);
                    match (x.get(j), y.get(j)) {
                        (Some(&xj), Some(&yj)) => (xj, yj),
                        _ => continue,
                    }
                }
            };
            let dx = xi - (xj + sx);
            let dy = yi - (yj + sy);
            let m = b.n & (BATCH - 1);
            b.k[m] = k as u32;
            b.xij[m] = dx;
            b.yij[m] = dy;
            b.r2[m] = dx * dx + dy * dy;
            b.n = m + 1;
            if b.n == BATCH {
                eval(b);
            }
        }
        eval(b);
    }
}

/// Marks particle i's row (`row`, `pairs + 1` slots) before a step's passes: to be filled by the
/// first pass that reads it ([`UNRECORDED`]), or scanned by every pass ([`NOT_LISTED`]).
#[inline]
pub(crate) fn mark(row: &mut [AtomicU32], listed: bool) {
    if let Some(c) = row.first_mut() {
        *c.get_mut() = if listed { UNRECORDED } else { NOT_LISTED };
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
