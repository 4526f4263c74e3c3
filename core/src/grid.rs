//! Static neighbour buckets: a uniform cell grid over the scene's fixed domain.
//!
//! Cells are at least one support radius wide, so every neighbour of a particle lies in the 3×3
//! block of cells around it. The grid is rebuilt every step by a stable counting sort in
//! particle-index order: within a cell, particles appear in increasing index. Cells are scanned
//! in a fixed stencil order (rows bottom to top, columns left to right), so the order in which a
//! particle meets its neighbours is a function of the positions alone.
//!
//! On a periodic axis the cell width divides the period exactly and the stencil wraps, shifting
//! the neighbour's coordinate by one period (minimum image); validation requires at least three
//! cells along a periodic axis so no particle is met twice. On a non-periodic axis the grid
//! covers the domain; particles outside it (or with non-finite coordinates) are not binned: they
//! are nobody's neighbour and are counted in the step report as out of domain, never wrapped or
//! dropped silently.

use crate::geometry::Domain;
use crate::exec::{self, Executor};
use crate::real::Real;

/// Marks a particle that is not in any cell.
pub const NO_CELL: u32 = u32::MAX;

/// Grid geometry, in the world's scalar type.
#[derive(Clone, Copy, Debug, Default)]
pub struct Grid<R> {
    origin: [R; 2],
    extent: [R; 2],
    inv_cell: [R; 2],
    n: [u32; 2],
    periodic: [bool; 2],
}

impl<R: Real> Grid<R> {
    /// A 1×1 placeholder grid (an unconfigured world).
    pub const EMPTY: Self = Self {
        origin: [R::ZERO; 2],
        extent: [R::ONE; 2],
        inv_cell: [R::ONE; 2],
        n: [1, 1],
        periodic: [false, false],
    };
}

/// The grid needs more cells than the world has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellsNeeded(pub usize);

impl<R: Real> Grid<R> {
    /// A grid over `domain` with cells of at least `support`.
    pub fn new(domain: &Domain, support: f64) -> Result<Self, CellsNeeded> {
        let mut n = [0u32; 2];
        let mut inv = [R::ZERO; 2];
        for a in 0..2 {
            let len = domain.bounds.max[a] - domain.bounds.min[a];
            // floor: the cell width len/cells is then at least one support radius
            let cells = libm::floor(len / support);
            let cells = if cells < 1.0 { 1.0 } else { cells };
            if cells > 1.0e6 {
                return Err(CellsNeeded(usize::MAX));
            }
            n[a] = cells as u32;
            inv[a] = R::from_f64(cells / len);
        }
        Ok(Self {
            origin: [
                R::from_f64(domain.bounds.min[0]),
                R::from_f64(domain.bounds.min[1]),
            ],
            extent: [
                R::from_f64(domain.bounds.max[0] - domain.bounds.min[0]),
                R::from_f64(domain.bounds.max[1] - domain.bounds.min[1]),
            ],
            inv_cell: inv,
            n,
            periodic: domain.periodic,
        })
    }

    /// Origin, extent and cell scale are finite in `R`.
    pub fn all_finite(&self) -> bool {
        (0..2).all(|a| {
            self.origin[a].is_finite() && self.extent[a].is_finite() && self.inv_cell[a].is_finite()
        })
    }

    /// Cells along x and y.
    pub fn dims(&self) -> [u32; 2] {
        self.n
    }

    /// Total cells.
    pub fn cells(&self) -> usize {
        self.n[0] as usize * self.n[1] as usize
    }

    /// Period (domain extent) along an axis.
    pub fn extent(&self, axis: usize) -> R {
        self.extent[axis]
    }

    /// Lower domain corner.
    pub fn origin(&self) -> [R; 2] {
        self.origin
    }

    /// Is the axis periodic.
    pub fn periodic(&self, axis: usize) -> bool {
        self.periodic[axis]
    }

    /// Is a coordinate relative to the origin, `rel = v - origin`, inside the domain along an
    /// axis: the one test of "inside" that the binning and the periodic wrap share.
    #[inline(always)]
    fn inside_rel(&self, rel: R, a: usize) -> bool {
        rel >= R::ZERO && rel < self.extent[a]
    }

    /// Cell coordinate of a point along one axis, or `None` outside the domain.
    #[inline(always)]
    fn axis_cell(&self, v: R, a: usize) -> Option<u32> {
        let rel = v - self.origin[a];
        if !self.inside_rel(rel, a) {
            return None;
        }
        // `rel >= 0` here (and `inv_cell > 0`)
        let c = (rel * self.inv_cell[a]).floor_nonneg_i32()?;
        // rounding can put a point just below the upper bound into cell n
        let c = if c < 0 { 0 } else { c as u32 };
        Some(if c >= self.n[a] { self.n[a] - 1 } else { c })
    }

    /// `(cx, cy)` of a point, or `None` outside the domain.
    #[inline(always)]
    pub fn cell_xy(&self, x: R, y: R) -> Option<(u32, u32)> {
        Some((self.axis_cell(x, 0)?, self.axis_cell(y, 1)?))
    }

    /// Linear cell index of a point, or [`NO_CELL`].
    #[inline(always)]
    pub fn cell_of(&self, x: R, y: R) -> u32 {
        match self.cell_xy(x, y) {
            Some((cx, cy)) => cy * self.n[0] + cx,
            None => NO_CELL,
        }
    }

    /// Wraps a coordinate back into the domain on a periodic axis (one period at most); the
    /// result is always in `[origin, origin + extent)` for a coordinate less than one period out.
    #[inline(always)]
    pub fn wrap(&self, v: R, a: usize) -> R {
        if !self.periodic[a] {
            return v;
        }
        let lo = self.origin[a];
        // inside or outside is decided by the binning's predicate ([`Self::inside_rel`]), never
        // by `v < origin + extent`: the two round differently, and a particle just below
        // the rounded upper bound can have `v - origin` equal to the extent (out of domain for
        // the grid). NaN passes through unchanged (the step report counts it).
        let rel = v - lo;
        let w = if rel >= self.extent[a] {
            v - self.extent[a]
        } else if rel < R::ZERO {
            v + self.extent[a]
        } else {
            return v;
        };
        // rounding can land a wrapped value on (or past) the bound it came from: a particle a
        // fraction of an ulp below the lower bound maps to exactly the upper bound, outside
        if self.inside_rel(w - lo, a) {
            w
        } else {
            lo
        }
    }
}

/// A binned particle set: `sorted[start[c]..start[c+1]]` are the particles of cell `c` in
/// increasing index order.
pub struct Bins<'a> {
    /// Cell start offsets, `cells + 1` entries used.
    pub start: &'a [u32],
    /// Particle indices ordered by cell.
    pub sorted: &'a [u32],
}

/// Counting sort of particles `0..x.len()` into cells. `start` needs `cells + 1` entries and
/// `sorted` `x.len()`; returns the number of particles binned (the others are out of domain).
pub fn bin<R: Real>(
    grid: &Grid<R>,
    x: &[R],
    y: &[R],
    start: &mut [u32],
    sorted: &mut [u32],
) -> u32 {
    let cells = grid.cells();
    let start = &mut start[..cells + 1];
    start.fill(0);
    for (xi, yi) in x.iter().zip(y) {
        let c = grid.cell_of(*xi, *yi);
        if c != NO_CELL {
            start[c as usize + 1] += 1;
        }
    }
    for c in 0..cells {
        start[c + 1] += start[c];
    }
    // `start[c+1]` is now the end of cell c: fill backwards so each cell's particles come out
    // in increasing index and `start[c+1]` ends at the start of cell c+1 ... shift by one.
    let binned = start[cells];
    for i in (0..x.len()).rev() {
        let c = grid.cell_of(x[i], y[i]);
        if c != NO_CELL {
            let end = &mut start[c as usize + 1];
            *end -= 1;
            sorted[*end as usize] = i as u32;
        }
    }
    // now start[c+1] holds the start of cell c; shift down
    for c in 0..cells {
        start[c] = start[c + 1];
    }
    start[cells] = binned;
    binned
}

/// Most pieces [`bin_keyed`] splits into.
const MAX_PARTS: usize = 64;

/// [`bin`] split over `exec`, with the same result: the same `start` and `sorted`, bit for bit.
///
/// Each particle's cell is computed once, into `key` (a loop over the executor). The cells are
/// then cut into [`Executor::threads`] stretches, and each piece counts, and then places, the
/// particles of its own stretch: it reads every key but writes only its stretch's entries of
/// `start` and its stretch's run of `sorted` (the cells are contiguous in `sorted`, so the run
/// is one slice). Within a cell the particles come in increasing index, as in [`bin`]. The
/// stretches are cut where the binning that `start` holds on entry (the last step's) had equal
/// numbers of particles, or into equal numbers of cells when it holds none; either way the cut
/// decides only who does the work. `key` needs `x.len()` entries.
pub fn bin_keyed<R: Real, E: Executor>(
    exec: &E,
    grid: &Grid<R>,
    x: &[R],
    y: &[R],
    key: &mut [u32],
    start: &mut [u32],
    sorted: &mut [u32],
) -> u32 {
    let n = x.len();
    let cells = grid.cells();
    let start = &mut start[..cells + 1];
    let key = &mut key[..n];
    exec::fill(exec, 0, &mut *key, n, &|i| (grid.cell_of(x[i], y[i]), ()));
    let key = &*key;
    let parts = exec.threads().clamp(1, MAX_PARTS).min(cells.max(1));
    // the stretches' first cells, from the last binning's cell starts (monotone there; clamped
    // so that any contents give ordered cuts)
    let mut cut = [0usize; MAX_PARTS + 1];
    let last = start[cells] as usize;
    for p in 1..parts {
        let c = if last > 0 {
            let target = p * last / parts;
            start[..cells].partition_point(|&s| (s as usize) < target)
        } else {
            p * cells / parts
        };
        cut[p] = c.clamp(cut[p - 1], cells);
    }
    cut[parts] = cells;
    let cut = &cut[..parts + 1];
    // the counts, cell c's at start[c]
    let none = [0usize; MAX_PARTS + 1];
    each_stretch(exec, cut, &none[..parts + 1], &mut start[..cells], &mut [], &|lo, _, counts, _| {
        counts.fill(0);
        for &k in key {
            let r = k.wrapping_sub(lo) as usize;
            if r < counts.len() {
                counts[r] += 1;
            }
        }
    });
    // start[c] = the end of cell c
    for c in 1..cells {
        start[c] += start[c - 1];
    }
    let binned = if cells > 0 { start[cells - 1] } else { 0 };
    let mut slot = [0usize; MAX_PARTS + 1];
    for p in 1..parts {
        slot[p] = if cut[p] == 0 { 0 } else { start[cut[p] - 1] as usize };
    }
    slot[parts] = binned as usize;
    // each stretch fills its run backwards, so its cells' particles come out in increasing
    // index and start[c] ends at the start of cell c
    let sorted = &mut sorted[..binned as usize];
    each_stretch(exec, cut, &slot[..parts + 1], &mut start[..cells], sorted, &|lo, first, ends, run| {
        for i in (0..n).rev() {
            let r = key[i].wrapping_sub(lo) as usize;
            if r < ends.len() {
                ends[r] -= 1;
                run[ends[r] as usize - first] = i as u32;
            }
        }
    });
    start[cells] = binned;
    binned
}

/// Runs `f(first cell, first slot, cells, slots)` for each stretch k of [`bin_keyed`], on
/// `cells[cut[k] - cut[0]..cut[k + 1] - cut[0]]` and `slots[slot[k] - slot[0]..slot[k + 1] -
/// slot[0]]`, halving the list of stretches with `exec.join`.
fn each_stretch<E: Executor, F: Fn(u32, usize, &mut [u32], &mut [u32]) + Sync>(
    exec: &E,
    cut: &[usize],
    slot: &[usize],
    cells: &mut [u32],
    slots: &mut [u32],
    f: &F,
) {
    let k = cut.len() - 1;
    if k <= 1 {
        f(cut[0] as u32, slot[0], cells, slots);
        return;
    }
    let m = k / 2;
    let (c0, c1) = cells.split_at_mut(cut[m] - cut[0]);
    let (s0, s1) = slots.split_at_mut(slot[m] - slot[0]);
    exec.join(
        || each_stretch(exec, &cut[..=m], &slot[..=m], c0, s0, f),
        || each_stretch(exec, &cut[m..], &slot[m..], c1, s1, f),
    );
}

/// Does `f(c)` hold for any of the 3×3 cells `c` around the point `(xi, yi)`, the cells
/// [`for_each_near`] scans (wrapped on a periodic axis)? False for a point in no cell.
#[inline(always)]
pub fn any_cell_near<R: Real, F: FnMut(usize) -> bool>(grid: &Grid<R>, xi: R, yi: R, mut f: F) -> bool {
    let Some((cx, cy)) = grid.cell_xy(xi, yi) else {
        return false;
    };
    let [nx, ny] = [grid.n[0] as i64, grid.n[1] as i64];
    let wrap = |k: i64, n: i64, periodic: bool| {
        if (0..n).contains(&k) {
            Some(k)
        } else if periodic {
            Some(k.rem_euclid(n))
        } else {
            None
        }
    };
    for dy in -1i64..=1 {
        let Some(ky) = wrap(i64::from(cy) + dy, ny, grid.periodic[1]) else {
            continue;
        };
        for dx in -1i64..=1 {
            let Some(kx) = wrap(i64::from(cx) + dx, nx, grid.periodic[0]) else {
                continue;
            };
            if f((ky * nx + kx) as usize) {
                return true;
            }
        }
    }
    false
}

/// Calls `f(j, x_ij, y_ij, r²)` for every binned particle j in the 3×3 cells around the point
/// `(xi, yi)` (i itself included, at r = 0), in the fixed stencil order. `x_ij = x_i - x_j`
/// with the periodic image shift applied.
#[inline(always)]
pub fn for_each_near<R: Real, F: FnMut(u32, R, R, R)>(
    grid: &Grid<R>,
    bins: &Bins<'_>,
    x: &[R],
    y: &[R],
    xi: R,
    yi: R,
    f: F,
) {
    scan_cells(grid, bins, x, y, xi, yi, [[true; 3]; 2], f);
}

/// [`for_each_near`] without the neighbour cells that hold no point within `reach` of
/// `(xi, yi)`: a neighbour column (row) is left out where the point is farther than
/// `reach` from the side of its own cell that faces it, with a margin of 1e-3 `reach` against
/// the rounding of the cell bounds. Every particle within `reach` is still met, in the same
/// order; those farther away may or may not be. `reach` must not exceed the cell size.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn for_each_within<R: Real, F: FnMut(u32, R, R, R)>(
    grid: &Grid<R>,
    bins: &Bins<'_>,
    x: &[R],
    y: &[R],
    xi: R,
    yi: R,
    reach: R,
    f: F,
) {
    let Some((cx, cy)) = grid.cell_xy(xi, yi) else {
        return;
    };
    let margin = reach + R::from_f64(1e-3) * reach;
    let mut keep = [[true; 3]; 2];
    for (a, c) in [(0, cx), (1, cy)] {
        let v = if a == 0 { xi } else { yi };
        let size = grid.extent[a] / R::from_f64(f64::from(grid.n[a]));
        let low = grid.origin[a] + R::from_f64(f64::from(c)) * size;
        let rel = v - low;
        // the neighbour below is at least `rel` away, the one above at least `size - rel`
        keep[a][0] = rel < margin;
        keep[a][2] = size - rel < margin;
    }
    scan_cells(grid, bins, x, y, xi, yi, keep, f);
}

/// The 3×3 scan of [`for_each_near`], over the columns `keep[0][dx + 1]` and rows
/// `keep[1][dy + 1]`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn scan_cells<R: Real, F: FnMut(u32, R, R, R)>(
    grid: &Grid<R>,
    bins: &Bins<'_>,
    x: &[R],
    y: &[R],
    xi: R,
    yi: R,
    keep: [[bool; 3]; 2],
    mut f: F,
) {
    let Some((cx, cy)) = grid.cell_xy(xi, yi) else {
        return;
    };
    let [nx, ny] = grid.n;
    for dy in -1i32..=1 {
        if !keep[1][(dy + 1) as usize] {
            continue;
        }
        let mut ky = cy as i32 + dy;
        let mut sy = R::ZERO;
        if ky < 0 || ky >= ny as i32 {
            if !grid.periodic[1] {
                continue;
            }
            if ky < 0 {
                ky += ny as i32;
                sy = -grid.extent[1];
            } else {
                ky -= ny as i32;
                sy = grid.extent[1];
            }
        }
        for dx in -1i32..=1 {
            if !keep[0][(dx + 1) as usize] {
                continue;
            }
            let mut kx = cx as i32 + dx;
            let mut sx = R::ZERO;
            if kx < 0 || kx >= nx as i32 {
                if !grid.periodic[0] {
                    continue;
                }
                if kx < 0 {
                    kx += nx as i32;
                    sx = -grid.extent[0];
                } else {
                    kx -= nx as i32;
                    sx = grid.extent[0];
                }
            }
            let c = ky as usize * nx as usize + kx as usize;
            let (s, e) = (bins.start[c] as usize, bins.start[c + 1] as usize);
            for &j in &bins.sorted[s..e] {
                let ju = j as usize;
                // x_ij = x_i - (x_j + shift)
                let xij = xi - (x[ju] + sx);
                let yij = yi - (y[ju] + sy);
                f(j, xij, yij, xij * xij + yij * yij);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;
    use crate::geometry::Aabb;
    extern crate std;

    /// A serial executor that claims as many threads as it holds, so [`bin_keyed`] cuts its work
    /// into that many stretches (run one after the other here).
    struct Pieces(usize);

    impl Executor for Pieces {
        fn grain(&self) -> usize {
            7
        }
        fn threads(&self) -> usize {
            self.0
        }
    }

    /// A xorshift generator: the test's positions are the same on every run.
    fn next(s: &mut u64) -> f64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn keyed_binning_matches_the_serial_counting_sort() {
        for periodic in [[false, false], [true, false], [true, true]] {
            let domain = Domain {
                bounds: Aabb { min: [-1.0, 0.0], max: [3.0, 2.0] },
                periodic,
            };
            let grid: Grid<f32> = Grid::new(&domain, 0.3).expect("grid");
            let cells = grid.cells();
            let mut s = 0x9e37_79b9_7f4a_7c15u64;
            for n in [0usize, 1, 5, 300, 2000] {
                // clustered (most particles in a corner, as a dam-break column), some outside
                // the domain, some not finite
                let mut x = std::vec::Vec::new();
                let mut y = std::vec::Vec::new();
                for i in 0..n {
                    let (a, b) = (next(&mut s), next(&mut s));
                    let (px, py) = match i % 10 {
                        0 => (-1.5 + 5.0 * a, -0.5 + 3.0 * b),
                        1 if i % 20 == 1 => (f64::NAN, b),
                        _ => (-1.0 + a * a, b * b * 0.8),
                    };
                    x.push(px as f32);
                    y.push(py as f32);
                }
                let mut start0 = std::vec![0u32; cells + 1];
                let mut sorted0 = std::vec![u32::MAX; n];
                let binned0 = bin(&grid, &x, &y, &mut start0, &mut sorted0);
                for parts in [1usize, 2, 3, 4, 5, 64, 1000] {
                    // the cuts come from what `start` holds on entry: nothing, the right
                    // binning, and garbage
                    for entry in 0..3 {
                        let mut start = match entry {
                            0 => std::vec![0u32; cells + 1],
                            1 => start0.clone(),
                            _ => (0..=cells).map(|_| (next(&mut s) * 4000.0) as u32).collect(),
                        };
                        let mut sorted = std::vec![u32::MAX; n];
                        let mut key = std::vec![0u32; n];
                        let binned = bin_keyed(&Pieces(parts), &grid, &x, &y, &mut key, &mut start, &mut sorted);
                        assert_eq!(binned, binned0, "{periodic:?} n {n} parts {parts} entry {entry}");
                        assert_eq!(start, start0, "{periodic:?} n {n} parts {parts} entry {entry}");
                        assert_eq!(sorted, sorted0, "{periodic:?} n {n} parts {parts} entry {entry}");
                    }
                }
            }
        }
    }
}
