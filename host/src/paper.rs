//! `wcsph paper` (not implemented yet).

use anyhow::{bail, Result};

/// Arguments of `wcsph paper`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `wcsph paper`.
pub fn run(_a: &Args) -> Result<()> {
    bail!("`wcsph paper` is not implemented yet")
}
