//! `wcsph cylinder`: the square cylinder in a channel (the study: [`crate::studies::cylinder`]).

use std::path::PathBuf;
use anyhow::{ensure, Result};
use crate::engine::run::{Precision, RunOptions};
use crate::studies::cylinder::*;

/// Arguments of `wcsph cylinder`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A cylinder case file (TOML, e.g. cases/square_cylinder_paper.toml): run it, then analyse
    /// the run. Or the output directory of a run of such a case (`wcsph run`, `wcsph resume`):
    /// analyse it only.
    pub input: PathBuf,
    /// Wall model, overriding the case.
    #[arg(long, value_parser = crate::cli::wall_names())]
    pub wall: Option<String>,
    /// Output directory (default out/NAME_WALL).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Steps, overriding the case.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Start of the force-averaging window (L/U; default: the recovery probe's average_from).
    #[arg(long)]
    pub t_avg: Option<f64>,
    /// A `wcsph reference channel` output directory to compare with (recovery.csv, tau_xy.csv,
    /// summary.json).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Compute in f64.
    #[arg(long)]
    pub f64: bool,
    /// Run even if dt exceeds a stability limit.
    #[arg(long)]
    pub allow_unstable: bool,
    /// Write a checkpoint every N steps (`wcsph resume DIR`, then `wcsph cylinder DIR`).
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Set a case key before the case is validated, e.g. `--set wall.collision.r0=0.09375`
    /// (repeatable; not with a run directory).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// `wcsph cylinder`.
pub fn run(a: &Args) -> Result<()> {
    let (scene, out) = if a.input.is_dir() {
        anyhow::ensure!(a.sets.is_empty(), "--set edits a case file; {} is a run directory", a.input.display());
        (scene_of_dir(&a.input)?, a.input.clone())
    } else {
        let text = crate::scenes::case::read(&a.input)?;
        let origin = crate::engine::checkpoint::Origin {
            case_path: a.input.display().to_string(),
            case_text: text,
            wall: a.wall.clone(),
            steps: a.steps,
            f64: a.f64,
            allow_unstable: a.allow_unstable,
            checkpoint_every: a.checkpoint_every,
            refine: 1,
            sets: a.sets.clone(),
            ..Default::default()
        };
        let scene = crate::engine::scene_of(&origin)?;
        check_case(&scene)?;
        let out = a.out.clone().unwrap_or_else(|| {
            PathBuf::from("out").join(format!("{}_{}", scene.name, scene.params.wall.name()))
        });
        let opts = RunOptions {
            out: Some(out.clone()),
            allow_unstable: a.allow_unstable,
            progress: true,
            precision: if a.f64 { Precision::F64 } else { Precision::F32 },
            threads: a.threads,
            checkpoint_every: a.checkpoint_every,
            origin: Some(origin),
            ..Default::default()
        };
        run_keeping_outputs(&scene, &opts)?;
        (scene, out)
    };
    let s = analyse(&scene, &out, a.reference.as_deref(), a.t_avg)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        print_summary(&s, &out);
    }
    ensure!(s.completed(), "{}; outputs up to that step were written to {}", s.status, out.display());
    Ok(())
}
