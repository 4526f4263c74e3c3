//! `cargo bench -p wcsph --bench step`: the pieces of a step and whole steps, with divan.
//!
//! - `kernel`: the three kernels' `(W, dW/dr)` over a sweep of r inside the support;
//! - `bin`: the counting sort of the paper cavity's particles into grid cells;
//! - `step`: one full step of the paper cavity (stress viscosity: strain-rate and force loops)
//!   at 40² and 80² fluid particles, serial;
//! - `peak`: independent multiply-add chains in f32, scalar and 4-wide arrays (what the
//!   baseline x86-64 build can issue without FMA), for the roofline in the README.
//!
//! Timings depend on the machine and its load: benchmarks, not tests.

use divan::{black_box, Bencher};
use wcsph_core::kernel::{CubicSpline, Kernel, KernelConsts, Quintic, WendlandC2};
use wcsph_core::scenes::{paper_cavity, paper_cavity_particles};
use wcsph_core::{Kind, WallModel, World};

fn main() {
    divan::main();
}

const R_SAMPLES: usize = 1024;

fn kernel_sweep<K: Kernel>(bencher: Bencher) {
    let h = 2.5e-5;
    let k = KernelConsts::<f32>::new::<K>(h);
    let rs: Vec<f32> = (0..R_SAMPLES).map(|i| (i as f64 / R_SAMPLES as f64 * K::SUPPORT * h) as f32).collect();
    bencher.counter(divan::counter::ItemsCount::new(R_SAMPLES)).bench_local(|| {
        let mut s = 0.0f32;
        for &r in black_box(&rs) {
            let (w, dw) = k.eval::<K>(r);
            s += w + dw;
        }
        s
    });
}

#[divan::bench_group]
mod kernel {
    use super::*;
    #[divan::bench]
    fn quintic(b: Bencher) {
        kernel_sweep::<Quintic>(b);
    }
    #[divan::bench]
    fn cubic_spline(b: Bencher) {
        kernel_sweep::<CubicSpline>(b);
    }
    #[divan::bench]
    fn wendland_c2(b: Bencher) {
        kernel_sweep::<WendlandC2>(b);
    }
}

fn cavity<const N: usize, const C: usize>(per_side: u32) -> Box<World<f32, N, C>> {
    let mut w = Box::new(World::<f32, N, C>::new());
    let p = paper_cavity(per_side, wcsph_core::scenes::PAPER_COLLISION);
    if w.configure(&p).is_err() {
        std::process::exit(2);
    }
    paper_cavity_particles(per_side, |k, init| {
        let r = if k == Kind::Fluid { w.push_fluid(&init) } else { w.push_wall(&init) };
        if r.is_err() {
            std::process::exit(2);
        }
    });
    w
}

#[divan::bench(args = [40, 80])]
fn bin(bencher: Bencher, per_side: u32) {
    let w = cavity::<8_192, 16_384>(per_side);
    let p = paper_cavity(per_side, WallModel::None);
    let grid = match wcsph_core::grid::Grid::<f32>::new(&p.domain, p.support()) {
        Ok(g) => g,
        Err(_) => std::process::exit(2),
    };
    let (x, y) = (w.x().to_vec(), w.y().to_vec());
    let mut start = vec![0u32; grid.cells() + 1];
    let mut sorted = vec![0u32; x.len()];
    bencher
        .counter(divan::counter::ItemsCount::new(x.len()))
        .bench_local(|| wcsph_core::grid::bin(&grid, black_box(&x), black_box(&y), &mut start, &mut sorted));
}

#[divan::bench(args = [40, 80], sample_count = 20)]
fn step(bencher: Bencher, per_side: u32) {
    let mut w = cavity::<8_192, 16_384>(per_side);
    let n = w.len();
    bencher.counter(divan::counter::ItemsCount::new(n)).bench_local(|| w.step().map(|r| r.pairs).unwrap_or(0));
}

const CHAIN: usize = 1 << 14;

#[divan::bench_group]
mod peak {
    use super::*;
    /// 8 independent `a = a * m + c` chains, scalar f32: 2 flops per link.
    #[divan::bench]
    fn scalar_mul_add(b: Bencher) {
        b.counter(divan::counter::ItemsCount::new(2 * 8 * CHAIN)).bench_local(|| {
            let (m, c) = (black_box(0.999_9f32), black_box(1e-4f32));
            let mut a = [1.0f32, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7];
            for _ in 0..CHAIN {
                for v in a.iter_mut() {
                    *v = *v * m + c;
                }
            }
            a
        });
    }
    /// 8 independent chains of 4-lane arrays (SSE width on the baseline build): 8 flops per link.
    #[divan::bench]
    fn simd4_mul_add(b: Bencher) {
        b.counter(divan::counter::ItemsCount::new(2 * 4 * 8 * CHAIN)).bench_local(|| {
            let (m, c) = (black_box(0.999_9f32), black_box(1e-4f32));
            let mut a = [[1.0f32; 4]; 8];
            for (k, v) in a.iter_mut().enumerate() {
                v[0] += k as f32 * 0.01;
            }
            for _ in 0..CHAIN {
                for v in a.iter_mut() {
                    for x in v.iter_mut() {
                        *x = *x * m + c;
                    }
                }
            }
            a
        });
    }
}
