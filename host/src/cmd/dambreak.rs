//! `wcsph dambreak`: the dam break and its resolution series (the study: [`crate::studies::dambreak`]).

use std::fs;
use std::path::PathBuf;
use anyhow::{anyhow, Context, Result};
use crate::engine::output::{fmt, write_atomic};
use crate::studies::dambreak::*;

/// Arguments of `wcsph dambreak`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML), e.g. cases/dam_break.toml (not with --n).
    #[arg(required_unless_present = "n")]
    pub case: Option<PathBuf>,
    /// A resolution series instead of a case file: the dam-break case with N particles across
    /// the column (repeatable, e.g. --n 20 --n 40 --n 80), each in OUT/nN.
    #[arg(long, conflicts_with = "case")]
    pub n: Vec<usize>,
    /// Wall models to run (repeatable). Default: collision and lennard-jones.
    #[arg(long, value_parser = crate::cli::wall_names())]
    pub wall: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/dambreak")]
    pub out: PathBuf,
    /// Run to this τ = t sqrt(g/a) instead of the case's step count.
    #[arg(long)]
    pub tau_end: Option<f64>,
    /// Threads for the particle loops (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Set a case key before the case is validated, e.g. `--set wall.sums=generalised`
    /// (repeatable; with `--n`, applied to every resolution's case, which is written with them).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}


/// `wcsph dambreak`.
pub fn run(a: &Args) -> Result<()> {
    let walls = if a.wall.is_empty() {
        vec!["collision".to_string(), "lennard-jones".to_string()]
    } else {
        a.wall.clone()
    };
    if !a.n.is_empty() {
        return series(a, &walls);
    }
    let case = a
        .case
        .as_ref()
        .ok_or_else(|| anyhow!("give a case file or --n"))?;
    let (runs, errs) = run_case(case, &a.sets, &walls, &a.out, a.tau_end, a.threads)?;
    print(&runs, &errs);
    plot_pressure(&a.out.join("dambreak_pressure.png"), &runs)?;
    println!("output in {}", a.out.display());
    let failed: Vec<_> = runs
        .iter()
        .filter_map(|r| r.failure.as_ref().map(|f| format!("{}: {f}", r.wall)))
        .collect();
    anyhow::ensure!(failed.is_empty(), "{}", failed.join("; "));
    Ok(())
}

/// The resolution series of `--n`: each resolution's runs and errors in OUT/nN, and
/// `series.csv` with one row per resolution, wall model and reference.
fn series(a: &Args, walls: &[String]) -> Result<()> {
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut rows = String::from("n,wall,reference,up_to,points,max_rel,max_at,rms_rel,mean_rel,max_penetrations,wall_seconds,status\n");
    let mut finest: Vec<DamRun> = Vec::new();
    let mut failed = Vec::new();
    for &n in &a.n {
        anyhow::ensure!(
            (4..=400).contains(&n),
            "--n {n}: use 4 to 400 particles across the column"
        );
        let dir = a.out.join(format!("n{n}"));
        fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let case = dir.join("dam_break.toml");
        let text = crate::scenes::overrides::apply(&case_toml(n), &a.sets)?;
        fs::write(&case, text).with_context(|| format!("writing {}", case.display()))?;
        let (runs, errs) = run_case(&case, &[], walls, &dir, a.tau_end, a.threads)?;
        println!("--- a/{n}");
        print(&runs, &errs);
        for e in &errs {
            let Some(r) = runs.iter().find(|r| r.wall == e.wall) else {
                anyhow::bail!("a/{n}: no run for the {} errors", e.wall);
            };
            rows += &format!(
                "{n},{},{},{},{},{},{},{},{},{},{},{}\n",
                e.wall,
                e.reference,
                fmt(e.up_to),
                e.points,
                fmt(e.max_rel),
                fmt(e.max_at),
                fmt(e.rms_rel),
                fmt(e.mean_rel),
                r.max_penetrations,
                fmt(r.wall_seconds),
                r.failure
                    .as_deref()
                    .unwrap_or("completed")
                    .replace(',', ";")
            );
        }
        failed.extend(
            runs.iter()
                .filter_map(|r| r.failure.as_ref().map(|f| format!("a/{n} {}: {f}", r.wall))),
        );
        finest = runs;
    }
    write_atomic(&a.out.join("series.csv"), |w| {
        w.write_all(rows.as_bytes())?;
        Ok(())
    })?;
    plot_pressure(&a.out.join("dambreak_pressure.png"), &finest)?;
    println!("output in {}", a.out.display());
    anyhow::ensure!(failed.is_empty(), "{}", failed.join("; "));
    Ok(())
}
