//! `wcsph compare`: σ between two line probes ([`crate::analysis::compare`]).

use std::path::PathBuf;
use anyhow::Result;
use crate::engine::probe::{self};
use crate::analysis::compare::*;

/// Arguments of `wcsph compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The probe to judge (line_NAME.csv).
    pub probe: PathBuf,
    /// The reference (same layout).
    pub reference: PathBuf,
    /// Velocity component.
    #[arg(long, value_enum, default_value_t = Component::Vx)]
    pub component: Component,
    /// Velocity scale to normalise by (e.g. the lid speed).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Skip the end points (which sit on the walls).
    #[arg(long)]
    pub interior: bool,
}

/// A velocity component.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// The x component.
    Vx,
    /// The y component.
    Vy,
}

/// `wcsph compare`.
pub fn run(a: &CompareArgs) -> Result<()> {
    let vy = a.component == Component::Vy;
    let p = probe::read(&a.probe)?;
    let r = probe::read(&a.reference)?;
    println!("{:.6}", sigma(&p, &r, vy, a.scale, a.interior));
    Ok(())
}
