//! `wcsph sweep`: a case over a grid of parameter values (the study: [`crate::studies::sweep`]).

use std::fs;
use std::path::PathBuf;
use anyhow::{Context, Result};
use crate::scenes::case;
use crate::studies::shard::Shard;
use crate::studies::sweep::{self, Meta, Row};

/// Arguments of `wcsph sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// `KEY=V1,V2,...` (repeatable; the grid is their product).
    #[arg(long = "param", required = true)]
    pub params: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Grid reference resolution for cavity cases.
    #[arg(long, default_value_t = 64)]
    pub grid: usize,
    /// Run combinations whose time step exceeds a stability limit of the initial state
    /// (otherwise they are recorded as refused).
    #[arg(long)]
    pub allow_unstable: bool,
    /// Run only the K-th of N interleaved parts of the grid (e.g. `--shard 2/4`, one per
    /// array job); `wcsph merge DIR...` combines the parts' directories.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

/// Runs `wcsph sweep`.
pub fn run(a: &Args) -> Result<()> {
    let text = case::read(&a.case)?;
    let origin = a.case.display().to_string();
    let base = case::parse(&text, &origin)?;
    let meta = Meta::new(&base.name, &a.params)?;
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let part = a.shard.unwrap_or(Shard::ALL);
    let opts = sweep::Options { part, grid: a.grid, allow_unstable: a.allow_unstable };
    let rows = sweep::run((&text, &origin, &base), &meta, opts, |rows| {
        let so_far: Vec<Row> = rows.iter().map(|(_, r)| r.clone()).collect();
        sweep::write_csv(&a.out, &meta, &so_far)
    })?;
    if a.shard.is_some() {
        return sweep::write_part(&a.out, &meta, part, rows);
    }
    let rows: Vec<Row> = rows.into_iter().map(|(_, r)| r).collect();
    sweep::finish(&a.out, &meta, &rows)
}
