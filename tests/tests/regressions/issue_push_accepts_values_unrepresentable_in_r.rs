//! Found by the `scene_step` fuzz target: `World::push_fluid` / `push_wall` accept a value
//! that is finite as `f64` but not in the world's scalar type, so a non-finite value enters
//! the state without being refused, and a non-finite mass is never reported.
//!
//! **Fixed** in ff7904a: `push_*` now also checks the values converted to `R` (the parameter
//! half, `issue_configure_accepts_params_unrepresentable_in_r`, in f9dd7f0). The tests guard
//! the fix.
//!
//! `push` (core/src/world/) checks `p.x, p.v, p.rho, p.mass` with `f64::is_finite` and then
//! stores `R::from_f64` of them. In an `f32` world a mass of `1e301` (or a coordinate of `1e39`)
//! becomes `inf`. The crate's non-finite policy says inputs are checked where they enter; the
//! step report counts position, velocity, density and pressure but not mass, so an infinite
//! wall mass in a scene without fluid nearby shows nowhere (`StepReport::non_finite == 0`)
//! while the saved `State` holds `inf`. The fix: check the converted values in `push` and
//! return `WorldError::NonFiniteInput`. The same held for the parameters converted in
//! `Consts::new` (e.g. `c = 1e20` gives `c² = inf` in `f32`), which `configure` accepted.

use wcsph_core::{Aabb, Domain, Params, ParticleInit, Viscosity, World, WorldError};

fn world() -> World<f32, 4, 1024> {
    let mut p = Params::DEFAULT;
    p.h = 0.1;
    p.c = 1.0;
    p.dt = 1e-3;
    p.viscosity = Viscosity::None;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]),
        periodic: [false, false],
    };
    let mut w = World::new();
    w.configure(&p).expect("configure");
    w
}

#[test]
fn a_mass_that_overflows_f32_is_refused() {
    let mut w = world();
    let q = ParticleInit {
        x: [0.5, 0.5],
        v: [0.0, 0.0],
        rho: 1000.0,
        mass: 2e301,
    };
    assert_eq!(
        w.push_wall(&q),
        Err(WorldError::NonFiniteInput { index: 0 })
    );
}

#[test]
fn a_position_that_overflows_f32_is_refused() {
    let mut w = world();
    let q = ParticleInit {
        x: [1e39, 0.5],
        v: [0.0, 0.0],
        rho: 1000.0,
        mass: 1.0,
    };
    assert_eq!(
        w.push_fluid(&q),
        Err(WorldError::NonFiniteInput { index: 0 })
    );
}

/// What the bug led to: an infinite wall mass, stepped, reported nowhere.
#[test]
fn an_infinite_mass_does_not_go_unreported() {
    let mut w = world();
    let q = ParticleInit {
        x: [0.5, 0.5],
        v: [0.0, 0.0],
        rho: 1000.0,
        mass: 2e301,
    };
    if w.push_wall(&q).is_err() {
        return; // refused on entry: fixed
    }
    let r = w.step().expect("step");
    let state_finite = w.state().mass.iter().all(|m| m.is_finite());
    assert!(
        state_finite || r.non_finite > 0,
        "state holds mass {:?}, report says non_finite = 0",
        w.mass()
    );
}
