//! `wcsph paper`: the paper's cavity comparison (Wang & Wang 2018, §5.1, Table 1, Figs. 4-8).
//!
//! Runs the shear cavity (Re = 1, 40 × 40, t = 0.15 s) with both wall models, in the paper's
//! literal set-up (`cases/cavity_paper.toml`: one wall layer at dx) and with three wall layers
//! (`cases/cavity_paper_3layer.toml`), plus the Liu & Liu variant (`cases/cavity_liu.toml`),
//! and the no-wall-model run of Fig. 4. σ(v_y) on the horizontal centreline and σ(v_x) on the
//! vertical (39 interior probe points, velocities over U) are against our grid reference at
//! the same Re and time (128², [`crate::reference::cavity`]). Prints our Table 1 beside the
//! paper's and writes `table1.csv` and PNGs to `--out` (default `out/paper`): particle maps
//! (Figs. 4-5, `fig4_*.png`, `fig5_*.png`), velocity vectors (Fig. 6, `fig6_*.png`) and the
//! centrelines against the grid reference (Figs. 7-8, `paper_all_fig7_*.png`, `..._fig8_*.png`).
//! A run that blows up is reported with the step it stopped at; its figures show the last state.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::scene::Kind;
use crate::validate::{self, plot, PaperResult, PAPER_TABLE1};

/// Arguments of `wcsph paper`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Grid reference resolution (cells per side).
    #[arg(long, default_value_t = 128)]
    pub grid: usize,
}

/// Runs `wcsph paper`.
pub fn run(a: &Args) -> Result<()> {
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let reference = validate::grid_reference(1.0, 0.15, a.grid)?;
    let mut results: Vec<PaperResult> = Vec::new();
    for which in ["literal", "3layer", "liu"] {
        for (label, scene) in validate::paper_scenes(which)? {
            eprintln!("paper: {label} ...");
            results.push(validate::paper_variant(&label, scene, &reference)?);
        }
    }
    // Fig. 4: no reaction force (walls still in the sums), paper set-up
    let mut none = validate::paper_scenes("literal")?.remove(0).1;
    none.set_wall("none").map_err(anyhow::Error::msg)?;
    eprintln!("paper: no wall model ...");
    let fig4 = validate::paper_variant("paper set-up, no wall model", none, &reference)?;

    println!("Table 1 (40 x 40 cavity, Re = 1, t = 0.15 s; sigma against a grid solution, velocities / U)\n");
    println!(
        "{:<44} {:>12} {:>12} {:>12} {:>12}  status",
        "run", "sigma(v_y)", "paper", "sigma(v_x)", "paper"
    );
    let mut csv = csv::Writer::from_path(a.out.join("table1.csv"))?;
    csv.write_record([
        "run",
        "wall",
        "sigma_vy",
        "paper_sigma_vy",
        "sigma_vx",
        "paper_sigma_vx",
        "steps",
        "max_penetrations",
        "status",
    ])?;
    for r in results.iter().chain(std::iter::once(&fig4)) {
        let p = PAPER_TABLE1.iter().find(|p| p.0 == r.wall);
        let o = &r.run.outcome;
        let status = match &o.failure {
            None => format!("completed, max penetrations {}", o.max_penetrations),
            Some(f) => f.clone(),
        };
        let fmt = |v: f64| {
            if v.is_finite() {
                format!("{v:.6}")
            } else {
                "-".into()
            }
        };
        println!(
            "{:<44} {:>12} {:>12} {:>12} {:>12}  {status}",
            r.label,
            fmt(r.sigma.0),
            p.map_or("-".into(), |p| fmt(p.1)),
            fmt(r.sigma.1),
            p.map_or("-".into(), |p| fmt(p.2))
        );
        csv.write_record([
            r.label.clone(),
            r.wall.clone(),
            fmt(r.sigma.0),
            p.map_or("-".into(), |p| fmt(p.1)),
            fmt(r.sigma.1),
            p.map_or("-".into(), |p| fmt(p.2)),
            o.steps.to_string(),
            o.max_penetrations.to_string(),
            status,
        ])?;
    }
    csv.flush()?;

    // particle maps (Figs. 4-5) and velocity vectors (Fig. 6)
    let slug = |s: &str| {
        s.replace(['(', ')', ',', '&'], "")
            .replace(' ', "_")
            .to_lowercase()
    };
    for (fig, r) in std::iter::once(("fig4", &fig4)).chain(results.iter().map(|r| ("fig5", r))) {
        let s = &r.run.outcome.last;
        if s.is_empty() {
            continue;
        }
        let (l, u) = validate::cavity_scale(&r.run.scene);
        let dots: Vec<plot::Dot> = (0..s.len())
            .map(|i| {
                let color = if s.kind[i] == Kind::Wall {
                    plotters::style::RGBColor(0, 0, 0)
                } else {
                    plot::diverging(0.5 + 0.5 * s.vx[i] / u)
                };
                plot::Dot {
                    x: s.x[i] / l,
                    y: s.y[i] / l,
                    color,
                }
            })
            .collect();
        let title = format!("{} at step {}", r.label, r.run.outcome.steps);
        plot::particle_map(
            &a.out.join(format!("{fig}_{}.png", slug(&r.label))),
            &title,
            &dots,
            [-0.1, -0.1],
            [1.1, 1.1],
            Some(([0.0, 0.0], [1.0, 1.0])),
        )?;
        let vecs: Vec<(f64, f64, f64, f64)> = (0..s.len())
            .filter(|&i| s.kind[i] == Kind::Fluid)
            .map(|i| (s.x[i] / l, s.y[i] / l, s.vx[i] / u, s.vy[i] / u))
            .collect();
        if fig == "fig5" {
            plot::quiver(
                &a.out.join(format!("fig6_{}.png", slug(&r.label))),
                &title,
                &vecs,
                [-0.05, -0.05],
                [1.05, 1.05],
                0.06,
            )?;
        }
    }
    validate::paper_centreline_figures(&a.out, &results, &reference, "paper_all")?;
    println!("\nfigures and table1.csv in {}", a.out.display());
    Ok(())
}
