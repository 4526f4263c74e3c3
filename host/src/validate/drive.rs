//! Running a scene while sampling it, and the error metrics of the validation cases.
//!
//! [`drive`] steps a scene in `f32` (the product) on the smallest preset world, calls a sampler
//! on snapshots at chosen steps, and never fails on the physics: a blow-up (non-finite values,
//! density <= 0), a world that cannot be built or a time step above the stability limits ends
//! the run and is returned as [`Outcome::failure`], so a validation row can say why.

use std::time::Instant;

use anyhow::{anyhow, Result};
use wcsph_core::kernel::eval_f64;

use crate::compare::interp;
use crate::run::check_dt;
use crate::scene::{Kind, Scene};
use crate::sim::{self, Snapshot};

/// What a driven run did.
#[derive(Clone, Debug, Default)]
pub struct Outcome<T> {
    /// `(step, sampler output)` for each sampled step reached.
    pub samples: Vec<(u64, T)>,
    /// Steps run.
    pub steps: u64,
    /// `None` when the run completed, else why it stopped.
    pub failure: Option<String>,
    /// Most penetrated fluid particles at any step.
    pub max_penetrations: u32,
    /// Most out-of-domain fluid particles at any step.
    pub max_out_of_domain: u32,
    /// Wall-clock seconds of the stepping loop (sampling excluded).
    pub wall_seconds: f64,
    /// Particles in the scene.
    pub particles: usize,
    /// Static memory of the world used (bytes).
    pub world_bytes: usize,
    /// The final snapshot (empty if the world could not be built).
    pub last: Snapshot,
}

impl<T> Outcome<T> {
    /// `None` on success, else the reason with the step it happened at.
    pub fn ok(&self) -> bool {
        self.failure.is_none()
    }
}

/// Steps `scene` for `scene.steps` steps, calling `sample` at each step in `at` (0 = initial
/// state). Stops early on a blow-up. Errors only on what is not physics (a thread that cannot
/// start). A time step above a stability limit of the initial state is refused (a failed
/// outcome); [`drive_opts`] can run it anyway.
pub fn drive<T, F>(scene: &Scene, at: &[u64], sample: F) -> Result<Outcome<T>>
where
    T: Send,
    F: Fn(&Snapshot) -> T + Send + Sync,
{
    drive_opts(scene, at, false, sample)
}

/// [`drive`], with `allow_unstable` running a time step above the initial stability limits.
pub fn drive_opts<T, F>(
    scene: &Scene,
    at: &[u64],
    allow_unstable: bool,
    sample: F,
) -> Result<Outcome<T>>
where
    T: Send,
    F: Fn(&Snapshot) -> T + Send + Sync,
{
    let mut at: Vec<u64> = at.iter().copied().filter(|&s| s <= scene.steps).collect();
    at.sort_unstable();
    at.dedup();
    let dt = scene.params.dt;
    let particles = scene.particles.len();
    let res = sim::with_engine::<f32, _, _>(scene, |e| {
        let mut o = Outcome::<T> {
            samples: Vec::new(),
            steps: 0,
            failure: None,
            max_penetrations: 0,
            max_out_of_domain: 0,
            wall_seconds: 0.0,
            particles,
            world_bytes: e.static_bytes(),
            last: Snapshot::default(),
        };
        let lim = e.initial_limits().map_err(|err| anyhow!("{err}"))?;
        if let (Err(err), false) = (check_dt(dt, &lim), allow_unstable) {
            o.failure = Some(format!("refused: {err:#}"));
            o.last = e.snapshot();
            return Ok(o);
        }
        let mut next = 0usize;
        if at.first() == Some(&0) {
            o.samples.push((0, sample(&e.snapshot())));
            next = 1;
        }
        for _ in 0..scene.steps {
            let t0 = Instant::now();
            let r = match e.step() {
                Ok(r) => r,
                Err(err) => {
                    o.failure = Some(format!("stopped at step {}: {err}", o.steps + 1));
                    break;
                }
            };
            o.wall_seconds += t0.elapsed().as_secs_f64();
            o.steps = r.step;
            o.max_penetrations = o.max_penetrations.max(r.penetrations);
            o.max_out_of_domain = o.max_out_of_domain.max(r.out_of_domain);
            if r.non_finite > 0 {
                o.failure = Some(format!(
                    "blew up at step {}: {} non-finite values",
                    r.step, r.non_finite
                ));
                break;
            }
            if r.nonpositive_density > 0 {
                o.failure = Some(format!(
                    "blew up at step {}: {} particles at density <= 0",
                    r.step, r.nonpositive_density
                ));
                break;
            }
            while next < at.len() && at[next] == r.step {
                o.samples.push((r.step, sample(&e.snapshot())));
                next += 1;
            }
        }
        o.last = e.snapshot();
        Ok(o)
    });
    match res {
        Ok(o) => Ok(o),
        Err(err) => Ok(Outcome {
            samples: Vec::new(),
            steps: 0,
            failure: Some(format!("could not run: {err:#}")),
            max_penetrations: 0,
            max_out_of_domain: 0,
            wall_seconds: 0.0,
            particles,
            world_bytes: 0,
            last: Snapshot::default(),
        }),
    }
}

/// Shepard (kernel-normalised) interpolation of `(vx, vy, p)` at a point over the fluid
/// particles only (wall particles carry the prescribed wall state, e.g. `p = EOS(ρ0)`).
pub fn fluid_interp(snap: &Snapshot, scene: &Scene, x: f64, y: f64) -> [f64; 3] {
    let (kind, h) = (scene.params.kernel, scene.params.h);
    let reach = kind.support() * h;
    let mut a = [0.0f64; 4];
    for j in 0..snap.len() {
        if snap.kind[j] != Kind::Fluid || !(snap.rho[j] > 0.0) {
            continue;
        }
        let (rx, ry) = (x - snap.x[j], y - snap.y[j]);
        let r = (rx * rx + ry * ry).sqrt();
        if r >= reach {
            continue;
        }
        let w = eval_f64(kind, r, h).0 * snap.mass[j] / snap.rho[j];
        a[0] += w;
        a[1] += w * snap.vx[j];
        a[2] += w * snap.vy[j];
        a[3] += w * snap.p[j];
    }
    if a[0] > 0.0 {
        [a[1] / a[0], a[2] / a[0], a[3] / a[0]]
    } else {
        [f64::NAN; 3]
    }
}

/// Velocity of a cavity centreline at given positions, by Shepard interpolation over fluid and
/// wall particles (as the line probes do): `u(y)` on `x = L/2` when `vertical`, else `v(x)` on
/// `y = L/2`; positions and the result in units of `L` and `U`.
pub fn centreline(
    snap: &Snapshot,
    scene: &Scene,
    l: f64,
    u: f64,
    vertical: bool,
    at: &[f64],
) -> Vec<f64> {
    let (kind, h) = (scene.params.kernel, scene.params.h);
    let reach = kind.support() * h;
    at.iter()
        .map(|&s| {
            let (x, y) = if vertical {
                (0.5 * l, s * l)
            } else {
                (s * l, 0.5 * l)
            };
            let mut a = [0.0f64; 2];
            for j in 0..snap.len() {
                if !(snap.rho[j] > 0.0) {
                    continue;
                }
                let (rx, ry) = (x - snap.x[j], y - snap.y[j]);
                let r = (rx * rx + ry * ry).sqrt();
                if r >= reach {
                    continue;
                }
                let w = eval_f64(kind, r, h).0 * snap.mass[j] / snap.rho[j];
                a[0] += w;
                a[1] += w * if vertical { snap.vx[j] } else { snap.vy[j] };
            }
            if a[0] > 0.0 {
                a[1] / a[0] / u
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// σ = sqrt(mean((a - b)²)) (SPEC §6); NaN if any value is not finite or the sets are empty.
pub fn sigma(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || a.len() != b.len() {
        return f64::NAN;
    }
    let s: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (s / a.len() as f64).sqrt()
}

/// Element-wise mean of equally long profiles.
pub fn mean_profile(ps: &[Vec<f64>]) -> Vec<f64> {
    let Some(first) = ps.first() else {
        return Vec::new();
    };
    (0..first.len())
        .map(|k| ps.iter().map(|p| p[k]).sum::<f64>() / ps.len() as f64)
        .collect()
}

/// Ghia, Ghia & Shin (1982) Re = 100 tables: `(coordinate, value)` for u on x = 0.5 and v on
/// y = 0.5, the 15 interior points of each (wall points dropped), in increasing coordinate.
pub fn ghia() -> Result<(Vec<(f64, f64)>, Vec<(f64, f64)>)> {
    fn table(text: &str) -> Result<Vec<(f64, f64)>> {
        let mut rows = Vec::new();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        for rec in r.records() {
            let rec = rec?;
            let g = |k: usize| -> Result<f64> {
                Ok(rec
                    .get(k)
                    .ok_or_else(|| anyhow!("short Ghia row"))?
                    .trim()
                    .parse()?)
            };
            let (pos, val) = (g(2)?, g(3)?);
            if pos > 0.0 && pos < 1.0 {
                rows.push((pos, val));
            }
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(rows)
    }
    let dir = reference_dir();
    let read = |name: &str| -> Result<String> {
        let p = dir.join(name);
        std::fs::read_to_string(&p).map_err(|e| {
            anyhow!(
                "reading {}: {e} (set WCSPH_REFERENCE to the reference folder)",
                p.display()
            )
        })
    };
    Ok((
        table(&read("ghia1982_re100_u.csv")?)?,
        table(&read("ghia1982_re100_v.csv")?)?,
    ))
}

/// The folder of the published reference data: `$WCSPH_REFERENCE`, or `../shared/reference`
/// beside the repository this binary was built from.
pub fn reference_dir() -> std::path::PathBuf {
    match std::env::var_os("WCSPH_REFERENCE") {
        Some(d) => d.into(),
        None => std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference"),
    }
}

/// Analytic start-up velocity of the Morris et al. channel flows (reference/README.md) at
/// height `y` and time `t`, series summed to 200 terms.
pub fn channel_analytic(kind: super::gen::Channel, y: f64, t: f64) -> f64 {
    use super::gen::morris::*;
    use std::f64::consts::PI;
    match kind {
        super::gen::Channel::Couette => {
            let mut v = V0 * y / L;
            for n in 1..=200 {
                let nf = n as f64;
                let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
                v += 2.0 * V0 / (nf * PI)
                    * sign
                    * (nf * PI * y / L).sin()
                    * (-NU * nf * nf * PI * PI * t / (L * L)).exp();
            }
            v
        }
        super::gen::Channel::Poiseuille => {
            let mut v = F / (2.0 * NU) * y * (L - y);
            for n in 0..200 {
                let m = (2 * n + 1) as f64;
                v -= 4.0 * F * L * L / (NU * PI.powi(3) * m.powi(3))
                    * (m * PI * y / L).sin()
                    * (-m * m * PI * PI * NU * t / (L * L)).exp();
            }
            v
        }
    }
}

/// Relative L2 error of the fluid particles' x velocity against `exact(y)`:
/// `sqrt(Σ (vx_i - exact(y_i))² / Σ exact(y_i)²)`.
pub fn l2_relative(snap: &Snapshot, exact: impl Fn(f64) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..snap.len() {
        if snap.kind[i] != Kind::Fluid {
            continue;
        }
        let e = exact(snap.y[i]);
        num += (snap.vx[i] - e) * (snap.vx[i] - e);
        den += e * e;
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::NAN
    }
}

/// Neighbour pairs `(i fluid, j any, j != i)` within the kernel support, minimum image on
/// periodic axes: the pair interactions of one step's sums. Brute force, for reports only.
pub fn fluid_pairs(snap: &Snapshot, scene: &Scene) -> u64 {
    let p = &scene.params;
    let s2 = p.support() * p.support();
    let per = p.domain.periodic;
    let len = [
        p.domain.bounds.max[0] - p.domain.bounds.min[0],
        p.domain.bounds.max[1] - p.domain.bounds.min[1],
    ];
    let wrap = |d: f64, a: usize| {
        if per[a] {
            d - len[a] * (d / len[a]).round()
        } else {
            d
        }
    };
    let mut pairs = 0u64;
    for i in 0..snap.len() {
        if snap.kind[i] != Kind::Fluid {
            continue;
        }
        for j in 0..snap.len() {
            if j == i {
                continue;
            }
            let dx = wrap(snap.x[i] - snap.x[j], 0);
            let dy = wrap(snap.y[i] - snap.y[j], 1);
            if dx * dx + dy * dy < s2 {
                pairs += 1;
            }
        }
    }
    pairs
}

/// Linear interpolation helper re-exported for the cases.
pub fn lerp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    interp(xs, ys, x)
}
