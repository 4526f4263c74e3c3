//! The host's validated scene: core parameters plus the particles and outputs a case file
//! asks for. Built from a case file by [`crate::scenes::case`]; turned into a world by [`crate::engine::sim`].

pub mod case;
pub mod gen;
pub mod overrides;
pub mod refine;
pub mod walls;

use wcsph_core::{Params, WallModel};

/// Fluid or wall: the core's particle kind.
pub use wcsph_core::Kind;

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
    /// Re-sort the fluid into cell order every this many steps (0: never; `[time] sort_every`).
    pub sort_every: u64,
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
    /// The fluid starts at its hydrostatic density (`[initial] hydrostatic`).
    pub hydrostatic: bool,
    /// Keep a pair list that the step's pair passes share (`--pair-list`): faster where a
    /// step scans the same particles more than once, at 4 B per listed pair and particle. Not
    /// part of the numerics: the results are the same bits with it or without.
    pub pair_list: bool,
}

/// Sets the fluid particles to the hydrostatic density of their column under gravity `g`
/// (m/s² along -y), from the EOS inverted at `p = ρ0 g (top - y)` with the surface `top` half a
/// spacing above the highest fluid particle, and their masses to the new density times their
/// volume (`[initial] hydrostatic = true`; the dam break's start).
pub fn hydrostatic_start(particles: &mut [ParticleSpec], params: &Params, g: f64) {
    let (rho0, c) = (params.rho0, params.c);
    let gamma = match params.eos {
        wcsph_core::Eos::Tait { gamma } => f64::from(gamma),
        wcsph_core::Eos::Linear | wcsph_core::Eos::Affine { .. } => 1.0,
    };
    let fluid = || particles.iter().filter(|p| p.kind == Kind::Fluid);
    let Some(first) = fluid().next() else { return };
    let dx = (first.mass / first.rho).sqrt();
    let top = fluid().map(|p| p.x[1]).fold(f64::NEG_INFINITY, f64::max) + 0.5 * dx;
    for p in particles.iter_mut().filter(|p| p.kind == Kind::Fluid) {
        let vol = p.mass / p.rho;
        let dp = rho0 * g * (top - p.x[1]);
        p.rho = if gamma == 1.0 {
            rho0 * (1.0 + dp / (rho0 * c * c))
        } else {
            rho0 * (1.0 + gamma * dp / (rho0 * c * c)).powf(1.0 / gamma)
        };
        p.mass = p.rho * vol;
    }
}

/// The parameter set of every wall model a scene can switch to (from the case file's
/// `[wall.*]` tables, or their defaults), one per model, each known by [`WallModel::name`].
#[derive(Clone, Debug, PartialEq)]
pub struct WallChoices(pub Vec<WallModel>);

impl WallChoices {
    /// The parameter set of the model named `name` (`lj` is `lennard-jones`; `none` has none).
    pub fn get(&self, name: &str) -> Option<WallModel> {
        let name = if name == "lj" { "lennard-jones" } else { name };
        if name == WallModel::None.name() {
            return Some(WallModel::None);
        }
        self.0.iter().copied().find(|w| w.name() == name)
    }
}

impl Scene {
    /// Switches the wall model by its name ([`WallModel::name`]): `none` or one of the models
    /// the scene carries parameters for (`lennard-jones`, `collision`).
    pub fn set_wall(&mut self, name: &str) -> Result<(), String> {
        self.params.wall = self.wall_choices.get(name).ok_or_else(|| {
            let mut names = vec![WallModel::None.name()];
            names.extend(self.wall_choices.0.iter().map(|w| w.name()));
            let last = names.pop().unwrap_or_default();
            format!("unknown wall model `{name}` (expected {} or {last})", names.join(", "))
        })?;
        Ok(())
    }

    /// Advisories about the scene's set-up that are not errors: what a user comparing wall
    /// models should know before trusting the run. Printed by `wcsph run` and written to
    /// `summary.json` (`notes`).
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if let WallModel::LennardJones { r0, .. } = self.params.wall {
            // the spacing of the wall lattice, from the first wall particle's volume (2-D)
            let spacing = self
                .particles
                .iter()
                .find(|p| p.kind == Kind::Wall && p.rho > 0.0 && p.mass > 0.0)
                .map(|p| (p.mass / p.rho).sqrt());
            if let Some(s) = spacing {
                if r0 <= 0.5 * s * (1.0 + 1e-9) {
                    notes.push(format!(
                        "the Lennard-Jones cut-off r0 = {r0} is at most half the wall-particle spacing \
                         {s}: on the midline between two neighbouring wall particles the wall force is zero, \
                         so there only the wall particles' pressure keeps fluid out (any r0 > {} closes \
                         these gaps; docs/cylinder_dam_break.md)",
                        0.5 * s
                    ));
                }
            }
        }
        notes
    }
}

/// Units a scene can be rewritten in (the core's; [`Scene::scaled`]).
pub use wcsph_core::scenes::Units;

/// Lengths in h, velocities in `u_ref`, masses in `ρ0 h²`: every value of a WCSPH scene of
/// order 1 to 10³, which suits fixed point.
pub fn natural_units(scene: &Scene) -> Units {
    let h = scene.params.h;
    let u = if scene.u_ref > 0.0 { scene.u_ref } else { 1.0 };
    Units { length: h, time: h / u, mass: scene.params.rho0 * h * h }
}

impl Scene {
    /// The same scene in other units. The SPH equations are dimensionally consistent, so the
    /// scaled scene computes the same flow in exact arithmetic; only rounding differs.
    pub fn scaled(&self, u: Units) -> Scene {
        use wcsph_core::scenes::{scale_params, scale_particle};
        use wcsph_core::ParticleInit;
        let (l, t) = (u.length, u.time);
        let vel = l / t;
        let mut s = self.clone();
        s.params = scale_params(&self.params, u);
        for w in &mut s.wall_choices.0 {
            *w = w.scaled(u.length, u.time);
        }
        for q in &mut s.particles {
            let p = scale_particle(ParticleInit { x: q.x, v: q.v, rho: q.rho, mass: q.mass }, u);
            (q.x, q.v, q.rho, q.mass) = (p.x, p.v, p.rho, p.mass);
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
