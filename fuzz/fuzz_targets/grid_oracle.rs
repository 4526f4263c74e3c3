//! The neighbour grid finds exactly the neighbours a brute-force search finds.
//!
//! Up to 200 points (fractions of the domain with a margin outside it, points on cell
//! boundaries and on the domain edges, and arbitrary `f64` values including NaN and
//! infinities), an arbitrary domain box, periodic flags and support (a periodic axis at least
//! three supports long, the documented precondition), in `f32` and `f64`.
//!
//! Oracle: a point is binned iff `Grid::cell_of` gives a cell (and that agrees with the
//! domain box, up to the scalar type's rounding); `bin` returns the number of binned points and
//! lists each exactly once, cells in increasing index within a cell. For every binned i, the
//! pairs `(j, x_ij, y_ij)` with `r² < support²` that `for_each_near` reports are, as a multiset,
//! the pairs a brute force over every binned j and every periodic image shift finds, computed
//! with the same expression `x_i - (x_j + shift)`, so that they compare bit for bit.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use wcsph_core::grid::{bin, for_each_near, Bins, Grid, NO_CELL};
use wcsph_core::{Aabb, Domain, Real};
use wcsph_fuzz::num::{lin, log};

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Coord {
    /// A fraction of the domain, with 20% margin either side.
    Frac(u16),
    /// On a multiple of the cell width (plus a few ulps): cell and domain boundaries.
    Lattice(i8, i8),
    /// Any value.
    Raw(f64),
}

#[derive(Arbitrary, Debug)]
struct Input {
    /// Domain corner, `±1e3 × 10^(-k)`.
    origin: [i16; 2],
    origin_exp: u8,
    /// Support, log in `1e-6..=1e3`.
    support: u16,
    /// Extent per axis, in supports: `0.2..=40` (at least 3 when periodic).
    extent: [u16; 2],
    periodic: [bool; 2],
    points: Vec<(Coord, Coord)>,
}

fn coord(c: Coord, lo: f64, len: f64, cell: f64) -> f64 {
    match c {
        Coord::Frac(u) => lo + lin(u, -0.2, 1.2) * len,
        Coord::Lattice(k, ulps) => {
            let v = lo + k as f64 * cell;
            let mut b = v.to_bits() as i64;
            b += (ulps % 4) as i64;
            f64::from_bits(b as u64)
        }
        Coord::Raw(v) => v,
    }
}

/// `eps`: the scalar type's relative precision. A domain that the type cannot resolve (its
/// extent below ~1000 ulps of its coordinates, e.g. a 3e-6 m period at 72 m in `f32`, where
/// `x + period == x`) is outside the grid's contract and skipped.
fn check<R: Real>(d: &Domain, support: f64, xs: &[f64], ys: &[f64], eps: f64) {
    let b = d.bounds;
    for a in 0..2 {
        if b.max[a] - b.min[a] < 1e3 * eps * (b.min[a].abs() + b.max[a].abs()) {
            return;
        }
    }
    let Ok(g) = Grid::<R>::new(d, support) else {
        return;
    };
    if g.cells() > 1 << 16 {
        return;
    }
    let x: Vec<R> = xs.iter().map(|&v| R::from_f64(v)).collect();
    let y: Vec<R> = ys.iter().map(|&v| R::from_f64(v)).collect();
    let n = x.len();
    let mut start = vec![0u32; g.cells() + 1];
    let mut sorted = vec![u32::MAX; n];
    let binned_count = bin(&g, &x, &y, &mut start, &mut sorted);
    let binned: Vec<bool> = (0..n).map(|i| g.cell_of(x[i], y[i]) != NO_CELL).collect();
    assert_eq!(
        binned_count as usize,
        binned.iter().filter(|b| **b).count(),
        "bin count"
    );

    // binning agrees with the domain box, up to rounding
    for i in 0..n {
        let c = [x[i].to_f64(), y[i].to_f64()];
        if !(c[0].is_finite() && c[1].is_finite()) {
            assert!(!binned[i], "non-finite point {i} {c:?} binned");
            continue;
        }
        let (mut out, mut inside) = (false, true);
        for a in 0..2 {
            let len = b.max[a] - b.min[a];
            let tol = 1e-5 * len + 1e-6 * (b.min[a].abs() + b.max[a].abs());
            if c[a] < b.min[a] - tol || c[a] >= b.max[a] + tol {
                out = true;
            }
            if c[a] < b.min[a] + tol || c[a] >= b.max[a] - tol {
                inside = false;
            }
        }
        assert!(
            !(out && binned[i]),
            "point {i} {c:?} outside {b:?} but binned"
        );
        assert!(
            !(inside && !binned[i]),
            "point {i} {c:?} inside {b:?} but not binned"
        );
    }

    // every binned point listed once, cells in index order
    let used = &sorted[..binned_count as usize];
    let mut seen = vec![false; n];
    for cidx in 0..g.cells() {
        let cell = &sorted[start[cidx] as usize..start[cidx + 1] as usize];
        for w in cell.windows(2) {
            assert!(
                w[0] < w[1],
                "cell {cidx} not in increasing index order: {cell:?}"
            );
        }
        for &j in cell {
            let j = j as usize;
            assert!(binned[j], "point {j} listed but not binned");
            assert!(!seen[j], "point {j} listed twice");
            assert_eq!(
                g.cell_of(x[j], y[j]) as usize,
                cidx,
                "point {j} in the wrong cell"
            );
            seen[j] = true;
        }
    }
    assert_eq!(start[g.cells()], binned_count);
    assert!(used.iter().all(|&j| (j as usize) < n));

    let bins = Bins {
        start: &start,
        sorted: &sorted,
    };
    let s2 = R::from_f64(support * support);
    let shifts = |a: usize| -> Vec<R> {
        if g.periodic(a) {
            vec![R::ZERO, -g.extent(a), g.extent(a)]
        } else {
            vec![R::ZERO]
        }
    };
    let (sx, sy) = (shifts(0), shifts(1));
    for i in 0..n {
        let mut got: Vec<(u32, u64, u64)> = Vec::new();
        for_each_near(&g, &bins, &x, &y, x[i], y[i], |j, xij, yij, r2| {
            assert_eq!(
                r2.digest_bits(),
                (xij * xij + yij * yij).digest_bits(),
                "r² of ({i}, {j})"
            );
            if r2 < s2 {
                got.push((j, xij.digest_bits(), yij.digest_bits()));
            }
        });
        got.sort_unstable();
        let mut want: Vec<(u32, u64, u64)> = Vec::new();
        if binned[i] {
            for j in 0..n {
                if !binned[j] {
                    continue;
                }
                for &ox in &sx {
                    for &oy in &sy {
                        let xij = x[i] - (x[j] + ox);
                        let yij = y[i] - (y[j] + oy);
                        if xij * xij + yij * yij < s2 {
                            want.push((j as u32, xij.digest_bits(), yij.digest_bits()));
                        }
                    }
                }
            }
        }
        want.sort_unstable();
        if got != want {
            panic!(
                "neighbours of point {i} at ({:?}, {:?}) differ\n grid:  {got:?}\n brute: {want:?}\n\
                 grid dims {:?}, domain {d:?}, support {support}",
                x[i],
                y[i],
                g.dims()
            );
        }
    }
}

fuzz_target!(|inp: Input| {
    let support = log(inp.support, 1e-6, 1e3);
    let scale = 10f64.powi(-(inp.origin_exp as i32 % 8));
    let mut min = [0.0; 2];
    let mut max = [0.0; 2];
    for a in 0..2 {
        min[a] = inp.origin[a] as f64 / 32.0 * scale;
        let lo = if inp.periodic[a] { 3.0 } else { 0.2 };
        max[a] = min[a] + lin(inp.extent[a], lo, 40.0) * support;
        if !(max[a] > min[a]) {
            return;
        }
    }
    let d = Domain {
        bounds: Aabb::new(min, max),
        periodic: inp.periodic,
    };
    if d.periodic
        .iter()
        .enumerate()
        .any(|(a, &p)| p && max[a] - min[a] < 3.0 * support)
    {
        return;
    }
    let cell = [
        (max[0] - min[0]) / ((max[0] - min[0]) / support).floor().max(1.0),
        (max[1] - min[1]) / ((max[1] - min[1]) / support).floor().max(1.0),
    ];
    let pts = &inp.points[..inp.points.len().min(200)];
    let xs: Vec<f64> = pts
        .iter()
        .map(|p| coord(p.0, min[0], max[0] - min[0], cell[0]))
        .collect();
    let ys: Vec<f64> = pts
        .iter()
        .map(|p| coord(p.1, min[1], max[1] - min[1], cell[1]))
        .collect();
    check::<f64>(&d, support, &xs, &ys, f64::EPSILON);
    check::<f32>(&d, support, &xs, &ys, f32::EPSILON as f64);
});
