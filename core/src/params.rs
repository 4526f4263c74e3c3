//! Scene parameters: everything about a scene except its particles.
//!
//! Parameters are plain `f64` configuration (SI units); [`crate::World::configure`] validates
//! them and converts what the step needs into the world's scalar type once.

use crate::kernel::KernelKind;
use crate::wall::WallModel;

use crate::error::{Param, ParamError};
use crate::geometry::{Aabb, Domain};

/// How density evolves.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum DensityMethod {
    /// Continuity equation (Eq. 12), integrated by the leapfrog: `dρ_i/dt = Σ m_j v_ij·∇_i W_ij`.
    #[default]
    Continuity,
    /// Summation density `ρ_i = Σ m_j W_ij` (self term included); with `normalise`, divided by
    /// the Shepard sum `Σ (m_j/ρ_j) W_ij` of the previous densities (Liu & Liu's `nor_density`).
    Summation {
        /// Apply the Shepard normalisation.
        normalise: bool,
    },
}

/// Equation of state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Eos {
    /// Eq. 17, `p = c² ρ` (Morris 1997; the paper's and Liu & Liu's choice for closed flows).
    #[default]
    Linear,
    /// Eq. 16, Tait: `p = (ρ0 c²/γ)((ρ/ρ0)^γ - 1)`, integer γ (7 for water).
    Tait {
        /// Exponent γ.
        gamma: u32,
    },
    /// The general linear form `p = p0 + c² (ρ - ρ0)`: the rest pressure is `p0` (a
    /// background pressure), not `c² ρ0` as in Eq. 17. With `p0 = 0` a fluid at rest has no
    /// pressure, so round-off in the pressure gradient of a uniform lattice is not amplified by
    /// a large `c² ρ0` (the usual choice with the transport-velocity formulation, whose own
    /// background pressure regularises the particles instead: Adami, Hu & Adams 2013).
    Affine {
        /// Rest pressure p0 (Pa).
        p0: f64,
    },
}

/// How wall particles enter the SPH sums of the fluid (the repulsive wall model is separate
/// and acts on top of either, [`WallModel`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum WallSums {
    /// Wall particles carry their rest density `ρ0`, the pressure `EOS(ρ0)` and their
    /// prescribed velocity (Monaghan-type virtual particles, Liu & Liu).
    #[default]
    Fixed,
    /// The generalised wall boundary of Adami, Hu & Adams (2012, J. Comput. Phys. 231:7057):
    /// each step every wall particle w gets the pressure extrapolated from its fluid neighbours f,
    /// `p_w = (Σ_f p_f W_wf + g·Σ_f ρ_f x_wf W_wf) / Σ_f W_wf` (their Eq. 27 for a wall at
    /// rest or moving at constant velocity, `a_w = 0`; g the body force), the density of that
    /// pressure by the inverse EOS, and for the viscous terms the velocity
    /// `2 v_w - Σ_f v_f W_wf / Σ_f W_wf` (no-slip, their Eq. 23) or `Σ_f v_f W_wf / Σ_f W_wf`
    /// (free-slip: the wall's velocity is the fluid's, so it exerts no shear to first order).
    /// The continuity equation keeps the prescribed wall velocity, as in the paper.
    Generalised {
        /// No-slip (true) or free-slip (false) for the viscous terms.
        no_slip: bool,
    },
}

/// Form of the density diffusion term ([`Params::density_diffusion`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DiffusionForm {
    /// Molteni & Colagrossi (2009):
    /// `D_i = 2 δ h c Σ_j (ρ_j - ρ_i + ρ0 g·x_ij / c²) (-∂W/∂r / r) m_j/ρ_j`, with the
    /// linearised hydrostatic correction of Fourtakas et al. (2019).
    #[default]
    MolteniColagrossi,
    /// δ-SPH (Antuono et al. 2010, Comput. Phys. Commun. 181:532; Marrone et al. 2011,
    /// Comput. Methods Appl. Mech. Engrg. 200:1526, their Eqs. 8-9):
    /// `D_i = δ h c Σ_j ψ_ij·∇_i W_ij m_j/ρ_j`,
    /// `ψ_ij = 2 (ρ_j - ρ_i) x_ji / r_ij² - (⟨∇ρ⟩_i^L + ⟨∇ρ⟩_j^L)`, with the renormalised
    /// density gradient `⟨∇ρ⟩_i^L = L_i Σ_j (ρ_j - ρ_i) ∇_i W_ij m_j/ρ_j`,
    /// `L_i = (Σ_j x_ji ⊗ ∇_i W_ij m_j/ρ_j)^-1`. The sums run over fluid neighbours (the
    /// diffusion acts between fluid particles, as the Molteni–Colagrossi term here does), so
    /// the gradient is exact for a linear density field wherever the fluid neighbours span the
    /// plane, and the term vanishes pair by pair on it: a hydrostatic column does not diffuse,
    /// near walls and the free surface too, without the Fourtakas correction. Where `L_i`
    /// is singular (fewer than two independent neighbour directions) the gradient is 0. Needs
    /// the world's auxiliary arrays.
    DeltaSph,
}

/// δ⁺-SPH particle shifting (Sun, Colagrossi, Marrone & Zhang 2017, Comput. Methods Appl.
/// Mech. Engrg. 315:25, their Eqs. 20-22, with the free-surface detection of Marrone et al.
/// 2010, J. Comput. Phys. 229:3652).
///
/// After each drift fluid particle i moves by
/// `δr_i = -factor · CFL · Ma · s² Σ_j [1 + R (W_ij / W(Δx))^n] ∇_i W_ij m_j/ρ_j`, with `R =
/// 0.2`, `n = 4`, `s` the kernel support (their `2h`: Wendland C2 of support 2h), `CFL · Ma =
/// U dt / (s/2)` and U the largest fluid speed of the step's evaluation, so
/// `δr_i = -2 factor U dt s Σ_j [...]`. The sum runs over every source neighbour (walls
/// included, so that shifting does not push fluid into a wall).
///
/// Free surface: `λ_i`, the smaller eigenvalue of `Σ_j x_ji ⊗ ∇_i W_ij m_j/ρ_j` over the same
/// neighbours, is about 1 inside the fluid and about 0.5 on the free surface. For
/// `λ_i < 0.4` (a surface or splashed particle) the shift is 0; for `0.4 ≤ λ_i ≤ 0.75` (the
/// surface's neighbourhood) only its component tangent to the surface is kept,
/// `(I - n⊗n) δr_i`, with the normal `n ∝ -L_i Σ_j ∇_i W_ij m_j/ρ_j`; inside, `δr_i` is applied
/// as it is. (Sun et al. also mark, by a scan region, particles within the support of a
/// surface particle; the λ band stands for it here.) Needs the world's auxiliary arrays.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Shifting {
    /// Multiple of Sun et al.'s shift (0 = off, 1 = theirs).
    pub factor: f64,
    /// The particle spacing Δx of `W(Δx)` (m).
    pub dx: f64,
}

/// Viscous term of the momentum equation.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Viscosity {
    /// Inviscid.
    None,
    /// Stress form (Eqs. 9 and 11, Liu & Liu's `int_force`): strain rate `ε` per particle in a
    /// first pass, `τ = μ ε` with `μ = ρ0 ν`, then `Σ m_j (τ_i/ρ_i² + τ_j/ρ_j²)·∇_i W_ij`.
    #[default]
    Stress,
    /// Morris et al. (1997) laminar form
    /// `Σ m_j (μ_i+μ_j) (x_ij·∇_i W_ij) v_ij / (ρ_i ρ_j (r_ij² + 0.01 h²))`.
    Morris,
    /// Monaghan (1992) artificial viscosity for free-surface scenes:
    /// `Π_ij = (-α c μ_ij + β μ_ij²)/ρ̄_ij` for approaching pairs,
    /// `μ_ij = h v_ij·x_ij / (r_ij² + 0.01 h²)`. The physical ν is not used.
    Artificial {
        /// Linear coefficient α.
        alpha: f64,
        /// Quadratic coefficient β.
        beta: f64,
    },
}

/// Most solid bodies a scene can declare for penetration checks.
pub const MAX_SOLIDS: usize = 4;

/// Where fluid must stay: the regions the penetration count checks.
///
/// A fluid particle has penetrated when, at the end of a step, it is outside `container`
/// (on the non-periodic axes only) or strictly inside one of `solids` (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Barriers {
    /// The walls' inner lines, as a box; `None` checks no container.
    pub container: Option<Aabb>,
    /// Solid bodies (e.g. the square cylinder).
    pub solids: [Option<Aabb>; MAX_SOLIDS],
}

impl Barriers {
    /// Is a fluid particle at `(x, y)` through a wall: outside the container (on an axis that
    /// is not `periodic`) or inside a solid (SPEC §3)?
    pub fn penetrated(&self, periodic: [bool; 2], x: f64, y: f64) -> bool {
        let mut pen = self.beyond_container(periodic, x, y) > 0.0;
        for s in self.solids.iter().flatten() {
            pen |= x > s.min[0] && x < s.max[0] && y > s.min[1] && y < s.max[1];
        }
        pen
    }

    /// How far `(x, y)` lies outside the container, on the axes that are not `periodic`: the
    /// larger of the two axes' distances beyond the lines, 0 inside or on them (and with no
    /// container). A NaN coordinate on a checked axis is `+∞` away, so [`Self::penetrated`],
    /// which is this distance being positive (or a solid holding the point), counts it.
    pub fn beyond_container(&self, periodic: [bool; 2], x: f64, y: f64) -> f64 {
        let Some(cb) = self.container else {
            return 0.0;
        };
        let mut d = 0.0f64;
        for (a, v) in [x, y].into_iter().enumerate() {
            if periodic[a] || (v >= cb.min[a] && v <= cb.max[a]) {
                continue;
            }
            // x ≠ y gives x − y ≠ 0 in IEEE arithmetic, so a point just past a line is > 0 away
            let e = if v < cb.min[a] {
                cb.min[a] - v
            } else if v > cb.max[a] {
                v - cb.max[a]
            } else {
                f64::INFINITY
            };
            d = d.max(e);
        }
        d
    }
}

/// The velocity a [`Fringe`] relaxes to.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum FringeProfile {
    /// `(speed, 0)` everywhere (an open channel's uniform inflow).
    #[default]
    Uniform,
    /// The plane Poiseuille profile of mean `speed` between walls at `y[0]` and `y[1]`:
    /// `u = 6 speed s (1 − s)`, `s = (y − y[0]) / (y[1] − y[0])`, `v = 0` (a fully developed
    /// channel inflow).
    Poiseuille {
        /// The walls' heights (m).
        y: [f64; 2],
    },
}

/// A fringe (velocity relaxation) zone across the domain at `x[0] ≤ x ≤ x[1]` (Nordström,
/// Nordin & Henningson 1999, SIAM J. Sci. Comput. 20:1365): after the kick each fluid particle
/// in it has `v += dt σ(ξ) (u_target(y) − v)`, `σ = rate (4 ξ (1 − ξ))²`,
/// `ξ = (x − x[0]) / (x[1] − x[0])`, smooth at both ends. In a periodic channel it wipes the
/// wake before it re-enters, so the body downstream sees the target profile. `rate = 0` (the
/// default) is off and costs nothing.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Fringe {
    /// The zone's extent in x (m).
    pub x: [f64; 2],
    /// Peak relaxation rate σ (1/s); `rate · dt ≤ 1`.
    pub rate: f64,
    /// Mean target speed (m/s).
    pub speed: f64,
    /// The target profile.
    pub profile: FringeProfile,
}

impl Fringe {
    /// Off.
    pub const OFF: Fringe = Fringe { x: [0.0, 0.0], rate: 0.0, speed: 0.0, profile: FringeProfile::Uniform };
    /// Whether the zone acts.
    pub fn on(&self) -> bool {
        self.rate > 0.0
    }
    /// The same zone in units of length `l` and time `t` (m, s).
    pub fn scaled(&self, l: f64, t: f64) -> Fringe {
        Fringe {
            x: [self.x[0] / l, self.x[1] / l],
            rate: self.rate * t,
            speed: self.speed * t / l,
            profile: match self.profile {
                FringeProfile::Uniform => FringeProfile::Uniform,
                FringeProfile::Poiseuille { y } => FringeProfile::Poiseuille { y: [y[0] / l, y[1] / l] },
            },
        }
    }
}

/// Every parameter of a scene, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Kernel. Default quintic.
    pub kernel: KernelKind,
    /// Smoothing length h (m). Required: default 0 is rejected.
    pub h: f64,
    /// Time step (s). Required.
    pub dt: f64,
    /// Reference density ρ0 (kg/m³). Default 1000.
    pub rho0: f64,
    /// Artificial sound speed c (m/s). Required.
    pub c: f64,
    /// Kinematic viscosity ν (m²/s); the dynamic viscosity is `μ = ρ0 ν`. Default 0.
    pub nu: f64,
    /// Equation of state. Default [`Eos::Linear`].
    pub eos: Eos,
    /// Density method. Default continuity.
    pub density: DensityMethod,
    /// Viscous term. Default stress form.
    pub viscosity: Viscosity,
    /// Integrate the internal energy (Eq. 14). No EOS here depends on it, so default off.
    pub energy: bool,
    /// XSPH factor ε (0 = off). The correction `ε Σ (m_j/ρ̄_ij) v_ji W_ij` is added to the
    /// stored velocity, as Liu & Liu do.
    pub xsph: f64,
    /// Body force (m/s²).
    pub body_force: [f64; 2],
    /// Density diffusion δ (0 = off; 0.1 is the usual value): Molteni & Colagrossi's term
    /// `D_i = 2 δ h c Σ_j (ρ_j - ρ_i + ρ0 g·x_ij / c²) (-∂W/∂r / r) m_j/ρ_j` over fluid
    /// neighbours j, added to the continuity rate; the `ρ0 g·x_ij / c²` (g the body force)
    /// takes out the hydrostatic density difference of the pair (Fourtakas et al. 2019,
    /// linearised), so that a column at rest does not diffuse. Needs the continuity density.
    pub density_diffusion: f64,
    /// Form of the density diffusion. Default [`DiffusionForm::MolteniColagrossi`].
    pub diffusion_form: DiffusionForm,
    /// δ⁺-SPH particle shifting (`factor = 0` = off, the default).
    pub shifting: Shifting,
    /// Wall reaction-force model.
    pub wall: WallModel,
    /// How wall particles enter the SPH sums. Default [`WallSums::Fixed`]. The generalised
    /// wall needs the world's auxiliary arrays.
    pub wall_sums: WallSums,
    /// The collision wall's drift guard ([`crate::CollisionForm::Impulse`]): the closest the
    /// drift may bring a fluid particle in contact to the wall particles' line, as a fraction
    /// of the local wall-particle spacing s. Default 0.25. Where the wall particles sit s/2
    /// outside the wall's face (a lattice wall: fluid and wall particles at the centres of the
    /// cells tiling fluid and solid), 0.5 puts the bound on the face, the line the penetration
    /// count uses.
    pub wall_guard: f64,
    /// Background pressure `p_b` (Pa) of the transport-velocity formulation (Adami, Hu &
    /// Adams 2013, J. Comput. Phys. 241:292); 0 = off. Particles are advected with
    /// `ṽ = v + (dt/2) a_b`, `a_b = -p_b Σ_j m_j (1/ρ_i² + 1/ρ_j²) ∇_i W_ij` (their Eq. 13 in
    /// the mass form of this solver's momentum equation; the half-step kick of their
    /// kick-drift-kick integrator), and the momentum equation gets the
    /// divergence of the extra stress `A = ρ v (ṽ - v)`:
    /// `+ Σ_j m_j (A_i/ρ_i² + A_j/ρ_j²)·∇_i W_ij`. Needs the world's auxiliary arrays.
    pub transport_pressure: f64,
    /// Wall particles take part as neighbours in the density, pressure, viscous and XSPH sums.
    /// Default true (Liu & Liu's Monaghan-type virtual particles).
    pub walls_are_sources: bool,
    /// Wall particles whose reaction is measured: indices `start..end` (e.g. a cylinder). The
    /// force the fluid exerts on them (pressure, viscous and wall-model terms) is reported in
    /// [`crate::StepReport::wall_force`]; this needs the world's auxiliary arrays.
    pub measured_walls: Option<(u32, u32)>,
    /// Velocity relaxation zone (off by default).
    pub fringe: Fringe,
    /// Grid domain and periodic axes.
    pub domain: Domain,
    /// Penetration checks.
    pub barriers: Barriers,
}

impl Params {
    /// Defaults; `h`, `dt`, `c` and the domain must still be set.
    pub const DEFAULT: Params = Params {
        kernel: KernelKind::Quintic,
        h: 0.0,
        dt: 0.0,
        rho0: 1000.0,
        c: 0.0,
        nu: 0.0,
        eos: Eos::Linear,
        density: DensityMethod::Continuity,
        viscosity: Viscosity::Stress,
        energy: false,
        xsph: 0.0,
        body_force: [0.0, 0.0],
        density_diffusion: 0.0,
        diffusion_form: DiffusionForm::MolteniColagrossi,
        shifting: Shifting { factor: 0.0, dx: 0.0 },
        wall: WallModel::None,
        wall_sums: WallSums::Fixed,
        wall_guard: 0.25,
        transport_pressure: 0.0,
        walls_are_sources: true,
        measured_walls: None,
        fringe: Fringe::OFF,
        domain: Domain {
            bounds: Aabb {
                min: [0.0, 0.0],
                max: [0.0, 0.0],
            },
            periodic: [false, false],
        },
        barriers: Barriers {
            container: None,
            solids: [None; MAX_SOLIDS],
        },
    };

    /// Support radius κh.
    pub fn support(&self) -> f64 {
        self.kernel.support() * self.h
    }

    /// The cell slots `C` a world needs for these parameters: the neighbour grid's cells (each
    /// axis of the domain cut into cells of at least one support radius) plus one, so a
    /// firmware author can size `World<R, N, C>` without the host. `usize::MAX` when an axis
    /// would need more than 10⁶ cells (which no world can hold).
    pub fn grid_cells(&self) -> usize {
        match crate::grid::Grid::<f64>::new(&self.domain, self.support()) {
            Ok(g) => g.cells().saturating_add(1),
            Err(_) => usize::MAX,
        }
    }

    /// Does the step run the wall-state pass: the generalised wall, the transport velocity,
    /// δ-SPH diffusion or shifting?
    pub fn wall_state(&self) -> bool {
        self.wall_state_uses().iter().any(|&(_, on)| on)
    }

    /// The terms that run the wall-state pass, each named and whether the scene uses it.
    fn wall_state_uses(&self) -> [(&'static str, bool); 4] {
        [
            ("generalised walls", matches!(self.wall_sums, WallSums::Generalised { .. })),
            ("transport velocity", self.transport_pressure > 0.0),
            (
                "delta-SPH diffusion",
                self.density_diffusion > 0.0 && self.diffusion_form == DiffusionForm::DeltaSph,
            ),
            ("shifting", self.shifting.factor > 0.0),
        ]
    }

    /// The settings that need a world's auxiliary arrays, each named and whether the scene
    /// uses it: the energy equation, XSPH, a measured wall and the terms of the wall-state pass
    /// ([`Params::wall_state`]).
    pub fn auxiliary_uses(&self) -> [(&'static str, bool); 7] {
        let [g, t, d, s] = self.wall_state_uses();
        [
            ("energy", self.energy),
            ("xsph", self.xsph > 0.0),
            ("measured walls", self.measured_walls.is_some()),
            g,
            t,
            d,
            s,
        ]
    }

    /// Does the scene need a world's auxiliary arrays (capacity `A` of [`crate::World`]):
    /// any of [`Params::auxiliary_uses`]?
    pub fn needs_auxiliary(&self) -> bool {
        self.auxiliary_uses().iter().any(|&(_, on)| on)
    }

    /// Does the scene need a world's strain-rate arrays (capacity `E` of [`crate::World`]): the
    /// stress viscosity?
    pub fn needs_strain(&self) -> bool {
        matches!(self.viscosity, Viscosity::Stress)
    }

    /// How many of a step's batched pair passes (the strain rates, the wall state, the shift,
    /// the forces) scan a fluid particle's and a wall particle's neighbours. Where a kind has two
    /// or more, a world with a pair list ([`crate::Capacity::pairs`]) finds its pairs once per
    /// step and every pass reads them.
    pub fn pair_passes(&self) -> (usize, usize) {
        let [g, t, d, s] = self.wall_state_uses().map(|(_, on)| on);
        let state = g || t || d || s;
        let stress = self.needs_strain();
        let fluid = 1 + usize::from(stress) + usize::from(t || d || s) + usize::from(s);
        let wall = usize::from(stress && self.walls_are_sources) + usize::from(state && g);
        (fluid, wall)
    }

    /// Pairs per particle a pair list should hold for this scene with particles of spacing
    /// `dx`: 1.5 times the particles of such a lattice inside the support, rounded up to a
    /// multiple of 4; 0 when no kind of particle is scanned twice in a step
    /// ([`Params::pair_passes`]).
    pub fn list_pairs(&self, dx: f64) -> usize {
        let (fluid, wall) = self.pair_passes();
        if fluid < 2 && wall < 2 {
            return 0;
        }
        let q = self.support() / dx;
        let m = 1.5 * core::f64::consts::PI * q * q;
        if !(m.is_finite() && m > 0.0 && m < 4096.0) {
            return 0;
        }
        ((m as usize) / 4 + 1) * 4
    }

    /// Dynamic viscosity μ = ρ0 ν.
    pub fn mu(&self) -> f64 {
        self.rho0 * self.nu
    }

    /// Checks every parameter; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ParamError> {
        use ParamError as E;
        let positive = |v: f64, what: Param| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(E::NotPositive { what, value: v })
            }
        };
        let non_negative = |v: f64, what: Param| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(E::Negative { what, value: v })
            }
        };
        positive(self.h, Param::H)?;
        positive(self.dt, Param::Dt)?;
        positive(self.rho0, Param::Rho0)?;
        positive(self.c, Param::SoundSpeed)?;
        non_negative(self.nu, Param::Nu)?;
        non_negative(self.xsph, Param::Xsph)?;
        non_negative(self.density_diffusion, Param::DensityDiffusion)?;
        non_negative(self.transport_pressure, Param::TransportPressure)?;
        if !(self.wall_guard.is_finite() && self.wall_guard > 0.0 && self.wall_guard < 1.0) {
            return Err(E::NotAFraction { what: Param::WallGuard, value: self.wall_guard });
        }
        non_negative(self.shifting.factor, Param::Shifting)?;
        if self.shifting.factor > 0.0 {
            positive(self.shifting.dx, Param::ShiftingDx)?;
        }
        if let Eos::Affine { p0 } = self.eos {
            if !p0.is_finite() {
                return Err(E::NotFinite { what: Param::P0, index: 0, value: p0 });
            }
        }
        if matches!(self.wall_sums, WallSums::Generalised { .. }) && !self.walls_are_sources {
            return Err(E::GeneralisedNeedsSources);
        }
        if self.density_diffusion > 0.0 && !matches!(self.density, DensityMethod::Continuity) {
            return Err(E::NeedsContinuity {
                what: Param::DensityDiffusion,
            });
        }
        for (k, v) in self.body_force.iter().enumerate() {
            if !v.is_finite() {
                return Err(E::NotFinite {
                    what: Param::BodyForce,
                    index: k as u8,
                    value: *v,
                });
            }
        }
        let f = &self.fringe;
        if f.rate != 0.0 {
            positive(f.rate, Param::FringeRate)?;
            if f.rate * self.dt > 1.0 {
                return Err(E::FringeTooStiff { rate: f.rate, dt: self.dt });
            }
            let ys = match f.profile {
                FringeProfile::Uniform => [0.0, 1.0],
                FringeProfile::Poiseuille { y } => y,
            };
            for (k, v) in [f.x[0], f.x[1], f.speed, ys[0], ys[1]].iter().enumerate() {
                if !v.is_finite() {
                    return Err(E::NotFinite { what: Param::Fringe, index: k as u8, value: *v });
                }
            }
            if f.x[1] <= f.x[0] {
                return Err(E::EmptyFringe { from: f.x[0], to: f.x[1] });
            }
            if ys[1] <= ys[0] {
                return Err(E::EmptyFringeChannel { y0: ys[0], y1: ys[1] });
            }
        }
        if let Eos::Tait { gamma } = self.eos {
            if gamma == 0 || gamma > 16 {
                return Err(E::BadExponent {
                    what: Param::Gamma,
                    value: gamma,
                });
            }
        }
        if let Viscosity::Artificial { alpha, beta } = self.viscosity {
            non_negative(alpha, Param::Alpha)?;
            non_negative(beta, Param::Beta)?;
        }
        if matches!(self.viscosity, Viscosity::Stress | Viscosity::Morris) && self.nu <= 0.0 {
            return Err(E::NotPositive {
                what: Param::Nu,
                value: self.nu,
            });
        }
        self.wall.validate()?;
        if self.wall.range() > self.support() {
            return Err(E::WallRangeTooLarge {
                range: self.wall.range(),
                support: self.support(),
            });
        }
        let b = self.domain.bounds;
        for a in 0..2 {
            if !(b.min[a].is_finite() && b.max[a].is_finite() && b.max[a] > b.min[a]) {
                return Err(E::EmptyDomain { axis: a as u8 });
            }
            if self.domain.periodic[a] && (b.max[a] - b.min[a]) < 3.0 * self.support() {
                return Err(E::PeriodTooShort {
                    axis: a as u8,
                    period: b.max[a] - b.min[a],
                    support: self.support(),
                });
            }
        }
        let boxes = self
            .barriers
            .container
            .iter()
            .chain(self.barriers.solids.iter().flatten());
        for bx in boxes {
            for a in 0..2 {
                if !(bx.min[a].is_finite() && bx.max[a].is_finite() && bx.max[a] > bx.min[a]) {
                    return Err(E::EmptyBarrier);
                }
            }
        }
        Ok(())
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::DEFAULT
    }
}

