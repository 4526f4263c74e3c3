//! Line probes: values interpolated along a straight line.
//!
//! At each sample point, `q(x) = Σ_j V_j q_j W(x - x_j) / Σ_j V_j W(x - x_j)` (Shepard-normalised
//! kernel interpolation, `V_j = m_j/ρ_j`) over fluid and wall particles, with the scene's kernel
//! and h. Wall particles carry their prescribed velocity, so a probe reaching a moving wall sees
//! the wall speed. A point with no particle in reach gets NaN. On a periodic axis the nearest
//! image of each particle counts. `τ_xy` is interpolated over fluid particles only. A probe
//! with `average_from` is sampled every `sample_every` steps from that time on and written as
//! the time average (see [`crate::engine::observers::AveragedProbes`]).

use std::path::Path;

use anyhow::Result;
use wcsph_core::kernel::eval_f64;
use wcsph_core::{KernelKind, Params};

use crate::engine::output::{fmt, write_atomic};
use crate::scenes::{Kind, LineProbe};
use crate::engine::sim::Snapshot;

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
    /// Interpolated shear stress `μ ε_xy` (over fluid particles only).
    pub tau_xy: f64,
}

/// The sample points of a probe, ends included.
pub fn points(probe: &LineProbe) -> Vec<(f64, f64)> {
    let n = probe.points.max(2);
    let (dx, dy) = (probe.to[0] - probe.from[0], probe.to[1] - probe.from[1]);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            (probe.from[0] + t * dx, probe.from[1] + t * dy)
        })
        .collect()
}

/// Distance of point `k` from the probe's start.
pub fn distance(probe: &LineProbe, k: usize) -> f64 {
    let n = probe.points.max(2);
    let (dx, dy) = (probe.to[0] - probe.from[0], probe.to[1] - probe.from[1]);
    k as f64 / (n - 1) as f64 * (dx * dx + dy * dy).sqrt()
}

/// Samples a probe on a snapshot of a scene with `params`.
pub fn sample(probe: &LineProbe, snap: &Snapshot, params: &Params) -> Vec<Sample> {
    let it = Interp::new(snap, params);
    points(probe)
        .into_iter()
        .enumerate()
        .map(|(k, (x, y))| {
            let [vx, vy, p, rho, tau_xy] = it.at(x, y);
            Sample { s: distance(probe, k), x, y, vx, vy, p, rho, tau_xy }
        })
        .collect()
}

/// Shepard interpolation on a particle snapshot, binned, with the minimum image on the
/// domain's periodic axes: the one interpolator of the host (probes, averaged probes, maps).
pub struct Interp<'a> {
    snap: &'a Snapshot,
    kernel: KernelKind,
    h: f64,
    reach: f64,
    lo: [f64; 2],
    period: [f64; 2],
    n: [usize; 2],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl<'a> Interp<'a> {
    /// Bins the particles of `snap` (kernel, h and periodic axes from `params`).
    pub fn new(snap: &'a Snapshot, params: &Params) -> Self {
        let b = params.domain.bounds;
        let period: [f64; 2] =
            core::array::from_fn(|a| if params.domain.periodic[a] { b.max[a] - b.min[a] } else { 0.0 });
        Self::with(snap, params.kernel, params.h, period, [b.min[0], b.min[1]])
    }

    /// Bins with an explicit kernel, h, periods (0: not periodic) and origin of the periodic
    /// axes.
    pub fn with(snap: &'a Snapshot, kernel: KernelKind, h: f64, period: [f64; 2], origin: [f64; 2]) -> Self {
        let reach = kernel.support() * h;
        let fin = |v: &[f64]| -> (f64, f64) {
            v.iter().copied().filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
        };
        let ext = [fin(&snap.x), fin(&snap.y)];
        let mut lo = [0.0; 2];
        let mut n = [1usize; 2];
        for a in 0..2 {
            if period[a] > 0.0 {
                lo[a] = origin[a];
                n[a] = ((period[a] / reach).floor() as usize).max(1);
            } else if ext[a].0.is_finite() {
                lo[a] = ext[a].0 - reach;
                n[a] = ((((ext[a].1 + reach) - lo[a]) / reach).ceil() as usize).clamp(1, 1 << 20);
            }
        }
        let it = Interp { snap, kernel, h, reach, lo, period, n, start: Vec::new(), items: Vec::new() };
        let cells = n[0] * n[1];
        let mut count = vec![0u32; cells + 1];
        let keys: Vec<Option<usize>> = (0..snap.len()).map(|i| it.cell_of(snap.x[i], snap.y[i])).collect();
        for c in keys.iter().flatten() {
            count[c + 1] += 1;
        }
        for k in 0..cells {
            count[k + 1] += count[k];
        }
        let start = count.clone();
        let mut fill = count;
        let mut items = vec![0u32; start[cells] as usize];
        for (i, c) in keys.iter().enumerate() {
            if let Some(c) = c {
                items[fill[*c] as usize] = i as u32;
                fill[*c] += 1;
            }
        }
        Interp { start, items, ..it }
    }

    fn wrap(&self, v: f64, a: usize) -> f64 {
        if self.period[a] > 0.0 {
            self.lo[a] + (v - self.lo[a]).rem_euclid(self.period[a])
        } else {
            v
        }
    }

    fn coord(&self, v: f64, a: usize) -> i64 {
        (((self.wrap(v, a) - self.lo[a]) / self.reach).floor() as i64).min(self.n[a] as i64 - 1).max(-1)
    }

    fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let (cx, cy) = (self.coord(x, 0), self.coord(y, 1));
        (cx >= 0 && cy >= 0).then(|| cy as usize * self.n[0] + cx as usize)
    }

    /// The cells to visit on axis `a` around cell `c`: each at most once.
    fn around(&self, c: i64, a: usize) -> Vec<usize> {
        let n = self.n[a] as i64;
        if self.period[a] > 0.0 {
            if n < 3 {
                (0..self.n[a]).collect()
            } else {
                (c - 1..=c + 1).map(|k| k.rem_euclid(n) as usize).collect()
            }
        } else {
            (c - 1..=c + 1).filter(|&k| k >= 0 && k < n).map(|k| k as usize).collect()
        }
    }

    /// `[vx, vy, p, ρ, τ_xy]` at a point: the first four over every particle with ρ > 0, τ over
    /// fluid particles only. NaN where nothing is in reach.
    pub fn at(&self, x: f64, y: f64) -> [f64; 5] {
        let s = self.snap;
        let mut acc = [0.0f64; 7];
        let (px, py) = (self.wrap(x, 0), self.wrap(y, 1));
        let xs = self.around(self.coord(x, 0), 0);
        for j in self.around(self.coord(y, 1), 1) {
            for &i in &xs {
                let c = j * self.n[0] + i;
                for &p in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                    let p = p as usize;
                    let mut rx = px - s.x[p];
                    if self.period[0] > 0.0 {
                        rx -= self.period[0] * (rx / self.period[0]).round();
                    }
                    let mut ry = py - s.y[p];
                    if self.period[1] > 0.0 {
                        ry -= self.period[1] * (ry / self.period[1]).round();
                    }
                    let r = (rx * rx + ry * ry).sqrt();
                    if r >= self.reach || !(s.rho[p] > 0.0) {
                        continue;
                    }
                    let w = eval_f64(self.kernel, r, self.h).0 * s.mass[p] / s.rho[p];
                    acc[0] += w;
                    acc[1] += w * s.vx[p];
                    acc[2] += w * s.vy[p];
                    acc[3] += w * s.p[p];
                    acc[4] += w * s.rho[p];
                    if s.kind[p] == Kind::Fluid {
                        acc[5] += w;
                        acc[6] += w * s.tau_xy[p];
                    }
                }
            }
        }
        let q = |v: f64, d: f64| if d > 0.0 { v / d } else { f64::NAN };
        [q(acc[1], acc[0]), q(acc[2], acc[0]), q(acc[3], acc[0]), q(acc[4], acc[0]), q(acc[6], acc[5])]
    }
}

/// Header of `line_NAME.csv`.
pub const LINE_HEADER: [&str; 8] = ["s", "x", "y", "vx", "vy", "p", "rho", "tau_xy"];

/// Writes samples as `line_NAME.csv`.
pub fn write(path: &Path, samples: &[Sample]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(LINE_HEADER)?;
        for s in samples {
            c.write_record([fmt(s.s), fmt(s.x), fmt(s.y), fmt(s.vx), fmt(s.vy), fmt(s.p), fmt(s.rho), fmt(s.tau_xy)])?;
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
        // files of the grid reference have no tau_xy column
        let tau_xy = if rec.len() > 7 { g(7)? } else { f64::NAN };
        out.push(Sample { s: g(0)?, x: g(1)?, y: g(2)?, vx: g(3)?, vy: g(4)?, p: g(5)?, rho: g(6)?, tau_xy });
    }
    Ok(out)
}
