//! `wcsph reference ...`: grid reference solutions written in the SPH probes' CSV layout.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::reference::cavity::{self, CavityConfig, End};

/// Reference solutions.
#[derive(clap::Subcommand, Debug)]
pub enum ReferenceCommand {
    /// Lid-driven cavity (stream function–vorticity, second order), transient or steady.
    Cavity(CavityArgs),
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
    }
}
