//! The dam break (host/src/studies/dambreak.rs): a coarse column (a/20) to T = 1 with each wall model.

use wcsph::studies::dambreak::{self, Geometry};
use wcsph_tests::repo;

/// `cases/dam_break.toml` is what `case_toml(40)` writes (regenerate with
/// `WCSPH_WRITE_CASES=1 cargo test -p wcsph-tests --test physics dambreak`).
#[test]
fn case_file_is_generated() {
    let text = dambreak::case_toml(40);
    let path = repo("cases/dam_break.toml");
    if std::env::var_os("WCSPH_WRITE_CASES").is_some() {
        std::fs::write(&path, &text).expect("write case");
    }
    let on_disk = std::fs::read_to_string(&path).expect("read case");
    assert_eq!(on_disk, text, "cases/dam_break.toml is stale");
    let scene = wcsph::scenes::case::parse(&text, "dam_break.toml").expect("parses");
    assert_eq!(scene.n_fluid(), 40 * 80);
    let g = Geometry::of(&scene).expect("geometry");
    assert!((g.a - 1.0).abs() < 1e-9 && (g.g - 9.81).abs() < 1e-12);
    assert!(g.x_wall.abs() < 1e-9 && g.y_floor.abs() < 1e-9);
}

/// A coarse column (a/20, 20 × 40 fluid particles) to T = 1 with each wall model: the front
/// against Martin & Moyce and Koshizuka & Oka's experiment within 10 % (measured at a/20: see
/// the report in the commit), no particle through the floor or the walls, none lost.
#[test]
fn coarse_dam_break_front_and_no_penetration() {
    let base = wcsph::scenes::case::parse(&dambreak::case_toml(20), "dam_break_a20.toml").expect("parses");
    let refs = dambreak::references(&wcsph_tests::reference("")).expect("references");
    for wall in ["collision", "lennard-jones"] {
        let mut s = base.clone();
        s.set_wall(wall).expect("wall");
        let geo = dambreak::prepare(&mut s).expect("prepare");
        let steps = ((1.0 / (2.0 * geo.g / geo.a).sqrt()) / s.params.dt).ceil() as u64;
        let run = dambreak::run_scene(&s, geo, steps, 10, 1).expect("runs");
        assert!(run.failure.is_none(), "{wall}: {:?}", run.failure);
        assert_eq!(run.max_penetrations, 0, "{wall}: penetrations");
        assert_eq!(run.max_out_of_domain, 0, "{wall}: lost");
        let last = run.samples.last().expect("samples");
        assert!((last.big_t - 1.0).abs() < 0.01);
        for e in dambreak::errors(&run, &refs) {
            if e.reference == "Martin & Moyce front" || e.reference == "Koshizuka & Oka experiment"
            {
                assert!(e.points >= 2, "{wall}: {e:?}");
                assert!(e.max_rel < 0.10, "{wall}: front error {e:?}");
                // where it is largest: a reference time in the compared range
                assert!(e.max_at > 0.0 && e.max_at <= e.up_to + 1e-9, "{wall}: {e:?}");
            }
        }
    }
}

/// `[initial] hydrostatic = true` starts a case the way `wcsph dambreak` does: the same
/// densities and masses, bit for bit, so `wcsph run` of such a case is the dam break's run.
#[test]
fn hydrostatic_case_key_is_the_dam_breaks_start() {
    let text = dambreak::case_toml(20);
    let mut by_study = wcsph::scenes::case::parse(&text, "dam_break_a20.toml").expect("parses");
    dambreak::prepare(&mut by_study).expect("prepare");
    let keyed = wcsph::scenes::case::parse(&format!("{text}\n[initial]\nhydrostatic = true\n"), "keyed.toml")
        .expect("parses");
    assert!(keyed.hydrostatic);
    assert_eq!(keyed.particles, by_study.particles);
    // the study does not apply it twice
    let mut again = keyed.clone();
    dambreak::prepare(&mut again).expect("prepare");
    assert_eq!(again.particles, keyed.particles);
}

/// The sampled penetration depth: 0 for the initial column, and the distance beyond the wall
/// line, in spacings, of a fluid particle put past the far wall or under the floor; the
/// container's own count (`Barriers::penetrated`) agrees on which particles are through.
#[test]
fn penetration_depth_is_the_distance_beyond_the_wall_line() {
    let mut scene = wcsph::scenes::case::parse(&dambreak::case_toml(20), "dam_break_a20.toml").expect("parses");
    let geo = dambreak::prepare(&mut scene).expect("prepare");
    let fluid: Vec<usize> = (0..scene.particles.len())
        .filter(|&i| scene.particles[i].kind == wcsph::scenes::Kind::Fluid)
        .collect();
    let mut snap = wcsph::engine::sim::Snapshot {
        kind: scene.particles.iter().map(|p| p.kind).collect(),
        x: scene.particles.iter().map(|p| p.x[0]).collect(),
        y: scene.particles.iter().map(|p| p.x[1]).collect(),
        ..Default::default()
    };
    assert_eq!(dambreak::penetration_depth(&snap, &scene, geo.dx), 0.0);
    let through = |s: &wcsph::engine::sim::Snapshot| {
        fluid.iter().filter(|&&i| scene.params.barriers.penetrated(scene.params.domain.periodic, s.x[i], s.y[i])).count()
    };
    assert_eq!(through(&snap), 0);
    // one particle 0.3 dx past the far wall (x = 4 a), one 0.1 dx under the floor
    snap.x[fluid[0]] = geo.x_wall + 4.0 * geo.a + 0.3 * geo.dx;
    snap.y[fluid[1]] = geo.y_floor - 0.1 * geo.dx;
    let d = dambreak::penetration_depth(&snap, &scene, geo.dx);
    assert!((d - 0.3).abs() < 1e-9, "depth {d}");
    assert_eq!(through(&snap), 2);
    // a wall particle outside the container is not a penetration
    let w = (0..scene.particles.len()).find(|&i| scene.particles[i].kind != wcsph::scenes::Kind::Fluid).expect("walls");
    snap.x[w] = geo.x_wall - 10.0 * geo.dx;
    assert!((dambreak::penetration_depth(&snap, &scene, geo.dx) - 0.3).abs() < 1e-9);
}
