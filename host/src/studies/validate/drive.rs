//! Running a scene while sampling it, and the error metrics of the validation cases.
//!
//! [`drive`] steps a scene in `f32` (the product) on the smallest preset world through
//! [`engine::drive`], calls a sampler on snapshots at chosen steps, and never fails on the physics: a blow-up (non-finite values,
//! density <= 0), a world that cannot be built or a time step above the stability limits ends
//! the run and is returned as [`Outcome::failure`], so a validation row can say why.

use anyhow::{anyhow, Result};
use wcsph_core::kernel::eval_f64;
use wcsph_core::StepReport;

use crate::analysis::compare::interp;
use crate::engine::{self, Observer, Policy, Stop};
use crate::scenes::{Kind, Scene};
use crate::engine::sim::{self, Engine, Snapshot, Threads};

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
    let particles = scene.particles.len();
    let res = sim::with_engine::<f32, _, _>(scene, |e| {
        let world_bytes = e.static_bytes();
        let mut sampler = Sampler { at: &at, next: 0, sample: &sample, samples: Vec::new() };
        let policy = Policy {
            end_step: scene.steps,
            dt: scene.params.dt,
            check_dt: !allow_unstable,
            ..Default::default()
        };
        let outcome = {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut sampler];
            engine::drive(e, &scene.params, &Threads::serial(), &policy, None, &mut obs)?
        };
        let failure = match &outcome.stop {
            Stop::Completed => None,
            s @ Stop::RefusedDt { .. } => Some(format!("refused: {s}")),
            s => Some(s.to_string()),
        };
        Ok(Outcome {
            samples: sampler.samples,
            steps: outcome.last.step,
            failure,
            max_penetrations: outcome.stats.max_penetrations,
            max_out_of_domain: outcome.stats.max_out_of_domain,
            wall_seconds: outcome.session_seconds,
            particles,
            world_bytes,
            last: e.snapshot(),
        })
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

/// Calls the sampler on the snapshots at the chosen steps (step 0 before the first step).
struct Sampler<'a, T, F> {
    at: &'a [u64],
    next: usize,
    sample: &'a F,
    samples: Vec<(u64, T)>,
}

impl<T, F: Fn(&Snapshot) -> T> Observer for Sampler<'_, T, F> {
    fn name(&self) -> &'static str {
        "samples"
    }
    fn begin(&mut self, e: &mut dyn Engine, _resumed: bool) -> Result<()> {
        if self.at.first() == Some(&0) {
            self.samples.push((0, (self.sample)(&e.snapshot())));
            self.next = 1;
        }
        Ok(())
    }
    fn step(&mut self, e: &mut dyn Engine, r: &StepReport, _ids: &[u32]) -> Result<()> {
        while self.next < self.at.len() && self.at[self.next] == r.step {
            self.samples.push((r.step, (self.sample)(&e.snapshot())));
            self.next += 1;
        }
        Ok(())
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
pub fn channel_analytic(kind: crate::scenes::gen::Channel, y: f64, t: f64) -> f64 {
    use crate::scenes::gen::morris::*;
    use std::f64::consts::PI;
    match kind {
        crate::scenes::gen::Channel::Couette => {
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
        crate::scenes::gen::Channel::Poiseuille => {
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
