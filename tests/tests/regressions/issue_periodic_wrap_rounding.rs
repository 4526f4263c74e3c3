//! Found by the `wall_penetration` fuzz target (its `envelope_scan` example): on a periodic
//! axis, a particle that crosses the lower bound by less than half an ulp of the period wraps
//! to exactly the upper bound, outside the domain.
//!
//! **Fixed** in ece8797: `Grid::wrap` now maps a wrapped value that rounds onto or past a bound to
//! the origin. The test guards the fix.
//!
//! `Grid::wrap` (core/src/grid.rs) maps `v < origin` to `v + extent`. In `f32`, with the domain
//! `[0, 1)` and `v = -1e-9`, `v + 1.0` rounds to `1.0` = `origin + extent`, which the grid
//! treats as outside (`rel < extent` fails): the particle is not binned for a step (it sees no
//! neighbours and nobody sees it) and `StepReport::out_of_domain` counts it, in a scene whose
//! every axis is periodic. The same happens for any `v` in `[-ulp(extent)/2, 0)` relative to
//! the origin. The fix suggested: after adding the period, map a result `>= hi` to `origin` (or
//! keep the
//! largest value below `hi`).

use wcsph_core::{Aabb, Domain, Eos, KernelKind, Params, ParticleInit, Viscosity, World};

fn params() -> Params {
    let mut p = Params::DEFAULT;
    p.kernel = KernelKind::Quintic;
    p.h = 0.05;
    p.c = 1.0;
    p.dt = 2e-9;
    p.eos = Eos::Linear;
    p.viscosity = Viscosity::None;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]),
        periodic: [true, true],
    };
    p
}

#[test]

fn a_particle_crossing_the_lower_periodic_bound_stays_in_the_domain() {
    let mut w = World::<f32, 4, 1024>::new();
    w.configure(&params()).expect("configure");
    // a lone particle (no neighbour: no force), 1e-9 m right of the lower x bound, moving left
    // by 2e-9 m in the step: it lands at -1e-9 m, which wraps to 1.0 in f32
    w.push_fluid(&ParticleInit {
        x: [1e-9, 0.5],
        v: [-1.0, 0.0],
        rho: 1000.0,
        mass: 2.5,
    })
    .expect("push");
    let r = w.step().expect("step");
    let x = w.x()[0];
    assert!(
        (0.0..1.0).contains(&x),
        "x = {x} after the wrap, outside [0, 1)"
    );
    assert_eq!(
        r.out_of_domain, 0,
        "a fully periodic scene reports a particle out of the domain"
    );
}

/// The same crossing in `f64` lands inside (the wrap has room there), so only the rounding of
/// the scalar type is at fault.
#[test]
fn the_same_crossing_in_f64_stays_in_the_domain() {
    let mut w = World::<f64, 4, 1024>::new();
    w.configure(&params()).expect("configure");
    w.push_fluid(&ParticleInit {
        x: [1e-9, 0.5],
        v: [-1.0, 0.0],
        rho: 1000.0,
        mass: 2.5,
    })
    .expect("push");
    let r = w.step().expect("step");
    assert!((0.0..1.0).contains(&w.x()[0]));
    assert_eq!(r.out_of_domain, 0);
}

/// Found by `scene_step` after the first fix: the wrap tested its result against `hi = origin +
/// extent` (rounded), but the grid bins with `v - origin < extent` (rounded differently), and
/// the two can disagree at the last bit. **Fixed** in 3fce484 (the wrap now uses the binning's
/// predicate). In `f32` with origin `-2.9965209e-5` and extent
/// `3.0744588e-5`, a particle at the origin moving down by 1e-12 m wraps to `7.7937693e-7`,
/// which is below `hi = 7.7937875e-7` but has `v - origin` rounding to the extent: outside for
/// the grid.
#[test]
fn the_wrap_and_the_binning_agree_on_the_upper_bound() {
    let lo = -2.9965209250804037e-05; // an f32 value
    let ext = 3.074458800256252e-05; // an f32 value
    let mut p = params();
    p.h = 3e-6;
    p.dt = 1e-12;
    p.domain = Domain {
        bounds: Aabb::new([0.0, lo], [1e-4, lo + ext]),
        periodic: [false, true],
    };
    let mut w = World::<f32, 4, 1024>::new();
    w.configure(&p).expect("configure");
    w.push_fluid(&ParticleInit {
        x: [5e-5, lo],
        v: [0.0, -1.0],
        rho: 1000.0,
        mass: 1e-8,
    })
    .expect("push");
    let r = w.step().expect("step");
    let y = w.y()[0];
    let rel = y - lo as f32;
    assert!(
        rel >= 0.0 && rel < ext as f32,
        "y = {y:e}: y - origin = {rel:e}, extent {ext:e}"
    );
    assert_eq!(
        r.out_of_domain, 0,
        "a particle on a periodic axis is out of the domain"
    );
}

/// Found by `scene_step` in CI (crash input `crash-ae261b40…`, an `f64` scene): a particle that
/// moved to just below the rounded upper bound `origin + extent` was not wrapped (the wrap
/// tested `v >= origin + extent`), yet `v - origin` rounds to the extent, so the grid counted it
/// out of the domain. **Fixed**: the wrap decides inside or outside by the binning's predicate
/// (`0 <= v - origin < extent`) before it wraps. Origin, extent and the move are the crash's.
#[test]
fn a_particle_just_below_the_rounded_upper_bound_is_wrapped() {
    let lo = -0.000450298280754746;
    let ext = 0.0005403579369056953;
    let x0 = 6.754474211321192e-5;
    let dt = 1e-6;
    let vx = 2.2514914037737305e-5 / dt;
    let x1 = x0 + dt * vx;
    // the premise: the landing point is below `lo + ext` yet `x1 - lo` rounds to the extent
    assert!(x1 < lo + ext && x1 - lo >= ext, "x1 = {x1:e} does not reproduce the rounding");
    let mut p = params();
    p.h = 3e-5;
    p.dt = dt;
    p.domain = Domain {
        bounds: Aabb::new([lo, 0.0], [lo + ext, 1e-3]),
        periodic: [true, false],
    };
    let mut w = World::<f64, 4, 1024>::new();
    w.configure(&p).expect("configure");
    w.push_fluid(&ParticleInit {
        x: [x0, 5e-4],
        v: [vx, 0.0],
        rho: 1000.0,
        mass: 1e-6,
    })
    .expect("push");
    let r = w.step().expect("step");
    let x = w.x()[0];
    let rel = x - lo;
    assert!(rel >= 0.0 && rel < ext, "x = {x:e}: x - origin = {rel:e}, extent {ext:e}");
    assert_eq!(r.out_of_domain, 0, "a particle on a periodic axis is out of the domain");
}
