//! `wcsph stability`: hard cases for the wall models (the study: [`crate::studies::stability`]).

use std::path::PathBuf;
use anyhow::Result;
use crate::studies::stability::*;

/// Arguments of `wcsph stability`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Shorter runs (a couple of minutes): cavity-long 4 000 steps, cavity-re1000 to 2 L/U.
    #[arg(long)]
    pub quick: bool,
    /// Output directory (stability.csv).
    #[arg(long, default_value = "out/stability")]
    pub out: PathBuf,
    /// Run only these cases (repeatable): cavity-long, jet, corner, cavity-re1000, dt-0.9,
    /// coincident.
    #[arg(long = "case")]
    pub cases: Vec<String>,
}

/// `wcsph stability`.
pub fn run(a: &Args) -> Result<()> {
    suite(&a.out, a.quick, &a.cases)
}
