//! The accuracy ingredients: the general EOS `p = p0 + c² (ρ - ρ0)`, the generalised wall
//! (Adami, Hu & Adams 2012) and the transport-velocity formulation (Adami, Hu & Adams 2013),
//! each against what it must do exactly or analytically.

use wcsph_core::{Aabb, DensityMethod, Domain, Eos, Kind, Params, ParticleInit, Viscosity, WallSums, World};

const DX: f64 = 0.025;
const RHO0: f64 = 1.0;
const C: f64 = 10.0;

type W = World<f64, 4096, 4096, 4096>;

fn periodic(n: usize) -> Params {
    let mut p = Params::DEFAULT;
    p.h = DX;
    p.c = C;
    p.dt = 0.2 * DX / C;
    p.rho0 = RHO0;
    p.nu = 0.01;
    p.viscosity = Viscosity::Morris;
    p.domain = Domain { bounds: Aabb::new([0.0, 0.0], [n as f64 * DX, n as f64 * DX]), periodic: [true, true] };
    p
}

fn lattice(w: &mut W, n: usize, v: impl Fn(f64, f64) -> [f64; 2]) {
    for ix in 0..n {
        for iy in 0..n {
            let (x, y) = ((ix as f64 + 0.5) * DX, (iy as f64 + 0.5) * DX);
            let init = ParticleInit { x: [x, y], v: v(x, y), rho: RHO0, mass: RHO0 * DX * DX };
            w.push_fluid(&init).expect("push");
        }
    }
}

fn max_speed(w: &W) -> f64 {
    w.vx().iter().zip(w.vy()).map(|(a, b)| (a * a + b * b).sqrt()).fold(0.0, f64::max)
}

/// A periodic lattice at rest stays at rest: with the affine EOS (p0 = 0) alone, and with the
/// transport velocity on top (summation density, as the formulation is used), every velocity
/// stays below round-off and no particle leaves its lattice site by more than round-off.
#[test]
fn a_lattice_at_rest_stays_at_rest() {
    for (density, pb) in [
        (DensityMethod::Continuity, 0.0),
        (DensityMethod::Summation { normalise: false }, 0.0),
        (DensityMethod::Summation { normalise: false }, 100.0),
    ] {
        let n = 20;
        let mut p = periodic(n);
        p.eos = Eos::Affine { p0: 0.0 };
        p.density = density;
        p.transport_pressure = pb;
        let mut w = Box::new(W::new());
        w.configure(&p).expect("configure");
        lattice(&mut w, n, |_, _| [0.0, 0.0]);
        let x0: Vec<f64> = w.x().to_vec();
        for _ in 0..300 {
            let r = w.step().expect("step");
            assert_eq!(r.non_finite, 0);
        }
        let v = max_speed(&w);
        let drift = w.x().iter().zip(&x0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(v < 1e-10, "{density:?} p_b = {pb}: max|v| = {v:e}");
        assert!(drift < 1e-10, "{density:?} p_b = {pb}: a particle moved {drift:e} m");
    }
}

/// The transport velocity conserves momentum and mass on a periodic, sheared and perturbed
/// flow: the background-pressure shift moves particles, not momentum, and the extra stress term
/// is antisymmetric in the pair. Its shift is the one the formulation prescribes: on a lattice
/// with one displaced particle, `ṽ - v` of that particle points back towards its site.
#[test]
fn the_transport_velocity_conserves_momentum_and_regularises() {
    let n = 20;
    let mut p = periodic(n);
    p.eos = Eos::Affine { p0: 0.0 };
    p.density = DensityMethod::Summation { normalise: false };
    p.transport_pressure = 100.0;
    let mut w = Box::new(W::new());
    w.configure(&p).expect("configure");
    let l = n as f64 * DX;
    let k = 2.0 * std::f64::consts::PI / l;
    lattice(&mut w, n, |x, y| [0.3 * (k * y).sin() + 0.05, 0.2 * (k * x).cos()]);
    let mom = |w: &W| {
        let (mut px, mut py) = (0.0, 0.0);
        for i in 0..w.len() {
            px += w.mass()[i] * w.vx()[i];
            py += w.mass()[i] * w.vy()[i];
        }
        (px, py)
    };
    let m0 = mom(&w);
    let mass0: f64 = w.mass().iter().sum();
    for _ in 0..200 {
        let r = w.step().expect("step");
        assert_eq!((r.non_finite, r.out_of_domain), (0, 0));
    }
    let m1 = mom(&w);
    let scale = mass0 * 0.3;
    assert!((m1.0 - m0.0).abs() < 1e-9 * scale, "x momentum {m0:?} -> {m1:?}");
    assert!((m1.1 - m0.1).abs() < 1e-9 * scale, "y momentum {m0:?} -> {m1:?}");

    // one particle displaced by dx/5 along +x is driven back along -x by the shift alone
    let mut w = Box::new(W::new());
    let mut p = periodic(n);
    p.eos = Eos::Affine { p0: 0.0 };
    p.density = DensityMethod::Summation { normalise: false };
    p.viscosity = Viscosity::None;
    p.transport_pressure = 100.0;
    w.configure(&p).expect("configure");
    let moved = 10 * n + 10;
    for ix in 0..n {
        for iy in 0..n {
            let shift = if ix * n + iy == moved { 0.2 * DX } else { 0.0 };
            let (x, y) = ((ix as f64 + 0.5) * DX + shift, (iy as f64 + 0.5) * DX);
            w.push_fluid(&ParticleInit { x: [x, y], v: [0.0, 0.0], rho: RHO0, mass: RHO0 * DX * DX }).expect("push");
        }
    }
    let x_before = w.x()[moved];
    let mut w_off = Box::new(W::new());
    let mut q = p;
    q.transport_pressure = 0.0;
    w_off.configure(&q).expect("configure");
    for i in 0..w.len() {
        let init = ParticleInit { x: [w.x()[i], w.y()[i]], v: [0.0, 0.0], rho: RHO0, mass: RHO0 * DX * DX };
        w_off.push_fluid(&init).expect("push");
    }
    w.step().expect("step");
    w_off.step().expect("step");
    // the same velocities (the shift changes only the drift in the first step) ...
    assert_eq!(w.vx()[moved], w_off.vx()[moved]);
    // ... and a drift back towards the site: dt (ṽ - v) < 0, of the size p_b dt² / (ρ h)
    let shift = (w.x()[moved] - x_before) - (w_off.x()[moved] - x_before);
    let scale = 100.0 * p.dt * p.dt / (RHO0 * DX);
    assert!(shift < -1e-3 * scale && shift > -10.0 * scale, "shift {shift:e}, scale {scale:e}");
}

/// A tank at rest under gravity, fluid above a floor of three wall layers: the generalised
/// wall's extrapolated pressure is the hydrostatic pressure at the wall particle's depth (to the
/// accuracy of the density's linearisation), its density the inverse EOS of it, and the no-slip
/// viscous velocity of a floor under a uniformly moving fluid is `-U`.
#[test]
fn the_generalised_wall_extrapolates_the_hydrostatic_pressure() {
    let g = 1.0;
    let (nx, ny) = (30usize, 20usize);
    let depth = ny as f64 * DX;
    for eos in [Eos::Affine { p0: 0.0 }, Eos::Linear, Eos::Tait { gamma: 7 }] {
        let mut p = Params::DEFAULT;
        p.h = DX;
        p.c = C;
        p.dt = 0.2 * DX / C;
        p.rho0 = RHO0;
        p.eos = eos;
        p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.0 };
        p.body_force = [0.0, -g];
        p.wall_sums = WallSums::Generalised { no_slip: true };
        let lx = nx as f64 * DX;
        p.domain = Domain { bounds: Aabb::new([0.0, -4.0 * DX], [lx, depth + 4.0 * DX]), periodic: [true, false] };
        let mut w = Box::new(W::new());
        w.configure(&p).expect("configure");
        // the fluid's density from the EOS of the hydrostatic pressure (the inverse EOS, in f64)
        let rho_of = |pr: f64| match eos {
            Eos::Affine { p0 } => RHO0 + (pr - p0) / (C * C),
            Eos::Linear => pr / (C * C),
            Eos::Tait { gamma } => RHO0 * (1.0 + pr * gamma as f64 / (RHO0 * C * C)).powf(1.0 / gamma as f64),
        };
        let base = if matches!(eos, Eos::Linear) { RHO0 * C * C } else { 0.0 };
        for ix in 0..nx {
            for iy in 0..ny {
                let (x, y) = ((ix as f64 + 0.5) * DX, (iy as f64 + 0.5) * DX);
                let pr = base + RHO0 * g * (depth - y);
                let rho = rho_of(pr);
                w.push_fluid(&ParticleInit { x: [x, y], v: [0.2, 0.0], rho, mass: rho * DX * DX }).expect("push");
            }
            for layer in 0..3 {
                let y = -(layer as f64 + 0.5) * DX;
                let x = (ix as f64 + 0.5) * DX;
                w.push_wall(&ParticleInit { x: [x, y], v: [0.0, 0.0], rho: RHO0, mass: RHO0 * DX * DX }).expect("push");
            }
        }
        w.initial_limits().expect("evaluate");
        let mut worst: f64 = 0.0;
        for i in 0..w.len() {
            if w.kinds()[i] != Kind::Wall {
                continue;
            }
            let y = w.y()[i];
            let got = w.p()[i];
            if 0.5 * DX - y >= 3.0 * DX - 1e-12 {
                // no fluid particle within the support: the rest state, which no fluid sees
                let rest = if matches!(eos, Eos::Linear) { RHO0 * C * C } else { 0.0 };
                assert_eq!((got, w.rho_eval()[i]), (rest, RHO0), "{eos:?}: unseen wall particle at y = {y}");
                continue;
            }
            let expect = base + RHO0 * g * (depth - y);
            worst = worst.max((got - expect).abs() / (RHO0 * g * depth));
            let rho = w.rho_eval()[i];
            assert!((rho - rho_of(got)).abs() < 1e-9 * RHO0, "{eos:?}: ρ_w {rho} for p_w {got}");
        }
        assert!(worst < 0.01, "{eos:?}: wall pressure off the hydrostatic one by {worst:.4} of ρ g H");
        let (gvx, _) = w.viscous_velocity();
        for i in 0..w.len() {
            if w.kinds()[i] == Kind::Wall && 0.5 * DX - w.y()[i] < 3.0 * DX - 1e-12 {
                assert!((gvx[i] + 0.2).abs() < 1e-12, "no-slip velocity {} (expected -0.2)", gvx[i]);
            }
        }
    }
}

/// The fringe zone relaxes the velocity to its target at the rate it is given: on a periodic
/// lattice at rest with a zone over x = 0.1-0.4 m (inviscid, and c = 0.1 m/s so that the
/// compression at the zone's ends pushes back by under 1 %), a particle inside follows
/// `v = u_t (1 − Π (1 − kdt σ))` (σ = rate (4ξ(1−ξ))², the first kick half a step) over 20
/// steps, for the uniform and the Poiseuille target;
/// particles outside the zone and its kernel support barely move, no y-velocity appears, and a
/// rate with `rate · dt > 1` is refused.
#[test]
fn the_fringe_relaxes_to_its_target() {
    use wcsph_core::{Fringe, FringeProfile, ParamError};
    let n = 20;
    let side = n as f64 * DX;
    for profile in [FringeProfile::Uniform, FringeProfile::Poiseuille { y: [0.0, side] }] {
        let mut p = periodic(n);
        p.eos = Eos::Affine { p0: 0.0 };
        p.c = 0.1;
        p.viscosity = Viscosity::None;
        p.nu = 0.0;
        p.fringe = Fringe { x: [0.1, 0.4], rate: 100.0, speed: 1.0, profile };
        let mut w = Box::new(W::new());
        w.configure(&p).expect("configure");
        lattice(&mut w, n, |_, _| [0.0, 0.0]);
        let steps = 20;
        for _ in 0..steps {
            assert_eq!(w.step().expect("step").non_finite, 0);
        }
        let target = |y: f64| match profile {
            FringeProfile::Uniform => 1.0,
            FringeProfile::Poiseuille { y: [a, b] } => {
                let s = (y - a) / (b - a);
                6.0 * s * (1.0 - s)
            }
        };
        let mut checked = 0;
        for i in 0..w.len() {
            let (x, y, vx, vy) = (w.x()[i], w.y()[i], w.vx()[i], w.vy()[i]);
            assert!(vy.abs() < 1e-3, "{profile:?}: vy = {vy} at ({x}, {y})");
            let xi = (x - 0.1) / 0.3;
            if (0.4..=0.6).contains(&xi) {
                let b = 4.0 * xi * (1.0 - xi);
                let sigma = p.fringe.rate * b * b;
                let keep: f64 = (0..steps).map(|k| 1.0 - sigma * if k == 0 { 0.5 * p.dt } else { p.dt }).product();
                let want = target(y) * (1.0 - keep);
                assert!((vx - want).abs() < 0.01 * want + 1e-4, "{profile:?}: vx = {vx}, want {want} at ({x}, {y})");
                checked += 1;
            }
            let gap = (0.1 - x).max(x - 0.4);
            if gap > 3.0 * DX + 0.01 && (x < 0.1 || x > 0.4) {
                assert!(vx.abs() < 0.05, "{profile:?}: vx = {vx} at x = {x}, outside the zone");
            }
        }
        assert!(checked >= 40, "{checked} particles checked");
    }
    let mut p = periodic(n);
    p.fringe = Fringe { x: [0.1, 0.4], rate: 1.01 / p.dt, speed: 1.0, profile: FringeProfile::Uniform };
    let mut w = Box::new(W::new());
    let err = w.configure(&p).expect_err("too stiff");
    assert!(matches!(err, wcsph_core::WorldError::Param(ParamError::FringeTooStiff { .. })), "{err:?}");
}
