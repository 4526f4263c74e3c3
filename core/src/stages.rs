//! The equations of a step (SPEC §2-3), as functions over slices.
//!
//! Each stage is a function of one particle in gather form: particle i's sums run over its
//! neighbours j in the grid's fixed order and produce only i's outputs, from read-only inputs.
//! [`crate::exec::fill`] applies them over all particles, serially or split over threads, with
//! bit-identical results. Pair quantities follow PySPH's names: `x_ij = x_i - x_j`,
//! `v_ij = v_i - v_j`, `∇_i W_ij = (x_ij / r_ij) dW/dr`.

use crate::batch::{grad_select, lane, scan, Lane, Near, Pairs, BATCH};
use crate::grid::{for_each_near, Bins, Grid};
use crate::kernel::{CubicSpline, Kernel, KernelConsts, KernelKind, Quintic, WendlandC2};
use crate::params::{DiffusionForm, Eos, Params, Viscosity, WallSums};
use crate::real::{powi, Real};
use crate::wall::WallConsts;

/// Particle kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Kind {
    /// Integrated fluid particle.
    #[default]
    Fluid = 0,
    /// Fixed wall (dummy) particle.
    Wall = 1,
}

/// Viscosity with its constants in `R`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) enum Visc<R> {
    #[default]
    None,
    Stress {
        mu: R,
    },
    Morris {
        two_mu: R,
    },
    Artificial {
        alpha_c: R,
        beta: R,
        h: R,
    },
}

/// Everything the stages need that is fixed for a scene, converted to `R` once.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Consts<R> {
    pub kernel: KernelConsts<R>,
    pub dt: R,
    pub half_dt: R,
    pub rho0: R,
    pub c2: R,
    pub tait_b: R,
    pub gamma: u32,
    pub tait: bool,
    /// `p = p0 + c² (ρ - ρ0)` ([`Eos::Affine`]).
    pub affine: bool,
    pub p0: R,
    /// The generalised wall ([`WallSums::Generalised`]) and its no-slip flag.
    pub generalised: bool,
    pub no_slip: bool,
    /// Transport velocity: `-p_b dt/2`, the factor of `Σ m_j (1/ρ_i² + 1/ρ_j²) ∇W` that gives
    /// `ṽ - v` (0 = off).
    pub transport: R,
    pub transport_on: bool,
    pub visc: Visc<R>,
    pub stress: bool,
    /// `0.01 h²`, the usual regulariser of `1/r²`.
    pub eta2: R,
    pub body: [R; 2],
    pub xsph: R,
    pub xsph_on: bool,
    pub energy: bool,
    pub sources: bool,
    /// `-2 δ h c`, the factor of the density diffusion sum
    /// `Σ (ρ_j - ρ_i + ρ0 g·x_ij / c²) (∂W/∂r / r) m_j/ρ_j`.
    pub diffusion: R,
    pub diffusion_on: bool,
    /// `ρ0 g / c²`: the hydrostatic density difference `ρ0 g·x_ij / c²` of a pair, which the
    /// diffusion leaves alone (Fourtakas et al.'s correction, linearised).
    pub hydro: [R; 2],
    /// The δ-SPH form of the density diffusion ([`DiffusionForm::DeltaSph`]): its pairs add
    /// `½ (⟨∇ρ⟩_i + ⟨∇ρ⟩_j)·∇W m_j/ρ_j` (and `hydro` is 0).
    pub delta_sph: bool,
    /// δ⁺ shifting ([`crate::params::Shifting`]): `-2 factor dt s` (s the support), to be
    /// multiplied by the step's largest fluid speed; and `1/W(Δx)`.
    pub shift: R,
    pub shift_on: bool,
    pub inv_wdx: R,
    pub wall: WallConsts<R>,
    pub wall_r2: R,
    /// Measured wall particles `lo..hi` (empty when none).
    pub measured: (u32, u32),
    /// The fringe zone ([`crate::params::Fringe`]), `None` when off.
    pub fringe: Option<FringeConsts<R>>,
}

/// The fringe zone's constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FringeConsts<R> {
    pub x0: R,
    /// `1 / (x1 − x0)`.
    pub inv_len: R,
    /// Peak rate σ (1/s).
    pub rate: R,
    /// Uniform: the target speed; Poiseuille: `6 ×` the mean speed.
    pub speed: R,
    /// Poiseuille: the lower wall and `1 / (y1 − y0)`.
    pub poiseuille: Option<(R, R)>,
}

impl<R: Real> FringeConsts<R> {
    fn new(f: &crate::params::Fringe) -> Option<Self> {
        use crate::params::FringeProfile;
        if !f.on() {
            return None;
        }
        let (speed, poiseuille) = match f.profile {
            FringeProfile::Uniform => (f.speed, None),
            FringeProfile::Poiseuille { y } => {
                (6.0 * f.speed, Some((R::from_f64(y[0]), R::from_f64(1.0 / (y[1] - y[0])))))
            }
        };
        Some(FringeConsts {
            x0: R::from_f64(f.x[0]),
            inv_len: R::from_f64(1.0 / (f.x[1] - f.x[0])),
            rate: R::from_f64(f.rate),
            speed: R::from_f64(speed),
            poiseuille,
        })
    }

    fn all_finite(&self) -> bool {
        let (a, b) = self.poiseuille.unwrap_or((R::ZERO, R::ZERO));
        [self.x0, self.inv_len, self.rate, self.speed, a, b].iter().all(|v| v.is_finite())
    }

    /// The velocity after relaxing `(vx, vy)` at `(x, y)` over `kdt`: unchanged outside the zone.
    #[inline(always)]
    pub fn relax(&self, x: R, y: R, vx: R, vy: R, kdt: R) -> (R, R) {
        let xi = (x - self.x0) * self.inv_len;
        if !(xi > R::ZERO && xi < R::ONE) {
            return (vx, vy);
        }
        let four = R::from_f64(4.0);
        let b = four * xi * (R::ONE - xi);
        let s = kdt * self.rate * b * b;
        let u = match self.poiseuille {
            None => self.speed,
            Some((y0, inv_h)) => {
                let eta = ((y - y0) * inv_h).max(R::ZERO).min(R::ONE);
                self.speed * eta * (R::ONE - eta)
            }
        };
        (vx + s * (u - vx), vy - s * vy)
    }
}

impl<R: Real> Consts<R> {
    pub(crate) const EMPTY: Self = Self {
        kernel: KernelConsts {
            inv_h: R::ZERO,
            norm: R::ZERO,
            norm_dr: R::ZERO,
            support: R::ZERO,
            support2: R::ZERO,
        },
        dt: R::ZERO,
        half_dt: R::ZERO,
        rho0: R::ONE,
        c2: R::ZERO,
        tait_b: R::ZERO,
        gamma: 1,
        tait: false,
        affine: false,
        p0: R::ZERO,
        generalised: false,
        no_slip: false,
        transport: R::ZERO,
        transport_on: false,
        visc: Visc::None,
        stress: false,
        eta2: R::ZERO,
        body: [R::ZERO; 2],
        xsph: R::ZERO,
        xsph_on: false,
        energy: false,
        sources: true,
        diffusion: R::ZERO,
        diffusion_on: false,
        hydro: [R::ZERO; 2],
        delta_sph: false,
        shift: R::ZERO,
        shift_on: false,
        inv_wdx: R::ZERO,
        wall: WallConsts::None,
        wall_r2: R::ZERO,
        measured: (0, 0),
        fringe: None,
    };

    pub(crate) fn new(p: &Params) -> Self {
        let kernel = match p.kernel {
            KernelKind::Quintic => KernelConsts::new::<Quintic>(p.h),
            KernelKind::CubicSpline => KernelConsts::new::<CubicSpline>(p.h),
            KernelKind::WendlandC2 => KernelConsts::new::<WendlandC2>(p.h),
        };
        let (tait, gamma) = match p.eos {
            Eos::Linear | Eos::Affine { .. } => (false, 1),
            Eos::Tait { gamma } => (true, gamma),
        };
        let (affine, p0) = match p.eos {
            Eos::Affine { p0 } => (true, p0),
            _ => (false, 0.0),
        };
        let (generalised, no_slip) = match p.wall_sums {
            WallSums::Fixed => (false, false),
            WallSums::Generalised { no_slip } => (true, no_slip),
        };
        let mu = p.mu();
        let visc = match p.viscosity {
            Viscosity::None => Visc::None,
            Viscosity::Stress => Visc::Stress {
                mu: R::from_f64(mu),
            },
            Viscosity::Morris => Visc::Morris {
                two_mu: R::from_f64(2.0 * mu),
            },
            Viscosity::Artificial { alpha, beta } => Visc::Artificial {
                alpha_c: R::from_f64(alpha * p.c),
                beta: R::from_f64(beta),
                h: R::from_f64(p.h),
            },
        };
        let r0 = p.wall.range();
        let delta_sph = p.density_diffusion > 0.0 && p.diffusion_form == DiffusionForm::DeltaSph;
        // W(Δx) of the shifting, in f64
        let wdx = match p.kernel {
            KernelKind::Quintic => KernelConsts::<f64>::new::<Quintic>(p.h).eval::<Quintic>(p.shifting.dx).0,
            KernelKind::CubicSpline => {
                KernelConsts::<f64>::new::<CubicSpline>(p.h).eval::<CubicSpline>(p.shifting.dx).0
            }
            KernelKind::WendlandC2 => {
                KernelConsts::<f64>::new::<WendlandC2>(p.h).eval::<WendlandC2>(p.shifting.dx).0
            }
        };
        Self {
            kernel,
            dt: R::from_f64(p.dt),
            half_dt: R::from_f64(0.5 * p.dt),
            rho0: R::from_f64(p.rho0),
            c2: R::from_f64(p.c * p.c),
            tait_b: R::from_f64(p.rho0 * p.c * p.c / gamma as f64),
            gamma,
            tait,
            affine,
            p0: R::from_f64(p0),
            generalised,
            no_slip,
            transport: R::from_f64(-0.5 * p.transport_pressure * p.dt),
            transport_on: p.transport_pressure > 0.0,
            visc,
            stress: matches!(p.viscosity, Viscosity::Stress),
            eta2: R::from_f64(0.01 * p.h * p.h),
            body: [R::from_f64(p.body_force[0]), R::from_f64(p.body_force[1])],
            xsph: R::from_f64(p.xsph),
            xsph_on: p.xsph > 0.0,
            energy: p.energy,
            sources: p.walls_are_sources,
            diffusion: R::from_f64(-2.0 * p.density_diffusion * p.h * p.c),
            diffusion_on: p.density_diffusion > 0.0,
            hydro: if delta_sph {
                [R::ZERO; 2]
            } else {
                [
                    R::from_f64(p.rho0 * p.body_force[0] / (p.c * p.c)),
                    R::from_f64(p.rho0 * p.body_force[1] / (p.c * p.c)),
                ]
            },
            delta_sph,
            shift: R::from_f64(-2.0 * p.shifting.factor * p.dt * p.support()),
            shift_on: p.shifting.factor > 0.0,
            inv_wdx: R::from_f64(if wdx > 0.0 { 1.0 / wdx } else { 0.0 }),
            wall: WallConsts::new(&p.wall, p.dt),
            wall_r2: R::from_f64(r0 * r0),
            measured: p.measured_walls.unwrap_or((0, 0)),
            fringe: FringeConsts::new(&p.fringe),
        }
    }

    /// Every constant is finite in `R` (a scene in unsuitable units can overflow f32 or I32F32).
    pub(crate) fn all_finite(&self) -> bool {
        let k = &self.kernel;
        let mut v = [
            k.inv_h, k.norm, k.norm_dr, k.support, k.support2, self.dt, self.half_dt, self.rho0,
            self.c2, self.tait_b, self.eta2, self.body[0], self.body[1], self.xsph, self.wall_r2,
            self.diffusion, self.hydro[0], self.hydro[1], self.p0, self.transport, self.shift,
            self.inv_wdx,
        ]
        .iter()
        .all(|x| x.is_finite());
        v &= self.fringe.as_ref().is_none_or(FringeConsts::all_finite);
        v &= match self.visc {
            Visc::None => true,
            Visc::Stress { mu } => mu.is_finite(),
            Visc::Morris { two_mu } => two_mu.is_finite(),
            Visc::Artificial { alpha_c, beta, h } => alpha_c.is_finite() && beta.is_finite() && h.is_finite(),
        };
        v && self.wall.all_finite()
    }

    /// The equation of state: Eq. 17 `p = c² ρ`, Eq. 16 (Tait) with an integer power, or
    /// `p = p0 + c² (ρ - ρ0)`.
    #[inline(always)]
    pub(crate) fn pressure(&self, rho: R) -> R {
        if self.tait {
            self.tait_b * (powi(rho / self.rho0, self.gamma) - R::ONE)
        } else if self.affine {
            self.p0 + self.c2 * (rho - self.rho0)
        } else {
            self.c2 * rho
        }
    }

    /// The inverse of [`Consts::pressure`]: the density of pressure `p`. Tait is inverted by
    /// eight Newton steps on `x^γ = 1 + p/B` from `x = 1` (`x = ρ/ρ0`; the function is convex,
    /// so after the first step the iterates fall monotonically onto the root), with
    /// `1 + p/B` floored at `2^-γ` (`ρ >= ρ0/2`): a wall under tension is not given a density
    /// the EOS has no pressure for.
    pub(crate) fn density(&self, p: R) -> R {
        if self.tait {
            let g = self.gamma;
            let floor = R::ONE / powi(R::from_f64(2.0), g);
            let a = (R::ONE + p / self.tait_b).max(floor);
            let gr = R::from_f64(g as f64);
            let mut x = R::ONE;
            for _ in 0..8 {
                let xg1 = powi(x, g - 1);
                x = x - (xg1 * x - a) / (gr * xg1);
            }
            self.rho0 * x
        } else if self.affine {
            self.rho0 + (p - self.p0) / self.c2
        } else {
            p / self.c2
        }
    }
}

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

impl<R: Real> Ctx<'_, R> {
    /// Calls `g(j, x_ij, y_ij, r, W, dW/dr)` for every source neighbour j of i inside the
    /// support (i itself included, at r = 0). Walls are sources unless the scene says otherwise.
    #[inline(always)]
    fn for_each_pair<K: Kernel, F: FnMut(usize, R, R, R, R, R)>(&self, i: usize, mut g: F) {
        let c = self.c;
        let f = &self.f;
        let sources = c.sources;
        for_each_near(
            self.grid,
            &self.bins,
            f.x,
            f.y,
            f.x[i],
            f.y[i],
            |j, xij, yij, r2| {
                let j = j as usize;
                if r2 >= c.kernel.support2 || (!sources && f.kind[j] == Kind::Wall) {
                    return;
                }
                let r = r2.sqrt();
                let (w, dw) = c.kernel.eval::<K>(r);
                g(j, xij, yij, r, w, dw);
            },
        );
    }

    /// Continuity (Eq. 12): `dρ_i/dt = Σ m_j v_ij · ∇_i W_ij` for fluid; 0 for walls. The step
    /// sums it inside the strain-rate or force loop; this separate pass is their test oracle.
    #[cfg(test)]
    pub(crate) fn continuity<K: Kernel>(&self, i: usize) -> R {
        let f = &self.f;
        let mut sum = R::ZERO;
        if f.kind[i] == Kind::Fluid {
            let (vxi, vyi) = (f.vx[i], f.vy[i]);
            self.for_each_pair::<K, _>(i, |j, xij, yij, r, _w, dw| {
                let (gx, gy) = grad(xij, yij, r, dw);
                sum += f.m[j] * ((vxi - f.vx[j]) * gx + (vyi - f.vy[j]) * gy);
            });
        }
        sum
    }

    /// Summation density `Σ m_j W_ij` (self included), optionally divided by the Shepard sum
    /// `Σ (m_j/ρ_j) W_ij` of the current densities. Walls keep their density.
    #[inline]
    pub(crate) fn summation<K: Kernel>(&self, i: usize, normalise: bool) -> R {
        let f = &self.f;
        if f.kind[i] != Kind::Fluid {
            return f.rho[i];
        }
        let mut sum = R::ZERO;
        let mut shepard = R::ZERO;
        self.for_each_pair::<K, _>(i, |j, _x, _y, _r, w, _dw| {
            sum += f.m[j] * w;
            if normalise {
                shepard += f.m[j] / f.rho[j] * w;
            }
        });
        if normalise && shepard > R::ZERO {
            sum / shepard
        } else {
            sum
        }
    }

    /// The wall state (after the EOS, before the strain rate and the forces).
    ///
    /// - A wall particle under the generalised wall ([`WallSums::Generalised`], Adami, Hu &
    ///   Adams 2012, Eqs. 22-23 and 27): over its fluid neighbours f, with `x_wf = x_w - x_f`,
    ///   `p_w = (Σ p_f W + g·Σ ρ_f x_wf W) / Σ W`, `ρ_w` = the inverse EOS of `p_w`, and the
    ///   viscous velocity `2 v_w - Σ v_f W / Σ W` (no-slip) or `Σ v_f W / Σ W` (free-slip). A
    ///   wall particle with no fluid neighbour keeps `ρ0`, `EOS(ρ0)` and its own velocity (no
    ///   fluid particle sees it).
    /// - A fluid particle, from the same pass over its neighbours:
    ///   - with the transport velocity (Adami, Hu & Adams 2013, Eq. 13):
    ///     `ṽ - v = -p_b (dt/2) Σ_j m_j (1/ρ_i² + 1/ρ_j²) ∇_i W_ij` over every source neighbour
    ///     (the half-step kick of the background pressure, as in the paper's integrator);
    ///   - with δ-SPH diffusion ([`DiffusionForm::DeltaSph`]), the renormalised density
    ///     gradient `L_i Σ_f (ρ_f - ρ_i) ∇_i W_if V_f` over fluid neighbours;
    ///   - with shifting ([`crate::params::Shifting`]), `λ_i`, the smaller eigenvalue of
    ///     `Σ_j x_ji ⊗ ∇_i W_ij V_j` over every source neighbour (Marrone et al. 2010), which
    ///     [`Ctx::shift`] reads.
    ///
    /// Everything else keeps its values. Sums run in the grid's pair order.
    pub(crate) fn wall_state<K: Kernel>(&self, i: usize) -> WallState<R> {
        let f = &self.f;
        let c = self.c;
        let mut out = WallState {
            p: f.p[i],
            rho: f.rho[i],
            gvx: f.vx[i],
            gvy: f.vy[i],
            ..WallState::default()
        };
        if f.kind[i] == Kind::Wall && c.generalised {
            let (mut sw, mut sp, mut srx, mut sry, mut svx, mut svy) =
                (R::ZERO, R::ZERO, R::ZERO, R::ZERO, R::ZERO, R::ZERO);
            self.for_each_pair::<K, _>(i, |j, xij, yij, _r, w, _dw| {
                if f.kind[j] != Kind::Fluid {
                    return;
                }
                sw += w;
                sp += f.p[j] * w;
                let rw = f.rho[j] * w;
                srx += rw * xij;
                sry += rw * yij;
                svx += f.vx[j] * w;
                svy += f.vy[j] * w;
            });
            if sw > R::ZERO {
                let p = (sp + (c.body[0] * srx + c.body[1] * sry)) / sw;
                let (ux, uy) = (svx / sw, svy / sw);
                out.p = p;
                out.rho = c.density(p);
                if c.no_slip {
                    let two = R::from_f64(2.0);
                    out.gvx = two * f.vx[i] - ux;
                    out.gvy = two * f.vy[i] - uy;
                } else {
                    out.gvx = ux;
                    out.gvy = uy;
                }
            } else {
                out.rho = c.rho0;
                out.p = c.pressure(c.rho0);
            }
        } else if f.kind[i] == Kind::Fluid && (c.transport_on || c.delta_sph || c.shift_on) {
            let (transport, delta, shifting) = (c.transport_on, c.delta_sph, c.shift_on);
            let rhoi = f.rho[i];
            let inv_i = R::ONE / (rhoi * rhoi);
            let z = R::ZERO;
            // transport: Σ m_j (1/ρ_i² + 1/ρ_j²) ∇W
            let (mut sx, mut sy) = (z, z);
            // δ-SPH: Σ x_ji ⊗ ∇W V_j (symmetric: xx, xy, yy) and Σ (ρ_j - ρ_i) ∇W V_j, fluid j
            let (mut fxx, mut fxy, mut fyy, mut bx, mut by) = (z, z, z, z, z);
            // shifting: the same matrix over every source (for λ)
            let (mut mxx, mut mxy, mut myy) = (z, z, z);
            self.for_each_pair::<K, _>(i, |j, xij, yij, r, _w, dw| {
                if r <= R::ZERO {
                    return;
                }
                if transport {
                    let rhoj = f.rho[j];
                    let s = f.m[j] * (inv_i + R::ONE / (rhoj * rhoj)) * (dw / r);
                    sx += s * xij;
                    sy += s * yij;
                }
                if delta || shifting {
                    let vol = f.m[j] / f.rho[j];
                    let sv = (dw / r) * vol;
                    // x_ji ⊗ ∇_i W V_j = -x_ij x_ij^T (dW/dr / r) V_j
                    let (axx, axy, ayy) = (sv * xij * xij, sv * xij * yij, sv * yij * yij);
                    let (gx, gy) = (sv * xij, sv * yij);
                    if delta && f.kind[j] == Kind::Fluid {
                        fxx -= axx;
                        fxy -= axy;
                        fyy -= ayy;
                        let d = f.rho[j] - rhoi;
                        bx += d * gx;
                        by += d * gy;
                    }
                    if shifting {
                        mxx -= axx;
                        mxy -= axy;
                        myy -= ayy;
                    }
                }
            });
            if transport {
                out.tvx = c.transport * sx;
                out.tvy = c.transport * sy;
            }
            if delta {
                // the gradient where the matrix is well conditioned (det > 1e-3 (tr/2)²), else 0
                let det = fxx * fyy - fxy * fxy;
                let tr = fxx + fyy;
                if tr > z && det > R::from_f64(0.25e-3) * (tr * tr) {
                    out.grx = (fyy * bx - fxy * by) / det;
                    out.gry = (fxx * by - fxy * bx) / det;
                }
            }
            if shifting {
                out.lam = min_eigenvalue(mxx, mxy, myy);
            }
        }
        out
    }

    /// The δ⁺ shift `δr_i` of fluid particle i ([`crate::params::Shifting`]; 0 for walls), after
    /// the wall-state pass has given every particle its `λ` (`f.lam`); `shift` is
    /// `-2 factor dt s U` (U the step's largest fluid speed).
    ///
    /// `δr_i = shift Σ_j [1 + R (W_ij / W(Δx))^4] ∇_i W_ij V_j` over every source neighbour
    /// (R = 0.2), then: 0 where `λ_i < 0.4`; near the free surface, where `λ_i < 0.75` or a
    /// fluid neighbour inside the support has `λ_j < 0.75`, only the tangential part
    /// `(I - n⊗n) δr_i`, with the normal `n ∝ -L_i Σ_j ∇_i W_ij V_j` (0 where that vanishes);
    /// elsewhere `δr_i` itself.
    pub(crate) fn shift<K: Kernel>(&self, i: usize, shift: R) -> (R, R) {
        let f = &self.f;
        let c = self.c;
        let z = R::ZERO;
        if f.kind[i] != Kind::Fluid {
            return (z, z);
        }
        let lam = f.lam[i];
        let (surface, interior) = (R::from_f64(0.4), R::from_f64(0.75));
        if lam < surface {
            return (z, z);
        }
        let r_coeff = R::from_f64(0.2);
        let mut near = lam < interior;
        let (mut mxx, mut mxy, mut myy, mut kx, mut ky, mut hx, mut hy) = (z, z, z, z, z, z, z);
        self.for_each_pair::<K, _>(i, |j, xij, yij, r, w, dw| {
            if r <= R::ZERO {
                return;
            }
            near |= f.kind[j] == Kind::Fluid && f.lam[j] < interior;
            let vol = f.m[j] / f.rho[j];
            let sv = (dw / r) * vol;
            let (gx, gy) = (sv * xij, sv * yij);
            mxx -= sv * xij * xij;
            mxy -= sv * xij * yij;
            myy -= sv * yij * yij;
            kx += gx;
            ky += gy;
            let q = w * c.inv_wdx;
            let q2 = q * q;
            let fac = R::ONE + r_coeff * (q2 * q2);
            hx += fac * gx;
            hy += fac * gy;
        });
        let (mut dx, mut dy) = (shift * hx, shift * hy);
        if near {
            // the outward normal ∝ -L Σ ∇W V, L = M^-1 (M is positive definite here: λ >= 0.4
            // bounds its smaller eigenvalue; its determinant's sign is taken out)
            let (nx, ny) = (mxy * ky - myy * kx, mxy * kx - mxx * ky);
            // scaled to a largest component of 1 before squaring (|Σ ∇W V| is of order 1/h,
            // whose square can overflow a fixed-point scalar)
            let big = nx.abs().max(ny.abs());
            if big > z {
                let (nx, ny) = (nx / big, ny / big);
                let nn = (nx * nx + ny * ny).sqrt();
                let (nx, ny) = (nx / nn, ny / nn);
                let dn = dx * nx + dy * ny;
                dx -= dn * nx;
                dy -= dn * ny;
            } else {
                (dx, dy) = (z, z);
            }
        }
        (dx, dy)
    }

    /// Strain rate (Eq. 11, Liu & Liu's `int_force`), for every particle:
    /// `ε^ab = Σ (m_j/ρ_j) [v_ji^a ∂_b W + v_ji^b ∂_a W] - (2/3) δ_ab Σ (m_j/ρ_j) v_ji·∇W`,
    /// and with `with_continuity` the continuity rate from the same pairs (one pass instead of
    /// two; each sum is accumulated in the same order either way).
    #[cfg(test)]
    pub(crate) fn strain_rate_scalar<K: Kernel>(&self, i: usize, with_continuity: bool) -> ((R, R, R), R) {
        let f = &self.f;
        let c = self.c;
        let two = R::from_f64(2.0);
        let two_thirds = R::from_f64(2.0 / 3.0);
        let (vxi, vyi) = (f.vx[i], f.vy[i]);
        let fluid = f.kind[i] == Kind::Fluid;
        let (mut sxx, mut sxy, mut syy) = (R::ZERO, R::ZERO, R::ZERO);
        let mut drho = R::ZERO;
        if fluid || c.sources {
            let cont = with_continuity && fluid;
            self.for_each_pair::<K, _>(i, |j, xij, yij, r, _w, dw| {
                let (gx, gy) = grad(xij, yij, r, dw);
                let (dvx, dvy) = (f.vx[j] - vxi, f.vy[j] - vyi);
                let div = dvx * gx + dvy * gy;
                if cont {
                    // v_ij · ∇W = -(v_ji · ∇W), so the term is -m_j div: subtracting it gives the
                    // bits of adding m_j (v_ij · ∇W) (negation is exact; the two can differ only
                    // in the sign of a zero term, and a sum that starts at +0 never becomes -0)
                    drho -= f.m[j] * div;
                }
                let vol = f.m[j] / f.rho[j];
                sxx += vol * (two * dvx * gx - two_thirds * div);
                sxy += vol * (dvx * gy + dvy * gx);
                syy += vol * (two * dvy * gy - two_thirds * div);
            });
        }
        ((sxx, sxy, syy), drho)
    }

    /// Momentum (Eq. 13 with the viscous term, body force and wall model), the optional energy
    /// equation (Eq. 14) and the XSPH correction, for fluid particles; walls get zeros.
    ///
    /// With `with_continuity` it also sums the continuity rate (Eq. 12) over the same pairs, in
    /// the same order as [`Ctx::continuity`] (which also meets i itself, whose term is +0 and
    /// leaves the sum unchanged): one pass over the pairs instead of two, same bits. This is
    /// possible where the continuity rate does not feed the forces (the pressures come from the
    /// predicted density, not from this step's rate).
    #[cfg(test)]
    pub(crate) fn forces_scalar<K: Kernel>(&self, i: usize, with_continuity: bool) -> (ForceOut<R>, PairStats) {
        let c = self.c;
        let f = &self.f;
        let mut stats = PairStats::default();
        if f.kind[i] != Kind::Fluid {
            return (ForceOut::default(), stats);
        }
        let half = R::from_f64(0.5);
        let wall_on = c.wall.in_force_loop();
        let sources = c.sources;
        let (vxi, vyi) = (f.vx[i], f.vy[i]);
        let rhoi = f.rho[i];
        let pri = f.p[i] / (rhoi * rhoi);
        let (txxi, txyi, tyyi) = match c.visc {
            Visc::Stress { mu } => {
                let s = mu / (rhoi * rhoi);
                (s * f.exx[i], s * f.exy[i], s * f.eyy[i])
            }
            _ => (R::ZERO, R::ZERO, R::ZERO),
        };
        let (mut ax, mut ay, mut du) = (R::ZERO, R::ZERO, R::ZERO);
        let (mut wx, mut wy) = (R::ZERO, R::ZERO);
        let (mut xsx, mut xsy) = (R::ZERO, R::ZERO);
        let (mut bx, mut by) = (R::ZERO, R::ZERO);
        let mut drho = R::ZERO;
        let mut diff = R::ZERO;
        let diffusion = with_continuity && c.diffusion_on;
        let (mlo, mhi) = c.measured;
        let mut neighbours = 0u32;
        for_each_near(
            self.grid,
            &self.bins,
            f.x,
            f.y,
            f.x[i],
            f.y[i],
            |j, xij, yij, r2| {
                let j = j as usize;
                if r2 >= c.kernel.support2 || j == i {
                    return;
                }
                let wall = f.kind[j] == Kind::Wall;
                let measured = wall && (j as u32) >= mlo && (j as u32) < mhi;
                let (vxij, vyij) = (vxi - f.vx[j], vyi - f.vy[j]);
                let (gvxij, gvyij) = (vxi - f.gvx[j], vyi - f.gvy[j]);
                // wall model: every wall particle inside its range, whether or not walls are sources
                if wall && wall_on && r2 < c.wall_r2 {
                    let kick = c.wall.acceleration(xij, yij, r2, vxij, vyij);
                    wx += kick.ax;
                    wy += kick.ay;
                    if measured {
                        bx += kick.ax;
                        by += kick.ay;
                    }
                    if kick.coincident {
                        stats.coincident += 1;
                    }
                }
                if wall && !sources {
                    return;
                }
                neighbours += 1;
                let r = r2.sqrt();
                let (w, dw) = c.kernel.eval::<K>(r);
                let (gx, gy) = grad(xij, yij, r, dw);
                let mj = f.m[j];
                let rhoj = f.rho[j];
                let prj = f.p[j] / (rhoj * rhoj);
                // pressure
                let pp = pri + prj;
                let mut fx = -pp * gx;
                let mut fy = -pp * gy;
                match c.visc {
                    Visc::None => {}
                    Visc::Stress { mu } => {
                        let s = mu / (rhoj * rhoj);
                        let (txx, txy, tyy) = (
                            txxi + s * f.exx[j],
                            txyi + s * f.exy[j],
                            tyyi + s * f.eyy[j],
                        );
                        fx += txx * gx + txy * gy;
                        fy += txy * gx + tyy * gy;
                    }
                    Visc::Morris { two_mu } => {
                        let s = two_mu * (xij * gx + yij * gy) / (rhoi * rhoj * (r2 + c.eta2));
                        fx += s * gvxij;
                        fy += s * gvyij;
                    }
                    Visc::Artificial { alpha_c, beta, h } => {
                        let vr = gvxij * xij + gvyij * yij;
                        if vr < R::ZERO {
                            let mu_ij = h * vr / (r2 + c.eta2);
                            let pi =
                                (-alpha_c * mu_ij + beta * mu_ij * mu_ij) / (half * (rhoi + rhoj));
                            fx -= pi * gx;
                            fy -= pi * gy;
                        }
                    }
                }
                if c.transport_on {
                    let (ti, tj) = (R::ONE / rhoi, R::ONE / rhoj);
                    let (txi, tyi, txj, tyj) = (f.tvx[i] * ti, f.tvy[i] * ti, f.tvx[j] * tj, f.tvy[j] * tj);
                    let (axx, axy) = (vxi * txi + f.vx[j] * txj, vxi * tyi + f.vx[j] * tyj);
                    let (ayx, ayy) = (vyi * txi + f.vy[j] * txj, vyi * tyi + f.vy[j] * tyj);
                    fx += axx * gx + axy * gy;
                    fy += ayx * gx + ayy * gy;
                }
                ax += mj * fx;
                ay += mj * fy;
                if with_continuity {
                    drho += mj * (vxij * gx + vyij * gy);
                }
                if diffusion && f.kind[j] == Kind::Fluid && r > R::ZERO {
                    let d = (rhoj - rhoi) + (c.hydro[0] * xij + c.hydro[1] * yij);
                    if c.delta_sph {
                        let (grx, gry) = (f.grx[i] + f.grx[j], f.gry[i] + f.gry[j]);
                        diff += (d * (dw / r) + half * (grx * gx + gry * gy)) * (mj / rhoj);
                    } else {
                        diff += d * (dw / r) * (mj / rhoj);
                    }
                }
                if measured {
                    bx += mj * fx;
                    by += mj * fy;
                }
                if c.energy {
                    du += half * mj * pp * (vxij * gx + vyij * gy);
                }
                if c.xsph_on {
                    let s = mj * w / (half * (rhoi + rhoj));
                    xsx -= s * vxij;
                    xsy -= s * vyij;
                }
            },
        );
        if c.energy {
            if let Visc::Stress { mu } = c.visc {
                let (exx, exy, eyy) = (f.exx[i], f.exy[i], f.eyy[i]);
                let ee = exx * exx + R::from_f64(2.0) * exy * exy + eyy * eyy;
                du += half * mu / rhoi * ee;
            }
        }
        stats.max_neighbours = neighbours;
        stats.pairs = neighbours as u64;
        let out = ForceOut {
            ax: ax + wx + c.body[0],
            ay: ay + wy + c.body[1],
            du,
            xsx: c.xsph * xsx,
            xsy: c.xsph * xsy,
            drho: if c.diffusion_on { drho + c.diffusion * diff } else { drho },
            bx,
            by,
        };
        (out, stats)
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
#[derive(Default)]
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

impl<R: Real> Ctx<'_, R> {
    /// Strain rate (Eq. 11, Liu & Liu's `int_force`), for every particle:
    /// `ε^ab = Σ (m_j/ρ_j) [v_ji^a ∂_b W + v_ji^b ∂_a W] - (2/3) δ_ab Σ (m_j/ρ_j) v_ji·∇W`,
    /// and with `with_continuity` the continuity rate from the same pairs (one pass instead of
    /// two; each sum is accumulated in the same order either way). Evaluated in pair batches
    /// ([`crate::batch`]), with the bits of the one-pair-at-a-time loop.
    #[inline]
    pub(crate) fn strain_rate<K: Kernel>(
        &self,
        w: &mut StrainScratch<R>,
        i: usize,
        with_continuity: bool,
    ) -> ((R, R, R), R) {
        let f = &self.f;
        let c = self.c;
        let fluid = f.kind[i] == Kind::Fluid;
        let mut sums = [R::ZERO; 4];
        if !(fluid || c.sources) {
            return ((R::ZERO, R::ZERO, R::ZERO), R::ZERO);
        }
        let cont = with_continuity && fluid;
        let (vxi, vyi) = (f.vx[i], f.vy[i]);
        let StrainScratch { b, g, t } = w;
        b.n = 0;
        scan(self.grid, &self.bins, self.near, f.x[i], f.y[i], c.kernel.support2, b, |b| {
            self.strain_batch::<K>(b, g, t, vxi, vyi, cont, &mut sums);
        });
        ((sums[0], sums[1], sums[2]), sums[3])
    }

    /// Evaluates and sums one strain-rate batch, then empties it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn strain_batch<K: Kernel>(
        &self,
        b: &mut Pairs<R>,
        g: &mut Gathered<R>,
        t: &mut [Lane<R>; 4],
        vxi: R,
        vyi: R,
        cont: bool,
        sums: &mut [R; 4],
    ) {
        let f = &self.f;
        let c = self.c;
        let n = b.len();
        if n == 0 {
            return;
        }
        // every field has one length, so one bounds check per pair covers them all
        let len = f.kind.len();
        let (kind, vx, vy, m, rho) =
            (&f.kind[..len], &f.vx[..len], &f.vy[..len], &f.m[..len], &f.rho[..len]);
        let sorted = self.bins.sorted;
        let sources = c.sources;
        for k in 0..n {
            let j = sorted.get(b.k[k] as usize).map_or(len, |&j| j as usize);
            g.src[k] = false;
            if j < len {
                g.src[k] = sources || kind[j] != Kind::Wall;
                g.vx[k] = vx[j];
                g.vy[k] = vy[j];
                g.m[k] = m[j];
                g.rho[k] = rho[j];
            }
        }
        let two = R::from_f64(2.0);
        let two_thirds = R::from_f64(2.0 / 3.0);
        let [tm, txx, txy, tyy] = t;
        for k in 0..b.lanes() {
            let r = b.r2[k].sqrt();
            let (_w, dw) = c.kernel.eval::<K>(r);
            let (gx, gy) = grad_select(b.xij[k], b.yij[k], r, dw);
            let (dvx, dvy) = (g.vx[k] - vxi, g.vy[k] - vyi);
            let div = dvx * gx + dvy * gy;
            tm[k] = g.m[k] * div;
            let vol = g.m[k] / g.rho[k];
            txx[k] = vol * (two * dvx * gx - two_thirds * div);
            txy[k] = vol * (dvx * gy + dvy * gx);
            tyy[k] = vol * (two * dvy * gy - two_thirds * div);
        }
        let [sxx, sxy, syy, drho] = sums;
        for k in 0..n {
            if !g.src[k] {
                continue;
            }
            // v_ij · ∇W = -(v_ji · ∇W), so the term is -m_j div: subtracting it gives the bits
            // of adding m_j (v_ij · ∇W) (negation is exact; the two can differ only in the sign
            // of a zero term, and a sum that starts at +0 never becomes -0)
            if cont {
                *drho -= tm[k];
            }
            *sxx += txx[k];
            *sxy += txy[k];
            *syy += tyy[k];
        }
        b.n = 0;
    }

    /// Momentum (Eq. 13 with the viscous term, body force and wall model), the optional energy
    /// equation (Eq. 14) and the XSPH correction, for fluid particles; walls get zeros.
    ///
    /// With `with_continuity` it also sums the continuity rate (Eq. 12) over the same pairs, in
    /// the same order as [`Ctx::continuity`] (which also meets i itself, whose term is +0 and
    /// leaves the sum unchanged): one pass over the pairs instead of two, same bits. This is
    /// possible where the continuity rate does not feed the forces (the pressures come from the
    /// predicted density, not from this step's rate).
    ///
    /// Evaluated in pair batches ([`crate::batch`]), with the bits of the one-pair-at-a-time
    /// loop: the wall model's kicks are summed as a batch's pairs are read, in pair order, and
    /// the pair terms over the batch's lanes.
    #[inline]
    pub(crate) fn forces<K: Kernel>(
        &self,
        w: &mut ForceScratch<R>,
        i: usize,
        with_continuity: bool,
    ) -> (ForceOut<R>, PairStats) {
        let c = self.c;
        let f = &self.f;
        if f.kind[i] != Kind::Fluid {
            return (ForceOut::default(), PairStats::default());
        }
        let half = R::from_f64(0.5);
        let rhoi = f.rho[i];
        let (txx, txy, tyy) = match c.visc {
            Visc::Stress { mu } => {
                let s = mu / (rhoi * rhoi);
                (s * f.exx[i], s * f.exy[i], s * f.eyy[i])
            }
            _ => (R::ZERO, R::ZERO, R::ZERO),
        };
        let fi = ForceI {
            i,
            vx: f.vx[i],
            vy: f.vy[i],
            rho: rhoi,
            pr: f.p[i] / (rhoi * rhoi),
            txx,
            txy,
            tyy,
            tx: if c.transport_on { f.tvx[i] * (R::ONE / rhoi) } else { R::ZERO },
            ty: if c.transport_on { f.tvy[i] * (R::ONE / rhoi) } else { R::ZERO },
            grx: if c.delta_sph { f.grx[i] } else { R::ZERO },
            gry: if c.delta_sph { f.gry[i] } else { R::ZERO },
        };
        let mut sums = ForceSums::default();
        let ForceScratch { b, g, t } = w;
        b.n = 0;
        scan(self.grid, &self.bins, self.near, f.x[i], f.y[i], c.kernel.support2, b, |b| {
            self.force_batch::<K>(b, g, t, &fi, with_continuity, &mut sums);
        });
        let mut du = sums.du;
        if c.energy {
            if let Visc::Stress { mu } = c.visc {
                let (exx, exy, eyy) = (f.exx[i], f.exy[i], f.eyy[i]);
                let ee = exx * exx + R::from_f64(2.0) * exy * exy + eyy * eyy;
                du += half * mu / rhoi * ee;
            }
        }
        let stats = PairStats {
            max_neighbours: sums.neighbours,
            coincident: sums.coincident,
            pairs: sums.neighbours as u64,
        };
        let out = ForceOut {
            ax: sums.ax + sums.wx + c.body[0],
            ay: sums.ay + sums.wy + c.body[1],
            du,
            xsx: c.xsph * sums.xsx,
            xsy: c.xsph * sums.xsy,
            drho: if c.diffusion_on { sums.drho + c.diffusion * sums.diff } else { sums.drho },
            bx: sums.bx,
            by: sums.by,
        };
        (out, stats)
    }

    /// Evaluates and sums one force batch, then empties it.
    #[inline(always)]
    fn force_batch<K: Kernel>(
        &self,
        b: &mut Pairs<R>,
        g: &mut Gathered<R>,
        t: &mut ForceTerms<R>,
        fi: &ForceI<R>,
        with_continuity: bool,
        sums: &mut ForceSums<R>,
    ) {
        let c = self.c;
        let f = &self.f;
        let n = b.len();
        if n == 0 {
            return;
        }
        // every field has one length, so one bounds check per pair covers them all
        let len = f.kind.len();
        let (kind, vx, vy, m, rho, p) =
            (&f.kind[..len], &f.vx[..len], &f.vy[..len], &f.m[..len], &f.rho[..len], &f.p[..len]);
        // the strain rates are read only with the stress viscosity (the fields are empty without)
        let stress = c.stress;
        let (exx, exy, eyy) = if stress {
            (&f.exx[..len], &f.exy[..len], &f.eyy[..len])
        } else {
            (&[][..], &[][..], &[][..])
        };
        let sorted = self.bins.sorted;
        let wall_on = c.wall.in_force_loop();
        let sources = c.sources;
        let (mlo, mhi) = c.measured;
        let measuring = mhi > mlo;
        let (gvx, gvy) = (&f.gvx[..len], &f.gvy[..len]);
        let transport = c.transport_on;
        let (tvx, tvy) = if transport { (&f.tvx[..len], &f.tvy[..len]) } else { (&[][..], &[][..]) };
        let delta = c.delta_sph && with_continuity;
        let (grx, gry) = if delta { (&f.grx[..len], &f.gry[..len]) } else { (&[][..], &[][..]) };
        for k in 0..n {
            let j = sorted.get(b.k[k] as usize).map_or(len, |&j| j as usize);
            g.src[k] = false;
            if j >= len || j == fi.i {
                if measuring {
                    t.kick_x[k] = R::ZERO;
                    t.kick_y[k] = R::ZERO;
                    t.measured[k] = false;
                }
                continue;
            }
            let wall = kind[j] == Kind::Wall;
            let src = !wall || sources;
            g.src[k] = src;
            g.fluid[k] = kind[j] == Kind::Fluid;
            sums.neighbours += u32::from(src);
            g.vx[k] = vx[j];
            g.vy[k] = vy[j];
            g.m[k] = m[j];
            g.rho[k] = rho[j];
            g.p[k] = p[j];
            g.gvx[k] = gvx[j];
            g.gvy[k] = gvy[j];
            if transport {
                g.tvx[k] = tvx[j];
                g.tvy[k] = tvy[j];
            }
            if delta {
                g.grx[k] = grx[j];
                g.gry[k] = gry[j];
            }
            if stress {
                g.exx[k] = exx[j];
                g.exy[k] = exy[j];
                g.eyy[k] = eyy[j];
            }
            let measured = wall && (j as u32) >= mlo && (j as u32) < mhi;
            let mut kick = (R::ZERO, R::ZERO);
            // wall model: every wall particle inside its range, whether or not walls are sources
            if wall && wall_on && b.r2[k] < c.wall_r2 {
                let w = c.wall.acceleration(b.xij[k], b.yij[k], b.r2[k], fi.vx - vx[j], fi.vy - vy[j]);
                sums.wx += w.ax;
                sums.wy += w.ay;
                sums.coincident += u32::from(w.coincident);
                if measured {
                    kick = (w.ax, w.ay);
                }
            }
            if measuring {
                t.kick_x[k] = kick.0;
                t.kick_y[k] = kick.1;
                t.measured[k] = measured && src;
            }
        }
        let diffusion = with_continuity && c.diffusion_on;
        match (c.energy || c.xsph_on, diffusion) {
            (true, true) => self.force_visc::<K, true, true>(b, g, t, fi),
            (true, false) => self.force_visc::<K, true, false>(b, g, t, fi),
            (false, true) => self.force_visc::<K, false, true>(b, g, t, fi),
            (false, false) => self.force_visc::<K, false, false>(b, g, t, fi),
        }
        let (energy, xsph) = (c.energy, c.xsph_on);
        for k in 0..n {
            if measuring {
                // the measured share meets a pair's kick before its source term
                sums.bx += t.kick_x[k];
                sums.by += t.kick_y[k];
            }
            if !g.src[k] {
                continue;
            }
            sums.ax += t.ax[k];
            sums.ay += t.ay[k];
            if with_continuity {
                sums.drho += t.cont[k];
            }
            if diffusion && g.fluid[k] {
                sums.diff += t.diff[k];
            }
            if measuring && t.measured[k] {
                sums.bx += t.ax[k];
                sums.by += t.ay[k];
            }
            if energy {
                sums.du += t.du[k];
            }
            if xsph {
                sums.xsx -= t.xs[k];
                sums.xsy -= t.ys[k];
            }
        }
        b.n = 0;
    }

    /// The pair terms of a force batch, for the scene's viscosity; `AUX`: with the energy and
    /// XSPH terms; `DIFF`: with the density diffusion term.
    #[inline(always)]
    fn force_visc<K: Kernel, const AUX: bool, const DIFF: bool>(
        &self,
        b: &Pairs<R>,
        g: &Gathered<R>,
        t: &mut ForceTerms<R>,
        fi: &ForceI<R>,
    ) {
        let c = self.c;
        let half = R::from_f64(0.5);
        match c.visc {
            Visc::None => self.force_lanes::<K, AUX, DIFF, _>(b, g, t, fi, |_, _, fx, fy| (fx, fy)),
            Visc::Stress { mu } => self.force_lanes::<K, AUX, DIFF, _>(b, g, t, fi, |k, p, fx, fy| {
                let s = mu / (p.rhoj * p.rhoj);
                let (txx, txy, tyy) = (fi.txx + s * g.exx[k], fi.txy + s * g.exy[k], fi.tyy + s * g.eyy[k]);
                (fx + (txx * p.gx + txy * p.gy), fy + (txy * p.gx + tyy * p.gy))
            }),
            Visc::Morris { two_mu } => self.force_lanes::<K, AUX, DIFF, _>(b, g, t, fi, |k, p, fx, fy| {
                let s = two_mu * (p.xij * p.gx + p.yij * p.gy) / (fi.rho * p.rhoj * (p.r2 + c.eta2));
                let (gvxij, gvyij) = (fi.vx - g.gvx[k], fi.vy - g.gvy[k]);
                (fx + s * gvxij, fy + s * gvyij)
            }),
            Visc::Artificial { alpha_c, beta, h } => {
                self.force_lanes::<K, AUX, DIFF, _>(b, g, t, fi, |k, p, fx, fy| {
                    let (gvxij, gvyij) = (fi.vx - g.gvx[k], fi.vy - g.gvy[k]);
                    let vr = gvxij * p.xij + gvyij * p.yij;
                    let mu_ij = h * vr / (p.r2 + c.eta2);
                    let pi = (-alpha_c * mu_ij + beta * mu_ij * mu_ij) / (half * (fi.rho + p.rhoj));
                    // only approaching pairs, as a select of `pi` (computed either way): a
                    // separating pair subtracts `0 · ∇W`, which changes `f` at most in the sign
                    // of a zero, and a zero term leaves the sums (which start at +0) unchanged
                    let pi = keep(vr < R::ZERO, pi);
                    (fx - pi * p.gx, fy - pi * p.gy)
                })
            }
        }
    }

    /// The pair terms of a force batch over its lanes; `visc` adds the viscous force of lane k
    /// to the pressure force.
    #[inline(always)]
    fn force_lanes<K: Kernel, const AUX: bool, const DIFF: bool, V: Fn(usize, &PairIn<R>, R, R) -> (R, R)>(
        &self,
        b: &Pairs<R>,
        g: &Gathered<R>,
        t: &mut ForceTerms<R>,
        fi: &ForceI<R>,
        visc: V,
    ) {
        let c = self.c;
        let half = R::from_f64(0.5);
        for k in 0..b.lanes() {
            let (xij, yij, r2) = (b.xij[k], b.yij[k], b.r2[k]);
            let r = r2.sqrt();
            let (w, dw) = c.kernel.eval::<K>(r);
            let (gx, gy) = grad_select(xij, yij, r, dw);
            let mj = g.m[k];
            let rhoj = g.rho[k];
            let prj = g.p[k] / (rhoj * rhoj);
            let pp = fi.pr + prj;
            let (vxij, vyij) = (fi.vx - g.vx[k], fi.vy - g.vy[k]);
            let p = PairIn { xij, yij, r2, gx, gy, rhoj };
            let (mut fx, mut fy) = visc(k, &p, -pp * gx, -pp * gy);
            if c.transport_on {
                // the extra stress A = ρ v (ṽ - v): Σ m_j (A_i/ρ_i² + A_j/ρ_j²)·∇W
                let tj = R::ONE / rhoj;
                let (txj, tyj) = (g.tvx[k] * tj, g.tvy[k] * tj);
                let (axx, axy) = (fi.vx * fi.tx + g.vx[k] * txj, fi.vx * fi.ty + g.vx[k] * tyj);
                let (ayx, ayy) = (fi.vy * fi.tx + g.vy[k] * txj, fi.vy * fi.ty + g.vy[k] * tyj);
                fx += axx * gx + axy * gy;
                fy += ayx * gx + ayy * gy;
            }
            t.ax[k] = mj * fx;
            t.ay[k] = mj * fy;
            let dot = vxij * gx + vyij * gy;
            t.cont[k] = mj * dot;
            if DIFF {
                // i itself and coincident pairs (r = 0) have no direction: +0, as in the gradient
                let d = (rhoj - fi.rho) + (c.hydro[0] * xij + c.hydro[1] * yij);
                let term = if c.delta_sph {
                    let (grx, gry) = (fi.grx + g.grx[k], fi.gry + g.gry[k]);
                    (d * (dw / r) + half * (grx * gx + gry * gy)) * (mj / rhoj)
                } else {
                    d * (dw / r) * (mj / rhoj)
                };
                t.diff[k] = keep(r > R::ZERO, term);
            }
            if AUX {
                t.du[k] = half * mj * pp * dot;
                let s = mj * w / (half * (fi.rho + rhoj));
                t.xs[k] = s * vxij;
                t.ys[k] = s * vyij;
            }
        }
    }
}

/// What a force lane's viscous term reads.
struct PairIn<R> {
    xij: R,
    yij: R,
    r2: R,
    gx: R,
    gy: R,
    rhoj: R,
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
