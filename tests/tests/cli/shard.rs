//! Sharded studies: `--shard K/N` parts merged by `wcsph merge` give the unsharded run's
//! tables byte for byte (sweep, envelope, validation), and a merge with a part missing, or of
//! parts of different studies, is refused.

use std::fs;
use std::path::{Path, PathBuf};

fn run(args: &[&str], out: &Path) -> std::process::Output {
    wcsph_tests::wcsph()
        .args(args)
        .arg("--out")
        .arg(out)
        .current_dir(wcsph_tests::repo(""))
        .output()
        .expect("runs")
}

/// Runs `args` whole and as `n` shards, merges the shards and returns (whole, merged, shards).
fn whole_and_merged(args: &[&str], n: usize, dir: &Path) -> (PathBuf, PathBuf, Vec<PathBuf>) {
    let whole = dir.join("whole");
    let o = run(args, &whole);
    assert!(whole.exists(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut parts = Vec::new();
    for k in (1..=n).rev() {
        let d = dir.join(format!("part{k}"));
        let shard = format!("{k}/{n}");
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--shard", &shard]);
        let o = run(&a, &d);
        assert!(o.status.success(), "shard {shard}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(d.join("shard.json").exists());
        parts.push(d);
    }
    let merged = dir.join("merged");
    let mut m = vec!["merge"];
    let names: Vec<String> = parts.iter().map(|p| p.display().to_string()).collect();
    m.extend(names.iter().map(String::as_str));
    let o = run(&m, &merged);
    assert_eq!(o.status.success(), run(args, &dir.join("again")).status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (whole, merged, parts)
}

fn same(a: &Path, b: &Path) {
    let (x, y) = (fs::read(a).expect("a"), fs::read(b).expect("b"));
    assert!(x == y, "{} differs from {}:\n{}\n---\n{}", a.display(), b.display(), String::from_utf8_lossy(&x), String::from_utf8_lossy(&y));
}

#[test]
fn a_sharded_sweep_merges_to_the_unsharded_table() {
    let dir = tempfile::tempdir().expect("tmp");
    let args = [
        "sweep", "cases/cavity_liu.toml", "--param", "time.steps=20", "--param", "wall.r0=1.25e-5,2e-5,2.5e-5",
        "--param", "fluid.c=0.01,0.02", "--grid", "32",
    ];
    let (whole, merged, parts) = whole_and_merged(&args, 2, dir.path());
    same(&whole.join("sweep.csv"), &merged.join("sweep.csv"));
    // a part alone is not the study
    let o = run(&["merge", &parts[0].display().to_string()], &dir.path().join("x"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("of 6 items merged") && err.contains("missing"), "{err}");
}

#[test]
fn a_sharded_envelope_merges_to_the_unsharded_table() {
    let dir = tempfile::tempdir().expect("tmp");
    let (whole, merged, _) = whole_and_merged(&["envelope", "--quick", "--threads", "1"], 3, dir.path());
    same(&whole.join("envelope.csv"), &merged.join("envelope.csv"));
    same(&whole.join("envelope_collision.png"), &merged.join("envelope_collision.png"));
}

#[test]
fn a_sharded_validation_merges_to_the_unsharded_table() {
    let dir = tempfile::tempdir().expect("tmp");
    let args = ["validate", "--quick", "--case", "couette", "--case", "poiseuille"];
    let (whole, merged, parts) = whole_and_merged(&args, 2, dir.path());
    same(&whole.join("validation.csv"), &merged.join("validation.csv"));
    for f in ["couette_collision.png", "poiseuille_lennard-jones.png"] {
        same(&whole.join(f), &merged.join(f));
    }
    // parts of different studies do not merge
    let env = dir.path().join("env");
    assert!(run(&["envelope", "--quick", "--threads", "1", "--shard", "1/2"], &env).status.success());
    let o = run(&["merge", &parts[0].display().to_string(), &env.display().to_string()], &dir.path().join("y"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("not validate"), "{err}");
}
