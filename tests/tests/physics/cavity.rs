//! The paper's shear cavity (SPEC §5.1) under each wall model, and its Liu & Liu variant.
//!
//! These step the solver for thousands of steps; the test profile builds with opt-level 3.

use wcsph::scenes::case;
use wcsph::engine::run::{run, RunOptions, Summary};
use wcsph::scenes::Scene;
use wcsph::engine::sim::{with_engine, Engine, Snapshot};
use wcsph_tests::repo;

fn load(name: &str) -> Scene {
    case::load(&repo(name)).expect("case loads")
}

fn go(scene: &Scene) -> anyhow::Result<Summary> {
    run(scene, &RunOptions::default())
}

/// Paper Fig. 4: without a reaction force (walls still in the sums) particles leave the cavity,
/// and the run reports them instead of failing.
#[test]
fn without_wall_model_particles_leave_and_are_reported() {
    let mut s = load("cases/cavity_paper.toml");
    s.set_wall("none").expect("wall");
    s.steps = 1000;
    let r = go(&s).expect("runs");
    assert!(r.max_penetrations > 0, "expected escapes, got {r:?}");
    assert_eq!(r.status, "completed");
    assert_eq!(r.fluid_particles, 1600);
    // the first step with a particle through: none before it, some at it
    let first = r.first_penetration_step.expect("the first escape's step");
    assert!(first >= 1 && first <= 1000, "{first}");
    s.steps = first - 1;
    if s.steps > 0 {
        let before = go(&s).expect("runs");
        assert_eq!((before.max_penetrations, before.first_penetration_step), (0, None), "{before:?}");
    }
    s.steps = first;
    let at = go(&s).expect("runs");
    assert!(at.penetrations > 0 && at.first_penetration_step == Some(first), "{at:?}");
}

/// Paper Fig. 4 literally: no dummy particles in the sums and no wall model.
#[test]
fn without_dummy_particles_particles_leave() {
    let mut s = load("cases/cavity_paper.toml");
    s.set_wall("none").expect("wall");
    s.params.walls_are_sources = false;
    s.steps = 500;
    let r = go(&s).expect("runs");
    assert!(r.max_penetrations > 100, "{r:?}");
}

/// The Liu & Liu variant (walls at dx/2, cubic spline, normalised summation density, XSPH,
/// Lennard-Jones): all 1600 particles stay inside for the paper's 3000 steps, density within
/// 0.1 % of ρ0.
#[test]
fn liu_variant_keeps_every_particle_inside() {
    let s = load("cases/cavity_liu.toml");
    let r = go(&s).expect("runs");
    assert_eq!(r.steps, 3000);
    assert_eq!(r.max_penetrations, 0, "{r:?}");
    assert_eq!(r.max_out_of_domain, 0);
    assert!(r.rho_min > 999.0 && r.rho_max < 1001.0, "{r:?}");
}

/// Paper Fig. 5 target: with the collision wall all 1600 particles stay inside for 3000 steps
/// (one layer of dummy particles at dx, quintic kernel, continuity, p = c²ρ; the impulse form
/// with its drift guard, docs/collision_wall.md).
#[test]
fn collision_wall_keeps_every_particle_inside() {
    let s = load("cases/cavity_paper.toml");
    let r = go(&s).expect("runs");
    assert_eq!(r.status, "completed", "{r:?}");
    assert_eq!(r.max_penetrations, 0, "{r:?}");
    assert_eq!(r.first_penetration_step, None, "{r:?}");
    assert_eq!(r.max_out_of_domain, 0, "{r:?}");
}

/// Without its drift guard the impulse lets particles through at the top-right corner (2 by
/// step 3000, docs/collision_wall.md), and the literal acceleration blows up at step 1285: the
/// two forms the guard and the impulse replace, kept so that the comparison stays measured.
#[test]
fn the_unguarded_and_literal_forms_do_not_hold_the_paper_cavity() {
    use wcsph_core::{CollisionForm, WallModel};
    let mut s = load("cases/cavity_paper.toml");
    if let WallModel::Collision { form, .. } = &mut s.params.wall {
        *form = CollisionForm::ImpulseUnguarded;
    }
    let r = go(&s).expect("runs");
    assert!(r.max_penetrations > 0, "{r:?}");
    let mut s = load("cases/cavity_paper.toml");
    if let WallModel::Collision { form, approach_only, .. } = &mut s.params.wall {
        *form = CollisionForm::Literal;
        *approach_only = false;
    }
    s.steps = 1300;
    let e = go(&s).expect_err("blows up");
    assert!(e.to_string().contains("blew up: stopped at step 1285"), "{e}");
}

/// The collision run of the paper case stays finite and reports, whatever it penetrates.
#[test]
fn collision_wall_run_is_reported_in_full() {
    let mut s = load("cases/cavity_paper.toml");
    s.steps = 600;
    let r = go(&s).expect("runs");
    assert_eq!(r.status, "completed");
    assert_eq!(r.non_finite, 0);
    assert!(r.max_speed < 0.01, "{r:?}");
}

/// f32 (the product) and f64 agree closely on the cavity: the velocity field after 600 steps
/// differs by less than 0.1 % of the lid speed.
#[test]
fn f32_and_f64_runs_agree() {
    let mut s = load("cases/cavity_liu.toml");
    s.steps = 600;
    let steps = s.steps;
    let snap = |e: &mut dyn Engine| -> anyhow::Result<Snapshot> {
        for _ in 0..steps {
            e.step().map_err(|err| anyhow::anyhow!("{err}"))?;
        }
        Ok(e.snapshot())
    };
    let a = with_engine::<f32, _, _>(&s, snap).expect("f32");
    let b = with_engine::<f64, _, _>(&s, snap).expect("f64");
    let u = 1e-3;
    let mut worst = 0.0f64;
    for i in 0..a.len() {
        worst = worst.max((a.vx[i] - b.vx[i]).abs().max((a.vy[i] - b.vy[i]).abs()) / u);
    }
    assert!(worst < 1e-3, "largest velocity difference {worst:e} U");
    assert!(worst > 0.0, "f32 and f64 cannot agree to the bit");
}
