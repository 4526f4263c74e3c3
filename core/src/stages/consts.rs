//! The constants of a scene in the world's scalar type, and the equation of state.

use crate::kernel::{CubicSpline, KernelConsts, KernelKind, Quintic, WendlandC2};
use crate::params::{DiffusionForm, Eos, Params, Viscosity, WallSums};
use crate::real::{powi, Real};
use crate::wall::WallConsts;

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
            stress: p.needs_strain(),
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
            wall: WallConsts::new(&p.wall, p.dt, p.wall_guard),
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
