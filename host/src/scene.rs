//! The host's validated scene: core parameters plus the particles and outputs a case file
//! asks for. Built from a case file by [`crate::case`]; turned into a world by [`crate::sim`].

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
}

/// Output settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Write `particles_NNNNNN.csv` and a `log.csv` row every this many steps (0 = only the final state).
    pub every: u64,
    /// Also write VTK files.
    pub vtk: bool,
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

impl Scene {
    /// Fluid particle count.
    pub fn n_fluid(&self) -> usize {
        self.particles.iter().filter(|p| p.kind == Kind::Fluid).count()
    }
    /// Wall particle count.
    pub fn n_wall(&self) -> usize {
        self.particles.len() - self.n_fluid()
    }
}
