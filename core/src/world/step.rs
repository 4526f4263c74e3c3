//! The WCSPH step: predict, bin, evaluate the rates, integrate, collide with the walls.

use super::{EvalSummary, WorldIn};
use crate::storage::Storage;
use crate::exec::{self, Executor, Optional, Serial, Stage};
use crate::grid::{self, Bins};
use crate::kernel::{CubicSpline, Kernel, KernelKind, Quintic, WendlandC2};
use crate::error::WorldError;
use crate::params::DensityMethod;
use crate::particle::Kind;
use crate::real::Real;
use crate::report::StepReport;
use crate::wall::{Contacts, ImpulseConsts};
use crate::batch::{self, List, Near, LIST_MAX};
use crate::stages::{Ctx, Fields, ForceScratch, PairStats, StateScratch, StrainScratch, WallState};

impl<R: Real, St: Storage> WorldIn<R, St> {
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

        // predict: values at the full step, from the half-step state and the last rates (each
        // particle from its own slots: any split of the loop gives the same bits)
        exec.stage(Stage::Predict);
        let generalised = c.generalised;
        let started = self.step > 0;
        let na = self.na();
        {
            let (kind, vx, vy, ax, ay) = (&self.kind[..n], &self.vx[..n], &self.vy[..n], &self.ax[..n], &self.ay[..n]);
            let (rho, drho, u, du) = (&self.rho[..n], &self.drho[..n], &self.u[..na], &self.du[..na]);
            let out = (
                (&mut self.vpx[..n], &mut self.vpy[..n]),
                (&mut self.rhoe[..n], Optional(&mut self.ue[..na])),
            );
            exec::update(exec, 0, out, n, &|i, cur| {
                let ((vpx, vpy), (rhoe, ue)) = cur;
                if kind[i] != Kind::Fluid {
                    // a generalised wall's evaluation density is recomputed from the fluid
                    // every step; until then it is its rest density (what a restored world
                    // starts from)
                    return (((vpx, vpy), (if generalised { rho[i] } else { rhoe }, ue)), ());
                }
                let next = if started {
                    (
                        (vx[i] + c.half_dt * ax[i], vy[i] + c.half_dt * ay[i]),
                        (
                            if continuity { rho[i] + c.half_dt * drho[i] } else { rhoe },
                            if c.energy { u[i] + c.half_dt * du[i] } else { ue },
                        ),
                    )
                } else {
                    ((vx[i], vy[i]), (rho[i], if c.energy { u[i] } else { ue }))
                };
                (next, ())
            });
        }

        let mut eval = self.evaluate(exec);

        // integrate (per particle from its own slots, split over the executor like predict)
        exec.stage(Stage::Integrate);
        let first = self.step == 0;
        let kdt = if first { c.half_dt } else { c.dt };
        // the collision wall's impulse acts between the kick and the drift
        let impulse = c.wall.impulse();
        {
            let grid = &self.grid;
            let (kind, ax, ay, drho, rhoe) = (&self.kind[..n], &self.ax[..n], &self.ay[..n], &self.drho[..n], &self.rhoe[..n]);
            let (du, xsx, xsy) = (&self.du[..na], &self.xsx[..na], &self.xsy[..na]);
            let moves = Moves::of(&self.tvx[..na], &self.tvy[..na], &self.shx[..na], &self.shy[..na]);
            let drift_now = impulse.is_none();
            let out = (
                ((&mut self.vx[..n], &mut self.vy[..n]), (&mut self.rho[..n], Optional(&mut self.u[..na]))),
                (&mut self.x[..n], &mut self.y[..n]),
            );
            exec::update(exec, 0, out, n, &|i, cur| {
                if kind[i] != Kind::Fluid {
                    return (cur, ());
                }
                let (((mut vx, mut vy), (mut rho, mut u)), (mut x, mut y)) = cur;
                vx += kdt * ax[i];
                vy += kdt * ay[i];
                if let Some(f) = &c.fringe {
                    (vx, vy) = f.relax(x, y, vx, vy, kdt);
                }
                if continuity {
                    rho += kdt * drho[i];
                } else {
                    rho = rhoe[i];
                }
                if c.energy {
                    u += kdt * du[i];
                }
                if c.xsph_on {
                    vx += xsx[i];
                    vy += xsy[i];
                }
                if drift_now {
                    (x, y) = moves.drift(&c, grid, i, x, y, vx, vy);
                }
                ((((vx, vy), (rho, u)), (x, y)), ())
            });
        }
        if let Some(k) = impulse {
            let f = self.collide(exec, k);
            eval.wall_force[0] += f[0];
            eval.wall_force[1] += f[1];
            let grid = &self.grid;
            let (kind, vpx, vpy) = (&self.kind[..n], &self.vpx[..n], &self.vpy[..n]);
            let moves = Moves::of(&self.tvx[..na], &self.tvy[..na], &self.shx[..na], &self.shy[..na]);
            let out = ((&mut self.vx[..n], &mut self.vy[..n]), (&mut self.x[..n], &mut self.y[..n]));
            exec::update(exec, 0, out, n, &|i, cur| {
                if kind[i] != Kind::Fluid {
                    return (cur, ());
                }
                let (_, (x, y)) = cur;
                let (vx, vy) = (vpx[i], vpy[i]);
                (((vx, vy), moves.drift(&c, grid, i, x, y, vx, vy)), ())
            });
        }
        self.step += 1;

        exec.stage(Stage::Diagnose);
        let report = self.diagnose(exec, &eval);
        exec.stage(Stage::Done);
        Ok(report)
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
        // where the world keeps the cell index, it marks the first cell-order slot of each cell
        // holding a wall particle (the index is free until the next binning): a fluid particle
        // with no such cell around it has no contact, and its impulse is its velocity as it is
        let binned = (self.start[cells] as usize).min(n);
        let walls = self.cell_order();
        if walls {
            let (grid, kind, start, sorted) = (&self.grid, &self.kind[..n], &self.start[..cells + 1], &self.sorted[..binned]);
            let (xs, ys) = (&self.xs[..binned], &self.ys[..binned]);
            exec::fill(exec, 0, &mut self.keys[..binned], binned, &|k| {
                let c = grid.cell_of(xs[k], ys[k]);
                let first = c != grid::NO_CELL && start[c as usize] as usize == k;
                let wall = first && {
                    let (s, e) = (start[c as usize] as usize, start[c as usize + 1] as usize);
                    sorted[s..e].iter().any(|&j| kind[j as usize] == Kind::Wall)
                };
                (u32::from(wall), ())
            });
        }
        let contacts = Contacts {
            wall_cells: if walls { Some(&self.keys[..binned]) } else { None },
            r0sq: k.r0sq,
            five_over_dp2: k.five_over_dp2,
            approach_only: k.approach_only,
            guard: k.guard,
            guard_frac: k.guard_frac,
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
            // the impulse's measured shares go beside the force pass's (kept for
            // `wall_force_terms`), in the wall-state pass's pressure and density slots, free
            // once the walls' values are copied
            (Optional(&mut self.wp[..na]), Optional(&mut self.wrho[..na])),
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
                    body[0] -= self.m[i] * self.wp[i] * inv_dt;
                    body[1] -= self.m[i] * self.wrho[i] * inv_dt;
                }
            }
        }
        [body[0].to_f64(), body[1].to_f64()]
    }

    /// Bins the particles and evaluates every rate at the current (predicted) state.
    pub(super) fn evaluate<E: Executor>(&mut self, exec: &E) -> EvalSummary<R> {
        let n = self.n;
        exec.stage(Stage::Bin);
        if self.cell_order() {
            grid::bin_keyed(exec, &self.grid, &self.x[..n], &self.y[..n], &mut self.keys[..n], &mut self.start, &mut self.sorted[..n]);
        } else {
            grid::bin(&self.grid, &self.x[..n], &self.y[..n], &mut self.start, &mut self.sorted[..n]);
        }
        if self.cell_order() {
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

    pub(super) fn evaluate_with<K: Kernel, E: Executor>(&mut self, exec: &E) -> EvalSummary<R> {
        let n = self.n;
        let ns = self.ns();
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
        let near = if self.cell_order() {
            Near::CellOrder { x: &self.xs[..n], y: &self.ys[..n] }
        } else {
            Near::Indexed { x: &self.x[..n], y: &self.y[..n] }
        };
        // the pair list: where a kind of particle is scanned by more than one batched pass
        // (strain rates, wall state, shift, forces), the first pass that scans a particle
        // records its pairs and the later passes read them (the positions do not move in
        // between: the same pairs in the same order); its rows are marked here
        let wall_state = self.wall_state_on();
        let (fluid_passes, wall_passes) = self.params.pair_passes();
        let pairs = self.list_pairs();
        let listed = (fluid_passes >= 2, wall_passes >= 2);
        let list = if pairs > 0 && (listed.0 || listed.1) && n < LIST_MAX && self.list.len() >= n * (pairs + 1) {
            // one store per row
            for (row, &k) in self.list[..n * (pairs + 1)].chunks_exact_mut(pairs + 1).zip(&self.kind[..n]) {
                batch::mark(row, (k == Kind::Fluid && listed.0) || (k == Kind::Wall && listed.1));
            }
            List { rows: &self.list[..n * (pairs + 1)], pairs }
        } else {
            List::NONE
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
                list: List::NONE,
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
        {
            let (kind, rhoe) = (&self.kind[..n], &self.rhoe[..n]);
            exec::update(exec, 0, &mut self.p[..n], n, &|i, p: R| {
                (if kind[i] == Kind::Fluid { c.pressure(rhoe[i]) } else { p }, ())
            });
        }
        // the wall state (generalised wall, transport velocity), still in the EOS stage
        if wall_state {
            let ctx = Ctx {
                c,
                grid,
                bins: bins(),
                near,
                list,
                f: Fields { p: &self.p[..n], ..Fields::base(&self.kind[..n], &self.x[..n], &self.y[..n], &self.vpx[..n], &self.vpy[..n], &self.rhoe[..n], &self.m[..n]) },
            };
            let out = (
                ((&mut self.wp[..n], &mut self.wrho[..n]), (&mut self.gvx[..n], &mut self.gvy[..n])),
                ((&mut self.tvx[..n], &mut self.tvy[..n]), ((&mut self.grx[..n], &mut self.gry[..n]), &mut self.lam[..n])),
            );
            exec::fill_with(exec, 0, out, n, &StateScratch::new, &|s, i| {
                let w: WallState<R> = ctx.wall_state::<K>(s, i);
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
                if let Some(e) = self.external_speed2 {
                    u2 = u2.max(e);
                }
                let shift = c.shift * u2.sqrt();
                let ctx = Ctx {
                    c,
                    grid,
                    bins: bins(),
                    near,
                    list,
                    f: Fields { lam: &self.lam[..n], ..ctx.f },
                };
                let out = (&mut self.shx[..n], &mut self.shy[..n]);
                exec::fill_with(exec, 0, out, n, &StateScratch::new, &|s, i| (ctx.shift::<K>(s, i, shift), ()));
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
                list,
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
            list,
            f: Fields {
                p: &self.p[..n],
                exx: &self.exx[..ns],
                exy: &self.exy[..ns],
                eyy: &self.eyy[..ns],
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
        // (maxima of squares: exact whatever the split)
        let (kind, vpx, vpy, ax, ay) = (&self.kind[..n], &self.vpx[..n], &self.vpy[..n], &self.ax[..n], &self.ay[..n]);
        let Maxima { v2: vmax2, a2: amax2 } = exec::fill(exec, 0, (), n, &|i| {
            let mut m: Maxima<R> = Maxima::default();
            m.v2 = m.v2.max(vpx[i] * vpx[i] + vpy[i] * vpy[i]);
            if kind[i] == Kind::Fluid {
                m.a2 = m.a2.max(ax[i] * ax[i] + ay[i] * ay[i]);
            }
            ((), m)
        });
        EvalSummary {
            wall_force: [body[0].to_f64(), body[1].to_f64()],
            vmax: vmax2.sqrt(),
            amax: amax2.sqrt(),
            max_neighbours: pairs.max_neighbours,
            coincident: pairs.coincident,
            pairs: pairs.pairs,
        }
    }
}

/// What moves a fluid particle over the step besides its velocity: the transport velocity's
/// `ṽ - v` and the shift `δr` (the auxiliary arrays; read only where the scene turns them on).
struct Moves<'a, R> {
    tvx: &'a [R],
    tvy: &'a [R],
    shx: &'a [R],
    shy: &'a [R],
}

impl<'a, R: Real> Moves<'a, R> {
    fn of(tvx: &'a [R], tvy: &'a [R], shx: &'a [R], shy: &'a [R]) -> Self {
        Self { tvx, tvy, shx, shy }
    }

    /// Fluid particle i's position after the step with velocity `(vx, vy)`, plus `ṽ - v` with
    /// the transport velocity, plus the shift `δr` with shifting, wrapped on periodic axes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn drift(&self, c: &crate::stages::Consts<R>, grid: &crate::grid::Grid<R>, i: usize, x: R, y: R, vx: R, vy: R) -> (R, R) {
        let dt = c.dt;
        let (mut vx, mut vy) = (vx, vy);
        if c.transport_on {
            vx += self.tvx[i];
            vy += self.tvy[i];
        }
        let (mut x, mut y) = (x + dt * vx, y + dt * vy);
        if c.shift_on {
            x += self.shx[i];
            y += self.shy[i];
        }
        (grid.wrap(x, 0), grid.wrap(y, 1))
    }
}

/// The largest squared speed and acceleration of a stretch of particles (both start at zero, so
/// a NaN never enters: the max keeps its left side).
struct Maxima<R> {
    v2: R,
    a2: R,
}

impl<R: Real> Default for Maxima<R> {
    fn default() -> Self {
        Self { v2: R::ZERO, a2: R::ZERO }
    }
}

impl<R: Real> crate::exec::Stat for Maxima<R> {
    fn merge(self, o: Self) -> Self {
        Self { v2: self.v2.max(o.v2), a2: self.a2.max(o.a2) }
    }
}
