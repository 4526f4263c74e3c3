//! `wcsph paper --skip-cavity --cylinder DIR --channel-reference DIR`: the cylinder's Tables 2-3
//! from the outputs of `wcsph cylinder` and `wcsph reference channel`. The inputs here are
//! written by the test with a known recovery curve, so the fit and σ have exact answers.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

type Rec = BTreeMap<String, String>;

fn table(path: &Path) -> Vec<Rec> {
    let mut rd = csv::Reader::from_path(path).expect("csv");
    let head: Vec<String> = rd.headers().expect("header").iter().map(String::from).collect();
    rd.records()
        .map(|r| {
            let r = r.expect("row");
            head.iter().cloned().zip(r.iter().map(String::from)).collect()
        })
        .collect()
}

fn num(r: &Rec, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
}

#[test]
fn tables_2_and_3_from_cylinder_outputs() {
    let dir = tempfile::tempdir().expect("tmp");
    let run = dir.path().join("run");
    let grid = dir.path().join("grid");
    fs::create_dir_all(&run).expect("mkdir");
    fs::create_dir_all(&grid).expect("mkdir");
    // the run: v/U = 0.2 + 0.5 ln(x - 8) exactly; the grid 0.01 above it everywhere
    let (a, b, c) = (0.2, 0.5, 8.0);
    let mut sph = String::from("x,u_over_U,fit,reference\n");
    let mut reference = String::from("x,u_over_U\n");
    for k in 0..115 {
        let x = 8.6 + 0.1 * k as f64;
        let u = a + b * (x - c).ln();
        sph += &format!("{x},{u},NaN,NaN\n");
        reference += &format!("{x},{}\n", u + 0.01);
    }
    fs::write(run.join("recovery.csv"), sph).expect("write");
    fs::write(grid.join("recovery.csv"), reference).expect("write");
    fs::write(
        run.join("cylinder.json"),
        r#"{"wall_model": "collision", "status": "completed",
            "forces": {"strouhal": 0.21, "cd_mean": 3.5, "cl_rms_filtered": 0.4}}"#,
    )
    .expect("write");
    fs::write(
        grid.join("summary.json"),
        r#"{"strouhal": 0.28, "cd_mean": 3.7, "cl_rms": 3.6}"#,
    )
    .expect("write");
    let out = dir.path().join("out");
    wcsph_tests::wcsph()
        .args(["paper", "--skip-cavity", "--cylinder"])
        .arg(&run)
        .arg("--channel-reference")
        .arg(&grid)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let t2 = table(&out.join("table2.csv"));
    assert_eq!(t2.len(), 1);
    let r = &t2[0];
    assert_eq!(r["wall"], "collision");
    assert!((num(r, "a") - a).abs() < 1e-3, "{r:?}");
    assert!((num(r, "b") - b).abs() < 1e-3, "{r:?}");
    assert!((num(r, "c") - c).abs() < 1e-2, "{r:?}");
    assert!(num(r, "adj_r2") > 0.9999, "{r:?}");
    // the paper's Table 2 row for the collision model
    assert_eq!(num(r, "paper_adj_r2"), 0.93721);
    let t3 = table(&out.join("table3.csv"));
    let r = &t3[0];
    assert!((num(r, "sigma_x13") - 0.01).abs() < 1e-9, "{r:?}");
    assert_eq!(num(r, "paper_sigma"), 0.000273);
    assert_eq!(num(r, "st"), 0.21);
    assert_eq!(num(r, "ref_st"), 0.28);
    assert_eq!(r["status"], "completed");
}

#[test]
fn a_missing_cylinder_output_is_an_error_naming_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let missing = dir.path().join("no_such_run");
    let out = wcsph_tests::wcsph()
        .args(["paper", "--skip-cavity", "--cylinder"])
        .arg(&missing)
        .arg("--out")
        .arg(dir.path().join("out"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("cylinder.json"), "{err}");
}
