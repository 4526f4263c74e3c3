//! The square cylinder (SPEC §5.2): the analysis routines of `wcsph cylinder`, the lattice
//! Boltzmann channel reference (against the laminar channel solution and Sohankar et al. 1998),
//! and a short SPH run of the paper case.

use wcsph::scenes::case;
use wcsph::analysis::signal::{
    fit_log, force_stats, read_forces, shedding_periods, spectrum_peaks, strouhal,
    strouhal_of_periods, windowed_strouhal,
};
use wcsph::studies::cylinder;
use wcsph::engine::observers::SpeedController;
use wcsph::engine::run::RunOptions;
use wcsph::reference::channel::{self, ChannelConfig, Layout};
use wcsph_tests::repo;

/// The fit recovers the paper's Eq. 29 from exact samples, and a, b, c to within the noise
/// from noisy ones.
#[test]
fn log_fit_recovers_known_coefficients() {
    let (a, b, c) = (0.03351, 0.00476, 8.49912);
    let xs: Vec<f64> = (1..=92).map(|k| 8.5 + 0.125 * k as f64).collect();
    let ys: Vec<f64> = xs.iter().map(|x| a + b * (x - c).ln()).collect();
    let f = fit_log(&xs, &ys).expect("fit");
    assert!(
        (f.a - a).abs() < 1e-7 && (f.b - b).abs() < 1e-7 && (f.c - c).abs() < 1e-5,
        "{f:?}"
    );
    assert!(f.r2_adj > 0.999_999 && f.sse < 1e-12, "{f:?}");
    // a steeper curve, deterministic pseudo-noise of rms 1e-3
    let (a, b, c) = (0.2, 0.3, 8.2);
    let mut state = 12345u64;
    let ys: Vec<f64> = xs
        .iter()
        .map(|x| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 1.732e-3;
            a + b * (x - c).ln() + r
        })
        .collect();
    let f = fit_log(&xs, &ys).expect("fit");
    assert!(
        (f.a - a).abs() < 5e-3 && (f.b - b).abs() < 5e-3 && (f.c - c).abs() < 2e-2,
        "{f:?}"
    );
    assert!((f.mse.sqrt() - 1e-3).abs() < 3e-4, "{f:?}");
    assert!(f.r2_adj > 0.999, "{f:?}");
    assert!(fit_log(&xs[..3], &ys[..3]).is_none());
}

/// St from a sine with a transient, an offset and step-scale noise (as an SPH lift signal).
#[test]
fn strouhal_of_a_noisy_sine() {
    let dt = 0.002;
    let f0 = 0.1537;
    let mut state = 99u64;
    let rows: Vec<[f64; 5]> = (1..=40_000)
        .map(|k| {
            let t = k as f64 * dt;
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
            let transient = if t < 30.0 { 3.0 * (-t).exp() } else { 0.0 };
            let cl =
                0.8 * (2.0 * std::f64::consts::PI * f0 * t + 0.3).sin() + 0.2 * noise + transient;
            [t, 0.0, 0.0, 2.0 + 0.1 * noise, cl]
        })
        .collect();
    let s = force_stats(&rows, 20.0);
    assert!((s.strouhal - f0).abs() < 2e-3 * f0, "{s:?}");
    assert!((s.cd_mean - 2.0).abs() < 1e-2, "{s:?}");
    // the block means filter the noise: rms of the sine is 0.8/sqrt(2)
    assert!(
        (s.cl_rms_filtered - 0.8 / 2f64.sqrt()).abs() < 0.01,
        "{s:?}"
    );
    assert!(s.cl_rms > s.cl_rms_filtered);
    let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| (2.0 * std::f64::consts::PI * 0.5 * t).sin())
        .collect();
    assert!((strouhal(&t, &y) - 0.5).abs() < 1e-3);
}

/// A lift that sheds at one frequency has one spectral peak; one that switches frequency half
/// way has two of comparable power, the windows show the switch, and `force_stats` reports the
/// second peak beside the Strouhal number.
#[test]
fn spectrum_peaks_show_a_switching_frequency() {
    let pi2 = 2.0 * std::f64::consts::PI;
    let t: Vec<f64> = (0..=30_000).map(|k| 30.0 + k as f64 * 0.001).collect();
    let one: Vec<f64> = t.iter().map(|t| (pi2 * 0.21 * t).sin()).collect();
    let p = spectrum_peaks(&t, &one);
    assert_eq!(p.len(), 1, "{p:?}");
    assert!((p[0].0 - 0.21).abs() < 1e-3 && p[0].1 == 1.0, "{p:?}");
    let (f1, f2) = (0.15, 0.28);
    let rows: Vec<[f64; 5]> = t
        .iter()
        .map(|&t| {
            let f = if t < 45.0 { f1 } else { f2 };
            [t, 0.0, 0.0, 3.0, (pi2 * f * (t - 45.0)).sin()]
        })
        .collect();
    let s = force_stats(&rows, 30.0);
    // over the whole window each half is seen through half a Hann window, so the two peaks
    // stand within a fifth of the resolution 1/(15 L/U) of the true frequencies
    let near = |a: f64, b: f64| (a - b).abs() < 0.2 / 15.0 + 1e-3;
    assert!(
        (near(s.strouhal, f1) && near(s.strouhal_second, f2))
            || (near(s.strouhal, f2) && near(s.strouhal_second, f1)),
        "{s:?}"
    );
    assert!(s.second_power > 0.5 && s.second_power <= 1.0, "{s:?}");
    let w = windowed_strouhal(&rows, 30.0, 15.0);
    assert_eq!(w.len(), 2, "{w:?}");
    let close = |a: f64, b: f64| (a - b).abs() < 0.01 * b;
    assert!(close(w[0][2], f1) && close(w[1][2], f2), "{w:?}");
    let single = force_stats(&rows[..15_000], 30.0);
    assert!(single.second_power == 0.0 && single.strouhal_second.is_nan(), "{single:?}");
}

/// The shedding periods of a noisy lift whose frequency drifts: each cycle's length is the
/// signal's to within a few samples, noise at the mean does not add crossings, and the St of
/// the cycles is the mean frequency of whole cycles.
#[test]
fn shedding_periods_follow_a_drifting_frequency() {
    let pi2 = 2.0 * std::f64::consts::PI;
    let dt = 0.001;
    // the phase of a frequency falling linearly from 0.25 to 0.22 over t = 30-60
    let f = |t: f64| 0.25 - 0.03 * (t - 30.0) / 30.0;
    let phase = |t: f64| pi2 * (0.25 * (t - 30.0) - 0.015 * (t - 30.0) * (t - 30.0) / 30.0);
    let mut state = 7u64;
    let rows: Vec<[f64; 5]> = (0..=30_000)
        .map(|k| {
            let t = 30.0 + k as f64 * dt;
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let noise = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
            [t, 0.0, 0.0, 3.0, 0.1 + 0.8 * (phase(t) + 0.4).sin() + 0.3 * noise]
        })
        .collect();
    let st = force_stats(&rows, 30.0).strouhal;
    assert!(st > 0.22 && st < 0.25, "{st}");
    let p = shedding_periods(&rows, 30.0, st);
    // 30 L/U at a mean frequency of 0.235: 7 cycles, 6 whole ones between crossings
    assert!(p.len() == 6 || p.len() == 7, "{p:?}");
    for c in &p {
        // the period of the cycle starting at c[0] is 1/f at about its middle
        let mid = c[0] + c[1] / 2.0;
        assert!((c[1] - 1.0 / f(mid)).abs() < 0.02, "{c:?} against {}", 1.0 / f(mid));
    }
    assert!(p.windows(2).all(|w| w[1][1] > w[0][1]), "the periods lengthen: {p:?}");
    let s = strouhal_of_periods(&p);
    let whole = p.len() as f64 / (p[p.len() - 1][0] + p[p.len() - 1][1] - p[0][0]);
    assert!((s - whole).abs() < 1e-12, "{s} {whole}");
    // no estimate, no periods; a constant lift has none either
    assert!(shedding_periods(&rows, 30.0, f64::NAN).is_empty());
    let flat: Vec<[f64; 5]> = rows.iter().map(|r| [r[0], 0.0, 0.0, 3.0, 0.5]).collect();
    assert!(shedding_periods(&flat, 30.0, 0.2).is_empty());
    assert!(strouhal_of_periods(&[]).is_nan());
}

/// The controller holds a first-order plant with drag at the target.
#[test]
fn speed_controller_tracks_the_target() {
    let mut c = SpeedController::new(1.0, 5.0, 1.0, 0.0);
    let (mut u, dt) = (0.0, 0.01);
    let mut f = c.update(0.0, u, 0.0);
    for k in 1..=3000 {
        u += dt * (f - 0.3 * u * u);
        f = c.update(k as f64 * dt, u, dt);
    }
    assert!((u - 1.0).abs() < 1e-3, "u = {u}");
    assert!((f - 0.3).abs() < 1e-2, "f = {f}");
}

/// Without an obstacle the periodic channel is plane Poiseuille flow: the controlled body
/// force must come out as 12 ν U / H² and the profile as 6 U y (H − y) / H².
#[test]
fn lattice_channel_without_obstacle_is_poiseuille() {
    let mut cfg = ChannelConfig::paper(1.0, 4);
    cfg.length = 2.0;
    cfg.obstacle = [-10.0, -9.0, -10.0, -9.0];
    cfg.u_lat = 0.01;
    cfg.t_end = 120.0;
    cfg.t_avg = 100.0;
    cfg.line_x = 1.0;
    cfg.line_y = 2.5;
    let sol = channel::solve(&cfg).expect("solves");
    let h = cfg.height;
    let f_exact = 12.0 / (cfg.re * h * h);
    assert!(
        (sol.body_force_mean / f_exact - 1.0).abs() < 0.01,
        "F = {} vs {f_exact}",
        sol.body_force_mean
    );
    assert!((sol.mean_speed - 1.0).abs() < 1e-3, "{}", sol.mean_speed);
    // the τ line: τ_xy = ν du/dy = (1/Re) 6 (H − 2y)/H²
    for p in &sol.tau_line {
        let exact = 6.0 * (h - 2.0 * p[0]) / (h * h) / cfg.re;
        assert!(
            (p[1] - exact).abs() < 0.01 * 6.0 / (h * cfg.re),
            "τ({}) = {} vs {exact}",
            p[0],
            p[1]
        );
    }
}

/// Sohankar, Norberg & Davidson (1998), Re = 100, 5 % blockage, their finest grid: St 0.146,
/// Cd 1.478, Cl_rms 0.153. Here, to stay cheap (about 15 s of one idle core), n = 8 cells per
/// L, the fringe 10 L behind the cylinder (their X_d = 10 gives St 0.146, Cd 1.460) and a
/// window t = 40..80 L/U. Measured: St 0.1565 (+7.2 %), Cd 1.426 (−3.5 %), Cl_rms 0.177
/// (+15 %); the tolerances are these rounded up. At n = 10, X_d = 20, t = 60..120
/// (`wcsph reference channel --sohankar --re 100 --n 10 --t 120`, 260 s) the same solver gives
/// St 0.1471 (+0.8 %), Cd 1.413 (−4.4 %), Cl_rms 0.163 (+6 %).
#[test]
fn lattice_channel_matches_sohankar_at_re_100() {
    let mut cfg = ChannelConfig::sohankar(100.0, 8, 20.0, 10.0, 10.0);
    cfg.t_end = 80.0;
    cfg.t_avg = 40.0;
    cfg.map_per_l = 1;
    assert_eq!(cfg.layout, Layout::Open);
    let sol = channel::solve(&cfg).expect("solves");
    let (st, cd, cl) = (sol.strouhal, sol.cd_mean, sol.cl_rms);
    eprintln!("Sohankar check n = 8: St {st:.4} Cd {cd:.4} Cl_rms {cl:.4}");
    assert!((st / 0.146 - 1.0).abs() < 0.08, "St {st}");
    assert!((cd / 1.478 - 1.0).abs() < 0.05, "Cd {cd}");
    assert!((cl / 0.153 - 1.0).abs() < 0.20, "Cl_rms {cl}");
}

/// The grid's periodic-layout fringe relaxes the flow to the developed channel profile: at
/// Re = 150 after 10 L/U the channel (no obstacle) is still far from Poiseuille (its centre
/// line near the mean speed), but in the middle of a 3 L fringe the centre line is near the
/// Poiseuille peak 1.5 U; outside the fringe the two runs agree more closely than inside.
#[test]
fn lattice_fringe_relaxes_to_poiseuille() {
    let run = |fringe: f64| {
        let mut cfg = ChannelConfig::paper(150.0, 4);
        cfg.obstacle = [-10.0, -9.0, -10.0, -9.0];
        cfg.u_lat = 0.1;
        cfg.t_end = 10.0;
        cfg.t_avg = 8.0;
        cfg.fringe = fringe;
        cfg.fringe_rate = 10.0;
        channel::solve(&cfg).expect("solves")
    };
    let at = |sol: &channel::ChannelSolution, x: f64| {
        sol.recovery.iter().min_by(|a, b| (a[0] - x).abs().total_cmp(&(b[0] - x).abs())).map_or(f64::NAN, |r| r[1])
    };
    let (plain, fringed) = (run(0.0), run(3.0));
    let (p_in, f_in) = (at(&plain, 18.5), at(&fringed, 18.5));
    eprintln!("centre line at x = 18.5: {p_in:.3} without, {f_in:.3} with the fringe");
    assert!(p_in < 1.25, "no fringe: centre line {p_in} at x = 18.5");
    assert!((f_in - 1.5).abs() < 0.1, "fringe: centre line {f_in} at x = 18.5");
    assert!((fringed.mean_speed - 1.0).abs() < 0.02, "{}", fringed.mean_speed);
}

/// The paper case with its averaged probes sampling from t = 0.2 L/U every 10 steps.
fn short_case(steps: u64) -> wcsph::scenes::Scene {
    let mut scene = case::load(&repo("cases/square_cylinder_paper.toml")).expect("case");
    scene.steps = steps;
    for p in &mut scene.probes {
        p.average = Some(wcsph::scenes::Average { from: 0.2, every: 10 });
    }
    scene
}

fn options(dir: &std::path::Path) -> RunOptions {
    RunOptions { out: Some(dir.to_path_buf()), threads: 1, ..Default::default() }
}

/// A short SPH run of the paper case writes a finite force history and the line files.
#[test]
fn short_sph_cylinder_run_writes_finite_forces() {
    let scene = short_case(150);
    let dir = tempfile::tempdir().expect("tmp");
    let g = cylinder::geometry(&scene).expect("geometry");
    assert!(
        (g.side - 1.0).abs() < 1e-12
            && (g.cylinder[0] - 7.5).abs() < 1e-12
            && (g.cylinder[3] - 3.0).abs() < 1e-12,
        "{g:?}"
    );
    let s = cylinder::simulate(&scene, &options(dir.path()), None).expect("runs");
    assert_eq!(s.status, "completed");
    assert_eq!(s.penetrations[0], 0);
    assert!((s.re - 150.0).abs() < 1e-9);
    let rows = read_forces(&dir.path().join("forces.csv")).expect("forces.csv");
    assert_eq!(rows.len(), 150);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    // the fluid starts at rest and accelerates: drag is positive by the end
    assert!(rows[149][3] > 0.0, "{:?}", rows[149]);
    for f in [
        "recovery.csv",
        "tau_xy.csv",
        "cylinder.json",
        "summary.json",
        "wall_force.csv",
        "control.csv",
        "line_recovery.csv",
        "line_tau.csv",
        "velocity_final.png",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    // 150 steps from step 100 every 10: samples at 100, 110, ..., 150
    let meta = std::fs::read_to_string(dir.path().join("line_recovery.json")).expect("json");
    assert!(meta.contains("\"samples\": 6"), "{meta}");
    assert!(s.collision_factor[1] < 1.2, "{:?}", s.collision_factor);
    // the controller's record: one row per step, mean speed rising under the ramp
    let control = std::fs::read_to_string(dir.path().join("control.csv")).expect("control.csv");
    assert_eq!(control.lines().count(), 151);
}

/// A cylinder run stopped after a checkpoint and resumed writes the uninterrupted run's bits:
/// the state, the controller's force, the wall-force and control histories (rows written after
/// the checkpoint are dropped, none duplicated) and the time-averaged probes.
#[test]
fn a_resumed_cylinder_run_has_the_uninterrupted_bits() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let full = wcsph::engine::run::run(&short_case(300), &options(&a)).expect("uninterrupted run");
    // the interrupted run: a checkpoint at step 150, then it went on to 200 and stopped
    let origin = wcsph::engine::checkpoint::Origin { refine: 1, ..Default::default() };
    let first = RunOptions { checkpoint_every: 150, origin: Some(origin), ..options(&b) };
    wcsph::engine::run::run(&short_case(200), &first).expect("first part");
    let ck = wcsph::engine::checkpoint::read(&b).expect("checkpoint");
    assert_eq!(ck.step, 150);
    let rest = RunOptions { resume: Some(ck), ..options(&b) };
    let resumed = wcsph::engine::run::run(&short_case(300), &rest).expect("resumed part");
    assert_eq!(resumed.final_digest, full.final_digest);
    for f in ["wall_force.csv", "control.csv", "line_recovery.csv", "line_tau.csv", "particles_final.csv"] {
        let (x, y) = (std::fs::read_to_string(a.join(f)).expect(f), std::fs::read_to_string(b.join(f)).expect(f));
        assert_eq!(x.lines().count(), y.lines().count(), "{f}: row count");
        assert!(x == y, "{f} differs after the resume");
    }
}

/// The void fraction: none in the starting lattice of the channel; a cavity carved out of it
/// behind the cylinder is measured as its share of the fluid region.
#[test]
fn void_fraction_measures_a_cavity_behind_the_cylinder() {
    use wcsph::engine::sim::Snapshot;
    let scene = short_case(10);
    let g = cylinder::geometry(&scene).expect("geometry");
    let snap = |keep: &dyn Fn(f64, f64) -> bool| {
        let parts: Vec<_> = scene.particles.iter().filter(|q| keep(q.x[0], q.x[1])).collect();
        Snapshot {
            kind: parts.iter().map(|q| q.kind).collect(),
            x: parts.iter().map(|q| q.x[0]).collect(),
            y: parts.iter().map(|q| q.x[1]).collect(),
            ..Default::default()
        }
    };
    assert_eq!(cylinder::void_fraction(&snap(&|_, _| true), &g), 0.0);
    // no fluid in x in [10, 14], y in [2, 3]: 4 L² of the 99 L² fluid region
    let hole = |x: f64, y: f64| (10.0..14.0).contains(&x) && (2.0..3.0).contains(&y);
    let f = cylinder::void_fraction(&snap(&|x, y| !hole(x, y)), &g);
    let area = (g.x_range[1] - g.x_range[0]) * (g.channel[1] - g.channel[0]) - g.side * g.side;
    assert!((f - 4.0 / area).abs() < 0.01, "{f} against {}", 4.0 / area);
    // and the wall particles do not count as fluid
    let walls_only = snap(&|_, _| true);
    let walls_only = Snapshot {
        kind: walls_only.kind.iter().map(|_| wcsph_core::Kind::Wall).collect(),
        ..walls_only
    };
    assert_eq!(cylinder::void_fraction(&walls_only, &g), 1.0);
}

/// The open-channel emulation (`cases/square_cylinder_open_8.toml`: periodic in x and y, no
/// container, a fringe relaxing to the uniform stream): the analysis reads the cylinder, the
/// channel as one y period and U as the stream's speed (not the controller's target, which is
/// the domain mean U A/(A - L²)); the starting lattice has no empty cell; and a case with
/// neither a container nor a periodic y axis is refused by name.
#[test]
fn the_open_channel_case_has_its_geometry_and_stream() {
    let mut scene = case::load(&repo("cases/square_cylinder_open_8.toml")).expect("case");
    let (g, u) = cylinder::check_case(&scene).expect("an analysable cylinder case");
    assert_eq!(g.channel, [0.0, 20.0]);
    assert_eq!(g.x_range, [0.0, 26.0]);
    let want = [10.0, 11.0, 9.5, 10.5];
    assert!(g.cylinder.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", g.cylinder);
    assert_eq!(u, 1.0);
    let target = scene.control.expect("control").mean_speed;
    assert!((target - 520.0 / 519.0).abs() < 1e-12, "{target}");
    let re = u * g.side / scene.params.nu;
    assert!((re - 100.0).abs() < 1e-9, "Re {re}");
    let start = wcsph::engine::sim::Snapshot {
        kind: scene.particles.iter().map(|q| q.kind).collect(),
        x: scene.particles.iter().map(|q| q.x[0]).collect(),
        y: scene.particles.iter().map(|q| q.x[1]).collect(),
        ..Default::default()
    };
    assert_eq!(cylinder::void_fraction(&start, &g), 0.0);
    assert!(scene.particles.iter().filter(|q| q.kind == wcsph_core::Kind::Fluid).all(|q| q.v == [1.0, 0.0]));
    scene.params.domain.periodic[1] = false;
    let e = cylinder::geometry(&scene).expect_err("no channel");
    assert!(format!("{e:#}").contains("no container"), "{e:#}");
}

/// The grid's periodic sides (`--periodic-sides`) are periodic: moving the obstacle across the
/// channel by whole cells leaves the force history unchanged (to round-off: the rows' sums
/// start elsewhere), while between the free-slip sides the same move changes it.
#[test]
fn lattice_periodic_sides_are_periodic() {
    let run = |periodic_sides: bool, shift: f64| {
        let mut cfg = ChannelConfig::sohankar(100.0, 4, 6.0, 3.0, 3.0);
        cfg.periodic_sides = periodic_sides;
        cfg.obstacle[2] += shift;
        cfg.obstacle[3] += shift;
        cfg.t_end = 6.0;
        cfg.t_avg = 3.0;
        cfg.map_per_l = 1;
        channel::solve(&cfg).expect("solves")
    };
    let max_diff = |a: &channel::ChannelSolution, b: &channel::ChannelSolution| {
        assert_eq!(a.forces.len(), b.forces.len());
        a.forces.iter().zip(&b.forces).map(|(p, q)| (p[3] - q[3]).abs().max((p[4] - q[4]).abs())).fold(0.0, f64::max)
    };
    let (p0, p1) = (run(true, 0.0), run(true, 2.0));
    let (f0, f1) = (run(false, 0.0), run(false, 2.0));
    let (dp, df) = (max_diff(&p0, &p1), max_diff(&f0, &f1));
    eprintln!("largest change of Cd or Cl by the move: periodic sides {dp:.2e}, free slip {df:.2e}");
    assert!(p0.forces.iter().all(|r| r[3].is_finite()) && p0.cd_mean > 0.5, "Cd {}", p0.cd_mean);
    assert!(dp < 1e-9, "periodic sides: {dp}");
    assert!(df > 1e-3, "free slip: {df}");
    assert!(max_diff(&p0, &f0) > 1e-3, "periodic and free-slip sides agree: {}", max_diff(&p0, &f0));
}

/// `wcsph validate --case cylinder-open` reads its targets from the reference file: Sohankar et
/// al.'s finest grid (Table IV, grid 3), St 0.146 and mean Cd 1.478.
#[test]
fn the_open_channel_targets_are_sohankars_finest_grid() {
    let dir = wcsph::studies::dambreak::reference_dir();
    let [st, cd] = wcsph::studies::validate::sohankar_finest(&dir).expect("the reference file");
    assert_eq!((st, cd), (0.146, 1.478));
    let e = wcsph::studies::validate::sohankar_finest(std::path::Path::new("/nonexistent")).expect_err("no file");
    assert!(format!("{e:#}").contains("square_cylinder_sohankar1998_re100.csv"), "{e:#}");
}
