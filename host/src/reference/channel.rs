//! Grid reference for the flow past a square cylinder: lattice Boltzmann (D2Q9, TRT).
//!
//! # Problem
//!
//! Lengths in units of the cylinder side `L`, velocities in units of the speed `U`, time in
//! `L/U`, `Re = U L / ν`. Two layouts ([`Layout`]):
//!
//! * [`Layout::Periodic`] — the SPH case of SPEC §5.2: a channel `length × height` (default
//!   20 × 5), periodic in x, no-slip walls at `y = 0` and `y = height`, a no-slip square obstacle
//!   (default `[7.5, 8.5] × [2, 3]`), driven by a uniform body force that a PI controller
//!   ([`crate::studies::cylinder::SpeedController`], the same one the SPH driver uses) adjusts every step
//!   so that the mean fluid velocity follows `U` (ramped from 0 over `ramp`, as the SPH run).
//!   `U` is the mean over the fluid area, which is what the SPH controller measures.
//! * [`Layout::Open`] — the set-up of Sohankar, Norberg & Davidson (1998) for the cross-check
//!   against their Re = 100 values: a uniform stream `U` past the obstacle between free-slip
//!   lateral boundaries (their "symmetry" condition), blockage `L / height`, the obstacle `x_u`
//!   behind the inlet and `x_d` ahead of the outlet. Inflow and outflow are made by a fringe
//!   region (Nordström, Nordin & Henningson 1999): the domain is periodic in x and `fringe`
//!   lengths are appended after the outlet, in which every node is relaxed towards the
//!   equilibrium at `(ρ, U, 0)` at a rate `σ_max sin²(π ξ)` (ξ across the fringe), which wipes
//!   out the wake so that a uniform stream re-enters at `x = 0`. An open outflow condition
//!   (zero-gradient populations) was tried first and blew up when the first vortices reached
//!   it at `n = 10`.
//!
//! # Method
//!
//! Lattice Boltzmann with the two-relaxation-time collision (Ginzburg), magic parameter
//! `Λ = 3/16` (for which halfway bounce-back puts a straight wall exactly half-way between
//! nodes, independently of the viscosity), Guo's forcing split into its symmetric and
//! antisymmetric parts. `n` lattice cells per `L`, lattice speed `u_lat` (Mach
//! `u_lat √3`), `ν_lat = u_lat n / Re`, `τ = 3 ν_lat + 1/2`. Nodes sit at cell centres
//! `((i + ½)/n, (j + ½)/n)`; the walls and the obstacle's faces lie on cell faces, so with
//! `7.5 n`, `2 n` integers the obstacle is exactly `[7.5, 8.5] × [2, 3]`. No-slip: halfway
//! bounce-back; free slip: specular reflection. The force on the obstacle is the
//! momentum exchange over its bounce-back links (Ladd), every step. Streaming and collision
//! are fused (pull); rows run in parallel with rayon and their sums are added in row order,
//! so a run is bit-identical for any thread count.
//!
//! The method is weakly compressible like SPH but at a much lower Mach number (0.087 at
//! `u_lat = 0.05`) and second order in space and time; it is a grid solution of the same
//! incompressible problem in the limit, which is what the paper's "DNS" stands for.
//!
//! # Accuracy and cost
//!
//! Sohankar et al. give, at Re = 100 and 5 % blockage (finest grid), St 0.146, Cd 1.478,
//! Cl_rms 0.153. Measured with this solver (`--sohankar`, `x_u = 10`, window = second half):
//!
//! | n per L | x_d | t (L/U) | St | Cd | Cl_rms |
//! |---|---|---|---|---|---|
//! | 8 | 10 | 80 | 0.1565 (+7.2 %) | 1.426 (−3.5 %) | 0.177 (+15 %) |
//! | 10 | 20 | 120 | 0.1471 (+0.8 %) | 1.413 (−4.4 %) | 0.163 (+6 %) |
//!
//! (the first is the test in `tests/tests/physics/cylinder.rs`). The start from a uniform stream sends
//! a pressure pulse (max |ρ − 1| 0.17 at n = 10, `u_lat = 0.08`) that decays long before the
//! window.
//!
//! Cost: one node update is about 25-50 ns on one core of the development machine, i.e. the
//! periodic channel at `n = 20` (40 000 nodes, 400 steps per `L/U` at `u_lat = 0.05`) takes
//! about 1-2 s of one core per `L/U`.
//!
//! The periodic channel of SPEC §5.2 is not the textbook cylinder: the wake leaves through
//! `x = 20 L` and comes back at `x = 0`, only 7.5 L ahead of the cylinder, so the cylinder sits
//! in its own wake. At n = 20 the lift is small and periodic (Cl amplitude ≈ 0.3, Cd ≈ 2.0-2.1)
//! until t ≈ 28 L/U, when the returning wake makes the whole channel meander: Cl then swings
//! by ±4-6 and Cd by 2.5-5 (t = 50..100: St 0.276, Cd 3.73, Cl_rms 3.59).
//!
//! # Output
//!
//! [`ChannelSolution`] holds the force history (t, Fx, Fy, Cd, Cl with `Cd = Fx / (½ρU²L)`),
//! the Strouhal number from the lift after `t_avg`, mean Cd and rms Cl, the time-mean `u/U`
//! along `y = line_y` behind the obstacle, the time-mean `τ_xy / (ρU²)` along `x = line_x`,
//! and time-mean and final speed maps. [`write`] writes them as CSV, JSON and PNG.

use std::path::Path;

use anyhow::{ensure, Context, Result};
use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::signal;
use crate::engine::observers::SpeedController;
use crate::engine::output::{fmt, write_atomic};

const C: [(i32, i32); 9] = [
    (0, 0),
    (1, 0),
    (0, 1),
    (-1, 0),
    (0, -1),
    (1, 1),
    (-1, 1),
    (-1, -1),
    (1, -1),
];
const W: [f64; 9] = [
    4.0 / 9.0,
    1.0 / 9.0,
    1.0 / 9.0,
    1.0 / 9.0,
    1.0 / 9.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
];
const OPP: [usize; 9] = [0, 3, 4, 1, 2, 7, 8, 5, 6];
/// `c_y → -c_y`.
const MIRROR_Y: [usize; 9] = [0, 1, 4, 3, 2, 8, 7, 6, 5];

/// Boundary layout.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Layout {
    /// Periodic in x, no-slip walls top and bottom, body force controlled to the mean speed.
    Periodic,
    /// Uniform inflow, zero-gradient outflow, free-slip lateral boundaries (Sohankar et al.).
    Open,
}

/// A channel run.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelConfig {
    /// Reynolds number `U L / ν`.
    pub re: f64,
    /// Lattice cells per `L`.
    pub n: usize,
    /// Lattice speed of `U` (Mach number `u_lat √3`).
    pub u_lat: f64,
    /// Layout.
    pub layout: Layout,
    /// Domain length (L).
    pub length: f64,
    /// Domain height (L).
    pub height: f64,
    /// Obstacle `[x0, x1, y0, y1]` (L).
    pub obstacle: [f64; 4],
    /// End time (L/U).
    pub t_end: f64,
    /// Start of the averaging window (L/U).
    pub t_avg: f64,
    /// Fringe length after the outlet (open layout), or at the end of the periodic channel
    /// (relaxing to the Poiseuille profile of mean U, as the SPH case's `[fringe]`; L).
    pub fringe: f64,
    /// The periodic layout's fringe rate (per L/U; the SPH case's `fringe.rate`).
    pub fringe_rate: f64,
    /// Ramp time of the target speed (periodic layout; L/U).
    pub ramp: f64,
    /// Controller time constant (L/U).
    pub control_tau: f64,
    /// Sample interval of forces and lines (L/U).
    pub sample: f64,
    /// The recovery line's height (L).
    pub line_y: f64,
    /// The τ_xy line's abscissa (L).
    pub line_x: f64,
    /// Map cells per L (maps are `length × height` at this resolution).
    pub map_per_l: usize,
    /// Open layout: periodic lateral boundaries (period `height`) instead of free slip, the
    /// layout of the SPH emulation `cases/square_cylinder_open_*.toml`, which has no lateral
    /// walls; the periodic layout ignores it.
    pub periodic_sides: bool,
}

impl ChannelConfig {
    /// The SPH case of SPEC §5.2 at `Re`, `n` cells per L.
    pub fn paper(re: f64, n: usize) -> Self {
        ChannelConfig {
            re,
            n,
            u_lat: 0.05,
            layout: Layout::Periodic,
            length: 20.0,
            height: 5.0,
            obstacle: [7.5, 8.5, 2.0, 3.0],
            t_end: 150.0,
            t_avg: 75.0,
            fringe: 0.0,
            fringe_rate: 10.0,
            ramp: 5.0,
            control_tau: 1.0,
            sample: 0.05,
            line_y: 2.5,
            line_x: 12.0,
            map_per_l: 8,
            periodic_sides: false,
        }
    }

    /// Sohankar et al. (1998): open channel, blockage `1/height`, obstacle `x_u` from the inlet
    /// and `x_d` from the outlet, centred.
    pub fn sohankar(re: f64, n: usize, height: f64, x_u: f64, x_d: f64) -> Self {
        let yc = height / 2.0;
        ChannelConfig {
            re,
            n,
            u_lat: 0.08,
            layout: Layout::Open,
            length: x_u + 1.0 + x_d + 5.0,
            height,
            obstacle: [x_u, x_u + 1.0, yc - 0.5, yc + 0.5],
            t_end: 200.0,
            t_avg: 100.0,
            fringe: 5.0,
            fringe_rate: 0.0,
            ramp: 0.0,
            control_tau: 1.0,
            sample: 0.05,
            line_y: yc,
            line_x: x_u + 4.5,
            map_per_l: 4,
            periodic_sides: false,
        }
    }
}

/// Results of a channel run (non-dimensional).
#[derive(Clone, Debug, Serialize)]
pub struct ChannelSolution {
    /// The configuration.
    pub config: ChannelConfig,
    /// Grid size (nodes).
    pub nx: usize,
    /// Grid size (nodes).
    pub ny: usize,
    /// Relaxation time τ.
    pub tau: f64,
    /// Steps run.
    pub steps: u64,
    /// Strouhal number `f L / U` from the lift after `t_avg` (NaN if no peak).
    pub strouhal: f64,
    /// The next-strongest peak of the lift spectrum (NaN when none has a quarter of the
    /// strongest's power) and its relative power.
    pub strouhal_second: [f64; 2],
    /// Mean drag coefficient after `t_avg`.
    pub cd_mean: f64,
    /// RMS lift coefficient after `t_avg` (`sqrt(mean(Cl²))`).
    pub cl_rms: f64,
    /// Mean body force after `t_avg` (U²/L; periodic layout).
    pub body_force_mean: f64,
    /// Mean fluid speed after `t_avg` (U).
    pub mean_speed: f64,
    /// Largest density deviation `|ρ/ρ0 - 1|` seen (compressibility check).
    pub max_density_deviation: f64,
    /// Forces `(t, Fx, Fy, Cd, Cl)`, `F` in `ρ U² L`, every `sample`.
    #[serde(skip)]
    pub forces: Vec<[f64; 5]>,
    /// Time-mean `u/U` along `y = line_y`: `(x, u)` for every node column behind the obstacle.
    #[serde(skip)]
    pub recovery: Vec<[f64; 2]>,
    /// Time-mean `τ_xy / (ρ U²)` along `x = line_x`: `(y, τ)`, walls included.
    #[serde(skip)]
    pub tau_line: Vec<[f64; 2]>,
    /// Map size (cells).
    pub map_dims: [usize; 2],
    /// Time-mean speed `|u|/U` on the map grid (row-major, bottom row first).
    #[serde(skip)]
    pub speed_mean: Vec<f64>,
    /// Final speed `|u|/U` on the map grid.
    #[serde(skip)]
    pub speed_final: Vec<f64>,
}

struct Lattice {
    nx: usize,
    ny: usize,
    solid: Vec<bool>,
    /// `src[node * 9 + q]`: `(source node << 4) | source direction`.
    src: Vec<u32>,
    /// Bit q set: direction q of this node is bounced back from the obstacle.
    obstacle_links: Vec<u16>,
    fluid_nodes: usize,
}

fn build(cfg: &ChannelConfig) -> Result<Lattice> {
    let n = cfg.n as f64;
    let nx = (cfg.length * n).round() as usize;
    let ny = (cfg.height * n).round() as usize;
    ensure!(
        nx >= 4 && ny >= 4,
        "the lattice needs at least 4 × 4 nodes, got {nx} × {ny}"
    );
    ensure!(
        ((cfg.length * n) - nx as f64).abs() < 1e-9 && ((cfg.height * n) - ny as f64).abs() < 1e-9,
        "length and height must be whole numbers of cells (n = {})",
        cfg.n
    );
    ensure!(
        (nx as u64) * (ny as u64) < (1 << 27),
        "lattice too large: {nx} × {ny}"
    );
    let [x0, x1, y0, y1] = cfg.obstacle;
    let mut solid = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = ((i as f64 + 0.5) / n, (j as f64 + 0.5) / n);
            solid[j * nx + i] = x > x0 && x < x1 && y > y0 && y < y1;
        }
    }
    let fluid_nodes = solid.iter().filter(|s| !**s).count();
    ensure!(fluid_nodes > 0, "no fluid nodes");
    let free_slip = cfg.layout == Layout::Open && !cfg.periodic_sides;
    let periodic_sides = cfg.layout == Layout::Open && cfg.periodic_sides;
    let mut src = vec![0u32; nx * ny * 9];
    let mut obstacle_links = vec![0u16; nx * ny];
    for j in 0..ny as i64 {
        for i in 0..nx as i64 {
            let node = (j as usize) * nx + i as usize;
            for q in 0..9 {
                let (cx, cy) = (C[q].0 as i64, C[q].1 as i64);
                let (mut sx, mut sy, mut sq) = (i - cx, j - cy, q);
                let mut code = None;
                if sy < 0 || sy >= ny as i64 {
                    if periodic_sides {
                        sy = sy.rem_euclid(ny as i64);
                    } else if free_slip {
                        sy = j;
                        sq = MIRROR_Y[q];
                    } else {
                        code = Some(((node as u32) << 4) | OPP[q] as u32);
                    }
                }
                if code.is_none() {
                    // periodic in x in both layouts (the open one by its fringe)
                    sx = sx.rem_euclid(nx as i64);
                }
                let code = match code {
                    Some(c) => c,
                    None => {
                        let s = (sy as usize) * nx + sx as usize;
                        if solid[s] {
                            obstacle_links[node] |= 1 << q;
                            ((node as u32) << 4) | OPP[q] as u32
                        } else {
                            ((s as u32) << 4) | sq as u32
                        }
                    }
                };
                src[node * 9 + q] = code;
            }
        }
    }
    Ok(Lattice {
        nx,
        ny,
        solid,
        src,
        obstacle_links,
        fluid_nodes,
    })
}

fn feq(rho: f64, ux: f64, uy: f64, out: &mut [f64; 9]) {
    let uu = ux * ux + uy * uy;
    for q in 0..9 {
        let cu = C[q].0 as f64 * ux + C[q].1 as f64 * uy;
        out[q] = W[q] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * uu);
    }
}

/// Per-row sums of one step.
#[derive(Clone, Copy, Default)]
struct RowSums {
    ux: f64,
    fx: f64,
    fy: f64,
    drho: f64,
}

/// Runs a channel case.
pub fn solve(cfg: &ChannelConfig) -> Result<ChannelSolution> {
    ensure!(cfg.re.is_finite() && cfg.re > 0.0, "Re must be > 0");
    ensure!(cfg.n >= 2, "n must be at least 2 cells per L");
    ensure!(
        cfg.u_lat > 0.0 && cfg.u_lat <= 0.2,
        "u_lat must be in (0, 0.2]"
    );
    ensure!(
        cfg.t_end > 0.0 && cfg.sample > 0.0,
        "t_end and sample must be > 0"
    );
    let lat = build(cfg)?;
    let (nx, ny) = (lat.nx, lat.ny);
    let nn = nx * ny;
    let n = cfg.n as f64;
    let u0 = cfg.u_lat;
    let nu = u0 * n / cfg.re;
    let tau = 3.0 * nu + 0.5;
    ensure!(
        tau > 0.505,
        "τ = {tau:.4} is too close to 1/2 for a stable run: raise u_lat or n (ν_lat = {nu:.2e})"
    );
    let lambda = 3.0 / 16.0;
    let wp = 1.0 / tau;
    let wm = 1.0 / (0.5 + lambda / (tau - 0.5));
    let steps_per_t = n / u0; // lattice steps per L/U
    let steps = (cfg.t_end * steps_per_t).round() as u64;
    let sample_every = ((cfg.sample * steps_per_t).round() as u64).max(1);
    let avg_from = (cfg.t_avg * steps_per_t).round() as u64;
    let periodic = cfg.layout == Layout::Periodic;
    // fringe strength per column: the open layout's sin² at 0.05 per lattice step; the
    // periodic layout's the SPH case's `[fringe]`, rate (4 ξ (1 − ξ))² per L/U
    let sigma_max = 0.05;
    let fringe: Vec<f64> = (0..nx)
        .map(|i| {
            let x = (i as f64 + 0.5) / n;
            let x0 = cfg.length - cfg.fringe;
            if cfg.fringe > 0.0 && x > x0 {
                let xi = (x - x0) / cfg.fringe;
                match cfg.layout {
                    Layout::Open => sigma_max * (std::f64::consts::PI * xi).sin().powi(2),
                    Layout::Periodic => {
                        let b = 4.0 * xi * (1.0 - xi);
                        cfg.fringe_rate * b * b / steps_per_t
                    }
                }
            } else {
                0.0
            }
        })
        .collect();
    // the fringe's target x-velocity per row (lattice units): U, or the Poiseuille profile of
    // mean U between the periodic layout's walls
    let target: Vec<f64> = (0..ny)
        .map(|j| match cfg.layout {
            Layout::Open => u0,
            Layout::Periodic => {
                let s = (j as f64 + 0.5) / n / cfg.height;
                6.0 * u0 * s * (1.0 - s)
            }
        })
        .collect();

    // initial state: uniform flow at U (periodic: the ramp's starting value, 0 → start at rest
    // only if ramp > 0), with a small antisymmetric kick behind the obstacle to start shedding
    let u_start = if periodic && cfg.ramp > 0.0 { 0.0 } else { u0 };
    let mut f = vec![0.0f64; nn * 9];
    let mut eq = [0.0; 9];
    let [ox0, ox1, oy0, oy1] = cfg.obstacle;
    for j in 0..ny {
        for i in 0..nx {
            let node = j * nx + i;
            let (x, y) = ((i as f64 + 0.5) / n, (j as f64 + 0.5) / n);
            let (ux, uy) = if lat.solid[node] {
                (0.0, 0.0)
            } else {
                let kick = if x > ox1 && x < ox1 + 2.0 && y > oy0 && y < oy1 {
                    0.1 * u0
                } else {
                    0.0
                };
                (u_start, kick)
            };
            feq(1.0, ux, uy, &mut eq);
            f[node * 9..node * 9 + 9].copy_from_slice(&eq);
        }
    }
    let _ = (ox0, oy1);
    let mut g = f.clone();
    let mut ux = vec![0.0f64; nn];
    let mut uy = vec![0.0f64; nn];
    let mut sums = vec![RowSums::default(); ny];

    let mut ctrl = SpeedController::new(
        1.0,
        cfg.ramp,
        cfg.control_tau,
        12.0 / (cfg.re * cfg.height * cfg.height),
    );
    let mut force_lat = 0.0f64; // body force, lattice units
    let to_lat_force = u0 * u0 / n; // U²/L in lattice units
    let mut max_drho = 0.0f64;

    // line and map geometry
    let rec_i0 = ((ox1 * n).ceil() as usize).min(nx);
    let rec_x: Vec<f64> = (rec_i0..nx).map(|i| (i as f64 + 0.5) / n).collect();
    let ys_tau: Vec<f64> = (0..ny).map(|j| (j as f64 + 0.5) / n).collect();
    let mut rec_acc = vec![0.0; rec_x.len()];
    let mut tau_acc = vec![0.0; ny + 2];
    let mx = (cfg.length * cfg.map_per_l as f64).round().max(1.0) as usize;
    let my = (cfg.height * cfg.map_per_l as f64).round().max(1.0) as usize;
    let mut map_acc = vec![0.0; mx * my];
    let mut n_avg = 0usize;
    let mut forces = Vec::new();
    let mut avg_force = 0.0;
    let mut avg_speed = 0.0;
    let mut n_ctrl = 0usize;

    let q_norm = 0.5 * u0 * u0 * n; // ½ ρ U² L, lattice units

    for step in 1..=steps {
        let fx_b = force_lat;
        let src = &lat.src;
        let links = &lat.obstacle_links;
        let solid = &lat.solid;
        let fringe = &fringe;
        let target = &target;
        let fo = &f;
        g.par_chunks_mut(nx * 9)
            .zip(ux.par_chunks_mut(nx))
            .zip(uy.par_chunks_mut(nx))
            .zip(sums.par_iter_mut())
            .enumerate()
            .for_each(|(j, (((grow, uxr), uyr), s))| {
                let mut acc = RowSums::default();
                let mut fl = [0.0f64; 9];
                let mut e = [0.0f64; 9];
                for i in 0..nx {
                    let node = j * nx + i;
                    if solid[node] {
                        uxr[i] = 0.0;
                        uyr[i] = 0.0;
                        continue;
                    }
                    for q in 0..9 {
                        let code = src[node * 9 + q];
                        fl[q] = fo[((code >> 4) as usize) * 9 + (code & 15) as usize];
                    }
                    let l = links[node];
                    if l != 0 {
                        for q in 1..9 {
                            if l & (1 << q) != 0 {
                                // f[opp] at this node went into the obstacle and came back as q
                                let fb = fl[q];
                                acc.fx -= 2.0 * fb * C[q].0 as f64;
                                acc.fy -= 2.0 * fb * C[q].1 as f64;
                            }
                        }
                    }
                    let mut rho = 0.0;
                    let (mut jx, mut jy) = (0.0, 0.0);
                    for q in 0..9 {
                        rho += fl[q];
                        jx += fl[q] * C[q].0 as f64;
                        jy += fl[q] * C[q].1 as f64;
                    }
                    let vx = (jx + 0.5 * fx_b) / rho;
                    let vy = jy / rho;
                    uxr[i] = vx;
                    uyr[i] = vy;
                    acc.ux += vx;
                    acc.drho = acc.drho.max((rho - 1.0).abs());
                    feq(rho, vx, vy, &mut e);
                    let uf = vx * fx_b;
                    let out = &mut grow[i * 9..i * 9 + 9];
                    // rest population
                    let sp0 = W[0] * (-3.0 * uf);
                    out[0] = fl[0] - wp * (fl[0] - e[0]) + (1.0 - 0.5 * wp) * sp0;
                    for &(a, b) in &[(1usize, 3usize), (2, 4), (5, 7), (6, 8)] {
                        let (fp, fm) = (0.5 * (fl[a] + fl[b]), 0.5 * (fl[a] - fl[b]));
                        let (ep, em) = (0.5 * (e[a] + e[b]), 0.5 * (e[a] - e[b]));
                        let cu = C[a].0 as f64 * vx + C[a].1 as f64 * vy;
                        let cf = C[a].0 as f64 * fx_b;
                        let sp = W[a] * (9.0 * cu * cf - 3.0 * uf);
                        let sm = W[a] * 3.0 * cf;
                        let dp = -wp * (fp - ep) + (1.0 - 0.5 * wp) * sp;
                        let dm = -wm * (fm - em) + (1.0 - 0.5 * wm) * sm;
                        out[a] = fl[a] + dp + dm;
                        out[b] = fl[b] + dp - dm;
                    }
                    let sg = fringe[i];
                    if sg > 0.0 {
                        feq(rho, target[j], 0.0, &mut e);
                        for q in 0..9 {
                            out[q] += sg * (e[q] - out[q]);
                        }
                    }
                }
                *s = acc;
            });
        std::mem::swap(&mut f, &mut g);
        let mut tot = RowSums::default();
        for s in &sums {
            tot.ux += s.ux;
            tot.fx += s.fx;
            tot.fy += s.fy;
            tot.drho = tot.drho.max(s.drho);
        }
        max_drho = max_drho.max(tot.drho);
        ensure!(
            tot.ux.is_finite() && tot.drho < 0.5,
            "the lattice run blew up at step {step} (t = {:.3} L/U): max |ρ - 1| = {:.3}",
            step as f64 / steps_per_t,
            tot.drho
        );
        let mean_u = tot.ux / lat.fluid_nodes as f64 / u0;
        let t = step as f64 / steps_per_t;
        if periodic {
            force_lat = ctrl.update(t, mean_u, 1.0 / steps_per_t) * to_lat_force;
        }
        if step > avg_from {
            avg_force += force_lat / to_lat_force;
            avg_speed += mean_u;
            n_ctrl += 1;
        }
        if step % sample_every == 0 {
            let (fxn, fyn) = (tot.fx / (u0 * u0 * n), tot.fy / (u0 * u0 * n));
            forces.push([t, fxn, fyn, tot.fx / q_norm, tot.fy / q_norm]);
            if step > avg_from {
                n_avg += 1;
                let field = Field {
                    ux: &ux,
                    uy: &uy,
                    nx,
                    ny,
                    n,
                    periodic: true,
                };
                for (k, &x) in rec_x.iter().enumerate() {
                    rec_acc[k] += field.at(x, cfg.line_y).0 / u0;
                }
                let tl = field.tau_line(cfg.line_x, u0, cfg.re);
                for (k, v) in tl.iter().enumerate() {
                    tau_acc[k] += v;
                }
                for b in 0..my {
                    for a in 0..mx {
                        let (x, y) = (
                            (a as f64 + 0.5) / cfg.map_per_l as f64,
                            (b as f64 + 0.5) / cfg.map_per_l as f64,
                        );
                        let (u, v) = field.at(x, y);
                        map_acc[b * mx + a] += (u * u + v * v).sqrt() / u0;
                    }
                }
            }
        }
    }
    let field = Field {
        ux: &ux,
        uy: &uy,
        nx,
        ny,
        n,
        periodic: true,
    };
    let mut speed_final = vec![0.0; mx * my];
    for b in 0..my {
        for a in 0..mx {
            let (x, y) = (
                (a as f64 + 0.5) / cfg.map_per_l as f64,
                (b as f64 + 0.5) / cfg.map_per_l as f64,
            );
            let (u, v) = field.at(x, y);
            speed_final[b * mx + a] = (u * u + v * v).sqrt() / u0;
        }
    }
    let inv = if n_avg > 0 {
        1.0 / n_avg as f64
    } else {
        f64::NAN
    };
    let recovery = rec_x
        .iter()
        .zip(&rec_acc)
        .map(|(x, a)| [*x, a * inv])
        .collect();
    let mut ys = vec![0.0];
    ys.extend_from_slice(&ys_tau);
    ys.push(cfg.height);
    let tau_line = ys
        .iter()
        .zip(&tau_acc)
        .map(|(y, a)| [*y, a * inv])
        .collect();
    let stats = signal::force_stats(&forces, cfg.t_avg);
    Ok(ChannelSolution {
        config: cfg.clone(),
        nx,
        ny,
        tau,
        steps,
        strouhal: stats.strouhal,
        strouhal_second: [stats.strouhal_second, stats.second_power],
        cd_mean: stats.cd_mean,
        cl_rms: stats.cl_rms,
        body_force_mean: if n_ctrl > 0 {
            avg_force / n_ctrl as f64
        } else {
            f64::NAN
        },
        mean_speed: if n_ctrl > 0 {
            avg_speed / n_ctrl as f64
        } else {
            f64::NAN
        },
        max_density_deviation: max_drho,
        forces,
        recovery,
        tau_line,
        map_dims: [mx, my],
        speed_mean: map_acc.iter().map(|a| a * inv).collect(),
        speed_final,
    })
}

/// Velocity fields on the lattice, interpolated bilinearly between node centres.
struct Field<'a> {
    ux: &'a [f64],
    uy: &'a [f64],
    nx: usize,
    ny: usize,
    n: f64,
    periodic: bool,
}

impl Field<'_> {
    fn at(&self, x: f64, y: f64) -> (f64, f64) {
        let fx = x * self.n - 0.5;
        let fy = (y * self.n - 0.5).clamp(0.0, (self.ny - 1) as f64);
        let (i0, tx) = (fx.floor(), fx - fx.floor());
        let j0 = (fy.floor() as usize).min(self.ny - 2);
        let ty = fy - j0 as f64;
        let col = |i: f64| -> usize {
            let i = i as i64;
            if self.periodic {
                i.rem_euclid(self.nx as i64) as usize
            } else {
                i.clamp(0, self.nx as i64 - 1) as usize
            }
        };
        let (ia, ib) = (col(i0), col(i0 + 1.0));
        let g = |v: &[f64]| {
            let a = v[j0 * self.nx + ia] * (1.0 - tx) + v[j0 * self.nx + ib] * tx;
            let b = v[(j0 + 1) * self.nx + ia] * (1.0 - tx) + v[(j0 + 1) * self.nx + ib] * tx;
            a * (1.0 - ty) + b * ty
        };
        (g(self.ux), g(self.uy))
    }

    /// `τ_xy / (ρU²) = (1/Re) (∂u/∂y + ∂v/∂x)` (velocities in `u0`, lengths in L) at the wall
    /// `y = 0`, at every node row and at the wall `y = height`, on the vertical line `x`. Node
    /// rows: central differences in y; the first and last rows and the walls use the quadratic
    /// through the wall (u = 0) and the two nearest nodes; ∂v/∂x by central differences one cell
    /// either side (taken as 0 on the walls).
    fn tau_line(&self, x: f64, u0: f64, re: f64) -> Vec<f64> {
        let ny = self.ny;
        let h = 1.0 / self.n;
        let u: Vec<f64> = (0..ny)
            .map(|j| self.at(x, (j as f64 + 0.5) * h).0 / u0)
            .collect();
        let dvdx: Vec<f64> = (0..ny)
            .map(|j| {
                let y = (j as f64 + 0.5) * h;
                (self.at(x + h, y).1 - self.at(x - h, y).1) / (2.0 * h * u0)
            })
            .collect();
        // p(s) = a s + b s² through (0, 0), (h/2, u0), (3h/2, u1), s from the wall:
        // returns (p'(0), p'(h/2))
        let wall = |v0: f64, v1: f64| {
            let (s0, s1) = (0.5 * h, 1.5 * h);
            let b = (v1 - v0 * s1 / s0) / (s1 * s1 - s0 * s1);
            let a = (v0 - b * s0 * s0) / s0;
            (a, a + 2.0 * b * s0)
        };
        let (bw, b0) = wall(u[0], u[1]);
        let (tw, t0) = wall(u[ny - 1], u[ny - 2]);
        let mut out = vec![bw / re];
        for j in 0..ny {
            let dudy = if j == 0 {
                b0
            } else if j == ny - 1 {
                -t0
            } else {
                (u[j + 1] - u[j - 1]) / (2.0 * h)
            };
            out.push((dudy + dvdx[j]) / re);
        }
        out.push(-tw / re);
        out
    }
}

/// Writes `forces.csv`, `recovery.csv` (x, u_over_U), `tau_xy.csv` (y, tau_over_rhoU2),
/// `summary.json` and the speed maps `velocity_mean.png`, `velocity_final.png` into `dir`.
pub fn write(sol: &ChannelSolution, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    signal::write_forces(&dir.join("forces.csv"), &sol.forces)?;
    write_pairs(&dir.join("recovery.csv"), ["x", "u_over_U"], &sol.recovery)?;
    write_pairs(
        &dir.join("tau_xy.csv"),
        ["y", "tau_over_rhoU2"],
        &sol.tau_line,
    )?;
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, sol)?;
        w.write_all(b"\n")?;
        Ok(())
    })?;
    let c = &sol.config;
    let ext = [0.0, c.length, 0.0, c.height];
    let vmax = sol
        .speed_final
        .iter()
        .chain(&sol.speed_mean)
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    crate::plot::write_speed_map(
        &dir.join("velocity_mean.png"),
        &format!(
            "grid reference (LBM n={}): time-mean |u|/U, Re {}",
            c.n, c.re
        ),
        sol.map_dims,
        &sol.speed_mean,
        ext,
        vmax,
        c.obstacle,
    )?;
    crate::plot::write_speed_map(
        &dir.join("velocity_final.png"),
        &format!(
            "grid reference (LBM n={}): |u|/U at t = {} L/U",
            c.n, c.t_end
        ),
        sol.map_dims,
        &sol.speed_final,
        ext,
        vmax,
        c.obstacle,
    )?;
    Ok(())
}

/// Writes two-column CSV.
pub fn write_pairs(path: &Path, header: [&str; 2], rows: &[[f64; 2]]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(header)?;
        for r in rows {
            c.write_record([fmt(r[0]), fmt(r[1])])?;
        }
        c.flush()?;
        Ok(())
    })
}

/// St, mean Cd and Cl_rms from the `summary.json` of a `wcsph reference channel` output
/// directory (NaN for a missing field); `None` when the file is missing or not JSON.
pub fn read_forces_summary(dir: &Path) -> Option<[f64; 3]> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let g = |k: &str| v.get(k).and_then(|x| x.as_f64()).unwrap_or(f64::NAN);
    Some([g("strouhal"), g("cd_mean"), g("cl_rms")])
}

/// The start of the averaging window (`config.t_avg`, L/U) in the `summary.json` of a
/// `wcsph reference channel` output directory; `None` when the file is missing or has none.
pub fn read_t_avg(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("config")?.get("t_avg")?.as_f64()
}

/// Reads the first two columns of a CSV with a header (as [`write_pairs`] writes it) as numbers.
pub fn read_pairs(path: &Path) -> Result<Vec<[f64; 2]>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        let g = |k: usize| -> Result<f64> {
            Ok(rec
                .get(k)
                .ok_or_else(|| anyhow::anyhow!("{}: short row", path.display()))?
                .trim()
                .parse()?)
        };
        out.push([g(0)?, g(1)?]);
    }
    Ok(out)
}
