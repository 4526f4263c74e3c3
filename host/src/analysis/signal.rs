//! Signal analysis of force histories and line profiles: the Strouhal number, force statistics,
//! the paper's logarithmic recovery fit (Eqs. 29-30) and σ against a reference line.

use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::engine::output::{fmt, write_atomic};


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
    /// The next-strongest spectral peak of `Cl` (St; NaN when none has a quarter of the
    /// strongest's power), see [`spectrum_peaks`].
    pub strouhal_second: f64,
    /// Its power relative to the strongest peak (0 when none).
    pub second_power: f64,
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
            strouhal_second: nan,
            second_power: 0.0,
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
    let peaks = spectrum_peaks(&t, &cl);
    let st = peaks.first().map_or(f64::NAN, |p| p.0);
    let (strouhal_second, second_power) = peaks.get(1).map_or((f64::NAN, 0.0), |p| *p);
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
        strouhal_second,
        second_power,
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
    spectrum_peaks(t, y).first().map_or(f64::NAN, |p| p.0)
}

/// The peaks of the Hann-windowed power spectrum of `y(t)` (uniformly sampled; block means of
/// about 4000 per window), strongest first, as `(frequency, power / the strongest's power)`:
/// every local maximum of the scan (step `1/(20 T)` over `2/T ..= min(1/(4 Δt), 0.6)`, `T` the
/// window) with at least a quarter of the strongest's power, at least `2/T` (the Hann main
/// lobe's half-width) from every stronger peak, each refined by golden-section search. One
/// dominant peak is periodic shedding; two of comparable power mean the signal switches or
/// beats between frequencies over the window, and its "Strouhal number" is the taller of them
/// only. Empty when the window is too short or the signal constant.
pub fn spectrum_peaks(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    if t.len() < 8 {
        return Vec::new();
    }
    let span = t[t.len() - 1] - t[0];
    if !(span > 0.0) {
        return Vec::new();
    }
    let (bt, by) = block_means(t, y, span / 4000.0_f64.min(span * 100.0));
    let n = bt.len();
    if n < 8 {
        return Vec::new();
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
        return Vec::new();
    }
    let df = 1.0 / (20.0 * tw);
    let mut scan = Vec::new();
    let mut f = f_lo;
    while f <= f_hi {
        scan.push((f, power(f)));
        f += df;
    }
    let top = scan.iter().map(|s| s.1).fold(0.0, f64::max);
    if !(top > 0.0) {
        return Vec::new();
    }
    let mut maxima: Vec<(f64, f64)> = (0..scan.len())
        .filter(|&i| {
            let p = scan[i].1;
            p >= 0.25 * top
                && (i == 0 || scan[i - 1].1 <= p)
                && (i + 1 == scan.len() || scan[i + 1].1 < p)
        })
        .map(|i| scan[i])
        .collect();
    maxima.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.total_cmp(&b.0)));
    let mut kept: Vec<(f64, f64)> = Vec::new();
    for m in maxima {
        if kept.iter().all(|k| (k.0 - m.0).abs() >= 2.0 / tw) {
            kept.push(m);
        }
    }
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut peaks: Vec<(f64, f64)> = kept
        .iter()
        .map(|&(f0, _)| {
            let (mut a, mut b) = ((f0 - df).max(f_lo), (f0 + df).min(f_hi));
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
            let f = 0.5 * (a + b);
            (f, power(f))
        })
        .collect();
    let best = peaks.iter().map(|p| p.1).fold(0.0, f64::max);
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.total_cmp(&b.0)));
    for p in &mut peaks {
        p.1 /= best;
    }
    peaks
}

/// The dominant frequency of `Cl` in consecutive windows of `width` (L/U) from `t_from`, as
/// `[start, end, St]` (NaN where a window has no peak): shows whether the shedding frequency
/// is steady over the averaging window or wanders.
pub fn windowed_strouhal(rows: &[[f64; 5]], t_from: f64, width: f64) -> Vec<[f64; 3]> {
    let Some(last) = rows.last().map(|r| r[0]) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut a = t_from;
    while width > 0.0 && a + width <= last + 1e-9 {
        let b = a + width;
        let (t, cl): (Vec<f64>, Vec<f64>) =
            rows.iter().filter(|r| r[0] >= a && r[0] <= b).map(|r| (r[0], r[4])).unzip();
        out.push([a, b, strouhal(&t, &cl)]);
        a = b;
    }
    out
}

/// The shedding periods of `Cl`, one per cycle, from the upward crossings of its mean, as
/// `[t, T]` (the cycle's first crossing and its length, L/U), over rows from `t_from` on.
/// `st` is a first estimate of the frequency (the spectral [`ForceStats::strouhal`]): the lift
/// is first smoothed by a centred running mean over `1/(8 st)` (an eighth of a period, which
/// removes the SPH lift's step-scale noise and leaves the crossings of the shedding where they
/// are), and a crossing counts only after the smoothed lift has been below its mean by 0.3 of
/// its rms since the last one, so noise around the mean cannot count twice. Where the spectrum
/// peak is an average over the window, the periods show a frequency that drifts through it.
/// Empty when `st` is not positive and finite or the window holds under two crossings.
pub fn shedding_periods(rows: &[[f64; 5]], t_from: f64, st: f64) -> Vec<[f64; 2]> {
    let w: Vec<&[f64; 5]> = rows.iter().filter(|r| r[0] >= t_from).collect();
    if !(st.is_finite() && st > 0.0) || w.len() < 8 {
        return Vec::new();
    }
    let span = w[w.len() - 1][0] - w[0][0];
    if !(span > 0.0) {
        return Vec::new();
    }
    let dt = span / (w.len() - 1) as f64;
    let half = (0.125 / st / dt / 2.0).round() as usize;
    if w.len() <= 2 * half + 2 {
        return Vec::new();
    }
    let mut prefix = Vec::with_capacity(w.len() + 1);
    prefix.push(0.0);
    for r in &w {
        prefix.push(prefix[prefix.len() - 1] + r[4]);
    }
    let m = (2 * half + 1) as f64;
    let (t, y): (Vec<f64>, Vec<f64>) = (half..w.len() - half)
        .map(|k| (w[k][0], (prefix[k + half + 1] - prefix[k - half]) / m))
        .unzip();
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let rms = (y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    if !(rms > 0.0) {
        return Vec::new();
    }
    let mut ups: Vec<f64> = Vec::new();
    let mut armed = false;
    for k in 1..y.len() {
        let (a, b) = (y[k - 1] - mean, y[k] - mean);
        if b < -0.3 * rms {
            armed = true;
        }
        if armed && a < 0.0 && b >= 0.0 {
            ups.push(t[k - 1] + (t[k] - t[k - 1]) * (-a) / (b - a));
            armed = false;
        }
    }
    ups.windows(2).map(|p| [p[0], p[1] - p[0]]).collect()
}

/// The mean frequency of whole shedding cycles: their number over their total length
/// (NaN when there are none).
pub fn strouhal_of_periods(periods: &[[f64; 2]]) -> f64 {
    let total: f64 = periods.iter().map(|p| p[1]).sum();
    if periods.is_empty() || !(total > 0.0) {
        f64::NAN
    } else {
        periods.len() as f64 / total
    }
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
            let d = b - crate::analysis::compare::interp(&rx, &ry, *a);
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

