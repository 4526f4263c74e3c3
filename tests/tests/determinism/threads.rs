//! The digest does not depend on the thread count: every stage is in gather form.

use wcsph::scenes::case;
use wcsph::engine::run::{run, RunOptions};
use wcsph_tests::repo;

#[test]
fn digest_is_the_same_for_1_2_and_4_threads() {
    let mut scenes = Vec::new();
    for (name, wall) in [
        ("cases/cavity_paper.toml", "collision"),
        ("cases/cavity_liu.toml", "lennard-jones"),
        // the generalised wall and the transport velocity
        ("cases/cavity_paper_accurate.toml", "collision"),
    ] {
        let mut s = case::load(&repo(name)).expect("case");
        s.set_wall(wall).expect("wall");
        s.steps = 200;
        scenes.push((name.to_string(), s));
    }
    // δ-SPH and δ⁺ shifting (with its serial largest-speed reduction) under a free surface
    let text = wcsph::scenes::gen::hydrostatic(9, "collision+generalised+delta-plus", 1.0);
    let mut s = case::parse(&text, "tank").expect("case");
    s.steps = 300;
    scenes.push(("δ⁺ tank".to_string(), s));
    for (name, s) in &scenes {
        let digests: Vec<String> = [1, 2, 4]
            .iter()
            .map(|&t| run(s, &RunOptions { threads: t, ..RunOptions::default() }).expect("run").final_digest)
            .collect();
        assert_eq!(digests[0], digests[1], "{name}: 1 vs 2 threads");
        assert_eq!(digests[0], digests[2], "{name}: 1 vs 4 threads");
    }
}
