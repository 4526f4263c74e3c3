//! Where each wall model starts to let a particle through.
//!
//! For every wall model and parameter point, a lone fluid particle is sent at a wall of
//! particles at spacing `s` (the `walls` scenes: walls not SPH sources, no viscosity, Tait EOS,
//! so the wall model is the only force) and the critical approach speed is bisected on a log
//! scale: the largest speed `u dt/h` at which it does not cross the wall line. Scenes:
//! - a straight wall, the particle aimed at the midpoint between two wall particles (the
//!   weakest point of the row) at 0°, 30° and 60° from the normal;
//! - the concave corner of a box, the particle aimed diagonally at the corner.
//!
//! Models: the collision model (literal form) over `r0/h` and `d_p/h`, Lennard-Jones (12, 4)
//! over `D dt²/h²` and `r0/s`. The time step is the third dimension: each point runs at the
//! base step `dt` (the paper's cavity: `h = 2.5e-5 m`, `dt = 5e-5 s`) times 0.25, 0.5 and 1,
//! with the physical parameters fixed (so `D dt²/h²` scales with the square of the factor; the
//! LJ grid is given at factor 1). In units of `h` and `dt` the collision model has no
//! dt-dependence at all (its impulse is a fraction of the velocity per step), so its critical
//! speed is a fixed number of `h/dt`; the LJ barrier is an energy, so its critical speed is a
//! fixed number of m/s while the step resolves the potential. The table shows both.
//!
//! Each row has a continuum prediction next to it (fuzz/README.md, "The penetration
//! envelope"): for the collision model the damper takes `Δv = -F v` per step and keeps the
//! direction of `v`, so a particle stops before the line iff `|u| < ∫ F ds` along its straight
//! path through the range (the stopping length `Λ` of the fuzz envelope for the head-on case);
//! for Lennard-Jones the normal kinetic energy against the weakest point of the wall line,
//! `½ (u cos θ)² = Φ_min` (exact for the head-on case: `½ u² = 2 φ(s/2)` while `r0 <= 1.5 s`).
//!
//! Outputs in `--out`: `envelope.csv`, `envelope_collision.png`, `envelope_lj.png`.

use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use wcsph_core::{CollisionForm, Eos, KernelKind, Real, Viscosity};

use crate::plot;
use crate::scenes::walls::{
    lj_potential, min_image, periods, world_of, Geometry, Model, Spec, WallScene,
};

/// Smoothing length of the runs (m): the paper's cavity.
pub const H: f64 = 2.5e-5;
/// Base time step (m): the paper's cavity.
pub const DT: f64 = 5e-5;
/// Bisection range of the speed `u dt/h`.
pub const SPEED_RANGE: (f64, f64) = (1e-4, 4.0);
/// The bisection stops when the bracket's ratio is at most this.
pub const BRACKET: f64 = 1.002;
/// The particle starts this far (units of h) outside the model's range.
const GAP: f64 = 0.01;

/// A wall model at one parameter point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Point {
    /// Collision: `r0/h`, `d_p/h`, the form.
    Collision {
        /// `r0/h`.
        r0: f64,
        /// `d_p/h`.
        dp: f64,
        /// Impulse (approaching pairs) or literal acceleration (every pair).
        #[serde(with = "crate::studies::shard::form")]
        form: CollisionForm,
    },
    /// Lennard-Jones (12, 4): `r0/s` and `D dt²/h²` at the base step.
    LennardJones {
        /// `r0/s`.
        r0_s: f64,
        /// `D dt²/h²` at `dt` factor 1.
        d: f64,
    },
}

/// Where the particle is sent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// The midpoint between two particles of a straight wall, at this angle (degrees) from the
    /// normal.
    Straight(f64),
    /// The concave corner of a box, along the diagonal.
    Corner,
}

impl Target {
    /// Name in the CSV.
    pub fn name(&self) -> &'static str {
        match self {
            Target::Straight(_) => "straight",
            Target::Corner => "corner",
        }
    }

    /// Angle of the approach from the wall normal (degrees; 45 for the corner).
    pub fn angle(&self) -> f64 {
        match *self {
            Target::Straight(a) => a,
            Target::Corner => 45.0,
        }
    }

    /// Title of a panel.
    pub fn title(&self) -> String {
        match *self {
            Target::Straight(a) => format!("straight wall, {a:.0} deg"),
            Target::Corner => "corner, diagonal".into(),
        }
    }
}

/// The sweep's grid.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Collision `r0/h`.
    pub col_r0: Vec<f64>,
    /// Collision `d_p/h`.
    pub col_dp: Vec<f64>,
    /// LJ `r0/s`.
    pub lj_r0_s: Vec<f64>,
    /// LJ `D dt²/h²` at the base step.
    pub lj_d: Vec<f64>,
    /// Targets.
    pub targets: Vec<Target>,
    /// Time-step factors.
    pub dt: Vec<f64>,
    /// The collision wall's form.
    pub col_form: CollisionForm,
}

impl Grid {
    /// The full grid (minutes).
    pub fn full() -> Grid {
        Grid {
            col_r0: vec![0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0],
            col_dp: vec![0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0],
            lj_r0_s: vec![0.5, 0.55, 0.6, 0.75, 1.0, 1.25, 1.5],
            lj_d: vec![1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 4e-2, 1e-1],
            targets: vec![
                Target::Straight(0.0),
                Target::Straight(30.0),
                Target::Straight(60.0),
                Target::Corner,
            ],
            dt: vec![0.25, 0.5, 1.0],
            col_form: CollisionForm::Impulse,
        }
    }

    /// The quick grid (seconds).
    pub fn quick() -> Grid {
        Grid {
            col_r0: vec![0.75, 1.0, 2.0],
            col_dp: vec![0.5, 1.0, 2.0],
            lj_r0_s: vec![0.5, 0.75, 1.5],
            lj_d: vec![1e-4, 1e-3, 1e-2],
            dt: vec![0.5, 1.0],
            ..Grid::full()
        }
    }

    /// Every (point, target, dt factor), collision first, in the order of the CSV.
    pub fn cases(&self) -> Vec<(Point, Target, f64)> {
        let mut points = Vec::new();
        for &r0 in &self.col_r0 {
            for &dp in &self.col_dp {
                points.push(Point::Collision { r0, dp, form: self.col_form });
            }
        }
        for &r0_s in &self.lj_r0_s {
            for &d in &self.lj_d {
                points.push(Point::LennardJones { r0_s, d });
            }
        }
        let mut out = Vec::new();
        for p in points {
            for &t in &self.targets {
                for &k in &self.dt {
                    out.push((p, t, k));
                }
            }
        }
        out
    }
}

/// How a bisection ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// The critical speed is inside the range, to [`BRACKET`].
    Bracketed,
    /// The particle crosses at the lowest speed tried.
    Below,
    /// The particle is stopped at the highest speed tried.
    Above,
}

impl Status {
    /// Name in the CSV.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Bracketed => "bracketed",
            Status::Below => "below",
            Status::Above => "above",
        }
    }
}

/// One row of the result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// Model and parameters.
    pub point: Point,
    /// Target.
    pub target: Target,
    /// Time-step factor.
    #[serde(with = "crate::studies::shard::float")]
    pub dt_factor: f64,
    /// Wall spacing `s/h`.
    #[serde(with = "crate::studies::shard::float")]
    pub s: f64,
    /// Range of the model `r0/h` (capped at the kernel support, as the scenes do).
    #[serde(with = "crate::studies::shard::float")]
    pub r0_h: f64,
    /// `D dt²/h²` at this step (LJ).
    #[serde(with = "crate::studies::shard::float")]
    pub d_here: f64,
    /// Critical speed `u dt/h` (0 when [`Status::Below`], the top of the range when
    /// [`Status::Above`]).
    #[serde(with = "crate::studies::shard::float")]
    pub u_crit: f64,
    /// How the bisection ended.
    pub status: Status,
    /// No speed of the scan above `u_crit` was held (see [`critical`]).
    pub monotone: bool,
    /// The continuum prediction `u dt/h` (see the module doc).
    #[serde(with = "crate::studies::shard::float")]
    pub theory: f64,
    /// Collision: the largest summed factor on the path (0 for LJ).
    #[serde(with = "crate::studies::shard::float")]
    pub f_max: f64,
    /// LJ: the barrier `Φ_min dt²/h²` (0 for collision).
    #[serde(with = "crate::studies::shard::float")]
    pub phi_min: f64,
}

impl Row {
    /// The model's name in the CSV.
    pub fn model(&self) -> &'static str {
        match self.point {
            Point::Collision { .. } => "collision",
            Point::LennardJones { .. } => "lennard-jones",
        }
    }

    /// The critical speed in m/s.
    pub fn u_crit_si(&self) -> f64 {
        self.u_crit * H / (self.dt_factor * DT)
    }
}

/// The scene with the particle sent at `target` at speed `u dt/h`.
pub fn spec(point: Point, target: Target, dt_factor: f64, s: f64, double: bool, u: f64) -> Spec {
    let kernel = KernelKind::Quintic;
    let sup = kernel.support();
    let model = match point {
        Point::Collision { r0, dp, form } => Model::Collision {
            r0,
            dp,
            approach_only: form == CollisionForm::Impulse,
            form,
        },
        Point::LennardJones { r0_s, d } => Model::LennardJones {
            r0: r0_s * s,
            d: d * dt_factor * dt_factor,
            n1: 12,
            n2: 4,
        },
    };
    let range = range_of(point, s).min(sup);
    let start = range + GAP;
    let geometry = match target {
        Target::Straight(_) => Geometry::Straight { layers: 0 },
        Target::Corner => Geometry::Corner { layers: 0 },
    };
    let mut sp = Spec {
        geometry,
        s,
        model,
        sources: false,
        kernel,
        eos: Eos::Tait { gamma: 7 },
        viscosity: Viscosity::None,
        cfl: 0.01,
        body: [0.0, 0.0],
        steps: 0,
        scale: (H, dt_factor * DT),
        double,
        fluid: Vec::new(),
    };
    let (pos, vel) = match target {
        Target::Straight(deg) => {
            let (sn, c) = deg.to_radians().sin_cos();
            let period = sp.scene().params.domain.bounds.max[0] / H;
            let x = (0.5 * s - start * sn / c).rem_euclid(period);
            ([x / period, start], [u * sn, -u * c])
        }
        Target::Corner => {
            let c = std::f64::consts::FRAC_1_SQRT_2;
            ([start, start], [-u * c, -u * c])
        }
    };
    sp.fluid.push((pos, vel));
    sp
}

/// The model's range `r0/h`.
fn range_of(point: Point, s: f64) -> f64 {
    match point {
        Point::Collision { r0, .. } => r0,
        Point::LennardJones { r0_s, .. } => r0_s * s,
    }
}

/// Whether the particle of `sp` crosses the wall line. A run ends at the first penetration
/// (or non-finite value: counted as crossing), when the particle has left the range moving
/// away from the wall, when it has been at rest (below 1e-3 of its initial speed) for 50
/// steps, or after the steps it needs to cross the range four times at its initial normal
/// speed (then it was held).
pub fn crosses(sp: &Spec) -> bool {
    let sc = sp.scene();
    let r = if sp.double {
        crosses_in::<f64>(sp, &sc)
    } else {
        crosses_in::<f32>(sp, &sc)
    };
    // a scene the world refuses has no result; the sweep's scenes are all built to fit
    r.unwrap_or(true)
}

fn crosses_in<R: Real>(sp: &Spec, sc: &WallScene) -> Option<bool> {
    let mut w = world_of::<R>(sc)?;
    let i = sc.walls.len();
    let (h, dt) = sp.scale;
    let vs = h / dt;
    let (pos, vel) = sp.fluid[0];
    let u0 = vel[0].hypot(vel[1]);
    let range = sc.params.wall.range() / h;
    let corner = matches!(sp.geometry, Geometry::Corner { .. });
    let normal = if corner { -vel[0].min(vel[1]) } else { -vel[1] };
    let top = if corner { pos[0].min(pos[1]) } else { pos[1] };
    let steps = 200 + (4.0 * (top + range) / normal).ceil().min(1e7) as u64;
    let mut rest = 0;
    for _ in 0..steps {
        let r = w.step().ok()?;
        if r.penetrations > 0 || r.non_finite > 0 {
            return Some(true);
        }
        let (x, y) = (w.x()[i].to_f64() / h, w.y()[i].to_f64() / h);
        let (vx, vy) = (w.vx()[i].to_f64() / vs, w.vy()[i].to_f64() / vs);
        let (dist, away) = if corner {
            (x.min(y), vx >= 0.0 && vy >= 0.0)
        } else {
            (y, vy >= 0.0)
        };
        if dist > range && away {
            return Some(false);
        }
        if vx.hypot(vy) < 1e-3 * u0 {
            rest += 1;
            if rest >= 50 {
                return Some(false);
            }
        } else {
            rest = 0;
        }
    }
    Some(false)
}

/// Speeds of the scan that precedes the bisection: log-spaced over [`SPEED_RANGE`].
pub const SCAN: usize = 48;

/// The critical speed `u dt/h`: where penetration starts. A scan of [`SCAN`] log-spaced
/// speeds over [`SPEED_RANGE`] finds the slowest that crosses; a log bisection between it and
/// the scan's speed below refines that to [`BRACKET`]. The result is the largest speed found
/// below which no tried speed crosses, and whether some faster scan speed was held again
/// (penetration is not monotone in the speed there: which speeds cross then depends on where
/// the steps land relative to the wall particles).
pub fn critical(f: impl Fn(f64) -> bool) -> (f64, Status, bool) {
    let (lo0, hi0) = SPEED_RANGE;
    let speeds: Vec<f64> = (0..SCAN)
        .map(|k| lo0 * (hi0 / lo0).powf(k as f64 / (SCAN - 1) as f64))
        .collect();
    let crossed: Vec<bool> = speeds.iter().map(|&u| f(u)).collect();
    let Some(first) = crossed.iter().position(|&c| c) else {
        return (hi0, Status::Above, true);
    };
    let monotone = crossed[first..].iter().all(|&c| c);
    if first == 0 {
        return (0.0, Status::Below, monotone);
    }
    let (mut lo, mut hi) = (speeds[first - 1], speeds[first]);
    while hi / lo > BRACKET {
        let mid = (lo * hi).sqrt();
        if f(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    ((lo * hi).sqrt(), Status::Bracketed, monotone)
}

/// Wall particles of a scene in units of h, and the x period in h (0: none).
fn walls_in_h(sc: &WallScene) -> (Vec<[f64; 2]>, f64) {
    let w = sc.walls.iter().map(|q| [q.x[0] / sc.h, q.x[1] / sc.h]).collect();
    (w, periods(&sc.params)[0] / sc.h)
}

/// Sum over wall particles of `f(r)` at `p` (units of h), minimum image in x.
fn wall_sum(walls: &[[f64; 2]], period: f64, p: [f64; 2], f: impl Fn(f64) -> f64) -> f64 {
    walls
        .iter()
        .map(|q| {
            let dx = min_image(p[0] - q[0], period);
            f((dx * dx + (p[1] - q[1]).powi(2)).sqrt())
        })
        .sum()
}

/// The continuum prediction and its diagnostic for a case: collision `(∫ F ds, F_max)` along
/// the straight path from the start to the wall line; LJ `(√(2 Φ_min) / cos θ, Φ_min)` with
/// `Φ_min` the smallest summed potential on the wall line (the straight wall's row, or the
/// corner box's bottom row within `side/2` of the corner).
pub fn theory(point: Point, target: Target, dt_factor: f64, s: f64) -> (f64, f64) {
    let sp = spec(point, target, dt_factor, s, true, 1.0);
    let sc = sp.scene();
    let (walls, period) = walls_in_h(&sc);
    let range = sc.params.wall.range() / sc.h;
    match sp.model {
        Model::Collision { dp, .. } => {
            let (p0, v) = sp.fluid[0];
            let start = match target {
                Target::Straight(_) => [p0[0] * period, p0[1]],
                Target::Corner => p0,
            };
            // the path ends on the wall line: y = 0 (straight), the corner (diagonal)
            let t_end = match target {
                Target::Straight(_) => start[1] / -v[1],
                Target::Corner => start[0] / -v[0],
            };
            let n = 4000;
            let len = t_end * v[0].hypot(v[1]);
            let (mut integral, mut fmax) = (0.0, 0.0f64);
            for k in 0..n {
                let t = (k as f64 + 0.5) / n as f64 * t_end;
                let p = [start[0] + t * v[0], start[1] + t * v[1]];
                let f = wall_sum(&walls, period, p, |r| {
                    if r < range {
                        1.0 / (1.0 + 5.0 * r * r / (dp * dp))
                    } else {
                        0.0
                    }
                });
                integral += f * len / n as f64;
                fmax = fmax.max(f);
            }
            (integral, fmax)
        }
        Model::LennardJones { r0, d, n1, n2 } => {
            let r0 = r0.min(range);
            let (from, to) = match target {
                Target::Straight(_) => (0.0, period),
                Target::Corner => {
                    let side = walls.iter().map(|q| q[0]).fold(0.0, f64::max);
                    (0.0, 0.5 * side)
                }
            };
            let n = 2000;
            let mut phi_min = f64::INFINITY;
            for k in 0..=n {
                let x = from + (to - from) * k as f64 / n as f64;
                let phi = wall_sum(&walls, period, [x, 0.0], |r| {
                    if r > 0.0 {
                        lj_potential(r, r0, d, n1, n2)
                    } else {
                        f64::INFINITY
                    }
                });
                phi_min = phi_min.min(phi);
            }
            let c = target.angle().to_radians().cos();
            ((2.0 * phi_min).sqrt() / c, phi_min)
        }
        // not a model of the sweep
        Model::None => (0.0, 0.0),
    }
}

/// Runs one case.
pub fn run_case(point: Point, target: Target, dt_factor: f64, s: f64, double: bool) -> Row {
    let (u_crit, status, monotone) =
        critical(|u| crosses(&spec(point, target, dt_factor, s, double, u)));
    let (theory, diag) = theory(point, target, dt_factor, s);
    let (f_max, phi_min, d_here) = match point {
        Point::Collision { .. } => (diag, 0.0, 0.0),
        Point::LennardJones { d, .. } => (0.0, diag, d * dt_factor * dt_factor),
    };
    Row {
        point,
        target,
        dt_factor,
        s,
        r0_h: range_of(point, s).min(KernelKind::Quintic.support()),
        d_here,
        u_crit,
        status,
        monotone,
        theory,
        f_max,
        phi_min,
    }
}

/// The header of `envelope.csv`.
pub const HEADER: [&str; 18] = [
    "model",
    "scene",
    "angle_deg",
    "dt_factor",
    "dt_s",
    "s_h",
    "r0_h",
    "r0_s",
    "dp_h",
    "d_dt2_h2",
    "u_crit_h_dt",
    "u_crit_m_s",
    "status",
    "monotone",
    "theory_h_dt",
    "ratio",
    "f_max",
    "phi_min",
];

pub fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).with_context(|| format!("{}", path.display()))?;
    w.write_record(HEADER)?;
    for r in rows {
        let (dp, d) = match r.point {
            Point::Collision { dp, .. } => (dp.to_string(), String::new()),
            Point::LennardJones { .. } => (String::new(), format!("{:e}", r.d_here)),
        };
        let ratio = if r.theory > 0.0 && r.status == Status::Bracketed {
            format!("{:.4}", r.u_crit / r.theory)
        } else {
            String::new()
        };
        w.write_record([
            r.model().to_string(),
            r.target.name().to_string(),
            r.target.angle().to_string(),
            r.dt_factor.to_string(),
            format!("{:e}", r.dt_factor * DT),
            r.s.to_string(),
            format!("{:.4}", r.r0_h),
            format!("{:.4}", r.r0_h / r.s),
            dp,
            d,
            format!("{:.6e}", r.u_crit),
            format!("{:.6e}", r.u_crit_si()),
            r.status.name().to_string(),
            r.monotone.to_string(),
            format!("{:.6e}", r.theory),
            ratio,
            format!("{:.4}", r.f_max),
            format!("{:.6e}", r.phi_min),
        ])?;
    }
    w.flush()?;
    Ok(())
}

fn fmt_u(r: &Row) -> String {
    match r.status {
        Status::Below => "<1e-4".into(),
        Status::Above => ">4".into(),
        Status::Bracketed => format!("{:.4}", r.u_crit),
    }
}

/// The rows of one model at one target and dt factor, as a grid `[row][col]`.
fn grid_of<'a>(
    rows: &'a [Row],
    g: &Grid,
    lj: bool,
    target: Target,
    k: f64,
) -> Vec<Vec<&'a Row>> {
    let (ys, xs) = if lj {
        (&g.lj_r0_s, &g.lj_d)
    } else {
        (&g.col_r0, &g.col_dp)
    };
    ys.iter()
        .map(|&y| {
            xs.iter()
                .filter_map(|&x| {
                    let p = if lj {
                        Point::LennardJones { r0_s: y, d: x }
                    } else {
                        Point::Collision { r0: y, dp: x, form: g.col_form }
                    };
                    rows.iter()
                        .find(|r| r.point == p && r.target == target && r.dt_factor == k)
                })
                .collect()
        })
        .collect()
}

pub fn print_tables(rows: &[Row], g: &Grid) {
    let k = g.dt.iter().copied().fold(0.0, f64::max);
    for lj in [false, true] {
        let (name, yl, xl, xs) = if lj {
            ("Lennard-Jones (12, 4)", "r0/s", "D dt²/h²", &g.lj_d)
        } else {
            ("collision", "r0/h", "d_p/h", &g.col_dp)
        };
        let ys = if lj { &g.lj_r0_s } else { &g.col_r0 };
        println!(
            "\n{name}: critical speed u dt/h (measured / continuum theory; ~: not monotone), dt factor {k}"
        );
        for &t in &g.targets {
            println!("  {}", t.title());
            let head: Vec<String> = xs.iter().map(|x| format!("{x:>16}")).collect();
            println!("  {yl:>5} \\ {xl:<9}{}", head.join(""));
            for (y, line) in ys.iter().zip(grid_of(rows, g, lj, t, k)) {
                let cells: Vec<String> = line
                    .iter()
                    .map(|r| {
                        let ratio = if r.theory > 0.0 && r.status == Status::Bracketed {
                            format!("({:.2})", r.u_crit / r.theory)
                        } else {
                            "(-)".into()
                        };
                        let m = if r.monotone { ' ' } else { '~' };
                        format!("{:>10}{m}{:<6}", fmt_u(r), ratio)
                    })
                    .collect();
                println!("  {y:>5}          {}", cells.join(""));
            }
        }
    }
    // the dt dimension: spread over the dt factors, in h/dt and in m/s
    println!(
        "\ndt dependence: largest relative spread over the dt factors {:?} of the critical speed,",
        g.dt
    );
    println!("  over points bracketed and monotone at every factor (LJ: and resolved, u dt < r0/5)");
    for lj in [false, true] {
        let s = dt_spread(rows, lj);
        println!(
            "  {:<14} {:3} of {:3} points: u dt/h spread {:7.2}%, u (m/s) spread {:7.2}%",
            if lj { "lennard-jones" } else { "collision" },
            s.points,
            s.of,
            100.0 * s.in_h_dt,
            100.0 * s.in_m_s
        );
    }
}

/// How much the critical speed changes with the time step.
#[derive(Clone, Copy, Debug, Default)]
pub struct DtSpread {
    /// Points (model parameters and target) counted.
    pub points: usize,
    /// Points in all.
    pub of: usize,
    /// Largest `max/min - 1` of `u dt/h` over the dt factors.
    pub in_h_dt: f64,
    /// Largest `max/min - 1` of `u` in m/s.
    pub in_m_s: f64,
}

/// The spread of the critical speed over the dt factors, for the collision model (`lj`
/// false) or Lennard-Jones, over the points bracketed and monotone at every factor; for LJ
/// also resolved: `u_crit dt < r0/5` (the particle takes more than five steps to cross the
/// range, so the step resolves the potential).
pub fn dt_spread(rows: &[Row], lj: bool) -> DtSpread {
    let mut out = DtSpread::default();
    let mut seen: Vec<(Point, Target)> = Vec::new();
    for r in rows {
        if matches!(r.point, Point::LennardJones { .. }) != lj || seen.contains(&(r.point, r.target))
        {
            continue;
        }
        seen.push((r.point, r.target));
        out.of += 1;
        let same: Vec<&Row> = rows
            .iter()
            .filter(|q| q.point == r.point && q.target == r.target)
            .collect();
        let ok = |q: &&Row| {
            q.status == Status::Bracketed && q.monotone && (!lj || q.u_crit < 0.2 * q.r0_h)
        };
        if !same.iter().all(ok) {
            continue;
        }
        let spread = |f: &dyn Fn(&Row) -> f64| {
            let (a, b) = same
                .iter()
                .map(|q| f(q))
                .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
            b / a - 1.0
        };
        out.in_h_dt = out.in_h_dt.max(spread(&|q| q.u_crit));
        out.in_m_s = out.in_m_s.max(spread(&|q| q.u_crit_si()));
        out.points += 1;
    }
    out
}

pub fn draw(path: &Path, rows: &[Row], g: &Grid, lj: bool) -> Result<()> {
    let k = g.dt.iter().copied().fold(0.0, f64::max);
    let (cols, ys, title, xl, yl) = if lj {
        (
            g.lj_d.iter().map(|d| format!("{d:e}")).collect::<Vec<_>>(),
            &g.lj_r0_s,
            "Lennard-Jones (12, 4): critical speed u dt/h",
            "D dt^2/h^2",
            "r0/s",
        )
    } else {
        (
            g.col_dp.iter().map(|d| format!("{d}")).collect::<Vec<_>>(),
            &g.col_r0,
            "collision: critical speed u dt/h",
            "d_p/h",
            "r0/h",
        )
    };
    let rws: Vec<String> = ys.iter().map(|y| format!("{y}")).collect();
    let panels: Vec<plot::Panel> = g
        .targets
        .iter()
        .map(|&t| {
            let cells = grid_of(rows, g, lj, t, k);
            plot::Panel {
                title: t.title(),
                values: cells
                    .iter()
                    .map(|l| l.iter().map(|r| r.u_crit).collect())
                    .collect(),
                labels: cells.iter().map(|l| l.iter().map(|r| fmt_u(r)).collect()).collect(),
                notes: cells
                    .iter()
                    .map(|l| {
                        l.iter()
                            .map(|r| {
                                let mut s = if r.theory > 0.0 && r.status == Status::Bracketed {
                                    format!("x{:.2}", r.u_crit / r.theory)
                                } else {
                                    String::new()
                                };
                                if !lj && r.f_max > 1.0 {
                                    s.push_str(" F>1");
                                }
                                if !r.monotone {
                                    s.push_str(" ~");
                                }
                                s
                            })
                            .collect()
                    })
                    .collect(),
                marked: cells
                    .iter()
                    .map(|l| l.iter().map(|r| r.theory <= 0.0).collect())
                    .collect(),
            }
        })
        .collect();
    let legend = if lj {
        "cell: critical u dt/h; xR: measured / theory sqrt(2 Phi_min)/cos(angle); ~: some faster speed is held again; red frame: no barrier (Phi_min = 0)"
    } else {
        "cell: critical u dt/h; xR: measured / theory (integral of F ds); F>1: damper unstable on the path; ~: some faster speed is held again; red frame: gap (theory 0)"
    };
    plot::heatmap_panels(
        path,
        &format!("{title}, s = {} h, dt factor {k}", g_s(rows)),
        xl,
        yl,
        &cols,
        &rws,
        &panels,
        legend,
    )
}

fn g_s(rows: &[Row]) -> f64 {
    rows.first().map_or(1.0, |r| r.s)
}

/// What an envelope run is: the grid, the spacing and the precision. What a shard records so
/// that the merge can write the outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// [`Grid::quick`] instead of [`Grid::full`].
    pub quick: bool,
    /// Wall spacing `s/h`.
    pub spacing: f64,
    /// f64 instead of f32.
    pub f64: bool,
    /// The collision wall's form.
    #[serde(with = "crate::studies::shard::form")]
    pub form: CollisionForm,
}

impl Meta {
    /// The sweep's grid.
    pub fn grid(&self) -> Grid {
        let mut g = if self.quick { Grid::quick() } else { Grid::full() };
        g.col_form = self.form;
        g
    }
}

/// The outputs of the whole envelope (`rows` in the grid's case order): `envelope.csv`, the
/// tables, `envelope_collision.png` and `envelope_lj.png`.
pub fn finish(out: &Path, rows: &[Row], g: &Grid) -> Result<()> {
    write_csv(&out.join("envelope.csv"), rows)?;
    print_tables(rows, g);
    draw(&out.join("envelope_collision.png"), rows, g, false)?;
    draw(&out.join("envelope_lj.png"), rows, g, true)?;
    Ok(())
}
