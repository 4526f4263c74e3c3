//! Building a core world from a scene and a type-erased engine.
//!
//! The host's world keeps its arrays on the heap ([`wcsph_core::Heap`]), allocated once with
//! the scene's own capacities ([`capacity_for`]): exactly its particles, its grid's cells, the
//! auxiliary arrays only when the scene needs them. Its step is the core's step over the same
//! slices as a fixed-capacity [`wcsph_core::World`]: the same bits.

use anyhow::{anyhow, Context, Result};
use wcsph_core::{Capacity, DtLimits, Heap, ParticleInit, Real, StepReport, Storage, WorldError, WorldIn};

use crate::scenes::{Kind, Scene};

/// The particle data of a world, in `f64`, for output.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    /// Steps taken.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Kinds.
    pub kind: Vec<Kind>,
    /// Positions.
    pub x: Vec<f64>,
    /// Positions.
    pub y: Vec<f64>,
    /// Velocities (half-step velocity for fluid; prescribed for walls).
    pub vx: Vec<f64>,
    /// Velocities.
    pub vy: Vec<f64>,
    /// Densities.
    pub rho: Vec<f64>,
    /// Pressures.
    pub p: Vec<f64>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Shear stress τ_xy = μ ε_xy (0 unless the stress viscosity is on).
    pub tau_xy: Vec<f64>,
}

impl Snapshot {
    /// The particles back in their original order, given `ids[i]` = original index of the
    /// particle stored at i (see [`Engine::sort_by_cell`]).
    pub fn unpermuted(self, ids: &[u32]) -> Snapshot {
        if ids.iter().enumerate().all(|(i, &o)| i as u32 == o) || ids.len() != self.len() {
            return self;
        }
        let mut inv = vec![0usize; ids.len()];
        for (i, &o) in ids.iter().enumerate() {
            inv[o as usize] = i;
        }
        let g = |v: &[f64]| inv.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        Snapshot {
            step: self.step,
            time: self.time,
            kind: inv.iter().map(|&i| self.kind[i]).collect(),
            x: g(&self.x),
            y: g(&self.y),
            vx: g(&self.vx),
            vy: g(&self.vy),
            rho: g(&self.rho),
            p: g(&self.p),
            mass: g(&self.mass),
            tau_xy: g(&self.tau_xy),
        }
    }

    /// Particle count.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// No particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Runs the core's per-particle loops over a rayon thread pool.
///
/// The core's stages are in gather form, so the result is bit-identical for every thread
/// count (tested). With one thread no pool is made and the serial path runs.
pub struct Threads {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
}

impl Threads {
    /// A pool of `n` threads (`0`: all cores).
    pub fn new(n: usize) -> Result<Self> {
        let n = if n == 0 { std::thread::available_parallelism().map_or(1, |v| v.get()) } else { n };
        let pool = if n > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .thread_name(|i| format!("wcsph-{i}"))
                    .build()
                    .context("starting the thread pool")?,
            )
        } else {
            None
        };
        Ok(Self { pool, threads: n })
    }

    /// One thread, no pool.
    pub fn serial() -> Self {
        Self { pool: None, threads: 1 }
    }

    /// Thread count.
    pub fn count(&self) -> usize {
        self.threads
    }
}

/// `rayon::join` as the core's executor, splitting ranges down to `grain` particles.
struct Join {
    grain: usize,
    threads: usize,
}

/// Pieces per thread that a particle loop is split into: enough that work stealing evens out
/// pieces of unequal cost (fluid and wall particles, a free surface), few enough that making
/// each piece's scratch buffers stays negligible.
const PIECES_PER_THREAD: usize = 16;

impl Join {
    /// The executor for `particles` on `threads`: the smallest piece of a particle loop run on
    /// its own ([`wcsph_core::Executor::grain`]) is a `PIECES_PER_THREAD`-th of a thread's share.
    fn new(particles: usize, threads: usize) -> Self {
        let threads = threads.max(1);
        Self { grain: (particles / (PIECES_PER_THREAD * threads)).max(64), threads }
    }
}

impl wcsph_core::Executor for Join {
    fn join<A, B, RA, RB>(&self, a: A, b: B) -> (RA, RB)
    where
        A: FnOnce() -> RA + Send,
        B: FnOnce() -> RB + Send,
        RA: Send,
        RB: Send,
    {
        rayon::join(a, b)
    }
    fn grain(&self) -> usize {
        self.grain
    }
    fn threads(&self) -> usize {
        self.threads
    }
}

/// Seconds spent in each stage of the step ([`wcsph_core::Stage`]), accumulated over the steps
/// run with [`Engine::step_timed`], and in the host's cell-order sort.
///
/// The core announces each stage to its executor; [`Timed`] reads the clock there. Only the
/// stepping thread calls the hook, so the lock is never contended. Timing does not touch the
/// numerics: a timed step gives the same digest as a plain one (tested).
#[derive(Debug, Default)]
pub struct StageClock {
    inner: std::sync::Mutex<ClockState>,
}

#[derive(Debug, Default)]
struct ClockState {
    seconds: [f64; wcsph_core::Stage::COUNT],
    current: Option<(wcsph_core::Stage, std::time::Instant)>,
}

impl StageClock {
    /// Marks the start of `stage` (ending the one before it).
    pub fn mark(&self, stage: wcsph_core::Stage) {
        let now = std::time::Instant::now();
        let mut g = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((s, t0)) = g.current.take() {
            g.seconds[s as usize] += (now - t0).as_secs_f64();
        }
        if stage != wcsph_core::Stage::Done {
            g.current = Some((stage, now));
        }
    }

    /// Accumulated seconds per stage, indexed by `Stage as usize` (`Done` holds the sort).
    pub fn seconds(&self) -> [f64; wcsph_core::Stage::COUNT] {
        self.inner.lock().unwrap_or_else(|e| e.into_inner()).seconds
    }

    /// Adds time spent outside the step (the cell-order sort) under [`wcsph_core::Stage::Done`].
    pub fn add_sort(&self, s: f64) {
        self.inner.lock().unwrap_or_else(|e| e.into_inner()).seconds[wcsph_core::Stage::Done as usize] += s;
    }

    /// Clears the totals.
    pub fn reset(&self) {
        *self.inner.lock().unwrap_or_else(|e| e.into_inner()) = ClockState::default();
    }
}

/// An executor that reports each stage to a [`StageClock`] and otherwise does what `inner` does.
pub struct Timed<'a, E> {
    /// The executor that runs the loops.
    pub inner: &'a E,
    /// Where the stage times go.
    pub clock: &'a StageClock,
}

impl<E: wcsph_core::Executor> wcsph_core::Executor for Timed<'_, E> {
    #[inline]
    fn join<A, B, RA, RB>(&self, a: A, b: B) -> (RA, RB)
    where
        A: FnOnce() -> RA + Send,
        B: FnOnce() -> RB + Send,
        RA: Send,
        RB: Send,
    {
        self.inner.join(a, b)
    }
    fn grain(&self) -> usize {
        self.inner.grain()
    }
    fn threads(&self) -> usize {
        self.inner.threads()
    }
    fn stage(&self, stage: wcsph_core::Stage) {
        self.clock.mark(stage);
    }
}

/// A world of any capacity and scalar type.
pub trait Engine: Send {
    /// One step, serial.
    fn step(&mut self) -> Result<StepReport, WorldError>;
    /// One step on `threads`.
    fn step_on(&mut self, threads: &Threads) -> Result<StepReport, WorldError>;
    /// One step on `threads`, adding each stage's time to `clock` (same result as
    /// [`Engine::step_on`]).
    fn step_timed(&mut self, threads: &Threads, clock: &StageClock) -> Result<StepReport, WorldError>;
    /// State digest.
    fn digest(&self) -> u64;
    /// The state as exact bit patterns (see [`crate::engine::checkpoint`]).
    fn state_arrays(&self) -> Vec<Vec<u64>>;
    /// Restores a state written by [`Engine::state_arrays`].
    fn restore_arrays(&mut self, params: &wcsph_core::Params, step: u64, arrays: &[Vec<u64>]) -> Result<()>;
    /// Reorders fluid particles into cell order; `ids` is permuted alongside.
    fn sort_by_cell(&mut self, ids: &mut [u32]) -> Result<(), WorldError>;
    /// Sets the body force from the next step on.
    fn set_body_force(&mut self, f: [f64; 2]) -> Result<(), WorldError>;
    /// Time-step limits at the initial state.
    fn initial_limits(&mut self) -> Result<DtLimits, WorldError>;
    /// Copy of the particle data.
    fn snapshot(&self) -> Snapshot;
    /// `(particles, cells)` capacity.
    fn capacity(&self) -> (usize, usize);
    /// Static memory of the world (bytes).
    fn static_bytes(&self) -> usize;
    /// Bytes per particle slot of the scalar type (for reports).
    fn scalar_bytes(&self) -> usize;
    /// Steps taken.
    fn step_count(&self) -> u64;
    /// Particles stored.
    fn particle_count(&self) -> usize;
    /// `(Σ m vx, Σ m)` over the fluid, in storage order, in f64.
    fn fluid_momentum_x(&self) -> (f64, f64);
    /// The digest a world of this scalar type would have in the state written as `arrays`
    /// ([`Engine::state_arrays`]) at `step`.
    fn digest_of(&self, step: u64, arrays: &[Vec<u64>]) -> Result<u64>;
    /// [`WorldIn::predicted_speed2`].
    fn predicted_speed2(&self) -> f64;
    /// [`WorldIn::set_external_speed2`].
    fn set_external_speed2(&mut self, u2: Option<f64>);
    /// [`WorldIn::wall_force_terms`] of every particle, as bit patterns.
    fn wall_force_terms(&self) -> Vec<[u64; 4]>;
    /// [`WorldIn::sum_wall_force`] of terms given as bit patterns.
    fn sum_wall_force(&self, terms: &[[u64; 4]]) -> [f64; 2];
}

impl<R: Real, St: Storage> Engine for WorldIn<R, St>
where
    WorldIn<R, St>: Send,
{
    fn step(&mut self) -> Result<StepReport, WorldError> {
        WorldIn::step(self)
    }
    fn step_on(&mut self, threads: &Threads) -> Result<StepReport, WorldError> {
        match &threads.pool {
            None => WorldIn::step(self),
            Some(pool) => {
                let join = Join::new(self.len(), threads.threads);
                pool.install(|| self.step_with(&join))
            }
        }
    }
    fn step_timed(&mut self, threads: &Threads, clock: &StageClock) -> Result<StepReport, WorldError> {
        match &threads.pool {
            None => self.step_with(&Timed { inner: &wcsph_core::Serial, clock }),
            Some(pool) => {
                let join = Join::new(self.len(), threads.threads);
                pool.install(|| self.step_with(&Timed { inner: &join, clock }))
            }
        }
    }
    fn digest(&self) -> u64 {
        WorldIn::digest(self)
    }
    fn initial_limits(&mut self) -> Result<DtLimits, WorldError> {
        WorldIn::initial_limits(self)
    }
    fn sort_by_cell(&mut self, ids: &mut [u32]) -> Result<(), WorldError> {
        WorldIn::sort_by_cell(self, ids)
    }
    fn state_arrays(&self) -> Vec<Vec<u64>> {
        crate::engine::state::state_arrays(&self.state())
    }
    fn restore_arrays(&mut self, params: &wcsph_core::Params, step: u64, arrays: &[Vec<u64>]) -> Result<()> {
        crate::engine::state::restore(self, params, step, arrays)
    }
    fn set_body_force(&mut self, f: [f64; 2]) -> Result<(), WorldError> {
        WorldIn::set_body_force(self, f)
    }
    fn snapshot(&self) -> Snapshot {
        let f = |s: &[R]| s.iter().map(|v| v.to_f64()).collect::<Vec<f64>>();
        let mu = self.params().mu();
        let (_, exy, _) = self.strain_rate();
        Snapshot {
            step: self.step_count(),
            time: self.time(),
            kind: self.kinds().to_vec(),
            x: f(self.x()),
            y: f(self.y()),
            vx: f(self.vx()),
            vy: f(self.vy()),
            rho: f(self.rho()),
            p: f(self.p()),
            mass: f(self.mass()),
            // (no strain rates without the stress viscosity: its shear stress is not kept)
            tau_xy: if exy.is_empty() {
                vec![0.0; self.particle_count()]
            } else {
                exy.iter().map(|v| mu * v.to_f64()).collect()
            },
        }
    }
    fn capacity(&self) -> (usize, usize) {
        let c = self.capacities();
        (c.particles, c.cells)
    }
    fn static_bytes(&self) -> usize {
        self.bytes()
    }
    fn scalar_bytes(&self) -> usize {
        R::BYTES
    }
    fn step_count(&self) -> u64 {
        WorldIn::step_count(self)
    }
    fn particle_count(&self) -> usize {
        self.len()
    }
    fn digest_of(&self, step: u64, arrays: &[Vec<u64>]) -> Result<u64> {
        crate::engine::state::digest_of::<R>(step, arrays)
    }
    fn predicted_speed2(&self) -> f64 {
        WorldIn::predicted_speed2(self).to_f64()
    }
    fn set_external_speed2(&mut self, u2: Option<f64>) {
        WorldIn::set_external_speed2(self, u2.map(R::from_f64));
    }
    fn wall_force_terms(&self) -> Vec<[u64; 4]> {
        (0..self.len()).map(|i| WorldIn::wall_force_terms(self, i).map(|v| v.to_bits64())).collect()
    }
    fn sum_wall_force(&self, terms: &[[u64; 4]]) -> [f64; 2] {
        WorldIn::sum_wall_force(self, terms.iter().map(|t| t.map(R::from_bits64)))
    }
    fn fluid_momentum_x(&self) -> (f64, f64) {
        let (mut m, mut mtot) = (0.0, 0.0);
        for ((k, ms), v) in self.kinds().iter().zip(self.mass()).zip(self.vx()) {
            if *k == Kind::Fluid {
                m += ms.to_f64() * v.to_f64();
                mtot += ms.to_f64();
            }
        }
        (m, mtot)
    }
}

/// Grid cells the scene needs (its cell count + 1 slots; [`wcsph_core::Params::grid_cells`]).
pub fn cells_needed(scene: &Scene) -> usize {
    scene.params.grid_cells()
}

/// The capacities of the host's world for `scene` with room for `n` particles (at least the
/// scene's): its grid's cells, the auxiliary arrays and the strain rates only when the scene
/// needs them, the cell-order copy of the positions.
pub fn capacity_for(scene: &Scene, n: usize) -> Result<Capacity> {
    let particles = n.max(scene.particles.len());
    let cells = cells_needed(scene);
    anyhow::ensure!(
        cells != usize::MAX,
        "the scene's grid needs more than 10⁶ cells along an axis (use a coarser h or a smaller domain)"
    );
    anyhow::ensure!(
        particles < u32::MAX as usize / 2 && cells < u32::MAX as usize / 2,
        "the scene needs {particles} particles and {cells} grid cells; a world holds fewer than 2³¹ of each"
    );
    let aux = if scene.params.needs_auxiliary() { particles } else { 0 };
    let strain = if scene.params.needs_strain() { particles } else { 0 };
    let pairs = if scene.pair_list { list_pairs(scene, particles) } else { 0 };
    Ok(Capacity { particles, cells, aux, copy: particles, strain, pairs })
}

/// Pairs per particle of the scene's pair list ([`Scene::pair_list`]) in a world of `particles`
/// slots: 0 where no kind of particle is scanned twice in a step, or where the list's entries
/// could not name every slot. Sized for the finest fluid spacing, sqrt(m/ρ) in 2-D.
pub fn list_pairs(scene: &Scene, particles: usize) -> usize {
    let dx = scene
        .particles
        .iter()
        .filter(|p| p.kind == wcsph_core::Kind::Fluid && p.rho > 0.0 && p.mass > 0.0)
        .map(|p| (p.mass / p.rho).sqrt())
        .fold(f64::INFINITY, f64::min);
    if particles < wcsph_core::LIST_SLOTS && dx.is_finite() {
        scene.params.list_pairs(dx)
    } else {
        0
    }
}

fn fill<R: Real, St: Storage>(w: &mut WorldIn<R, St>, scene: &Scene) -> Result<()> {
    w.configure(&scene.params).map_err(|e| anyhow!("{e}"))?;
    for (i, p) in scene.particles.iter().enumerate() {
        let init = ParticleInit { x: p.x, v: p.v, rho: p.rho, mass: p.mass };
        w.push(p.kind, &init)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("adding particle {i}"))?;
    }
    Ok(())
}

/// The host's world of scalar `R` for `scene`, with room for `n` particles, filled.
pub fn world_for<R: Real>(scene: &Scene, n: usize) -> Result<WorldIn<R, Heap>> {
    let cap = capacity_for(scene, n)?;
    let mut w = WorldIn::<R, Heap>::with_capacity(cap).map_err(|bytes| {
        anyhow!(
            "could not allocate {bytes} bytes for a world of {} particles and {} cells",
            cap.particles,
            cap.cells
        )
    })?;
    fill(&mut w, scene)?;
    Ok(w)
}

/// Builds the scene in a world of scalar `R` and runs `f` on it.
pub fn with_engine<R, T, F>(scene: &Scene, f: F) -> Result<T>
where
    R: Real + Send,
    T: Send,
    F: FnOnce(&mut dyn Engine) -> Result<T> + Send,
{
    with_engine_at::<R, T, F>(scene, scene.particles.len(), f)
}

/// [`with_engine`] with room for at least `n` particles (for a part of a decomposed run to
/// grow). The closure runs on a thread of its own with a 16 MiB stack (the pair loops' scratch
/// buffers live on the stack).
pub fn with_engine_at<R, T, F>(scene: &Scene, n: usize, f: F) -> Result<T>
where
    R: Real + Send,
    T: Send,
    F: FnOnce(&mut dyn Engine) -> Result<T> + Send,
{
    let mut w = world_for::<R>(scene, n)?;
    std::thread::scope(|s| {
        let h = std::thread::Builder::new()
            .name("wcsph-world".into())
            .stack_size(16 << 20)
            .spawn_scoped(s, move || f(&mut w))
            .context("starting the simulation thread")?;
        h.join().map_err(|_| anyhow!("the simulation thread panicked"))?
    })
}
