//! `wcsph validate`: the validation cases against references, with targets (the study: [`crate::studies::validate`]).

use std::fs;
use std::path::PathBuf;
use anyhow::{bail, Context, Result};
use crate::studies::shard::{self, Part, Shard};
use crate::studies::validate::*;

/// Arguments of `wcsph validate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The CI-sized subset: coarse resolutions, a minute or two in a release build.
    #[arg(long)]
    pub quick: bool,
    /// Run only these cases (repeatable); see `--list`.
    #[arg(long = "case")]
    pub cases: Vec<String>,
    /// Output directory for validation.csv and the figures.
    #[arg(long, default_value = "out/validate")]
    pub out: PathBuf,
    /// List the cases and exit.
    #[arg(long)]
    pub list: bool,
    /// Write the generated case files (cases/*.toml at their README resolution) into this
    /// directory and exit.
    #[arg(long, value_name = "DIR")]
    pub write_cases: Option<PathBuf>,
    /// `validation` (the cases above, default) or `stability` (the hard cases of
    /// `wcsph stability`, with `--quick` and `--out` passed on).
    #[arg(long, value_enum, default_value_t = Suite::Validation)]
    pub suite: Suite,
    /// Run only the K-th of N interleaved parts of the chosen cases (e.g. `--shard 2/4`);
    /// `wcsph merge DIR...` combines the parts' directories and gives the verdict.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

/// The suites of `wcsph validate`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    /// The validation cases against references.
    Validation,
    /// The hard cases of `wcsph stability`.
    Stability,
}

/// Runs `wcsph validate`.
pub fn run(a: &Args) -> Result<()> {
    if a.suite == Suite::Stability {
        return crate::studies::stability::suite(&a.out, a.quick, &a.cases);
    }
    if let Some(dir) = &a.write_cases {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (name, text) in generated_cases() {
            let path = dir.join(name);
            fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
            println!("{}", path.display());
        }
        return Ok(());
    }
    if a.list {
        for (name, quick, _) in CASES {
            println!("{name}{}", if quick { " (quick)" } else { "" });
        }
        for (name, _) in SLOW_CASES {
            println!("{name} (full run only)");
        }
        return Ok(());
    }
    let mut chosen: Vec<(&str, CaseFn)> = Vec::new();
    if a.cases.is_empty() {
        for (name, quick, f) in CASES {
            if quick || !a.quick {
                chosen.push((name, f));
            }
        }
        if !a.quick {
            chosen.extend(SLOW_CASES);
        }
    } else {
        for want in &a.cases {
            let found = CASES
                .iter()
                .map(|(n, _, f)| (*n, *f))
                .chain(SLOW_CASES.iter().copied())
                .find(|(n, _)| n == want);
            match found {
                Some(c) => chosen.push(c),
                None => bail!("unknown validation case `{want}` (see `wcsph validate --list`)"),
            }
        }
    }
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let ctx = Ctx {
        quick: a.quick,
        out: a.out.clone(),
    };
    let part = a.shard.unwrap_or(Shard::ALL);
    let mut rows: Vec<(usize, Row)> = Vec::new();
    for (i, &(name, f)) in chosen.iter().enumerate().filter(|(i, _)| part.owns(*i)) {
        eprintln!("validate: {name} ...");
        let t0 = std::time::Instant::now();
        match f(&ctx) {
            Ok(r) => rows.extend(r.into_iter().map(|r| (i, r))),
            Err(e) => rows.push((
                i,
                Row {
                    case: name.into(),
                    wall: "-".into(),
                    resolution: "-".into(),
                    metric: "case ran".into(),
                    value: f64::NAN,
                    reference: "-".into(),
                    target: Target::Equal(1.0),
                    note: format!("error: {e:#}"),
                },
            )),
        }
        eprintln!(
            "validate: {name} done in {:.1} s",
            t0.elapsed().as_secs_f64()
        );
        let so_far: Vec<Row> = rows.iter().map(|(_, r)| r.clone()).collect();
        write_csv(&a.out.join("validation.csv"), &so_far)?;
    }
    if let Some(part) = a.shard {
        let items = (0..chosen.len()).filter(|&i| part.owns(i)).collect();
        let meta = Meta { quick: a.quick, cases: chosen.iter().map(|(n, _)| n.to_string()).collect() };
        let (met, targets) = score(rows.iter().map(|(_, r)| r));
        shard::write(&a.out, &Part { study: "validate".into(), shard: part, total: chosen.len(), items, meta, rows })?;
        println!(
            "shard {}/{}: {met} of {targets} targets met; validation.csv, figures and shard.json in {} (`wcsph merge` gives the verdict)",
            part.k,
            part.n,
            a.out.display()
        );
        return Ok(());
    }
    let rows: Vec<Row> = rows.into_iter().map(|(_, r)| r).collect();
    finish(&a.out, &rows)
}
