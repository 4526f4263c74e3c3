//! How the per-particle loops of a step are run: serially, or split over threads by the caller.
//!
//! Every stage is written in gather form: particle i's outputs depend only on read-only inputs,
//! so the particles can be split into chunks and evaluated in any order or concurrently with
//! bit-identical results. An [`Executor`] decides whether the two halves of a range run one
//! after the other or at the same time (rayon's `join` is one); the core itself never spawns,
//! so it stays `no_std`. Reductions (largest neighbour count, pair counters) are maxima and
//! integer sums, which do not depend on the split either.

/// A stage of the step, in the order [`crate::World::step_with`] runs them; announced to the
/// executor by [`Executor::stage`] as it begins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Stage {
    /// Values at the full step from the half-step state and the last rates.
    Predict = 0,
    /// Counting sort of the particles into grid cells.
    Bin = 1,
    /// Density by summation (the continuity rate is summed in the strain or force loop).
    Density = 2,
    /// Equation of state.
    Eos = 3,
    /// Strain rate (with the continuity rate from the same pairs).
    Strain = 4,
    /// Pressure, viscous, body and wall forces (and energy, XSPH).
    Forces = 5,
    /// Measured-wall force and the maxima for the time-step limits.
    Reduce = 6,
    /// Leapfrog update of velocity, density and position.
    Integrate = 7,
    /// The step report: non-finite values, penetrations, energy.
    Diagnose = 8,
    /// The step has ended (no work follows).
    Done = 9,
}

impl Stage {
    /// Number of stages, [`Stage::Done`] included.
    pub const COUNT: usize = 10;
    /// Every stage, in order.
    pub const ALL: [Stage; Stage::COUNT] = [
        Stage::Predict,
        Stage::Bin,
        Stage::Density,
        Stage::Eos,
        Stage::Strain,
        Stage::Forces,
        Stage::Reduce,
        Stage::Integrate,
        Stage::Diagnose,
        Stage::Done,
    ];
    /// Short lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::Predict => "predict",
            Stage::Bin => "bin",
            Stage::Density => "density",
            Stage::Eos => "eos",
            Stage::Strain => "strain",
            Stage::Forces => "forces",
            Stage::Reduce => "reduce",
            Stage::Integrate => "integrate",
            Stage::Diagnose => "diagnose",
            Stage::Done => "done",
        }
    }
}

/// Runs two closures, possibly in parallel.
pub trait Executor: Sync {
    /// Called on the stepping thread as each stage of a step begins, in order, and with
    /// [`Stage::Done`] when the step ends: a hook for profiling (a host can read a clock here).
    /// It sees no particle data and cannot change the result. The default does nothing and
    /// compiles to nothing.
    #[inline(always)]
    fn stage(&self, _stage: Stage) {}

    /// Runs `a` and `b` and returns both results. The default runs `a`, then `b`, on the
    /// calling thread.
    #[inline]
    fn join<A, B, RA, RB>(&self, a: A, b: B) -> (RA, RB)
    where
        A: FnOnce() -> RA + Send,
        B: FnOnce() -> RB + Send,
        RA: Send,
        RB: Send,
    {
        let ra = a();
        (ra, b())
    }

    /// Ranges at most this long are not split further.
    fn grain(&self) -> usize;

    /// How many closures of [`Executor::join`] can run at the same time (1 for [`Serial`]).
    /// A stage whose every piece reads all particles (the binning's, [`crate::grid::bin_keyed`])
    /// is split into this many pieces; like the grain, it decides who does the work, never a
    /// result.
    #[inline(always)]
    fn threads(&self) -> usize {
        1
    }
}

/// Runs everything on the calling thread, in index order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
    fn grain(&self) -> usize {
        usize::MAX
    }
}

/// Output slices of a stage that can be split at an index and written per particle.
pub(crate) trait Chunk: Send + Sized {
    type Item;
    fn split(self, mid: usize) -> (Self, Self);
    fn set(&mut self, k: usize, v: Self::Item);
}

impl<T: Send> Chunk for &mut [T] {
    type Item = T;
    fn split(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: T) {
        self[k] = v;
    }
}

impl<A: Chunk, B: Chunk> Chunk for (A, B) {
    type Item = (A::Item, B::Item);
    fn split(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split(mid);
        let (b0, b1) = self.1.split(mid);
        ((a0, b0), (a1, b1))
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: Self::Item) {
        self.0.set(k, v.0);
        self.1.set(k, v.1);
    }
}

impl Chunk for () {
    type Item = ();
    fn split(self, _: usize) -> (Self, Self) {
        ((), ())
    }
    #[inline(always)]
    fn set(&mut self, _: usize, _: ()) {}
}

/// Output slices whose slots can also be read back: the per-particle updates in place
/// ([`update`]).
pub(crate) trait ChunkGet: Chunk {
    fn get(&self, k: usize) -> Self::Item;
}

impl<T: Send + Copy> ChunkGet for &mut [T] {
    #[inline(always)]
    fn get(&self, k: usize) -> T {
        self[k]
    }
}

impl<A: ChunkGet, B: ChunkGet> ChunkGet for (A, B) {
    #[inline(always)]
    fn get(&self, k: usize) -> Self::Item {
        (self.0.get(k), self.1.get(k))
    }
}

/// A slice that may be empty (an optional output): written only where it has room.
pub(crate) struct Optional<'a, T>(pub &'a mut [T]);

impl<T: Send> Chunk for Optional<'_, T> {
    type Item = T;
    fn split(self, mid: usize) -> (Self, Self) {
        if self.0.is_empty() {
            (Optional(&mut []), Optional(&mut []))
        } else {
            let (a, b) = self.0.split_at_mut(mid);
            (Optional(a), Optional(b))
        }
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: T) {
        if let Some(slot) = self.0.get_mut(k) {
            *slot = v;
        }
    }
}

impl<T: Send + Copy + Default> ChunkGet for Optional<'_, T> {
    #[inline(always)]
    fn get(&self, k: usize) -> T {
        <[T]>::get(self.0, k).copied().unwrap_or_default()
    }
}

/// A per-chunk statistic combined across chunks; `merge` must be associative and commutative.
pub(crate) trait Stat: Default + Send {
    fn merge(self, other: Self) -> Self;
}

impl Stat for () {
    fn merge(self, _: Self) -> Self {}
}

/// Fills `out[k] = f(lo + k).0` for every k, splitting the range with `exec`, and merges the
/// statistics `f(..).1`.
pub(crate) fn fill<E, O, S, F>(exec: &E, lo: usize, out: O, len: usize, f: &F) -> S
where
    E: Executor,
    O: Chunk,
    S: Stat,
    F: Fn(usize) -> (O::Item, S) + Sync,
{
    fill_with(exec, lo, out, len, &|| (), &|_: &mut (), i| f(i))
}

/// [`fill`] with a scratch value: every undivided range makes one with `scratch()` and hands it
/// to `f` for each of its particles in turn (buffers set up once per range instead of once per
/// particle). `f` must not let a particle's result depend on what an earlier one left there.
pub(crate) fn fill_with<E, O, S, W, N, F>(exec: &E, lo: usize, out: O, len: usize, scratch: &N, f: &F) -> S
where
    E: Executor,
    O: Chunk,
    S: Stat,
    N: Fn() -> W + Sync,
    F: Fn(&mut W, usize) -> (O::Item, S) + Sync,
{
    split(exec, lo, out, len, scratch, &|w: &mut W, _: &O, _, i| f(w, i))
}

/// Replaces `out[k]` by `f(lo + k, out[k]).0` for every k, splitting the range with `exec`, and
/// merges the statistics: a particle's update reads its own slots and read-only inputs, so any
/// split gives the same bits.
pub(crate) fn update<E, O, S, F>(exec: &E, lo: usize, out: O, len: usize, f: &F) -> S
where
    E: Executor,
    O: ChunkGet,
    S: Stat,
    F: Fn(usize, O::Item) -> (O::Item, S) + Sync,
{
    split(exec, lo, out, len, &|| (), &|_: &mut (), o: &O, k, i| f(i, o.get(k)))
}

/// Sets `out[k]` to `f(scratch, out, k, lo + k).0` for every k, halving the range with `exec`
/// down to its grain (one scratch value per undivided range), and merges the statistics.
fn split<E, O, S, W, N, F>(exec: &E, lo: usize, mut out: O, len: usize, scratch: &N, f: &F) -> S
where
    E: Executor,
    O: Chunk,
    S: Stat,
    N: Fn() -> W + Sync,
    F: Fn(&mut W, &O, usize, usize) -> (O::Item, S) + Sync,
{
    if len <= exec.grain() || len < 2 {
        let mut s = S::default();
        let mut w = scratch();
        for k in 0..len {
            let (v, st) = f(&mut w, &out, k, lo + k);
            out.set(k, v);
            s = s.merge(st);
        }
        s
    } else {
        let mid = len / 2;
        let (a, b) = out.split(mid);
        let (sa, sb) = exec.join(
            || split(exec, lo, a, mid, scratch, f),
            || split(exec, lo + mid, b, len - mid, scratch, f),
        );
        sa.merge(sb)
    }
}
