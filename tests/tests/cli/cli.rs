//! The `wcsph` command line: outputs of a run, overrides, and bad case files.

use std::fs;
use std::path::Path;

use assert_cmd::Command;
use predicates::prelude::*;
use wcsph_tests::repo;

fn wcsph() -> Command {
    wcsph_tests::wcsph()
}

fn header(path: &Path) -> String {
    fs::read_to_string(path).expect("file").lines().next().unwrap_or("").to_string()
}

#[test]
fn run_writes_every_output() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("cavity");
    wcsph()
        .args(["run", "cases/cavity_paper.toml", "--steps", "20", "--output-every", "10", "--vtk", "--out"])
        .arg(&out)
        .current_dir(repo(""))
        .assert()
        .success()
        .stdout(predicate::str::contains("1600 fluid + 160 wall particles"));
    for f in ["particles_000000.csv", "particles_000010.csv", "particles_000020.csv", "particles_final.csv"] {
        assert!(header(&out.join(f)).starts_with("id,kind,x,y,vx,vy,rho,p"), "{f}");
    }
    assert!(out.join("particles_final.vtk").exists());
    let rows = fs::read_to_string(out.join("particles_final.csv")).expect("csv");
    assert_eq!(rows.lines().count(), 1 + 1760);
    assert_eq!(rows.lines().filter(|l| l.contains(",wall,")).count(), 160);
    assert_eq!(
        header(&out.join("log.csv")),
        "step,t,kinetic_energy,max_speed,rho_min,rho_max,penetrations,out_of_domain,non_finite,digest"
    );
    let log = fs::read_to_string(out.join("log.csv")).expect("log");
    assert_eq!(log.lines().count(), 3, "header and rows for steps 10 and 20");
    for probe in ["line_vertical.csv", "line_horizontal.csv"] {
        assert_eq!(header(&out.join(probe)), "s,x,y,vx,vy,p,rho,tau_xy");
        assert_eq!(fs::read_to_string(out.join(probe)).expect("probe").lines().count(), 42);
    }
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).expect("json")).expect("valid json");
    for key in [
        "fluid_particles", "wall_particles", "steps", "simulated_time", "wall_seconds",
        "particle_steps_per_second", "final_digest", "penetrations", "out_of_domain",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["steps"], 20);
    assert_eq!(s["wall_model"], "collision");
    assert_eq!(s["status"], "completed");
    assert_eq!(wcsph::engine::Stop::from_summary(&s), Some(wcsph::engine::Stop::Completed));
    // the digest in the log's last row is the final digest
    let last = log.lines().last().unwrap_or("");
    assert!(last.ends_with(s["final_digest"].as_str().unwrap_or("?")), "{last}");
    // no temporary files are left behind
    for e in fs::read_dir(&out).expect("dir") {
        let name = e.expect("entry").file_name();
        assert!(!name.to_string_lossy().ends_with(".tmp"));
    }
}

#[test]
fn command_line_overrides_the_case() {
    let dir = tempfile::tempdir().expect("tmp");
    wcsph()
        .args(["run", "cases/cavity_paper.toml", "--wall", "lennard-jones", "--steps", "3", "--json", "--out"])
        .arg(dir.path())
        .current_dir(repo(""))
        .assert()
        .success()
        .stdout(predicate::str::contains("\"wall_model\": \"lennard-jones\""))
        .stdout(predicate::str::contains("\"steps\": 3"));
}

#[test]
fn same_run_twice_gives_the_same_digest() {
    let digest = || {
        let dir = tempfile::tempdir().expect("tmp");
        let out = wcsph()
            .args(["run", "cases/cavity_paper.toml", "--steps", "50", "--json", "--out"])
            .arg(dir.path())
            .current_dir(repo(""))
            .output()
            .expect("runs");
        let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        s["final_digest"].as_str().unwrap_or("").to_string()
    };
    let a = digest();
    assert_eq!(a.len(), 16);
    assert_eq!(a, digest());
}

#[test]
fn unknown_wall_model_is_refused() {
    wcsph()
        .args(["run", "cases/cavity_paper.toml", "--wall", "mirror"])
        .current_dir(repo(""))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("invalid value 'mirror' for '--wall"))
        .stderr(predicate::str::contains("[possible values: none, lennard-jones, collision]"));
}

#[test]
fn unstable_time_step_is_refused_unless_allowed() {
    let dir = tempfile::tempdir().expect("tmp");
    let text = fs::read_to_string(repo("cases/cavity_paper.toml")).expect("case");
    let case = dir.path().join("unstable.toml");
    fs::write(&case, text.replace("dt = 5e-5", "dt = 2e-4")).expect("write");
    let out = dir.path().join("out");
    wcsph()
        .args(["run"])
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("exceeds the viscous 0.125 h²/ν stability limit"))
        .stderr(predicate::str::contains("--allow-unstable"));
    assert!(!out.exists(), "a refused run must not create its output directory");
    wcsph()
        .args(["run"])
        .arg(&case)
        .args(["--allow-unstable", "--steps", "2", "--out"])
        .arg(&out)
        .assert()
        .success();
}

/// Every bad case file fails with exit code 1, its expected message, no panic, and no output.
#[test]
fn bad_case_files_give_clear_errors() {
    let dir = repo("tests/cases/bad");
    let mut n = 0;
    let mut entries: Vec<_> = fs::read_dir(&dir).expect("bad cases").map(|e| e.expect("entry").path()).collect();
    entries.sort();
    for case in entries.iter().filter(|p| p.extension().is_some_and(|e| e == "toml")) {
        let expected = fs::read_to_string(case.with_extension("expected")).expect("expected file");
        let tmp = tempfile::tempdir().expect("tmp");
        let out = tmp.path().join("out");
        let assert = wcsph().arg("run").arg(case).arg("--out").arg(&out).assert().code(1);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(stderr.starts_with("Error: "), "{}: {stderr}", case.display());
        assert!(stderr.contains(expected.trim()), "{}: expected `{}` in {stderr}", case.display(), expected.trim());
        assert!(!stderr.contains("panicked"), "{}", case.display());
        assert!(!out.exists(), "{}: output directory created", case.display());
        n += 1;
    }
    assert!(n >= 15, "only {n} bad cases");
}

#[test]
fn missing_case_file_is_an_error() {
    wcsph()
        .args(["run", "no/such/case.toml"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("no/such/case.toml"));
}

#[test]
fn info_reports_memory() {
    wcsph()
        .args(["info", "cases/cavity_paper.toml"])
        .current_dir(repo(""))
        .assert()
        .success()
        .stdout(predicate::str::contains("1600 fluid + 160 wall = 1760"))
        .stdout(predicate::str::contains("host world: 1760 particles, 325 cells, 0 auxiliary slots"));
    // the host's world is the scene's size: within 1.2× of the exact-fit fixed world for a
    // scene without and one with the auxiliary arrays; the strain rates only with the stress
    // viscosity (the paper cavity's), and the lean f32 particle slot without them is 57 B (13
    // four-byte arrays, the kind byte, the sort index), 69 B with them
    for (case, aux, strain, lean) in [
        ("cases/dam_break.toml", 0, 0, 57),
        ("cases/cavity_re100_accurate.toml", 3136, 0, 57 + 18 * 4),
        ("cases/cavity_paper.toml", 0, 1760, 69),
    ] {
        let out = wcsph().args(["info", "--json", case]).current_dir(repo("")).output().expect("runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        let m = &v["memory"];
        assert_eq!(m["host"]["aux"], aux, "{case}");
        assert_eq!(m["host"]["strain"], strain, "{case}");
        assert_eq!(m["backends"][0]["scalar"], "f32", "{case}");
        assert_eq!(m["backends"][0]["lean_bytes_per_particle"], lean, "{case}");
        for b in m["backends"].as_array().expect("backends") {
            let (host, exact) = (b["host_bytes"].as_f64().expect("host"), b["exact_bytes"].as_f64().expect("exact"));
            assert!(host >= exact * 0.99 && host <= exact * 1.2, "{case} {}: host {host} B, exact fit {exact} B", b["scalar"]);
        }
    }
}

#[test]
fn refine_scales_the_resolution() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = wcsph()
        .args(["run", "cases/cavity_paper.toml", "--refine", "2", "--steps", "2", "--json", "--out"])
        .arg(dir.path())
        .current_dir(repo(""))
        .output()
        .expect("runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(s["fluid_particles"], 6400);
    assert_eq!(s["wall_particles"], 320);
    // viscous limit 0.125 h²/ν at h = dx/2 forces dt/4
    assert_eq!(s["dt"].as_f64(), Some(5e-5 / 4.0));
}

/// The typed stop of a run summary reads back as written, for every kind of stop; a summary
/// with only the status text (written before the stop was recorded) reads as completed when
/// the text says so and as not completed otherwise.
#[test]
fn summary_stop_round_trips() {
    use wcsph::engine::Stop;
    for stop in [
        Stop::Completed,
        Stop::RefusedDt { dt: 1e-3, limit: 5e-4, name: "cfl".into() },
        Stop::NonFinite { step: 7, count: 3, first: Some(2) },
        Stop::NonFinite { step: 7, count: 3, first: None },
        Stop::NonPositiveDensity { step: 9, count: 1 },
        Stop::StepFailed { step: 11, error: "capacity exceeded".into() },
    ] {
        let summary = serde_json::json!({ "status": stop.to_string(), "stop": stop });
        assert_eq!(Stop::from_summary(&summary).as_ref(), Some(&stop), "{summary}");
        assert_eq!(stop.completed(), stop == Stop::Completed);
    }
    assert_eq!(Stop::from_summary(&serde_json::json!({ "status": "completed" })), Some(Stop::Completed));
    // no particle holds a non-finite value: the speeds' squares overflowed
    let overflow = Stop::NonFinite { step: 7, count: 1, first: None }.to_string();
    assert!(overflow.contains("step 7") && overflow.contains("squares overflow"), "{overflow}");
    let old = serde_json::json!({ "status": "the run blew up: stopped at step 3 with 1 non-finite values" });
    assert_eq!(Stop::from_summary(&old), None);
    assert_eq!(Stop::from_summary(&serde_json::json!({ "stop": { "stop": "no_such_stop" } })), None);
}

/// `--set` edits the case document before validation: a set wall model gives the bits of
/// `--wall`, and a bad value is refused with the file, its line and the key.
#[test]
fn set_overrides_are_validated_like_the_file() {
    let digest = |extra: &[&str]| {
        let dir = tempfile::tempdir().expect("tmp");
        let out = wcsph()
            .args(["run", "cases/cavity_paper.toml", "--steps", "20", "--json", "--out"])
            .arg(dir.path())
            .args(extra)
            .current_dir(repo(""))
            .output()
            .expect("runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        s["final_digest"].as_str().unwrap_or("").to_string()
    };
    let set = digest(&["--set", "wall.model=lennard-jones"]);
    assert_eq!(set, digest(&["--wall", "lennard-jones"]));
    assert_ne!(set, digest(&[]));
    let dir = tempfile::tempdir().expect("tmp");
    let out = wcsph()
        .args(["run", "cases/cavity_paper.toml", "--set", "time.dt=-1e-5", "--out"])
        .arg(dir.path())
        .current_dir(repo(""))
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cases/cavity_paper.toml:28:") && err.contains("`time.dt`"), "{err}");
    let out = wcsph()
        .args(["run", "cases/cavity_paper.toml", "--set", "probe[9].points=3"])
        .current_dir(repo(""))
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("`[[probe]]` tables"), "{err}");
}

/// Every command that reads a case file takes `--set`, with the same checks and the same
/// `FILE:LINE:` error as `wcsph run`.
#[test]
fn every_case_command_validates_its_sets() {
    for cmd in ["run", "info", "cylinder", "dambreak", "backends"] {
        let dir = tempfile::tempdir().expect("tmp");
        let mut c = wcsph();
        c.args([cmd, "cases/cavity_paper.toml", "--set", "time.dt=-1e-5"]);
        if cmd != "info" && cmd != "backends" {
            c.arg("--out").arg(dir.path().join("out"));
        }
        let out = c.current_dir(repo("")).output().expect("runs");
        assert_eq!(out.status.code(), Some(1), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("cases/cavity_paper.toml:28:") && err.contains("`time.dt`"), "{cmd}: {err}");
        assert!(!dir.path().join("out").exists(), "{cmd} wrote output before refusing its case");
    }
}
