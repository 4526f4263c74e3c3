//! σ between two line probes: `sqrt(mean((q - q_ref)²))` (the paper's Eq. 28 applied to
//! differences, SPEC §6), the reference interpolated linearly onto the probe's points.



use crate::engine::probe::Sample;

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
