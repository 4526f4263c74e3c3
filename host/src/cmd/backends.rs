//! `wcsph backends`: the scalar backends compared (the study: [`crate::studies::backends`]).

use anyhow::{Context, Result};
use wcsph_core::real::{Approx32, Fix};
use crate::analysis::compare::sigma;
use crate::engine::probe::{self};
use crate::reference::cavity::{self, CavityConfig, End};
use crate::scenes::natural_units;
use crate::studies::backends::*;

/// Arguments of `wcsph backends`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A cavity case (its probes `vertical` and `horizontal` are compared).
    pub case: std::path::PathBuf,
    /// Steps (default: the case's).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Only this backend (e.g. to count instructions with callgrind).
    #[arg(long, value_enum)]
    pub only: Option<Backend>,
    /// Grid reference resolution.
    #[arg(long, default_value_t = 128)]
    pub reference_n: usize,
    /// Skip the grid reference.
    #[arg(long)]
    pub no_reference: bool,
    /// Set a case key before the case is validated (repeatable), as for `wcsph run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// The scalar backends `wcsph backends` compares.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// f64 with libm.
    F64,
    /// f32 with libm.
    F32,
    /// f32 with micromath's approximations.
    Micromath,
    /// I32F32 fixed point.
    Fixed,
}

/// `wcsph backends`.
pub fn run(a: &Args) -> Result<()> {
    let mut scene = crate::scenes::overrides::load(&a.case, &a.sets)?;
    if let Some(s) = a.steps {
        scene.steps = s;
    }
    let units = natural_units(&scene);
    let want = |b: Backend| a.only.is_none_or(|o| o == b);
    let mut outs = Vec::new();
    if want(Backend::F64) {
        outs.push(run_backend::<f64>("f64", &scene, units)?);
    }
    if want(Backend::F32) {
        outs.push(run_backend::<f32>("f32", &scene, units)?);
    }
    if want(Backend::Micromath) {
        outs.push(run_backend::<Approx32>("micromath", &scene, units)?);
    }
    if want(Backend::Fixed) {
        outs.push(run_backend::<Fix>("fixed", &scene, units)?);
    }
    let u = scene.u_ref;
    let cavity_side = scene.params.barriers.container.map(|c| c.max[0] - c.min[0]).unwrap_or(1.0);
    let reference = if a.no_reference {
        None
    } else {
        let re = u * cavity_side / scene.params.nu;
        let t = scene.steps as f64 * scene.params.dt * u / cavity_side;
        let sol = cavity::solve(&CavityConfig { re, n: a.reference_n, end: End::Time(t) })
            .context("grid reference")?;
        let dir = std::env::temp_dir().join(format!("wcsph-backends-ref-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        cavity::write_centrelines(&sol, &dir, 129, cavity_side, u)?;
        let v = probe::read(&dir.join("line_vertical.csv"))?;
        let h = probe::read(&dir.join("line_horizontal.csv"))?;
        let _ = std::fs::remove_dir_all(&dir);
        Some((v, h))
    };
    let base = outs.iter().find(|o| o.name == "f64").and_then(|o| o.lines.clone());
    println!(
        "{:<10} {:>6} {:>9} {:>12} {:>12} {:>12} {:>12} {:>10}  note",
        "backend", "steps", "seconds", "σu vs f64", "σv vs f64", "σu vs grid", "σv vs grid", "bytes"
    );
    for o in &outs {
        let f = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.3e}"));
        let (mut su64, mut sv64, mut sug, mut svg) = (None, None, None, None);
        if let Some((v, h)) = &o.lines {
            if let Some((bv, bh)) = &base {
                su64 = Some(sigma(v, bv, false, u, true));
                sv64 = Some(sigma(h, bh, true, u, true));
            }
            if let Some((rv, rh)) = &reference {
                sug = Some(sigma(v, rv, false, u, true));
                svg = Some(sigma(h, rh, true, u, true));
            }
        }
        println!(
            "{:<10} {:>6} {:>9.2} {:>12} {:>12} {:>12} {:>12} {:>10}  {}",
            o.name,
            o.steps,
            o.seconds,
            f(su64),
            f(sv64),
            f(sug),
            f(svg),
            o.world_bytes,
            o.failure.as_deref().unwrap_or("")
        );
    }
    Ok(())
}
