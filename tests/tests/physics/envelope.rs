//! `wcsph envelope --quick` through the binary: every case of the grid in `envelope.csv`,
//! finite critical speeds, and the results the theory fixes (fuzz/README.md, "The penetration
//! envelope"): the head-on Lennard-Jones critical speed against its closed form, no barrier when
//! `s = 2 r0`, the collision model's critical speed in h/dt independent of dt, and monotone in
//! its range and particle diameter.

use std::collections::BTreeMap;

use wcsph::studies::envelope::{Grid, BRACKET, DT, H, HEADER};

type Rec = BTreeMap<String, String>;

fn num(r: &Rec, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?} is not a number", r[k]))
}

fn sweep() -> Vec<Rec> {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("env");
    wcsph_tests::wcsph()
        .args(["envelope", "--quick", "--threads", "2", "--out"])
        .arg(&out)
        .assert()
        .success();
    for png in ["envelope_collision.png", "envelope_lj.png"] {
        let bytes = std::fs::read(out.join(png)).expect("png");
        assert!(bytes.starts_with(b"\x89PNG"), "{png} is not a PNG");
    }
    let mut rd = csv::Reader::from_path(out.join("envelope.csv")).expect("csv");
    let head: Vec<String> = rd.headers().expect("header").iter().map(String::from).collect();
    assert_eq!(head, HEADER);
    rd.records()
        .map(|r| {
            let r = r.expect("row");
            head.iter().cloned().zip(r.iter().map(String::from)).collect()
        })
        .collect()
}

/// `φ(r) = D [((r0/r)^12 - 1)/12 - ((r0/r)^4 - 1)/4]` for `r < r0` (units of h and dt).
fn phi(r: f64, r0: f64, d: f64) -> f64 {
    if r >= r0 {
        return 0.0;
    }
    let q = r0 / r;
    d * ((q.powi(12) - 1.0) / 12.0 - (q.powi(4) - 1.0) / 4.0)
}

fn key(r: &Rec) -> String {
    ["model", "scene", "angle_deg", "r0_h", "dp_h", "d_dt2_h2", "dt_factor"]
        .iter()
        .map(|k| r[*k].clone())
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn quick_envelope_has_every_case_and_agrees_with_theory() {
    let rows = sweep();
    let g = Grid::quick();

    // every case once
    assert_eq!(rows.len(), g.cases().len());
    let mut keys: Vec<String> = rows.iter().map(key).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), rows.len(), "duplicate rows");
    let count = |m: &str| rows.iter().filter(|r| r["model"] == m).count();
    let per_point = g.targets.len() * g.dt.len();
    assert_eq!(count("collision"), g.col_r0.len() * g.col_dp.len() * per_point);
    assert_eq!(count("lennard-jones"), g.lj_r0_s.len() * g.lj_d.len() * per_point);

    // finite speeds, consistent units
    for r in &rows {
        let u = num(r, "u_crit_h_dt");
        assert!(u.is_finite() && u >= 0.0, "{}: u_crit {u}", key(r));
        let si = u * H / (num(r, "dt_factor") * DT);
        assert!((num(r, "u_crit_m_s") - si).abs() <= 1e-5 * si, "{}: m/s", key(r));
        assert!(["bracketed", "below", "above"].contains(&r["status"].as_str()));
    }

    let head_on = |m: &'static str| {
        rows.iter()
            .filter(move |r| r["model"] == m && r["scene"] == "straight" && r["angle_deg"] == "0")
    };

    // Lennard-Jones head-on between two wall particles: ½ u² = 2 φ(s/2) (r0 <= 1.5 s), to the
    // bisection's bracket (0.2%) plus the leapfrog's energy error, below 0.1% while the step
    // resolves the potential, u dt < r0/3 (more than three steps in range; at u dt = 0.4 r0
    // the error is 2%, and a particle that crosses the range in one step is never stopped)
    let mut checked = 0;
    for r in head_on("lennard-jones") {
        let (r0, s, d) = (num(r, "r0_h"), num(r, "s_h"), num(r, "d_dt2_h2"));
        if s >= 2.0 * r0 {
            // the midpoint is out of range of both neighbours: no barrier at all
            assert_eq!(r["status"], "below", "{}: s = 2 r0 has no barrier", key(r));
            continue;
        }
        let closed = (4.0 * phi(0.5 * s, r0, d)).sqrt();
        if r0 <= 1.5 * s && closed < r0 / 3.0 {
            let u = num(r, "u_crit_h_dt");
            assert!(
                (u / closed - 1.0).abs() <= 5e-3,
                "{}: u_crit {u} against the closed form {closed}",
                key(r)
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "closed-form points checked: {checked}");

    // ... and, where the step resolves it, grows with D at fixed r0/s (the barrier is
    // proportional to D; faster, the step decides: r0/s = 1.5 drops from 1.51 to 1.17 h/dt
    // between D dt²/h² = 1e-3 and 1e-2)
    let mut monotone_lines = 0;
    for &r0_s in &g.lj_r0_s {
        for &k in &g.dt {
            let mut line: Vec<(f64, f64)> = head_on("lennard-jones")
                .filter(|r| num(r, "r0_s") == r0_s && num(r, "dt_factor") == k)
                .filter(|r| r["status"] == "bracketed" && num(r, "u_crit_h_dt") < num(r, "r0_h") / 3.0)
                .map(|r| (num(r, "d_dt2_h2"), num(r, "u_crit_h_dt")))
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            monotone_lines += usize::from(line.len() >= 2);
            for w in line.windows(2) {
                assert!(w[1].1 >= w[0].1, "LJ r0/s {r0_s}, dt factor {k}: not monotone in D: {line:?}");
            }
        }
    }

    assert!(monotone_lines >= 1, "no LJ line with two resolved points");

    // the collision impulse is a fraction of the velocity per step: in units of h and dt the
    // scene is the same at every dt, so the critical u dt/h is too (to the bracket)
    let mut by_point: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r["model"] == "collision" && r["status"] == "bracketed") {
        let k = ["scene", "angle_deg", "r0_h", "dp_h"].map(|k| r[k].clone()).join(" ");
        by_point.entry(k).or_default().push(num(r, "u_crit_h_dt"));
    }
    assert!(by_point.values().filter(|v| v.len() == g.dt.len()).count() >= 20);
    for (k, v) in &by_point {
        let (lo, hi) = v.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi / lo <= BRACKET, "collision {k}: u dt/h over dt factors {v:?}");
    }

    // head-on, the stopping length ∫ F dy grows with r0 and with d_p, and so does the measured
    // critical speed
    for &k in &g.dt {
        let u = |r0: f64, dp: f64| {
            head_on("collision")
                .find(|r| num(r, "r0_h") == r0 && num(r, "dp_h") == dp && num(r, "dt_factor") == k)
                .map(|r| num(r, "u_crit_h_dt"))
                .expect("row")
        };
        for (i, &r0) in g.col_r0.iter().enumerate() {
            for (j, &dp) in g.col_dp.iter().enumerate() {
                if i > 0 {
                    assert!(u(r0, dp) >= u(g.col_r0[i - 1], dp), "collision not monotone in r0 at d_p {dp}");
                }
                if j > 0 {
                    assert!(u(r0, dp) >= u(r0, g.col_dp[j - 1]), "collision not monotone in d_p at r0 {r0}");
                }
            }
        }
    }
}
