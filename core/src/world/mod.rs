//! The world: particle storage with compile-time capacity, and the WCSPH step.
//!
//! Storage is structure-of-arrays in fixed-size arrays (`N` particles, `C` cell slots), so a
//! world can live in a `static` on a microcontroller and never allocates. The stage functions
//! in [`crate::stages`] work on slices and are written in gather form: each computes the sums of
//! one particle from read-only inputs and writes only that particle's outputs, so the result does
//! not depend on the order in which particles are visited or on how a caller splits them.

use crate::grid::Grid;
use crate::error::ParamError;
pub use crate::error::{CapacityError, Resource, WorldError};
use crate::geometry::Aabb;
use crate::params::Params;
use crate::particle::Kind;
use crate::real::Real;
use crate::stages::Consts;
use crate::storage::{Arr, Capacity, Fixed, Storage};
#[cfg(feature = "alloc")]
use crate::storage::{boxed, boxed_atomic, Heap};


/// A particle to add.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit {
    /// Position (m).
    pub x: [f64; 2],
    /// Velocity (m/s); for a wall particle its prescribed velocity.
    pub v: [f64; 2],
    /// Density (kg/m³); wall particles always carry ρ0 (this value is ignored for them).
    pub rho: f64,
    /// Mass (kg per unit depth).
    pub mass: f64,
}

/// Everything a world needs to continue a run exactly (checkpoint/restore): the values
/// [`World::digest`] covers, plus the masses. Pressures, predicted values and strain rates are
/// recomputed by the next step.
#[derive(Clone, Copy, Debug)]
pub struct State<'a, R> {
    /// Steps taken.
    pub step: u64,
    /// Kinds.
    pub kind: &'a [Kind],
    /// Positions.
    pub x: &'a [R],
    /// Positions.
    pub y: &'a [R],
    /// Half-step velocities.
    pub vx: &'a [R],
    /// Half-step velocities.
    pub vy: &'a [R],
    /// Densities.
    pub rho: &'a [R],
    /// Last density rates.
    pub drho: &'a [R],
    /// Last accelerations.
    pub ax: &'a [R],
    /// Last accelerations.
    pub ay: &'a [R],
    /// Internal energies (empty when the world has no auxiliary arrays in use).
    pub u: &'a [R],
    /// Last energy rates (empty like `u`).
    pub du: &'a [R],
    /// Masses.
    pub mass: &'a [R],
}

/// The lean configuration: `f32`, no auxiliary arrays (`A = 0`: no energy equation, XSPH,
/// measured wall, generalised wall, δ-SPH or transport velocity) and no cell-ordered copy of the
/// positions (`S = 0`): the smallest world for the scenes it can hold (the paper's cavity), with
/// the same bits as a world of any other `S`. `C` is [`Params::grid_cells`]. It keeps the strain
/// rates of the paper's stress viscosity (`E = N`); `World<f32, N, C, 0, 0, 0>` is the same
/// without them, for scenes with another viscosity.
pub type LeanWorld<const N: usize, const C: usize> = World<f32, N, C, 0, 0>;

/// [`LeanWorld`] in I32F32 fixed point, for targets without a floating-point unit.
#[cfg(feature = "fixed")]
pub type LeanFixedWorld<const N: usize, const C: usize> = World<crate::real::Fix, N, C, 0, 0>;

/// A fluid world of at most `N` particles on a grid of at most `C - 1` cells, computing in `R`.
///
/// `A` is the capacity of the auxiliary arrays that only some scenes need
/// ([`Params::needs_auxiliary`]: the energy equation, XSPH, a measured wall, the wall-state
/// pass). A scene that asks for none does not pay for them: with the default `A = 0` they take
/// no memory, and a scene that does ask needs `A >= ` its particle count.
///
/// `S` is the capacity of a copy of the positions in grid-cell order that the pair scans read
/// contiguously (two values per particle), and of each particle's cell, which lets the binning
/// be split over threads (a `u32` per particle). The default `S = N` keeps them; `S = 0` saves
/// their memory (for small targets): the scans read the positions through the cell index and
/// the binning runs on the stepping thread: the same pairs in the same order, the same bits,
/// somewhat slower.
///
/// `E` is the capacity of the strain rates (three values per particle) that only the stress
/// viscosity reads ([`Params::needs_strain`]). The default `E = N` keeps them; a world for
/// scenes with another viscosity can take `E = 0` and save their memory (a stress scene is then
/// refused when its particles are added).
///
/// Particles keep the index they were added with. Fluid and wall particles may be interleaved.
///
/// The arrays are [`Fixed`] arrays inside the world; [`WorldIn`] is the same world over any
/// [`Storage`] (with the `alloc` feature, [`Heap`]: sized at run time).
pub type World<R, const N: usize, const C: usize, const A: usize = 0, const S: usize = N, const E: usize = N> =
    WorldIn<R, Fixed<N, C, A, S, E>>;

/// The world over storage `St` ([`World`] is the one with compile-time capacities): the same
/// step, the same bits, whatever the storage.
pub struct WorldIn<R: Real, St: Storage> {
    params: Params,
    consts: Consts<R>,
    grid: Grid<R>,
    configured: bool,
    n: usize,
    step: u64,
    kind: St::Slots<Kind>,
    x: St::Slots<R>,
    y: St::Slots<R>,
    /// Velocity at the half step (the leapfrog's stored velocity); walls: prescribed.
    vx: St::Slots<R>,
    vy: St::Slots<R>,
    /// Velocity at the full step, where rates are evaluated.
    vpx: St::Slots<R>,
    vpy: St::Slots<R>,
    ax: St::Slots<R>,
    ay: St::Slots<R>,
    /// Integrated density (half step for the continuity equation).
    rho: St::Slots<R>,
    /// Density where rates are evaluated.
    rhoe: St::Slots<R>,
    drho: St::Slots<R>,
    p: St::Slots<R>,
    m: St::Slots<R>,
    /// Strain rate (the stress viscosity; capacity `E`).
    exx: St::Strain<R>,
    exy: St::Strain<R>,
    eyy: St::Strain<R>,
    xsx: St::Aux<R>,
    xsy: St::Aux<R>,
    u: St::Aux<R>,
    ue: St::Aux<R>,
    du: St::Aux<R>,
    fbx: St::Aux<R>,
    fby: St::Aux<R>,
    /// The wall state ([`WallSums::Generalised`], transport velocity): the velocity the
    /// viscous terms see, `ṽ - v`, and the wall pressures and densities before they are copied.
    gvx: St::Aux<R>,
    gvy: St::Aux<R>,
    tvx: St::Aux<R>,
    tvy: St::Aux<R>,
    wp: St::Aux<R>,
    wrho: St::Aux<R>,
    /// The renormalised density gradient (δ-SPH); `λ` of the free-surface detection and the
    /// shift `δr` (δ⁺ shifting).
    grx: St::Aux<R>,
    gry: St::Aux<R>,
    lam: St::Aux<R>,
    shx: St::Aux<R>,
    shy: St::Aux<R>,
    start: St::Cells,
    sorted: St::Slots<u32>,
    /// Positions in cell order (`xs[k] = x[sorted[k]]`), for the pair scans, when `S >= n`.
    xs: St::Copy<R>,
    ys: St::Copy<R>,
    /// Each particle's cell, for the binning split over threads ([`crate::grid::bin_keyed`]), when
    /// `S >= n`; after the binning, until the next, the collision impulse's marks of the cells
    /// that hold a wall particle (one per cell-order slot).
    keys: St::Copy<u32>,
    /// The pair list of the step's pair passes: per particle a row of its count and its pairs
    /// ([`crate::batch::List`]; empty when the world has none).
    list: St::List,
    /// A squared fluid speed reached outside this world (another part of a decomposed domain),
    /// which the shift's scale includes ([`World::set_external_speed2`]).
    external_speed2: Option<R>,
}

impl<R: Real, const N: usize, const C: usize, const A: usize, const S: usize, const E: usize> World<R, N, C, A, S, E> {
    /// An empty, unconfigured world (`const`, so it can be a `static`).
    pub const fn new() -> Self {
        Self {
            params: Params::DEFAULT,
            consts: Consts::EMPTY,
            grid: Grid::EMPTY,
            configured: false,
            n: 0,
            step: 0,
            kind: Arr([Kind::Fluid; N]),
            x: Arr([R::ZERO; N]),
            y: Arr([R::ZERO; N]),
            vx: Arr([R::ZERO; N]),
            vy: Arr([R::ZERO; N]),
            vpx: Arr([R::ZERO; N]),
            vpy: Arr([R::ZERO; N]),
            ax: Arr([R::ZERO; N]),
            ay: Arr([R::ZERO; N]),
            rho: Arr([R::ZERO; N]),
            rhoe: Arr([R::ZERO; N]),
            drho: Arr([R::ZERO; N]),
            p: Arr([R::ZERO; N]),
            m: Arr([R::ZERO; N]),
            exx: Arr([R::ZERO; E]),
            exy: Arr([R::ZERO; E]),
            eyy: Arr([R::ZERO; E]),
            xsx: Arr([R::ZERO; A]),
            xsy: Arr([R::ZERO; A]),
            u: Arr([R::ZERO; A]),
            ue: Arr([R::ZERO; A]),
            du: Arr([R::ZERO; A]),
            fbx: Arr([R::ZERO; A]),
            fby: Arr([R::ZERO; A]),
            gvx: Arr([R::ZERO; A]),
            gvy: Arr([R::ZERO; A]),
            tvx: Arr([R::ZERO; A]),
            tvy: Arr([R::ZERO; A]),
            wp: Arr([R::ZERO; A]),
            wrho: Arr([R::ZERO; A]),
            grx: Arr([R::ZERO; A]),
            gry: Arr([R::ZERO; A]),
            lam: Arr([R::ZERO; A]),
            shx: Arr([R::ZERO; A]),
            shy: Arr([R::ZERO; A]),
            start: Arr([0; C]),
            sorted: Arr([0; N]),
            xs: Arr([R::ZERO; S]),
            ys: Arr([R::ZERO; S]),
            keys: Arr([0; S]),
            list: Arr([]),
            external_speed2: None,
        }
    }

    /// Bytes of static memory this world type takes.
    pub const fn static_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    /// Particle capacity `N`.
    pub const fn capacity() -> usize {
        N
    }
}

impl<R: Real, St: Storage> WorldIn<R, St> {

    /// Does the scene need the auxiliary arrays (energy, XSPH, a measured wall, the
    /// generalised wall, the transport velocity, δ-SPH diffusion or shifting)?
    fn aux(&self) -> bool {
        self.params.needs_auxiliary()
    }

    /// Does the step run the wall-state pass ([`Ctx::wall_state`])?
    fn wall_state_on(&self) -> bool {
        self.params.wall_state()
    }

    /// Length of the auxiliary slices in use.
    fn na(&self) -> usize {
        if self.aux() {
            self.n
        } else {
            0
        }
    }

    /// Does the world keep the cell-order copy of the positions and the cell index (`S >= n`;
    /// the two are one capacity class)?
    fn cell_order(&self) -> bool {
        self.xs.len() >= self.n
    }

    /// Length of the strain-rate slices in use.
    fn ns(&self) -> usize {
        if self.params.needs_strain() {
            self.n
        } else {
            0
        }
    }

    /// Bytes this world takes: the value itself and, for [`Heap`] storage, its buffers.
    pub fn bytes(&self) -> usize {
        let own = core::mem::size_of::<Self>();
        if !St::HEAP {
            return own;
        }
        own + self.capacities().buffer_bytes::<R>()
    }

    /// The world's capacities.
    pub fn capacities(&self) -> Capacity {
        Capacity {
            particles: self.kind.len(),
            cells: self.start.len(),
            aux: self.xsx.len(),
            copy: self.xs.len(),
            strain: self.exx.len(),
            pairs: self.list_pairs(),
        }
    }

    /// Pairs per row of the pair list (0: no list).
    fn list_pairs(&self) -> usize {
        let particles = self.kind.len();
        if particles == 0 || self.list.len() < particles * 2 {
            0
        } else {
            self.list.len() / particles - 1
        }
    }

    /// Validates `params`, sets up the grid and removes all particles.
    pub fn configure(&mut self, params: &Params) -> Result<(), WorldError> {
        params.validate()?;
        let grid = Grid::new(&params.domain, params.support()).map_err(|e| CapacityError {
            what: Resource::Cells,
            needed: e.0,
            capacity: self.start.len(),
        })?;
        if grid.cells() + 1 > self.start.len() {
            return Err(CapacityError {
                what: Resource::Cells,
                needed: grid.cells() + 1,
                capacity: self.start.len(),
            }
            .into());
        }
        self.params = *params;
        // penetration barriers rounded to R once, so a particle placed on a barrier line
        // (rounded to R when pushed) is on it, not a rounding error past it
        let round = |b: Aabb| {
            let r = |v: f64| R::from_f64(v).to_f64();
            Aabb::new([r(b.min[0]), r(b.min[1])], [r(b.max[0]), r(b.max[1])])
        };
        self.params.barriers.container = params.barriers.container.map(round);
        for s in self.params.barriers.solids.iter_mut().flatten() {
            *s = round(*s);
        }
        let consts = Consts::<R>::new(params);
        if !consts.all_finite() || !grid.all_finite() {
            return Err(WorldError::NotRepresentable);
        }
        self.consts = consts;
        self.grid = grid;
        self.configured = true;
        self.n = 0;
        self.step = 0;
        Ok(())
    }

    /// Adds a particle of `kind` ([`World::push_fluid`], [`World::push_wall`]); returns its
    /// index. Refused: no parameters yet, a full world, a value that is not finite (or not
    /// representable in `R`), a mass or (fluid) density that is not > 0.
    pub fn push(&mut self, kind: Kind, p: &ParticleInit) -> Result<u32, WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let index = self.n as u32;
        if self.n >= self.kind.len() {
            return Err(CapacityError {
                what: Resource::Particles,
                needed: self.n + 1,
                capacity: self.kind.len(),
            }
            .into());
        }
        let vals = [p.x[0], p.x[1], p.v[0], p.v[1], p.rho, p.mass];
        // finite as f64 and still finite once converted to R (1e39 is not an f32)
        if vals.iter().any(|v| !v.is_finite() || !R::from_f64(*v).is_finite()) {
            return Err(WorldError::NonFiniteInput { index });
        }
        if p.mass <= 0.0 || (kind == Kind::Fluid && p.rho <= 0.0) {
            return Err(WorldError::NonPositiveInput { index });
        }
        if self.aux() && self.n >= self.xsx.len() {
            return Err(CapacityError {
                what: Resource::Auxiliary,
                needed: self.n + 1,
                capacity: self.xsx.len(),
            }
            .into());
        }
        if self.params.needs_strain() && self.n >= self.exx.len() {
            return Err(CapacityError {
                what: Resource::Strain,
                needed: self.n + 1,
                capacity: self.exx.len(),
            }
            .into());
        }
        let i = self.n;
        let rho = if kind == Kind::Wall {
            self.consts.rho0
        } else {
            R::from_f64(p.rho)
        };
        self.kind[i] = kind;
        self.x[i] = R::from_f64(p.x[0]);
        self.y[i] = R::from_f64(p.x[1]);
        self.vx[i] = R::from_f64(p.v[0]);
        self.vy[i] = R::from_f64(p.v[1]);
        self.vpx[i] = self.vx[i];
        self.vpy[i] = self.vy[i];
        self.ax[i] = R::ZERO;
        self.ay[i] = R::ZERO;
        self.rho[i] = rho;
        self.rhoe[i] = rho;
        self.drho[i] = R::ZERO;
        self.p[i] = self.consts.pressure(rho);
        self.m[i] = R::from_f64(p.mass);
        if self.params.needs_strain() {
            self.exx[i] = R::ZERO;
            self.exy[i] = R::ZERO;
            self.eyy[i] = R::ZERO;
        }
        if self.aux() {
            self.xsx[i] = R::ZERO;
            self.xsy[i] = R::ZERO;
            self.u[i] = R::ZERO;
            self.ue[i] = R::ZERO;
            self.du[i] = R::ZERO;
            self.fbx[i] = R::ZERO;
            self.fby[i] = R::ZERO;
            self.gvx[i] = self.vx[i];
            self.gvy[i] = self.vy[i];
            self.tvx[i] = R::ZERO;
            self.tvy[i] = R::ZERO;
            self.wp[i] = R::ZERO;
            self.wrho[i] = R::ZERO;
            self.grx[i] = R::ZERO;
            self.gry[i] = R::ZERO;
            self.lam[i] = R::ZERO;
            self.shx[i] = R::ZERO;
            self.shy[i] = R::ZERO;
        }
        self.n += 1;
        Ok(index)
    }

    /// Adds a fluid particle; returns its index.
    pub fn push_fluid(&mut self, p: &ParticleInit) -> Result<u32, WorldError> {
        self.push(Kind::Fluid, p)
    }

    /// Adds a wall particle (fixed, prescribed velocity, density ρ0); returns its index.
    pub fn push_wall(&mut self, p: &ParticleInit) -> Result<u32, WorldError> {
        self.push(Kind::Wall, p)
    }

    /// The terms particle `i` added to the last step's measured wall force
    /// ([`StepReport::wall_force`](crate::StepReport)): `[m aₓ, m a_y]` of its acceleration
    /// by the measured walls in the force pass, then `[m Δvₓ, m Δv_y] / dt` of the collision
    /// impulse's share (zero without the impulse). Zero for a wall particle and when no wall
    /// is measured. [`World::sum_wall_force`] of every particle's terms in index order is the
    /// report's force, bit for bit (a decomposed run sums them in the global order).
    pub fn wall_force_terms(&self, i: usize) -> [R; 4] {
        if self.params.measured_walls.is_none() || i >= self.na() || self.kind[i] != Kind::Fluid {
            return [R::ZERO; 4];
        }
        let m = self.m[i];
        let (jx, jy) = if self.consts.wall.impulse().is_some() {
            let inv_dt = R::from_f64(1.0 / self.params.dt);
            (m * self.wp[i] * inv_dt, m * self.wrho[i] * inv_dt)
        } else {
            (R::ZERO, R::ZERO)
        };
        [m * self.fbx[i], m * self.fby[i], jx, jy]
    }

    /// The measured wall force from terms of [`World::wall_force_terms`] (in index order for
    /// the report's bits), summed as the step sums it: each part subtracted in `R`, then the
    /// force pass's and the impulse's (when the wall model has one) converted and added.
    pub fn sum_wall_force(&self, terms: impl Iterator<Item = [R; 4]>) -> [f64; 2] {
        let (mut f, mut j) = ([R::ZERO; 2], [R::ZERO; 2]);
        for t in terms {
            f[0] -= t[0];
            f[1] -= t[1];
            j[0] -= t[2];
            j[1] -= t[3];
        }
        let mut out = [f[0].to_f64(), f[1].to_f64()];
        if self.consts.wall.impulse().is_some() {
            out[0] += j[0].to_f64();
            out[1] += j[1].to_f64();
        }
        out
    }

    /// The largest squared fluid speed at which the next step will evaluate its rates (the
    /// predicted velocity, computed as the step computes it): what δ⁺ shifting scales with.
    pub fn predicted_speed2(&self) -> R {
        let mut u2 = R::ZERO;
        for i in 0..self.n {
            if self.kind[i] == Kind::Fluid {
                let (vx, vy) = if self.step > 0 {
                    (self.vx[i] + self.consts.half_dt * self.ax[i], self.vy[i] + self.consts.half_dt * self.ay[i])
                } else {
                    (self.vx[i], self.vy[i])
                };
                u2 = u2.max(vx * vx + vy * vy);
            }
        }
        u2
    }

    /// Includes a squared fluid speed reached outside this world in the shift's scale (the
    /// largest fluid speed of the whole flow): a part of a decomposed domain sets the largest
    /// [`World::predicted_speed2`] of all parts before each step, and so shifts as the whole
    /// domain in one world would. `None` (the default) uses this world's own fluid only.
    pub fn set_external_speed2(&mut self, u2: Option<R>) {
        self.external_speed2 = u2;
    }

    /// Changes the body force (m/s²) from the next step on, e.g. for a flow-rate controller.
    /// Non-finite values are refused.
    pub fn set_body_force(&mut self, f: [f64; 2]) -> Result<(), WorldError> {
        if !(f[0].is_finite() && f[1].is_finite()) {
            return Err(ParamError::NotFinite { what: crate::error::Param::BodyForce, index: 0, value: f[0] }.into());
        }
        self.params.body_force = f;
        self.consts.body = [R::from_f64(f[0]), R::from_f64(f[1])];
        Ok(())
    }

    /// Particles stored.
    pub fn len(&self) -> usize {
        self.n
    }
    /// No particles.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Simulated time, `steps × dt` (never an accumulated sum).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.params.dt
    }
    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// Grid cells along x and y.
    pub fn grid_dims(&self) -> [u32; 2] {
        self.grid.dims()
    }
    /// Particle kinds.
    pub fn kinds(&self) -> &[Kind] {
        &self.kind[..self.n]
    }
    /// x coordinates.
    pub fn x(&self) -> &[R] {
        &self.x[..self.n]
    }
    /// y coordinates.
    pub fn y(&self) -> &[R] {
        &self.y[..self.n]
    }
    /// x velocities (the leapfrog's half-step velocity; walls: prescribed).
    pub fn vx(&self) -> &[R] {
        &self.vx[..self.n]
    }
    /// y velocities.
    pub fn vy(&self) -> &[R] {
        &self.vy[..self.n]
    }
    /// Densities (the integrated value).
    pub fn rho(&self) -> &[R] {
        &self.rho[..self.n]
    }
    /// Pressures at the last evaluation.
    pub fn p(&self) -> &[R] {
        &self.p[..self.n]
    }

    /// Densities at the last evaluation (the leapfrog's full-step values; a generalised wall's
    /// extrapolated density).
    pub fn rho_eval(&self) -> &[R] {
        &self.rhoe[..self.n]
    }

    /// The velocities the viscous terms saw at the last evaluation: the fluid's, and a
    /// generalised wall's extrapolated ones (no-slip or free-slip); otherwise the velocities.
    pub fn viscous_velocity(&self) -> (&[R], &[R]) {
        if self.consts.generalised {
            (&self.gvx[..self.n], &self.gvy[..self.n])
        } else {
            (&self.vpx[..self.n], &self.vpy[..self.n])
        }
    }

    /// `ṽ - v` of the transport-velocity formulation at the last evaluation (empty when off).
    pub fn transport_shift(&self) -> (&[R], &[R]) {
        if self.consts.transport_on {
            (&self.tvx[..self.n], &self.tvy[..self.n])
        } else {
            (&[], &[])
        }
    }

    /// The renormalised density gradient of δ-SPH diffusion at the last evaluation (empty when
    /// off; zero for walls and where the renormalisation matrix is singular).
    pub fn density_gradient(&self) -> (&[R], &[R]) {
        if self.consts.delta_sph {
            (&self.grx[..self.n], &self.gry[..self.n])
        } else {
            (&[], &[])
        }
    }

    /// `λ` of the free-surface detection at the last evaluation (δ⁺ shifting; empty when off;
    /// zero for walls): about 1 inside the fluid, about 0.5 on a free surface.
    pub fn surface_lambda(&self) -> &[R] {
        if self.consts.shift_on {
            &self.lam[..self.n]
        } else {
            &[]
        }
    }

    /// The δ⁺ shift `δr` of the last step's drift (empty when off; zero for walls).
    pub fn shift(&self) -> (&[R], &[R]) {
        if self.consts.shift_on {
            (&self.shx[..self.n], &self.shy[..self.n])
        } else {
            (&[], &[])
        }
    }

    /// Masses.
    pub fn mass(&self) -> &[R] {
        &self.m[..self.n]
    }
    /// Strain rate `(ε_xx, ε_xy, ε_yy)` at the last evaluation (empty unless the scene has the
    /// stress viscosity).
    pub fn strain_rate(&self) -> (&[R], &[R], &[R]) {
        let ns = self.ns();
        (&self.exx[..ns], &self.exy[..ns], &self.eyy[..ns])
    }
    /// Accelerations at the last evaluation.
    pub fn acceleration(&self) -> (&[R], &[R]) {
        (&self.ax[..self.n], &self.ay[..self.n])
    }
    /// Internal energies (empty unless the scene uses the energy equation or XSPH).
    pub fn energy(&self) -> &[R] {
        &self.u[..self.na()]
    }

}

mod diagnostics;
mod reorder;
mod state;
pub use state::digest_state;
mod step;
#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests;

#[cfg(feature = "alloc")]
impl<R: Real> WorldIn<R, Heap> {
    /// An empty, unconfigured world with run-time capacities, its buffers allocated now (the
    /// step allocates nothing). `cap.aux`, `cap.copy` and `cap.strain` are 0 or at least
    /// `cap.particles`.
    /// Refused with the bytes asked for when the allocator cannot provide them.
    pub fn with_capacity(cap: Capacity) -> Result<Self, usize> {
        let z = R::ZERO;
        Ok(Self {
            params: Params::DEFAULT,
            consts: Consts::EMPTY,
            grid: Grid::EMPTY,
            configured: false,
            n: 0,
            step: 0,
            kind: boxed(cap.particles, Kind::Fluid)?,
            x: boxed(cap.particles, z)?,
            y: boxed(cap.particles, z)?,
            vx: boxed(cap.particles, z)?,
            vy: boxed(cap.particles, z)?,
            vpx: boxed(cap.particles, z)?,
            vpy: boxed(cap.particles, z)?,
            ax: boxed(cap.particles, z)?,
            ay: boxed(cap.particles, z)?,
            rho: boxed(cap.particles, z)?,
            rhoe: boxed(cap.particles, z)?,
            drho: boxed(cap.particles, z)?,
            p: boxed(cap.particles, z)?,
            m: boxed(cap.particles, z)?,
            exx: boxed(cap.strain, z)?,
            exy: boxed(cap.strain, z)?,
            eyy: boxed(cap.strain, z)?,
            xsx: boxed(cap.aux, z)?,
            xsy: boxed(cap.aux, z)?,
            u: boxed(cap.aux, z)?,
            ue: boxed(cap.aux, z)?,
            du: boxed(cap.aux, z)?,
            fbx: boxed(cap.aux, z)?,
            fby: boxed(cap.aux, z)?,
            gvx: boxed(cap.aux, z)?,
            gvy: boxed(cap.aux, z)?,
            tvx: boxed(cap.aux, z)?,
            tvy: boxed(cap.aux, z)?,
            wp: boxed(cap.aux, z)?,
            wrho: boxed(cap.aux, z)?,
            grx: boxed(cap.aux, z)?,
            gry: boxed(cap.aux, z)?,
            lam: boxed(cap.aux, z)?,
            shx: boxed(cap.aux, z)?,
            shy: boxed(cap.aux, z)?,
            start: boxed(cap.cells, 0)?,
            sorted: boxed(cap.particles, 0)?,
            xs: boxed(cap.copy, z)?,
            ys: boxed(cap.copy, z)?,
            keys: boxed(cap.copy, 0)?,
            list: boxed_atomic(cap.list_len())?,
            external_speed2: None,
        })
    }
}

impl<R: Real, const N: usize, const C: usize, const A: usize, const S: usize> Default
    for World<R, N, C, A, S>
{
    fn default() -> Self {
        Self::new()
    }
}

struct EvalSummary<R> {
    wall_force: [f64; 2],
    vmax: R,
    amax: R,
    max_neighbours: u32,
    coincident: u32,
    pairs: u64,
}

