//! Arbitrary small scenes stepped K times keep their invariants.
//!
//! Parameters come from the input (usually in a typical range, sometimes any `f64`); a scene
//! that `Params::validate` or `World::configure` refuses (including parameters whose derived
//! constants overflow the scalar type, `WorldError::NotRepresentable`) is skipped, and so is a particle that
//! `push_*` refuses. Every step is checked by `wcsph_fuzz::check` (no panic, counts conserved,
//! every non-finite value reported, out-of-domain particles counted and still integrated,
//! walls untouched, periodic wraps land inside). Halfway, a second world restored from the
//! first one's state (when the state is finite) must continue bit for bit (same digest after
//! every remaining step).
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use wcsph_core::{
    Aabb, Barriers, DensityMethod, Domain, Eos, KernelKind, Params, ParticleInit, Real, Viscosity,
    WallModel, World, MAX_SOLIDS,
};
use wcsph_fuzz::check;
use wcsph_fuzz::num::{lin, signed, Num};

#[derive(Arbitrary, Debug)]
enum WallSel {
    None,
    LennardJones {
        d: Num,
        r0: Num,
        n1: u8,
        n2: u8,
    },
    Collision {
        r0: Num,
        dp: Num,
        approach_only: bool,
        form: u8,
    },
}

#[derive(Arbitrary, Debug)]
enum Coord {
    /// Fraction of the domain with 25% margin either side.
    Frac(u16),
    Raw(f64),
}

#[derive(Arbitrary, Debug)]
enum Vel {
    /// Up to twice the sound speed.
    Mach(i16),
    Raw(f64),
}

#[derive(Arbitrary, Debug)]
struct Particle {
    wall: bool,
    x: Coord,
    y: Coord,
    vx: Vel,
    vy: Vel,
    /// Density, `rho0 × 0.5..1.5`.
    rho: Num,
    /// Mass, `rho0 h² × 0.1..10`.
    mass: Num,
}

#[derive(Arbitrary, Debug)]
struct Input {
    double: bool,
    kernel: u8,
    h: Num,
    c: Num,
    /// `dt = cfl h / c`.
    cfl: Num,
    rho0: Num,
    /// `nu = visc h c`.
    visc: Num,
    eos: Option<u8>,
    density: u8,
    viscosity: u8,
    alpha: Num,
    beta: Num,
    energy: bool,
    xsph: Num,
    /// Body force in `c²/h`.
    body: [Num; 2],
    wall: WallSel,
    sources: bool,
    origin: [Num; 2],
    /// Extent in supports.
    extent: [Num; 2],
    periodic: [bool; 2],
    /// Container as fractions of the domain.
    container: Option<[u16; 4]>,
    solid: Option<[u16; 4]>,
    particles: Vec<Particle>,
    steps: u8,
    /// The accuracy ingredients (last, so that older inputs decode as before, without them).
    extra: Option<Extra>,
}

#[derive(Arbitrary, Debug)]
struct Extra {
    /// `p = p0 + c² (ρ - ρ0)` with `p0` in `ρ0 c²` (replaces the EOS above).
    affine: Option<Num>,
    /// The generalised wall, no-slip (true) or free-slip.
    generalised: Option<bool>,
    /// Transport velocity, `p_b` in `ρ0 c²`.
    transport: Option<Num>,
    /// δ-SPH density diffusion, δ in [0, 0.5] (with the continuity density only).
    delta_sph: Option<Num>,
    /// δ⁺ shifting, the factor in [0, 4].
    shifting: Option<Num>,
}

fn frac_box(f: [u16; 4], d: &Aabb) -> Aabb {
    let at = |u: u16, a: usize| d.min[a] + lin(u, -0.1, 1.1) * (d.max[a] - d.min[a]);
    let (x0, x1) = (at(f[0], 0), at(f[1], 0));
    let (y0, y1) = (at(f[2], 1), at(f[3], 1));
    Aabb::new([x0.min(x1), y0.min(y1)], [x0.max(x1), y0.max(y1)])
}

fn params(inp: &Input) -> Params {
    let mut p = Params::DEFAULT;
    p.kernel = [
        KernelKind::Quintic,
        KernelKind::CubicSpline,
        KernelKind::WendlandC2,
    ][inp.kernel as usize % 3];
    p.h = inp.h.log(1e-6, 1.0);
    p.c = inp.c.log(1e-3, 1e3);
    p.dt = inp.cfl.log(1e-4, 2.0) * p.h / p.c;
    p.rho0 = inp.rho0.log(1e-3, 1e4);
    p.nu = inp.visc.log(1e-6, 1.0) * p.h * p.c;
    p.eos = match inp.eos {
        None => Eos::Linear,
        Some(g) => Eos::Tait {
            gamma: g as u32 % 18,
        },
    };
    p.density = match inp.density % 3 {
        0 => DensityMethod::Continuity,
        1 => DensityMethod::Summation { normalise: false },
        _ => DensityMethod::Summation { normalise: true },
    };
    p.viscosity = match inp.viscosity % 4 {
        0 => Viscosity::None,
        1 => Viscosity::Stress,
        2 => Viscosity::Morris,
        _ => Viscosity::Artificial {
            alpha: inp.alpha.lin(0.0, 2.0),
            beta: inp.beta.lin(0.0, 4.0),
        },
    };
    if p.viscosity == Viscosity::None && inp.visc.log(1.0, 2.0) < 1.5 {
        p.nu = 0.0;
    }
    p.energy = inp.energy;
    p.xsph = match inp.xsph {
        Num::Typical(u) if u < 32768 => 0.0,
        x => x.lin(0.0, 1.0),
    };
    let acc = p.c * p.c / p.h;
    p.body_force = [
        inp.body[0].lin(-0.1, 0.1) * acc,
        inp.body[1].lin(-0.1, 0.1) * acc,
    ];
    let support = p.kernel.support() * p.h;
    p.wall = match inp.wall {
        WallSel::None => WallModel::None,
        WallSel::LennardJones { d, r0, n1, n2 } => WallModel::LennardJones {
            d: d.log(1e-6, 1e2) * p.c * p.c,
            r0: r0.lin(0.05, 1.0) * support,
            n1: n1 as u32,
            n2: n2 as u32,
        },
        WallSel::Collision {
            r0,
            dp,
            approach_only,
            form,
        } => WallModel::Collision {
            r0: r0.lin(0.05, 1.0) * support,
            d_p: dp.log(0.1, 10.0) * p.h,
            approach_only,
            form: wcsph_fuzz::walls::collision_form(form),
        },
    };
    p.walls_are_sources = inp.sources;
    if let Some(e) = &inp.extra {
        let pc = p.rho0 * p.c * p.c;
        if let Some(p0) = e.affine {
            p.eos = Eos::Affine { p0: p0.lin(-1.0, 2.0) * pc };
        }
        if let Some(no_slip) = e.generalised {
            p.wall_sums = wcsph_core::WallSums::Generalised { no_slip };
        }
        if let Some(pb) = e.transport {
            p.transport_pressure = pb.lin(0.0, 20.0) * pc;
        }
        if let Some(d) = e.delta_sph {
            if matches!(p.density, wcsph_core::DensityMethod::Continuity) {
                p.density_diffusion = d.lin(0.0, 0.5);
                p.diffusion_form = wcsph_core::DiffusionForm::DeltaSph;
            }
        }
        if let Some(k) = e.shifting {
            p.shifting = wcsph_core::Shifting { factor: k.lin(0.0, 4.0), dx: p.h };
        }
    }
    let mut min = [0.0; 2];
    let mut max = [0.0; 2];
    for a in 0..2 {
        min[a] = inp.origin[a].lin(-10.0, 10.0) * support;
        max[a] = min[a] + inp.extent[a].lin(0.5, 12.0) * support;
    }
    p.domain = Domain {
        bounds: Aabb::new(min, max),
        periodic: inp.periodic,
    };
    let d = p.domain.bounds;
    let mut solids = [None; MAX_SOLIDS];
    solids[0] = inp.solid.map(|f| frac_box(f, &d));
    p.barriers = Barriers {
        container: inp.container.map(|f| frac_box(f, &d)),
        solids,
    };
    p
}

fn particle(q: &Particle, p: &Params) -> ParticleInit {
    let d = p.domain.bounds;
    let coord = |c: &Coord, a: usize| match *c {
        Coord::Frac(u) => d.min[a] + lin(u, -0.25, 1.25) * (d.max[a] - d.min[a]),
        Coord::Raw(v) => v,
    };
    let vel = |v: &Vel| match *v {
        Vel::Mach(i) => 2.0 * signed(i) * p.c,
        Vel::Raw(v) => v,
    };
    ParticleInit {
        x: [coord(&q.x, 0), coord(&q.y, 1)],
        v: [vel(&q.vx), vel(&q.vy)],
        rho: q.rho.lin(0.5, 1.5) * p.rho0,
        mass: q.mass.log(0.1, 10.0) * p.rho0 * p.h * p.h,
    }
}

fn run<R: Real>(p: &Params, parts: &[(bool, ParticleInit)], steps: u32) {
    let mut w = World::<R, 64, 1024, 64>::new();
    if w.configure(p).is_err() {
        return;
    }
    for (wall, q) in parts {
        let _ = if *wall {
            w.push_wall(q)
        } else {
            w.push_fluid(q)
        };
    }
    let g = check::grid_of(&w);
    let half = steps / 2;
    let mut twin: Option<World<R, 64, 1024, 64>> = None;
    for k in 0..steps {
        if k == half && check::state_finite(&w.state()) {
            let mut b = World::<R, 64, 1024, 64>::new();
            match b.restore(p, &w.state()) {
                Ok(()) => {}
                Err(e) => panic!("restore of a finite state failed: {e}"),
            }
            assert_eq!(
                b.digest(),
                w.digest(),
                "restored world differs before stepping"
            );
            twin = Some(b);
        }
        check::step_checked(&mut w, &g);
        if let Some(b) = twin.as_mut() {
            let r = b.step();
            assert!(r.is_ok(), "twin step failed");
            assert_eq!(
                b.digest(),
                w.digest(),
                "restored world diverged at step {}",
                w.step_count()
            );
        }
    }
}

fuzz_target!(|inp: Input| {
    let p = params(&inp);
    if p.validate().is_err() {
        return;
    }
    let parts: Vec<(bool, ParticleInit)> = inp
        .particles
        .iter()
        .take(64)
        .map(|q| (q.wall, particle(q, &p)))
        .collect();
    let steps = 1 + inp.steps as u32 % 100;
    if inp.double {
        run::<f64>(&p, &parts, steps);
    } else {
        run::<f32>(&p, &parts, steps);
    }
});
