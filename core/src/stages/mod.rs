//! The equations of a step (SPEC §2-3), as functions over slices.
//!
//! Each stage is a function of one particle in gather form: particle i's sums run over its
//! neighbours j in the grid's fixed order and produce only i's outputs, from read-only inputs.
//! [`crate::exec::fill`] applies them over all particles, serially or split over threads, with
//! bit-identical results. Pair quantities follow PySPH's names: `x_ij = x_i - x_j`,
//! `v_ij = v_i - v_j`, `∇_i W_ij = (x_ij / r_ij) dW/dr`.

use crate::batch::{lane, Lane, List, Near, Pairs, BATCH};
use crate::grid::{Bins, Grid};
use crate::particle::Kind;
use crate::real::Real;

mod consts;
mod density;
mod forces;
#[cfg(test)]
mod oracles;
mod state;
mod strain;

pub(crate) use consts::{Consts, Visc};
pub(crate) use state::StateScratch;

/// Read-only particle fields at the evaluation time level.
pub(crate) struct Fields<'a, R> {
    pub kind: &'a [Kind],
    pub x: &'a [R],
    pub y: &'a [R],
    pub vx: &'a [R],
    pub vy: &'a [R],
    pub rho: &'a [R],
    pub p: &'a [R],
    pub m: &'a [R],
    pub exx: &'a [R],
    pub exy: &'a [R],
    pub eyy: &'a [R],
    /// The velocity the viscous terms see: `vx, vy` except on a generalised wall (its
    /// extrapolated velocity).
    pub gvx: &'a [R],
    pub gvy: &'a [R],
    /// `ṽ - v` of the transport-velocity formulation (empty when off).
    pub tvx: &'a [R],
    pub tvy: &'a [R],
    /// The renormalised density gradient of δ-SPH (empty when off).
    pub grx: &'a [R],
    pub gry: &'a [R],
    /// `λ` of the free-surface detection (δ⁺ shifting; empty when off).
    pub lam: &'a [R],
}

impl<'a, R> Fields<'a, R> {
    /// The fields every pass reads — kinds, positions, the velocity it sees, densities, masses
    /// — with the others empty (set what a pass needs with struct-update syntax).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn base(
        kind: &'a [Kind],
        x: &'a [R],
        y: &'a [R],
        vx: &'a [R],
        vy: &'a [R],
        rho: &'a [R],
        m: &'a [R],
    ) -> Self {
        Fields {
            kind,
            x,
            y,
            vx,
            vy,
            rho,
            p: &[],
            m,
            exx: &[],
            exy: &[],
            eyy: &[],
            gvx: &[],
            gvy: &[],
            tvx: &[],
            tvy: &[],
            grx: &[],
            gry: &[],
            lam: &[],
        }
    }
}

/// What the wall-state pass gives particle i: its pressure and density for the fluid's sums,
/// the velocity its viscous terms see, and its transport-velocity correction `ṽ - v`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WallState<R> {
    pub p: R,
    pub rho: R,
    pub gvx: R,
    pub gvy: R,
    pub tvx: R,
    pub tvy: R,
    /// The renormalised density gradient (δ-SPH).
    pub grx: R,
    pub gry: R,
    /// `λ_i` of the free-surface detection (δ⁺ shifting).
    pub lam: R,
}

/// What a stage reads: constants, grid, bins and fields.
pub(crate) struct Ctx<'a, R> {
    pub c: &'a Consts<R>,
    pub grid: &'a Grid<R>,
    pub bins: Bins<'a>,
    /// The positions the pair scans read.
    pub near: Near<'a, R>,
    /// The step's pair list, which the batched passes read instead of scanning where it holds
    /// a particle's pairs ([`List::NONE`]: every pass scans).
    pub list: List<'a>,
    pub f: Fields<'a, R>,
}

/// Force-stage outputs of one particle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ForceOut<R> {
    pub ax: R,
    pub ay: R,
    pub du: R,
    pub xsx: R,
    pub xsy: R,
    /// Continuity rate (Eq. 12) when it is computed in the force loop, else 0.
    pub drho: R,
    /// Acceleration of i due to the measured wall particles.
    pub bx: R,
    pub by: R,
}

/// Pair counters of the force stage.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PairStats {
    pub max_neighbours: u32,
    pub coincident: u32,
    /// Neighbour pairs summed over particles.
    pub pairs: u64,
}

impl crate::exec::Stat for PairStats {
    fn merge(self, o: Self) -> Self {
        Self {
            max_neighbours: self.max_neighbours.max(o.max_neighbours),
            coincident: self.coincident + o.coincident,
            pairs: self.pairs + o.pairs,
        }
    }
}


/// Neighbour fields of a batch's pairs, gathered into lanes.
struct Gathered<R> {
    vx: Lane<R>,
    vy: Lane<R>,
    m: Lane<R>,
    rho: Lane<R>,
    p: Lane<R>,
    exx: Lane<R>,
    exy: Lane<R>,
    eyy: Lane<R>,
    /// The velocity the viscous term sees, and `ṽ - v` (transport velocity).
    gvx: Lane<R>,
    gvy: Lane<R>,
    tvx: Lane<R>,
    tvy: Lane<R>,
    /// The renormalised density gradient (δ-SPH).
    grx: Lane<R>,
    gry: Lane<R>,
    /// The pair is summed (a source neighbour; in the force loop, not i itself).
    src: [bool; BATCH],
    /// The neighbour is fluid (the density diffusion's pairs).
    fluid: [bool; BATCH],
}

impl<R: Real> Gathered<R> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            vx: lane(),
            vy: lane(),
            m: lane(),
            rho: lane(),
            p: lane(),
            exx: lane(),
            exy: lane(),
            eyy: lane(),
            gvx: lane(),
            gvy: lane(),
            tvx: lane(),
            tvy: lane(),
            grx: lane(),
            gry: lane(),
            src: [false; BATCH],
            fluid: [false; BATCH],
        }
    }
}

/// Per-pair terms of the force stage, summed in pair order.
struct ForceTerms<R> {
    /// `m_j f_x`, `m_j f_y`.
    ax: Lane<R>,
    ay: Lane<R>,
    /// `m_j v_ij · ∇W` (continuity).
    cont: Lane<R>,
    /// `(ρ_j - ρ_i + ρ0 g·x_ij / c²) (∂W/∂r / r) (m_j/ρ_j)` (density diffusion).
    diff: Lane<R>,
    /// Energy and XSPH terms.
    du: Lane<R>,
    xs: Lane<R>,
    ys: Lane<R>,
    /// Measured pairs: the wall model's kick, and whether the pair's source term counts.
    kick_x: Lane<R>,
    kick_y: Lane<R>,
    measured: [bool; BATCH],
}

impl<R: Real> ForceTerms<R> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            ax: lane(),
            ay: lane(),
            cont: lane(),
            diff: lane(),
            du: lane(),
            xs: lane(),
            ys: lane(),
            kick_x: lane(),
            kick_y: lane(),
            measured: [false; BATCH],
        }
    }
}

/// Buffers of the strain-rate batches, reused from particle to particle.
pub(crate) struct StrainScratch<R> {
    b: Pairs<R>,
    g: Gathered<R>,
    t: [Lane<R>; 4],
}

impl<R: Real> StrainScratch<R> {
    pub(crate) fn new() -> Self {
        Self { b: Pairs::new(), g: Gathered::new(), t: [lane(), lane(), lane(), lane()] }
    }
}

/// Buffers of the force batches, reused from particle to particle.
pub(crate) struct ForceScratch<R> {
    b: Pairs<R>,
    g: Gathered<R>,
    t: ForceTerms<R>,
}

impl<R: Real> ForceScratch<R> {
    pub(crate) fn new() -> Self {
        Self { b: Pairs::new(), g: Gathered::new(), t: ForceTerms::new() }
    }
}

/// The `i` side of a force pair.
#[derive(Clone, Copy)]
struct ForceI<R> {
    /// The scene's terms, which the `compact` build's one lane loop reads at run time.
    #[cfg(feature = "compact")]
    sel: forces::Terms,
    i: usize,
    vx: R,
    vy: R,
    rho: R,
    pr: R,
    txx: R,
    txy: R,
    tyy: R,
    /// `ṽ - v` over ρ (transport velocity; zero when off).
    tx: R,
    ty: R,
    /// The renormalised density gradient (δ-SPH; zero when off).
    grx: R,
    gry: R,
}

/// The sums of the force stage, in pair order.
#[derive(Default, Clone, Copy)]
struct ForceSums<R> {
    ax: R,
    ay: R,
    du: R,
    xsx: R,
    xsy: R,
    drho: R,
    /// Density diffusion sum (fluid pairs).
    diff: R,
    /// Measured-wall share.
    bx: R,
    by: R,
    /// Wall-model kicks.
    wx: R,
    wy: R,
    neighbours: u32,
    coincident: u32,
}

/// `x` where `keep`, else `+0`.
#[inline(always)]
fn keep<R: Real>(keep: bool, x: R) -> R {
    if keep {
        x
    } else {
        R::ZERO
    }
}

/// The smaller eigenvalue of the symmetric matrix `[[xx, xy], [xy, yy]]`.
#[inline]
fn min_eigenvalue<R: Real>(xx: R, xy: R, yy: R) -> R {
    let half = R::from_f64(0.5);
    let (a, d) = (half * (xx + yy), half * (xx - yy));
    a - (d * d + xy * xy).sqrt()
}

/// `(∂W/∂x, ∂W/∂y)` from `dW/dr`, 0 at r = 0.
#[cfg(test)]
#[inline(always)]
fn grad<R: Real>(xij: R, yij: R, r: R, dw: R) -> (R, R) {
    if r > R::ZERO {
        let s = dw / r;
        (s * xij, s * yij)
    } else {
        (R::ZERO, R::ZERO)
    }
}
