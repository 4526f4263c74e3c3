//! `wcsph_core::scenes::paper_cavity*` (the built-in scene the firmware runs) against the
//! host's case loader: for 40 × 40 it is `cases/cavity_paper.toml`, bit for bit.

use wcsph::scenes::case;
use wcsph::scenes::Scene;
use wcsph::engine::sim::with_engine;
use wcsph_core::scenes::{self, PAPER_COLLISION, PAPER_LENNARD_JONES};
use wcsph_core::{Kind, ParticleInit, World};
use wcsph_tests::repo;

const STEPS: u64 = 50;

fn case_scene() -> Scene {
    case::load(&repo("cases/cavity_paper.toml")).expect("cavity_paper.toml loads")
}

fn scene_particles(per_side: u32) -> Vec<(Kind, ParticleInit)> {
    let mut v = Vec::new();
    scenes::paper_cavity_particles(per_side, |k, p| v.push((k, p)));
    v
}

/// Steps a world built by `scenes::build_paper_cavity` and returns its digest after each step.
fn scene_digests(per_side: u32, steps: u64) -> Vec<u64> {
    // a world of this capacity is ~200 KB: give it a thread with room
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let mut w = World::<f32, 2048, 4096>::new();
            scenes::build_paper_cavity(&mut w, per_side, PAPER_COLLISION).expect("scene builds");
            let mut d = vec![w.digest()];
            for _ in 0..steps {
                let r = w.step().expect("steps");
                assert_eq!(r.non_finite, 0);
                d.push(w.digest());
            }
            d
        })
        .expect("thread starts")
        .join()
        .expect("world thread")
}

#[test]
fn paper_cavity_params_equal_the_case_file() {
    let s = case_scene();
    assert_eq!(scenes::paper_cavity(40, s.wall_choices.get("collision").unwrap_or_default()), s.params);
    assert_eq!(s.wall_choices.get("collision").unwrap_or_default(), PAPER_COLLISION);
    assert_eq!(s.wall_choices.get("lennard-jones").unwrap_or_default(), PAPER_LENNARD_JONES);
    assert_eq!(s.params.wall, PAPER_COLLISION);
}

#[test]
fn paper_cavity_particles_equal_the_case_file() {
    let s = case_scene();
    let ours = scene_particles(40);
    assert_eq!(ours.len(), s.particles.len());
    assert_eq!(ours.len(), scenes::paper_cavity_len(40));
    for (i, ((k, p), q)) in ours.iter().zip(&s.particles).enumerate() {
        assert_eq!(*k, q.kind, "particle {i}");
        // exact: the same f64 bits
        assert_eq!(
            (p.x, p.v, p.rho, p.mass),
            (q.x, q.v, q.rho, q.mass),
            "particle {i}"
        );
    }
    let fluid = ours.iter().filter(|(k, _)| *k == Kind::Fluid).count();
    assert_eq!((fluid, ours.len() - fluid), (1600, 160));
}

#[test]
fn paper_cavity_digest_equals_the_case_file_after_50_steps() {
    let s = case_scene();
    let from_case = with_engine::<f32, _, _>(&s, |e| {
        let mut d = vec![e.digest()];
        for _ in 0..STEPS {
            e.step().map_err(|err| anyhow::anyhow!("{err}"))?;
            d.push(e.digest());
        }
        Ok(d)
    })
    .expect("case world runs");
    let from_scene = scene_digests(40, STEPS);
    assert_eq!(from_case.len(), from_scene.len());
    for (step, (a, b)) in from_case.iter().zip(&from_scene).enumerate() {
        assert_eq!(
            a, b,
            "digests differ after step {step}: case {a:016x}, scenes {b:016x}"
        );
    }
}

/// Smaller cavities (the firmware's M0 size among them) build, validate and run.
#[test]
fn small_paper_cavities_run() {
    for per_side in [2u32, 6, 8, 13] {
        let d = scene_digests(per_side, 5);
        assert_eq!(d.len(), 6);
        assert!(
            d.windows(2).all(|w| w[0] != w[1]),
            "per_side {per_side}: the state did not change"
        );
    }
}

/// A Lennard-Jones wall whose cut-off is at most half the wall particles' spacing is force-free
/// on the midlines between neighbouring wall particles (the L/12 cylinder let fluid into its
/// body through them): the scene says so, and says nothing once r0 closes the gaps or with the
/// collision wall.
#[test]
fn lennard_jones_gaps_between_wall_particles_are_noted() {
    let mut s = case::load(&repo("cases/square_cylinder_fringe_8.toml")).expect("loads");
    s.set_wall("lennard-jones").expect("lj");
    let dx = 0.125;
    let wcsph_core::WallModel::LennardJones { r0, .. } = s.params.wall else { panic!("{:?}", s.params.wall) };
    assert!((r0 - 0.5 * dx).abs() < 1e-12, "{r0}");
    let notes = s.notes();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].contains("Lennard-Jones cut-off r0 = 0.0625") && notes[0].contains("spacing 0.125"), "{notes:?}");
    if let wcsph_core::WallModel::LennardJones { r0, .. } = &mut s.params.wall {
        *r0 = 0.75 * dx;
    }
    assert!(s.notes().is_empty(), "{:?}", s.notes());
    s.set_wall("collision").expect("collision");
    assert!(s.notes().is_empty(), "{:?}", s.notes());
}
