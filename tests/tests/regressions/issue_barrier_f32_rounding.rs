//! Found by the `wall_penetration` fuzz target: a fluid particle at rest exactly on a
//! penetration barrier (the edge of a solid, the line of the container) counts as penetrated
//! at step 1 in `f32`, without moving.
//!
//! **Fixed** in ece8797: `configure` now rounds the barriers to `R` once, so a particle on a line
//! stays on it. The test guards the fix.
//!
//! The penetration test (`World::diagnose`, core/src/world/) compares the stored position,
//! rounded to `f32` when the particle was pushed, with the barrier in `f64`, which was not
//! rounded. `f32(1.5e-4) = 1.50000007e-4 > 1.5e-4`, so a particle pushed at `y = 1.5e-4` on the
//! lower edge of a solid `[.., 1.5e-4] ..` is strictly inside it after rounding; likewise
//! `f32(1e-3) > 1e-3` puts a particle on the container's upper line outside. The case parser
//! accepts fluid on those lines ("not strictly inside", "inside the closed container").
//! The fix suggested: round the barriers to the world's scalar type once (in `configure`) and
//! compare in
//! that type, so a particle on a line stays on it.

use wcsph_core::{Aabb, Barriers, Domain, Params, ParticleInit, Viscosity, World, MAX_SOLIDS};

fn params(barriers: Barriers) -> Params {
    let mut p = Params::DEFAULT;
    p.h = 2.5e-5;
    p.c = 0.01;
    p.dt = 5e-5;
    p.viscosity = Viscosity::None;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [2e-3, 2e-3]),
        periodic: [false, false],
    };
    p.barriers = barriers;
    p
}

fn penetrations_after_one_step(p: &Params, at: [f64; 2]) -> u32 {
    let mut w = World::<f32, 4, 1024>::new();
    w.configure(p).expect("configure");
    w.push_fluid(&ParticleInit {
        x: at,
        v: [0.0, 0.0],
        rho: 1000.0,
        mass: 6.25e-7,
    })
    .expect("push");
    let r = w.step().expect("step");
    assert_eq!(
        (w.x()[0] as f64, w.y()[0] as f64),
        ((at[0] as f32) as f64, (at[1] as f32) as f64),
        "it did not move"
    );
    r.penetrations
}

#[test]
fn a_particle_at_rest_on_a_solid_edge_has_not_penetrated() {
    let mut solids = [None; MAX_SOLIDS];
    solids[0] = Some(Aabb::new([1.5e-4, 1.5e-4], [4.5e-4, 4.5e-4]));
    let p = params(Barriers {
        container: None,
        solids,
    });
    assert_eq!(penetrations_after_one_step(&p, [3e-4, 1.5e-4]), 0);
}

#[test]
fn a_particle_at_rest_on_the_container_line_has_not_penetrated() {
    let p = params(Barriers {
        container: Some(Aabb::new([0.0, 0.0], [1e-3, 1e-3])),
        solids: [None; MAX_SOLIDS],
    });
    assert_eq!(penetrations_after_one_step(&p, [5e-4, 1e-3]), 0);
}

/// Where the barrier is exact in `f32` (0, powers of two) the particle on the line is fine.
#[test]
fn a_particle_on_an_exact_line_has_not_penetrated() {
    let p = params(Barriers {
        container: Some(Aabb::new([0.0, 0.0], [1.0 / 1024.0, 1.0 / 1024.0])),
        solids: [None; MAX_SOLIDS],
    });
    assert_eq!(penetrations_after_one_step(&p, [5e-4, 0.0]), 0);
    assert_eq!(penetrations_after_one_step(&p, [5e-4, 1.0 / 1024.0]), 0);
}
