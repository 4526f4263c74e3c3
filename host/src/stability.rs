//! `wcsph stability`: hard cases for the wall models (work in progress).

use std::path::PathBuf;

/// Arguments of `wcsph stability`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Shorter runs.
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, default_value = "out/stability")]
    pub out: PathBuf,
}

/// `wcsph stability`.
pub fn run(_a: &Args) -> anyhow::Result<()> {
    anyhow::bail!("not yet")
}
