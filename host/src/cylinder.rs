//! `wcsph cylinder`: the paper's flow past a square cylinder (SPEC §5.2, paper §5.2).
//!
//! # Set-up
//!
//! The case file (`cases/square_cylinder_paper.toml`, `cases/square_cylinder_fine.toml`) holds
//! a channel periodic in x with wall particles top and bottom and one filled `[[wall_box]]`
//! with `measure = true`: the cylinder. This driver reads the geometry back from the scene:
//!
//! * the cylinder: the bounding box of the measured wall particles, grown by half their spacing
//!   (`sqrt(m/ρ0)`) on each side — the case files place the particles at the centres of the
//!   `dx × dx` cells that tile `[7.5, 8.5] × [2, 3]`, as the fluid particles tile the fluid, so
//!   that the solid faces lie half-way between the last fluid and the first wall particle,
//!   where a dummy-particle wall acts. Its height is `L`;
//! * the channel height `H`: the container's y extent; the period: the domain's x extent;
//! * `U`: `[output] u_ref` (or `--u`); `ν`, `ρ0`, `dt` from the scene.
//!
//! # Flow-rate control
//!
//! The flow is driven by a uniform body force `F(t)` along x, set before every step by a PI
//! controller on the mass-weighted mean fluid velocity `ū` ([`SpeedController`]):
//! `F = F0 + K_p e + K_i ∫ e dt`, `e = U_t(t) − ū`, `K_p = 2/τ_c`, `K_i = 1/τ_c²` (a critically
//! damped double pole at `−1/τ_c` for the plant `dū/dt = F`), `τ_c = 1 L/U` by default,
//! `F0 = 12 ν U / H²` (plane Poiseuille), and the target `U_t` ramped linearly from 0 to `U`
//! over `ramp` (default 5 L/U) so that the start from rest sends no pressure pulse through the
//! weakly compressible fluid. The grid reference ([`crate::reference::channel`]) uses the
//! same controller.
//!
//! # Outputs (in `--out DIR`)
//!
//! * `forces.csv`: `t, Fx, Fy, Cd, Cl` every step, `F` the force of the fluid on the cylinder
//!   (pressure, viscous and wall-model terms, N per unit depth, from the core's
//!   `StepReport::body_force`), `Cd = Fx / (½ ρ0 U² L)`, `Cl = Fy / (½ ρ0 U² L)`;
//! * `recovery.csv`: time-mean `u/U` along `y = 2.5 L` behind the cylinder (Shepard kernel
//!   interpolation over fluid and wall particles, minimum image in x), with the grid
//!   reference's value where `--reference` is given; `tau_xy.csv`: time-mean `τ_xy/(ρ0 U²)`
//!   along `x = 12 L` (fluid particles only; `τ_xy = μ ε_xy` from the stress viscosity);
//! * `velocity_mean.png`, `velocity_final.png`: speed maps `|v|/U` (paper Figs. 10-11);
//! * `summary.json`: St, mean Cd, Cl_rms, the log fit of the recovery (paper Eqs. 29-30,
//!   Table 2), σ of the recovery for `x/L > 13` against the reference (Table 3), σ of τ_xy,
//!   penetrations, density range, the collision model's summed factor, and the run status.
//!
//! # Analysis
//!
//! * Strouhal number ([`strouhal`]): the lift after `t_avg` (default: the second half of the
//!   run) is block-averaged to about 100 samples per `L/U`, its mean removed, Hann-windowed,
//!   and the frequency of the largest periodogram value is searched on a grid of `1/(20 T)`
//!   (T the window) between `2/T` and `0.6 U/L` (above it the SPH lift is acoustic noise, which
//!   at dx = L/8 otherwise wins), then refined by golden section. For a clean
//!   sinusoid of a few periods the error is far below the grid spacing (tested).
//! * `Cl_rms = sqrt(mean(Cl²))` over the window, from the raw per-step signal and from the
//!   block means (the SPH force carries acoustic noise at the step scale that inflates the raw
//!   value); `Cd` is the window mean.
//! * The log fit ([`fit_log`]): `v/U = a + b ln(x/L − c)` by least squares, `c < min x`; for
//!   each `c` the best `a, b` are linear least squares on `ln(x − c)`; `c` is found by a scan of
//!   `ln(min x − c)` over 600 points from `1e-6` to `10` times the span, refined by golden
//!   section. Reported: `SSE`, `MSE = SSE/(n − 3)`, `R²`, adjusted `R² = 1 − (1 − R²)(n − 1)/(n − 3)`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, ensure, Context, Result};
use plotters::prelude::*;
use serde::Serialize;
use wcsph_core::kernel::eval_f64;
use wcsph_core::{KernelKind, WallModel};

use crate::output::{fmt, write_atomic};
use crate::reference::channel;
use crate::run::{check_dt, Precision};
use crate::scene::{Kind, Scene};
use crate::sim::{self, Engine, Snapshot};
use crate::validate::plot::sequential;

// ---------------------------------------------------------------------------------------------
// Controller

/// PI controller of the mean speed through a uniform body force (see the module docs).
#[derive(Clone, Debug)]
pub struct SpeedController {
    /// Target speed.
    pub target: f64,
    /// Ramp time of the target (0: no ramp).
    pub ramp: f64,
    kp: f64,
    ki: f64,
    f0: f64,
    integral: f64,
}

impl SpeedController {
    /// Target `u`, ramp time, time constant `tau_c`, feed-forward force `f0`.
    pub fn new(target: f64, ramp: f64, tau_c: f64, f0: f64) -> Self {
        SpeedController {
            target,
            ramp,
            kp: 2.0 / tau_c,
            ki: 1.0 / (tau_c * tau_c),
            f0,
            integral: 0.0,
        }
    }
    /// The target at time `t`.
    pub fn target_at(&self, t: f64) -> f64 {
        if self.ramp > 0.0 {
            self.target * (t / self.ramp).clamp(0.0, 1.0)
        } else {
            self.target
        }
    }
    /// The force for the next step, after a step of `dt` ending at `t` with mean speed `mean`.
    pub fn update(&mut self, t: f64, mean: f64, dt: f64) -> f64 {
        let e = self.target_at(t) - mean;
        self.integral += e * dt;
        self.f0 + self.kp * e + self.ki * self.integral
    }
}

// ---------------------------------------------------------------------------------------------
// Signal analysis

/// Force statistics over a window.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ForceStats {
    /// Strouhal number `f L / U` (NaN when the window holds under two periods of any peak).
    pub strouhal: f64,
    /// Mean drag coefficient.
    pub cd_mean: f64,
    /// `sqrt(mean(Cl²))` of the samples.
    pub cl_rms: f64,
    /// The same of the block means (about 100 per L/U).
    pub cl_rms_filtered: f64,
    /// Mean lift coefficient.
    pub cl_mean: f64,
    /// Window start (L/U).
    pub t_from: f64,
    /// Window end (L/U).
    pub t_to: f64,
    /// Periods of the shedding in the window.
    pub periods: f64,
}

/// Stats of rows `(t, Fx, Fy, Cd, Cl)` (t in L/U) from `t_from` on.
pub fn force_stats(rows: &[[f64; 5]], t_from: f64) -> ForceStats {
    let w: Vec<&[f64; 5]> = rows.iter().filter(|r| r[0] >= t_from).collect();
    let nan = f64::NAN;
    if w.len() < 4 {
        return ForceStats {
            strouhal: nan,
            cd_mean: nan,
            cl_rms: nan,
            cl_rms_filtered: nan,
            cl_mean: nan,
            t_from,
            t_to: nan,
            periods: nan,
        };
    }
    let n = w.len() as f64;
    let t: Vec<f64> = w.iter().map(|r| r[0]).collect();
    let cl: Vec<f64> = w.iter().map(|r| r[4]).collect();
    let cd_mean = w.iter().map(|r| r[3]).sum::<f64>() / n;
    let cl_mean = cl.iter().sum::<f64>() / n;
    let cl_rms = (cl.iter().map(|c| c * c).sum::<f64>() / n).sqrt();
    let (bt, bc) = block_means(&t, &cl, 0.01);
    let cl_rms_filtered = (bc.iter().map(|c| c * c).sum::<f64>() / bc.len().max(1) as f64).sqrt();
    let st = strouhal(&t, &cl);
    let span = t[t.len() - 1] - t[0];
    let _ = bt;
    ForceStats {
        strouhal: st,
        cd_mean,
        cl_rms,
        cl_rms_filtered,
        cl_mean,
        t_from: t[0],
        t_to: t[t.len() - 1],
        periods: st * span,
    }
}

/// Means of consecutive blocks of about `width` (same units as `t`).
pub fn block_means(t: &[f64], y: &[f64], width: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut bt, mut by) = (Vec::new(), Vec::new());
    if t.is_empty() {
        return (bt, by);
    }
    let dt = if t.len() > 1 {
        (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
    } else {
        width
    };
    let m = ((width / dt).round() as usize).max(1);
    for (ct, cy) in t.chunks(m).zip(y.chunks(m)) {
        if ct.len() == m || bt.is_empty() {
            bt.push(ct.iter().sum::<f64>() / ct.len() as f64);
            by.push(cy.iter().sum::<f64>() / cy.len() as f64);
        }
    }
    (bt, by)
}

/// Dominant frequency of `y(t)` (uniformly sampled): see the module docs. NaN when none.
pub fn strouhal(t: &[f64], y: &[f64]) -> f64 {
    if t.len() < 8 {
        return f64::NAN;
    }
    let span = t[t.len() - 1] - t[0];
    if !(span > 0.0) {
        return f64::NAN;
    }
    let (bt, by) = block_means(t, y, span / 4000.0_f64.min(span * 100.0));
    let n = bt.len();
    if n < 8 {
        return f64::NAN;
    }
    let mean = by.iter().sum::<f64>() / n as f64;
    let t0 = bt[0];
    let tw = bt[n - 1] - t0;
    let win: Vec<f64> = (0..n)
        .map(|k| {
            let s = (std::f64::consts::PI * k as f64 / (n - 1) as f64).sin();
            (by[k] - mean) * s * s
        })
        .collect();
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        let w = 2.0 * std::f64::consts::PI * f;
        for k in 0..n {
            let a = w * (bt[k] - t0);
            re += win[k] * a.cos();
            im += win[k] * a.sin();
        }
        re * re + im * im
    };
    let dt = tw / (n - 1) as f64;
    let f_lo = 2.0 / tw;
    let f_hi = (0.25 / dt).min(0.6); // bluff-body shedding: St < 0.6; above it SPH lift is noise
    if !(f_hi > f_lo) {
        return f64::NAN;
    }
    let df = 1.0 / (20.0 * tw);
    let mut best = (f_lo, -1.0);
    let mut f = f_lo;
    while f <= f_hi {
        let p = power(f);
        if p > best.1 {
            best = (f, p);
        }
        f += df;
    }
    if !(best.1 > 0.0) {
        return f64::NAN;
    }
    let (mut a, mut b) = ((best.0 - df).max(f_lo), (best.0 + df).min(f_hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut pc, mut pd) = (power(c), power(d));
    for _ in 0..60 {
        if pc > pd {
            b = d;
            d = c;
            pd = pc;
            c = b - g * (b - a);
            pc = power(c);
        } else {
            a = c;
            c = d;
            pc = pd;
            d = a + g * (b - a);
            pd = power(d);
        }
    }
    0.5 * (a + b)
}

/// A fit `y = a + b ln(x − c)` and its goodness.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LogFit {
    /// Intercept.
    pub a: f64,
    /// Slope of the log.
    pub b: f64,
    /// Shift (below the smallest x).
    pub c: f64,
    /// Residual sum of squares.
    pub sse: f64,
    /// `SSE / (n − 3)`.
    pub mse: f64,
    /// `R²`.
    pub r2: f64,
    /// Adjusted `R² = 1 − (1 − R²)(n − 1)/(n − 3)`.
    pub r2_adj: f64,
    /// Points.
    pub n: usize,
}

fn lin_fit(z: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = z.len() as f64;
    let (mz, my) = (z.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut szz, mut szy) = (0.0, 0.0);
    for (a, b) in z.iter().zip(y) {
        szz += (a - mz) * (a - mz);
        szy += (a - mz) * (b - my);
    }
    let b = if szz > 0.0 { szy / szz } else { 0.0 };
    let a = my - b * mz;
    let sse = z
        .iter()
        .zip(y)
        .map(|(zz, yy)| (yy - a - b * zz).powi(2))
        .sum();
    (a, b, sse)
}

/// Least-squares fit of `y = a + b ln(x − c)` (see the module docs). `None` with fewer than 4
/// finite points.
pub fn fit_log(x: &[f64], y: &[f64]) -> Option<LogFit> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pts.len();
    if n < 4 {
        return None;
    }
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let xmin = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let xmax = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (xmax - xmin).max(1e-300);
    let eval = |ld: f64| {
        let c = xmin - span * ld.exp();
        let z: Vec<f64> = xs.iter().map(|x| (x - c).ln()).collect();
        let (a, b, sse) = lin_fit(&z, &ys);
        (sse, a, b, c)
    };
    let (lo, hi) = ((1e-6f64).ln(), (10f64).ln());
    let m = 600;
    let mut best = (f64::INFINITY, 0usize);
    for k in 0..=m {
        let ld = lo + (hi - lo) * k as f64 / m as f64;
        let s = eval(ld).0;
        if s < best.0 {
            best = (s, k);
        }
    }
    let step = (hi - lo) / m as f64;
    let (mut a, mut b) = (
        lo + step * (best.1 as f64 - 1.0),
        lo + step * (best.1 as f64 + 1.0),
    );
    a = a.max(lo - 10.0 * step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut sc, mut sd) = (eval(c).0, eval(d).0);
    for _ in 0..80 {
        if sc < sd {
            b = d;
            d = c;
            sd = sc;
            c = b - g * (b - a);
            sc = eval(c).0;
        } else {
            a = c;
            c = d;
            sc = sd;
            d = a + g * (b - a);
            sd = eval(d).0;
        }
    }
    let (sse, fa, fb, fc) = eval(0.5 * (a + b));
    let my = ys.iter().sum::<f64>() / n as f64;
    let sst: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    let r2 = if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN };
    let nf = n as f64;
    Some(LogFit {
        a: fa,
        b: fb,
        c: fc,
        sse,
        mse: sse / (nf - 3.0),
        r2,
        r2_adj: 1.0 - (1.0 - r2) * (nf - 1.0) / (nf - 3.0),
        n,
    })
}

/// `sqrt(mean((y − y_ref(x))²))` over the points with `x > x_from`, `y_ref` interpolated
/// linearly from `reference` (sorted by x).
pub fn sigma_against(x: &[f64], y: &[f64], reference: &[[f64; 2]], x_from: f64) -> f64 {
    let rx: Vec<f64> = reference.iter().map(|r| r[0]).collect();
    let ry: Vec<f64> = reference.iter().map(|r| r[1]).collect();
    let mut s = 0.0;
    let mut k = 0usize;
    for (a, b) in x.iter().zip(y) {
        if *a > x_from && b.is_finite() {
            let d = b - crate::compare::interp(&rx, &ry, *a);
            s += d * d;
            k += 1;
        }
    }
    if k == 0 {
        f64::NAN
    } else {
        (s / k as f64).sqrt()
    }
}

// ---------------------------------------------------------------------------------------------
// Output helpers

/// Writes `forces.csv`: `t, Fx, Fy, Cd, Cl`.
pub fn write_forces(path: &Path, rows: &[[f64; 5]]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["t", "Fx", "Fy", "Cd", "Cl"])?;
        for r in rows {
            c.write_record(r.iter().map(|v| fmt(*v)))?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Reads `forces.csv`.
pub fn read_forces(path: &Path) -> Result<Vec<[f64; 5]>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        let mut row = [0.0; 5];
        for (k, v) in row.iter_mut().enumerate() {
            *v = rec
                .get(k)
                .ok_or_else(|| anyhow::anyhow!("{}: short row", path.display()))?
                .trim()
                .parse()?;
        }
        out.push(row);
    }
    Ok(out)
}

fn draw_text(img: &mut [u8], w: usize, h: usize, s: &str, x: usize, y: usize, scale: usize) {
    for (k, ch) in s.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            '?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for a in 0..scale {
                    for b in 0..scale {
                        let (px, py) = (x + (k * 8 + col) * scale + a, y + row * scale + b);
                        if px < w && py < h {
                            let o = 3 * (py * w + px);
                            img[o..o + 3].copy_from_slice(&[0, 0, 0]);
                        }
                    }
                }
            }
        }
    }
}

/// Writes a speed map `values` (`dims[0] × dims[1]` cells over `extent = [x0, x1, y0, y1]`,
/// row-major, bottom row first) as PNG with a colour bar from 0 to `vmax` and the obstacle
/// `[x0, x1, y0, y1]` outlined.
pub fn write_speed_map(
    path: &Path,
    title: &str,
    dims: [usize; 2],
    values: &[f64],
    extent: [f64; 4],
    vmax: f64,
    obstacle: [f64; 4],
) -> Result<()> {
    let [mx, my] = dims;
    ensure!(
        mx > 0 && my > 0 && values.len() == mx * my,
        "map of {} values for {mx} × {my} cells",
        values.len()
    );
    let px = (1400 / mx).max(1);
    let (pw, ph) = (mx * px, my * px);
    let (left, top, bar) = (40usize, 30usize, 60usize);
    let (w, h) = (left + pw + 20 + bar, top + ph + 40);
    let mut img = vec![255u8; w * h * 3];
    let vmax = if vmax > 0.0 && vmax.is_finite() {
        vmax
    } else {
        1.0
    };
    for b in 0..my {
        for a in 0..mx {
            let c = sequential(values[b * mx + a] / vmax);
            for yy in 0..px {
                for xx in 0..px {
                    let (x, y) = (left + a * px + xx, top + (my - 1 - b) * px + yy);
                    let o = 3 * (y * w + x);
                    img[o..o + 3].copy_from_slice(&[c.0, c.1, c.2]);
                }
            }
        }
    }
    // obstacle outline
    let to_px = |x: f64, y: f64| {
        let fx = (x - extent[0]) / (extent[1] - extent[0]) * pw as f64;
        let fy = (extent[3] - y) / (extent[3] - extent[2]) * ph as f64;
        (left as f64 + fx, top as f64 + fy)
    };
    let (a0, b0) = to_px(obstacle[0], obstacle[3]);
    let (a1, b1) = to_px(obstacle[1], obstacle[2]);
    for x in a0.round() as usize..=(a1.round() as usize).min(w - 1) {
        for y in [b0.round() as usize, (b1.round() as usize).min(h - 1)] {
            let o = 3 * (y * w + x);
            img[o..o + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    for y in b0.round() as usize..=(b1.round() as usize).min(h - 1) {
        for x in [a0.round() as usize, (a1.round() as usize).min(w - 1)] {
            let o = 3 * (y * w + x);
            img[o..o + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    // colour bar
    let bx = left + pw + 20;
    for y in 0..ph {
        let c = sequential(1.0 - y as f64 / (ph - 1).max(1) as f64);
        for x in bx..bx + 15 {
            let o = 3 * ((top + y) * w + x);
            img[o..o + 3].copy_from_slice(&[c.0, c.1, c.2]);
        }
    }
    draw_text(&mut img, w, h, &format!("{vmax:.2}"), bx + 17, top, 1);
    draw_text(&mut img, w, h, "0", bx + 17, top + ph - 8, 1);
    draw_text(&mut img, w, h, title, 4, 8, 1);
    for k in 0..=4 {
        let xv = extent[0] + (extent[1] - extent[0]) * k as f64 / 4.0;
        let (x, _) = to_px(xv, extent[2]);
        draw_text(
            &mut img,
            w,
            h,
            &format!("{xv:.0}"),
            (x as usize).saturating_sub(4),
            top + ph + 6,
            1,
        );
    }
    draw_text(&mut img, w, h, &format!("{:.0}", extent[3]), 4, top, 1);
    draw_text(
        &mut img,
        w,
        h,
        &format!("{:.0}", extent[2]),
        4,
        top + ph - 8,
        1,
    );
    let root = BitMapBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    let de = |e: plotters::drawing::DrawingAreaErrorKind<_>| {
        anyhow::anyhow!("drawing {}: {e}", path.display())
    };
    for y in 0..h {
        for x in 0..w {
            let o = 3 * (y * w + x);
            root.draw_pixel(
                (x as i32, y as i32),
                &RGBColor(img[o], img[o + 1], img[o + 2]),
            )
            .map_err(de)?;
        }
    }
    root.present().map_err(de)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// SPH interpolation with minimum image in x

/// Shepard interpolation on a particle snapshot, periodic in x with `period` (0: not periodic).
pub struct Interp<'a> {
    snap: &'a Snapshot,
    kernel: KernelKind,
    h: f64,
    reach: f64,
    period: f64,
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl<'a> Interp<'a> {
    /// Bins the particles of `snap`.
    pub fn new(
        snap: &'a Snapshot,
        kernel: KernelKind,
        h: f64,
        x_range: [f64; 2],
        period: f64,
    ) -> Self {
        let reach = kernel.support() * h;
        let ymin = snap
            .y
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        let ymax = snap
            .y
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        let (x0, y0) = (x_range[0], ymin - reach);
        let nx = (((x_range[1] - x_range[0]) / reach).ceil() as usize).max(1);
        let ny = ((((ymax + reach) - y0) / reach).ceil() as usize).max(1);
        let cell = |i: usize| -> Option<usize> {
            let (x, y) = (snap.x[i], snap.y[i]);
            if !(x.is_finite() && y.is_finite()) {
                return None;
            }
            let mut xx = x;
            if period > 0.0 {
                xx = x0 + (x - x0).rem_euclid(period);
            }
            let cx = ((xx - x0) / reach).floor();
            let cy = ((y - y0) / reach).floor();
            if cx < 0.0 || cy < 0.0 || cx >= nx as f64 || cy >= ny as f64 {
                return None;
            }
            Some(cy as usize * nx + cx as usize)
        };
        let mut count = vec![0u32; nx * ny + 1];
        for i in 0..snap.len() {
            if let Some(c) = cell(i) {
                count[c + 1] += 1;
            }
        }
        for k in 0..nx * ny {
            count[k + 1] += count[k];
        }
        let start = count.clone();
        let mut fill = count;
        let mut items = vec![0u32; start[nx * ny] as usize];
        for i in 0..snap.len() {
            if let Some(c) = cell(i) {
                items[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
        Interp {
            snap,
            kernel,
            h,
            reach,
            period,
            x0,
            y0,
            nx,
            ny,
            start,
            items,
        }
    }

    /// `(vx, vy, τ_xy)` at a point: velocities over all particles, τ over fluid particles only.
    /// NaN where nothing is in reach.
    pub fn at(&self, x: f64, y: f64) -> [f64; 3] {
        let s = self.snap;
        let mut acc = [0.0f64; 5];
        let xx = if self.period > 0.0 {
            self.x0 + (x - self.x0).rem_euclid(self.period)
        } else {
            x
        };
        let cx = ((xx - self.x0) / self.reach).floor() as i64;
        let cy = ((y - self.y0) / self.reach).floor() as i64;
        for dy in -1..=1 {
            let j = cy + dy;
            if j < 0 || j >= self.ny as i64 {
                continue;
            }
            for dx in -1..=1 {
                let mut i = cx + dx;
                if self.period > 0.0 {
                    i = i.rem_euclid(self.nx as i64);
                } else if i < 0 || i >= self.nx as i64 {
                    continue;
                }
                let c = j as usize * self.nx + i as usize;
                for &p in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                    let p = p as usize;
                    let mut rx = xx - s.x[p];
                    if self.period > 0.0 {
                        rx -= self.period * (rx / self.period).round();
                    }
                    let ry = y - s.y[p];
                    let r = (rx * rx + ry * ry).sqrt();
                    if r >= self.reach || !(s.rho[p] > 0.0) {
                        continue;
                    }
                    let w = eval_f64(self.kernel, r, self.h).0 * s.mass[p] / s.rho[p];
                    acc[0] += w;
                    acc[1] += w * s.vx[p];
                    acc[2] += w * s.vy[p];
                    if s.kind[p] == Kind::Fluid {
                        acc[3] += w;
                        acc[4] += w * s.tau_xy[p];
                    }
                }
            }
        }
        let q = |v: f64, d: f64| if d > 0.0 { v / d } else { f64::NAN };
        [q(acc[1], acc[0]), q(acc[2], acc[0]), q(acc[4], acc[3])]
    }
}

// ---------------------------------------------------------------------------------------------
// The driver

/// Arguments of `wcsph cylinder`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML), e.g. cases/square_cylinder_paper.toml.
    pub case: PathBuf,
    /// Wall model, overriding the case: none, lennard-jones, collision.
    #[arg(long)]
    pub wall: Option<String>,
    /// Output directory (default out/NAME_WALL).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Steps, overriding the case.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Start of the averaging window (L/U; default: half the run).
    #[arg(long)]
    pub t_avg: Option<f64>,
    /// Ramp time of the target speed (L/U).
    #[arg(long, default_value_t = 5.0)]
    pub ramp: f64,
    /// Controller time constant (L/U).
    #[arg(long, default_value_t = 1.0)]
    pub control_tau: f64,
    /// Target mean speed U (default: the case's output.u_ref).
    #[arg(long)]
    pub u: Option<f64>,
    /// Sample the lines and maps every this many L/U.
    #[arg(long, default_value_t = 0.1)]
    pub sample: f64,
    /// A `wcsph reference channel` output directory to compare with (recovery.csv, tau_xy.csv,
    /// summary.json).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Compute in f64.
    #[arg(long)]
    pub f64: bool,
    /// Run even if dt exceeds a stability limit.
    #[arg(long)]
    pub allow_unstable: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Geometry read back from a scene.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Geometry {
    /// Cylinder `[x0, x1, y0, y1]`.
    pub cylinder: [f64; 4],
    /// Side L (the cylinder's height).
    pub side: f64,
    /// Channel `[y0, y1]`.
    pub channel: [f64; 2],
    /// Domain x range (the period).
    pub x_range: [f64; 2],
    /// Fluid particle spacing (from the wall particle mass).
    pub dx: f64,
}

/// Reads the cylinder and channel back from a scene (see the module docs).
pub fn geometry(scene: &Scene) -> Result<Geometry> {
    let p = &scene.params;
    let (lo, hi) = p.measured_walls.ok_or_else(|| {
        anyhow::anyhow!("the case has no measured wall box (`measure = true`): no cylinder")
    })?;
    ensure!(hi > lo, "the measured wall box is empty");
    let parts = &scene.particles[lo as usize..hi as usize];
    let dx = (parts[0].mass / p.rho0).sqrt();
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for q in parts {
        b[0] = b[0].min(q.x[0]);
        b[1] = b[1].max(q.x[0]);
        b[2] = b[2].min(q.x[1]);
        b[3] = b[3].max(q.x[1]);
    }
    let cyl = [
        b[0] - dx / 2.0,
        b[1] + dx / 2.0,
        b[2] - dx / 2.0,
        b[3] + dx / 2.0,
    ];
    let c = p
        .barriers
        .container
        .ok_or_else(|| anyhow::anyhow!("the case has no container (the channel walls)"))?;
    ensure!(p.domain.periodic[0], "the channel must be periodic in x");
    Ok(Geometry {
        cylinder: cyl,
        side: cyl[3] - cyl[2],
        channel: [c.min[1], c.max[1]],
        x_range: [p.domain.bounds.min[0], p.domain.bounds.max[0]],
        dx,
    })
}

/// What `wcsph cylinder` produced.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub name: String,
    /// Wall model and parameters.
    pub wall_model: String,
    /// Wall model parameters, as the core holds them.
    pub wall_params: String,
    /// Geometry.
    pub geometry: Geometry,
    /// Particles.
    pub fluid_particles: usize,
    /// Particles.
    pub wall_particles: usize,
    /// Reynolds number `U L / ν`.
    pub re: f64,
    /// Target speed U.
    pub u: f64,
    /// Time step.
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Simulated time (L/U).
    pub t_end: f64,
    /// Force statistics.
    pub forces: ForceStats,
    /// Mean body force in the window (U²/L).
    pub body_force_mean: f64,
    /// Mean fluid speed in the window (U).
    pub mean_speed: f64,
    /// Log fit of the recovery over `x > rear face`.
    pub recovery_fit: Option<LogFit>,
    /// Log fit of the grid reference's recovery, same range.
    pub reference_fit: Option<LogFit>,
    /// σ of the recovery for x/L > 13 against the reference (U).
    pub recovery_sigma_x13: Option<f64>,
    /// σ of τ_xy/(ρU²) along x/L = 12 against the reference.
    pub tau_sigma: Option<f64>,
    /// Largest |τ_xy|/(ρU²) on the x/L = 12 line.
    pub tau_max: f64,
    /// Reference St, Cd, Cl_rms.
    pub reference_forces: Option<[f64; 3]>,
    /// Largest summed collision factor `Σ 1/(1 + 5 r²/d_p²)` over walls within r0, at the
    /// start and at the end (0 unless the collision model is on).
    pub collision_factor: [f64; 2],
    /// Penetrations: most at any step, at the end.
    pub penetrations: [u32; 2],
    /// Particles out of the domain: most at any step, at the end.
    pub out_of_domain: [u32; 2],
    /// Fluid density range over the run.
    pub rho_range: [f64; 2],
    /// Largest fluid speed seen (U).
    pub max_speed: f64,
    /// Steps whose stability limits fell below dt.
    pub unstable_steps: u64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_second: f64,
    /// "completed" or why the run stopped.
    pub status: String,
}

fn collision_factor(
    snap: &Snapshot,
    wall: WallModel,
    kernel: KernelKind,
    h: f64,
    g: &Geometry,
) -> f64 {
    let WallModel::Collision { r0, d_p, .. } = wall else {
        return 0.0;
    };
    let period = g.x_range[1] - g.x_range[0];
    let mut walls = snap.clone();
    // only wall particles in the binning
    let keep: Vec<usize> = (0..snap.len())
        .filter(|&i| snap.kind[i] == Kind::Wall)
        .collect();
    walls.x = keep.iter().map(|&i| snap.x[i]).collect();
    walls.y = keep.iter().map(|&i| snap.y[i]).collect();
    walls.kind = vec![Kind::Wall; keep.len()];
    let bins = Interp::new(&walls, kernel, h, g.x_range, period);
    let mut best = 0.0f64;
    for i in 0..snap.len() {
        if snap.kind[i] != Kind::Fluid {
            continue;
        }
        let (x, y) = (snap.x[i], snap.y[i]);
        let xx = bins.x0 + (x - bins.x0).rem_euclid(period);
        let cx = ((xx - bins.x0) / bins.reach).floor() as i64;
        let cy = ((y - bins.y0) / bins.reach).floor() as i64;
        let mut s = 0.0;
        for dy in -1..=1 {
            let j = cy + dy;
            if j < 0 || j >= bins.ny as i64 {
                continue;
            }
            for dx in -1..=1 {
                let c = j as usize * bins.nx + (cx + dx).rem_euclid(bins.nx as i64) as usize;
                for &p in &bins.items[bins.start[c] as usize..bins.start[c + 1] as usize] {
                    let p = p as usize;
                    let mut rx = xx - walls.x[p];
                    rx -= period * (rx / period).round();
                    let ry = y - walls.y[p];
                    let r2 = rx * rx + ry * ry;
                    if r2 < r0 * r0 {
                        s += 1.0 / (1.0 + 5.0 * r2 / (d_p * d_p));
                    }
                }
            }
        }
        best = best.max(s);
    }
    best
}

struct Sampler {
    rec_x: Vec<f64>,
    rec: Vec<f64>,
    tau_y: Vec<f64>,
    tau: Vec<f64>,
    map_dims: [usize; 2],
    map: Vec<f64>,
    n: usize,
}

impl Sampler {
    fn new(g: &Geometry) -> Self {
        let l = g.side;
        let step = g.dx / 2.0;
        let x_end = g.x_range[1];
        let mut rec_x = Vec::new();
        let mut x = g.cylinder[1] + step;
        while x <= x_end + 1e-9 * l {
            rec_x.push(x);
            x += step;
        }
        let ny = ((g.channel[1] - g.channel[0]) / step).round() as usize;
        let tau_y: Vec<f64> = (0..=ny).map(|k| g.channel[0] + k as f64 * step).collect();
        let per_l = (2.0 * l / g.dx).round().max(1.0);
        let mx = (((g.x_range[1] - g.x_range[0]) / l) * per_l).round() as usize;
        let my = (((g.channel[1] - g.channel[0]) / l) * per_l).round() as usize;
        Sampler {
            rec: vec![0.0; rec_x.len()],
            rec_x,
            tau: vec![0.0; tau_y.len()],
            tau_y,
            map_dims: [mx, my],
            map: vec![0.0; mx * my],
            n: 0,
        }
    }

    fn map_of(&self, it: &Interp, g: &Geometry, u: f64) -> Vec<f64> {
        let [mx, my] = self.map_dims;
        let (w, h) = (
            (g.x_range[1] - g.x_range[0]) / mx as f64,
            (g.channel[1] - g.channel[0]) / my as f64,
        );
        let mut out = vec![0.0; mx * my];
        for b in 0..my {
            for a in 0..mx {
                let v = it.at(
                    g.x_range[0] + (a as f64 + 0.5) * w,
                    g.channel[0] + (b as f64 + 0.5) * h,
                );
                out[b * mx + a] = (v[0] * v[0] + v[1] * v[1]).sqrt() / u;
            }
        }
        out
    }

    fn add(
        &mut self,
        it: &Interp,
        g: &Geometry,
        x_line_y: f64,
        tau_line_x: f64,
        u: f64,
        rho0: f64,
    ) {
        for (k, &x) in self.rec_x.iter().enumerate() {
            self.rec[k] += it.at(x, x_line_y)[0] / u;
        }
        for (k, &y) in self.tau_y.iter().enumerate() {
            self.tau[k] += it.at(tau_line_x, y)[2] / (rho0 * u * u);
        }
        let m = self.map_of(it, g, u);
        for (a, b) in self.map.iter_mut().zip(m) {
            *a += b;
        }
        self.n += 1;
    }
}

/// `wcsph cylinder`.
pub fn run(a: &Args) -> Result<()> {
    let mut scene = crate::case::load(&a.case)?;
    if let Some(w) = &a.wall {
        scene
            .set_wall(w)
            .map_err(anyhow::Error::msg)
            .context("--wall")?;
    }
    if let Some(s) = a.steps {
        ensure!(s > 0, "--steps must be at least 1");
        scene.steps = s;
    }
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("{}_{}", scene.name, scene.params.wall.name()))
    });
    let s = simulate(&scene, a, &out)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        print_summary(&s, &out);
    }
    if s.status != "completed" {
        bail!(
            "{}; outputs up to that step were written to {}",
            s.status,
            out.display()
        );
    }
    Ok(())
}

fn print_summary(s: &Summary, out: &Path) {
    let f = &s.forces;
    println!(
        "{} ({}): {} fluid + {} wall particles, Re {:.1}, {} steps (t = {:.2} L/U), {:.1} s ({:.3e} particle-steps/s)",
        s.name,
        s.wall_model,
        s.fluid_particles,
        s.wall_particles,
        s.re,
        s.steps,
        s.t_end,
        s.wall_seconds,
        s.particle_steps_per_second
    );
    println!(
        "  window t = {:.1}..{:.1} L/U ({:.1} periods): St = {:.4}, Cd = {:.4}, Cl_rms = {:.4} (raw {:.4}), mean Cl {:.4}",
        f.t_from, f.t_to, f.periods, f.strouhal, f.cd_mean, f.cl_rms_filtered, f.cl_rms, f.cl_mean
    );
    println!(
        "  mean speed {:.4} U, body force {:.5} U²/L",
        s.mean_speed, s.body_force_mean
    );
    if let Some(r) = s.reference_forces {
        println!(
            "  reference: St = {:.4}, Cd = {:.4}, Cl_rms = {:.4}",
            r[0], r[1], r[2]
        );
    }
    if let Some(fit) = s.recovery_fit {
        println!(
            "  recovery fit v/U = {:.5} + {:.5} ln(x/L - {:.5}): adj R² {:.5}, MSE {:.3e}, SSE {:.3e} ({} points)",
            fit.a, fit.b, fit.c, fit.r2_adj, fit.mse, fit.sse, fit.n
        );
    }
    if let Some(fit) = s.reference_fit {
        println!(
            "  reference fit v/U = {:.5} + {:.5} ln(x/L - {:.5}): adj R² {:.5}",
            fit.a, fit.b, fit.c, fit.r2_adj
        );
    }
    if let Some(sg) = s.recovery_sigma_x13 {
        println!("  recovery σ (x/L > 13) against the reference: {sg:.6}");
    }
    if let Some(sg) = s.tau_sigma {
        println!(
            "  τ_xy σ on x/L = 12: {sg:.6} (max |τ|/(ρU²) {:.5})",
            s.tau_max
        );
    }
    println!(
        "  penetrations max {} (end {}), out of domain max {} (end {}), ρ/ρ0 in [{:.4}, {:.4}], max speed {:.3} U, collision factor {:.3} -> {:.3}, unstable steps {}",
        s.penetrations[0], s.penetrations[1], s.out_of_domain[0], s.out_of_domain[1], s.rho_range[0], s.rho_range[1], s.max_speed,
        s.collision_factor[0], s.collision_factor[1], s.unstable_steps
    );
    println!("  status: {}; output in {}", s.status, out.display());
}

/// Runs the cylinder case `scene` with the driver's options and writes the outputs to `out`.
pub fn simulate(scene: &Scene, a: &Args, out: &Path) -> Result<Summary> {
    match if a.f64 {
        Precision::F64
    } else {
        Precision::F32
    } {
        Precision::F32 => sim::with_engine::<f32, _, _>(scene, |e| drive(scene, a, out, e)),
        Precision::F64 => sim::with_engine::<f64, _, _>(scene, |e| drive(scene, a, out, e)),
    }
}

fn drive(scene: &Scene, a: &Args, out: &Path, e: &mut dyn Engine) -> Result<Summary> {
    let g = geometry(scene)?;
    let p = &scene.params;
    let u = a.u.unwrap_or(scene.u_ref);
    ensure!(u > 0.0 && u.is_finite(), "the target speed U must be > 0");
    let l = g.side;
    let tu = l / u; // time unit
    let re = u * l / p.nu;
    let h_ch = g.channel[1] - g.channel[0];
    let rho0 = p.rho0;
    let dt = p.dt;
    let threads = sim::Threads::new(a.threads)?;
    let initial = e.initial_limits().map_err(|err| anyhow::anyhow!("{err}"))?;
    if !a.allow_unstable {
        check_dt(dt, &initial)?;
    }
    // the limits at the start see fluid at rest: check the CFL limit for the flow to come too
    let cfl_flow = 0.25 * p.h / (p.c + 2.5 * u);
    if !a.allow_unstable && dt > cfl_flow {
        bail!("dt = {dt:e} exceeds the CFL limit 0.25 h/(c + 2.5 U) = {cfl_flow:e} of the developed flow (--allow-unstable to run anyway)");
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let steps = scene.steps;
    let t_end = steps as f64 * dt / tu;
    let t_avg = a.t_avg.unwrap_or(0.5 * t_end);
    let sample_every = ((a.sample * tu / dt).round() as u64).max(1);
    let mut ctrl = SpeedController::new(
        u,
        a.ramp * tu,
        a.control_tau * tu,
        12.0 * p.nu * u / (h_ch * h_ch),
    );
    let snap0 = e.snapshot();
    let fluid: Vec<usize> = (0..snap0.len())
        .filter(|&i| snap0.kind[i] == Kind::Fluid)
        .collect();
    let mtot: f64 = fluid.iter().map(|&i| snap0.mass[i]).sum();
    let cf0 = collision_factor(&snap0, p.wall, p.kernel, p.h, &g);
    let period = g.x_range[1] - g.x_range[0];
    let mut sampler = Sampler::new(&g);
    let q = 0.5 * rho0 * u * u * l;
    let mut forces: Vec<[f64; 5]> = Vec::with_capacity(steps as usize);
    let (mut max_pen, mut max_ood, mut unstable) = (0u32, 0u32, 0u64);
    let (mut rmin, mut rmax, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    let (mut fsum, mut usum, mut nwin) = (0.0, 0.0, 0usize);
    let mut status = String::from("completed");
    let mut last_pen = 0;
    let mut last_ood = 0;
    let mut body = ctrl.update(0.0, 0.0, 0.0);
    e.set_body_force([body, 0.0])
        .map_err(|err| anyhow::anyhow!("{err}"))?;
    let t0 = Instant::now();
    let mut done = 0u64;
    for k in 1..=steps {
        let r = e
            .step_on(&threads)
            .map_err(|err| anyhow::anyhow!("{err}"))?;
        done = k;
        let t = k as f64 * dt;
        forces.push([
            t / tu,
            r.body_force[0],
            r.body_force[1],
            r.body_force[0] / q,
            r.body_force[1] / q,
        ]);
        max_pen = max_pen.max(r.penetrations);
        max_ood = max_ood.max(r.out_of_domain);
        last_pen = r.penetrations;
        last_ood = r.out_of_domain;
        if r.limits.min().0 < dt {
            unstable += 1;
        }
        if r.non_finite > 0 || r.nonpositive_density > 0 {
            status = format!(
                "the run blew up: stopped at step {} (t = {:.3} L/U) with {} non-finite values, {} densities <= 0",
                r.step,
                t / tu,
                r.non_finite,
                r.nonpositive_density
            );
            break;
        }
        rmin = rmin.min(r.rho_min);
        rmax = rmax.max(r.rho_max);
        vmax = vmax.max(r.max_speed);
        let snap = e.snapshot();
        let mean = fluid
            .iter()
            .map(|&i| snap.mass[i] * snap.vx[i])
            .sum::<f64>()
            / mtot;
        body = ctrl.update(t, mean, dt);
        e.set_body_force([body, 0.0])
            .map_err(|err| anyhow::anyhow!("{err}"))?;
        if k % 5000 == 0 {
            // so that a long run killed midway leaves its force history
            write_forces(&out.join("forces.csv"), &forces)?;
        }
        if t / tu >= t_avg {
            fsum += body;
            usum += mean;
            nwin += 1;
            if k % sample_every == 0 {
                let it = Interp::new(&snap, p.kernel, p.h, g.x_range, period);
                sampler.add(
                    &it,
                    &g,
                    g.channel[0] + 0.5 * h_ch,
                    g.cylinder[0] + 4.5 * l,
                    u,
                    rho0,
                );
            }
        }
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    let snap = e.snapshot();
    let cf1 = collision_factor(&snap, p.wall, p.kernel, p.h, &g);
    write_forces(&out.join("forces.csv"), &forces)?;
    crate::output::write_particles(&out.join("particles_final.csv"), &snap)?;
    let stats = force_stats(&forces, t_avg);
    let inv = if sampler.n > 0 {
        1.0 / sampler.n as f64
    } else {
        f64::NAN
    };
    let rec: Vec<f64> = sampler.rec.iter().map(|v| v * inv).collect();
    let tau: Vec<f64> = sampler.tau.iter().map(|v| v * inv).collect();
    let xs: Vec<f64> = sampler.rec_x.iter().map(|x| x / l).collect();
    let recovery_fit = fit_log(&xs, &rec);
    // the reference
    let (mut reference_fit, mut sig_rec, mut sig_tau, mut ref_forces) = (None, None, None, None);
    let mut ref_rec: Option<Vec<[f64; 2]>> = None;
    let mut ref_tau: Option<Vec<[f64; 2]>> = None;
    if let Some(dir) = &a.reference {
        let rr = channel::read_pairs(&dir.join("recovery.csv"))?;
        let rt = channel::read_pairs(&dir.join("tau_xy.csv"))?;
        let rx: Vec<f64> = rr.iter().map(|r| r[0]).collect();
        let ry: Vec<f64> = rr.iter().map(|r| r[1]).collect();
        reference_fit = fit_log(&rx, &ry);
        sig_rec = Some(sigma_against(&xs, &rec, &rr, 13.0));
        let ys: Vec<f64> = sampler
            .tau_y
            .iter()
            .map(|y| (y - g.channel[0]) / l)
            .collect();
        sig_tau = Some(sigma_against(&ys, &tau, &rt, -1.0));
        ref_forces = channel::read_forces_summary(dir);
        ref_rec = Some(rr);
        ref_tau = Some(rt);
    }
    // lines
    let rx_ref = ref_rec.as_ref().map(|r| {
        (
            r.iter().map(|p| p[0]).collect::<Vec<_>>(),
            r.iter().map(|p| p[1]).collect::<Vec<_>>(),
        )
    });
    write_atomic(&out.join("recovery.csv"), |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["x", "u_over_U", "fit", "reference"])?;
        for (k, x) in xs.iter().enumerate() {
            let fit = recovery_fit.map_or(f64::NAN, |f| f.a + f.b * (x - f.c).ln());
            let r = rx_ref
                .as_ref()
                .map_or(f64::NAN, |(a, b)| crate::compare::interp(a, b, *x));
            c.write_record([fmt(*x), fmt(rec[k]), fmt(fit), fmt(r)])?;
        }
        c.flush()?;
        Ok(())
    })?;
    let ty_ref = ref_tau.as_ref().map(|r| {
        (
            r.iter().map(|p| p[0]).collect::<Vec<_>>(),
            r.iter().map(|p| p[1]).collect::<Vec<_>>(),
        )
    });
    write_atomic(&out.join("tau_xy.csv"), |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["y", "tau_over_rhoU2", "reference"])?;
        for (k, y) in sampler.tau_y.iter().enumerate() {
            let yy = (y - g.channel[0]) / l;
            let r = ty_ref
                .as_ref()
                .map_or(f64::NAN, |(a, b)| crate::compare::interp(a, b, yy));
            c.write_record([fmt(yy), fmt(tau[k]), fmt(r)])?;
        }
        c.flush()?;
        Ok(())
    })?;
    // maps
    let it = Interp::new(&snap, p.kernel, p.h, g.x_range, period);
    let fin = sampler.map_of(&it, &g, u);
    let mean_map: Vec<f64> = sampler.map.iter().map(|v| v * inv).collect();
    let vm = fin
        .iter()
        .chain(&mean_map)
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let ext = [
        g.x_range[0] / l,
        g.x_range[1] / l,
        g.channel[0] / l,
        g.channel[1] / l,
    ];
    let cyl = [
        g.cylinder[0] / l,
        g.cylinder[1] / l,
        g.cylinder[2] / l,
        g.cylinder[3] / l,
    ];
    let wname = p.wall.name();
    write_speed_map(
        &out.join("velocity_final.png"),
        &format!("SPH {wname}: |v|/U at t = {t_end:.1} L/U, Re {re:.0}"),
        sampler.map_dims,
        &fin,
        ext,
        vm,
        cyl,
    )?;
    if sampler.n > 0 {
        write_speed_map(
            &out.join("velocity_mean.png"),
            &format!("SPH {wname}: time-mean |v|/U, t > {t_avg:.1} L/U"),
            sampler.map_dims,
            &mean_map,
            ext,
            vm,
            cyl,
        )?;
    }
    let n_all = snap.len();
    let summary = Summary {
        name: scene.name.clone(),
        wall_model: wname.to_string(),
        wall_params: format!("{:?}", p.wall),
        geometry: g,
        fluid_particles: scene.n_fluid(),
        wall_particles: scene.n_wall(),
        re,
        u,
        dt,
        steps: done,
        t_end: done as f64 * dt / tu,
        forces: stats,
        body_force_mean: if nwin > 0 {
            fsum / nwin as f64 / (u * u / l)
        } else {
            f64::NAN
        },
        mean_speed: if nwin > 0 {
            usum / nwin as f64 / u
        } else {
            f64::NAN
        },
        recovery_fit,
        reference_fit,
        recovery_sigma_x13: sig_rec,
        tau_sigma: sig_tau,
        tau_max: tau
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, |m, v| m.max(v.abs())),
        reference_forces: ref_forces,
        collision_factor: [cf0, cf1],
        penetrations: [max_pen, last_pen],
        out_of_domain: [max_ood, last_ood],
        rho_range: [rmin / rho0, rmax / rho0],
        max_speed: vmax / u,
        unstable_steps: unstable,
        wall_seconds,
        particle_steps_per_second: if wall_seconds > 0.0 {
            n_all as f64 * done as f64 / wall_seconds
        } else {
            0.0
        },
        status,
    };
    write_atomic(&out.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        w.write_all(b"\n")?;
        Ok(())
    })?;
    Ok(summary)
}
