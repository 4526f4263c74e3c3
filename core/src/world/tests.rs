//! The world's unit tests: batched against scalar pair loops, the continuity pass in the force loop.

use super::*;
use crate::exec::Serial;
use crate::grid::Bins;
use crate::kernel::{CubicSpline, Kernel, KernelKind, Quintic, WendlandC2};
use crate::geometry::Aabb;
use crate::params::{DiffusionForm, Params, WallSums};
use crate::particle::Kind;
use crate::real::Real;
use crate::batch::Near;
use crate::stages::{Ctx, Fields, ForceScratch, StateScratch, StrainScratch};
use crate::params::{Eos, Viscosity};
use crate::scenes::{paper_cavity, paper_cavity_particles};
use crate::wall::WallModel;
use crate::stages::ForceOut;
use crate::stages::WallState;
use core::sync::atomic::{AtomicUsize, Ordering};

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

impl<R: Real, St: Storage> WorldIn<R, St> {
    /// What the stages read after [`World::evaluate`]: every field at the evaluation level.
    fn evaluated(&self) -> Ctx<'_, R> {
        let n = self.n;
        let ns = self.ns();
        let cells = self.grid.cells();
        Ctx {
            c: &self.consts,
            grid: &self.grid,
            bins: Bins { start: &self.start[..cells + 1], sorted: &self.sorted[..n] },
            list: crate::batch::List::NONE,
            near: if self.xs.len() >= n {
                Near::CellOrder { x: &self.xs[..n], y: &self.ys[..n] }
            } else {
                Near::Indexed { x: &self.x[..n], y: &self.y[..n] }
            },
            f: Fields {
                p: &self.p[..n],
                exx: &self.exx[..ns],
                exy: &self.exy[..ns],
                eyy: &self.eyy[..ns],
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
        let mut ws = StateScratch::new();
        let shift = R::from_f64(-1e-9);
        for i in 0..n {
            let (a, b) = (ctx.wall_state::<K>(&mut ws, i), ctx.wall_state_scalar::<K>(i));
            let v = |w: &WallState<R>| [w.p, w.rho, w.gvx, w.gvy, w.tvx, w.tvy, w.grx, w.gry, w.lam].map(bits);
            assert_eq!(v(&a), v(&b), "wall state, particle {i}, {p:?}");
            // a state the pass set: a generalised wall's viscous velocity (the cavity's walls
            // are at rest, the fluid is sheared), a fluid's transport shift, density gradient or λ
            let wall = w.kind[i] == Kind::Wall;
            let set = (wall && a.gvx != R::ZERO) || a.tvx != R::ZERO || a.grx != R::ZERO || a.lam != R::ZERO;
            let mut moved = false;
            if ctx.c.shift_on {
                let (sa, sb) = (ctx.shift::<K>(&mut ws, i, shift), ctx.shift_scalar::<K>(i, shift));
                assert_eq!([bits(sa.0), bits(sa.1)], [bits(sb.0), bits(sb.1)], "shift, particle {i}, {p:?}");
                moved = sa.0 != R::ZERO;
            }
            STATES.fetch_add(usize::from(set) + usize::from(moved), Ordering::Relaxed);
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
    let states = STATES.load(Ordering::Relaxed);
    assert!(states > 10_000, "only {states} wall states and shifts set");
}

/// Wall states and shifts the batched-loop comparison met that their passes set (not the
/// defaults), counted across its scenes.
static STATES: AtomicUsize = AtomicUsize::new(0);

/// `Params::grid_cells` is the `C` a world needs: the lean paper cavity configures with exactly
/// that many cell slots and is refused with one fewer, naming the same count.
#[test]
fn grid_cells_sizes_the_world() {
    let p = paper_cavity(40, WallModel::None);
    let c = p.grid_cells();
    // the domain is 1.4 mm wide, the quintic support 3h = 75 µm: 18 cells per axis, plus one slot
    assert_eq!(c, 18 * 18 + 1);
    let mut fits = crate::LeanWorld::<2048, { 18 * 18 + 1 }>::new();
    assert!(fits.configure(&p).is_ok());
    let mut short = crate::LeanWorld::<2048, { 18 * 18 }>::new();
    let e = short.configure(&p).expect_err("one cell short");
    assert_eq!(
        e,
        WorldError::Capacity(crate::CapacityError { what: crate::Resource::Cells, needed: c, capacity: c - 1 })
    );
    let mut wide = p;
    wide.domain.bounds.max[0] = 1e9;
    assert_eq!(wide.grid_cells(), usize::MAX);
}

/// The strain rates take memory only where the stress viscosity reads them (`E`): a world
/// without them steps a scene with another viscosity to the same bits, and refuses a stress
/// scene with the capacity it lacks.
#[test]
fn strain_slots_only_for_the_stress_viscosity() {
    let mut p = paper_cavity(12, WallModel::LennardJones { d: 1e-2, r0: 2.5e-5, n1: 12, n2: 4 });
    p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.0 };
    p.eos = Eos::Tait { gamma: 7 };
    let mut with = World::<f32, 256, 1024, 0, 256, 256>::new();
    let mut without = World::<f32, 256, 1024, 0, 256, 0>::new();
    with.fill(&p);
    without.fill(&p);
    for step in 0..20 {
        with.step().expect("step");
        without.step().expect("step");
        assert_eq!(with.digest(), without.digest(), "step {step}: the strain slots change no bit");
    }
    assert!(World::<f32, 256, 1024, 0, 256, 0>::static_bytes() + 3 * 4 * 256 <= World::<f32, 256, 1024, 0, 256, 256>::static_bytes());
    p.viscosity = Viscosity::Stress;
    let mut short = World::<f32, 256, 1024, 0, 256, 0>::new();
    short.configure(&p).expect("configure");
    let e = short.push_fluid(&ParticleInit { x: [5e-4, 5e-4], v: [0.0, 0.0], rho: p.rho0, mass: 1e-6 });
    assert_eq!(
        e,
        Err(WorldError::Capacity(crate::CapacityError { what: crate::Resource::Strain, needed: 1, capacity: 0 }))
    );
}

/// Fills a world with the 12 × 12 paper cavity.
trait Pusher {
    fn fill(&mut self, p: &Params);
}

impl<St: Storage> Pusher for WorldIn<f32, St> {
    fn fill(&mut self, p: &Params) {
        self.configure(p).expect("configure");
        paper_cavity_particles(12, |k, init| {
            let r = if k == Kind::Fluid { self.push_fluid(&init) } else { self.push_wall(&init) };
            assert!(r.is_ok(), "{r:?}");
        });
    }
}

/// The shift's scale takes a squared speed from outside the world
/// ([`World::set_external_speed2`]): the world's own largest predicted speed changes nothing,
/// a larger one moves the particles differently, and `None` is the default again.
#[test]
fn an_external_speed_scales_the_shift() {
    let mut p = paper_cavity(12, WallModel::None);
    p.viscosity = Viscosity::Artificial { alpha: 0.1, beta: 0.0 };
    p.eos = Eos::Tait { gamma: 7 };
    p.density_diffusion = 0.1;
    p.diffusion_form = DiffusionForm::DeltaSph;
    p.shifting = crate::params::Shifting { factor: 1.0, dx: 2.5e-5 };
    let build = || {
        let mut w = World::<f32, 256, 1024, 256>::new();
        w.configure(&p).expect("configure");
        paper_cavity_particles(12, |k, init| {
            let r = if k == Kind::Fluid { w.push_fluid(&init) } else { w.push_wall(&init) };
            assert!(r.is_ok(), "{r:?}");
        });
        w
    };
    let (mut a, mut own, mut more) = (build(), build(), build());
    for _ in 0..20 {
        let u2 = own.predicted_speed2();
        assert_eq!(u2.to_bits(), a.predicted_speed2().to_bits());
        own.set_external_speed2(Some(u2));
        more.set_external_speed2(Some(4.0 * more.predicted_speed2() + 1e-6));
        a.step().expect("step");
        own.step().expect("step");
        more.step().expect("step");
    }
    assert!(a.predicted_speed2() > 0.0, "the lid moves the fluid");
    assert_eq!(own.digest(), a.digest(), "the world's own speed is what it uses anyway");
    assert_ne!(more.digest(), a.digest(), "a larger external speed shifts further");
    more.set_external_speed2(None);
    let before = more.digest();
    let mut twin = World::<f32, 256, 1024, 256>::new();
    twin.restore(&p, &more.state()).expect("restore");
    more.step().expect("step");
    twin.step().expect("step");
    assert_eq!(more.digest(), twin.digest(), "None: the world's own speed again");
    assert_ne!(before, more.digest());
}

/// The measured wall force is the sum of the particles' terms ([`World::wall_force_terms`],
/// [`World::sum_wall_force`]) in index order, bit for bit, with the collision wall's impulse
/// and with Lennard-Jones, walls as sources and not; and it is not zero (Lennard-Jones alone,
/// without the walls' pressure, touches the fluid only at a few steps).
#[test]
fn the_wall_force_is_the_sum_of_the_particles_terms() {
    let mut total = 0;
    let walls = [
        WallModel::Collision { r0: 2.5e-5, d_p: 2.5e-5, approach_only: false, form: crate::CollisionForm::Literal },
        WallModel::LennardJones { d: 1e-2, r0: 2.5e-5, n1: 12, n2: 4 },
    ];
    for wall in walls {
        for sources in [true, false] {
            let mut p = paper_cavity(12, wall);
            p.walls_are_sources = sources;
            p.body_force = [0.0, -1e-2];
            // the lid's wall particles (stored after the fluid)
            p.measured_walls = Some((144, 160));
            let mut w = World::<f32, 256, 1024, 256>::new();
            w.configure(&p).expect("configure");
            paper_cavity_particles(12, |k, init| {
                let r = if k == Kind::Fluid { w.push_fluid(&init) } else { w.push_wall(&init) };
                assert!(r.is_ok(), "{r:?}");
            });
            let mut nonzero = 0;
            for _ in 0..40 {
                let r = w.step().expect("step");
                let f = w.sum_wall_force((0..w.len()).map(|i| w.wall_force_terms(i)));
                assert_eq!(f.map(f64::to_bits), r.wall_force.map(f64::to_bits), "{wall:?}, sources {sources}, step {}", r.step);
                nonzero += usize::from(f != [0.0, 0.0]);
            }
            assert!(nonzero > 0, "{wall:?}, sources {sources}: no step with a force");
            total += nonzero;
        }
    }
    assert!(total > 100, "only {total} of 160 steps with a force");
}

/// The collision impulse skips the fluid particles with no wall particle in the cells around
/// them (where the world keeps its cell index, `S = N`): a world without the index (`S = 0`)
/// scans every fluid particle, and the two step to the same bits, for the three impulse forms.
/// The grid is shifted so that a cell boundary runs between the walls and the first fluid
/// layer: contacts then happen from a neighbouring cell (counted), and part of the fluid is far
/// enough from the walls to be skipped (counted).
#[test]
fn the_impulse_skips_only_particles_with_no_wall_around() {
    use crate::wall::CollisionForm;
    let dx = crate::scenes::PAPER_DX;
    for form in [CollisionForm::Impulse, CollisionForm::ImpulseUnguarded, CollisionForm::ImpulseNormal] {
        let wall = WallModel::Collision { r0: dx, d_p: dx, approach_only: true, form };
        let mut p = paper_cavity(32, wall);
        p.body_force = [0.0, -2e-2];
        p.domain.bounds.min = [p.domain.bounds.min[0] - dx, p.domain.bounds.min[1] - dx];
        let mut with = World::<f32, 2048, 1024, 0, 2048, 2048>::new();
        let mut without = World::<f32, 2048, 1024, 0, 0, 2048>::new();
        with.fill32(&p);
        without.fill32(&p);
        let (mut skipped, mut across) = (0, 0);
        for step in 0..60 {
            // counted on the binning the step's impulse sees (the positions are those of the
            // evaluation): the first step's, then the one the last step left
            if step > 0 {
                let w = &with;
                let (n, start, sorted) = (w.n, &w.start, &w.sorted);
                let wall_in = |c: usize| (start[c]..start[c + 1]).any(|k| w.kind[sorted[k as usize] as usize] == Kind::Wall);
                let r0sq = (dx * dx) as f32;
                for i in (0..n).filter(|&i| w.kind[i] == Kind::Fluid) {
                    if !crate::grid::any_cell_near(&w.grid, w.x[i], w.y[i], wall_in) {
                        skipped += 1;
                    } else if !wall_in(w.grid.cell_of(w.x[i], w.y[i]) as usize) {
                        let (xi, yi) = (w.x[i], w.y[i]);
                        let contact = (0..n).any(|j| {
                            w.kind[j] == Kind::Wall && (xi - w.x[j]) * (xi - w.x[j]) + (yi - w.y[j]) * (yi - w.y[j]) < r0sq
                        });
                        across += usize::from(contact);
                    }
                }
            }
            with.step().expect("step");
            without.step().expect("step");
            assert_eq!(with.digest(), without.digest(), "{form:?} step {step}: the skip changes no bit");
        }
        assert!(skipped > 0, "{form:?}: no particle was far enough from the walls to be skipped");
        assert!(across > 0, "{form:?}: no contact with a wall particle of a neighbouring cell");
    }
}

impl<St: Storage> WorldIn<f32, St> {
    /// Fills the world with the 32 × 32 paper cavity.
    fn fill32(&mut self, p: &Params) {
        self.configure(p).expect("configure");
        paper_cavity_particles(32, |k, init| {
            let r = if k == Kind::Fluid { self.push_fluid(&init) } else { self.push_wall(&init) };
            assert!(r.is_ok(), "{r:?}");
        });
    }
}
