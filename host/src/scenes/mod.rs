//! The host's validated scene: core parameters plus the particles and outputs a case file
//! asks for. Built from a case file by [`crate::scenes::case`]; turned into a world by [`crate::engine::sim`].

pub mod case;
pub mod gen;
pub mod overrides;
pub mod refine;
pub mod walls;

use wcsph_core::{Params, WallModel};

/// Fluid or wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Integrated fluid particle.
    Fluid,
    /// Fixed wall (dummy) particle with a prescribed velocity.
    Wall,
}

/// One particle of a scene, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleSpec {
    /// Fluid or wall.
    pub kind: Kind,
    /// Position (m).
    pub x: [f64; 2],
    /// Velocity (m/s); for walls the prescribed velocity.
    pub v: [f64; 2],
    /// Density (kg/m³).
    pub rho: f64,
    /// Mass (kg per unit depth).
    pub mass: f64,
}

/// A straight line along which values are interpolated and written as `line_NAME.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct LineProbe {
    /// Name (file `line_NAME.csv`).
    pub name: String,
    /// Start point (m).
    pub from: [f64; 2],
    /// End point (m).
    pub to: [f64; 2],
    /// Number of sample points, ends included (>= 2).
    pub points: usize,
    /// Time-average the probe instead of sampling the final state.
    pub average: Option<Average>,
}

/// Time averaging of a line probe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Average {
    /// Start of the averaging window (s).
    pub from: f64,
    /// Sample every this many steps (>= 1).
    pub every: u64,
}

/// `[control]`: hold the fluid's mean x-velocity with a PI-controlled body force (see
/// [`crate::engine::observers::SpeedController`]); the case's `sph.body_force` x-component is
/// the feed-forward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Target mean speed U (m/s).
    pub mean_speed: f64,
    /// The target ramps linearly from 0 to U over this time (s; 0: no ramp).
    pub ramp: f64,
    /// Time constant of the controller (s).
    pub time_constant: f64,
}

/// Output settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Write `particles_NNNNNN.csv` and a `log.csv` row every this many steps (0 = only the final state).
    pub every: u64,
    /// Also write VTK files.
    pub vtk: bool,
    /// Write the fluid's force on the measured wall box every step (`wall_force.csv`).
    pub forces: bool,
}

/// A complete scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Name (from the case file, or its file stem).
    pub name: String,
    /// Core parameters (validated).
    pub params: Params,
    /// Particles in the order they will be stored.
    pub particles: Vec<ParticleSpec>,
    /// Steps to run.
    pub steps: u64,
    /// Line probes.
    pub probes: Vec<LineProbe>,
    /// Output settings.
    pub output: Output,
    /// Reference velocity for normalising probe output (m/s), e.g. the lid speed.
    pub u_ref: f64,
    /// The parameters of each wall model, so `--wall` can switch model after loading.
    pub wall_choices: WallChoices,
    /// The mean-speed controller, if the case asks for one.
    pub control: Option<Control>,
}

/// The wall-model parameter sets a scene carries (from the case file, or defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallChoices {
    /// A `WallModel::LennardJones`.
    pub lennard_jones: WallModel,
    /// A `WallModel::Collision`.
    pub collision: WallModel,
}

impl Scene {
    /// Switches the wall model by its command-line name: `none`, `lennard-jones`, `collision`.
    pub fn set_wall(&mut self, name: &str) -> Result<(), String> {
        self.params.wall = match name {
            "none" => WallModel::None,
            "lennard-jones" | "lj" => self.wall_choices.lennard_jones,
            "collision" => self.wall_choices.collision,
            other => {
                return Err(format!(
                    "unknown wall model `{other}` (expected none, lennard-jones or collision)"
                ))
            }
        };
        Ok(())
    }
}

/// Units a scene can be rewritten in: a length, a time and a mass (SI values of the new units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Unit of length (m).
    pub length: f64,
    /// Unit of time (s).
    pub time: f64,
    /// Unit of mass (kg per unit depth).
    pub mass: f64,
}

impl Units {
    /// Lengths in h, velocities in `u_ref`, masses in `ρ0 h²`: every value of a WCSPH scene of
    /// order 1 to 10³, which suits fixed point.
    pub fn natural(scene: &Scene) -> Self {
        let h = scene.params.h;
        let u = if scene.u_ref > 0.0 { scene.u_ref } else { 1.0 };
        Self { length: h, time: h / u, mass: scene.params.rho0 * h * h }
    }
}

impl Scene {
    /// The same scene in other units. The SPH equations are dimensionally consistent, so the
    /// scaled scene computes the same flow in exact arithmetic; only rounding differs.
    pub fn scaled(&self, u: Units) -> Scene {
        use wcsph_core::{Aabb, Viscosity, WallModel};
        let (l, t, m) = (u.length, u.time, u.mass);
        let vel = l / t;
        let bx = |b: Aabb| Aabb::new([b.min[0] / l, b.min[1] / l], [b.max[0] / l, b.max[1] / l]);
        let mut s = self.clone();
        let p = &mut s.params;
        p.h /= l;
        p.dt /= t;
        p.rho0 /= m / (l * l);
        p.c /= vel;
        p.nu /= l * l / t;
        p.body_force = [p.body_force[0] / (l / (t * t)), p.body_force[1] / (l / (t * t))];
        p.fringe = p.fringe.scaled(l, t);
        // pressures: density × velocity²
        let pressure = m / (l * l) * vel * vel;
        if let wcsph_core::Eos::Affine { p0 } = p.eos {
            p.eos = wcsph_core::Eos::Affine { p0: p0 / pressure };
        }
        p.transport_pressure /= pressure;
        p.shifting.dx /= l;
        p.domain.bounds = bx(p.domain.bounds);
        p.barriers.container = p.barriers.container.map(bx);
        for b in p.barriers.solids.iter_mut().flatten() {
            *b = bx(*b);
        }
        if let Viscosity::Artificial { .. } = p.viscosity {
            // α and β are dimensionless
        }
        let wall = |w: WallModel| match w {
            WallModel::None => WallModel::None,
            WallModel::LennardJones { d, r0, n1, n2 } => {
                WallModel::LennardJones { d: d / (vel * vel), r0: r0 / l, n1, n2 }
            }
            WallModel::Collision { r0, d_p, approach_only, form } => {
                WallModel::Collision { r0: r0 / l, d_p: d_p / l, approach_only, form }
            }
        };
        p.wall = wall(p.wall);
        s.wall_choices.lennard_jones = wall(s.wall_choices.lennard_jones);
        s.wall_choices.collision = wall(s.wall_choices.collision);
        for q in &mut s.particles {
            q.x = [q.x[0] / l, q.x[1] / l];
            q.v = [q.v[0] / vel, q.v[1] / vel];
            q.rho /= m / (l * l);
            q.mass /= m;
        }
        for pr in &mut s.probes {
            pr.from = [pr.from[0] / l, pr.from[1] / l];
            pr.to = [pr.to[0] / l, pr.to[1] / l];
            if let Some(a) = pr.average.as_mut() {
                a.from /= t;
            }
        }
        if let Some(c) = s.control.as_mut() {
            c.mean_speed /= vel;
            c.ramp /= t;
            c.time_constant /= t;
        }
        s.u_ref /= vel;
        s
    }

    /// Fluid particle count.
    pub fn n_fluid(&self) -> usize {
        self.particles.iter().filter(|p| p.kind == Kind::Fluid).count()
    }
    /// Wall particle count.
    pub fn n_wall(&self) -> usize {
        self.particles.len() - self.n_fluid()
    }
}
