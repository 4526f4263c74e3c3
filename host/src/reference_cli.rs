//! `wcsph reference ...`.

use anyhow::Result;

/// Reference solutions.
#[derive(clap::Subcommand, Debug)]
pub enum ReferenceCommand {}

/// Runs a reference command.
pub fn run(c: ReferenceCommand) -> Result<()> {
    match c {}
}
