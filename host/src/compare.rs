//! σ between two line probes: `sqrt(mean((q - q_ref)²))` (the paper's Eq. 28 applied to
//! differences, SPEC §6), the reference interpolated linearly onto the probe's points.

use std::path::PathBuf;

use anyhow::{bail, Result};

use crate::probe::{self, Sample};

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

/// Linear interpolation of `ys` over increasing `xs` at `x` (clamped to the ends).
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    for k in 1..xs.len() {
        if x <= xs[k] {
            let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return ys[k - 1] + t * (ys[k] - ys[k - 1]);
        }
    }
    ys[ys.len() - 1]
}

/// σ of `probe` against `reference` for one component, normalised by `scale`.
pub fn sigma(probe: &[Sample], reference: &[Sample], vy: bool, scale: f64, interior: bool) -> f64 {
    let pick = |s: &Sample| if vy { s.vy } else { s.vx };
    let rs: Vec<f64> = reference.iter().map(|s| s.s).collect();
    let rq: Vec<f64> = reference.iter().map(pick).collect();
    let lo = usize::from(interior);
    let hi = probe.len().saturating_sub(usize::from(interior));
    let mut sum = 0.0;
    let mut n = 0usize;
    for s in &probe[lo..hi.max(lo)] {
        let d = (pick(s) - interp(&rs, &rq, s.s)) / scale;
        sum += d * d;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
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
