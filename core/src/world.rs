//! The world: particle storage with compile-time capacity, and the WCSPH step.
//!
//! Storage is structure-of-arrays in fixed-size arrays (`N` particles, `C` cell slots), so a
//! world can live in a `static` on a microcontroller and never allocates. The stage functions
//! in [`crate::stages`] work on slices and are written in gather form: each computes the sums of
//! one particle from read-only inputs and writes only that particle's outputs, so the result does
//! not depend on the order in which particles are visited or on how a caller splits them.

use crate::exec::{self, Executor, Optional, Serial, Stage};
use crate::grid::{self, Bins, Grid, NO_CELL};
use crate::kernel::{CubicSpline, Kernel, KernelKind, Quintic, WendlandC2};
use crate::params::{Aabb, DensityMethod, DiffusionForm, ParamError, Params, WallSums};
use crate::real::Real;
use crate::report::{DtLimits, StepReport};
use crate::wall::{Contacts, ImpulseConsts};
use crate::batch::Near;
use crate::stages::{Consts, Ctx, Fields, ForceScratch, Kind, PairStats, StrainScratch, WallState};

/// What ran out of room.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resource {
    /// Particle slots (`N`).
    Particles,
    /// Grid cell slots (`C`; the grid needs its cell count + 1).
    Cells,
    /// Auxiliary slots (`A`) for the energy equation, XSPH, a measured wall, the generalised
    /// wall and the transport velocity.
    Auxiliary,
}

/// A compile-time capacity was too small.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CapacityError {
    /// What ran out.
    pub what: Resource,
    /// How many were needed.
    pub needed: usize,
    /// How many there are.
    pub capacity: usize,
}

impl core::fmt::Display for CapacityError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let what = match self.what {
            Resource::Particles => "particles",
            Resource::Cells => "grid cells",
            Resource::Auxiliary => "auxiliary (energy, XSPH, measured wall, generalised wall, transport velocity) slots",
        };
        write!(
            f,
            "capacity exceeded: {} {what} needed, capacity {}",
            self.needed, self.capacity
        )
    }
}

impl core::error::Error for CapacityError {}

/// Why a world could not be set up or stepped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WorldError {
    /// Invalid parameters.
    Param(ParamError),
    /// A capacity is too small.
    Capacity(CapacityError),
    /// A particle value is not finite (index of the particle being added).
    NonFiniteInput {
        /// Index the particle would have had.
        index: u32,
    },
    /// A mass or density that is not > 0.
    NonPositiveInput {
        /// Index the particle would have had.
        index: u32,
    },
    /// `step` or `push_*` before `configure`.
    NotConfigured,
    /// A [`State`] whose arrays have different lengths.
    StateMismatch,
    /// A parameter, or a constant derived from the parameters (c², the kernel normalisation,
    /// the grid's cells per metre, ...), is not finite in the world's scalar type.
    NotRepresentable,
}

impl From<ParamError> for WorldError {
    fn from(e: ParamError) -> Self {
        WorldError::Param(e)
    }
}
impl From<CapacityError> for WorldError {
    fn from(e: CapacityError) -> Self {
        WorldError::Capacity(e)
    }
}

impl core::fmt::Display for WorldError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WorldError::Param(e) => write!(f, "{e}"),
            WorldError::Capacity(e) => write!(f, "{e}"),
            WorldError::NonFiniteInput { index } => {
                write!(
                    f,
                    "particle {index}: position, velocity, density or mass is not finite"
                )
            }
            WorldError::NonPositiveInput { index } => {
                write!(f, "particle {index}: mass and density must be > 0")
            }
            WorldError::NotConfigured => {
                write!(f, "the world has no parameters yet (configure first)")
            }
            WorldError::StateMismatch => write!(f, "a saved state's arrays differ in length"),
            WorldError::NotRepresentable => write!(
                f,
                "a parameter or a constant derived from it is out of range of the scalar type \
                 (rescale the scene)"
            ),
        }
    }
}

impl core::error::Error for WorldError {}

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

/// A fluid world of at most `N` particles on a grid of at most `C - 1` cells, computing in `R`.
///
/// `A` is the capacity of the auxiliary arrays that only some scenes need: the internal energy
/// (three values per particle) and the XSPH correction (two). A scene that asks for neither
/// does not pay for them: with the default `A = 0` they take no memory, and a scene that does
/// ask needs `A >= ` its particle count.
///
/// `S` is the capacity of a copy of the positions in grid-cell order that the pair scans read
/// contiguously (two values per particle). The default `S = N` keeps it; `S = 0` saves its
/// memory (for small targets) and the scans read the positions through the cell index instead:
/// the same pairs in the same order, the same bits, somewhat slower.
///
/// Particles keep the index they were added with. Fluid and wall particles may be interleaved.
pub struct World<R: Real, const N: usize, const C: usize, const A: usize = 0, const S: usize = N> {
    params: Params,
    consts: Consts<R>,
    grid: Grid<R>,
    configured: bool,
    n: usize,
    step: u64,
    kind: [Kind; N],
    x: [R; N],
    y: [R; N],
    /// Velocity at the half step (the leapfrog's stored velocity); walls: prescribed.
    vx: [R; N],
    vy: [R; N],
    /// Velocity at the full step, where rates are evaluated.
    vpx: [R; N],
    vpy: [R; N],
    ax: [R; N],
    ay: [R; N],
    /// Integrated density (half step for the continuity equation).
    rho: [R; N],
    /// Density where rates are evaluated.
    rhoe: [R; N],
    drho: [R; N],
    p: [R; N],
    m: [R; N],
    exx: [R; N],
    exy: [R; N],
    eyy: [R; N],
    xsx: [R; A],
    xsy: [R; A],
    u: [R; A],
    ue: [R; A],
    du: [R; A],
    fbx: [R; A],
    fby: [R; A],
    /// The wall state ([`WallSums::Generalised`], transport velocity): the velocity the
    /// viscous terms see, `ṽ - v`, and the wall pressures and densities before they are copied.
    gvx: [R; A],
    gvy: [R; A],
    tvx: [R; A],
    tvy: [R; A],
    wp: [R; A],
    wrho: [R; A],
    /// The renormalised density gradient (δ-SPH); `λ` of the free-surface detection and the
    /// shift `δr` (δ⁺ shifting).
    grx: [R; A],
    gry: [R; A],
    lam: [R; A],
    shx: [R; A],
    shy: [R; A],
    start: [u32; C],
    sorted: [u32; N],
    /// Positions in cell order (`xs[k] = x[sorted[k]]`), for the pair scans, when `S >= n`.
    xs: [R; S],
    ys: [R; S],
}

impl<R: Real, const N: usize, const C: usize, const A: usize, const S: usize> World<R, N, C, A, S> {
    /// An empty, unconfigured world (`const`, so it can be a `static`).
    pub const fn new() -> Self {
        Self {
            params: Params::DEFAULT,
            consts: Consts::EMPTY,
            grid: Grid::EMPTY,
            configured: false,
            n: 0,
            step: 0,
            kind: [Kind::Fluid; N],
            x: [R::ZERO; N],
            y: [R::ZERO; N],
            vx: [R::ZERO; N],
            vy: [R::ZERO; N],
            vpx: [R::ZERO; N],
            vpy: [R::ZERO; N],
            ax: [R::ZERO; N],
            ay: [R::ZERO; N],
            rho: [R::ZERO; N],
            rhoe: [R::ZERO; N],
            drho: [R::ZERO; N],
            p: [R::ZERO; N],
            m: [R::ZERO; N],
            exx: [R::ZERO; N],
            exy: [R::ZERO; N],
            eyy: [R::ZERO; N],
            xsx: [R::ZERO; A],
            xsy: [R::ZERO; A],
            u: [R::ZERO; A],
            ue: [R::ZERO; A],
            du: [R::ZERO; A],
            fbx: [R::ZERO; A],
            fby: [R::ZERO; A],
            gvx: [R::ZERO; A],
            gvy: [R::ZERO; A],
            tvx: [R::ZERO; A],
            tvy: [R::ZERO; A],
            wp: [R::ZERO; A],
            wrho: [R::ZERO; A],
            grx: [R::ZERO; A],
            gry: [R::ZERO; A],
            lam: [R::ZERO; A],
            shx: [R::ZERO; A],
            shy: [R::ZERO; A],
            start: [0; C],
            sorted: [0; N],
            xs: [R::ZERO; S],
            ys: [R::ZERO; S],
        }
    }

    /// Bytes of static memory this world type takes.
    pub const fn static_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    /// Does the scene need the auxiliary arrays (energy, XSPH, a measured wall, the
    /// generalised wall, the transport velocity, δ-SPH diffusion or shifting)?
    fn aux(&self) -> bool {
        self.params.energy
            || self.params.xsph > 0.0
            || self.params.measured_walls.is_some()
            || self.wall_state_on()
    }

    /// Does the step run the wall-state pass ([`Ctx::wall_state`])?
    fn wall_state_on(&self) -> bool {
        matches!(self.params.wall_sums, WallSums::Generalised { .. })
            || self.params.transport_pressure > 0.0
            || (self.params.density_diffusion > 0.0 && self.params.diffusion_form == DiffusionForm::DeltaSph)
            || self.params.shifting.factor > 0.0
    }

    /// Length of the auxiliary slices in use.
    fn na(&self) -> usize {
        if self.aux() {
            self.n
        } else {
            0
        }
    }

    /// Particle capacity `N`.
    pub const fn capacity() -> usize {
        N
    }

    /// Validates `params`, sets up the grid and removes all particles.
    pub fn configure(&mut self, params: &Params) -> Result<(), WorldError> {
        params.validate()?;
        let grid = Grid::new(&params.domain, params.support()).map_err(|e| CapacityError {
            what: Resource::Cells,
            needed: e.0,
            capacity: C,
        })?;
        if grid.cells() + 1 > C {
            return Err(CapacityError {
                what: Resource::Cells,
                needed: grid.cells() + 1,
                capacity: C,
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

    fn push(&mut self, kind: Kind, p: &ParticleInit) -> Result<u32, WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let index = self.n as u32;
        if self.n >= N {
            return Err(CapacityError {
                what: Resource::Particles,
                needed: self.n + 1,
                capacity: N,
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
        if self.aux() && self.n >= A {
            return Err(CapacityError {
                what: Resource::Auxiliary,
                needed: self.n + 1,
                capacity: A,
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
        self.exx[i] = R::ZERO;
        self.exy[i] = R::ZERO;
        self.eyy[i] = R::ZERO;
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

    /// Changes the body force (m/s²) from the next step on, e.g. for a flow-rate controller.
    /// Non-finite values are refused.
    pub fn set_body_force(&mut self, f: [f64; 2]) -> Result<(), WorldError> {
        if !(f[0].is_finite() && f[1].is_finite()) {
            return Err(ParamError::NotFinite { what: crate::params::Param::BodyForce, index: 0, value: f[0] }.into());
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
    /// Strain rate `(ε_xx, ε_xy, ε_yy)` at the last evaluation (stress viscosity only).
    pub fn strain_rate(&self) -> (&[R], &[R], &[R]) {
        (
            &self.exx[..self.n],
            &self.exy[..self.n],
            &self.eyy[..self.n],
        )
    }
    /// Accelerations at the last evaluation.
    pub fn acceleration(&self) -> (&[R], &[R]) {
        (&self.ax[..self.n], &self.ay[..self.n])
    }
    /// Internal energies (empty unless the scene uses the energy equation or XSPH).
    pub fn energy(&self) -> &[R] {
        &self.u[..self.na()]
    }

    /// Reorders the fluid particles into cell order, so that a cell's neighbours lie close
    /// together in memory. Wall particles keep their indices (and so does a measured wall
    /// range); the fluid particles are redistributed over the fluid slots in the order of the
    /// grid cells (row by row), particles of one cell in their current index order, fluid
    /// outside the domain last. `ids` (one entry per particle) is permuted alongside, so a
    /// caller that starts with `ids[i] = i` always knows each particle's original index.
    ///
    /// The new order is a function of the state alone, so a run that sorts at the same steps
    /// stays deterministic; its digest differs from an unsorted run's (sums meet neighbours in
    /// another order), and the sort interval is part of a scene's numerics. Allocates nothing:
    /// the permutation is built in the grid's index array and applied in place by cycles.
    pub fn sort_by_cell(&mut self, ids: &mut [u32]) -> Result<(), WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let n = self.n;
        if ids.len() != n {
            return Err(WorldError::StateMismatch);
        }
        let binned =
            grid::bin(&self.grid, &self.x[..n], &self.y[..n], &mut self.start, &mut self.sorted[..n])
                as usize;
        // fluid particles in cell order, then fluid outside the grid, compacted in `sorted`
        let mut nf = 0;
        for k in 0..binned {
            let j = self.sorted[k];
            if self.kind[j as usize] == Kind::Fluid {
                self.sorted[nf] = j;
                nf += 1;
            }
        }
        for i in 0..n {
            if self.kind[i] == Kind::Fluid && self.grid.cell_of(self.x[i], self.y[i]) == NO_CELL {
                self.sorted[nf] = i as u32;
                nf += 1;
            }
        }
        // gather list: the k-th fluid slot receives the k-th entry; walls stay. Filled from the
        // back, which never overwrites an entry still to be read (slot >= k).
        let mut k = nf;
        for slot in (0..n).rev() {
            if self.kind[slot] == Kind::Fluid {
                k -= 1;
                self.sorted[slot] = self.sorted[k];
            } else {
                self.sorted[slot] = slot as u32;
            }
        }
        let na = self.na();
        let World {
            sorted, x, y, vx, vy, vpx, vpy, ax, ay, rho, rhoe, drho, p, m, exx, exy, eyy, xsx,
            xsy, u, ue, du, fbx, fby, ..
        } = self;
        let mut main: [&mut [R]; 17] = [
            &mut x[..n], &mut y[..n], &mut vx[..n], &mut vy[..n], &mut vpx[..n], &mut vpy[..n],
            &mut ax[..n], &mut ay[..n], &mut rho[..n], &mut rhoe[..n], &mut drho[..n],
            &mut p[..n], &mut m[..n], &mut exx[..n], &mut exy[..n], &mut eyy[..n],
            &mut xsx[..na],
        ];
        let mut aux: [&mut [R]; 6] =
            [&mut xsy[..na], &mut u[..na], &mut ue[..na], &mut du[..na], &mut fbx[..na], &mut fby[..na]];
        // new[slot] = old[order[slot]], cycle by cycle; the top bit marks a finished slot
        const DONE: u32 = 1 << 31;
        let order = &mut sorted[..n];
        for first in 0..n {
            if order[first] & DONE != 0 {
                continue;
            }
            let mut saved_main = [R::ZERO; 17];
            let mut saved_aux = [R::ZERO; 6];
            for (v, a) in saved_main.iter_mut().zip(main.iter()) {
                *v = a.get(first).copied().unwrap_or(R::ZERO);
            }
            for (v, a) in saved_aux.iter_mut().zip(aux.iter()) {
                *v = a.get(first).copied().unwrap_or(R::ZERO);
            }
            let saved_id = ids[first];
            let mut slot = first;
            loop {
                let from = (order[slot] & !DONE) as usize;
                order[slot] |= DONE;
                if from == first {
                    for (a, v) in main.iter_mut().zip(saved_main) {
                        if let Some(dst) = a.get_mut(slot) {
                            *dst = v;
                        }
                    }
                    for (a, v) in aux.iter_mut().zip(saved_aux) {
                        if let Some(dst) = a.get_mut(slot) {
                            *dst = v;
                        }
                    }
                    ids[slot] = saved_id;
                    break;
                }
                for a in main.iter_mut().chain(aux.iter_mut()) {
                    if from < a.len() {
                        a[slot] = a[from];
                    }
                }
                ids[slot] = ids[from];
                slot = from;
            }
        }
        for o in order.iter_mut() {
            *o &= !DONE;
        }
        Ok(())
    }

    /// The state, for a checkpoint.
    pub fn state(&self) -> State<'_, R> {
        let n = self.n;
        State {
            step: self.step,
            kind: &self.kind[..n],
            x: &self.x[..n],
            y: &self.y[..n],
            vx: &self.vx[..n],
            vy: &self.vy[..n],
            rho: &self.rho[..n],
            drho: &self.drho[..n],
            ax: &self.ax[..n],
            ay: &self.ay[..n],
            u: &self.u[..self.na()],
            du: &self.du[..self.na()],
            mass: &self.m[..n],
        }
    }

    /// Configures the world with `params` and loads a saved state: the next step continues
    /// bit for bit as the saved world would have.
    pub fn restore(&mut self, params: &Params, s: &State<'_, R>) -> Result<(), WorldError> {
        let n = s.kind.len();
        let lens = [
            s.x.len(),
            s.y.len(),
            s.vx.len(),
            s.vy.len(),
            s.rho.len(),
            s.drho.len(),
            s.ax.len(),
            s.ay.len(),
            s.mass.len(),
        ];
        let aux_ok = |l: usize| l == n || l == 0;
        if lens.iter().any(|&l| l != n) || !aux_ok(s.u.len()) || s.u.len() != s.du.len() {
            return Err(WorldError::StateMismatch);
        }
        self.configure(params)?;
        if n > N {
            return Err(CapacityError {
                what: Resource::Particles,
                needed: n,
                capacity: N,
            }
            .into());
        }
        for i in 0..n {
            let init = ParticleInit {
                x: [s.x[i].to_f64(), s.y[i].to_f64()],
                v: [s.vx[i].to_f64(), s.vy[i].to_f64()],
                rho: self.params.rho0,
                mass: 1.0,
            };
            self.push(s.kind[i], &init)?;
            // exact values, not their f64 round trip
            self.x[i] = s.x[i];
            self.y[i] = s.y[i];
            self.vx[i] = s.vx[i];
            self.vy[i] = s.vy[i];
            self.vpx[i] = s.vx[i];
            self.vpy[i] = s.vy[i];
            self.rho[i] = s.rho[i];
            self.rhoe[i] = s.rho[i];
            self.drho[i] = s.drho[i];
            self.ax[i] = s.ax[i];
            self.ay[i] = s.ay[i];
            if self.aux() {
                self.u[i] = s.u.get(i).copied().unwrap_or(R::ZERO);
                self.du[i] = s.du.get(i).copied().unwrap_or(R::ZERO);
            }
            self.m[i] = s.mass[i];
            self.p[i] = self.consts.pressure(self.rhoe[i]);
        }
        self.step = s.step;
        Ok(())
    }

    /// FNV-1a (64 bit) over the step count and the bit patterns of every value the next step
    /// depends on: kind, position, half-step velocity, density, density rate, acceleration,
    /// energy and its rate, for every particle in index order. NaNs hash canonically.
    pub fn digest(&self) -> u64 {
        let mut h = crate::digest::Fnv1a::new();
        h.write_u64(self.step);
        h.write_u64(self.n as u64);
        let na = self.na();
        for i in 0..self.n {
            h.write_u64(self.kind[i] as u64);
            // energy and its rate are hashed as 0 when the scene does not use them, so worlds
            // with and without auxiliary storage hash alike
            let (u, du) = if i < na {
                (self.u[i], self.du[i])
            } else {
                (R::ZERO, R::ZERO)
            };
            for v in [
                self.x[i],
                self.y[i],
                self.vx[i],
                self.vy[i],
                self.rho[i],
                self.drho[i],
                self.ax[i],
                self.ay[i],
                u,
                du,
            ] {
                h.write_u64(v.digest_bits());
            }
        }
        h.finish()
    }

    /// Evaluates the rates at the current state without advancing it and returns the time-step
    /// limits they imply (for checking a time step before a run). Only valid before the first
    /// step; afterwards it returns the limits of the last step's report.
    pub fn initial_limits(&mut self) -> Result<DtLimits, WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let summary = self.evaluate(&Serial);
        Ok(self.limits(summary.vmax, summary.amax))
    }

    fn limits(&self, vmax: R, amax: R) -> DtLimits {
        let h = self.params.h;
        let vmax = vmax.to_f64();
        let amax = amax.to_f64();
        DtLimits {
            cfl: 0.25 * h / (self.params.c + vmax),
            viscous: if self.params.nu > 0.0 {
                0.125 * h * h / self.params.nu
            } else {
                f64::INFINITY
            },
            force: if amax > 0.0 {
                0.25 * libm::sqrt(h / amax)
            } else {
                f64::INFINITY
            },
        }
    }

    /// One leapfrog step (SPEC §4). The stages, in order: predict → bin particles → density →
    /// EOS → strain rate → forces (pressure, viscous, body, wall model) → integrate →
    /// diagnostics.
    pub fn step(&mut self) -> Result<StepReport, WorldError> {
        self.step_with(&Serial)
    }

    /// [`World::step`] with the per-particle loops run by `exec` (e.g. over threads). The result
    /// is bit-identical to the serial step whatever the executor does. `exec` is told as each
    /// stage begins ([`Executor::stage`]), so a host can time the stages with the same numerics.
    pub fn step_with<E: Executor>(&mut self, exec: &E) -> Result<StepReport, WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let n = self.n;
        let c = self.consts;
        let continuity = matches!(self.params.density, DensityMethod::Continuity);

        // predict: values at the full step, from the half-step state and the last rates
        exec.stage(Stage::Predict);
        let generalised = c.generalised;
        for i in 0..n {
            if self.kind[i] != Kind::Fluid {
                // a generalised wall's evaluation density is recomputed from the fluid every
                // step; until then it is its rest density (what a restored world starts from)
                if generalised {
                    self.rhoe[i] = self.rho[i];
                }
                continue;
            }
            if self.step > 0 {
                self.vpx[i] = self.vx[i] + c.half_dt * self.ax[i];
                self.vpy[i] = self.vy[i] + c.half_dt * self.ay[i];
                if continuity {
                    self.rhoe[i] = self.rho[i] + c.half_dt * self.drho[i];
                }
                if c.energy {
                    self.ue[i] = self.u[i] + c.half_dt * self.du[i];
                }
            } else {
                self.vpx[i] = self.vx[i];
                self.vpy[i] = self.vy[i];
                self.rhoe[i] = self.rho[i];
                if c.energy {
                    self.ue[i] = self.u[i];
                }
            }
        }

        let mut eval = self.evaluate(exec);

        // integrate
        exec.stage(Stage::Integrate);
        let first = self.step == 0;
        let kdt = if first { c.half_dt } else { c.dt };
        // the collision wall's impulse acts between the kick and the drift
        let impulse = c.wall.impulse();
        for i in 0..n {
            if self.kind[i] != Kind::Fluid {
                continue;
            }
            self.vx[i] += kdt * self.ax[i];
            self.vy[i] += kdt * self.ay[i];
            if let Some(f) = &c.fringe {
                (self.vx[i], self.vy[i]) = f.relax(self.x[i], self.y[i], self.vx[i], self.vy[i], kdt);
            }
            if continuity {
                self.rho[i] += kdt * self.drho[i];
            } else {
                self.rho[i] = self.rhoe[i];
            }
            if c.energy {
                self.u[i] += kdt * self.du[i];
            }
            if c.xsph_on {
                self.vx[i] += self.xsx[i];
                self.vy[i] += self.xsy[i];
            }
            if impulse.is_none() {
                self.drift(i);
            }
        }
        if let Some(k) = impulse {
            let f = self.collide(exec, k);
            eval.body_force[0] += f[0];
            eval.body_force[1] += f[1];
            for i in 0..n {
                if self.kind[i] != Kind::Fluid {
                    continue;
                }
                self.vx[i] = self.vpx[i];
                self.vy[i] = self.vpy[i];
                self.drift(i);
            }
        }
        self.step += 1;

        exec.stage(Stage::Diagnose);
        let report = self.diagnose(&eval);
        exec.stage(Stage::Done);
        Ok(report)
    }

    /// Moves fluid particle i over the step with its velocity, plus `ṽ - v` with the
    /// transport velocity, plus the shift `δr` with shifting.
    #[inline(always)]
    fn drift(&mut self, i: usize) {
        let dt = self.consts.dt;
        let (mut vx, mut vy) = (self.vx[i], self.vy[i]);
        if self.consts.transport_on {
            vx += self.tvx[i];
            vy += self.tvy[i];
        }
        let (mut x, mut y) = (self.x[i] + dt * vx, self.y[i] + dt * vy);
        if self.consts.shift_on {
            x += self.shx[i];
            y += self.shy[i];
        }
        self.x[i] = self.grid.wrap(x, 0);
        self.y[i] = self.grid.wrap(y, 1);
    }

    /// The collision wall's impulse ([`crate::wall`]): the new velocities of the fluid
    /// particles from their velocities after the kick, into `vpx, vpy` (free once the rates are
    /// evaluated); the positions and their binning are still those of the evaluation. Returns the
    /// force of the impulse on the measured wall particles, `-Σ m_i Δv_i / dt` of their share.
    fn collide<E: Executor>(&mut self, exec: &E, k: ImpulseConsts<R>) -> [f64; 2] {
        let n = self.n;
        let cells = self.grid.cells();
        let na = self.na();
        let reach = (2.0 * self.params.wall.range()).min(self.params.support());
        let contacts = Contacts {
            r0sq: k.r0sq,
            five_over_dp2: k.five_over_dp2,
            approach_only: k.approach_only,
            guard: k.guard,
            normal: k.normal,
            guard_r2: R::from_f64(reach * reach),
            reach: R::from_f64(if k.guard { reach } else { self.params.wall.range() }),
            inv_dt: R::from_f64(1.0 / self.params.dt),
            measured: self.consts.measured,
            grid: &self.grid,
            bins: Bins {
                start: &self.start[..cells + 1],
                sorted: &self.sorted[..n],
            },
            kind: &self.kind[..n],
            x: &self.x[..n],
            y: &self.y[..n],
            vx: &self.vx[..n],
            vy: &self.vy[..n],
        };
        let out = (
            (&mut self.vpx[..n], &mut self.vpy[..n]),
            (Optional(&mut self.fbx[..na]), Optional(&mut self.fby[..na])),
        );
        exec::fill(exec, 0, out, n, &|i| {
            let k = contacts.impulse(i);
            (((k.vx, k.vy), (k.mx, k.my)), ())
        });
        // the measured share, summed serially in index order (deterministic)
        let mut body = [R::ZERO; 2];
        if self.params.measured_walls.is_some() {
            let inv_dt = R::from_f64(1.0 / self.params.dt);
            for i in 0..na {
                if self.kind[i] == Kind::Fluid {
                    body[0] -= self.m[i] * self.fbx[i] * inv_dt;
                    body[1] -= self.m[i] * self.fby[i] * inv_dt;
                }
            }
        }
        [body[0].to_f64(), body[1].to_f64()]
    }

    /// Bins the particles and evaluates every rate at the current (predicted) state.
    fn evaluate<E: Executor>(&mut self, exec: &E) -> EvalSummary<R> {
        let n = self.n;
        exec.stage(Stage::Bin);
        grid::bin(
            &self.grid,
            &self.x[..n],
            &self.y[..n],
            &mut self.start,
            &mut self.sorted[..n],
        );
        if S >= n {
            // the cell-order copy of the positions, `xs[k] = x[sorted[k]]` for the binned
            // particles, split over the executor: each slot is one read, so any split gives the
            // same copy
            let binned = (self.start[self.grid.cells()] as usize).min(n);
            let (x, y, sorted) = (&self.x[..n], &self.y[..n], &self.sorted[..binned]);
            let out = (&mut self.xs[..binned], &mut self.ys[..binned]);
            exec::fill(exec, 0, out, binned, &|k| {
                let j = sorted[k] as usize;
                ((x[j], y[j]), ())
            });
        }
        match self.params.kernel {
            KernelKind::Quintic => self.evaluate_with::<Quintic, E>(exec),
            KernelKind::CubicSpline => self.evaluate_with::<CubicSpline, E>(exec),
            KernelKind::WendlandC2 => self.evaluate_with::<WendlandC2, E>(exec),
        }
    }

    fn evaluate_with<K: Kernel, E: Executor>(&mut self, exec: &E) -> EvalSummary<R> {
        let n = self.n;
        let cells = self.grid.cells();
        let c = &self.consts;
        let grid = &self.grid;
        let bins = || Bins {
            start: &self.start[..cells + 1],
            sorted: &self.sorted[..n],
        };
        let continuity = matches!(self.params.density, DensityMethod::Continuity);
        let none: &[R] = &[];
        // the positions the pair scans read: the cell-order copy when the world keeps one
        let near = if S >= n {
            Near::CellOrder { x: &self.xs[..n], y: &self.ys[..n] }
        } else {
            Near::Indexed { x: &self.x[..n], y: &self.y[..n] }
        };

        // density: summation here; the continuity rate is summed in the strain-rate pass when it
        // runs, else in the force loop, over the same pairs (one traversal fewer, same bits)
        exec.stage(Stage::Density);
        if let DensityMethod::Summation { normalise } = self.params.density {
            let ctx = Ctx {
                c,
                grid,
                bins: bins(),
                near,
                f: Fields::base(&self.kind[..n], &self.x[..n], &self.y[..n], &self.vpx[..n], &self.vpy[..n], &self.rhoe[..n], &self.m[..n]),
            };
            // into `drho` first so that every sum sees the previous densities
            exec::fill(exec, 0, &mut self.drho[..n], n, &|i| {
                (ctx.summation::<K>(i, normalise), ())
            });
            for i in 0..n {
                if self.kind[i] == Kind::Fluid {
                    self.rhoe[i] = self.drho[i];
                }
            }
        }
        // EOS (fluid; walls keep EOS(ρ0) unless the wall state below sets them)
        exec.stage(Stage::Eos);
        for i in 0..n {
            if self.kind[i] == Kind::Fluid {
                self.p[i] = c.pressure(self.rhoe[i]);
            }
        }
        // the wall state (generalised wall, transport velocity), still in the EOS stage
        let wall_state = self.wall_state_on();
        if wall_state {
            let ctx = Ctx {
                c,
                grid,
                bins: bins(),
                near,
                f: Fields { p: &self.p[..n], ..Fields::base(&self.kind[..n], &self.x[..n], &self.y[..n], &self.vpx[..n], &self.vpy[..n], &self.rhoe[..n], &self.m[..n]) },
            };
            let out = (
                ((&mut self.wp[..n], &mut self.wrho[..n]), (&mut self.gvx[..n], &mut self.gvy[..n])),
                ((&mut self.tvx[..n], &mut self.tvy[..n]), ((&mut self.grx[..n], &mut self.gry[..n]), &mut self.lam[..n])),
            );
            exec::fill(exec, 0, out, n, &|i| {
                let w: WallState<R> = ctx.wall_state::<K>(i);
                ((((w.p, w.rho), (w.gvx, w.gvy)), ((w.tvx, w.tvy), ((w.grx, w.gry), w.lam))), ())
            });
            if c.shift_on {
                // the shift's scale: the largest fluid speed of the evaluation (serial, in index
                // order; a max is exact whatever the order)
                let mut u2 = R::ZERO;
                for i in 0..n {
                    if self.kind[i] == Kind::Fluid {
                        u2 = u2.max(self.vpx[i] * self.vpx[i] + self.vpy[i] * self.vpy[i]);
                    }
                }
                let shift = c.shift * u2.sqrt();
                let ctx = Ctx {
                    c,
                    grid,
                    bins: bins(),
                    near,
                    f: Fields { lam: &self.lam[..n], ..ctx.f },
                };
                let out = (&mut self.shx[..n], &mut self.shy[..n]);
                exec::fill(exec, 0, out, n, &|i| (ctx.shift::<K>(i, shift), ()));
            }
            if c.generalised {
                for i in 0..n {
                    if self.kind[i] == Kind::Wall {
                        self.p[i] = self.wp[i];
                        self.rhoe[i] = self.wrho[i];
                    }
                }
            }
        }
        // the velocity the viscous terms see (the selections of `viscous_velocity` and
        // `transport_shift`, written out: those methods borrow the whole world)
        let (gvx, gvy) = if c.generalised {
            (&self.gvx[..n], &self.gvy[..n])
        } else {
            (&self.vpx[..n], &self.vpy[..n])
        };
        let (tvx, tvy) = if c.transport_on { (&self.tvx[..n], &self.tvy[..n]) } else { (none, none) };
        let (grx, gry) = if c.delta_sph { (&self.grx[..n], &self.gry[..n]) } else { (none, none) };
        // the continuity rate is summed with the force loop's pairs (see `Ctx::forces`), except
        // with the stress viscosity, whose strain-rate pass sums it instead; density diffusion
        // (summed with the force loop's pairs) and the generalised wall (whose strain rate reads
        // the walls' viscous velocity, not the prescribed one) keep it in the force loop
        let fused = continuity && (!c.stress || c.diffusion_on || c.generalised);
        // strain rate (and the continuity rate from the same pairs)
        exec.stage(Stage::Strain);
        let strain_continuity = continuity && !fused;
        if c.stress {
            let ctx = Ctx {
                c,
                grid,
                bins: bins(),
                near,
                f: Fields::base(&self.kind[..n], &self.x[..n], &self.y[..n], gvx, gvy, &self.rhoe[..n], &self.m[..n]),
            };
            let out = (
                ((&mut self.exx[..n], &mut self.exy[..n]), &mut self.eyy[..n]),
                Optional(if strain_continuity {
                    &mut self.drho[..n]
                } else {
                    &mut []
                }),
            );
            exec::fill_with(exec, 0, out, n, &StrainScratch::new, &|w, i| {
                let ((xx, xy, yy), d) = ctx.strain_rate::<K>(w, i, strain_continuity);
                ((((xx, xy), yy), d), ())
            });
        }
        // forces
        exec.stage(Stage::Forces);
        let ctx = Ctx {
            c,
            grid,
            bins: bins(),
            near,
            f: Fields {
                p: &self.p[..n],
                exx: &self.exx[..n],
                exy: &self.exy[..n],
                eyy: &self.eyy[..n],
                gvx,
                gvy,
                tvx,
                tvy,
                grx,
                gry,
                ..Fields::base(&self.kind[..n], &self.x[..n], &self.y[..n], &self.vpx[..n], &self.vpy[..n], &self.rhoe[..n], &self.m[..n])
            },
        };
        let na = if self.aux() { n } else { 0 };
        let out = (
            (
                (&mut self.ax[..n], &mut self.ay[..n]),
                Optional(if fused { &mut self.drho[..n] } else { &mut [] }),
            ),
            (
                (
                    (Optional(&mut self.du[..na]), Optional(&mut self.xsx[..na])),
                    Optional(&mut self.xsy[..na]),
                ),
                (Optional(&mut self.fbx[..na]), Optional(&mut self.fby[..na])),
            ),
        );
        let pairs: PairStats = exec::fill_with(exec, 0, out, n, &ForceScratch::new, &|w, i| {
            let (o, st) = ctx.forces::<K>(w, i, fused);
            ((((o.ax, o.ay), o.drho), (((o.du, o.xsx), o.xsy), (o.bx, o.by))), st)
        });
        // force on the measured walls, summed serially in index order (deterministic)
        exec.stage(Stage::Reduce);
        let mut body = [R::ZERO; 2];
        if self.params.measured_walls.is_some() {
            for i in 0..na {
                if self.kind[i] == Kind::Fluid {
                    body[0] -= self.m[i] * self.fbx[i];
                    body[1] -= self.m[i] * self.fby[i];
                }
            }
        }

        // reductions for the time-step limits
        let mut vmax2 = R::ZERO;
        let mut amax2 = R::ZERO;
        for i in 0..n {
            vmax2 = vmax2.max(self.vpx[i] * self.vpx[i] + self.vpy[i] * self.vpy[i]);
            if self.kind[i] == Kind::Fluid {
                amax2 = amax2.max(self.ax[i] * self.ax[i] + self.ay[i] * self.ay[i]);
            }
        }
        EvalSummary {
            body_force: [body[0].to_f64(), body[1].to_f64()],
            vmax: vmax2.sqrt(),
            amax: amax2.sqrt(),
            max_neighbours: pairs.max_neighbours,
            coincident: pairs.coincident,
            pairs: pairs.pairs,
        }
    }

    fn diagnose(&self, eval: &EvalSummary<R>) -> StepReport {
        let n = self.n;
        let b = &self.params.barriers;
        let periodic = self.params.domain.periodic;
        let mut r = StepReport {
            step: self.step,
            time: self.time(),
            max_neighbours: eval.max_neighbours,
            coincident_pairs: eval.coincident,
            pairs: eval.pairs,
            body_force: eval.body_force,
            limits: self.limits(eval.vmax, eval.amax),
            rho_min: f64::INFINITY,
            rho_max: f64::NEG_INFINITY,
            ..StepReport::default()
        };
        let mut ke = R::ZERO;
        let mut vmax2 = R::ZERO;
        let mut occupancy = 0u32;
        let cells = self.grid.cells();
        for c in 0..cells {
            occupancy = occupancy.max(self.start[c + 1] - self.start[c]);
        }
        r.max_cell_occupancy = occupancy;
        let half = R::from_f64(0.5);
        for i in 0..n {
            let vals = [
                self.x[i],
                self.y[i],
                self.vx[i],
                self.vy[i],
                self.rho[i],
                self.p[i],
            ];
            let bad = vals.iter().filter(|v| !v.is_finite()).count() as u32
                + u32::from(self.params.energy && !self.u[i].is_finite());
            // (energy on implies the auxiliary arrays hold n values)
            r.non_finite += bad;
            if bad > 0 && r.first_non_finite.is_none() {
                r.first_non_finite = Some(i as u32);
            }
            if self.grid.cell_of(self.x[i], self.y[i]) == NO_CELL {
                r.out_of_domain += 1;
            }
            if self.kind[i] != Kind::Fluid {
                continue;
            }
            r.fluid += 1;
            let v2 = self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i];
            vmax2 = vmax2.max(v2);
            ke += half * self.m[i] * v2;
            let rho = self.rho[i].to_f64();
            if rho.is_nan() || rho <= 0.0 {
                r.nonpositive_density += 1;
            }
            r.rho_min = r.rho_min.min(rho);
            r.rho_max = r.rho_max.max(rho);
            let (x, y) = (self.x[i].to_f64(), self.y[i].to_f64());
            let mut pen = false;
            if let Some(cb) = b.container {
                let outside =
                    |v: f64, a: usize| !(periodic[a] || (v >= cb.min[a] && v <= cb.max[a]));
                pen |= outside(x, 0) || outside(y, 1);
            }
            for s in b.solids.iter().flatten() {
                pen |= x > s.min[0] && x < s.max[0] && y > s.min[1] && y < s.max[1];
            }
            if pen {
                r.penetrations += 1;
            }
        }
        r.kinetic_energy = ke.to_f64();
        r.max_speed = vmax2.sqrt().to_f64();
        // finite velocities whose squares overflow: the state has blown up
        if !r.kinetic_energy.is_finite() || !r.max_speed.is_finite() {
            r.non_finite += 1;
        }
        if r.fluid == 0 {
            r.rho_min = 0.0;
            r.rho_max = 0.0;
        }
        r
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
    body_force: [f64; 2],
    vmax: R,
    amax: R,
    max_neighbours: u32,
    coincident: u32,
    pairs: u64,
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;
    use crate::params::{Eos, Viscosity};
    use crate::scenes::{paper_cavity, paper_cavity_particles};
    use crate::wall::WallModel;
    use crate::stages::ForceOut;

    /// The continuity rate summed in the force loop has the bits of the separate continuity
    /// pass (`Ctx::continuity`), particle by particle, as the state evolves; walls as sources
    /// and not.
    #[test]
    fn continuity_in_the_force_loop_has_the_bits_of_the_separate_pass() {
        for sources in [true, false] {
            let mut p = paper_cavity(12, WallModel::None);
            p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.0 };
            p.eos = Eos::Tait { gamma: 7 };
            p.walls_are_sources = sources;
            p.body_force = [0.0, -1e-2];
            let mut w = World::<f32, 256, 1024>::new();
            w.configure(&p).expect("configure");
            let mut err = None;
            paper_cavity_particles(12, |k, mut init| {
                // a compressing, non-uniform start, so the fluid-fluid rates are not zero
                if k == Kind::Fluid {
                    init.v = [-3.0 * (init.x[0] - 1.5e-4), 2.0 * (init.x[1] - 1.5e-4)];
                }
                let r = if k == Kind::Fluid { w.push_fluid(&init) } else { w.push_wall(&init) };
                err = err.or(r.err());
            });
            assert_eq!(err, None);
            let mut compared = 0;
            for _ in 0..30 {
                let r = w.step().expect("step");
                assert!(r.pairs > 0 && r.non_finite == 0, "{r:?}");
                let _ = w.evaluate(&Serial);
                let n = w.n;
                let ctx = w.evaluated();
                for i in 0..n {
                    let separate = ctx.continuity::<Quintic>(i);
                    assert_eq!(separate.to_bits(), w.drho[i].to_bits(), "particle {i}");
                    compared += usize::from(separate != 0.0);
                }
            }
            assert!(compared > 1000, "only {compared} non-zero rates compared");
        }
    }

    impl<R: Real, const N: usize, const C: usize, const A: usize, const S: usize> World<R, N, C, A, S> {
        /// What the stages read after [`World::evaluate`]: every field at the evaluation level.
        fn evaluated(&self) -> Ctx<'_, R> {
            let n = self.n;
            let cells = self.grid.cells();
            Ctx {
                c: &self.consts,
                grid: &self.grid,
                bins: Bins { start: &self.start[..cells + 1], sorted: &self.sorted[..n] },
                near: if S >= n {
                    Near::CellOrder { x: &self.xs[..n], y: &self.ys[..n] }
                } else {
                    Near::Indexed { x: &self.x[..n], y: &self.y[..n] }
                },
                f: Fields {
                    p: &self.p[..n],
                    exx: &self.exx[..n],
                    exy: &self.exy[..n],
                    eyy: &self.eyy[..n],
                    gvx: self.viscous_velocity().0,
                    gvy: self.viscous_velocity().1,
                    tvx: self.transport_shift().0,
                    tvy: self.transport_shift().1,
                    grx: self.density_gradient().0,
                    gry: self.density_gradient().1,
                    lam: self.surface_lambda(),
                    ..Fields::base(&self.kind[..n], &self.x[..n], &self.y[..n], &self.vpx[..n], &self.vpy[..n], &self.rhoe[..n], &self.m[..n])
                },
            }
        }
    }

    /// Runs a compressing, sheared paper cavity and, after every step, compares the batched
    /// strain-rate and force loops with the one-pair-at-a-time loops, bit for bit, for every
    /// particle.
    fn batched_loops_match_the_scalar_ones<R: Real, K: Kernel, const S: usize>(
        p: &Params,
        steps: usize,
    ) -> usize {
        let mut w = World::<R, 256, 1024, 256, S>::new();
        w.configure(p).expect("configure");
        let mut err = None;
        paper_cavity_particles(12, |k, mut init| {
            if k == Kind::Fluid {
                init.v = [-3.0 * (init.x[0] - 1.5e-4), 2.0 * (init.x[1] - 1.5e-4) + 0.5 * init.x[0]];
            }
            let r = if k == Kind::Fluid { w.push_fluid(&init) } else { w.push_wall(&init) };
            err = err.or(r.err());
        });
        assert_eq!(err, None);
        let mut compared = 0;
        for _ in 0..steps {
            let r = w.step().expect("step");
            if r.out_of_domain > 0 || r.non_finite > 0 {
                // a scene without viscosity or walls comes apart; what was compared counts
                break;
            }
            let _ = w.evaluate(&Serial);
            let n = w.n;
            let ctx = w.evaluated();
            let bits = |v: R| v.to_bits64();
            let mut sw = StrainScratch::new();
            let mut fw = ForceScratch::new();
            for i in 0..n {
                for cont in [false, true] {
                    let (a, da) = ctx.strain_rate::<K>(&mut sw, i, cont);
                    let (b, db) = ctx.strain_rate_scalar::<K>(i, cont);
                    assert_eq!(
                        [bits(a.0), bits(a.1), bits(a.2), bits(da)],
                        [bits(b.0), bits(b.1), bits(b.2), bits(db)],
                        "strain rate, particle {i}, {p:?}"
                    );
                    let (a, sa) = ctx.forces::<K>(&mut fw, i, cont);
                    let (b, sb) = ctx.forces_scalar::<K>(i, cont);
                    let v = |o: ForceOut<R>| {
                        [o.ax, o.ay, o.du, o.xsx, o.xsy, o.drho, o.bx, o.by].map(bits)
                    };
                    assert_eq!(v(a), v(b), "forces, particle {i}, {p:?}");
                    assert_eq!(
                        (sa.max_neighbours, sa.coincident, sa.pairs),
                        (sb.max_neighbours, sb.coincident, sb.pairs)
                    );
                    compared += usize::from(a.ax != R::ZERO);
                }
            }
        }
        compared
    }

    #[test]
    fn batched_pair_loops_have_the_bits_of_the_scalar_loops() {
        let walls = [
            WallModel::None,
            WallModel::Collision { r0: 2.5e-5, d_p: 2.5e-5, approach_only: false, form: crate::CollisionForm::Literal },
            WallModel::LennardJones { d: 1e-2, r0: 2.5e-5, n1: 12, n2: 4 },
        ];
        let viscs = [
            Viscosity::None,
            Viscosity::Stress,
            Viscosity::Morris,
            Viscosity::Artificial { alpha: 0.1, beta: 0.05 },
        ];
        let mut compared = 0;
        for (k, wall) in walls.into_iter().enumerate() {
            for (v, visc) in viscs.into_iter().enumerate() {
                let mut p = paper_cavity(12, wall);
                p.viscosity = visc;
                p.eos = if v % 2 == 0 { Eos::Tait { gamma: 7 } } else { Eos::Linear };
                p.body_force = [0.0, -1e-2];
                p.walls_are_sources = (k + v) % 2 == 0;
                p.energy = v == 1 || v == 3;
                p.xsph = if k == 1 { 0.3 } else { 0.0 };
                // the lid's wall particles (stored after the fluid) are measured in two scenes
                p.measured_walls = if v >= 2 { Some((144, 160)) } else { None };
                // the generalised wall (no-slip and free-slip) and the transport velocity
                if p.walls_are_sources && k != 1 {
                    p.wall_sums = WallSums::Generalised { no_slip: v != 3 };
                }
                if v == 1 || k == 2 {
                    p.transport_pressure = 1e-3;
                }
                compared += batched_loops_match_the_scalar_ones::<f32, Quintic, 256>(&p, 6);
                compared += batched_loops_match_the_scalar_ones::<f64, Quintic, 256>(&p, 2);
                // without the cell-order copy of the positions
                compared += batched_loops_match_the_scalar_ones::<f32, Quintic, 0>(&p, 2);
            }
        }
        // periodic axes: the scan's runs across the bounds, with their image shifts
        for periodic in [[true, false], [false, true], [true, true]] {
            let mut p = paper_cavity(12, walls[1]);
            p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.05 };
            p.domain.periodic = periodic;
            // the domain half a spacing around the walls, so that pairs cross the periodic bounds
            let (side, d) = (crate::scenes::paper_cavity_side(12), crate::scenes::PAPER_DX);
            p.domain.bounds = Aabb::new([-0.5 * d, -0.5 * d], [side + 0.5 * d, side + 0.5 * d]);
            compared += batched_loops_match_the_scalar_ones::<f32, Quintic, 256>(&p, 6);
            compared += batched_loops_match_the_scalar_ones::<f32, Quintic, 0>(&p, 3);
        }
        // density diffusion (summed in the force loop whatever the viscosity)
        for (v, visc) in viscs.into_iter().enumerate() {
            let mut p = paper_cavity(12, walls[v % 3]);
            p.viscosity = visc;
            p.eos = Eos::Tait { gamma: 7 };
            p.density_diffusion = 0.1;
            // the hydrostatic correction of the diffusion, along both axes
            p.body_force = [3e-3, -1e-2];
            p.walls_are_sources = v % 2 == 0;
            p.xsph = if v == 1 { 0.3 } else { 0.0 };
            // the δ-SPH form (with shifting in two scenes, which moves the particles off the lattice)
            for form in [DiffusionForm::MolteniColagrossi, DiffusionForm::DeltaSph] {
                p.diffusion_form = form;
                p.shifting = crate::params::Shifting { factor: if v >= 2 { 1.0 } else { 0.0 }, dx: 2.5e-5 };
                compared += batched_loops_match_the_scalar_ones::<f32, Quintic, 256>(&p, 6);
                compared += batched_loops_match_the_scalar_ones::<f64, Quintic, 256>(&p, 2);
                compared += batched_loops_match_the_scalar_ones::<f32, Quintic, 0>(&p, 2);
            }
        }
        for kernel in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
            let mut p = paper_cavity(12, walls[1]);
            p.kernel = kernel;
            p.h *= 1.3;
            p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.0 };
            compared += match kernel {
                KernelKind::CubicSpline => batched_loops_match_the_scalar_ones::<f32, CubicSpline, 256>(&p, 6),
                _ => batched_loops_match_the_scalar_ones::<f32, WendlandC2, 256>(&p, 6),
            };
        }
        assert!(compared > 20_000, "only {compared} non-zero forces compared");
    }
}
