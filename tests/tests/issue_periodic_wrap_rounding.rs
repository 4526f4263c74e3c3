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
