//! Line probes: values interpolated along a straight line.
//!
//! At each sample point, `q(x) = Σ_j V_j q_j W(x - x_j) / Σ_j V_j W(x - x_j)` (Shepard-normalised
//! kernel interpolation, `V_j = m_j/ρ_j`) over fluid and wall particles, with the scene's kernel
//! and h. Wall particles carry their prescribed velocity, so a probe reaching a moving wall sees
//! the wall speed. A point with no particle in reach gets NaN.

use std::path::Path;

use anyhow::Result;
use wcsph_core::kernel::eval_f64;
use wcsph_core::KernelKind;

use crate::output::{fmt, write_atomic};
use crate::scene::LineProbe;
use crate::sim::Snapshot;

/// One sample of a line probe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Distance from the line's start (m).
    pub s: f64,
    /// Point.
    pub x: f64,
    /// Point.
    pub y: f64,
    /// Interpolated velocity.
    pub vx: f64,
    /// Interpolated velocity.
    pub vy: f64,
    /// Interpolated pressure.
    pub p: f64,
    /// Interpolated density.
    pub rho: f64,
}

/// Samples a probe on a snapshot.
pub fn sample(probe: &LineProbe, snap: &Snapshot, kernel: KernelKind, h: f64) -> Vec<Sample> {
    let n = probe.points.max(2);
    let (dx, dy) = (probe.to[0] - probe.from[0], probe.to[1] - probe.from[1]);
    let len = (dx * dx + dy * dy).sqrt();
    let reach = kernel.support() * h;
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            let (x, y) = (probe.from[0] + t * dx, probe.from[1] + t * dy);
            let mut acc = [0.0f64; 5];
            for j in 0..snap.len() {
                let (rx, ry) = (x - snap.x[j], y - snap.y[j]);
                let r = (rx * rx + ry * ry).sqrt();
                if r >= reach || !(snap.rho[j] > 0.0) {
                    continue;
                }
                let w = eval_f64(kernel, r, h).0 * snap.mass[j] / snap.rho[j];
                acc[0] += w;
                acc[1] += w * snap.vx[j];
                acc[2] += w * snap.vy[j];
                acc[3] += w * snap.p[j];
                acc[4] += w * snap.rho[j];
            }
            let q = |v: f64| if acc[0] > 0.0 { v / acc[0] } else { f64::NAN };
            Sample { s: t * len, x, y, vx: q(acc[1]), vy: q(acc[2]), p: q(acc[3]), rho: q(acc[4]) }
        })
        .collect()
}

/// Header of `line_NAME.csv`.
pub const LINE_HEADER: [&str; 7] = ["s", "x", "y", "vx", "vy", "p", "rho"];

/// Writes samples as `line_NAME.csv`.
pub fn write(path: &Path, samples: &[Sample]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(LINE_HEADER)?;
        for s in samples {
            c.write_record([fmt(s.s), fmt(s.x), fmt(s.y), fmt(s.vx), fmt(s.vy), fmt(s.p), fmt(s.rho)])?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Reads a `line_NAME.csv` back (for comparisons).
pub fn read(path: &Path) -> Result<Vec<Sample>> {
    let mut r = csv::Reader::from_path(path)?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        let g = |k: usize| -> Result<f64> {
            Ok(rec.get(k).ok_or_else(|| anyhow::anyhow!("{}: short row", path.display()))?.trim().parse()?)
        };
        out.push(Sample { s: g(0)?, x: g(1)?, y: g(2)?, vx: g(3)?, vy: g(4)?, p: g(5)?, rho: g(6)? });
    }
    Ok(out)
}
