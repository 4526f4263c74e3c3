//! Quick cases of the stability suite (host/src/stability.rs).

use wcsph::stability::{self, StabilityRow};

fn rows(case: &str) -> Vec<StabilityRow> {
    let dir = tempfile::tempdir().expect("tempdir");
    stability::run_cases(dir.path(), true, &[case.to_string()]).expect("suite runs")
}

/// A jet into a wall at up to the CFL limit: every run bounded, a row for each speed and wall
/// model, no energy gain.
#[test]
fn jet_rows() {
    let r = rows("jet");
    assert_eq!(r.len(), 8);
    for row in &r {
        assert!(row.bounded, "{row:?}");
    }
}

/// A wall particle on top of a fluid particle: never a silent NaN. Exactly coincident pairs are
/// skipped and counted by the Lennard-Jones model; every run either completes with finite
/// values or stops with an error naming the step.
#[test]
fn coincident_never_silent() {
    let r = rows("coincident");
    assert_eq!(r.len(), 8);
    for row in &r {
        assert!(row.stable, "{row:?}");
    }
    let lj0 = r
        .iter()
        .find(|x| x.wall == "lennard-jones" && x.variant.starts_with("delta = 0e0"))
        .expect("row");
    assert!(lj0.coincident_pairs >= 1, "{lj0:?}");
}
