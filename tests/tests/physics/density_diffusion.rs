//! Density diffusion (`Params::density_diffusion`, Molteni & Colagrossi's δ-term).
//!
//! On a fully periodic lattice at rest with a sinusoidal density `ρ0 (1 + ε sin kx)`, the term is
//! Brookshaw's SPH Laplacian of ρ times δ h c, so in the continuum limit `D = δ h c ∂²ρ/∂x² =
//! -δ h c k² ε ρ0 sin kx`. The term is isolated by stepping the same world once with δ and once
//! without: before the density update the two steps are identical, so the difference of the
//! new densities is dt/2 D (the leapfrog's first step kicks the half-step state by dt/2).
//! With a body force g the pair difference is `ρ_j - ρ_i + ρ0 g·x_ij / c²`: a hydrostatic
//! (linear) profile does not diffuse, even where the kernel is cut by the free surface.

use std::f64::consts::PI;
use wcsph_core::{Aabb, Domain, Eos, KernelKind, Params, ParticleInit, Viscosity, World};

const L: f64 = 1.0;
const NX: usize = 40;
const DX: f64 = L / NX as f64;
const RHO0: f64 = 1000.0;
const EPS: f64 = 1e-3;
const C: f64 = 10.0;
const DT: f64 = 1e-4;
const DELTA: f64 = 0.1;

fn params(delta: f64, kernel: KernelKind, h: f64) -> Params {
    let mut p = Params::DEFAULT;
    p.kernel = kernel;
    p.h = h;
    p.c = C;
    p.dt = DT;
    p.rho0 = RHO0;
    p.eos = Eos::Tait { gamma: 7 };
    p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.0 };
    p.density_diffusion = delta;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [L, L]),
        periodic: [true, true],
    };
    p
}

/// `(x_i, ρ_i before, ρ_i after one step, m_i)` for every particle.
fn one_step(delta: f64, kernel: KernelKind, h: f64) -> Vec<(f64, f64, f64, f64)> {
    let mut w = Box::new(World::<f64, 2048, 4096>::new());
    w.configure(&params(delta, kernel, h)).expect("configure");
    let k = 2.0 * PI / L;
    let mut before = Vec::new();
    for iy in 0..NX {
        for ix in 0..NX {
            let x = (ix as f64 + 0.5) * DX;
            let y = (iy as f64 + 0.5) * DX;
            let rho = RHO0 * (1.0 + EPS * (k * x).sin());
            // volumes dx²: the mass follows the density
            let mass = rho * DX * DX;
            w.push_fluid(&ParticleInit { x: [x, y], v: [0.0, 0.0], rho, mass }).expect("push");
            before.push((x, rho, mass));
        }
    }
    let r = w.step().expect("step");
    assert_eq!((r.non_finite, r.out_of_domain), (0, 0), "{r:?}");
    // the step moves the particles by far less than a spacing; the order is the push order
    before
        .iter()
        .zip(w.rho())
        .map(|(&(x, rho, m), &after)| (x, rho, after, m))
        .collect()
}

/// `D_i` from two one-step runs, with and without the term (first step: a dt/2 kick).
fn diffusion_rates(kernel: KernelKind, h: f64) -> Vec<(f64, f64, f64)> {
    let on = one_step(DELTA, kernel, h);
    let off = one_step(0.0, kernel, h);
    on.iter()
        .zip(&off)
        .map(|(a, b)| {
            assert_eq!(a.1, b.1);
            (a.0, (a.2 - b.2) / (0.5 * DT), a.3 / a.1)
        })
        .collect()
}

#[test]
fn the_term_is_the_laplacian_of_the_density_times_delta_h_c() {
    let k = 2.0 * PI / L;
    for (kernel, h, tol) in [(KernelKind::Quintic, DX, 0.01), (KernelKind::WendlandC2, 1.3 * DX, 0.05)] {
        let d = diffusion_rates(kernel, h);
        let amp = DELTA * h * C * k * k * EPS * RHO0;
        let mut worst: f64 = 0.0;
        for &(x, di, _) in &d {
            let exact = -amp * (k * x).sin();
            worst = worst.max((di - exact).abs());
        }
        eprintln!("{kernel:?}: largest deviation {:.3} % of the amplitude", 100.0 * worst / amp);
        // what separates the SPH term from the continuum Laplacian: the kernel's smoothing,
        // O((k h)²) with (k h)² = 0.025-0.042 here, and the lattice sum of the kernel's second
        // moment at h/dx = 1 (quintic) and 1.3 (Wendland, the larger error; measured 0.22 % and
        // 2.9 %); a slip in the formula (a factor 2, a sign, V_j, h or c) moves it by 50 % or more
        assert!(
            worst < tol * amp,
            "{kernel:?}: largest deviation {worst:e} from -δ h c k² ε ρ0 sin kx (amplitude {amp:e})"
        );
    }
}

#[test]
fn the_term_moves_no_mass_and_vanishes_without_a_density_difference() {
    let d = diffusion_rates(KernelKind::Quintic, DX);
    // Σ V_i D_i = 0: each pair's terms cancel (the weights are symmetric)
    let total: f64 = d.iter().map(|&(_, di, v)| v * di).sum();
    let scale: f64 = d.iter().map(|&(_, di, v)| (v * di).abs()).sum();
    assert!(scale > 0.0);
    assert!(total.abs() < 1e-6 * scale, "Σ V D = {total:e} against Σ |V D| = {scale:e}");
    // a uniform density: no diffusion, bit for bit the run without it
    let mut a = Box::new(World::<f64, 2048, 4096>::new());
    let mut b = Box::new(World::<f64, 2048, 4096>::new());
    a.configure(&params(DELTA, KernelKind::Quintic, DX)).expect("configure");
    b.configure(&params(0.0, KernelKind::Quintic, DX)).expect("configure");
    for iy in 0..NX {
        for ix in 0..NX {
            let x = [(ix as f64 + 0.5) * DX, (iy as f64 + 0.5) * DX];
            let v = [1e-3 * (2.0 * PI * x[1]).sin(), 0.0];
            let init = ParticleInit { x, v, rho: RHO0, mass: RHO0 * DX * DX };
            a.push_fluid(&init).expect("push");
            b.push_fluid(&init).expect("push");
        }
    }
    // the first step: densities still uniform when the rates are evaluated
    a.step().expect("step");
    b.step().expect("step");
    assert_eq!(a.digest(), b.digest());
}

/// A layer periodic in x with the linear hydrostatic density `ρ0 (1 + g (H - y) / c²)`, cut by
/// its top and bottom (no walls): the uncorrected term is first order in the density gradient
/// there; with the hydrostatic correction every pair's difference cancels.
#[test]
fn a_hydrostatic_profile_does_not_diffuse() {
    let g = 9.81;
    let (nx, ny) = (24usize, 20usize);
    let h_layer = ny as f64 * DX;
    let run = |delta: f64, gravity: bool| -> Vec<f64> {
        let mut p = params(delta, KernelKind::Quintic, DX);
        p.eos = Eos::Linear;
        p.body_force = [0.0, if gravity { -g } else { 0.0 }];
        p.domain = Domain {
            bounds: Aabb::new([0.0, -0.2], [nx as f64 * DX, h_layer + 0.2]),
            periodic: [true, false],
        };
        let mut w = Box::new(World::<f64, 2048, 4096>::new());
        w.configure(&p).expect("configure");
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = ((ix as f64 + 0.5) * DX, (iy as f64 + 0.5) * DX);
                let rho = RHO0 * (1.0 + g * (h_layer - y) / (C * C));
                let init = ParticleInit { x: [x, y], v: [0.0, 0.0], rho, mass: rho * DX * DX };
                w.push_fluid(&init).expect("push");
            }
        }
        w.step().expect("step");
        w.rho().to_vec()
    };
    let rate = |a: &[f64], b: &[f64]| -> f64 {
        a.iter().zip(b).map(|(x, y)| ((x - y) / (0.5 * DT)).abs()).fold(0.0, f64::max)
    };
    // gravity off: the same profile is an ordinary density gradient, which the term diffuses
    // at the cut edges
    let uncorrected = rate(&run(DELTA, false), &run(0.0, false));
    let corrected = rate(&run(DELTA, true), &run(0.0, true));
    assert!(uncorrected > 1e-3, "the uncorrected term is {uncorrected:e}");
    assert!(
        corrected < 1e-6 * uncorrected,
        "hydrostatic profile: largest |D| {corrected:e} with the correction, {uncorrected:e} without"
    );
}
