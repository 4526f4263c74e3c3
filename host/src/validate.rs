//! `wcsph validate` (not implemented yet).

use anyhow::{bail, Result};

/// Arguments of `wcsph validate`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `wcsph validate`.
pub fn run(_a: &Args) -> Result<()> {
    bail!("`wcsph validate` is not implemented yet")
}
