//! `wcsph sweep` (not implemented yet).

use anyhow::{bail, Result};

/// Arguments of `wcsph sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `wcsph sweep`.
pub fn run(_a: &Args) -> Result<()> {
    bail!("`wcsph sweep` is not implemented yet")
}
