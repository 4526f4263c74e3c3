//! Found by the `scene_step` fuzz target (the parameter half of the finding whose particle half
//! was `issue_push_accepts_values_unrepresentable_in_r`, fixed in `push_*`): `World::configure`
//! accepts parameters that are valid as `f64` but whose constants overflow or vanish in the
//! world's scalar type.
//!
//! **Fixed** in f9dd7f0: `configure` returns `WorldError::NotRepresentable` when a constant it
//! derives is not finite in `R`. The tests guard the fix.
//!
//! `configure` (core/src/world/) runs `Params::validate` on the `f64` values and then builds
//! `Consts::new` (core/src/stages/) and `Grid::new` (core/src/grid.rs) in `R` without checking
//! the results: in `f32`, `c = 1e20` gives `c² = inf` (every pressure infinite from the first
//! step); a domain 1e-313 m wide (valid: finite, max > min, with `h` below it) has an infinite cell
//! scale in `f64`, so no particle is ever binned. Nothing is silent afterwards — the step reports
//! the non-finite pressures or the out-of-domain particles — but the crate's policy is to refuse
//! bad inputs where they enter, as `push_*` now does. The fix suggested: check in `configure` that
//! the derived constants (c², 1/h, the kernel normalisation, support², 1/dt, 5/d_p², r0², D, the
//! body force, the grid's cells per metre) are finite (and non-zero where they must be) in `R`, and
//! return `WorldError::Param`.

use wcsph_core::{Aabb, Domain, Params, Viscosity, World};

fn params() -> Params {
    let mut p = Params::DEFAULT;
    p.h = 0.1;
    p.c = 1.0;
    p.dt = 1e-3;
    p.viscosity = Viscosity::None;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [1.0, 1.0]),
        periodic: [false, false],
    };
    p
}

#[test]
fn a_sound_speed_whose_square_overflows_f32_is_refused() {
    let mut p = params();
    p.c = 1e20;
    p.dt = 1e-24; // keeps c dt / h small, as a user scaling both would
    assert!(p.validate().is_ok(), "valid in f64");
    let mut w = World::<f32, 4, 1024>::new();
    assert!(w.configure(&p).is_err(), "c² = 1e40 is infinite in f32");
}

#[test]
fn a_domain_too_small_for_the_cell_scale_is_refused() {
    let mut p = params();
    p.h = 1e-315;
    p.domain = Domain {
        bounds: Aabb::new([0.0, 0.0], [1e-313, 1e-313]),
        periodic: [false, false],
    };
    assert!(p.validate().is_ok(), "valid in f64");
    let mut w = World::<f64, 4, 2048>::new();
    // 1e-313 / 3e-315 = 33 cells per axis, cells per metre 33 / 1e-313 = inf
    assert!(
        w.configure(&p).is_err(),
        "the grid's cell scale is infinite"
    );
}

/// The same scenes with ordinary numbers configure, as they should.
#[test]
fn the_same_scenes_at_ordinary_scales_configure() {
    let mut w = World::<f32, 4, 1024>::new();
    assert!(w.configure(&params()).is_ok());
}
