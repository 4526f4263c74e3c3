//! Built-in scenes, without a case file: for firmware (no file system, no allocator) and for
//! tests that cross-check the host's case loader.
//!
//! # The paper cavity (SPEC §5.1), generalised
//!
//! [`paper_cavity`] gives the parameters and [`paper_cavity_particles`] the particles of the
//! shear-driven cavity of Wang & Wang (2018), §5.1, with `per_side × per_side` fluid particles
//! instead of 40 × 40:
//!
//! - square side `L = per_side · dx`, `dx = h = 2.5e-5 m`, quintic kernel, continuity density,
//!   stress viscosity, ρ0 = 1000 kg/m³, ν = 1e-6 m²/s, c = 0.01 m/s, `p = c² ρ`
//!   ([`Eos::Linear`]), dt = 5e-5 s, lid speed U = 1e-3 m/s in +x;
//! - fluid particles at cell centres `((i + ½) dx, (j + ½) dx)`, mass `ρ0 dx²`, at rest;
//! - `4 · per_side` wall particles at spacing dx on the perimeter: the lid `y = L` (corners
//!   included) moving at U, the bottom `y = 0` (corners included), the left and right sides
//!   without corners; mass `ρ0 dx²`;
//! - container = the cavity box; grid domain = the cavity box with a margin of 8h on each side.
//!
//! For `per_side = 40` the parameters and the particles, in order, are bit for bit those that
//! the host's loader builds from `cases/cavity_paper.toml` (checked by `tests/tests/physics/scenes.rs`):
//! fluid first (x the outer loop, y the inner one), then the wall lines lid, bottom, left,
//! right, each from its `from` to its `to` point as the loader computes it.
//!
//! Lengths that a case file writes as decimals (`L`, the margin, the domain corners) are
//! computed here as `k / 40000` (`k` a whole number of dx, 40000 = 1/dx exactly), which is the
//! double nearest to the decimal value, as a TOML parser gives it; `k · 2.5e-5` is not always
//! (e.g. `48 · 2.5e-5 ≠ 1.2e-3`). Fluid positions use the loader's own formula.

use crate::kernel::KernelKind;
use crate::geometry::{Aabb, Domain};
use crate::params::{Barriers, DensityMethod, Eos, Params, Viscosity, MAX_SOLIDS};
use crate::real::Real;
use crate::particle::Kind;
use crate::wall::{CollisionForm, WallModel};
use crate::error::WorldError;
use crate::storage::Storage;
use crate::world::{ParticleInit, WorldIn};

/// Particle spacing and smoothing length of the paper cavity, `dx = h` (m).
pub const PAPER_DX: f64 = 2.5e-5;
/// `1 / dx`, exact in binary.
const PER_METRE: f64 = 40_000.0;
/// Reference density ρ0 (kg/m³).
pub const PAPER_RHO0: f64 = 1000.0;
/// Kinematic viscosity ν (m²/s).
pub const PAPER_NU: f64 = 1e-6;
/// Lid speed U (m/s), in +x.
pub const PAPER_LID_SPEED: f64 = 1e-3;
/// Artificial sound speed c (m/s).
pub const PAPER_SOUND_SPEED: f64 = 0.01;
/// Time step (s).
pub const PAPER_DT: f64 = 5e-5;
/// Grid margin around the cavity box, in h, on every side.
pub const PAPER_MARGIN_H: u32 = 8;
/// Fluid particles per side of the paper's own cavity.
pub const PAPER_PER_SIDE: u32 = 40;

/// The paper's particle-collision wall (`r0 = dx`, `d_p = h`) in the default impulse form
/// (approaching pairs, capped, tangential wall velocity), as in `cases/cavity_paper.toml`.
pub const PAPER_COLLISION: WallModel = WallModel::Collision {
    r0: PAPER_DX,
    d_p: PAPER_DX,
    approach_only: true,
    form: CollisionForm::Impulse,
};

/// The paper's particle-collision wall read literally: an acceleration in the predicted state
/// from every pair inside r0 (blows up at step 1285 of the paper cavity).
pub const PAPER_COLLISION_LITERAL: WallModel = WallModel::Collision {
    r0: PAPER_DX,
    d_p: PAPER_DX,
    approach_only: false,
    form: CollisionForm::Literal,
};

/// Lennard-Jones with Liu & Liu's constants (`D = 1e-2`, `r0 = dx/2`, 12-4), as in
/// `cases/cavity_paper.toml`.
pub const PAPER_LENNARD_JONES: WallModel = WallModel::LennardJones {
    d: 1e-2,
    r0: 0.5 * PAPER_DX,
    n1: 12,
    n2: 4,
};

/// `k · dx` as the double nearest to its decimal value (see the module documentation).
fn lattice(k: i64) -> f64 {
    k as f64 / PER_METRE
}

/// Cavity side `L = per_side · dx` (m).
pub fn paper_cavity_side(per_side: u32) -> f64 {
    lattice(i64::from(per_side))
}

/// Particles of the generalised paper cavity: `per_side²` fluid plus `4 · per_side` wall.
pub const fn paper_cavity_len(per_side: u32) -> usize {
    let n = per_side as usize;
    n * n + 4 * n
}

/// Grid cell slots (`C` of [`World`]) that the generalised paper cavity needs, at least: the
/// grid has `⌊(per_side + 16)/3⌋²` cells (domain side `(per_side + 16) h`, quintic support
/// 3h), plus one slot.
pub const fn paper_cavity_cells(per_side: u32) -> usize {
    let q = (per_side as usize + 2 * PAPER_MARGIN_H as usize) / 3;
    let q = if q < 1 { 1 } else { q };
    q * q + 1
}

/// Parameters of the generalised paper cavity with the given wall model (see the module
/// documentation). `per_side` must be at least 1.
pub fn paper_cavity(per_side: u32, wall: WallModel) -> Params {
    let side = paper_cavity_side(per_side);
    let margin = i64::from(PAPER_MARGIN_H);
    let lo = lattice(-margin);
    let hi = lattice(i64::from(per_side) + margin);
    Params {
        kernel: KernelKind::Quintic,
        h: PAPER_DX,
        dt: PAPER_DT,
        rho0: PAPER_RHO0,
        c: PAPER_SOUND_SPEED,
        nu: PAPER_NU,
        eos: Eos::Linear,
        density: DensityMethod::Continuity,
        viscosity: Viscosity::Stress,
        energy: false,
        xsph: 0.0,
        body_force: [0.0, 0.0],
        density_diffusion: 0.0,
        diffusion_form: crate::params::DiffusionForm::MolteniColagrossi,
        shifting: crate::params::Shifting { factor: 0.0, dx: 0.0 },
        wall,
        wall_sums: crate::params::WallSums::Fixed,
        wall_guard: Params::DEFAULT.wall_guard,
        transport_pressure: 0.0,
        walls_are_sources: true,
        measured_walls: None,
        fringe: crate::params::Fringe::OFF,
        domain: Domain {
            bounds: Aabb::new([lo, lo], [hi, hi]),
            periodic: [false, false],
        },
        barriers: Barriers {
            container: Some(Aabb::new([0.0, 0.0], [side, side])),
            solids: [None; MAX_SOLIDS],
        },
    }
}

/// Calls `f` for every particle of the generalised paper cavity, in storage order: the fluid
/// (x outer, y inner), then the wall lines lid, bottom, left, right.
pub fn paper_cavity_particles(per_side: u32, mut f: impl FnMut(Kind, ParticleInit)) {
    let n = u64::from(per_side);
    let dx = PAPER_DX;
    let rho0 = PAPER_RHO0;
    let mass = rho0 * dx * dx;
    for i in 0..n {
        for j in 0..n {
            let x = [0.0 + (i as f64 + 0.5) * dx, 0.0 + (j as f64 + 0.5) * dx];
            f(
                Kind::Fluid,
                ParticleInit {
                    x,
                    v: [0.0, 0.0],
                    rho: rho0,
                    mass,
                },
            );
        }
    }
    if n == 0 {
        return;
    }
    let l = paper_cavity_side(per_side);
    let lid = [PAPER_LID_SPEED, 0.0];
    let rest = [0.0, 0.0];
    // each line has n spacings and holds the points k0..=k1, as the loader runs it
    let lines = [
        // the lid, corners included
        WallLine {
            from: [0.0, l],
            to: [l, l],
            v: lid,
            k0: 0,
            k1: n,
        },
        // the bottom, corners included
        WallLine {
            from: [0.0, 0.0],
            to: [l, 0.0],
            v: rest,
            k0: 0,
            k1: n,
        },
        // the left side, no corners
        WallLine {
            from: [0.0, 0.0],
            to: [0.0, l],
            v: rest,
            k0: 1,
            k1: n - 1,
        },
        // the right side, no corners
        WallLine {
            from: [l, 0.0],
            to: [l, l],
            v: rest,
            k0: 1,
            k1: n - 1,
        },
    ];
    for WallLine {
        from: a,
        to: b,
        v,
        k0,
        k1,
    } in lines
    {
        for k in k0..=k1 {
            let t = k as f64 / n as f64;
            let x = if k == n {
                b
            } else {
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            };
            f(
                Kind::Wall,
                ParticleInit {
                    x,
                    v,
                    rho: rho0,
                    mass,
                },
            );
        }
    }
}

/// A wall line of the cavity: points `k0..=k1` of `from + (k/n)(to - from)`.
struct WallLine {
    from: [f64; 2],
    to: [f64; 2],
    v: [f64; 2],
    k0: u64,
    k1: u64,
}

/// Configures `world` with [`paper_cavity`] and adds [`paper_cavity_particles`].
///
/// Fails when the parameters are refused or a capacity is too small (size the world with
/// [`paper_cavity_len`] and [`paper_cavity_cells`]).
pub fn build_paper_cavity<R: Real, St: Storage>(
    world: &mut WorldIn<R, St>,
    per_side: u32,
    wall: WallModel,
) -> Result<(), WorldError> {
    world.configure(&paper_cavity(per_side, wall))?;
    let mut result = Ok(());
    paper_cavity_particles(per_side, |kind, p| {
        if result.is_err() {
            return;
        }
        let pushed = match kind {
            Kind::Fluid => world.push_fluid(&p),
            Kind::Wall => world.push_wall(&p),
        };
        if let Err(e) = pushed {
            result = Err(e);
        }
    });
    result
}

/// Units to rewrite a scene in: the SI values of a unit of length, of time and of mass.
///
/// [`paper_natural_units`] gives the paper cavity's natural units, and [`scale_params`] and
/// [`scale_particle`] rewrite a scene in them with the same floating-point operations, in the
/// same order, as the host's `Scene::scaled` (so the scaled scene is the same bits as the
/// host's `scene.scaled(Units::natural(&scene))`; checked by `tests/tests/embedded/embedded.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Unit of length (m).
    pub length: f64,
    /// Unit of time (s).
    pub time: f64,
    /// Unit of mass (kg per unit depth).
    pub mass: f64,
}

/// The natural units of the paper cavity: lengths in h, velocities in the lid speed U, masses
/// in ρ0 h². Every value of the scaled cavity is of order 10⁻² to 10², which I32F32 fixed point
/// ([`crate::real::Fix`]) holds with ~10 significant digits.
pub fn paper_natural_units() -> Units {
    let h = PAPER_DX;
    let u = PAPER_LID_SPEED;
    Units {
        length: h,
        time: h / u,
        mass: PAPER_RHO0 * h * h,
    }
}

/// Parameters in units `u` (the host's `Scene::scaled` arithmetic). The SPH equations are
/// dimensionally consistent, so the scaled scene is the same flow; only rounding differs.
pub fn scale_params(params: &Params, u: Units) -> Params {
    let (l, t, m) = (u.length, u.time, u.mass);
    let vel = l / t;
    let bx = |b: Aabb| Aabb::new([b.min[0] / l, b.min[1] / l], [b.max[0] / l, b.max[1] / l]);
    let mut p = *params;
    p.h /= l;
    p.dt /= t;
    p.rho0 /= m / (l * l);
    p.c /= vel;
    p.nu /= l * l / t;
    p.body_force = [
        p.body_force[0] / (l / (t * t)),
        p.body_force[1] / (l / (t * t)),
    ];
    p.fringe = p.fringe.scaled(l, t);
    // pressures: density × velocity²
    let pressure = m / (l * l) * vel * vel;
    if let Eos::Affine { p0 } = p.eos {
        p.eos = Eos::Affine { p0: p0 / pressure };
    }
    p.transport_pressure /= pressure;
    p.shifting.dx /= l;
    p.domain.bounds = bx(p.domain.bounds);
    p.barriers.container = p.barriers.container.map(bx);
    for b in p.barriers.solids.iter_mut().flatten() {
        *b = bx(*b);
    }
    p.wall = p.wall.scaled(u.length, u.time);
    p
}

/// A particle in units `u` (the host's `Scene::scaled` arithmetic).
pub fn scale_particle(q: ParticleInit, u: Units) -> ParticleInit {
    let (l, t, m) = (u.length, u.time, u.mass);
    let vel = l / t;
    ParticleInit {
        x: [q.x[0] / l, q.x[1] / l],
        v: [q.v[0] / vel, q.v[1] / vel],
        rho: q.rho / (m / (l * l)),
        mass: q.mass / m,
    }
}

/// [`paper_cavity`] in the natural units of [`paper_natural_units`] (`wall` is given in SI
/// units, as for [`paper_cavity`]).
pub fn paper_cavity_natural(per_side: u32, wall: WallModel) -> Params {
    scale_params(&paper_cavity(per_side, wall), paper_natural_units())
}

/// [`build_paper_cavity`] in natural units: the scene for fixed point, which cannot hold the SI
/// values (a particle mass of 6.25e-7 kg is 2684 units of I32F32's last place).
pub fn build_paper_cavity_natural<R: Real, St: Storage>(
    world: &mut WorldIn<R, St>,
    per_side: u32,
    wall: WallModel,
) -> Result<(), WorldError> {
    let u = paper_natural_units();
    world.configure(&paper_cavity_natural(per_side, wall))?;
    let mut result = Ok(());
    paper_cavity_particles(per_side, |kind, p| {
        if result.is_err() {
            return;
        }
        let p = scale_particle(p, u);
        let pushed = match kind {
            Kind::Fluid => world.push_fluid(&p),
            Kind::Wall => world.push_wall(&p),
        };
        if let Err(e) = pushed {
            result = Err(e);
        }
    });
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::World;

    #[test]
    fn counts_and_corners() {
        for per_side in [1u32, 2, 6, 40] {
            let (mut fluid, mut wall) = (0usize, 0usize);
            let mut walls = [[0.0f64; 2]; 4 * 40];
            paper_cavity_particles(per_side, |k, p| match k {
                Kind::Fluid => fluid += 1,
                Kind::Wall => {
                    walls[wall] = p.x;
                    wall += 1;
                }
            });
            let n = per_side as usize;
            assert_eq!(fluid, n * n);
            assert_eq!(wall, 4 * n);
            assert_eq!(fluid + wall, paper_cavity_len(per_side));
            let l = paper_cavity_side(per_side);
            // lid runs (0, L) → (L, L), then the bottom (0, 0) → (L, 0)
            assert_eq!(walls[0], [0.0, l]);
            assert_eq!(walls[n], [l, l]);
            assert_eq!(walls[n + 1], [0.0, 0.0]);
            assert_eq!(walls[2 * n + 1], [l, 0.0]);
        }
    }

    #[test]
    fn decimal_lengths() {
        assert_eq!(paper_cavity_side(40), 1e-3);
        let p = paper_cavity(40, PAPER_COLLISION);
        assert_eq!(p.domain.bounds, Aabb::new([-2e-4, -2e-4], [1.2e-3, 1.2e-3]));
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(PAPER_LENNARD_JONES.range(), 1.25e-5);
    }

    #[test]
    fn natural_units_are_order_one() {
        let p = paper_cavity_natural(40, PAPER_COLLISION);
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.h, 1.0);
        assert!((p.dt - 2e-3).abs() < 1e-15, "{}", p.dt);
        assert!((p.c - 10.0).abs() < 1e-12 && (p.rho0 - 1.0).abs() < 1e-12);
        assert!((p.nu - 40.0).abs() < 1e-9, "{}", p.nu);
        let q = scale_particle(
            ParticleInit {
                x: [1e-3, 5e-4],
                v: [PAPER_LID_SPEED, 0.0],
                rho: PAPER_RHO0,
                mass: PAPER_RHO0 * PAPER_DX * PAPER_DX,
            },
            paper_natural_units(),
        );
        assert!((q.x[0] - 40.0).abs() < 1e-12 && (q.x[1] - 20.0).abs() < 1e-12);
        assert!((q.v[0] - 1.0).abs() < 1e-12 && (q.rho - 1.0).abs() < 1e-12);
        assert!((q.mass - 1.0).abs() < 1e-12);
    }

    #[test]
    fn cells_cover_the_grid() {
        for per_side in 1..=64u32 {
            let mut w = World::<f32, 4, 1024>::new();
            assert_eq!(
                w.configure(&paper_cavity(per_side, PAPER_COLLISION)),
                Ok(())
            );
            let [nx, ny] = w.grid_dims();
            assert!(
                ((nx * ny) as usize) < paper_cavity_cells(per_side),
                "{per_side}"
            );
        }
    }
}
