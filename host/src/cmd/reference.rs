//! `wcsph reference ...`: grid reference solutions written in the SPH probes' CSV layout.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::reference::cavity::{self, CavityConfig, End};
use crate::reference::channel;

/// Reference solutions.
#[derive(clap::Subcommand, Debug)]
pub enum ReferenceCommand {
    /// Lid-driven cavity (stream function–vorticity, second order), transient or steady.
    Cavity(CavityArgs),
    /// Channel with a square obstacle (lattice Boltzmann): the SPH cylinder case (periodic,
    /// body force controlled to the mean speed) or Sohankar et al.'s open channel.
    Channel(ChannelArgs),
}

/// Arguments of `wcsph reference channel`.
#[derive(clap::Args, Debug)]
pub struct ChannelArgs {
    /// Reynolds number U L / ν.
    #[arg(long, default_value_t = 150.0)]
    pub re: f64,
    /// Lattice cells per L.
    #[arg(long, default_value_t = 20)]
    pub n: usize,
    /// Lattice speed of U (Mach number u_lat √3; ν_lat = u_lat n / Re must keep τ = 3ν + ½ above 0.505).
    #[arg(long)]
    pub u_lat: Option<f64>,
    /// End time (L/U).
    #[arg(long, default_value_t = 150.0)]
    pub t: f64,
    /// Start of the averaging window (L/U; default half of --t).
    #[arg(long)]
    pub t_avg: Option<f64>,
    /// Sohankar et al.'s layout: uniform inflow, free-slip sides at ±height/2, outflow; with
    /// --height 20 (blockage 5 %), --x-u, --x-d.
    #[arg(long)]
    pub sohankar: bool,
    /// Channel height (L), Sohankar layout.
    #[arg(long, default_value_t = 20.0)]
    pub height: f64,
    /// Inlet to front face (L), Sohankar layout.
    #[arg(long, default_value_t = 10.0)]
    pub x_u: f64,
    /// Sohankar layout with periodic lateral boundaries (period --height) instead of free slip:
    /// the layout of the SPH emulation, cases/square_cylinder_open_8.toml.
    #[arg(long, requires = "sohankar")]
    pub periodic_sides: bool,
    /// Rear face to outlet (L), Sohankar layout.
    #[arg(long, default_value_t = 20.0)]
    pub x_d: f64,
    /// Periodic layout: a fringe over the last F lengths of the channel relaxing the flow to the
    /// Poiseuille profile of mean U (the SPH case's `[fringe]`, e.g.
    /// cases/square_cylinder_fringe_8.toml: 3).
    #[arg(long)]
    pub fringe: Option<f64>,
    /// Its peak rate per L/U (the SPH case's `fringe.rate`).
    #[arg(long, default_value_t = 10.0)]
    pub fringe_rate: f64,
    /// Output directory (forces.csv, recovery.csv, tau_xy.csv, summary.json, PNG maps).
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `wcsph reference cavity`.
#[derive(clap::Args, Debug)]
pub struct CavityArgs {
    /// Reynolds number U L / ν.
    #[arg(long)]
    pub re: f64,
    /// Cells per side.
    #[arg(long, default_value_t = 128)]
    pub n: usize,
    /// End time in units of L/U (the paper cavity: 0.15); without it, run to steady state.
    #[arg(long)]
    pub t: Option<f64>,
    /// Steady-state tolerance on max |∂u/∂t| (with no --t).
    #[arg(long, default_value_t = 1e-4)]
    pub tol: f64,
    /// Output directory (line_vertical.csv, line_horizontal.csv).
    #[arg(long)]
    pub out: PathBuf,
    /// Samples per centreline, ends included.
    #[arg(long, default_value_t = 129)]
    pub points: usize,
    /// Cavity side L (m) to scale coordinates to, e.g. 1e-3 for the paper cavity.
    #[arg(long, default_value_t = 1.0)]
    pub length: f64,
    /// Lid speed U (m/s) to scale velocities to.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
}

/// Runs a reference command.
pub fn run(c: ReferenceCommand) -> Result<()> {
    match c {
        ReferenceCommand::Cavity(a) => {
            let end = match a.t {
                Some(t) => End::Time(t),
                None => End::Steady { tol: a.tol, max_time: 1.0e3 },
            };
            let sol = cavity::solve(&CavityConfig { re: a.re, n: a.n, end })?;
            std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
            cavity::write_centrelines(&sol, &a.out, a.points, a.length, a.speed)?;
            println!(
                "cavity Re = {} on {}² cells: t = {:.6} L/U after {} steps; centrelines in {}",
                sol.re,
                sol.n,
                sol.t,
                sol.steps,
                a.out.display()
            );
            Ok(())
        }
        ReferenceCommand::Channel(a) => {
            let mut cfg = if a.sohankar {
                channel::ChannelConfig::sohankar(a.re, a.n, a.height, a.x_u, a.x_d)
            } else {
                channel::ChannelConfig::paper(a.re, a.n)
            };
            if let Some(u) = a.u_lat {
                cfg.u_lat = u;
            }
            cfg.periodic_sides = a.periodic_sides;
            if let Some(fr) = a.fringe {
                anyhow::ensure!(!a.sohankar, "--fringe is for the periodic layout (the Sohankar layout has its own)");
                anyhow::ensure!(
                    fr.is_finite() && fr > 0.0 && fr < cfg.length - cfg.obstacle[1],
                    "--fringe {fr} must be > 0 and end behind the obstacle (< {} L)",
                    cfg.length - cfg.obstacle[1]
                );
                anyhow::ensure!(
                    a.fringe_rate.is_finite() && a.fringe_rate > 0.0,
                    "--fringe-rate must be > 0, got {}",
                    a.fringe_rate
                );
                cfg.fringe = fr;
                cfg.fringe_rate = a.fringe_rate;
            }
            cfg.t_end = a.t;
            cfg.t_avg = a.t_avg.unwrap_or(0.5 * a.t);
            let t0 = std::time::Instant::now();
            let sol = channel::solve(&cfg)?;
            channel::write(&sol, &a.out)?;
            println!(
                "channel ({:?}) Re = {} on {} × {} nodes (n = {} per L, τ = {:.4}, u_lat = {}): {} steps in {:.1} s\n  \
                 t = {:.1}..{:.1} L/U: St = {:.4}, Cd = {:.4}, Cl_rms = {:.4}; mean speed {:.4} U, body force {:.5} U²/L, \
                 max |ρ-1| {:.4}\n  output in {}",
                cfg.layout,
                cfg.re,
                sol.nx,
                sol.ny,
                cfg.n,
                sol.tau,
                cfg.u_lat,
                sol.steps,
                t0.elapsed().as_secs_f64(),
                cfg.t_avg,
                cfg.t_end,
                sol.strouhal,
                sol.cd_mean,
                sol.cl_rms,
                sol.mean_speed,
                sol.body_force_mean,
                sol.max_density_deviation,
                a.out.display()
            );
            if sol.strouhal_second[1] > 0.0 {
                println!(
                    "  lift spectrum: a second peak at St = {:.4} ({:.0} % of the strongest's power)",
                    sol.strouhal_second[0],
                    100.0 * sol.strouhal_second[1]
                );
            }
            Ok(())
        }
    }
}
