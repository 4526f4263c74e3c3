//! `wcsph paper`: the paper's tables and figures (the study: [`crate::studies::paper`]).

use std::fs;
use std::path::PathBuf;
use anyhow::{Context, Result};
use crate::analysis::signal::{fit_log, sigma_against};
use crate::reference::channel;
use crate::scenes::Kind;
use crate::plot;
use crate::studies::validate::{self, PaperResult, PAPER_TABLE1};
use crate::studies::paper::*;

/// Arguments of `wcsph paper`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Grid reference resolution (cells per side).
    #[arg(long, default_value_t = 128)]
    pub grid: usize,
    /// Output directory of a `wcsph cylinder` run to tabulate (repeatable).
    #[arg(long)]
    pub cylinder: Vec<PathBuf>,
    /// `wcsph reference channel` output directory the cylinder runs are compared with.
    #[arg(long, requires = "cylinder")]
    pub channel_reference: Option<PathBuf>,
    /// Only the cylinder tables (no cavity runs).
    #[arg(long, requires = "cylinder")]
    pub skip_cavity: bool,
}

/// Runs `wcsph paper`.
pub fn run(a: &Args) -> Result<()> {
    fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    if !a.skip_cavity {
        cavity(a)?;
    }
    if !a.cylinder.is_empty() {
        cylinder_tables(a)?;
    }
    Ok(())
}

fn cylinder_tables(a: &Args) -> Result<()> {
    let reference = match &a.channel_reference {
        Some(d) => Some(channel::read_pairs(&d.join("recovery.csv"))?),
        None => None,
    };
    let ref_forces = a
        .channel_reference
        .as_deref()
        .and_then(channel::read_forces_summary);
    let mut rows = Vec::new();
    for dir in &a.cylinder {
        let path = dir.join("cylinder.json");
        let text = fs::read_to_string(&path)
            .with_context(|| format!("reading {} (a `wcsph cylinder` output?)", path.display()))?;
        let v: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        let f = |k: &str| {
            v.get("forces")
                .and_then(|x| x.get(k))
                .and_then(|x| x.as_f64())
                .unwrap_or(f64::NAN)
        };
        let wall = v
            .get("wall_model")
            .and_then(|x| x.as_str())
            .unwrap_or("?")
            .split_whitespace()
            .next()
            .unwrap_or("?")
            .to_string();
        let status = v
            .get("status")
            .and_then(|x| x.as_str())
            .unwrap_or("?")
            .to_string();
        let rec = channel::read_pairs(&dir.join("recovery.csv"))?; // (x, u/U), first two columns
        let xs: Vec<f64> = rec.iter().map(|r| r[0]).collect();
        let ys: Vec<f64> = rec.iter().map(|r| r[1]).collect();
        let sigma = reference
            .as_ref()
            .map_or(f64::NAN, |r| sigma_against(&xs, &ys, r, 13.0));
        rows.push(CylinderRow {
            wall,
            forces: [f("strouhal"), f("cd_mean"), f("cl_rms_filtered")],
            fit: fit_log(&xs, &ys),
            sigma,
            status,
        });
    }
    let e = |v: f64| {
        if v.is_finite() {
            format!("{v:.4e}")
        } else {
            "-".into()
        }
    };
    println!("\nTable 2 (recovery along y/L = 2.5, log fit v/U = a + b ln(x/L - c); paper: v/v_tau)\n");
    println!(
        "{:<14} {:>9} {:>9} {:>9} {:>10} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "wall", "a", "b", "c", "adj. R2", "paper", "MSE", "paper", "residual", "paper"
    );
    let mut t2 = csv::Writer::from_path(a.out.join("table2.csv"))?;
    t2.write_record([
        "wall", "a", "b", "c", "adj_r2", "paper_adj_r2", "mse", "paper_mse", "residual",
        "paper_residual", "points", "status",
    ])?;
    let mut t3 = csv::Writer::from_path(a.out.join("table3.csv"))?;
    t3.write_record([
        "wall", "sigma_x13", "paper_sigma", "st", "ref_st", "cd", "ref_cd", "cl_rms",
        "ref_cl_rms", "status",
    ])?;
    for r in &rows {
        let p = PAPER_TABLES_2_3.iter().find(|p| p.0 == r.wall);
        let pv = |k: usize| {
            p.map_or(f64::NAN, |p| match k {
                1 => p.1,
                2 => p.2,
                3 => p.3,
                _ => p.4,
            })
        };
        let (fa, fb, fc, r2, mse, sse, n) = r.fit.map_or(
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN, 0),
            |f| (f.a, f.b, f.c, f.r2_adj, f.mse, f.sse, f.n),
        );
        println!(
            "{:<14} {:>9.4} {:>9.4} {:>9.4} {:>10.5} {:>11.5} {:>11} {:>11} {:>11} {:>11}",
            r.wall,
            fa,
            fb,
            fc,
            r2,
            pv(1),
            e(mse),
            e(pv(2)),
            e(sse),
            e(pv(3))
        );
        t2.write_record([
            r.wall.clone(),
            fa.to_string(),
            fb.to_string(),
            fc.to_string(),
            r2.to_string(),
            pv(1).to_string(),
            mse.to_string(),
            pv(2).to_string(),
            sse.to_string(),
            pv(3).to_string(),
            n.to_string(),
            r.status.clone(),
        ])?;
    }
    println!("\nTable 3 (sigma of the recovery for x/L > 13 against the grid reference) and forces\n");
    println!(
        "{:<14} {:>11} {:>11} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}  status",
        "wall", "sigma", "paper", "St", "grid", "Cd", "grid", "Cl_rms", "grid"
    );
    let rf = ref_forces.unwrap_or([f64::NAN; 3]);
    for r in &rows {
        let p = PAPER_TABLES_2_3.iter().find(|p| p.0 == r.wall);
        let ps = p.map_or(f64::NAN, |p| p.4);
        println!(
            "{:<14} {:>11} {:>11} {:>8.4} {:>8.4} {:>8.3} {:>8.3} {:>8.3} {:>8.3}  {}",
            r.wall,
            e(r.sigma),
            e(ps),
            r.forces[0],
            rf[0],
            r.forces[1],
            rf[1],
            r.forces[2],
            rf[2],
            r.status
        );
        t3.write_record([
            r.wall.clone(),
            r.sigma.to_string(),
            ps.to_string(),
            r.forces[0].to_string(),
            rf[0].to_string(),
            r.forces[1].to_string(),
            rf[1].to_string(),
            r.forces[2].to_string(),
            rf[2].to_string(),
            r.status.clone(),
        ])?;
    }
    t2.flush()?;
    t3.flush()?;
    if a.channel_reference.is_none() {
        println!("(no --channel-reference: sigma and the grid columns are empty)");
    }
    println!("\ntable2.csv and table3.csv in {}", a.out.display());
    Ok(())
}

/// The cavity part: Table 1 and Figs. 4-8.
fn cavity(a: &Args) -> Result<()> {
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
