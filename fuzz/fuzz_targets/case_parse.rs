//! Case parsing never panics: any text is an error or a valid scene.
//!
//! Bytes that are not UTF-8 are skipped (a case file is read with `read_to_string`, which
//! refuses them before the parser sees them). For a scene that parses, the promises of
//! `host/src/scenes/case.rs` are checked: the parameters validate, there is fluid, every particle is
//! finite with mass > 0 and lies in the domain, the wall choices are the declared models.
//! Every error formats without panicking and names its origin.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wcsph::scenes::Kind;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match wcsph::scenes::case::parse(text, "fuzz.toml") {
        Err(e) => {
            let shown = e.to_string();
            assert!(
                shown.starts_with("fuzz.toml"),
                "error does not name the file: {shown}"
            );
            let _ = (e.key(), e.line(), e.column(), e.message());
        }
        Ok(scene) => {
            let p = scene.params;
            if let Err(e) = p.validate() {
                panic!("parsed scene whose parameters do not validate: {e}");
            }
            assert!(scene.n_fluid() >= 1, "parsed scene without fluid");
            assert!(scene.steps >= 1, "parsed scene with 0 steps");
            let b = p.domain.bounds;
            for (i, q) in scene.particles.iter().enumerate() {
                let vals = [q.x[0], q.x[1], q.v[0], q.v[1], q.rho, q.mass];
                assert!(
                    vals.iter().all(|v| v.is_finite()),
                    "particle {i} not finite: {q:?}"
                );
                assert!(q.mass > 0.0, "particle {i} mass {}", q.mass);
                assert!(
                    q.kind == Kind::Wall || q.rho > 0.0,
                    "fluid particle {i} rho {}",
                    q.rho
                );
                for a in 0..2 {
                    assert!(
                        q.x[a] >= b.min[a] && q.x[a] < b.max[a],
                        "particle {i} at {:?} outside the domain {b:?}",
                        q.x
                    );
                }
            }
            assert!(matches!(
                scene.wall_choices.get("collision").unwrap_or_default(),
                wcsph_core::WallModel::Collision { .. }
            ));
            assert!(matches!(
                scene.wall_choices.get("lennard-jones").unwrap_or_default(),
                wcsph_core::WallModel::LennardJones { .. }
            ));
        }
    }
});
