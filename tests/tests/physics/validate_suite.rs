//! `wcsph validate --suite stability` runs the stability suite (here one quick case) and writes
//! its table; an unknown suite is an error naming it.

#[test]
fn the_stability_suite_through_validate() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("stab");
    wcsph_tests::wcsph()
        .args(["validate", "--suite", "stability", "--quick", "--case", "coincident", "--out"])
        .arg(&out)
        .assert()
        .success();
    let mut rd = csv::Reader::from_path(out.join("stability.csv")).expect("stability.csv");
    let rows = rd.records().count();
    // four offsets × two wall models
    assert_eq!(rows, 8, "rows in stability.csv");
}

#[test]
fn an_unknown_suite_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let a = wcsph_tests::wcsph()
        .args(["validate", "--suite", "speed", "--out"])
        .arg(dir.path().join("x"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("invalid value 'speed' for '--suite"), "{err}");
    assert!(err.contains("[possible values: validation, stability]"), "{err}");
}
