//! `wcsph sweep` through the binary: one row per combination in `sweep.csv`, the error of a
//! cavity run against the grid reference, a time step above the initial stability limit
//! refused unless `--allow-unstable`, and a heat map for two parameters.

use std::collections::BTreeMap;
use std::path::Path;

type Rec = BTreeMap<String, String>;

fn sweep(out: &Path, allow_unstable: bool) -> Vec<Rec> {
    let mut cmd = wcsph_tests::wcsph();
    cmd.arg("sweep")
        .arg(wcsph_tests::repo("cases/cavity_liu.toml"))
        .args([
            "--param",
            "time.steps=30",
            "--param",
            "wall.r0=1.25e-5,2.5e-5",
            "--grid",
            "32",
            "--out",
        ])
        .arg(out);
    if allow_unstable {
        cmd.arg("--allow-unstable");
    }
    cmd.assert().success();
    let mut rd = csv::Reader::from_path(out.join("sweep.csv")).expect("sweep.csv");
    let head: Vec<String> = rd.headers().expect("header").iter().map(String::from).collect();
    assert_eq!(
        head,
        ["time.steps", "wall.r0", "error", "max_penetrations", "status"]
    );
    rd.records()
        .map(|r| {
            let r = r.expect("row");
            head.iter().cloned().zip(r.iter().map(String::from)).collect()
        })
        .collect()
}

#[test]
fn sweep_rows_errors_and_the_stability_refusal() {
    let dir = tempfile::tempdir().expect("tmp");
    let rows = sweep(&dir.path().join("a"), false);
    assert_eq!(rows.len(), 2, "{rows:?}");
    assert_eq!(rows[0]["wall.r0"], "1.25e-5");
    assert_eq!(rows[0]["status"], "stable", "{rows:?}");
    let err: f64 = rows[0]["error"].parse().expect("error");
    // 30 steps of the Liu cavity: the flow has barely started, but the error against the grid
    // solution at the same time is finite and small against the lid speed
    assert!(err.is_finite() && err > 0.0 && err < 0.2, "error {err}");
    // r0 = dx starts the fluid next to the wall inside the LJ potential: the force limit refuses dt
    assert!(
        rows[1]["status"].starts_with("refused: time step"),
        "{rows:?}"
    );
    assert_eq!(rows[1]["error"], "NaN");
    assert!(dir.path().join("a/sweep.png").exists(), "no heat map");

    // with --allow-unstable the same combination runs (and blows up, as the README's table says)
    let rows = sweep(&dir.path().join("b"), true);
    assert_eq!(rows[0]["status"], "stable");
    assert_eq!(rows[0]["error"], {
        let first = sweep(&dir.path().join("c"), false);
        first[0]["error"].clone()
    });
    assert!(
        !rows[1]["status"].starts_with("refused"),
        "still refused: {rows:?}"
    );
}
