//! `wcsph sweep`: a case over a grid of parameter values (the study: [`crate::studies::sweep`]).

use std::fs;
use std::path::PathBuf;
use anyhow::{bail, Context, Result};
use crate::scenes::case;
use crate::plot;
use crate::studies::validate::{self, drive};
use crate::studies::sweep::*;

/// Arguments of `wcsph sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// `KEY=V1,V2,...` (repeatable; the grid is their product).
    #[arg(long = "param", required = true)]
    pub params: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Grid reference resolution for cavity cases.
    #[arg(long, default_value_t = 64)]
    pub grid: usize,
    /// Run combinations whose time step exceeds a stability limit of the initial state
    /// (otherwise they are recorded as refused).
    #[arg(long)]
    pub allow_unstable: bool,
}

/// Runs `wcsph sweep`.
pub fn run(a: &Args) -> Result<()> {
    let text = case::read(&a.case)?;
    let origin = a.case.display().to_string();
    let base = case::parse(&text, &origin)?;
    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
    for p in &a.params {
        let Some((k, vs)) = p.split_once('=') else {
            bail!("--param `{p}`: expected KEY=V1,V2,...")
        };
        let vals: Vec<String> = vs
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if vals.is_empty() {
            bail!("--param `{p}`: no values");
        }
        axes.push((k.trim().to_string(), vals));
    }
    // the wall model first, so that model-specific keys apply to it
    axes.sort_by_key(|(k, _)| k != "wall.model");
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let is_cavity = ["vertical", "horizontal"]
        .iter()
        .all(|n| base.probes.iter().any(|p| p.name == *n))
        && base.params.barriers.container.is_some();
    let total: usize = axes.iter().map(|a| a.1.len()).product();
    let mut rows: Vec<(Vec<String>, f64, u32, String)> = Vec::new();
    let pts = validate::paper_points();
    let mut reference = None;
    for idx in 0..total {
        let mut rem = idx;
        let mut combo = Vec::new();
        for (_, vals) in axes.iter().rev() {
            combo.push(vals[rem % vals.len()].clone());
            rem /= vals.len();
        }
        combo.reverse();
        let pairs: Vec<(&str, &str)> =
            axes.iter().zip(&combo).map(|((k, _), v)| (k.as_str(), v.as_str())).collect();
        let setup = scene_for(&text, &origin, base.params.wall.name(), &pairs);
        eprintln!(
            "sweep: {} ...",
            axes.iter()
                .zip(&combo)
                .map(|((k, _), v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        let (err, pen, status) = match setup {
            Err(e) => (f64::NAN, 0, format!("invalid: {e:#}")),
            Ok(scene) => {
                let r = validate::cavity_run_opts(
                    scene.clone(),
                    &[scene.steps],
                    pts.clone(),
                    pts.clone(),
                    a.allow_unstable,
                )?;
                let o = &r.outcome;
                let err = match (is_cavity, o.samples.first()) {
                    (true, Some((_, (u, v)))) if o.ok() => {
                        let (l, uu) = validate::cavity_scale(&scene);
                        let re = uu * l / scene.params.nu;
                        let t = scene.steps as f64 * scene.params.dt * uu / l;
                        if reference.as_ref().map(|(a, b, _): &(f64, f64, _)| (*a, *b))
                            != Some((re, t))
                        {
                            reference = Some((re, t, validate::grid_reference(re, t, a.grid)?));
                        }
                        let g = &reference.as_ref().map(|r| &r.2);
                        match g {
                            Some(g) => drive::sigma(u, &g.u_on_vertical_centreline(&pts))
                                .max(drive::sigma(v, &g.v_on_horizontal_centreline(&pts))),
                            None => f64::NAN,
                        }
                    }
                    _ => f64::NAN,
                };
                (
                    err,
                    o.max_penetrations,
                    o.failure.clone().unwrap_or_else(|| "stable".into()),
                )
            }
        };
        rows.push((combo, err, pen, status));
        write_csv(a, &axes, &rows)?;
    }
    for (combo, err, pen, status) in &rows {
        println!(
            "{}  error {:.5}  max penetrations {pen}  {status}",
            combo.join(" "),
            err
        );
    }
    if axes.len() == 2 {
        let (cols, rws) = (&axes[1].1, &axes[0].1);
        let values: Vec<Vec<f64>> = (0..rws.len())
            .map(|i| {
                (0..cols.len())
                    .map(|j| rows[i * cols.len() + j].1)
                    .collect()
            })
            .collect();
        plot::heatmap(
            &a.out.join("sweep.png"),
            &format!("{}: error", base.name),
            &axes[1].0,
            &axes[0].0,
            cols,
            rws,
            &values,
        )?;
    }
    println!("\nsweep.csv in {}", a.out.display());
    Ok(())
}

fn write_csv(
    a: &Args,
    axes: &[(String, Vec<String>)],
    rows: &[(Vec<String>, f64, u32, String)],
) -> Result<()> {
    let mut w = csv::Writer::from_path(a.out.join("sweep.csv"))?;
    let mut head: Vec<String> = axes.iter().map(|a| a.0.clone()).collect();
    head.extend(["error".into(), "max_penetrations".into(), "status".into()]);
    w.write_record(&head)?;
    for (combo, err, pen, status) in rows {
        let mut r = combo.clone();
        r.extend([err.to_string(), pen.to_string(), status.clone()]);
        w.write_record(&r)?;
    }
    w.flush()?;
    Ok(())
}
