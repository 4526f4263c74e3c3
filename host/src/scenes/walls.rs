//! Wall scenes in units of the smoothing length `h` and the time step `dt`: the scenes of the
//! `wall_penetration` fuzz target (fuzz/src/walls.rs builds them from fuzzer bytes) and of
//! `wcsph envelope`, and the envelope they are checked in (fuzz/README.md, "The penetration
//! envelope").
//!
//! Geometries (wall particles at spacing `s`, penetration = a fluid particle on the far side of
//! the wall line at the end of a step, `Params::barriers`):
//! - `Straight`: an infinite wall `y = 0` (x periodic, period a whole number of `s`), with
//!   `layers` rows at `y = 0, -s, ...`; fluid above; the container is `y >= 0`.
//! - `Corner`: the closed square box below with the fluid placed within `3h` of its lower-left
//!   (concave) corner.
//! - `Box`: a closed square box of side `W ≈ 8h` (corners included once), `layers` rings;
//!   fluid anywhere inside; the container is the box's inner lines.
//! - `Solid`: a filled square lattice of wall particles (side `2h..4h`) in open space; fluid
//!   outside within `3h` of it; the solid is a penetration barrier.

use wcsph_core::{
    Aabb, Barriers, CollisionForm, Domain, Eos, KernelKind, Params, ParticleInit, Real, StepReport,
    Viscosity, WallModel, World, WorldError, MAX_SOLIDS,
};

/// Wall geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum Geometry {
    /// Infinite straight wall with `1 + layers % 3` rows.
    Straight {
        /// Extra rows.
        layers: u8,
    },
    /// A box, fluid near its concave corner.
    Corner {
        /// Extra rings.
        layers: u8,
    },
    /// A box, fluid anywhere inside.
    Box {
        /// Extra rings.
        layers: u8,
    },
    /// A filled square of wall particles.
    Solid {
        /// Side `2h + size/255 · 2h`.
        size: u8,
    },
}

/// `(h, dt)` pairs: unit, the paper's cavity, a millimetre scale, a tiny time step.
pub const SCALES: [(f64, f64); 4] = [(1.0, 1.0), (2.5e-5, 5e-5), (1e-3, 1e-4), (2.5e-5, 1e-6)];

/// Wall model in units of h and dt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// No reaction force.
    None,
    /// Lennard-Jones: `r0/h`, `D dt²/h²`, exponents.
    LennardJones {
        /// `r0/h`.
        r0: f64,
        /// `D dt²/h²`.
        d: f64,
        /// n1.
        n1: u32,
        /// n2.
        n2: u32,
    },
    /// Collision: `r0/h`, `d_p/h`.
    Collision {
        /// `r0/h`.
        r0: f64,
        /// `d_p/h`.
        dp: f64,
        /// Approaching pairs only.
        approach_only: bool,
        /// Impulse (default) or literal acceleration.
        form: CollisionForm,
    },
}

/// A wall scene in units of h and dt (what the envelope is stated in).
#[derive(Clone, Debug)]
pub struct Spec {
    /// Geometry.
    pub geometry: Geometry,
    /// Wall spacing `s/h`.
    pub s: f64,
    /// Wall model.
    pub model: Model,
    /// Walls take part in the SPH sums.
    pub sources: bool,
    /// Kernel.
    pub kernel: KernelKind,
    /// EOS.
    pub eos: Eos,
    /// Viscosity (ν is set from h and dt where one is needed).
    pub viscosity: Viscosity,
    /// `c dt / h`.
    pub cfl: f64,
    /// `g dt² / h`.
    pub body: [f64; 2],
    /// Steps.
    pub steps: u32,
    /// `(h, dt)` in SI units.
    pub scale: (f64, f64),
    /// Compute in f64.
    pub double: bool,
    /// Fluid particles: position in the geometry's frame (units of h; see [`Spec::scene`])
    /// and velocity `v dt / h`.
    pub fluid: Vec<([f64; 2], [f64; 2])>,
}

/// A built scene: parameters and particles in SI units.
#[derive(Clone, Debug)]
pub struct WallScene {
    /// Core parameters.
    pub params: Params,
    /// Wall particles.
    pub walls: Vec<ParticleInit>,
    /// Fluid particles.
    pub fluid: Vec<ParticleInit>,
    /// Steps to run.
    pub steps: u32,
    /// Smoothing length (m).
    pub h: f64,
    /// Compute in f64.
    pub double: bool,
}

impl Spec {
    /// The largest speed `|v| dt/h` the envelope allows at the start (0 where it allows none:
    /// model None, no barrier, no room): `Limits::collision_speed × Λ(d0)` (or `Λ_ao`), or for
    /// Lennard-Jones `min(lj_speed, √(2 (lj_energy Φ_min - |g| r0 - Φ0)))`.
    pub fn speed_limit(&self, l: &Limits) -> f64 {
        let d0 = initial_distance(self);
        let sup = self.kernel.support();
        match self.model {
            Model::None => 0.0,
            Model::Collision {
                r0,
                dp,
                approach_only,
                ..
            } => {
                let f = if approach_only {
                    approach_only_stopping_length
                } else {
                    collision_stopping_length
                };
                l.collision_speed * f(self.s, r0.min(sup), dp, d0)
            }
            Model::LennardJones { r0, d, n1, n2 } => {
                let g = self.body[0].hypot(self.body[1]);
                let room = l.lj_energy * lj_barrier(self.s, r0.min(sup), d, n1, n2)
                    - g * r0
                    - initial_lj_potential(self);
                if room > 0.0 {
                    (2.0 * room).sqrt().min(l.lj_speed)
                } else {
                    0.0
                }
            }
        }
    }

    /// The scene in SI units. Fluid positions, by geometry (units of h): `Straight`:
    /// `(x/period, y)` with y the height above the wall line; `Corner`: `(x, y)` from the
    /// corner; `Box`: `(x/W, y/W)`; `Solid`: `(t, d)`, t in `0..4` going round the square's
    /// sides (bottom, right, top, left) and d the distance outside it.
    pub fn scene(&self) -> WallScene {
        let (h, dt) = self.scale;
        let s = self.s * h;
        let kernel = self.kernel;
        let support = kernel.support() * h;
        let rho0 = 1000.0;
        let mut p = Params::DEFAULT;
        p.kernel = kernel;
        p.h = h;
        p.dt = dt;
        p.rho0 = rho0;
        p.c = self.cfl * h / dt;
        p.eos = self.eos;
        p.viscosity = self.viscosity;
        // a viscous limit 0.125 h²/ν of 100 dt
        p.nu = if matches!(p.viscosity, Viscosity::Stress | Viscosity::Morris) {
            1.25e-3 * h * h / dt
        } else {
            0.0
        };
        p.body_force = [self.body[0] * h / (dt * dt), self.body[1] * h / (dt * dt)];
        p.walls_are_sources = self.sources;
        p.wall = match self.model {
            Model::None => WallModel::None,
            Model::LennardJones { r0, d, n1, n2 } => WallModel::LennardJones {
                d: d * h * h / (dt * dt),
                r0: (r0 * h).min(support),
                n1,
                n2,
            },
            Model::Collision {
                r0,
                dp,
                approach_only,
                form,
            } => WallModel::Collision {
                r0: (r0 * h).min(support),
                d_p: dp * h,
                approach_only,
                form,
            },
        };
        let wall_mass = rho0 * s * s;
        let fluid_mass = rho0 * h * h;
        let wall = |x: f64, y: f64| ParticleInit {
            x: [x, y],
            v: [0.0, 0.0],
            rho: rho0,
            mass: wall_mass,
        };
        let mut walls = Vec::new();
        let mut fluid = Vec::new();
        let mut add = |x: f64, y: f64, v: [f64; 2]| {
            fluid.push(ParticleInit {
                x: [x, y],
                v: [v[0] * h / dt, v[1] * h / dt],
                rho: rho0,
                mass: fluid_mass,
            })
        };
        match self.geometry {
            Geometry::Straight { layers } => {
                let layers = 1 + layers as usize % 3;
                let nx = ((3.0 * support).max(8.0 * h) / s).ceil() as usize;
                let period = nx as f64 * s;
                for l in 0..layers {
                    for i in 0..nx {
                        walls.push(wall(i as f64 * s, -(l as f64) * s));
                    }
                }
                let bottom = -(layers as f64) * s - support;
                let top = 6.0 * h;
                p.domain = Domain {
                    bounds: Aabb::new([0.0, bottom], [period, top]),
                    periodic: [true, false],
                };
                p.barriers = Barriers {
                    container: Some(Aabb::new([-period, 0.0], [2.0 * period, top + 1e3 * h])),
                    solids: [None; MAX_SOLIDS],
                };
                for (q, v) in &self.fluid {
                    add((q[0] * period).min(period * (1.0 - 1e-9)), q[1] * h, *v);
                }
            }
            Geometry::Corner { layers } | Geometry::Box { layers } => {
                let layers = 1 + layers as usize % 2;
                let n = (8.0 / self.s).round().max(2.0) as usize;
                let side = n as f64 * s;
                for l in 0..layers {
                    let (lo, m) = (-(l as f64) * s, n + 2 * l);
                    for i in 0..=m {
                        let t = lo + i as f64 * s;
                        walls.push(wall(t, lo));
                        walls.push(wall(t, lo + m as f64 * s));
                        if i > 0 && i < m {
                            walls.push(wall(lo, t));
                            walls.push(wall(lo + m as f64 * s, t));
                        }
                    }
                }
                let margin = layers as f64 * s + support;
                p.domain = Domain {
                    bounds: Aabb::new([-margin, -margin], [side + margin, side + margin]),
                    periodic: [false, false],
                };
                p.barriers = Barriers {
                    container: Some(Aabb::new([0.0, 0.0], [side, side])),
                    solids: [None; MAX_SOLIDS],
                };
                let corner = matches!(self.geometry, Geometry::Corner { .. });
                for (q, v) in &self.fluid {
                    if corner {
                        add(q[0] * h, q[1] * h, *v);
                    } else {
                        add(q[0] * side, q[1] * side, *v);
                    }
                }
            }
            Geometry::Solid { size } => {
                let n = ((2.0 + 2.0 * size as f64 / 255.0) / self.s)
                    .round()
                    .max(1.0) as usize;
                let side = n as f64 * s;
                let margin = 3.0 * h + support;
                let (lo, hi) = (margin, margin + side);
                for i in 0..=n {
                    for j in 0..=n {
                        walls.push(wall(lo + i as f64 * s, lo + j as f64 * s));
                    }
                }
                p.domain = Domain {
                    bounds: Aabb::new([0.0, 0.0], [hi + margin, hi + margin]),
                    periodic: [false, false],
                };
                let mut solids = [None; MAX_SOLIDS];
                solids[0] = Some(Aabb::new([lo, lo], [hi, hi]));
                p.barriers = Barriers {
                    container: None,
                    solids,
                };
                for (q, v) in &self.fluid {
                    let t = q[0].clamp(0.0, 4.0);
                    let d = q[1] * h;
                    let k = t.floor().min(3.0);
                    let along = lo + (t - k) * side;
                    let (x, y) = match k as u32 {
                        0 => (along, lo - d),
                        1 => (hi + d, along),
                        2 => (along, hi + d),
                        _ => (lo - d, along),
                    };
                    add(x, y, *v);
                }
            }
        }
        WallScene {
            params: p,
            walls,
            fluid,
            steps: self.steps,
            h,
            double: self.double,
        }
    }
}

/// What a run did, for the envelope: running extremes up to the first penetration (or the end).
#[derive(Clone, Copy, Debug, Default)]
pub struct Outcome {
    /// Step (1-based) of the first report with a penetration.
    pub first_penetration: Option<u32>,
    /// Steps run.
    pub steps: u32,
    /// Largest `|v| dt / h` of any fluid particle, over the steps up to and including the
    /// first penetration.
    pub speed: f64,
    /// Largest summed collision factor `Σ_j 1/(1 + 5 r²/d_p²)` over wall particles within r0
    /// of a fluid particle, over the same steps (0 for other models).
    pub factor: f64,
    /// Largest kinetic energy per mass `½ |v|²` of a fluid particle over the same steps (m²/s²).
    pub half_v2: f64,
    /// Smallest distance of a fluid particle to a wall particle over the same steps, in h.
    pub closest: f64,
    /// Any non-finite value reported.
    pub non_finite: bool,
    /// Last report.
    pub last: Option<StepReport>,
}

/// The period of each axis (0 when not periodic).
pub fn periods(p: &Params) -> [f64; 2] {
    let b = p.domain.bounds;
    [0, 1].map(|a| {
        if p.domain.periodic[a] {
            b.max[a] - b.min[a]
        } else {
            0.0
        }
    })
}

/// The minimum image of a coordinate difference on an axis of period `period` (0: none).
pub fn min_image(d: f64, period: f64) -> f64 {
    if period > 0.0 {
        d - period * (d / period).round()
    } else {
        d
    }
}

/// The world the wall scenes run in (capacity 256 particles, 1024 grid cells).
pub type WallWorld<R> = World<R, 256, 1024>;

/// How [`run_with`] takes a step: [`Plain`] calls `World::step`; the fuzz crate checks every
/// step from the outside.
pub trait Stepper {
    /// Steps the world once.
    fn step<R: Real>(&mut self, w: &mut WallWorld<R>) -> Result<StepReport, WorldError>;
}

/// `World::step`, unchecked.
#[derive(Clone, Copy, Debug, Default)]
pub struct Plain;

impl Stepper for Plain {
    fn step<R: Real>(&mut self, w: &mut WallWorld<R>) -> Result<StepReport, WorldError> {
        w.step()
    }
}

/// Builds the scene's world in `R`; `None` when the world refuses it (capacity, parameters).
pub fn world_of<R: Real>(sc: &WallScene) -> Option<WallWorld<R>> {
    let mut w = WallWorld::<R>::new();
    w.configure(&sc.params).ok()?;
    for q in &sc.walls {
        w.push_wall(q).ok()?;
    }
    for q in &sc.fluid {
        w.push_fluid(q).ok()?;
    }
    Some(w)
}

/// Runs a scene in `f32` or `f64` with [`Plain`] steps; `None` when the world refuses the scene
/// (capacity, parameters) or a step fails.
pub fn run(sc: &WallScene) -> Option<Outcome> {
    run_with(sc, &mut Plain)
}

/// [`run`], each step taken by `stepper`.
pub fn run_with<S: Stepper>(sc: &WallScene, stepper: &mut S) -> Option<Outcome> {
    if sc.double {
        run_in::<f64, S>(sc, stepper)
    } else {
        run_in::<f32, S>(sc, stepper)
    }
}

fn run_in<R: Real, S: Stepper>(sc: &WallScene, stepper: &mut S) -> Option<Outcome> {
    let mut w = world_of::<R>(sc)?;
    let mut o = Outcome {
        closest: f64::INFINITY,
        ..Outcome::default()
    };
    let (r0, dp) = match sc.params.wall {
        WallModel::Collision { r0, d_p, .. } => (r0, d_p),
        _ => (0.0, 1.0),
    };
    let dt = sc.params.dt;
    let period = periods(&sc.params);
    for _ in 0..sc.steps {
        if o.first_penetration.is_none() {
            // the positions the next step's forces are evaluated at
            let (x, y, kinds) = (w.x(), w.y(), w.kinds());
            for i in 0..w.len() {
                if kinds[i] != wcsph_core::Kind::Fluid {
                    continue;
                }
                let mut f = 0.0;
                for j in 0..w.len() {
                    if kinds[j] == wcsph_core::Kind::Fluid {
                        continue;
                    }
                    let dx = min_image(x[i].to_f64() - x[j].to_f64(), period[0]);
                    let dy = min_image(y[i].to_f64() - y[j].to_f64(), period[1]);
                    let r2 = dx * dx + dy * dy;
                    o.closest = o.closest.min(r2.sqrt() / sc.h);
                    if r2 < r0 * r0 {
                        f += 1.0 / (1.0 + 5.0 * r2 / (dp * dp));
                    }
                }
                o.factor = o.factor.max(f);
            }
        }
        let r = stepper.step(&mut w).ok()?;
        o.steps += 1;
        o.non_finite |= r.non_finite > 0;
        if o.first_penetration.is_none() {
            // a non-finite state has no speed bound: outside every envelope
            let speed = if r.non_finite > 0 || !r.max_speed.is_finite() {
                f64::INFINITY
            } else {
                r.max_speed
            };
            o.speed = o.speed.max(speed * dt / sc.h);
            o.half_v2 = o.half_v2.max(0.5 * r.max_speed * r.max_speed);
            if r.penetrations > 0 {
                o.first_penetration = Some(r.step as u32);
            }
        }
        o.last = Some(r);
    }
    Some(o)
}

/// LJ potential of one wall particle at distance `r` (units of h and dt), 0 beyond `r0`:
/// `φ(r) = D [((r0/r)^n1 - 1)/n1 - ((r0/r)^n2 - 1)/n2]`, so that `a = -∇φ` is the model's
/// acceleration.
pub fn lj_potential(r: f64, r0: f64, d: f64, n1: u32, n2: u32) -> f64 {
    if r >= r0 {
        return 0.0;
    }
    let q = r0 / r;
    d * ((q.powi(n1 as i32) - 1.0) / n1 as f64 - (q.powi(n2 as i32) - 1.0) / n2 as f64)
}

/// The weakest point of a wall for Lennard-Jones: the smallest potential on the wall line of
/// a semi-infinite row of wall particles at spacing `s` (crossing points `0..=s/2` from its
/// end particle). 0 when the row has gaps (`s >= 2 r0`).
pub fn lj_barrier(s: f64, r0: f64, d: f64, n1: u32, n2: u32) -> f64 {
    let mut best = f64::INFINITY;
    for k in 1..=16 {
        let x = 0.5 * s * k as f64 / 16.0;
        let mut phi = 0.0;
        let mut j = 0;
        while (j as f64 * s - x).abs() < r0 || (j as f64) * s < x {
            phi += lj_potential((j as f64 * s - x).abs(), r0, d, n1, n2);
            j += 1;
        }
        best = best.min(phi);
    }
    best
}

/// Summed collision factor `Σ_j 1/(1 + 5 r²/d_p²)` over wall particles closer than r0.
fn factor_at(x: f64, y: f64, s: f64, r0: f64, dp: f64, end: bool) -> f64 {
    let mut f = 0.0;
    let kmax = (r0 / s).ceil() as i64 + 1;
    let klo = if end { 0 } else { -kmax };
    let k0 = (x / s).round() as i64;
    for j in (k0 + klo.max(-kmax))..=(k0 + kmax) {
        if end && j < 0 {
            continue;
        }
        let dx = x - j as f64 * s;
        let r2 = dx * dx + y * y;
        if r2 < r0 * r0 {
            f += 1.0 / (1.0 + 5.0 * r2 / (dp * dp));
        }
    }
    f
}

/// The collision model's stopping length: the smallest, over crossing points `0..=s/2` from the
/// end particle of a semi-infinite row at spacing `s`, of `∫_0^r0 F(x, y) dy` with `F` the summed
/// collision factor. In the continuum limit the model takes `Δv = -F v` per step while the
/// particle moves `v dt`, so `dv/dy = -F/dt`: a particle stops within the range if its normal
/// speed is below `Λ/dt`.
///
/// A particle that starts closer than r0 to the wall line has only the part of the integral
/// between it and the line: `top` is that distance (the integral runs to `min(top, r0)`).
pub fn collision_stopping_length(s: f64, r0: f64, dp: f64, top: f64) -> f64 {
    let mut best = f64::INFINITY;
    let ny = 200;
    let top = top.clamp(0.0, r0);
    for k in 0..=16 {
        let x = 0.5 * s * k as f64 / 16.0;
        let mut integral = 0.0;
        for iy in 0..ny {
            let y = (iy as f64 + 0.5) / ny as f64 * top;
            integral += factor_at(x, y, s, r0, dp, true) * top / ny as f64;
        }
        best = best.min(integral);
    }
    best
}

/// Largest Lennard-Jones potential of an initial fluid particle (units of h and dt): the
/// energy it starts with on top of its kinetic energy.
pub fn initial_lj_potential(spec: &Spec) -> f64 {
    let Model::LennardJones { r0, d, n1, n2 } = spec.model else {
        return 0.0;
    };
    let r0 = r0.min(spec.kernel.support());
    let sc = spec.scene();
    let h = sc.h;
    let mut worst = 0.0f64;
    for q in &sc.fluid {
        let mut phi = 0.0;
        for w in &sc.walls {
            let period = periods(&sc.params);
            let dx = min_image(q.x[0] - w.x[0], period[0]);
            let dy = min_image(q.x[1] - w.x[1], period[1]);
            let r = (dx * dx + dy * dy).sqrt() / h;
            phi += if r > 0.0 {
                lj_potential(r, r0, d, n1, n2)
            } else {
                f64::INFINITY
            };
        }
        worst = worst.max(phi);
    }
    worst
}

/// The stopping length of the collision model with `approach_only`. The criterion is per
/// pair: a particle that moves along the wall as it sinks towards it separates from the wall
/// particle it has just passed, which then does nothing, although the particle approaches the
/// wall line. Only wall particles ahead of it are sure to act; the worst case is a particle
/// that has just passed one, with the next one `s` ahead:
/// `Λ_ao = ∫_0^min(top, r0) f(√(s² + y²)) dy`, zero unless `s < r0`.
pub fn approach_only_stopping_length(s: f64, r0: f64, dp: f64, top: f64) -> f64 {
    let ny = 200;
    let top = top.clamp(0.0, r0);
    let mut integral = 0.0;
    for iy in 0..ny {
        let y = (iy as f64 + 0.5) / ny as f64 * top;
        let r2 = s * s + y * y;
        if r2 < r0 * r0 {
            integral += top / ny as f64 / (1.0 + 5.0 * r2 / (dp * dp));
        }
    }
    integral
}

/// Smallest distance of the initial fluid to the wall line (units of h).
pub fn initial_distance(spec: &Spec) -> f64 {
    let sc = spec.scene();
    let h = sc.h;
    let b = sc.params.barriers;
    let mut dmin = f64::INFINITY;
    for q in &sc.fluid {
        let (x, y) = (q.x[0], q.x[1]);
        let d = match spec.geometry {
            Geometry::Straight { .. } => y,
            Geometry::Corner { .. } | Geometry::Box { .. } => {
                let c = b.container.unwrap_or_default();
                (x - c.min[0])
                    .min(y - c.min[1])
                    .min(c.max[0] - x)
                    .min(c.max[1] - y)
            }
            Geometry::Solid { .. } => {
                let s = b.solids[0].unwrap_or_default();
                let dx = (s.min[0] - x).max(x - s.max[0]).max(0.0);
                let dy = (s.min[1] - y).max(y - s.max[1]).max(0.0);
                (dx * dx + dy * dy).sqrt()
            }
        };
        dmin = dmin.min(d / h);
    }
    dmin
}

/// The envelope's constants (see `fuzz/README.md`; measured with this target and
/// `examples/envelope_scan.rs`).
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Collision: the largest speed `|v| dt`, as a fraction of the stopping length Λ.
    pub collision_speed: f64,
    /// Collision: the largest summed factor a fluid particle may meet. 1 is the linear
    /// stability bound of the damper under this leapfrog (see the README).
    pub collision_factor: f64,
    /// Lennard-Jones: the largest energy per mass, as a fraction of the barrier.
    pub lj_energy: f64,
    /// Lennard-Jones: the largest speed `|v| dt / h`.
    pub lj_speed: f64,
    /// Both: the smallest initial distance of a fluid particle to the wall line (units of h).
    /// 0: a particle may start on the line (the stopping length from there is 0, so only at
    /// rest). It was 0.01 while the core compared unrounded barriers with `f32` positions
    /// (tests/tests/issue_barrier_f32_rounding.rs, fixed).
    pub min_distance: f64,
}

impl Limits {
    /// The envelope the fuzz target checks.
    pub const DEFAULT: Limits = Limits {
        collision_speed: 0.5,
        collision_factor: 1.0,
        lj_energy: 0.5,
        lj_speed: 0.1,
        min_distance: 0.0,
    };
}

/// Whether the run stayed inside the wall model's envelope up to its first penetration
/// (`Ok` with a summary), and if not, why.
pub fn inside(spec: &Spec, out: &Outcome) -> Result<String, String> {
    inside_with(spec, out, &Limits::DEFAULT)
}

/// [`inside`] with other constants (for measuring them).
pub fn inside_with(spec: &Spec, out: &Outcome, l: &Limits) -> Result<String, String> {
    let g = (spec.body[0].powi(2) + spec.body[1].powi(2)).sqrt();
    let d0 = initial_distance(spec);
    if matches!(spec.model, Model::None) {
        return Err("model None has no envelope".into());
    }
    if d0 < l.min_distance {
        return Err(format!(
            "initial distance {d0:.2e} h < {} h",
            l.min_distance
        ));
    }
    match spec.model {
        Model::None => Err("model None has no envelope".into()),
        Model::Collision {
            r0,
            dp,
            approach_only,
            form,
        } => {
            // a damper bounds the approach speed but does not hold against a steady force:
            // none may act (see the README)
            if g > 0.0 {
                return Err(format!(
                    "body force {g:.2e}: the damper does not hold against a steady force"
                ));
            }
            if spec.fluid.len() > 1 {
                return Err(
                    "more than one fluid particle: fluid pressure can push a particle through"
                        .into(),
                );
            }
            if spec.sources
                && matches!(
                    spec.geometry,
                    Geometry::Corner { .. } | Geometry::Box { .. }
                )
            {
                return Err(
                    "walls as sources in a box: the pressure of one wall pushes into the other"
                        .into(),
                );
            }
            let r0 = r0.min(spec.kernel.support());
            let lambda = if approach_only {
                approach_only_stopping_length(spec.s, r0, dp, d0)
            } else {
                collision_stopping_length(spec.s, r0, dp, d0)
            };
            if out.speed > l.collision_speed * lambda {
                return Err(format!(
                    "speed {:.4} > {} Λ = {:.4}",
                    out.speed,
                    l.collision_speed,
                    l.collision_speed * lambda
                ));
            }
            // the factor bound is the literal acceleration's stability limit; the capped
            // impulse is monotone at any factor (wcsph_core::wall)
            if form == CollisionForm::Literal && out.factor > l.collision_factor {
                return Err(format!(
                    "summed factor {:.3} > {}",
                    out.factor, l.collision_factor
                ));
            }
            Ok(format!(
                "collision: speed {:.4} <= {} Λ ({lambda:.4}), factor {:.3}",
                out.speed, l.collision_speed, out.factor
            ))
        }
        Model::LennardJones { r0, d, n1, n2 } => {
            let r0 = r0.min(spec.kernel.support());
            let barrier = lj_barrier(spec.s, r0, d, n1, n2);
            let e = 0.5 * out.speed * out.speed + g * r0 + initial_lj_potential(spec);
            // written so that a NaN energy is outside the envelope
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(e <= l.lj_energy * barrier) {
                return Err(format!(
                    "energy {e:.3e} > {} barrier {barrier:.3e}",
                    l.lj_energy
                ));
            }
            if out.speed > l.lj_speed {
                return Err(format!("speed {:.4} > {}", out.speed, l.lj_speed));
            }
            Ok(format!(
                "lennard-jones: energy {e:.3e} <= {} × barrier {barrier:.3e}, speed {:.4}",
                l.lj_energy, out.speed
            ))
        }
    }
}

/// Inside the envelope, no penetration.
pub fn envelope_holds(spec: &Spec, out: &Outcome) -> Result<(), String> {
    let Some(step) = out.first_penetration else {
        return Ok(());
    };
    match inside(spec, out) {
        Ok(why) => Err(format!(
            "penetration at step {step} inside the envelope ({why})"
        )),
        Err(_) => Ok(()),
    }
}
