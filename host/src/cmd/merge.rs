//! `wcsph merge`: the parts of a sharded study (`--shard K/N`) combined into the outputs of one
//! unsharded run (the mechanism: [`crate::studies::shard`]).

use std::path::PathBuf;
use anyhow::{bail, Context, Result};
use crate::studies::{envelope, shard, sweep, validate};

/// Arguments of `wcsph merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shards' output directories (each with its `shard.json`), in any order.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory for the merged tables and figures.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `wcsph merge`.
pub fn run(a: &Args) -> Result<()> {
    let study = shard::study_of(&a.dirs[0])?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    match study.as_str() {
        "sweep" => {
            let (meta, rows): (sweep::Meta, Vec<sweep::Row>) = shard::merge(&a.dirs, "sweep")?;
            sweep::finish(&a.out, &meta, &rows)
        }
        "envelope" => {
            let (meta, rows): (envelope::Meta, Vec<envelope::Row>) = shard::merge(&a.dirs, "envelope")?;
            envelope::finish(&a.out, &rows, &meta.grid())
        }
        "validate" => {
            let (_, rows): (validate::Meta, Vec<validate::Row>) = shard::merge(&a.dirs, "validate")?;
            // the cases' figures, as each shard drew them
            shard::copy_files(&a.dirs, &a.out, &[shard::FILE, "validation.csv"])?;
            validate::finish(&a.out, &rows)
        }
        other => bail!("{}: unknown study `{other}`", a.dirs[0].display()),
    }
}
