//! The paper's flow past a square cylinder (SPEC §5.2, paper §5.2).
//!
//! # Set-up
//!
//! The case file (`cases/square_cylinder_paper.toml`, `cases/square_cylinder_fine.toml`) holds
//! a channel periodic in x with wall particles top and bottom and one filled `[[wall_box]]`
//! with `measure = true`: the cylinder. This driver reads the geometry back from the scene:
//!
//! * the cylinder: the bounding box of the measured wall particles, grown by half their spacing
//!   (`sqrt(m/ρ0)`) on each side — the case files place the particles at the centres of the
//!   `dx × dx` cells that tile `[7.5, 8.5] × [2, 3]`, as the fluid particles tile the fluid, so
//!   that the solid faces lie half-way between the last fluid and the first wall particle,
//!   where a dummy-particle wall acts. Its height is `L`;
//! * the channel height `H`: the container's y extent, or with no container and a domain
//!   periodic in y (the open channel emulated with periodic sides and a uniform fringe,
//!   `cases/square_cylinder_open_8.toml`) the domain's y period; the period: the domain's x
//!   extent;
//! * `U`: `[output] u_ref` (or `--u`); `ν`, `ρ0`, `dt` from the scene.
//!
//! # Flow-rate control
//!
//! The flow is driven by a uniform body force `F(t)` along x, set before every step by a PI
//! controller on the mass-weighted mean fluid velocity `ū` ([`SpeedController`]):
//! `F = F0 + K_p e + K_i ∫ e dt`, `e = U_t(t) − ū`, `K_p = 2/τ_c`, `K_i = 1/τ_c²` (a critically
//! damped double pole at `−1/τ_c` for the plant `dū/dt = F`), `τ_c = 1 L/U` by default,
//! `F0 = 12 ν U / H²` (plane Poiseuille), and the target `U_t` ramped linearly from 0 to `U`
//! over `ramp` (default 5 L/U) so that the start from rest sends no pressure pulse through the
//! weakly compressible fluid. The grid reference ([`crate::reference::channel`]) uses the
//! same controller.
//!
//! # Outputs (in `--out DIR`)
//!
//! * `forces.csv`: `t, Fx, Fy, Cd, Cl` every step, `F` the force of the fluid on the cylinder
//!   (pressure, viscous and wall-model terms, N per unit depth, from the core's
//!   `StepReport::wall_force`), `Cd = Fx / (½ ρ0 U² L)`, `Cl = Fy / (½ ρ0 U² L)`;
//! * `recovery.csv`: time-mean `u/U` along `y = 2.5 L` behind the cylinder (Shepard kernel
//!   interpolation over fluid and wall particles, minimum image in x), with the grid
//!   reference's value where `--reference` is given; `tau_xy.csv`: time-mean `τ_xy/(ρ0 U²)`
//!   along `x = 12 L` (fluid particles only; `τ_xy = μ ε_xy` from the stress viscosity);
//! * `velocity_mean.png`, `velocity_final.png`: speed maps `|v|/U` (paper Figs. 10-11);
//! * `summary.json`: St, mean Cd, Cl_rms, the log fit of the recovery (paper Eqs. 29-30,
//!   Table 2), σ of the recovery for `x/L > 13` against the reference (Table 3), σ of τ_xy,
//!   penetrations, density range, the collision model's summed factor, and the run status.
//!
//! # Analysis
//!
//! * Strouhal number ([`strouhal`]): the lift after `t_avg` (default: the second half of the
//!   run) is block-averaged to about 100 samples per `L/U`, its mean removed, Hann-windowed,
//!   and the frequency of the largest periodogram value is searched on a grid of `1/(20 T)`
//!   (T the window) between `2/T` and `0.6 U/L` (above it the SPH lift is acoustic noise, which
//!   at dx = L/8 otherwise wins), then refined by golden section. For a clean
//!   sinusoid of a few periods the error is far below the grid spacing (tested).
//! * `Cl_rms = sqrt(mean(Cl²))` over the window, from the raw per-step signal and from the
//!   block means (the SPH force carries acoustic noise at the step scale that inflates the raw
//!   value); `Cd` is the window mean.
//! * The log fit ([`fit_log`]): `v/U = a + b ln(x/L − c)` by least squares, `c < min x`; for
//!   each `c` the best `a, b` are linear least squares on `ln(x − c)`; `c` is found by a scan of
//!   `ln(min x − c)` over 600 points from `1e-6` to `10` times the span, refined by golden
//!   section. Reported: `SSE`, `MSE = SSE/(n − 3)`, `R²`, adjusted `R² = 1 − (1 − R²)(n − 1)/(n − 3)`.

use std::path::Path;

use anyhow::{ensure, Context, Result};
use serde::Serialize;
use wcsph_core::WallModel;

use crate::analysis::signal::{
    fit_log, force_stats, shedding_periods, sigma_against, strouhal_of_periods, windowed_strouhal,
    write_forces, ForceStats, LogFit,
};
use crate::engine::output::{fmt, write_atomic};
use crate::engine::probe::Interp;
use crate::reference::channel;
use crate::engine::run::RunOptions;
use crate::scenes::{Kind, Scene};
use crate::engine::sim::Snapshot;
use crate::plot::write_speed_map;

// ---------------------------------------------------------------------------------------------
// The driver

/// Geometry read back from a scene.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Geometry {
    /// Cylinder `[x0, x1, y0, y1]`.
    pub cylinder: [f64; 4],
    /// Side L (the cylinder's height).
    pub side: f64,
    /// Channel `[y0, y1]`.
    pub channel: [f64; 2],
    /// Domain x range (the period).
    pub x_range: [f64; 2],
    /// Fluid particle spacing (from the wall particle mass).
    pub dx: f64,
}

/// Reads the cylinder and channel back from a scene (see the module docs).
pub fn geometry(scene: &Scene) -> Result<Geometry> {
    let p = &scene.params;
    let (lo, hi) = p.measured_walls.ok_or_else(|| {
        anyhow::anyhow!("the case has no measured wall box (`measure = true`): no cylinder")
    })?;
    ensure!(hi > lo, "the measured wall box is empty");
    let parts = &scene.particles[lo as usize..hi as usize];
    let dx = (parts[0].mass / p.rho0).sqrt();
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for q in parts {
        b[0] = b[0].min(q.x[0]);
        b[1] = b[1].max(q.x[0]);
        b[2] = b[2].min(q.x[1]);
        b[3] = b[3].max(q.x[1]);
    }
    let cyl = [
        b[0] - dx / 2.0,
        b[1] + dx / 2.0,
        b[2] - dx / 2.0,
        b[3] + dx / 2.0,
    ];
    ensure!(p.domain.periodic[0], "the channel must be periodic in x");
    // the channel's walls, or with periodic sides (the open-channel emulation) one period
    let channel = match (p.barriers.container, p.domain.periodic[1]) {
        (Some(c), _) => [c.min[1], c.max[1]],
        (None, true) => [p.domain.bounds.min[1], p.domain.bounds.max[1]],
        (None, false) => anyhow::bail!("the case has no container (the channel walls) and is not periodic in y"),
    };
    Ok(Geometry {
        cylinder: cyl,
        side: cyl[3] - cyl[2],
        channel,
        x_range: [p.domain.bounds.min[0], p.domain.bounds.max[0]],
        dx,
    })
}

/// What `wcsph cylinder` produced.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub name: String,
    /// Wall model and parameters.
    pub wall_model: String,
    /// Wall model parameters, as the core holds them.
    pub wall_params: String,
    /// Geometry.
    pub geometry: Geometry,
    /// Particles.
    pub fluid_particles: usize,
    /// Particles.
    pub wall_particles: usize,
    /// Reynolds number `U L / ν`.
    pub re: f64,
    /// Target speed U.
    pub u: f64,
    /// Time step.
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Simulated time (L/U).
    pub t_end: f64,
    /// Force statistics.
    pub forces: ForceStats,
    /// Mean body force in the window (U²/L).
    pub body_force_mean: f64,
    /// Mean fluid speed in the window (U).
    pub mean_speed: f64,
    /// Log fit of the recovery over `x > rear face`.
    pub recovery_fit: Option<LogFit>,
    /// Log fit of the grid reference's recovery, same range.
    pub reference_fit: Option<LogFit>,
    /// σ of the recovery for x/L > 13 against the reference (U).
    pub recovery_sigma_x13: Option<f64>,
    /// σ of τ_xy/(ρU²) along x/L = 12 against the reference.
    pub tau_sigma: Option<f64>,
    /// Largest |τ_xy|/(ρU²) on the x/L = 12 line.
    pub tau_max: f64,
    /// Reference St, Cd, Cl_rms.
    pub reference_forces: Option<[f64; 3]>,
    /// The reference's next-strongest peak of the lift spectrum: St and power relative to its
    /// strongest, over the reference's own window (none without a reference).
    pub reference_second_peak: Option<[f64; 2]>,
    /// The dominant St in consecutive windows of 15 L/U from the window start, `[from, to, St]`
    /// (a window resolves St above 2/15 ≈ 0.13).
    pub st_windows: Vec<[f64; 3]>,
    /// The same for the reference's force history (`forces.csv`), when one is given.
    pub reference_st_windows: Vec<[f64; 3]>,
    /// The shedding cycles of the lift over the window, `[start, period]` (L/U), from its
    /// upward mean crossings ([`shedding_periods`]): whether the frequency drifts in the window.
    pub shedding_periods: Vec<[f64; 2]>,
    /// St of those whole cycles: their number over their total length (NaN when none).
    pub strouhal_periods: f64,
    /// The same for the reference's force history over the same window.
    pub reference_shedding_periods: Vec<[f64; 2]>,
    /// St of the reference's whole cycles in the window.
    pub reference_strouhal_periods: f64,
    /// Largest summed collision factor `Σ 1/(1 + 5 r²/d_p²)` over walls within r0, at the
    /// start and at the end (0 unless the collision model is on).
    pub collision_factor: [f64; 2],
    /// The fraction of the fluid region (the channel less the cylinder) covered by 2 dx × 2 dx
    /// cells that hold no fluid particle at the end: 0 in a flow that fills its channel, a
    /// cavity in the wake otherwise ([`void_fraction`]).
    pub void_fraction: f64,
    /// Penetrations: most at any step, at the end.
    pub penetrations: [u32; 2],
    /// Particles out of the domain: most at any step, at the end.
    pub out_of_domain: [u32; 2],
    /// Fluid density range over the run.
    pub rho_range: [f64; 2],
    /// Largest fluid speed seen (U).
    pub max_speed: f64,
    /// Steps whose stability limits fell below dt.
    pub unstable_steps: u64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// "completed" or why the run stopped.
    pub status: String,
    /// The run's stop, typed (`None` when its summary does not record one and did not
    /// complete).
    pub stop: Option<crate::engine::outcome::Stop>,
}

impl Summary {
    /// Whether the analysed run completed every step.
    pub fn completed(&self) -> bool {
        self.stop.as_ref().is_some_and(crate::engine::outcome::Stop::completed)
    }
}

/// Width of the windows of [`Summary::st_windows`] (L/U).
const ST_WINDOW: f64 = 15.0;

/// Largest summed collision factor `Σ 1/(1 + 5 r²/d_p²)` over wall particles within r0 of a
/// fluid particle (0 unless the collision model is on).
fn collision_factor(snap: &Snapshot, wall: WallModel, g: &Geometry) -> f64 {
    let WallModel::Collision { r0, d_p, .. } = wall else {
        return 0.0;
    };
    let period = g.x_range[1] - g.x_range[0];
    let key = |x: f64, y: f64| -> (i64, i64) {
        let xx = g.x_range[0] + (x - g.x_range[0]).rem_euclid(period);
        (((xx - g.x_range[0]) / r0).floor() as i64, (y / r0).floor() as i64)
    };
    let nx = ((period / r0).floor() as i64).max(1);
    let mut bins: std::collections::HashMap<(i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for i in (0..snap.len()).filter(|&i| snap.kind[i] == Kind::Wall && snap.x[i].is_finite() && snap.y[i].is_finite()) {
        let (cx, cy) = key(snap.x[i], snap.y[i]);
        bins.entry((cx.min(nx - 1), cy)).or_default().push(i);
    }
    let mut best = 0.0f64;
    for i in (0..snap.len()).filter(|&i| snap.kind[i] == Kind::Fluid && snap.x[i].is_finite() && snap.y[i].is_finite()) {
        let (cx, cy) = key(snap.x[i], snap.y[i]);
        let mut s = 0.0;
        for dy in -1..=1 {
            for dx in -1..=1 {
                let c = ((cx.min(nx - 1) + dx).rem_euclid(nx), cy + dy);
                for &p in bins.get(&c).map_or(&[][..], Vec::as_slice) {
                    let mut rx = snap.x[i] - snap.x[p];
                    rx -= period * (rx / period).round();
                    let ry = snap.y[i] - snap.y[p];
                    let r2 = rx * rx + ry * ry;
                    if r2 < r0 * r0 {
                        s += 1.0 / (1.0 + 5.0 * r2 / (d_p * d_p));
                    }
                }
            }
        }
        best = best.max(s);
    }
    best
}

/// The fraction of the fluid region covered by empty cells: the channel `x_range × channel` in
/// cells of about 2 dx (a whole number per period and per channel height), those whose centre
/// is inside the cylinder or within dx of its faces left out, and of the rest the share that
/// holds no fluid particle. A filled channel has about four particles per cell and none
/// empty; continuity density lets a cavity open behind the body and the fluid crowd elsewhere
/// while its densities stay near ρ0, which only the particles' positions show.
pub fn void_fraction(snap: &Snapshot, g: &Geometry) -> f64 {
    let period = g.x_range[1] - g.x_range[0];
    let height = g.channel[1] - g.channel[0];
    let nx = ((period / (2.0 * g.dx)).round() as usize).max(1);
    let ny = ((height / (2.0 * g.dx)).round() as usize).max(1);
    let (w, h) = (period / nx as f64, height / ny as f64);
    let mut count = vec![0u32; nx * ny];
    for i in (0..snap.len()).filter(|&i| snap.kind[i] == Kind::Fluid) {
        let (x, y) = (snap.x[i], snap.y[i]);
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let a = ((x - g.x_range[0]).rem_euclid(period) / w).floor() as usize;
        let b = ((y - g.channel[0]) / h).floor();
        if b >= 0.0 && (b as usize) < ny {
            count[b as usize * nx + a.min(nx - 1)] += 1;
        }
    }
    let c = g.cylinder;
    let (mut cells, mut empty) = (0usize, 0usize);
    for b in 0..ny {
        for a in 0..nx {
            let (x, y) = (g.x_range[0] + (a as f64 + 0.5) * w, g.channel[0] + (b as f64 + 0.5) * h);
            if x > c[0] - g.dx && x < c[1] + g.dx && y > c[2] - g.dx && y < c[3] + g.dx {
                continue;
            }
            cells += 1;
            if count[b * nx + a] == 0 {
                empty += 1;
            }
        }
    }
    if cells == 0 {
        0.0
    } else {
        empty as f64 / cells as f64
    }
}

/// `|v|/U` on a `dims` grid over the channel (2 cells per dx).
fn speed_map(snap: &Snapshot, scene: &Scene, g: &Geometry, u: f64) -> ([usize; 2], Vec<f64>) {
    let l = g.side;
    let per_l = (2.0 * l / g.dx).round().max(1.0);
    let mx = (((g.x_range[1] - g.x_range[0]) / l) * per_l).round() as usize;
    let my = (((g.channel[1] - g.channel[0]) / l) * per_l).round() as usize;
    let it = Interp::new(snap, &scene.params);
    let (w, h) = ((g.x_range[1] - g.x_range[0]) / mx as f64, (g.channel[1] - g.channel[0]) / my as f64);
    let mut out = vec![0.0; mx * my];
    for b in 0..my {
        for a in 0..mx {
            let v = it.at(g.x_range[0] + (a as f64 + 0.5) * w, g.channel[0] + (b as f64 + 0.5) * h);
            out[b * mx + a] = (v[0] * v[0] + v[1] * v[1]).sqrt() / u;
        }
    }
    ([mx, my], out)
}

/// What a cylinder case must hold for the analysis: the measured box, `[control]`,
/// `output.forces`, and the averaged probes `recovery` (along the channel's mid-line behind the
/// cylinder) and `tau` (across the channel). Returns the geometry and the speed `U`: the
/// controller's target, or with a fringe relaxing to a uniform stream (the open channel) the
/// stream's speed.
pub fn check_case(scene: &Scene) -> Result<(Geometry, f64)> {
    let g = geometry(scene)?;
    let c = scene
        .control
        .ok_or_else(|| anyhow::anyhow!("the cylinder case needs [control] (the mean-speed controller)"))?;
    ensure!(scene.output.forces, "the cylinder case needs `forces = true` in [output] (wall_force.csv)");
    for name in ["recovery", "tau"] {
        let p = scene.probes.iter().find(|p| p.name == name).ok_or_else(|| {
            anyhow::anyhow!("the cylinder case needs a [[probe]] named {name:?} with average_from")
        })?;
        ensure!(p.average.is_some(), "the cylinder case's probe {name:?} needs average_from (a time average)");
    }
    // the open-channel emulation (a fringe relaxing to a uniform stream): U is the stream's
    // speed, not the controller's domain mean (which the cylinder's area raises by L²/A)
    let f = &scene.params.fringe;
    let u = if f.on() && f.profile == wcsph_core::FringeProfile::Uniform { f.speed } else { c.mean_speed };
    Ok((g, u))
}

/// The scene a run directory was made from (its `case.json`).
pub fn scene_of_dir(dir: &Path) -> Result<Scene> {
    let path = dir.join(crate::engine::ORIGIN_FILE);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("reading {} (is {} a run's output directory?)", path.display(), dir.display()))?;
    let origin: crate::engine::checkpoint::Origin =
        serde_json::from_str(&text).with_context(|| format!("{} is not a run's case record", path.display()))?;
    crate::engine::scene_of(&origin)
}

/// Runs a cylinder case into `out` (with `opts`' threads and precision) and analyses it.
pub fn simulate(scene: &Scene, opts: &RunOptions, reference: Option<&Path>) -> Result<Summary> {
    check_case(scene)?;
    let out = opts.out.clone().ok_or_else(|| anyhow::anyhow!("the cylinder run needs an output directory"))?;
    run_keeping_outputs(scene, opts)?;
    analyse(scene, &out, reference, None)
}

/// Runs; a run that blew up has written its outputs and summary (with the reason in `status`),
/// which the analysis reports: only other errors are returned.
pub fn run_keeping_outputs(scene: &Scene, opts: &RunOptions) -> Result<()> {
    let summary = opts.out.as_ref().map(|d| d.join("summary.json"));
    if let Some(p) = &summary {
        // a stale summary must not pass for this run's
        let _ = std::fs::remove_file(p);
    }
    match crate::engine::run::run(scene, opts) {
        Ok(_) => Ok(()),
        Err(e) if summary.as_ref().is_some_and(|p| p.exists()) => {
            eprintln!("{e:#}");
            Ok(())
        }
        Err(e) => Err(e),
    }
}

fn read_table(path: &Path, cols: usize) -> Result<Vec<Vec<f64>>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = Vec::new();
    for (k, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), k + 2))?;
        let row: Vec<f64> = (0..cols)
            .map(|c| {
                rec.get(c)
                    .ok_or_else(|| anyhow::anyhow!("{}: row {} is short", path.display(), k + 2))
                    .and_then(|v| v.trim().parse::<f64>().map_err(anyhow::Error::from))
            })
            .collect::<Result<_>>()?;
        out.push(row);
    }
    Ok(out)
}

/// Analyses the outputs of a run of a cylinder case in `dir` (`summary.json`,
/// `wall_force.csv`, `control.csv`, `line_recovery.csv`, `line_tau.csv`,
/// `particles_final.csv`): writes `forces.csv`, `recovery.csv`, `tau_xy.csv`,
/// `velocity_final.png` and `cylinder.json`.
pub fn analyse(scene: &Scene, dir: &Path, reference: Option<&Path>, t_avg: Option<f64>) -> Result<Summary> {
    let (g, u) = check_case(scene)?;
    let p = &scene.params;
    let l = g.side;
    let tu = l / u;
    let re = u * l / p.nu;
    let rho0 = p.rho0;
    let dt = p.dt;
    let q = 0.5 * rho0 * u * u * l;
    let run_path = dir.join("summary.json");
    let run: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&run_path).with_context(|| format!("reading {} (has the run finished?)", run_path.display()))?,
    )
    .with_context(|| format!("{} is not a run summary", run_path.display()))?;
    let num = |k: &str| run.get(k).and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN);
    let int = |k: &str| run.get(k).and_then(serde_json::Value::as_u64).unwrap_or(0);
    let steps = int("steps");
    let status = run.get("status").and_then(|v| v.as_str()).unwrap_or("unknown").to_string();
    let stop = crate::engine::outcome::Stop::from_summary(&run);
    let t_end = steps as f64 * dt / tu;
    let probe_from = |name: &str| {
        scene.probes.iter().find(|p| p.name == name).and_then(|p| p.average).map(|a| a.from / tu)
    };
    let t_avg = t_avg.or_else(|| probe_from("recovery")).unwrap_or(0.5 * t_end);
    let forces: Vec<[f64; 5]> = read_table(&dir.join("wall_force.csv"), 4)?
        .into_iter()
        .map(|r| [r[1] / tu, r[2], r[3], r[2] / q, r[3] / q])
        .collect();
    write_forces(&dir.join("forces.csv"), &forces)?;
    let stats = force_stats(&forces, t_avg);
    let control = read_table(&dir.join("control.csv"), 4)?;
    let window: Vec<&Vec<f64>> = control.iter().filter(|r| r[1] / tu >= t_avg).collect();
    let mean = |k: usize| {
        if window.is_empty() {
            f64::NAN
        } else {
            window.iter().map(|r| r[k]).sum::<f64>() / window.len() as f64
        }
    };
    let (body_force_mean, mean_speed) = (mean(3) / (u * u / l), mean(2) / u);
    let rec_line = crate::engine::probe::read(&dir.join("line_recovery.csv"))?;
    let xs: Vec<f64> = rec_line.iter().map(|s| s.x / l).collect();
    let rec: Vec<f64> = rec_line.iter().map(|s| s.vx / u).collect();
    let tau_line = crate::engine::probe::read(&dir.join("line_tau.csv"))?;
    let ys: Vec<f64> = tau_line.iter().map(|s| (s.y - g.channel[0]) / l).collect();
    let tau: Vec<f64> = tau_line.iter().map(|s| s.tau_xy / (rho0 * u * u)).collect();
    let recovery_fit = fit_log(&xs, &rec);
    let (mut reference_fit, mut sig_rec, mut sig_tau, mut ref_forces) = (None, None, None, None);
    let (mut ref_rec, mut ref_tau): (Option<Vec<[f64; 2]>>, Option<Vec<[f64; 2]>>) = (None, None);
    let (mut ref_second, mut ref_windows, mut ref_periods) = (None, Vec::new(), Vec::new());
    if let Some(rd) = reference {
        let rr = channel::read_pairs(&rd.join("recovery.csv"))?;
        let rt = channel::read_pairs(&rd.join("tau_xy.csv"))?;
        let rx: Vec<f64> = rr.iter().map(|r| r[0]).collect();
        let ry: Vec<f64> = rr.iter().map(|r| r[1]).collect();
        reference_fit = fit_log(&rx, &ry);
        sig_rec = Some(sigma_against(&xs, &rec, &rr, 13.0));
        sig_tau = Some(sigma_against(&ys, &tau, &rt, -1.0));
        ref_forces = channel::read_forces_summary(rd);
        // the reference's force history, read once: its windows over the SPH's window, its
        // second spectral peak over its own (as its summary's St)
        if let Ok(rows) = crate::analysis::signal::read_forces(&rd.join("forces.csv")) {
            ref_windows = windowed_strouhal(&rows, t_avg, ST_WINDOW);
            ref_periods = shedding_periods(&rows, t_avg, ref_forces.map_or(f64::NAN, |r| r[0]));
            ref_second = channel::read_t_avg(rd).map(|ta| {
                let s = force_stats(&rows, ta);
                [s.strouhal_second, s.second_power]
            });
        }
        ref_rec = Some(rr);
        ref_tau = Some(rt);
    }
    let interp_ref = |r: &Option<Vec<[f64; 2]>>, x: f64| {
        r.as_ref().map_or(f64::NAN, |r| {
            let (a, b): (Vec<f64>, Vec<f64>) = r.iter().map(|p| (p[0], p[1])).unzip();
            crate::analysis::compare::interp(&a, &b, x)
        })
    };
    write_atomic(&dir.join("recovery.csv"), |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["x", "u_over_U", "fit", "reference"])?;
        for (k, x) in xs.iter().enumerate() {
            let fit = recovery_fit.map_or(f64::NAN, |f| f.a + f.b * (x - f.c).ln());
            c.write_record([fmt(*x), fmt(rec[k]), fmt(fit), fmt(interp_ref(&ref_rec, *x))])?;
        }
        c.flush()?;
        Ok(())
    })?;
    write_atomic(&dir.join("tau_xy.csv"), |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["y", "tau_over_rhoU2", "reference"])?;
        for (k, y) in ys.iter().enumerate() {
            c.write_record([fmt(*y), fmt(tau[k]), fmt(interp_ref(&ref_tau, *y))])?;
        }
        c.flush()?;
        Ok(())
    })?;
    let snap = crate::engine::output::read_particles(&dir.join("particles_final.csv"))?;
    let (dims, fin) = speed_map(&snap, scene, &g, u);
    let vm = fin.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
    let ext = [g.x_range[0] / l, g.x_range[1] / l, g.channel[0] / l, g.channel[1] / l];
    let cyl = [g.cylinder[0] / l, g.cylinder[1] / l, g.cylinder[2] / l, g.cylinder[3] / l];
    let wname = p.wall.name();
    write_speed_map(
        &dir.join("velocity_final.png"),
        &format!("SPH {wname}: |v|/U at t = {t_end:.1} L/U, Re {re:.0}"),
        dims,
        &fin,
        ext,
        vm,
        cyl,
    )?;
    let start = Snapshot {
        kind: scene.particles.iter().map(|q| q.kind).collect(),
        x: scene.particles.iter().map(|q| q.x[0]).collect(),
        y: scene.particles.iter().map(|q| q.x[1]).collect(),
        ..Default::default()
    };
    let cf = [collision_factor(&start, p.wall, &g), collision_factor(&snap, p.wall, &g)];
    let voids = void_fraction(&snap, &g);
    let rr = run.get("rho_range_over_run").and_then(|v| v.as_array()).cloned().unwrap_or_default();
    let rho_range = [
        rr.first().and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN) / rho0,
        rr.get(1).and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN) / rho0,
    ];
    let periods = shedding_periods(&forces, t_avg, stats.strouhal);
    let summary = Summary {
        name: scene.name.clone(),
        wall_model: wname.to_string(),
        wall_params: format!("{:?}", p.wall),
        geometry: g,
        fluid_particles: scene.n_fluid(),
        wall_particles: scene.n_wall(),
        re,
        u,
        dt,
        steps,
        t_end,
        forces: stats,
        body_force_mean,
        mean_speed,
        recovery_fit,
        reference_fit,
        recovery_sigma_x13: sig_rec,
        tau_sigma: sig_tau,
        tau_max: tau.iter().copied().filter(|v| v.is_finite()).fold(0.0, |m, v| m.max(v.abs())),
        reference_forces: ref_forces,
        reference_second_peak: ref_second,
        st_windows: windowed_strouhal(&forces, t_avg, ST_WINDOW),
        reference_st_windows: ref_windows,
        strouhal_periods: strouhal_of_periods(&periods),
        shedding_periods: periods,
        reference_strouhal_periods: strouhal_of_periods(&ref_periods),
        reference_shedding_periods: ref_periods,
        collision_factor: cf,
        void_fraction: voids,
        penetrations: [int("max_penetrations") as u32, int("penetrations") as u32],
        out_of_domain: [int("max_out_of_domain") as u32, int("out_of_domain") as u32],
        rho_range,
        max_speed: num("max_speed_over_run") / u,
        unstable_steps: int("unstable_steps"),
        wall_seconds: num("wall_seconds"),
        particle_steps_per_second: num("particle_steps_per_second"),
        status,
        stop,
    };
    write_atomic(&dir.join("cylinder.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        w.write_all(b"\n")?;
        Ok(())
    })?;
    Ok(summary)
}

pub fn print_summary(s: &Summary, out: &Path) {
    let f = &s.forces;
    println!(
        "{} ({}): {} fluid + {} wall particles, Re {:.1}, {} steps (t = {:.2} L/U), {:.1} s ({:.3e} particle-steps/s)",
        s.name,
        s.wall_model,
        s.fluid_particles,
        s.wall_particles,
        s.re,
        s.steps,
        s.t_end,
        s.wall_seconds,
        s.particle_steps_per_second
    );
    println!(
        "  window t = {:.1}..{:.1} L/U ({:.1} periods): St = {:.4}, Cd = {:.4}, Cl_rms = {:.4} (raw {:.4}), mean Cl {:.4}",
        f.t_from, f.t_to, f.periods, f.strouhal, f.cd_mean, f.cl_rms_filtered, f.cl_rms, f.cl_mean
    );
    println!(
        "  mean speed {:.4} U, body force {:.5} U²/L",
        s.mean_speed, s.body_force_mean
    );
    if f.second_power > 0.0 {
        println!(
            "  lift spectrum: a second peak at St = {:.4} ({:.0} % of the strongest's power)",
            f.strouhal_second,
            100.0 * f.second_power
        );
    }
    if let Some(r) = s.reference_forces {
        println!(
            "  reference: St = {:.4}, Cd = {:.4}, Cl_rms = {:.4}",
            r[0], r[1], r[2]
        );
    }
    if let Some([st2, pw]) = s.reference_second_peak {
        if pw > 0.0 {
            println!(
                "  reference lift spectrum: a second peak at St = {st2:.4} ({:.0} % of the strongest's power)",
                100.0 * pw
            );
        }
    }
    let show = |w: &[[f64; 3]]| {
        w.iter().map(|r| format!("{:.0}-{:.0}: {:.3}", r[0], r[1], r[2])).collect::<Vec<_>>().join(", ")
    };
    if !s.st_windows.is_empty() {
        println!("  St per {ST_WINDOW:.0} L/U window: {}", show(&s.st_windows));
    }
    if !s.reference_st_windows.is_empty() {
        println!("  reference St per window:  {}", show(&s.reference_st_windows));
    }
    let cycles = |p: &[[f64; 2]]| p.iter().map(|c| format!("{:.2}", c[1])).collect::<Vec<_>>().join(" ");
    if !s.shedding_periods.is_empty() {
        println!(
            "  shedding periods (L/U, upward crossings of the lift's mean): {}; St of these cycles {:.4}",
            cycles(&s.shedding_periods),
            s.strouhal_periods
        );
    }
    if !s.reference_shedding_periods.is_empty() {
        println!(
            "  reference shedding periods, same window:                   {}; St of these cycles {:.4}",
            cycles(&s.reference_shedding_periods),
            s.reference_strouhal_periods
        );
    }
    if let Some(fit) = s.recovery_fit {
        println!(
            "  recovery fit v/U = {:.5} + {:.5} ln(x/L - {:.5}): adj R² {:.5}, MSE {:.3e}, SSE {:.3e} ({} points)",
            fit.a, fit.b, fit.c, fit.r2_adj, fit.mse, fit.sse, fit.n
        );
    }
    if let Some(fit) = s.reference_fit {
        println!(
            "  reference fit v/U = {:.5} + {:.5} ln(x/L - {:.5}): adj R² {:.5}",
            fit.a, fit.b, fit.c, fit.r2_adj
        );
    }
    if let Some(sg) = s.recovery_sigma_x13 {
        println!("  recovery σ (x/L > 13) against the reference: {sg:.6}");
    }
    if let Some(sg) = s.tau_sigma {
        println!(
            "  τ_xy σ on x/L = 12: {sg:.6} (max |τ|/(ρU²) {:.5})",
            s.tau_max
        );
    }
    println!(
        "  penetrations max {} (end {}), out of domain max {} (end {}), ρ/ρ0 in [{:.4}, {:.4}], max speed {:.3} U, collision factor {:.3} -> {:.3}, unstable steps {}",
        s.penetrations[0], s.penetrations[1], s.out_of_domain[0], s.out_of_domain[1], s.rho_range[0], s.rho_range[1], s.max_speed,
        s.collision_factor[0], s.collision_factor[1], s.unstable_steps
    );
    println!(
        "  fluid region empty at the end (2 dx cells without a fluid particle): {:.2} %{}",
        100.0 * s.void_fraction,
        if s.void_fraction > 0.01 { " — a cavity: the fluid no longer fills the channel" } else { "" }
    );
    println!("  status: {}; output in {}", s.status, out.display());
}
