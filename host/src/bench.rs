//! `wcsph bench` (not implemented yet).

use anyhow::{bail, Result};

/// Arguments of `wcsph bench`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `wcsph bench`.
pub fn run(_a: &Args) -> Result<()> {
    bail!("`wcsph bench` is not implemented yet")
}
