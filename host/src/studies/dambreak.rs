//! The free-surface dam break (Martin & Moyce 1952; Koshizuka & Oka 1996).
//!
//! A water column a wide and 2a high stands against the left wall of a tank 4a wide (walls 6a
//! high, domain 8a) and collapses under gravity. The case is `cases/dam_break.toml`, written by
//! [`case_toml`]: Tait EOS (Eq. 16, γ = 7), Monaghan artificial viscosity, gravity, quintic
//! kernel with h = dx, three layers of wall particles (the kernel support 3h is covered), both
//! wall models selectable with `--wall`.
//!
//! # What the driver does
//!
//! - **Initial state.** A case file cannot express a hydrostatic start, so [`prepare`] sets the
//!   fluid density to the Tait hydrostatic value `ρ = ρ0 (1 + γ g (2a - y)/c²)^(1/γ)` with mass
//!   `ρ dx²` (the particle volumes stay dx²). `wcsph run cases/dam_break.toml` starts from ρ0
//!   instead (a small compression transient, then the same collapse).
//! - **Geometry from the scene.** a = width of the fluid column (extent of the fluid particle
//!   centres + dx), g = -body_force.y, the left wall and the floor at the fluid's lower-left
//!   edge (lowest centre - dx/2). dx is `sqrt(m/ρ)` of the first fluid particle.
//! - **Surge front** z: the largest x among *connected* fluid particles in the floor region
//!   (y - floor < a/2), plus dx/2 (the particle's half-width, so that z = a at t = 0), measured
//!   from the left wall. A fluid particle is connected when at least [`MIN_NEIGHBOURS`] other
//!   fluid particles lie within [`NEIGHBOUR_RADIUS`] dx of it; this ignores isolated spray and
//!   single droplets ahead of the tongue. Z = z/a against T = t sqrt(2g/a).
//! - **Residual column height** η ([`bulk_height`]): the strip within a/10 (at least 4 dx) of
//!   the left wall is cut into rows dx high; η is the height of the first row, from the floor up, that holds
//!   fewer than half the particles of a full row. H = η/(2a) against τ = t sqrt(g/a). The
//!   history also has `H_top`: the largest y among connected fluid particles in the strip, plus
//!   dx/2 — with a film of fluid left clinging to the wall above the column (the collision wall
//!   leaves one) this is the film's top, not the column's.
//! - **Wall pressure** `p_wall`: Shepard interpolation of the fluid pressure at half a spacing
//!   inside the right wall's face, y = 0.2 a, divided by ρ0 g a (no reference; it shows the
//!   impact's noise).
//! - **Errors** against the published series: the simulated history is interpolated linearly at
//!   each reference time; for each series we give the largest and the RMS relative error
//!   |Z_sph - Z_ref|/Z_ref over the reference points with T <= 2.5 (the issue's target: within
//!   5 % on the front up to T = 2.5), and for the column height over τ up to the end of the run.
//! - **Penetrations**: fluid particles outside the container [0, 4a] × [0, 8a] at the end of a
//!   step (through the floor or a side wall), most at any step; out-of-domain particles likewise.
//!
//! Outputs in `--out` (default `out/dambreak`): `dambreak_WALL.csv` (step, t, T, τ, Z, H, ρ range,
//! penetrations), `dambreak_errors.csv`, `dambreak.png` (front and height against the references,
//! every wall model run), `particles_WALL_final.csv`.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;

use crate::engine::output::{self, fmt, write_atomic};
use crate::scenes::{Kind, Scene};
use crate::engine::sim::{self, Snapshot, Threads};

/// A fluid particle with fewer fluid neighbours than this within [`NEIGHBOUR_RADIUS`] dx is
/// spray and does not count for the front or the column height.
pub const MIN_NEIGHBOURS: usize = 3;
/// Radius of the connectivity test, in dx.
pub const NEIGHBOUR_RADIUS: f64 = 2.0;
/// The issue's target: front within 5 % up to this T.
pub const T_TARGET: f64 = 2.5;

/// The dam-break case file for `n` particles across the column (`cases/dam_break.toml` is
/// `case_toml(40)`). a = 1 m, g = 9.81 m/s², tank 4a wide (walls 6a high), dx = h = a/n, c = 10 sqrt(2 g 2a),
/// dt = 0.2 h/c (the CFL limit 0.25 h/(c + |v|) with room for |v| up to c/4), run to τ = 4.5.
pub fn case_toml(n: usize) -> String {
    let a = 1.0f64;
    let g = 9.81f64;
    let dx = a / n as f64;
    let h = dx;
    let c = 10.0 * (2.0 * g * 2.0 * a).sqrt();
    let dt = 0.2 * h / c;
    let tau_end = 4.5;
    let steps = (tau_end / (g / a).sqrt() / dt).ceil() as u64;
    let every = steps / 20;
    let layers = 3.0;
    // walls 6a and domain 8a high, so that the run-up on the far wall stays in the tank and
    // tracked (with 3a walls and a 4a domain, Lennard-Jones run-up splashed out of the domain)
    let (w, top, dom_top) = (4.0 * a, 6.0 * a, 8.0 * a);
    let m = |v: f64| {
        // 10 significant digits, trailing zeros trimmed: exact enough for the whole-number checks
        let s = format!("{v:.9e}");
        let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mant = if mant.contains('.') {
            mant.trim_end_matches('0').trim_end_matches('.')
        } else {
            mant
        };
        format!("{mant}e{exp}")
    };
    let lo = -(layers - 0.5) * dx;
    let dom_lo = -(layers + 3.0) * dx;
    let lj_d = 5.0 * g * 2.0 * a;
    format!(
        r#"# Dam break (Martin & Moyce 1952; Koshizuka & Oka 1996): a water column a wide and 2a high
# against the left wall of a tank 4a wide (walls 6a high) collapses under gravity.
# a = 1 m, g = 9.81 m/s^2, dx = h = a/{n} ({n} x {n2} fluid particles), quintic kernel (support 3h),
# three layers of wall particles at spacing dx outside the container [0, 4a] x [0, 8a]
# (the domain is 8a high so that the run-up on the far wall stays tracked).
# Tait EOS (Eq. 16, gamma = 7), c = 10 sqrt(2 g 2a) (10 x the largest flow speed, the front's
# 2 sqrt(g 2a) ~ 8.9 m/s); Monaghan artificial viscosity alpha = 0.05; continuity density.
# dt = 0.2 h/c: the CFL limit 0.25 h/(c + |v|max) with room for |v| up to c/4.
# {steps} steps = tau {tau_end} (t sqrt(g/a)), T = t sqrt(2g/a) = {t_big:.2}.
# `wcsph dambreak cases/dam_break.toml` starts from a hydrostatic density, measures the surge
# front and the column height and compares them with the references (host/src/studies/dambreak.rs);
# `wcsph run` starts from rho0. Wall models: the paper's collision (r0 = dx, d_p = h) and
# Lennard-Jones with Monaghan's D = 5 g H (H = 2a) and r0 = dx (the walls sit dx/2 outside the
# container, so r0 = dx/2 would act only after a particle has crossed the wall line). For the
# same reason the collision wall's drift guard holds particles dx/2 from the wall particles'
# line (guard = 0.5), on the container's line, not dx/4 (its default), which is past it.
# Generated by wcsph::dambreak::case_toml({n}).
version = 1
name = "dam_break"

[domain]
min = [{dlo}, {dlo}]
max = [{dxmax}, {dymax}]

[fluid]
rho0 = 1000.0
c = {c}
eos = "tait"
gamma = 7
dx = {dx}

[sph]
kernel = "quintic"
h = {h}
density = "continuity"
viscosity = "artificial"
alpha = 0.05
beta = 0.0
body_force = [0.0, {mg}]

[time]
dt = {dt}
steps = {steps}

[wall]
model = "collision"
sources = true
[wall.collision]
r0 = {dx}
d_p = {h}
guard = 0.5
[wall.lennard_jones]
d = {ljd}
r0 = {dx}
n1 = 12
n2 = 4

[container]
min = [0.0, 0.0]
max = [{w}, {dymax}]

[[fluid_block]]         # the column, a x 2a
min = [0.0, 0.0]
max = [{a}, {a2}]

[[wall_box]]            # floor, three layers, under the side walls too
min = [{lo}, {lo}]
max = [{flx}, {fly}]
spacing = {dx}
solid = false

[[wall_box]]            # left wall
min = [{lo}, {half}]
max = [{mhalf}, {wtop}]
spacing = {dx}
solid = false

[[wall_box]]            # right wall
min = [{rlo}, {half}]
max = [{flx}, {wtop}]
spacing = {dx}
solid = false

[output]
every = {every}
"#,
        n = n,
        n2 = 2 * n,
        steps = steps,
        tau_end = tau_end,
        t_big = tau_end * 2f64.sqrt(),
        dlo = m(dom_lo),
        dxmax = m(w - dom_lo),
        dymax = m(dom_top),
        c = m(c),
        dx = m(dx),
        h = m(h),
        mg = m(-g),
        dt = m(dt),
        ljd = m(lj_d),
        w = m(w),
        a = m(a),
        a2 = m(2.0 * a),
        lo = m(lo),
        flx = m(w + (layers - 0.5) * dx),
        fly = m(-0.5 * dx),
        half = m(0.5 * dx),
        mhalf = m(-0.5 * dx),
        wtop = m(top - 0.5 * dx),
        rlo = m(w + 0.5 * dx),
        every = every,
    )
}

/// The dam's dimensions as read from a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Column width a (m).
    pub a: f64,
    /// Gravity (m/s²).
    pub g: f64,
    /// Particle spacing (m).
    pub dx: f64,
    /// x of the left wall (the column's left edge).
    pub x_wall: f64,
    /// y of the floor.
    pub y_floor: f64,
}

impl Geometry {
    /// Reads the geometry from the fluid particles and the body force.
    pub fn of(scene: &Scene) -> Result<Self> {
        let fl: Vec<_> = scene
            .particles
            .iter()
            .filter(|p| p.kind == Kind::Fluid)
            .collect();
        let first = fl
            .first()
            .ok_or_else(|| anyhow!("the scene has no fluid"))?;
        let dx = (first.mass / first.rho).sqrt();
        let (mut x0, mut x1, mut y0) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
        for p in &fl {
            x0 = x0.min(p.x[0]);
            x1 = x1.max(p.x[0]);
            y0 = y0.min(p.x[1]);
        }
        let g = -scene.params.body_force[1];
        anyhow::ensure!(
            g > 0.0,
            "a dam break needs gravity along -y (body_force[1] < 0)"
        );
        Ok(Self {
            a: x1 - x0 + dx,
            g,
            dx,
            x_wall: x0 - 0.5 * dx,
            y_floor: y0 - 0.5 * dx,
        })
    }
    /// T = t sqrt(2g/a).
    pub fn t_front(&self, t: f64) -> f64 {
        t * (2.0 * self.g / self.a).sqrt()
    }
    /// τ = t sqrt(g/a).
    pub fn t_height(&self, t: f64) -> f64 {
        t * (self.g / self.a).sqrt()
    }
}

/// The dam break's geometry; starts the fluid at its hydrostatic density
/// ([`crate::scenes::hydrostatic_start`]) unless the case already does (`[initial]
/// hydrostatic = true`).
pub fn prepare(scene: &mut Scene) -> Result<Geometry> {
    let geo = Geometry::of(scene)?;
    if !scene.hydrostatic {
        crate::scenes::hydrostatic_start(&mut scene.particles, &scene.params, geo.g);
        scene.hydrostatic = true;
    }
    Ok(geo)
}

/// Front Z = z/a and column height H = η/(2a) of a snapshot (see the module docs).
pub fn measure(s: &Snapshot, geo: &Geometry) -> (f64, f64) {
    let idx: Vec<usize> = (0..s.len())
        .filter(|&i| s.kind[i] == Kind::Fluid && s.x[i].is_finite() && s.y[i].is_finite())
        .collect();
    let rad = NEIGHBOUR_RADIUS * geo.dx;
    let cell = rad;
    let (mut xmin, mut ymin) = (f64::INFINITY, f64::INFINITY);
    let (mut xmax, mut ymax) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &i in &idx {
        xmin = xmin.min(s.x[i]);
        ymin = ymin.min(s.y[i]);
        xmax = xmax.max(s.x[i]);
        ymax = ymax.max(s.y[i]);
    }
    if idx.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let nx = (((xmax - xmin) / cell).floor() as usize + 1).min(100_000);
    let ny = (((ymax - ymin) / cell).floor() as usize + 1).min(100_000);
    let key = |i: usize| -> (usize, usize) {
        (
            (((s.x[i] - xmin) / cell).floor() as usize).min(nx - 1),
            (((s.y[i] - ymin) / cell).floor() as usize).min(ny - 1),
        )
    };
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); nx * ny];
    for &i in &idx {
        let (cx, cy) = key(i);
        cells[cy * nx + cx].push(i);
    }
    let connected = |i: usize| -> bool {
        let (cx, cy) = key(i);
        let mut n = 0;
        for yy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for xx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                for &j in &cells[yy * nx + xx] {
                    if j != i {
                        let (rx, ry) = (s.x[i] - s.x[j], s.y[i] - s.y[j]);
                        if rx * rx + ry * ry < rad * rad {
                            n += 1;
                        }
                    }
                }
            }
        }
        n >= MIN_NEIGHBOURS
    };
    let (mut front, mut height) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &i in &idx {
        let (x, y) = (s.x[i] - geo.x_wall, s.y[i] - geo.y_floor);
        let floor = y < 0.5 * geo.a;
        let near_wall = x < 0.1 * geo.a;
        if ((floor && x > front) || (near_wall && y > height)) && connected(i) {
            if floor && x > front {
                front = x;
            }
            if near_wall && y > height {
                height = y;
            }
        }
    }
    (
        (front + 0.5 * geo.dx) / geo.a,
        (height + 0.5 * geo.dx) / (2.0 * geo.a),
    )
}

/// Bulk column height H = η/(2a) of a snapshot: the strip within a/10 (at least 4 dx) of the
/// left wall is cut
/// into rows dx high from the floor; η is the floor distance of the first row holding fewer than
/// half the particles a full row holds (a/10 / dx). A film of fluid left on the wall above the
/// column (one or two particles wide) does not count; the highest connected particle of
/// [`measure`] does count it.
pub fn bulk_height(s: &Snapshot, geo: &Geometry) -> f64 {
    // at least four particles per row, so that one missing particle does not end the column
    let width = (0.1 * geo.a).max(4.0 * geo.dx);
    let full = width / geo.dx;
    let rows = ((4.0 * geo.a / geo.dx).ceil() as usize).max(1);
    let mut count = vec![0usize; rows];
    for i in 0..s.len() {
        if s.kind[i] != Kind::Fluid || !(s.x[i].is_finite() && s.y[i].is_finite()) {
            continue;
        }
        let (x, y) = (s.x[i] - geo.x_wall, s.y[i] - geo.y_floor);
        if (0.0..width).contains(&x) && y >= 0.0 {
            let k = (y / geo.dx).floor() as usize;
            if k < rows {
                count[k] += 1;
            }
        }
    }
    let k = count
        .iter()
        .position(|&c| (c as f64) < 0.5 * full)
        .unwrap_or(rows);
    k as f64 * geo.dx / (2.0 * geo.a)
}

/// Pressure at a point by Shepard interpolation over the fluid particles (NaN with none in reach).
pub fn fluid_pressure_at(
    s: &Snapshot,
    kernel: wcsph_core::KernelKind,
    h: f64,
    x: f64,
    y: f64,
) -> f64 {
    let reach = kernel.support() * h;
    let (mut w, mut p) = (0.0, 0.0);
    for i in 0..s.len() {
        if s.kind[i] != Kind::Fluid || !(s.rho[i] > 0.0) {
            continue;
        }
        let r = ((x - s.x[i]).powi(2) + (y - s.y[i]).powi(2)).sqrt();
        if r < reach {
            let k = wcsph_core::kernel::eval_f64(kernel, r, h).0 * s.mass[i] / s.rho[i];
            w += k;
            p += k * s.p[i];
        }
    }
    if w > 0.0 {
        p / w
    } else {
        f64::NAN
    }
}

/// One sample of the history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Step.
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// T = t sqrt(2g/a).
    pub big_t: f64,
    /// τ = t sqrt(g/a).
    pub tau: f64,
    /// Front z/a.
    pub z: f64,
    /// Column height η/(2a): the bulk height ([`bulk_height`]).
    pub height: f64,
    /// Highest connected fluid particle within a/10 of the wall, /(2a) (a film on the wall
    /// counts).
    pub top: f64,
    /// Pressure on the right wall at y = 0.2 a, /(ρ0 g a) (fluid particles within the support
    /// of the point half a spacing inside the wall's face).
    pub p_wall: f64,
    /// Fluid density range at this step.
    pub rho_min: f64,
    /// Fluid density range at this step.
    pub rho_max: f64,
    /// Penetrated particles at this step.
    pub penetrations: u32,
    /// How far the farthest fluid particle is beyond the container's lines at this step, in
    /// particle spacings (0 when none is outside).
    pub pen_depth: f64,
}

/// A dam-break run.
#[derive(Clone, Debug)]
pub struct DamRun {
    /// Wall model.
    pub wall: String,
    /// Geometry.
    pub geo: Geometry,
    /// History.
    pub samples: Vec<Sample>,
    /// Steps run.
    pub steps: u64,
    /// `None` when completed, else why it stopped.
    pub failure: Option<String>,
    /// Most penetrated fluid particles at any step.
    pub max_penetrations: u32,
    /// The largest [`Sample::pen_depth`] over the samples (spacings).
    pub max_pen_depth: f64,
    /// Most out-of-domain particles at any step.
    pub max_out_of_domain: u32,
    /// Steps whose stability limit fell below dt.
    pub unstable_steps: u64,
    /// Smallest stability limit over the run (s).
    pub min_limit: f64,
    /// Stepping seconds.
    pub wall_seconds: f64,
    /// Particles.
    pub particles: usize,
    /// Final snapshot.
    pub last: Snapshot,
}

/// How far the farthest fluid particle lies beyond the container's lines (the wall lines the
/// penetration count uses: `Barriers::beyond_container`), in spacings `dx`; 0 when every fluid
/// particle is inside, or the scene has no container.
pub fn penetration_depth(s: &Snapshot, scene: &Scene, dx: f64) -> f64 {
    let (b, periodic) = (&scene.params.barriers, scene.params.domain.periodic);
    let depth = (0..s.len())
        .filter(|&i| s.kind[i] == Kind::Fluid)
        .map(|i| b.beyond_container(periodic, s.x[i], s.y[i]))
        .fold(0.0f64, f64::max);
    depth / dx
}

/// Samples the front, the heights and the wall pressure every `every` steps.
struct Sampler<'a> {
    scene: &'a Scene,
    geo: Geometry,
    every: u64,
    run: DamRun,
}

impl Sampler<'_> {
    fn push(&mut self, s: &Snapshot, step: u64, r: Option<&wcsph_core::StepReport>) {
        let geo = &self.geo;
        let (z, top) = measure(s, geo);
        let t = step as f64 * self.scene.params.dt;
        let p = &self.scene.params;
        let x_right = geo.x_wall + 4.0 * geo.a - 0.5 * geo.dx;
        let p_wall = fluid_pressure_at(s, p.kernel, p.h, x_right, geo.y_floor + 0.2 * geo.a)
            / (p.rho0 * geo.g * geo.a);
        self.run.samples.push(Sample {
            step,
            t,
            big_t: geo.t_front(t),
            tau: geo.t_height(t),
            z,
            height: bulk_height(s, geo),
            top,
            p_wall,
            rho_min: r.map_or(f64::NAN, |r| r.rho_min),
            rho_max: r.map_or(f64::NAN, |r| r.rho_max),
            penetrations: r.map_or(0, |r| r.penetrations),
            pen_depth: penetration_depth(s, self.scene, geo.dx),
        });
    }
}

impl crate::engine::Observer for Sampler<'_> {
    fn name(&self) -> &'static str {
        "dambreak"
    }
    fn begin(&mut self, e: &mut dyn crate::engine::sim::Engine, _resumed: bool) -> Result<()> {
        self.push(&e.snapshot(), 0, None);
        Ok(())
    }
    fn step(
        &mut self,
        e: &mut dyn crate::engine::sim::Engine,
        r: &wcsph_core::StepReport,
        _ids: &[u32],
    ) -> Result<()> {
        if r.step.is_multiple_of(self.every) {
            self.push(&e.snapshot(), r.step, Some(r));
        }
        Ok(())
    }
}

/// Runs a prepared scene (see [`prepare`]) for `steps` steps, sampling every `every` steps.
pub fn run_scene(
    scene: &Scene,
    geo: Geometry,
    steps: u64,
    every: u64,
    threads: usize,
) -> Result<DamRun> {
    use crate::engine::{self, observers::Progress, Observer, Policy, Stop};
    let dt = scene.params.dt;
    let every = every.max(1);
    sim::with_engine::<f32, _, _>(scene, |e| {
        let th = Threads::new(threads)?;
        let mut sampler = Sampler {
            scene,
            geo,
            every,
            run: DamRun {
                wall: scene.params.wall.name().to_string(),
                geo,
                samples: Vec::new(),
                steps: 0,
                failure: None,
                max_penetrations: 0,
                max_pen_depth: 0.0,
                max_out_of_domain: 0,
                unstable_steps: 0,
                min_limit: f64::NAN,
                wall_seconds: 0.0,
                particles: scene.particles.len(),
                last: Snapshot::default(),
            },
        };
        let mut progress = Progress::new(steps, true);
        let policy = Policy {
            end_step: steps,
            dt,
            check_dt: true,
            ..Default::default()
        };
        let outcome = {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut sampler, &mut progress];
            engine::drive(e, &scene.params, &th, &policy, None, &mut obs)?
        };
        if let Stop::RefusedDt { .. } = outcome.stop {
            anyhow::bail!("{}", outcome.stop);
        }
        let mut run = sampler.run;
        run.steps = e.step_count();
        run.max_penetrations = outcome.stats.max_penetrations;
        run.max_pen_depth = run.samples.iter().map(|s| s.pen_depth).fold(0.0, f64::max);
        run.max_out_of_domain = outcome.stats.max_out_of_domain;
        run.unstable_steps = outcome.stats.unstable_steps;
        run.min_limit = outcome.stats.limits().min().0;
        run.wall_seconds = outcome.stats.stepping_seconds;
        if !outcome.stop.completed() {
            run.failure = Some(outcome.stop.to_string());
        }
        run.last = e.snapshot();
        Ok(run)
    })
}

/// A reference series: name, (time, value) points.
#[derive(Clone, Debug)]
pub struct RefSeries {
    /// Name.
    pub name: String,
    /// Front (T, Z) or height (τ, H).
    pub front: bool,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// The directory of the reference data (`WCSPH_REFERENCE_DIR`, else `../shared/reference` from
/// the working directory, or the `shared/reference` beside the checkout this was built from).
pub fn reference_dir() -> PathBuf {
    if let Ok(d) = std::env::var("WCSPH_REFERENCE_DIR") {
        return PathBuf::from(d);
    }
    for c in [
        "../shared/reference",
        "../../shared/reference",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/reference"),
    ] {
        let p = PathBuf::from(c);
        if p.join("martin_moyce1952_n2_2_surge_front.csv").exists() {
            return p;
        }
    }
    PathBuf::from("../shared/reference")
}

/// Loads Martin & Moyce (front, height) and Koshizuka & Oka (experiment, MPS).
pub fn references(dir: &Path) -> Result<Vec<RefSeries>> {
    let two = |file: &str| -> Result<Vec<(f64, f64)>> {
        let p = dir.join(file);
        let mut r =
            csv::Reader::from_path(&p).with_context(|| format!("reading {}", p.display()))?;
        let mut v = Vec::new();
        for rec in r.records() {
            let rec = rec?;
            let f = |k: usize| -> Result<f64> {
                Ok(rec
                    .get(k)
                    .ok_or_else(|| anyhow!("short row"))?
                    .trim()
                    .parse()?)
            };
            v.push((f(0)?, f(1)?));
        }
        Ok(v)
    };
    let mut out = vec![
        RefSeries {
            name: "Martin & Moyce front".into(),
            front: true,
            points: two("martin_moyce1952_n2_2_surge_front.csv")?,
        },
        RefSeries {
            name: "Martin & Moyce height".into(),
            front: false,
            points: two("martin_moyce1952_n2_2_column_height.csv")?,
        },
    ];
    let p = dir.join("koshizuka_oka1996_surge_front.csv");
    let mut r = csv::Reader::from_path(&p).with_context(|| format!("reading {}", p.display()))?;
    let (mut ex, mut mps) = (Vec::new(), Vec::new());
    for rec in r.records() {
        let rec = rec?;
        let s = rec.get(0).unwrap_or("").trim().to_string();
        let f = |k: usize| -> Result<f64> {
            Ok(rec
                .get(k)
                .ok_or_else(|| anyhow!("short row"))?
                .trim()
                .parse()?)
        };
        let pt = (f(1)?, f(2)?);
        if s == "experiment" {
            ex.push(pt);
        } else {
            mps.push(pt);
        }
    }
    out.push(RefSeries {
        name: "Koshizuka & Oka experiment".into(),
        front: true,
        points: ex,
    });
    out.push(RefSeries {
        name: "Koshizuka & Oka MPS".into(),
        front: true,
        points: mps,
    });
    Ok(out)
}

/// Linear interpolation of `(x, y)` points (sorted by x) at `x`; NaN outside.
pub fn interp(pts: &[(f64, f64)], x: f64) -> f64 {
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x >= x0 && x <= x1 {
            return if x1 > x0 {
                y0 + (y1 - y0) * (x - x0) / (x1 - x0)
            } else {
                y0
            };
        }
    }
    f64::NAN
}

/// Error of a run against one reference series.
#[derive(Clone, Debug)]
pub struct RefError {
    /// Wall model.
    pub wall: String,
    /// Reference.
    pub reference: String,
    /// Time range used (T or τ, upper end).
    pub up_to: f64,
    /// Points compared.
    pub points: usize,
    /// Largest |rel. error|.
    pub max_rel: f64,
    /// The reference's time (T or τ) of that largest error (NaN without points).
    pub max_at: f64,
    /// RMS rel. error.
    pub rms_rel: f64,
    /// Mean signed rel. error (positive: SPH ahead / higher).
    pub mean_rel: f64,
}

/// Errors of a run against the references: fronts up to T = [`T_TARGET`] and the heights up to
/// the run's end; also the fronts up to the run's end or until the front reaches the far wall
/// (Z < 3.9), whichever is first.
pub fn errors(run: &DamRun, refs: &[RefSeries]) -> Vec<RefError> {
    let front: Vec<(f64, f64)> = run.samples.iter().map(|s| (s.big_t, s.z)).collect();
    let height: Vec<(f64, f64)> = run.samples.iter().map(|s| (s.tau, s.height)).collect();
    let mut out = Vec::new();
    let mut one = |r: &RefSeries, up_to: f64, label: &str| {
        let sim = if r.front { &front } else { &height };
        let at: Vec<(f64, f64)> = r
            .points
            .iter()
            .filter(|p| p.0 <= up_to + 1e-9 && p.0 > 0.0)
            .map(|p| (p.0, (interp(sim, p.0) - p.1) / p.1))
            .filter(|e| e.1.is_finite())
            .collect();
        let errs: Vec<f64> = at.iter().map(|e| e.1).collect();
        // the largest error and where it is (the first of equals, in the reference's order)
        let worst = at.iter().fold(None::<(f64, f64)>, |m, e| match m {
            Some(b) if b.1.abs() >= e.1.abs() => Some(b),
            _ => Some(*e),
        });
        let n = errs.len();
        let nf = n.max(1) as f64;
        out.push(RefError {
            wall: run.wall.clone(),
            reference: format!("{}{label}", r.name),
            up_to,
            points: n,
            max_rel: worst.map_or(f64::NAN, |e| e.1.abs()),
            max_at: worst.map_or(f64::NAN, |e| e.0),
            rms_rel: if n == 0 {
                f64::NAN
            } else {
                (errs.iter().map(|e| e * e).sum::<f64>() / nf).sqrt()
            },
            mean_rel: if n == 0 {
                f64::NAN
            } else {
                errs.iter().sum::<f64>() / nf
            },
        });
    };
    let t_last = run.samples.last().map_or(0.0, |s| s.big_t);
    let t_wall = run
        .samples
        .iter()
        .find(|s| s.z >= 3.9)
        .map_or(t_last, |s| s.big_t);
    let tau_last = run.samples.last().map_or(0.0, |s| s.tau);
    for r in refs {
        if r.front {
            one(r, T_TARGET.min(t_last), "");
            one(r, t_wall.min(t_last), " (all T before the far wall)");
        } else {
            one(r, tau_last, "");
        }
    }
    out
}

/// Writes the history CSV.
pub fn write_history(path: &Path, run: &DamRun) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "step",
            "t",
            "T",
            "tau",
            "Z",
            "H",
            "H_top",
            "p_wall",
            "rho_min",
            "rho_max",
            "penetrations",
            "pen_depth_dx",
        ])?;
        for s in &run.samples {
            c.write_record([
                s.step.to_string(),
                fmt(s.t),
                fmt(s.big_t),
                fmt(s.tau),
                fmt(s.z),
                fmt(s.height),
                fmt(s.top),
                fmt(s.p_wall),
                fmt(s.rho_min),
                fmt(s.rho_max),
                s.penetrations.to_string(),
                fmt(s.pen_depth),
            ])?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Writes the error table.
pub fn write_errors(path: &Path, errs: &[RefError]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "wall",
            "reference",
            "up_to",
            "points",
            "max_rel",
            "max_at",
            "rms_rel",
            "mean_rel",
        ])?;
        for e in errs {
            c.write_record([
                e.wall.clone(),
                e.reference.clone(),
                fmt(e.up_to),
                e.points.to_string(),
                fmt(e.max_rel),
                fmt(e.max_at),
                fmt(e.rms_rel),
                fmt(e.mean_rel),
            ])?;
        }
        c.flush()?;
        Ok(())
    })
}

// ---------------------------------------------------------------- figure

fn perr<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e}")
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;


/// Text at scale 1 ([`crate::plot::text`]).
fn text(area: &Area, s: &str, x: i32, y: i32, color: &RGBColor) -> Result<()> {
    crate::plot::text(area, s, x, y, 1, color, false)
}

struct Panel {
    px: (i32, i32, i32, i32),
    x: (f64, f64),
    y: (f64, f64),
}

impl Panel {
    fn at(&self, x: f64, y: f64) -> (i32, i32) {
        let (l, t, r, b) = self.px;
        let fx = (x - self.x.0) / (self.x.1 - self.x.0);
        let fy = (y - self.y.0) / (self.y.1 - self.y.0);
        (
            (l as f64 + fx * (r - l) as f64).round() as i32,
            (b as f64 - fy * (b - t) as f64).round() as i32,
        )
    }
    fn inside(&self, x: f64, y: f64) -> bool {
        x.is_finite()
            && y.is_finite()
            && x >= self.x.0
            && x <= self.x.1
            && y >= self.y.0
            && y <= self.y.1
    }
    fn frame(
        &self,
        area: &Area,
        title: &str,
        xl: &str,
        yl: &str,
        xt: &[f64],
        yt: &[f64],
    ) -> Result<()> {
        let (l, t, r, b) = self.px;
        let black = RGBColor(0, 0, 0);
        let grey = RGBColor(225, 225, 225);
        for &v in xt {
            let (x, _) = self.at(v, self.y.0);
            area.draw(&PathElement::new(vec![(x, t), (x, b)], grey))
                .map_err(perr)?;
            let s = format!("{v}");
            text(area, &s, x - crate::plot::text_width(&s, 1) / 2, b + 6, &black)?;
        }
        for &v in yt {
            let (_, y) = self.at(self.x.0, v);
            area.draw(&PathElement::new(vec![(l, y), (r, y)], grey))
                .map_err(perr)?;
            let s = format!("{v}");
            text(area, &s, l - 8 - crate::plot::text_width(&s, 1), y - crate::plot::LINE / 2, &black)?;
        }
        area.draw(&Rectangle::new([(l, t), (r, b)], black))
            .map_err(perr)?;
        text(area, title, l, t - 16, &black)?;
        text(area, xl, (l + r) / 2 - crate::plot::text_width(xl, 1) / 2, b + 22, &black)?;
        text(area, yl, l - 40, t - 4, &black)?;
        Ok(())
    }
}

const COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];

/// Draws the front and the column height of the runs against the references.
pub fn plot(path: &Path, runs: &[DamRun], refs: &[RefSeries]) -> Result<()> {
    let root = BitMapBackend::new(path, (1200, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(perr)?;
    let left = Panel {
        px: (60, 50, 560, 480),
        x: (0.0, 3.5),
        y: (1.0, 4.2),
    };
    let right = Panel {
        px: (660, 50, 1160, 480),
        x: (0.0, 5.0),
        y: (0.0, 1.05),
    };
    left.frame(
        &root,
        "surge front Z = z/a vs T = t sqrt(2g/a)",
        "T",
        "",
        &[0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5],
        &[1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0],
    )?;
    right.frame(
        &root,
        "column height H = eta/(2a) vs tau = t sqrt(g/a)",
        "tau",
        "",
        &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
        &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
    )?;
    let mut legend: Vec<(String, RGBColor, bool)> = Vec::new();
    for (k, r) in refs.iter().enumerate() {
        let panel = if r.front { &left } else { &right };
        let col = match k {
            0 | 1 => RGBColor(0, 0, 0),
            2 => RGBColor(130, 130, 130),
            _ => RGBColor(255, 127, 14),
        };
        let mps = r.name.contains("MPS");
        for p in &r.points {
            if panel.inside(p.0, p.1) {
                let c = panel.at(p.0, p.1);
                if mps {
                    root.draw(&Cross::new(c, 4, col.stroke_width(1)))
                        .map_err(perr)?;
                } else {
                    root.draw(&Circle::new(c, 4, col.filled())).map_err(perr)?;
                }
            }
        }
        if k != 1 {
            legend.push((r.name.replace(" front", ""), col, false));
        }
    }
    for (k, run) in runs.iter().enumerate() {
        let col = COLORS[k % COLORS.len()];
        let f: Vec<(i32, i32)> = run
            .samples
            .iter()
            .filter(|s| left.inside(s.big_t, s.z))
            .map(|s| left.at(s.big_t, s.z))
            .collect();
        let h: Vec<(i32, i32)> = run
            .samples
            .iter()
            .filter(|s| right.inside(s.tau, s.height))
            .map(|s| right.at(s.tau, s.height))
            .collect();
        if f.len() > 1 {
            root.draw(&PathElement::new(f, col.stroke_width(2)))
                .map_err(perr)?;
        }
        if h.len() > 1 {
            root.draw(&PathElement::new(h, col.stroke_width(2)))
                .map_err(perr)?;
        }
        legend.push((format!("SPH, {} wall", run.wall), col, true));
    }
    for (k, (name, col, line)) in legend.iter().enumerate() {
        let (x, y) = (80, 70 + 16 * k as i32);
        if *line {
            root.draw(&PathElement::new(
                vec![(x, y + 4), (x + 20, y + 4)],
                col.stroke_width(2),
            ))
            .map_err(perr)?;
        } else {
            root.draw(&Circle::new((x + 10, y + 4), 4, col.filled()))
                .map_err(perr)?;
        }
        text(&root, name, x + 28, y, &RGBColor(0, 0, 0))?;
    }
    root.present().map_err(perr)?;
    Ok(())
}

// ---------------------------------------------------------------- command

/// Loads the case (with the `sets`, each `KEY=VALUE`, applied), prepares and runs it with
/// each wall model; writes the outputs.
pub fn run_case(
    case: &Path,
    sets: &[String],
    walls: &[String],
    out: &Path,
    tau_end: Option<f64>,
    threads: usize,
) -> Result<(Vec<DamRun>, Vec<RefError>)> {
    let base = crate::scenes::overrides::load(case, sets)?;
    let refs = references(&reference_dir())?;
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut runs = Vec::new();
    let mut errs = Vec::new();
    for w in walls {
        let mut scene = base.clone();
        scene
            .set_wall(w)
            .map_err(anyhow::Error::msg)
            .context("--wall")?;
        let geo = prepare(&mut scene)?;
        let steps = match tau_end {
            Some(t) => ((t / (geo.g / geo.a).sqrt()) / scene.params.dt).ceil() as u64,
            None => scene.steps,
        };
        // a sample every ΔT ≈ 0.01
        let every = ((0.01 / (2.0 * geo.g / geo.a).sqrt()) / scene.params.dt)
            .round()
            .max(1.0) as u64;
        let run = run_scene(&scene, geo, steps, every, threads)?;
        write_history(&out.join(format!("dambreak_{}.csv", run.wall)), &run)?;
        output::write_particles(
            &out.join(format!("particles_{}_final.csv", run.wall)),
            &run.last,
        )?;
        errs.extend(errors(&run, &refs));
        runs.push(run);
    }
    write_errors(&out.join("dambreak_errors.csv"), &errs)?;
    plot(&out.join("dambreak.png"), &runs, &refs)?;
    Ok((runs, errs))
}

/// Prints the runs and the errors.
pub fn print(runs: &[DamRun], errs: &[RefError]) {
    for r in runs {
        let last = r.samples.last();
        println!(
            "{:>14}: {} particles, {} steps (tau {:.2}), {:.1} s ({:.2e} particle-steps/s); {}; penetrations max {} (deepest sampled {:.3} dx beyond the wall line), out of domain max {}; steps above the stability limit {} (smallest limit {:.3e} s)",
            r.wall,
            r.particles,
            r.steps,
            last.map_or(0.0, |s| s.tau),
            r.wall_seconds,
            r.particles as f64 * r.steps as f64 / r.wall_seconds.max(1e-9),
            r.failure.as_deref().unwrap_or("completed"),
            r.max_penetrations,
            r.max_pen_depth,
            r.max_out_of_domain,
            r.unstable_steps,
            r.min_limit
        );
    }
    println!(
        "{:<14} {:<50} {:>6} {:>4} {:>8} {:>6} {:>8} {:>8}",
        "wall", "reference", "up to", "pts", "max rel", "at", "rms rel", "mean"
    );
    for e in errs {
        println!(
            "{:<14} {:<50} {:>6.2} {:>4} {:>7.1}% {:>6.2} {:>7.1}% {:>+7.1}%",
            e.wall,
            e.reference,
            e.up_to,
            e.points,
            100.0 * e.max_rel,
            e.max_at,
            100.0 * e.rms_rel,
            100.0 * e.mean_rel
        );
    }
}

/// Plots the wall pressure histories `p_wall` of `runs` against τ.
pub fn plot_pressure(path: &Path, runs: &[DamRun]) -> Result<()> {
    use crate::plot::{line_chart, Mark, Series, PALETTE};
    let series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(k, r)| Series {
            label: format!("{} (a/{:.0})", r.wall, r.geo.a / r.geo.dx),
            points: r.samples.iter().map(|s| (s.tau, s.p_wall)).collect(),
            mark: Mark::Line,
            color: PALETTE[k % PALETTE.len()],
        })
        .collect();
    line_chart(
        path,
        "dam break: pressure on the right wall at y = 0.2 a",
        "tau = t sqrt(g/a)",
        "p / (rho0 g a)",
        &series,
        (false, false),
    )
}

