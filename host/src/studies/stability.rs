//! Hard cases (`wcsph stability`, `wcsph validate --suite stability`) for the wall models.
//!
//! Each case runs with each wall model (collision, Lennard-Jones) in `f32` and reports whether
//! the run stays bounded, the most penetrated particles at any step, the particles lost (most
//! outside the grid domain at any step), an energy drift, the fluid density range over the run
//! and what "stable" means for that case, numerically. A blow-up (non-finite values or density
//! <= 0, which the core reports and the host stops on) is a row, never an abort.
//!
//! Energy: `E = Σ ½ m |v|² - Σ m F·x` (kinetic plus the potential of the body force F) over the
//! fluid, from snapshots. Its drift is `(E_end - E_0)/E_ref` for the free cases and
//! `(E_end - E_half)/E_ref` for the lid-driven cavities (where the lid feeds energy in, the
//! second half of a settled run should not drift), with `E_ref = max(|E_0|, ½ M U²)`, M the fluid
//! mass and U the case's reference speed (lid, jet or front speed).
//!
//! | case | scene | stable means |
//! |---|---|---|
//! | `cavity-long` | `cases/cavity_paper.toml` (the paper set-up) and `cases/cavity_liu.toml`, 160 000 steps (quick: 4 000) | all steps run, 0 penetrations, 0 lost, ρ within ±5 % of ρ0, max speed ≤ 2U |
//! | `jet` | 8 × 8 block at speed V = 0.1, 0.25, 0.5, 1.0 c head-on into the left wall of a closed box (3 wall layers), dt = 0.125 h/c, so V = c puts dt at the CFL limit 0.25 h/(c + V) | bounded, 0 penetrations, 0 lost, no energy gain (E_max ≤ 1.01 E_0) |
//! | `corner` | 8 × 8 block in the corner of a box with the paper's single wall layer on the wall lines (the corner particle at (dx/2, dx/2) is within r0 of three wall particles), moving into the corner at 0.1 c and 0.5 c | as `jet` |
//! | `cavity-re1000` | `cases/cavity_liu.toml` geometry with ν = U L/1000, dt = 2.5e-4 (0.44 × CFL), t = 10 L/U (quick: 2 L/U) | all steps, 0 penetrations, 0 lost, ρ ±5 %, max speed ≤ 2U |
//! | `dt-0.9` | the coarse dam break (a/20) to T = 2.5 and `cases/cavity_liu.toml` to t = 0.15 s, each at dt = 0.9 × the initial stability limit | bounded, 0 penetrations, 0 lost, no energy gain (E_end ≤ E_0 + 1 % E_ref); dam break also ρ within ±10 % |
//! | `coincident` | a wall particle placed at δ = 0, 1e-6, 1e-3, 0.1 dx from a fluid particle inside a resting block (closed box) | a clear error (the run stops naming the step), or bounded: completed, finite, max speed ≤ c, 0 lost |
//!
//! The scenes of `jet`, `corner` and `coincident` are built in natural units (dx = h = 1,
//! ρ0 = 1, c = 10), Tait EOS (γ = 7), artificial viscosity α = 0.1, quintic kernel; wall models
//! with r0 = dx, d_p = h (collision) and D = V² (Lennard-Jones, Monaghan's "square of the
//! largest velocity"). The case parser refuses overlapping particles, so the `coincident` scene
//! adds its wall particle to the parsed [`Scene`] directly.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use serde::Serialize;

use crate::scenes::case;
use crate::engine::output::{fmt, write_atomic};
use crate::scenes::{Kind, ParticleSpec, Scene};
use crate::engine::{self, Observer, Policy};
use crate::engine::sim::{self, Engine, Snapshot, Threads};
use wcsph_core::StepReport;

/// One row of the stability table.
#[derive(Clone, Debug, Serialize)]
pub struct StabilityRow {
    /// Case.
    pub case: String,
    /// Variant (speed, geometry, offset).
    pub variant: String,
    /// Wall model.
    pub wall: String,
    /// Steps run.
    pub steps: u64,
    /// Steps planned.
    pub planned: u64,
    /// No non-finite values and no density <= 0 over the steps run.
    pub bounded: bool,
    /// Most penetrated fluid particles at any step.
    pub penetrations: u32,
    /// Most particles outside the grid domain at any step (lost).
    pub lost: u32,
    /// Energy drift (see the module docs).
    pub energy_drift: f64,
    /// Smallest fluid density over the run / ρ0.
    pub rho_min: f64,
    /// Largest fluid density over the run / ρ0.
    pub rho_max: f64,
    /// Largest fluid speed over the run / the case's reference speed.
    pub max_speed: f64,
    /// Most coincident (r = 0) fluid–wall pairs skipped at any step.
    pub coincident_pairs: u32,
    /// What stable means here.
    pub criterion: String,
    /// Whether the criterion holds.
    pub stable: bool,
    /// The blow-up or refusal, if any.
    pub note: String,
    /// Seconds of stepping.
    pub seconds: f64,
}

/// What a stability run measured.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Steps run.
    pub steps: u64,
    /// Planned.
    pub planned: u64,
    /// Why it stopped early.
    pub failure: Option<String>,
    /// Whether it stopped on non-finite values or density <= 0.
    pub blew_up: bool,
    /// Most penetrations.
    pub max_pen: u32,
    /// Most out of domain.
    pub max_ood: u32,
    /// Density range over the run.
    pub rho_min: f64,
    /// Density range over the run.
    pub rho_max: f64,
    /// Largest speed over the run.
    pub max_speed: f64,
    /// Most coincident pairs.
    pub coincident: u32,
    /// Energy at the start, at half the planned steps (or the end if earlier), at the end.
    pub e0: f64,
    /// Energy at half the planned steps.
    pub e_half: f64,
    /// Energy at the end.
    pub e_end: f64,
    /// Largest energy over the sampled snapshots.
    pub e_max: f64,
    /// Fluid mass.
    pub mass: f64,
    /// Steps with a stability limit below dt.
    pub unstable_steps: u64,
    /// Seconds.
    pub seconds: f64,
    /// Final snapshot.
    pub last: Snapshot,
}

/// Kinetic plus body-force potential energy of the fluid.
pub fn energy(s: &Snapshot, f: [f64; 2]) -> (f64, f64) {
    let (mut e, mut m) = (0.0, 0.0);
    for i in 0..s.len() {
        if s.kind[i] == Kind::Fluid {
            e += 0.5 * s.mass[i] * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i])
                - s.mass[i] * (f[0] * s.x[i] + f[1] * s.y[i]);
            m += s.mass[i];
        }
    }
    (e, m)
}

/// Samples the fluid energy every `every` steps and at half the planned steps.
struct EnergyWatch {
    force: [f64; 2],
    every: u64,
    half: u64,
    e_max: f64,
    e_half: f64,
}

impl Observer for EnergyWatch {
    fn name(&self) -> &'static str {
        "energy"
    }
    fn step(&mut self, e: &mut dyn Engine, r: &StepReport, _ids: &[u32]) -> Result<()> {
        if r.step.is_multiple_of(self.every) || r.step == self.half {
            let (en, _) = energy(&e.snapshot(), self.force);
            self.e_max = self.e_max.max(en);
            if r.step == self.half {
                self.e_half = en;
            }
        }
        Ok(())
    }
}

/// Steps a scene for `scene.steps` steps (f32, serial) through [`engine::drive`], no dt
/// check, sampling the energy every `scene.steps / 50` steps. Errors only when the world
/// cannot be built.
pub fn drive(scene: &Scene) -> Result<Stats> {
    let f = scene.params.body_force;
    let planned = scene.steps;
    sim::with_engine::<f32, _, _>(scene, |e| {
        let (e0, mass) = energy(&e.snapshot(), f);
        let mut watch =
            EnergyWatch { force: f, every: (planned / 50).max(1), half: planned / 2, e_max: e0, e_half: f64::NAN };
        let policy = Policy { end_step: planned, dt: scene.params.dt, ..Default::default() };
        let outcome = {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut watch];
            engine::drive(e, &scene.params, &Threads::serial(), &policy, None, &mut obs)?
        };
        let s = &outcome.stats;
        let last = e.snapshot();
        let e_end = energy(&last, f).0;
        Ok(Stats {
            steps: outcome.last.step,
            planned,
            failure: (!outcome.stop.completed()).then(|| outcome.stop.to_string()),
            blew_up: outcome.stop.blew_up(),
            max_pen: s.max_penetrations,
            max_ood: s.max_out_of_domain,
            rho_min: s.rho_range[0],
            rho_max: s.rho_range[1],
            max_speed: s.max_speed,
            coincident: s.max_coincident_pairs,
            e0,
            e_half: if watch.e_half.is_nan() { e_end } else { watch.e_half },
            e_end,
            e_max: watch.e_max.max(e_end),
            mass,
            unstable_steps: s.unstable_steps,
            seconds: outcome.session_seconds,
            last,
        })
    })
}

/// How a case judges a run.
#[derive(Clone, Copy, Debug)]
enum Judge {
    /// All steps, 0 penetrations, 0 lost, ρ within ±tol, max speed ≤ k U; drift over the second half.
    Driven { rho_tol: f64, speed: f64 },
    /// Bounded, 0 penetrations, 0 lost, E_max ≤ E_0 + 1 % E_ref (no energy gain); optional ρ tol.
    Free { rho_tol: Option<f64> },
    /// A clear error, or completed, finite, max speed ≤ c, 0 lost.
    Singular { c: f64 },
}

fn row(case: &str, variant: &str, scene: &Scene, u_ref: f64, judge: Judge) -> Result<StabilityRow> {
    let st = drive(scene)?;
    let rho0 = scene.params.rho0;
    let e_ref = st.e0.abs().max(0.5 * st.mass * u_ref * u_ref);
    let bounded = !st.blew_up;
    let completed = st.failure.is_none() && st.steps == st.planned;
    let (rmin, rmax) = (st.rho_min / rho0, st.rho_max / rho0);
    let (drift, criterion, stable) = match judge {
        Judge::Driven { rho_tol, speed } => {
            let drift = (st.e_end - st.e_half) / e_ref;
            let ok = completed
                && st.max_pen == 0
                && st.max_ood == 0
                && rmin >= 1.0 - rho_tol
                && rmax <= 1.0 + rho_tol
                && st.max_speed <= speed * u_ref;
            (
                drift,
                format!(
                    "all steps, 0 pen., 0 lost, rho within +-{:.0}%, |v| <= {speed}U",
                    100.0 * rho_tol
                ),
                ok,
            )
        }
        Judge::Free { rho_tol } => {
            let drift = (st.e_end - st.e0) / e_ref;
            let gain = (st.e_max - st.e0) / e_ref;
            let rho_ok = rho_tol.is_none_or(|t| rmin >= 1.0 - t && rmax <= 1.0 + t);
            let ok = completed && st.max_pen == 0 && st.max_ood == 0 && gain <= 0.01 && rho_ok;
            let c = match rho_tol {
                Some(t) => format!(
                    "all steps, 0 pen., 0 lost, E gain <= 1%, rho within +-{:.0}%",
                    100.0 * t
                ),
                None => "all steps, 0 pen., 0 lost, E gain <= 1%".to_string(),
            };
            (drift, c, ok)
        }
        Judge::Singular { c } => {
            let drift = (st.e_end - st.e0) / e_ref;
            let clear_error = st.failure.as_deref().is_some_and(|f| f.contains("at step"));
            let ok = clear_error || (completed && st.max_ood == 0 && st.max_speed <= c);
            (
                drift,
                "a clear error, or all steps with |v| <= c and 0 lost".to_string(),
                ok,
            )
        }
    };
    Ok(StabilityRow {
        case: case.into(),
        variant: variant.into(),
        wall: scene.params.wall.name().into(),
        steps: st.steps,
        planned: st.planned,
        bounded,
        penetrations: st.max_pen,
        lost: st.max_ood,
        energy_drift: drift,
        rho_min: rmin,
        rho_max: rmax,
        max_speed: st.max_speed / u_ref,
        coincident_pairs: st.coincident,
        criterion,
        stable,
        note: st.failure.unwrap_or_default(),
        seconds: st.seconds,
    })
}

const WALLS: [&str; 2] = ["collision", "lennard-jones"];

fn load(rel: &str) -> Result<Scene> {
    let p = repo_path(rel);
    case::load(&p)
}

/// A repository file: relative to the current directory, else to this crate's parent.
fn repo_path(rel: &str) -> PathBuf {
    let here = PathBuf::from(rel);
    if here.exists() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

// ---------------------------------------------------------------- scenes

/// A closed box `[0, w] × [0, ht]` (natural units, dx = h = 1, ρ0 = 1, c = 10) with a fluid block
/// `[x0, x1] × [y0, y1]` at velocity `v`. `paper_walls`: one layer of wall particles on the wall
/// lines at spacing dx (the paper's cavity); else three layers outside, the first dx/2 out.
#[allow(clippy::too_many_arguments)]
pub fn box_toml(
    w: f64,
    ht: f64,
    block: [f64; 4],
    v: [f64; 2],
    paper_walls: bool,
    lj_d: f64,
    dt: f64,
    steps: u64,
) -> String {
    let mut s = String::new();
    let c: f64 = 10.0;
    let _ = write!(
        s,
        r#"version = 1
name = "stability_box"
[domain]
min = [-6.0, -6.0]
max = [{dxm}, {dym}]
[fluid]
rho0 = 1.0
c = {c}
eos = "tait"
gamma = 7
dx = 1.0
[sph]
kernel = "quintic"
h = 1.0
density = "continuity"
viscosity = "artificial"
alpha = 0.1
[time]
dt = {dt:e}
steps = {steps}
[wall]
model = "collision"
[wall.collision]
r0 = 1.0
d_p = 1.0
[wall.lennard_jones]
d = {lj_d:e}
r0 = 1.0
[container]
min = [0.0, 0.0]
max = [{w}, {ht}]
[[fluid_block]]
min = [{x0}, {y0}]
max = [{x1}, {y1}]
velocity = [{vx:e}, {vy:e}]
"#,
        dxm = w + 6.0,
        dym = ht + 6.0,
        x0 = block[0],
        y0 = block[1],
        x1 = block[2],
        y1 = block[3],
        vx = v[0],
        vy = v[1],
    );
    if paper_walls {
        for (from, to, ends) in [
            ([0.0, 0.0], [w, 0.0], "both"),
            ([0.0, ht], [w, ht], "both"),
            ([0.0, 0.0], [0.0, ht], "none"),
            ([w, 0.0], [w, ht], "none"),
        ] {
            let _ = write!(
                s,
                "[[wall_line]]\nfrom = [{}, {}]\nto = [{}, {}]\nspacing = 1.0\nendpoints = \"{ends}\"\n",
                from[0], from[1], to[0], to[1]
            );
        }
    } else {
        for (lo, hi) in [
            ([-2.5, -2.5], [w + 2.5, -0.5]),
            ([-2.5, ht + 0.5], [w + 2.5, ht + 2.5]),
            ([-2.5, 0.5], [-0.5, ht - 0.5]),
            ([w + 0.5, 0.5], [w + 2.5, ht - 0.5]),
        ] {
            let _ = write!(
                s,
                "[[wall_box]]\nmin = [{}, {}]\nmax = [{}, {}]\nspacing = 1.0\nsolid = false\n",
                lo[0], lo[1], hi[0], hi[1]
            );
        }
    }
    s
}

fn parse(text: &str, what: &str) -> Result<Scene> {
    Ok(case::parse(text, what)?)
}

fn with_wall(mut s: Scene, wall: &str) -> Result<Scene> {
    s.set_wall(wall).map_err(anyhow::Error::msg)?;
    Ok(s)
}

// ---------------------------------------------------------------- cases

fn cavity_long(quick: bool) -> Result<Vec<StabilityRow>> {
    let steps = if quick { 4_000 } else { 160_000 };
    let mut rows = Vec::new();
    for (file, label) in [
        ("cases/cavity_paper.toml", "paper set-up"),
        ("cases/cavity_liu.toml", "Liu & Liu"),
    ] {
        let base = load(file)?;
        for w in WALLS {
            let mut s = with_wall(base.clone(), w)?;
            s.steps = steps;
            let u = s.u_ref;
            rows.push(row(
                "cavity-long",
                label,
                &s,
                u,
                Judge::Driven {
                    rho_tol: 0.05,
                    speed: 2.0,
                },
            )?);
        }
    }
    Ok(rows)
}

fn jet(_quick: bool) -> Result<Vec<StabilityRow>> {
    let c: f64 = 10.0;
    let dt = 0.125 / c;
    let mut rows = Vec::new();
    for frac in [0.1, 0.25, 0.5, 1.0] {
        let v = frac * c;
        // block 8 × 8 starting 2 dx from the left wall; impact, compression and rebound
        let t_end = 24.0 / v + 4.0;
        let steps = (t_end / dt).ceil() as u64;
        let text = box_toml(
            40.0,
            28.0,
            [2.0, 10.0, 10.0, 18.0],
            [-v, 0.0],
            false,
            v * v,
            dt,
            steps,
        );
        let base = parse(&text, "generated jet case")?;
        for w in WALLS {
            rows.push(row(
                "jet",
                &format!("V = {frac} c"),
                &with_wall(base.clone(), w)?,
                v,
                Judge::Free { rho_tol: None },
            )?);
        }
    }
    Ok(rows)
}

fn corner(_quick: bool) -> Result<Vec<StabilityRow>> {
    let c: f64 = 10.0;
    let dt = 0.125 / c;
    let mut rows = Vec::new();
    for frac in [0.1, 0.5] {
        let u = frac * c;
        let t_end = 30.0 / u + 4.0;
        let steps = (t_end / dt).ceil() as u64;
        let d = -u / 2f64.sqrt();
        let text = box_toml(
            20.0,
            20.0,
            [0.0, 0.0, 8.0, 8.0],
            [d, d],
            true,
            u * u,
            dt,
            steps,
        );
        let base = parse(&text, "generated corner case")?;
        for w in WALLS {
            rows.push(row(
                "corner",
                &format!("U = {frac} c into the corner"),
                &with_wall(base.clone(), w)?,
                u,
                Judge::Free { rho_tol: None },
            )?);
        }
    }
    Ok(rows)
}

fn cavity_re1000(quick: bool) -> Result<Vec<StabilityRow>> {
    let base = load("cases/cavity_liu.toml")?;
    let (l, u) = (1e-3, base.u_ref);
    let mut rows = Vec::new();
    for w in WALLS {
        let mut s = with_wall(base.clone(), w)?;
        s.params.nu = u * l / 1000.0;
        s.params.dt = 2.5e-4;
        let t_end = if quick { 2.0 } else { 10.0 } * l / u;
        s.steps = (t_end / s.params.dt).round() as u64;
        rows.push(row(
            "cavity-re1000",
            &format!("Liu & Liu geometry, t = {:.0} L/U", t_end * u / l),
            &s,
            u,
            Judge::Driven {
                rho_tol: 0.05,
                speed: 2.0,
            },
        )?);
    }
    Ok(rows)
}

fn dt_09(_quick: bool) -> Result<Vec<StabilityRow>> {
    let mut rows = Vec::new();
    // coarse dam break at 0.9 × the initial CFL limit 0.25 h/c
    let db = parse(&crate::studies::dambreak::case_toml(20), "generated dam break a/20")?;
    for w in WALLS {
        let mut s = with_wall(db.clone(), w)?;
        let geo = crate::studies::dambreak::prepare(&mut s)?;
        let lim = sim::with_engine::<f32, _, _>(&s, |e| {
            e.initial_limits().map_err(|err| anyhow!("{err}"))
        })?;
        s.params.dt = 0.9 * lim.min().0;
        let t_end = 2.5 / (2.0 * geo.g / geo.a).sqrt();
        s.steps = (t_end / s.params.dt).ceil() as u64;
        let u_front = 2.0 * (geo.g * 2.0 * geo.a).sqrt();
        rows.push(row(
            "dt-0.9",
            "dam break a/20 to T = 2.5",
            &s,
            u_front,
            Judge::Free { rho_tol: Some(0.1) },
        )?);
    }
    let cav = load("cases/cavity_liu.toml")?;
    for w in WALLS {
        let mut s = with_wall(cav.clone(), w)?;
        let lim = sim::with_engine::<f32, _, _>(&s, |e| {
            e.initial_limits().map_err(|err| anyhow!("{err}"))
        })?;
        s.params.dt = 0.9 * lim.min().0;
        s.steps = (0.15 / s.params.dt).ceil() as u64;
        let u = s.u_ref;
        rows.push(row(
            "dt-0.9",
            "Liu & Liu cavity to t = 0.15 s",
            &s,
            u,
            Judge::Driven {
                rho_tol: 0.05,
                speed: 2.0,
            },
        )?);
    }
    Ok(rows)
}

/// The `coincident` scene: a resting 10 × 10 block in a closed box, plus a wall particle `delta`
/// (in dx) to the right of the fluid particle nearest the block's centre.
pub fn coincident_scene(delta: f64, wall: &str, steps: u64) -> Result<Scene> {
    let c: f64 = 10.0;
    let dt = 0.125 / c;
    let text = box_toml(
        20.0,
        20.0,
        [5.0, 5.0, 15.0, 15.0],
        [0.0, 0.0],
        false,
        (0.1 * c) * (0.1 * c),
        dt,
        steps,
    );
    let mut s = with_wall(parse(&text, "generated coincident case")?, wall)?;
    let k = s
        .particles
        .iter()
        .position(|p| {
            p.kind == Kind::Fluid && (p.x[0] - 9.5).abs() < 1e-9 && (p.x[1] - 9.5).abs() < 1e-9
        })
        .ok_or_else(|| anyhow!("no fluid particle at (9.5, 9.5)"))?;
    let f = s.particles[k];
    s.particles.push(ParticleSpec {
        kind: Kind::Wall,
        x: [f.x[0] + delta, f.x[1]],
        v: [0.0, 0.0],
        rho: s.params.rho0,
        mass: f.mass,
    });
    Ok(s)
}

fn coincident(_quick: bool) -> Result<Vec<StabilityRow>> {
    let mut rows = Vec::new();
    for delta in [0.0, 1e-6, 1e-3, 0.1] {
        for w in WALLS {
            let s = coincident_scene(delta, w, 800)?;
            rows.push(row(
                "coincident",
                &format!("delta = {delta:e} dx"),
                &s,
                1.0,
                Judge::Singular { c: 10.0 },
            )?);
        }
    }
    Ok(rows)
}

/// The cases in order: name and function.
type CaseFn = fn(bool) -> Result<Vec<StabilityRow>>;
/// Every case of the suite.
pub const CASES: [(&str, CaseFn); 6] = [
    ("cavity-long", cavity_long),
    ("jet", jet),
    ("corner", corner),
    ("cavity-re1000", cavity_re1000),
    ("dt-0.9", dt_09),
    ("coincident", coincident),
];

/// Runs the suite (or the named cases), writes `stability.csv` to `out`, returns the rows.
pub fn run_cases(out: &Path, quick: bool, only: &[String]) -> Result<Vec<StabilityRow>> {
    for o in only {
        anyhow::ensure!(
            CASES.iter().any(|(n, _)| n == o),
            "unknown stability case `{o}` (known: {})",
            CASES.map(|c| c.0).join(", ")
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut rows = Vec::new();
    for (name, f) in CASES {
        if only.is_empty() || only.iter().any(|o| o == name) {
            rows.extend(f(quick).with_context(|| format!("stability case {name}"))?);
            write_csv(&out.join("stability.csv"), &rows)?;
        }
    }
    Ok(rows)
}

/// Runs the whole suite (the entry point for `wcsph validate --suite stability`).
pub fn run_suite(out: &Path, quick: bool) -> Result<Vec<StabilityRow>> {
    run_cases(out, quick, &[])
}

/// Writes the rows as CSV.
pub fn write_csv(path: &Path, rows: &[StabilityRow]) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "case",
            "variant",
            "wall",
            "steps",
            "planned",
            "bounded",
            "penetrations",
            "lost",
            "energy_drift",
            "rho_min",
            "rho_max",
            "max_speed_over_u",
            "coincident_pairs",
            "criterion",
            "stable",
            "note",
            "seconds",
        ])?;
        for r in rows {
            c.write_record([
                r.case.clone(),
                r.variant.clone(),
                r.wall.clone(),
                r.steps.to_string(),
                r.planned.to_string(),
                r.bounded.to_string(),
                r.penetrations.to_string(),
                r.lost.to_string(),
                fmt(r.energy_drift),
                fmt(r.rho_min),
                fmt(r.rho_max),
                fmt(r.max_speed),
                r.coincident_pairs.to_string(),
                r.criterion.clone(),
                r.stable.to_string(),
                r.note.clone(),
                fmt(r.seconds),
            ])?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Prints the table.
pub fn print_table(rows: &[StabilityRow]) {
    println!(
        "{:<14} {:<34} {:<13} {:>15} {:>7} {:>5} {:>5} {:>9} {:>15} {:>9} {:>6}  note",
        "case",
        "variant",
        "wall",
        "steps",
        "bounded",
        "pen.",
        "lost",
        "E drift",
        "rho/rho0",
        "|v|max/U",
        "stable"
    );
    for r in rows {
        println!(
            "{:<14} {:<34} {:<13} {:>15} {:>7} {:>5} {:>5} {:>+9.2e} {:>15} {:>9.3} {:>6}  {}",
            r.case,
            r.variant,
            r.wall,
            format!("{}/{}", r.steps, r.planned),
            if r.bounded { "yes" } else { "NO" },
            r.penetrations,
            r.lost,
            r.energy_drift,
            format!("{:.3}..{:.3}", r.rho_min, r.rho_max),
            r.max_speed,
            if r.stable { "yes" } else { "NO" },
            r.note
        );
    }
}

/// Runs the stability cases (`cases`, or all) and prints their table and criteria.
pub fn suite(out: &Path, quick: bool, cases: &[String]) -> Result<()> {
    let rows = run_cases(out, quick, cases)?;
    print_table(&rows);
    println!("criteria:");
    let mut seen = Vec::new();
    for r in &rows {
        if !seen.contains(&(&r.case, &r.criterion)) {
            println!("  {:<14} {}", r.case, r.criterion);
            seen.push((&r.case, &r.criterion));
        }
    }
    println!("table in {}", out.join("stability.csv").display());
    Ok(())
}
