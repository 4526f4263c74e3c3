//! `wcsph envelope`: where each wall model lets a lone particle through (the study: [`crate::studies::envelope`]).

use std::path::PathBuf;
use anyhow::{Context, Result};
use rayon::prelude::*;
use wcsph_core::CollisionForm;
use crate::studies::envelope::*;
use crate::studies::shard::{self, Part, Shard};

/// Options of `wcsph envelope`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/envelope")]
    pub out: PathBuf,
    /// A small grid (seconds) instead of the full one (minutes).
    #[arg(long)]
    pub quick: bool,
    /// Wall spacing s/h.
    #[arg(long, default_value_t = 1.0)]
    pub spacing: f64,
    /// Compute in f64 instead of f32.
    #[arg(long)]
    pub f64: bool,
    /// Threads (0: all cores). The results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// The collision wall's form: the capped impulse (approaching pairs) or the literal
    /// acceleration (every pair).
    #[arg(long, value_enum, default_value_t = EnvelopeForm::Impulse)]
    pub collision_form: EnvelopeForm,
    /// Run only the K-th of N interleaved parts of the grid (e.g. `--shard 2/4`);
    /// `wcsph merge DIR...` combines the parts' directories.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

/// The collision forms the envelope sweeps.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvelopeForm {
    /// The capped impulse on approaching pairs.
    Impulse,
    /// The paper's literal acceleration on every pair.
    Literal,
}

/// Runs the sweep and writes its outputs.
pub fn run(a: &Args) -> Result<()> {
    anyhow::ensure!(
        a.spacing.is_finite() && (0.25..=2.0).contains(&a.spacing),
        "--spacing must be in 0.25..=2 (units of h)"
    );
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create the output directory", a.out.display()))?;
    let meta = Meta {
        quick: a.quick,
        spacing: a.spacing,
        f64: a.f64,
        form: match a.collision_form {
            EnvelopeForm::Literal => CollisionForm::Literal,
            EnvelopeForm::Impulse => CollisionForm::Impulse,
        },
    };
    let g = meta.grid();
    let cases = g.cases();
    let part = a.shard.unwrap_or(Shard::ALL);
    let items: Vec<usize> = (0..cases.len()).filter(|&i| part.owns(i)).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .context("thread pool")?;
    let start = std::time::Instant::now();
    println!(
        "envelope: {} cases (bisection of u dt/h in {:?} to a ratio {BRACKET}), s = {} h, {}",
        items.len(),
        SPEED_RANGE,
        a.spacing,
        if a.f64 { "f64" } else { "f32" }
    );
    let rows: Vec<Row> = pool.install(|| {
        items
            .par_iter()
            .map(|&i| {
                let (p, t, k) = cases[i];
                run_case(p, t, k, a.spacing, a.f64)
            })
            .collect()
    });
    if a.shard.is_some() {
        write_csv(&a.out.join("envelope.csv"), &rows)?;
        let total = cases.len();
        let rows = items.iter().copied().zip(rows).collect();
        shard::write(&a.out, &Part { study: "envelope".into(), shard: part, total, items, meta, rows })?;
        println!("shard {}/{}: envelope.csv of its cases and shard.json in {}", part.k, part.n, a.out.display());
        return Ok(());
    }
    finish(&a.out, &rows, &g)?;
    println!(
        "\n{:.1} s; envelope.csv, envelope_collision.png, envelope_lj.png in {}",
        start.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
