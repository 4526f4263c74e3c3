//! `wcsph compare`: σ between two line probes ([`crate::analysis::compare`]).

use std::path::PathBuf;
use anyhow::{bail, Result};
use crate::engine::probe::{self};
use crate::analysis::compare::*;

/// Arguments of `wcsph compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The probe to judge (line_NAME.csv).
    pub probe: PathBuf,
    /// The reference (same layout).
    pub reference: PathBuf,
    /// Velocity component: vx or vy.
    #[arg(long, default_value = "vx")]
    pub component: String,
    /// Velocity scale to normalise by (e.g. the lid speed).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Skip the end points (which sit on the walls).
    #[arg(long)]
    pub interior: bool,
}

/// `wcsph compare`.
pub fn run(a: &CompareArgs) -> Result<()> {
    let vy = match a.component.as_str() {
        "vx" => false,
        "vy" => true,
        other => bail!("unknown component `{other}` (vx or vy)"),
    };
    let p = probe::read(&a.probe)?;
    let r = probe::read(&a.reference)?;
    println!("{:.6}", sigma(&p, &r, vy, a.scale, a.interior));
    Ok(())
}
