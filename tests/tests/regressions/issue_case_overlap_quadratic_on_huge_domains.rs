//! Found by the `case_parse` fuzz target (a libFuzzer timeout, after the fix of
//! `issue_case_overlap_cell_overflow`): the parser's overlap check is quadratic in the particle
//! count when the domain is more than 1e15 overlap tolerances (`1e-3 fluid.dx`) across.
//!
//! **Fixed** in 4b8e410: the overlap check bins the particles over their own extent, not the
//! domain's. What was wrong: `check_overlaps` (host/src/scenes/case.rs) capped a non-periodic axis at 1e15
//! cells: `size = tol.max(extent / 1e15)`. With `domain.min = [-6e87, ..]` the cells are 6e72 m
//! wide, every particle falls in one column of cells, and the 3×3 search compares each particle
//! with every other one in its column and the two next to it: O(N √N) for a square block (the
//! fuzzer's input, 1e6 fluid particles, did not finish in 60 s), O(N²) for a row of particles along
//! the degenerate axis (here 40 000: seconds instead of milliseconds). Cells over the particles'
//! own bounding box (the fix) keep it O(N log N) whatever the domain.
//!
//! A timing test, so it is not run by default; run it with `--ignored` (release build).

use std::time::{Duration, Instant};

fn case(domain_min_x: &str) -> String {
    format!(
        r#"
version = 1

[domain]
min = [{domain_min_x}, -5e-4]
max = [1.5e-3, 1.5e-3]

[fluid]
c = 0.01
nu = 1e-6
dx = 2.5e-8

[sph]
h = 1e-4

[time]
dt = 1e-4
steps = 10

[[fluid_block]]          # a row of 40 000 particles along x
min = [0.0, 0.0]
max = [1e-3, 2.5e-8]
"#
    )
}

fn parse_time(domain_min_x: &str) -> Duration {
    let text = case(domain_min_x);
    let t = Instant::now();
    let scene = wcsph::scenes::case::parse(&text, "huge_domain.toml").expect("valid case");
    assert_eq!(scene.particles.len(), 40_000);
    t.elapsed()
}

#[test]
#[ignore = "timing test (fixed: cells over the particles' extent); run with --ignored in release"]
fn a_huge_domain_parses_as_fast_as_a_small_one() {
    let small = parse_time("-5e-4");
    let huge = parse_time("-6e87");
    assert!(
        huge < small * 20 + Duration::from_millis(200),
        "small domain {small:?}, huge domain {huge:?}"
    );
}
