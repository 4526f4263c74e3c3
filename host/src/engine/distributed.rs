//! MPI domain decomposition (`--features mpi`; `mpirun -n R wcsph run CASE`).
//!
//! The domain is cut into `R` slabs across x, one per rank, with about as many particles in
//! each. A rank's [`World`] holds the particles it owns (those in its slab) and a halo: every
//! particle within [`HALO_SUPPORTS`](crate::engine::decomposition::HALO_SUPPORTS) kernel supports of the slab. Each rank steps its world
//! with the unchanged core; afterwards the owned particles carry exactly the values of the
//! single-process run, because every value of a particle depends only on particles within one
//! support per neighbour pass, and the halo is wider than all the passes of a step together
//! (the halo's own outer layers, which miss neighbours, are wrong and are thrown away). Before
//! the next step, each rank sends every other rank the owned particles it holds under the
//! cuts (one `MPI_Alltoallv`), which also migrates the particles that crossed a cut, and each
//! world is rebuilt from its new owned and halo particles. Between steps the world is the
//! stepped one, so outputs read the step's own pressures and stresses.
//!
//! Particles keep their global index: a rank stores its particles in global order, so each
//! cell lists its particles in the order of the single-process run, every sum meets its
//! terms in the same order, and the state is bit-identical to that run whatever `R` (the
//! digest of `summary.json` is the same). Reductions the run loop needs over all particles
//! (the controller's momentum, the digest, outputs and checkpoints) gather the owned
//! particles in global order and compute them as the single-process run does. The step
//! report's counts and extrema are combined exactly; its kinetic energy is summed per rank and
//! then over ranks (equal to rounding), and its pair counts include the halo.
//!
//! The measured wall force is exact too: each fluid particle's terms
//! ([`wcsph_core::World::wall_force_terms`]) are gathered and summed in global order. Not
//! supported across ranks (refused with a message): the cell-order re-sort (`--sort-every`).

use std::sync::OnceLock;

use anyhow::{anyhow, bail, ensure, Result};
use mpi::collective::{CommunicatorCollectives, SystemOperation};
use mpi::datatype::PartitionMut;
use mpi::topology::{Communicator, SimpleCommunicator};
use wcsph_core::{DtLimits, Kind, Params, Real, StepReport, WorldError};

use crate::engine::decomposition::Slabs;
use crate::engine::sim::{self, Engine, Snapshot, StageClock, Threads};
use crate::scenes::Scene;


/// Re-cut the slabs when the most particles a rank owns exceed the mean by this factor
/// (checked every [`BALANCE_EVERY`] steps); the cuts never change the bits.
pub const IMBALANCE: f64 = 1.1;

/// Steps between load-balance checks.
pub const BALANCE_EVERY: u64 = 100;

static RANKS: OnceLock<(usize, usize)> = OnceLock::new();

/// Starts MPI (once per process, before any run). Keep the returned universe alive until the
/// last MPI call: dropping it finalises MPI.
pub fn init() -> Result<mpi::environment::Universe> {
    let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Serialized)
        .ok_or_else(|| anyhow!("MPI was already initialised"))?;
    let w = universe.world();
    let _ = RANKS.set((w.rank() as usize, w.size() as usize));
    Ok(universe)
}

/// `(rank, ranks)` once [`init`] ran.
pub fn ranks() -> Option<(usize, usize)> {
    RANKS.get().copied()
}

fn comm() -> SimpleCommunicator {
    SimpleCommunicator::world()
}

/// Every rank's `send`, concatenated in rank order (an `MPI_Allgatherv`).
fn all_gather_v(send: &[u64]) -> Vec<u64> {
    let w = comm();
    let size = w.size() as usize;
    let n = send.len() as i32;
    let mut counts = vec![0i32; size];
    w.all_gather_into(&n, &mut counts[..]);
    let mut displs = Vec::with_capacity(size);
    let mut total = 0i32;
    for &c in &counts {
        displs.push(total);
        total += c;
    }
    let mut recv = vec![0u64; total as usize];
    {
        let mut part = PartitionMut::new(&mut recv[..], &counts[..], &displs[..]);
        w.all_gather_varcount_into(send, &mut part);
    }
    recv
}

/// `out[q]` sent to rank q; returns what every rank sent to this one, in rank order (an
/// `MPI_Alltoallv`: each rank receives only what it holds).
fn all_to_all_v(out: &[Vec<u64>]) -> Vec<u64> {
    use mpi::datatype::Partition;
    let w = comm();
    let send_counts: Vec<i32> = out.iter().map(|v| v.len() as i32).collect();
    let mut recv_counts = vec![0i32; out.len()];
    w.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
    let displs = |c: &[i32]| {
        c.iter()
            .scan(0i32, |t, &n| {
                let d = *t;
                *t += n;
                Some(d)
            })
            .collect::<Vec<i32>>()
    };
    let (sd, rd) = (displs(&send_counts), displs(&recv_counts));
    let flat: Vec<u64> = out.concat();
    let mut recv = vec![0u64; recv_counts.iter().map(|&c| c as usize).sum()];
    {
        let send = Partition::new(&flat[..], &send_counts[..], &sd[..]);
        let mut part = PartitionMut::new(&mut recv[..], &recv_counts[..], &rd[..]);
        w.all_to_all_varcount_into(&send, &mut part);
    }
    recv
}

fn all_sum_u64s(v: &[u64]) -> Vec<u64> {
    let mut out = vec![0u64; v.len()];
    comm().all_reduce_into(v, &mut out[..], SystemOperation::sum());
    out
}

fn all_reduce_f64s(v: &[f64], op: SystemOperation) -> Vec<f64> {
    let mut out = vec![0.0f64; v.len()];
    comm().all_reduce_into(v, &mut out[..], op);
    out
}

fn all_max_u64(v: u64) -> u64 {
    let mut out = 0u64;
    comm().all_reduce_into(&v, &mut out, SystemOperation::max());
    out
}

fn all_min_f64(v: f64) -> f64 {
    let mut out = 0.0f64;
    comm().all_reduce_into(&v, &mut out, SystemOperation::min());
    out
}

fn all_max_f64(v: f64) -> f64 {
    let mut out = 0.0f64;
    comm().all_reduce_into(&v, &mut out, SystemOperation::max());
    out
}

/// Values per particle in an exchange row: the global index, then the 12 state arrays.
const ROW: usize = 13;

/// A decomposed run's engine: this rank's world plus the bookkeeping of the decomposition.
/// Every method that reads the whole state is collective (all ranks call it in the same
/// order, as the run loop does on every rank).
pub struct Distributed<'a, R: Real> {
    local: &'a mut dyn Engine,
    params: Params,
    slabs: Slabs,
    rank: usize,
    /// Global index of each local particle (ascending).
    ids: Vec<u32>,
    /// Does this rank own local particle i?
    owned: Vec<bool>,
    n_global: usize,
    /// The state carries energy arrays (`u`, `du` non-empty).
    aux: bool,
    step: u64,
    /// The last step's exchange is still to be made (at the start of the next step).
    pending: bool,
    /// The owned rows of the stepped world, kept for that exchange.
    after: Option<Vec<u64>>,
    /// Particle rows this rank sent to others so far, and the re-cuts (for the scaling notes).
    sent_rows: u64,
    exchanges: u64,
    rebalances: u64,
    _r: std::marker::PhantomData<R>,
}

/// Values per particle in a snapshot row: the global index, the kind, 8 columns, a spare.
const SROW: usize = 11;

fn pos<R: Real>(bits: u64) -> f64 {
    R::from_bits64(bits).to_f64()
}

/// `a² + b²` computed in R (exact in f64).
fn norm2<R: Real>(a: u64, b: u64) -> f64 {
    let (a, b) = (R::from_bits64(a), R::from_bits64(b));
    (a * a + b * b).to_f64()
}

/// `√v` in R, of a value that came from R.
fn root<R: Real>(v: f64) -> f64 {
    R::from_f64(v).sqrt().to_f64()
}

impl<'a, R: Real> Distributed<'a, R> {
    /// Rows `[id, kind, x, y, vx, vy, rho, drho, ax, ay, u, du, mass]` of the owned particles.
    fn owned_rows(&self) -> Vec<u64> {
        self.owned_rows_of(&self.local.state_arrays())
    }

    /// [`Self::owned_rows`] from the world's state arrays.
    fn owned_rows_of(&self, a: &[Vec<u64>]) -> Vec<u64> {
        let mut rows = Vec::with_capacity(ROW * self.ids.len());
        for (i, &id) in self.ids.iter().enumerate() {
            if self.owned[i] {
                rows.push(u64::from(id));
                for (k, arr) in a.iter().enumerate() {
                    rows.push(if (k == 9 || k == 10) && !self.aux { 0 } else { arr[i] });
                }
            }
        }
        rows
    }

    /// Rows `[global index, values...]` of `width` values, one for each owned particle `i`
    /// for which `values(i, row)` appends its values and returns true, from every rank, in
    /// global order.
    fn gather_owned(&self, width: usize, mut values: impl FnMut(usize, &mut Vec<u64>) -> bool) -> Vec<u64> {
        let mut rows = Vec::new();
        for (i, &id) in self.ids.iter().enumerate() {
            if self.owned[i] {
                let start = rows.len();
                rows.push(u64::from(id));
                if !values(i, &mut rows) {
                    rows.truncate(start);
                }
            }
        }
        let mut all = all_gather_v(&rows);
        sort_rows(&mut all, width);
        all
    }

    /// Every rank's owned rows, in global order: the whole state's arrays.
    fn gather_arrays(&self) -> Vec<Vec<u64>> {
        let mut rows = all_gather_v(&self.owned_rows());
        sort_rows(&mut rows, ROW);
        columns(&rows, self.aux)
    }

    /// Rebuilds this rank's world from candidate rows (global order not required): keeps what
    /// this rank holds under the current cuts.
    fn load(&mut self, rows: &[u64], step: u64) -> Result<()> {
        let mut mine: Vec<u64> = Vec::with_capacity(rows.len());
        for r in rows.chunks_exact(ROW) {
            if self.slabs.holds(self.rank, pos::<R>(r[2])) {
                mine.extend_from_slice(r);
            }
        }
        sort_rows(&mut mine, ROW);
        self.ids = mine.chunks_exact(ROW).map(|r| r[0] as u32).collect();
        self.owned = mine.chunks_exact(ROW).map(|r| self.slabs.owner(pos::<R>(r[2])) == self.rank).collect();
        let arrays = columns(&mine, self.aux);
        let (cap, _) = self.local.capacity();
        let res = if self.ids.len() > cap {
            Err(anyhow!(
                "rank {} needs {} particles (owned and halo) and its world holds {cap}: the \
                 particles crowd into one slab faster than the load balance re-cuts",
                self.rank,
                self.ids.len()
            ))
        } else {
            self.local.restore_arrays(&local_params(&self.params, &self.ids), step, &arrays)
        };
        // every rank leaves together when one fails
        if all_max_u64(u64::from(res.is_err())) > 0 {
            res?;
            bail!("another MPI rank failed to rebuild its part (its message says why)");
        }
        self.step = step;
        Ok(())
    }

    /// After a step: send the owned particles some other rank holds, receive theirs, re-cut
    /// when the counts drift, rebuild.
    fn exchange(&mut self) -> Result<()> {
        let rows = match self.after.take() {
            Some(r) => r,
            None => self.owned_rows(),
        };
        let ranks = self.slabs.ranks();
        let step = self.step;
        let mut rebalance = false;
        if step.is_multiple_of(BALANCE_EVERY) {
            let owned = self.owned.iter().filter(|&&o| o).count() as u64;
            let most = all_max_u64(owned);
            let mean = self.n_global as f64 / ranks as f64;
            if most as f64 > IMBALANCE * mean {
                // re-cut at the quantiles of every owned position; all ranks get the same list
                let xs: Vec<u64> = rows.chunks_exact(ROW).map(|r| pos::<R>(r[2]).to_bits()).collect();
                let mut all: Vec<f64> = all_gather_v(&xs).into_iter().map(f64::from_bits).collect();
                self.slabs = Slabs::balanced(&mut all, ranks, &self.params);
                rebalance = true;
            }
        }
        // to each other rank the owned rows it holds under the (new) cuts
        let mut out = vec![Vec::new(); ranks];
        for r in rows.chunks_exact(ROW) {
            let x = pos::<R>(r[2]);
            for (q, o) in out.iter_mut().enumerate() {
                if q != self.rank && self.slabs.holds(q, x) {
                    o.extend_from_slice(r);
                }
            }
        }
        let mut got = all_to_all_v(&out);
        self.sent_rows += out.iter().map(|o| (o.len() / ROW) as u64).sum::<u64>();
        self.exchanges += 1;
        self.rebalances += u64::from(rebalance);
        got.extend_from_slice(&rows);
        sort_rows(&mut got, ROW);
        self.load(&got, step)
    }

    /// The local step, then the exchange and the report combined over ranks. A failure on any
    /// rank fails the step on all (so that every rank leaves the loop together).
    fn finish(&mut self, stepped: Result<StepReport, WorldError>) -> Result<StepReport, WorldError> {
        let failed = all_max_u64(u64::from(stepped.is_err()));
        let local = match (stepped, failed) {
            (Ok(r), 0) => r,
            (Err(e), _) => return Err(e),
            (Ok(_), _) => return Err(WorldError::NotConfigured),
        };
        let report = self.combine(&local);
        // the exchange waits for the next step: until then the world is the stepped one, whose
        // owned particles are the state and whose pressures and stresses are the step's own
        // (what outputs read); a run that stops here never exchanges
        self.step += 1;
        self.pending = true;
        Ok(report)
    }

    /// The measured wall force of the last step: every rank's owned particles' terms, summed
    /// in global order as the single process sums them.
    fn wall_force(&self) -> [f64; 2] {
        if self.params.measured_walls.is_none() {
            return [0.0, 0.0];
        }
        let terms = self.local.wall_force_terms();
        // a zero term leaves a sum unchanged (it is never -0 - -0 here: the sums start at +0)
        let all = self.gather_owned(5, |i, row| {
            let t = &terms[i];
            row.extend_from_slice(t);
            t.iter().any(|&b| R::from_bits64(b) != R::ZERO)
        });
        let sorted: Vec<[u64; 4]> = all.chunks_exact(5).map(|r| [r[1], r[2], r[3], r[4]]).collect();
        self.local.sum_wall_force(&sorted)
    }

    /// Before a step: the one value of the step that every particle sees, the largest fluid
    /// speed that scales the δ⁺ shift, from all ranks (each rank's world holds only a part).
    fn prepare(&mut self) -> Result<(), WorldError> {
        if self.pending {
            self.pending = false;
            if let Err(e) = self.exchange() {
                eprintln!("error: rank {}: {e:#}", self.rank);
                return Err(WorldError::StateMismatch);
            }
        }
        let u2 = all_max_f64(self.local.predicted_speed2());
        self.local.set_external_speed2(Some(u2));
        Ok(())
    }

    /// The step report of the whole run from this rank's world and its owned particles.
    fn combine(&mut self, local: &StepReport) -> StepReport {
        let a = self.local.state_arrays();
        // the rows the next exchange sends (the world does not change until then)
        self.after = Some(self.owned_rows_of(&a));
        let b = &self.params.barriers;
        let periodic = self.params.domain.periodic;
        let bounds = self.params.domain.bounds;
        let (mut fluid, mut non_finite, mut out, mut pen, mut nonpos) = (0u64, 0u64, 0u64, 0u64, 0u64);
        let mut first_bad = u64::MAX;
        let (mut rho_min, mut rho_max, mut vmax2, mut amax2, mut ke) =
            (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64, 0.0f64);
        for (i, &id) in self.ids.iter().enumerate() {
            if !self.owned[i] {
                continue;
            }
            let v = |k: usize| pos::<R>(a[k][i]);
            let (x, y, vx, vy, rho) = (v(1), v(2), v(3), v(4), v(5));
            let bad = [x, y, vx, vy, rho].iter().filter(|q| !q.is_finite()).count() as u64
                + u64::from(self.params.energy && self.aux && !v(9).is_finite());
            non_finite += bad;
            if bad > 0 {
                first_bad = first_bad.min(u64::from(id));
            }
            let inside = |q: f64, ax: usize| q >= bounds.min[ax] && q < bounds.max[ax];
            if !(inside(x, 0) && inside(y, 1)) {
                out += 1;
            }
            if a[0][i] != Kind::Fluid as u64 {
                continue;
            }
            fluid += 1;
            let v2 = vx * vx + vy * vy;
            // the squares in R, as the core takes them (a maximum is exact in any order)
            vmax2 = vmax2.max(norm2::<R>(a[3][i], a[4][i]));
            amax2 = amax2.max(norm2::<R>(a[7][i], a[8][i]));
            ke += 0.5 * v(11) * v2;
            if rho.is_nan() || rho <= 0.0 {
                nonpos += 1;
            }
            rho_min = rho_min.min(rho);
            rho_max = rho_max.max(rho);
            if b.penetrated(periodic, x, y) {
                pen += 1;
            }
        }
        // three reductions: the sums of counts, the maxima, the minima (and the energy's sum)
        let sums = all_sum_u64s(&[
            fluid,
            local.pairs,
            out,
            pen,
            non_finite,
            nonpos,
            u64::from(local.coincident_pairs),
        ]);
        let maxs = all_reduce_f64s(
            &[f64::from(local.max_neighbours), f64::from(local.max_cell_occupancy), amax2, vmax2, rho_max],
            SystemOperation::max(),
        );
        let mins = all_reduce_f64s(&[local.limits.cfl, rho_min, first_bad as f64], SystemOperation::min());
        let mut ke = all_reduce_f64s(&[ke], SystemOperation::sum())[0];
        let amax = root::<R>(maxs[2]);
        let h = self.params.h;
        let limits = DtLimits {
            cfl: mins[0],
            viscous: local.limits.viscous,
            force: if amax > 0.0 { 0.25 * (h / amax).sqrt() } else { f64::INFINITY },
        };
        let max_speed = root::<R>(maxs[3]);
        if !ke.is_finite() || !max_speed.is_finite() {
            ke = f64::INFINITY;
        }
        let fluid_any = sums[0] > 0;
        StepReport {
            step: local.step,
            time: local.time,
            fluid: sums[0] as u32,
            max_neighbours: maxs[0] as u32,
            pairs: sums[1],
            max_cell_occupancy: maxs[1] as u32,
            out_of_domain: sums[2] as u32,
            penetrations: sums[3] as u32,
            non_finite: (sums[4] + u64::from(!ke.is_finite())) as u32,
            nonpositive_density: sums[5] as u32,
            first_non_finite: (mins[2] < u64::MAX as f64).then_some(mins[2] as u32),
            wall_force: self.wall_force(),
            coincident_pairs: sums[6] as u32,
            max_speed,
            rho_min: if fluid_any { mins[1] } else { 0.0 },
            rho_max: if fluid_any { maxs[4] } else { 0.0 },
            kinetic_energy: ke,
            limits,
        }
    }
}

/// `params` for a part holding the particles `ids` (ascending global indices): the measured
/// wall range in local indices (the measured walls a part holds are consecutive in it too).
fn local_params(params: &Params, ids: &[u32]) -> Params {
    let mut p = *params;
    if let Some((a, b)) = p.measured_walls {
        p.measured_walls = Some((ids.partition_point(|&g| g < a) as u32, ids.partition_point(|&g| g < b) as u32));
    }
    p
}

/// Sorts rows of `width` values by their first (the global index).
fn sort_rows(rows: &mut Vec<u64>, width: usize) {
    let mut idx: Vec<usize> = (0..rows.len() / width).collect();
    idx.sort_by_key(|&k| rows[k * width]);
    let mut out = Vec::with_capacity(rows.len());
    for k in idx {
        out.extend_from_slice(&rows[k * width..(k + 1) * width]);
    }
    *rows = out;
}

/// The 12 state arrays of sorted rows (`u`, `du` empty without energy arrays).
fn columns(rows: &[u64], aux: bool) -> Vec<Vec<u64>> {
    (1..ROW)
        .map(|k| {
            if (k == 10 || k == 11) && !aux {
                Vec::new()
            } else {
                rows.chunks_exact(ROW).map(|r| r[k]).collect()
            }
        })
        .collect()
}

impl<R: Real> Engine for Distributed<'_, R> {
    fn step(&mut self) -> Result<StepReport, WorldError> {
        self.prepare()?;
        let r = self.local.step();
        self.finish(r)
    }
    fn step_on(&mut self, threads: &Threads) -> Result<StepReport, WorldError> {
        self.prepare()?;
        let r = self.local.step_on(threads);
        self.finish(r)
    }
    fn step_timed(&mut self, threads: &Threads, clock: &StageClock) -> Result<StepReport, WorldError> {
        self.prepare()?;
        let r = self.local.step_timed(threads, clock);
        self.finish(r)
    }
    fn predicted_speed2(&self) -> f64 {
        all_max_f64(self.local.predicted_speed2())
    }
    fn set_external_speed2(&mut self, u2: Option<f64>) {
        self.local.set_external_speed2(u2);
    }
    fn digest(&self) -> u64 {
        let arrays = self.gather_arrays();
        self.local.digest_of(self.step, &arrays).unwrap_or(0)
    }
    fn state_arrays(&self) -> Vec<Vec<u64>> {
        self.gather_arrays()
    }
    fn restore_arrays(&mut self, params: &Params, step: u64, arrays: &[Vec<u64>]) -> Result<()> {
        ensure!(arrays.len() == 12, "checkpoint holds {} state arrays, expected 12", arrays.len());
        self.params = *params;
        let n = arrays[0].len();
        ensure!(n == self.n_global, "the checkpoint holds {n} particles, the scene {}", self.n_global);
        self.aux = !arrays[9].is_empty();
        let mut rows = Vec::with_capacity(ROW * n);
        for i in 0..n {
            rows.push(i as u64);
            for (k, arr) in arrays.iter().enumerate() {
                rows.push(if (k == 9 || k == 10) && !self.aux { 0 } else { arr[i] });
            }
        }
        let mut xs: Vec<f64> = rows.chunks_exact(ROW).map(|r| pos::<R>(r[2])).collect();
        self.slabs = Slabs::balanced(&mut xs, self.slabs.ranks(), params);
        self.pending = false;
        self.after = None;
        self.load(&rows, step)
    }
    fn sort_by_cell(&mut self, _ids: &mut [u32]) -> Result<(), WorldError> {
        Err(WorldError::StateMismatch)
    }
    fn set_body_force(&mut self, f: [f64; 2]) -> Result<(), WorldError> {
        self.local.set_body_force(f)?;
        self.params.body_force = f;
        Ok(())
    }
    fn initial_limits(&mut self) -> Result<DtLimits, WorldError> {
        let l = self.local.initial_limits()?;
        // the force limit from the owned particles' rates (the halo's outer rows miss
        // neighbours); the CFL limit's speeds are exact everywhere
        let a = self.local.state_arrays();
        let mut amax2 = 0.0f64;
        for (i, o) in self.owned.iter().enumerate() {
            if *o && a[0][i] == Kind::Fluid as u64 {
                amax2 = amax2.max(norm2::<R>(a[7][i], a[8][i]));
            }
        }
        let amax = root::<R>(all_max_f64(amax2));
        let h = self.params.h;
        Ok(DtLimits {
            cfl: all_min_f64(l.cfl),
            viscous: l.viscous,
            force: if amax > 0.0 { 0.25 * (h / amax).sqrt() } else { f64::INFINITY },
        })
    }
    fn snapshot(&self) -> Snapshot {
        let s = self.local.snapshot();
        let all = self.gather_owned(SROW, |i, row| {
            row.push(s.kind[i] as u64);
            for col in [&s.x, &s.y, &s.vx, &s.vy, &s.rho, &s.p, &s.mass, &s.tau_xy] {
                row.push(col[i].to_bits());
            }
            row.push(0);
            true
        });
        let rows: Vec<&[u64]> = all.chunks_exact(SROW).collect();
        let col = |c: usize| rows.iter().map(|r| f64::from_bits(r[c])).collect::<Vec<f64>>();
        Snapshot {
            step: s.step,
            time: s.time,
            kind: rows.iter().map(|r| if r[1] == Kind::Wall as u64 { Kind::Wall } else { Kind::Fluid }).collect(),
            x: col(2),
            y: col(3),
            vx: col(4),
            vy: col(5),
            rho: col(6),
            p: col(7),
            mass: col(8),
            tau_xy: col(9),
        }
    }
    fn capacity(&self) -> (usize, usize) {
        self.local.capacity()
    }
    fn static_bytes(&self) -> usize {
        self.local.static_bytes()
    }
    fn scalar_bytes(&self) -> usize {
        self.local.scalar_bytes()
    }
    fn step_count(&self) -> u64 {
        self.step
    }
    fn particle_count(&self) -> usize {
        self.n_global
    }
    fn fluid_momentum_x(&self) -> (f64, f64) {
        // (id, m, vx) of the owned fluid, summed in global order as the single process does
        let a = self.local.state_arrays();
        let all = self.gather_owned(3, |i, row| {
            row.extend_from_slice(&[pos::<R>(a[11][i]).to_bits(), pos::<R>(a[3][i]).to_bits()]);
            a[0][i] == Kind::Fluid as u64
        });
        let (mut m, mut mtot) = (0.0, 0.0);
        for r in all.chunks_exact(3) {
            let (ms, v) = (f64::from_bits(r[1]), f64::from_bits(r[2]));
            m += ms * v;
            mtot += ms;
        }
        (m, mtot)
    }
    fn digest_of(&self, step: u64, arrays: &[Vec<u64>]) -> Result<u64> {
        self.local.digest_of(step, arrays)
    }
    fn wall_force_terms(&self) -> Vec<[u64; 4]> {
        // in global order, gathered like the state
        let terms = self.local.wall_force_terms();
        let all = self.gather_owned(5, |i, row| {
            row.extend_from_slice(&terms[i]);
            true
        });
        let mut out = vec![[0u64; 4]; self.n_global];
        for r in all.chunks_exact(5) {
            out[r[0] as usize] = [r[1], r[2], r[3], r[4]];
        }
        out
    }
    fn sum_wall_force(&self, terms: &[[u64; 4]]) -> [f64; 2] {
        self.local.sum_wall_force(terms)
    }
}

/// Runs `f` on this rank's part of `scene`, as one engine of the whole scene.
pub fn with_engine<R, T, F>(scene: &Scene, sort_every: u64, f: F) -> Result<T>
where
    R: Real + Send,
    T: Send,
    F: FnOnce(&mut dyn Engine) -> Result<T> + Send,
{
    let (rank, ranks) = ranks().ok_or_else(|| anyhow!("MPI is not initialised"))?;
    if ranks > 1 && sort_every > 0 {
        bail!("--sort-every is not supported across MPI ranks (run it on one rank)");
    }
    let mut xs: Vec<f64> = scene.particles.iter().map(|p| R::from_f64(p.x[0]).to_f64()).collect();
    let slabs = Slabs::balanced(&mut xs, ranks, &scene.params);
    let mut local = scene.clone();
    let keep: Vec<bool> = scene.particles.iter().map(|p| slabs.holds(rank, R::from_f64(p.x[0]).to_f64())).collect();
    local.particles = scene.particles.iter().zip(&keep).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
    let ids: Vec<u32> = keep.iter().enumerate().filter(|(_, k)| **k).map(|(i, _)| i as u32).collect();
    local.params = local_params(&scene.params, &ids);
    let owned: Vec<bool> = ids.iter().map(|&i| slabs.owner(R::from_f64(scene.particles[i as usize].x[0]).to_f64()) == rank).collect();
    // room for the particles to drift between slabs before a re-cut
    let most = all_max_u64(ids.len() as u64) as usize;
    let capacity = (most + most / 2 + 1024).min(scene.particles.len());
    let n_global = scene.particles.len();
    let params = scene.params;
    sim::with_engine_at::<R, T, _>(&local, capacity, move |e| {
        let aux = !e.state_arrays()[9].is_empty();
        let mut d = Distributed::<R> {
            local: e,
            params,
            slabs,
            rank,
            ids,
            owned,
            n_global,
            aux,
            step: 0,
            pending: false,
            after: None,
            sent_rows: 0,
            exchanges: 0,
            rebalances: 0,
            _r: std::marker::PhantomData,
        };
        let res = f(&mut d);
        // what the decomposition cost, for the scaling notes
        let sent = all_sum_u64s(&[d.sent_rows])[0];
        let steps = d.exchanges.max(1);
        if rank == 0 && ranks > 1 {
            eprintln!(
                "MPI: {ranks} ranks, halo {:.4} (x-extent), {:.0} particle rows ({:.1} kB) exchanged per step over all ranks, {} re-cuts",
                d.slabs.halo,
                sent as f64 / steps as f64,
                (sent * (ROW as u64) * 8) as f64 / steps as f64 / 1e3,
                d.rebalances
            );
        }
        res
    })
}
