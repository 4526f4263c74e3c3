//! Found by the `case_parse` fuzz target: `wcsph::scenes::case::parse` panics with "attempt to add
//! with overflow" (in builds with overflow checks: debug, tests, fuzzing) on a valid-looking
//! case whose domain is huge compared with the overlap tolerance `1e-3 fluid.dx`.
//!
//! **Fixed** in ece8797: `check_overlaps` now uses at most 1e15 cells across a non-periodic axis.
//! The test guards the fix.
//!
//! `check_overlaps` (host/src/scenes/case.rs) sorts particles into cells of side `tol = 1e-3 dx`:
//! `((x - domain.min) / tol).floor() as i64` saturates at `i64::MAX` once the quotient passes
//! 9.2e18 (here `1e18 / 1e-7`), and the neighbour search then computes `c[0] + ox` with
//! `ox = 1`: overflow. Without overflow checks (release) it wraps and the search degrades to
//! comparing every pair in the saturated column, O(N²). The domain passes `Params::validate`
//! (finite, max > min); such a case would only be refused later, when the world's grid needs
//! too many cells. The fix suggested: saturating cell arithmetic, or refusing a domain that is more
//! than
//! ~1e15 overlap tolerances across before the check.

const CASE: &str = r#"
version = 1

[domain]
min = [-1e18, -5e-4]
max = [1.5e-3, 1.5e-3]

[fluid]
c = 0.01
nu = 1e-6
dx = 1e-4

[sph]
h = 1e-4

[time]
dt = 1e-4
steps = 10

[[fluid_block]]
min = [0.0, 0.0]
max = [1e-3, 1e-3]
"#;

#[test]
fn a_huge_domain_is_an_error_or_a_scene_not_a_panic() {
    let r = std::panic::catch_unwind(|| {
        wcsph::scenes::case::parse(CASE, "huge_domain.toml").map(|s| s.particles.len())
    });
    assert!(r.is_ok(), "case::parse panicked");
}
