//! Validation machinery (`wcsph validate`, issue 3): the generated case files, the analytic
//! channel series, coarse Poiseuille and Couette start-up against them, and the command's exit
//! status. The Ghia check of the grid reference solver is a unit test in
//! `host/src/reference/cavity.rs`.
//!
//! Tolerances are what the coarse runs measured (20 rows across the gap, t = 1 s): Poiseuille
//! 1.67 % relative L2 at steady state (the 1 % target of `wcsph validate` is met neither here
//! nor at 40 rows: 1.16 %), Couette 0.18 %.

use std::fs;

use wcsph::scenes::case;
use wcsph::studies::validate::drive::channel_analytic;
use wcsph::scenes::gen::{morris, Channel};
use wcsph::studies::validate::{channel_run, generated_cases, CHANNEL_TIMES};
use wcsph_tests::{reference, repo};

/// cases/*.toml written by `wcsph validate --write-cases` are what the generators produce.
#[test]
fn generated_case_files_are_up_to_date() {
    for (name, text) in generated_cases() {
        let path = repo(&format!("cases/{name}"));
        let file = case::load(&path).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        let generated =
            case::parse(&text, &path.display().to_string()).expect("generated case parses");
        assert_eq!(
            file, generated,
            "{name} is stale: run `wcsph validate --write-cases cases`"
        );
    }
}

/// The analytic series start from rest (v = F t away from the plates; checked at t = 1e-4 s, where the series has
/// converged and the plates' boundary layers, sqrt(ν t) = 1e-5 m thin, have not reached the
/// sample points) and end at the steady profiles.
#[test]
fn channel_series_limits() {
    let l = morris::L;
    for k in 1..10 {
        let y = k as f64 / 10.0 * l;
        for kind in [Channel::Poiseuille, Channel::Couette] {
            // away from the plates the fluid accelerates freely: v = F t (Poiseuille), 0 (Couette)
            let free = if kind == Channel::Poiseuille {
                morris::F * 1e-4
            } else {
                0.0
            };
            let v = channel_analytic(kind, y, 1e-4);
            assert!(
                (v - free).abs() < 1e-6 * morris::V0,
                "{kind:?} at rest, y = {y}: {v}"
            );
        }
        let steady_p = morris::F / (2.0 * morris::NU) * y * (l - y);
        assert!((channel_analytic(Channel::Poiseuille, y, 10.0) - steady_p).abs() < 1e-12);
        assert!((channel_analytic(Channel::Couette, y, 10.0) - morris::V0 * y / l).abs() < 1e-12);
    }
    // the Poiseuille peak is v0 = F L²/(8 ν)
    let peak = channel_analytic(Channel::Poiseuille, l / 2.0, 10.0);
    assert!((peak - morris::V0).abs() < 1e-9 * morris::V0);
}

fn channel_errors(kind: Channel) -> Vec<f64> {
    let r = channel_run(kind, 20, "collision", 1.0).expect("runs");
    assert!(r.outcome.ok(), "{:?}", r.outcome.failure);
    assert_eq!(r.outcome.max_penetrations, 0);
    assert_eq!(r.outcome.samples.len(), CHANNEL_TIMES.len());
    r.outcome.samples.iter().map(|s| s.1 .1).collect()
}

/// Poiseuille start-up, 20 rows, collision wall: the profile follows the series within 1.3 %
/// up to t = 0.225 s and 2 % at steady state (measured 0.68, 0.56, 0.78, 1.20, 1.67 %).
#[test]
fn poiseuille_start_up_follows_the_series() {
    let e = channel_errors(Channel::Poiseuille);
    for (t, v) in CHANNEL_TIMES.iter().zip(&e) {
        let tol = if *t < 0.5 { 0.013 } else { 0.02 };
        assert!(*v < tol, "t = {t}: relative L2 {v} (all: {e:?})");
    }
}

/// Couette start-up, 20 rows: 2 % at the first sample, 0.3 % at steady state (measured 1.54,
/// 1.07, 0.70, 0.40, 0.18 %).
#[test]
fn couette_start_up_follows_the_series() {
    let e = channel_errors(Channel::Couette);
    assert!(e[0] < 0.02, "{e:?}");
    assert!(e[4] < 0.003, "{e:?}");
    assert!(e.windows(2).all(|w| w[1] < w[0]), "the error decays: {e:?}");
}

fn rows(path: &std::path::Path) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(path).expect("validation.csv");
    r.records().map(|x| x.expect("row")).collect()
}

/// `wcsph validate --quick` writes its table and figures, and exits non-zero exactly when a
/// row missed its target (at the coarse quick resolutions Poiseuille and the hydrostatic
/// pressure do: see the README's validation table).
#[test]
fn validate_quick_exit_status_matches_its_table() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("v");
    let a = wcsph_tests::wcsph()
        .args(["validate", "--quick", "--out"])
        .arg(&out)
        .env("WCSPH_REFERENCE", reference(""))
        .current_dir(repo(""))
        .assert();
    let ok = a.get_output().status.success();
    let rs = rows(&out.join("validation.csv"));
    let failed = rs.iter().filter(|r| &r[7] == "FAIL").count();
    assert_eq!(
        ok,
        failed == 0,
        "exit status and table disagree ({failed} FAIL rows)"
    );
    let pass = |case: &str, metric: &str| {
        rs.iter()
            .any(|r| &r[0] == case && r[3].contains(metric) && &r[7] == "pass")
    };
    assert!(pass("couette", "t = 1 s"));
    assert!(pass("taylor-green", "decay rate"));
    assert!(pass("paper-liu", "sigma(v_x)"));
    assert!(pass("hydrostatic", "penetrations"));
    for f in [
        "poiseuille_collision.png",
        "couette_collision.png",
        "taylor_green.png",
        "hydrostatic.png",
    ] {
        let b = fs::read(out.join(f)).expect(f);
        assert!(b.starts_with(b"\x89PNG"), "{f} is a PNG");
    }
}

/// The paper's literal set-up blows up under both wall models; `validate` reports that as
/// failed rows with the reason and a non-zero exit, not as a crash.
#[test]
fn a_blown_up_run_is_a_failed_row() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("v");
    wcsph_tests::wcsph()
        .args(["validate", "--quick", "--case", "paper-literal", "--out"])
        .arg(&out)
        .current_dir(repo(""))
        .assert()
        .failure()
        .stderr(predicates::str::contains("validation targets missed"));
    let rs = rows(&out.join("validation.csv"));
    let blown: Vec<_> = rs.iter().filter(|r| r[8].contains("blew up")).collect();
    assert_eq!(blown.len(), 2, "{rs:?}");
    assert!(blown.iter().all(|r| &r[7] == "FAIL"));
}
