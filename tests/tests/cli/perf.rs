//! Measurement paths: a timed step changes nothing, and `wcsph bench --perf --quick` writes a
//! well-formed perf.csv.

use wcsph::scenes::case;
use wcsph::engine::sim::{with_engine, StageClock, Threads};
use wcsph_core::Stage;
use wcsph_tests::{repo, wcsph};

/// Steps `steps` times plainly, and timed (serial and on 2 threads): the digests agree after
/// every step, and the clock saw the pair loops.
fn timed_matches_plain(case_file: &str, steps: usize, pair_stage: Stage) {
    let s = case::load(&repo(case_file)).expect("case");
    let plain: Vec<u64> = with_engine::<f32, _, _>(&s, |e| {
        Ok((0..steps).map(|_| e.step().map(|_| e.digest()).expect("step")).collect())
    })
    .expect("plain run");
    for threads in [1, 2] {
        let pool = Threads::new(threads).expect("pool");
        let clock = StageClock::default();
        let timed: Vec<u64> = with_engine::<f32, _, _>(&s, |e| {
            Ok((0..steps).map(|_| e.step_timed(&pool, &clock).map(|_| e.digest()).expect("step")).collect())
        })
        .expect("timed run");
        assert_eq!(plain, timed, "{case_file}: timed steps on {threads} thread(s)");
        let secs = clock.seconds();
        assert!(secs[Stage::Forces as usize] > 0.0, "{case_file}: no time in forces");
        assert!(secs[pair_stage as usize] > 0.0 || pair_stage == Stage::Forces, "{case_file}: no time in {pair_stage:?}");
        assert_eq!(secs[Stage::Done as usize], 0.0, "{case_file}: nothing was sorted");
    }
}

#[test]
fn timed_steps_give_the_digests_of_plain_steps() {
    // stress viscosity: strain-rate pass with continuity, then forces
    timed_matches_plain("cases/cavity_paper.toml", 30, Stage::Strain);
    // artificial viscosity: continuity summed in the force loop
    timed_matches_plain("cases/dam_break.toml", 20, Stage::Forces);
}

#[test]
fn bench_perf_quick_writes_perf_csv() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("perf");
    wcsph()
        .args(["bench", "--perf", "--quick", "--out"])
        .arg(&out)
        .current_dir(repo(""))
        .assert()
        .success();
    let mut r = csv::Reader::from_path(out.join("perf.csv")).expect("perf.csv");
    let header: Vec<String> = r.headers().expect("header").iter().map(String::from).collect();
    for col in [
        "case", "refine", "particles", "threads", "steps", "step_s", "particle_steps_per_s",
        "pair_interactions_per_s", "ns_per_particle_step", "speedup", "bytes_per_particle",
        "sort_s", "predict_s", "bin_s", "density_s", "eos_s", "strain_s", "forces_s", "reduce_s",
        "integrate_s", "diagnose_s", "digest",
    ] {
        assert!(header.iter().any(|h| h == col), "perf.csv has no column {col}: {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).expect("column");
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("row")).collect();
    // cavity at k = 1, 2 and the dam break at k = 1, each on 1 and 2 threads
    assert_eq!(rows.len(), 6, "{rows:?}");
    for row in &rows {
        for name in ["particles", "steps", "step_s", "particle_steps_per_s", "pair_interactions_per_s", "bytes_per_particle", "forces_s"] {
            let v: f64 = row[col(name)].parse().expect("number");
            assert!(v.is_finite() && v > 0.0, "{name} = {v} in {row:?}");
        }
        // the stages account for the step (the rest is the hook and loop overhead)
        let stages: f64 = ["sort_s", "predict_s", "bin_s", "density_s", "eos_s", "strain_s", "forces_s", "reduce_s", "integrate_s", "diagnose_s"]
            .iter()
            .map(|n| row[col(n)].parse::<f64>().expect("number"))
            .sum();
        let step: f64 = row[col("step_s")].parse().expect("number");
        assert!(stages <= 1.5 * step && stages >= 0.5 * step, "stages {stages} s vs step {step} s");
        assert_eq!(row[col("digest")].len(), 16);
    }
    // one digest per size, whatever the thread count
    for pair in rows.chunks(2) {
        assert_eq!(pair[0][col("particles")], pair[1][col("particles")]);
        assert_eq!(pair[0][col("digest")], pair[1][col("digest")]);
        assert_eq!(&pair[0][col("threads")], "1");
        assert_eq!(&pair[1][col("threads")], "2");
    }
}
