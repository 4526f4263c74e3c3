//! Quick cases of the stability suite (host/src/studies/stability.rs).

use wcsph::studies::stability::{self, StabilityRow};

fn rows(case: &str) -> Vec<StabilityRow> {
    let dir = tempfile::tempdir().expect("tempdir");
    stability::run_cases(dir.path(), true, &[case.to_string()]).expect("suite runs")
}

/// A jet into a wall at up to the CFL limit: a row for each speed and wall model; at the slow
/// speeds (V <= 0.25 c) both models are stable; any run that is not bounded stopped with an
/// error naming the step (measured: Lennard-Jones blows up at V = c).
#[test]
fn jet_rows() {
    let r = rows("jet");
    assert_eq!(r.len(), 8);
    for row in &r {
        if row.variant == "V = 0.1 c" || row.variant == "V = 0.25 c" {
            assert!(row.stable, "{row:?}");
        }
        if !row.bounded {
            assert!(row.note.contains("at step"), "{row:?}");
        }
    }
}

/// A wall particle on top of a fluid particle: never a silent NaN. Every run either completes
/// with finite values or stops with an error naming the step; the collision model (a bounded
/// damper) completes at every offset. Measured: Lennard-Jones stops with a non-finite error at
/// δ = 1e-6 and 1e-3 dx, and at δ = 0.1 dx completes but fires the particle out of the domain
/// (a documented limit, so not asserted stable here).
#[test]
fn coincident_never_silent() {
    let r = rows("coincident");
    assert_eq!(r.len(), 8);
    for row in &r {
        assert!(row.bounded || row.note.contains("at step"), "{row:?}");
        if row.wall == "collision" {
            assert!(row.stable && row.steps == row.planned, "{row:?}");
        }
    }
}
