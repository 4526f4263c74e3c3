//! What a step reports.

/// Time-step limits of SPEC §4 at the last evaluation (s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DtLimits {
    /// `0.25 h / (c + |v|max)`.
    pub cfl: f64,
    /// `0.125 h² / ν` (infinite when ν = 0).
    pub viscous: f64,
    /// `0.25 sqrt(h / |a|max)` (infinite when no particle accelerates).
    pub force: f64,
}

impl DtLimits {
    /// The smallest limit and its name.
    pub fn min(&self) -> (f64, &'static str) {
        let mut best = (self.cfl, "CFL 0.25 h/(c + |v|max)");
        if self.viscous < best.0 {
            best = (self.viscous, "viscous 0.125 h²/ν");
        }
        if self.force < best.0 {
            best = (self.force, "force 0.25 sqrt(h/|a|max)");
        }
        best
    }
}

/// Counters and extremes of one step, taken at its end.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StepReport {
    /// Steps taken so far (this step included).
    pub step: u64,
    /// Simulated time after the step (s).
    pub time: f64,
    /// Fluid particles.
    pub fluid: u32,
    /// Largest number of neighbours (within the support, self excluded) of a fluid particle.
    pub max_neighbours: u32,
    /// Fluid–neighbour pairs within the support met by the force stage (self excluded; wall
    /// neighbours counted when walls are sources): the pair interactions of the force loop.
    pub pairs: u64,
    /// Largest number of particles in one grid cell. The counting-sort grid has no per-cell
    /// limit, so no bucket can overflow; this tells how crowded the densest cell is.
    pub max_cell_occupancy: u32,
    /// Particles (fluid or wall) outside the grid domain, or with non-finite positions: not
    /// binned, so nobody's neighbour. They are still integrated (body force only).
    pub out_of_domain: u32,
    /// Fluid particles outside the container or inside a solid (SPEC §3).
    pub penetrations: u32,
    /// Non-finite values among position, velocity, density, pressure (and energy), plus one
    /// if the kinetic energy or the largest speed overflowed.
    pub non_finite: u32,
    /// Fluid particles with density <= 0 (the state has left the EOS's range).
    pub nonpositive_density: u32,
    /// Index of the first particle with a non-finite value.
    pub first_non_finite: Option<u32>,
    /// Force of the fluid on the measured wall particles (N per unit depth), at this step's
    /// evaluation: `-Σ_i m_i a_i(from measured walls)`; zero when none are measured.
    pub wall_force: [f64; 2],
    /// Fluid–wall pairs at r = 0 that the Lennard-Jones model skipped (no direction).
    pub coincident_pairs: u32,
    /// Largest fluid speed (m/s).
    pub max_speed: f64,
    /// Smallest fluid density (kg/m³).
    pub rho_min: f64,
    /// Largest fluid density (kg/m³).
    pub rho_max: f64,
    /// Fluid kinetic energy `Σ ½ m |v|²` (J per unit depth).
    pub kinetic_energy: f64,
    /// Time-step limits at this step's evaluation.
    pub limits: DtLimits,
}
