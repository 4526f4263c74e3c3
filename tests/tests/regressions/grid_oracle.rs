//! The cell grid finds exactly the neighbours a brute-force O(N²) search finds, periodic or not.

use proptest::prelude::*;
use wcsph_core::grid::{bin, for_each_near, for_each_within, Bins, Grid};
use wcsph_core::{Aabb, Domain};

fn neighbours_grid(d: &Domain, support: f64, x: &[f64], y: &[f64]) -> Vec<Vec<(u32, i64, i64)>> {
    let g = Grid::<f64>::new(d, support).expect("grid");
    let mut start = vec![0u32; g.cells() + 1];
    let mut sorted = vec![0u32; x.len()];
    bin(&g, x, y, &mut start, &mut sorted);
    let bins = Bins { start: &start, sorted: &sorted };
    (0..x.len())
        .map(|i| {
            let mut v = Vec::new();
            for_each_near(&g, &bins, x, y, x[i], y[i], |j, xij, yij, r2| {
                if r2 < support * support {
                    // quantise the offset to compare with the oracle's minimum image
                    v.push((j, (xij * 1e9).round() as i64, (yij * 1e9).round() as i64));
                }
            });
            v.sort();
            v
        })
        .collect()
}

fn neighbours_brute(d: &Domain, support: f64, x: &[f64], y: &[f64]) -> Vec<Vec<(u32, i64, i64)>> {
    let b = d.bounds;
    let inside = |i: usize| {
        (0..2).all(|a| {
            let v = if a == 0 { x[i] } else { y[i] };
            v >= b.min[a] && v < b.max[a]
        })
    };
    (0..x.len())
        .map(|i| {
            let mut v = Vec::new();
            if !inside(i) {
                return v;
            }
            for j in 0..x.len() {
                if !inside(j) {
                    continue;
                }
                let mut d2 = [x[i] - x[j], y[i] - y[j]];
                for (a, dv) in d2.iter_mut().enumerate() {
                    let len = b.max[a] - b.min[a];
                    if d.periodic[a] {
                        if *dv > len / 2.0 {
                            *dv -= len;
                        } else if *dv < -len / 2.0 {
                            *dv += len;
                        }
                    }
                }
                if d2[0] * d2[0] + d2[1] * d2[1] < support * support {
                    v.push((j as u32, (d2[0] * 1e9).round() as i64, (d2[1] * 1e9).round() as i64));
                }
            }
            v.sort();
            v
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    #[test]
    fn grid_equals_brute_force(
        pts in prop::collection::vec((-0.2f64..1.2, -0.2f64..1.2), 1..120),
        px in any::<bool>(),
        py in any::<bool>(),
        support in 0.05f64..0.3,
    ) {
        let d = Domain { bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]), periodic: [px, py] };
        let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let g = neighbours_grid(&d, support, &x, &y);
        let b = neighbours_brute(&d, support, &x, &y);
        prop_assert_eq!(g, b);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    /// The reach-limited scan meets every pair within its reach, in the order (and with the
    /// bits) of the full 3×3 scan, in f32 (the product's scalar) and f64.
    #[test]
    fn scan_within_a_reach_meets_the_same_pairs_in_the_same_order(
        pts in prop::collection::vec((-0.2f64..1.2, -0.2f64..1.2), 1..120),
        px in any::<bool>(),
        py in any::<bool>(),
        support in 0.05f64..0.3,
        frac in 0.05f64..1.0,
    ) {
        let d = Domain { bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]), periodic: [px, py] };
        fn pairs<R: wcsph_core::Real>(d: &Domain, support: f64, reach: f64, pts: &[(f64, f64)]) -> (Vec<Vec<(u32, u64)>>, Vec<Vec<(u32, u64)>>) {
            let g = Grid::<R>::new(d, support).expect("grid");
            let x: Vec<R> = pts.iter().map(|p| R::from_f64(p.0)).collect();
            let y: Vec<R> = pts.iter().map(|p| R::from_f64(p.1)).collect();
            let mut start = vec![0u32; g.cells() + 1];
            let mut sorted = vec![0u32; x.len()];
            bin(&g, &x, &y, &mut start, &mut sorted);
            let bins = Bins { start: &start, sorted: &sorted };
            let r2max = R::from_f64(reach * reach);
            let (mut full, mut within) = (Vec::new(), Vec::new());
            for i in 0..x.len() {
                let (mut a, mut b) = (Vec::new(), Vec::new());
                for_each_near(&g, &bins, &x, &y, x[i], y[i], |j, _, _, r2| {
                    if r2 < r2max {
                        a.push((j, r2.to_f64().to_bits()));
                    }
                });
                for_each_within(&g, &bins, &x, &y, x[i], y[i], R::from_f64(reach), |j, _, _, r2| {
                    if r2 < r2max {
                        b.push((j, r2.to_f64().to_bits()));
                    }
                });
                full.push(a);
                within.push(b);
            }
            (full, within)
        }
        let reach = frac * support;
        let (a, b) = pairs::<f64>(&d, support, reach, &pts);
        prop_assert_eq!(a, b);
        let (a, b) = pairs::<f32>(&d, support, reach, &pts);
        prop_assert_eq!(a, b);
    }
}

#[test]
fn binning_keeps_index_order_within_cells() {
    let d = Domain { bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]), periodic: [false, false] };
    let g = Grid::<f32>::new(&d, 0.25).expect("grid");
    let x = [0.1f32, 0.9, 0.12, 0.5, 0.11, 2.0];
    let y = [0.1f32, 0.9, 0.13, 0.5, 0.14, 0.5];
    let mut start = vec![0u32; g.cells() + 1];
    let mut sorted = vec![0u32; x.len()];
    let binned = bin(&g, &x, &y, &mut start, &mut sorted);
    assert_eq!(binned, 5, "the particle at x = 2 is outside and not binned");
    assert_eq!(&sorted[..3], &[0, 2, 4]);
}
