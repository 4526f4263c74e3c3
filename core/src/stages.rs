//! The equations of a step (SPEC §2-3), as functions over slices.
//!
//! Each stage is a loop over particles `lo..lo + out.len()` in gather form: particle i's sums
//! run over its neighbours j in the grid's fixed order and write only i's outputs. A caller may
//! therefore split the output slices into chunks and evaluate them on several threads, with
//! bit-identical results. Pair quantities follow PySPH's names: `x_ij = x_i - x_j`,
//! `v_ij = v_i - v_j`, `∇_i W_ij = (x_ij / r_ij) dW/dr`.

use crate::grid::{for_each_near, Bins, Grid};
use crate::kernel::{Kernel, KernelConsts, KernelKind, Quintic, CubicSpline, WendlandC2};
use crate::params::{Eos, Params, Viscosity};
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
    Stress { mu: R },
    Morris { two_mu: R },
    Artificial { alpha_c: R, beta: R, h: R },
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
    pub visc: Visc<R>,
    pub stress: bool,
    /// `0.01 h²`, the usual regulariser of `1/r²`.
    pub eta2: R,
    pub body: [R; 2],
    pub xsph: R,
    pub xsph_on: bool,
    pub energy: bool,
    pub sources: bool,
    pub wall: WallConsts<R>,
    pub wall_r2: R,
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
        visc: Visc::None,
        stress: false,
        eta2: R::ZERO,
        body: [R::ZERO; 2],
        xsph: R::ZERO,
        xsph_on: false,
        energy: false,
        sources: true,
        wall: WallConsts::None,
        wall_r2: R::ZERO,
    };

    pub(crate) fn new(p: &Params) -> Self {
        let kernel = match p.kernel {
            KernelKind::Quintic => KernelConsts::new::<Quintic>(p.h),
            KernelKind::CubicSpline => KernelConsts::new::<CubicSpline>(p.h),
            KernelKind::WendlandC2 => KernelConsts::new::<WendlandC2>(p.h),
        };
        let (tait, gamma) = match p.eos {
            Eos::Linear => (false, 1),
            Eos::Tait { gamma } => (true, gamma),
        };
        let mu = p.mu();
        let visc = match p.viscosity {
            Viscosity::None => Visc::None,
            Viscosity::Stress => Visc::Stress { mu: R::from_f64(mu) },
            Viscosity::Morris => Visc::Morris { two_mu: R::from_f64(2.0 * mu) },
            Viscosity::Artificial { alpha, beta } => Visc::Artificial {
                alpha_c: R::from_f64(alpha * p.c),
                beta: R::from_f64(beta),
                h: R::from_f64(p.h),
            },
        };
        let r0 = p.wall.range();
        Self {
            kernel,
            dt: R::from_f64(p.dt),
            half_dt: R::from_f64(0.5 * p.dt),
            rho0: R::from_f64(p.rho0),
            c2: R::from_f64(p.c * p.c),
            tait_b: R::from_f64(p.rho0 * p.c * p.c / gamma as f64),
            gamma,
            tait,
            visc,
            stress: matches!(p.viscosity, Viscosity::Stress),
            eta2: R::from_f64(0.01 * p.h * p.h),
            body: [R::from_f64(p.body_force[0]), R::from_f64(p.body_force[1])],
            xsph: R::from_f64(p.xsph),
            xsph_on: p.xsph > 0.0,
            energy: p.energy,
            sources: p.walls_are_sources,
            wall: WallConsts::new(&p.wall, p.dt),
            wall_r2: R::from_f64(r0 * r0),
        }
    }

    /// The equation of state: Eq. 17 `p = c² ρ`, or Eq. 16 (Tait) with an integer power.
    #[inline(always)]
    pub(crate) fn pressure(&self, rho: R) -> R {
        if self.tait {
            self.tait_b * (powi(rho / self.rho0, self.gamma) - R::ONE)
        } else {
            self.c2 * rho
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
}

/// Outputs of the force stage for particles `lo..`. `du`, `xsx` and `xsy` are written only
/// when the scene uses the energy equation or XSPH, and may be empty otherwise.
pub(crate) struct Rates<'a, R> {
    pub ax: &'a mut [R],
    pub ay: &'a mut [R],
    pub du: &'a mut [R],
    pub xsx: &'a mut [R],
    pub xsy: &'a mut [R],
}

/// Pair counters of the force stage.
pub(crate) struct PairStats {
    pub max_neighbours: u32,
    pub coincident: u32,
}

/// Calls `f(j, x_ij, y_ij, r, W, dW/dr)` for every source neighbour j of i inside the support
/// (i itself included, at r = 0). Wall particles are sources unless the scene says otherwise.
#[inline(always)]
fn for_each_pair<R: Real, K: Kernel, F: FnMut(usize, R, R, R, R, R)>(
    c: &Consts<R>,
    grid: &Grid<R>,
    bins: &Bins<'_>,
    f: &Fields<'_, R>,
    i: usize,
    mut g: F,
) {
    let sources = c.sources;
    for_each_near(grid, bins, f.x, f.y, f.x[i], f.y[i], |j, xij, yij, r2| {
        let j = j as usize;
        if r2 >= c.kernel.support2 || (!sources && f.kind[j] == Kind::Wall) {
            return;
        }
        let r = r2.sqrt();
        let (w, dw) = c.kernel.eval::<K>(r);
        g(j, xij, yij, r, w, dw);
    });
}

/// `(∂W/∂x, ∂W/∂y)` from `dW/dr`, 0 at r = 0.
#[inline(always)]
fn grad<R: Real>(xij: R, yij: R, r: R, dw: R) -> (R, R) {
    if r > R::ZERO {
        let s = dw / r;
        (s * xij, s * yij)
    } else {
        (R::ZERO, R::ZERO)
    }
}

/// Continuity (Eq. 12): `dρ_i/dt = Σ m_j v_ij · ∇_i W_ij` for fluid particles; 0 for walls.
pub(crate) fn continuity<R: Real, K: Kernel>(
    c: &Consts<R>,
    grid: &Grid<R>,
    bins: &Bins<'_>,
    f: &Fields<'_, R>,
    lo: usize,
    out: &mut [R],
) {
    for (k, o) in out.iter_mut().enumerate() {
        let i = lo + k;
        let mut sum = R::ZERO;
        if f.kind[i] == Kind::Fluid {
            let (vxi, vyi) = (f.vx[i], f.vy[i]);
            for_each_pair::<R, K, _>(c, grid, bins, f, i, |j, xij, yij, r, _w, dw| {
                let (gx, gy) = grad(xij, yij, r, dw);
                sum += f.m[j] * ((vxi - f.vx[j]) * gx + (vyi - f.vy[j]) * gy);
            });
        }
        *o = sum;
    }
}

/// Summation density `Σ m_j W_ij` (self included), optionally divided by the Shepard sum
/// `Σ (m_j/ρ_j) W_ij` of the current densities. Walls: their density is returned unchanged.
pub(crate) fn summation<R: Real, K: Kernel>(
    c: &Consts<R>,
    grid: &Grid<R>,
    bins: &Bins<'_>,
    f: &Fields<'_, R>,
    normalise: bool,
    lo: usize,
    out: &mut [R],
) {
    for (k, o) in out.iter_mut().enumerate() {
        let i = lo + k;
        if f.kind[i] != Kind::Fluid {
            *o = f.rho[i];
            continue;
        }
        let mut sum = R::ZERO;
        let mut shepard = R::ZERO;
        for_each_pair::<R, K, _>(c, grid, bins, f, i, |j, _x, _y, _r, w, _dw| {
            sum += f.m[j] * w;
            if normalise {
                shepard += f.m[j] / f.rho[j] * w;
            }
        });
        *o = if normalise && shepard > R::ZERO { sum / shepard } else { sum };
    }
}

/// Strain rate (Eq. 11, Liu & Liu's `int_force`), for every particle:
/// `ε^ab = Σ (m_j/ρ_j) [v_ji^a ∂_b W + v_ji^b ∂_a W] - (2/3) δ_ab Σ (m_j/ρ_j) v_ji·∇W`.
pub(crate) fn strain_rate<R: Real, K: Kernel>(
    c: &Consts<R>,
    grid: &Grid<R>,
    bins: &Bins<'_>,
    f: &Fields<'_, R>,
    lo: usize,
    out: (&mut [R], &mut [R], &mut [R]),
) {
    let (oxx, oxy, oyy) = out;
    let two = R::from_f64(2.0);
    let two_thirds = R::from_f64(2.0 / 3.0);
    for k in 0..oxx.len() {
        let i = lo + k;
        let (vxi, vyi) = (f.vx[i], f.vy[i]);
        let (mut sxx, mut sxy, mut syy) = (R::ZERO, R::ZERO, R::ZERO);
        if f.kind[i] == Kind::Fluid || c.sources {
            for_each_pair::<R, K, _>(c, grid, bins, f, i, |j, xij, yij, r, _w, dw| {
                let (gx, gy) = grad(xij, yij, r, dw);
                let vol = f.m[j] / f.rho[j];
                let (dvx, dvy) = (f.vx[j] - vxi, f.vy[j] - vyi);
                let div = dvx * gx + dvy * gy;
                sxx += vol * (two * dvx * gx - two_thirds * div);
                sxy += vol * (dvx * gy + dvy * gx);
                syy += vol * (two * dvy * gy - two_thirds * div);
            });
        }
        oxx[k] = sxx;
        oxy[k] = sxy;
        oyy[k] = syy;
    }
}

/// Momentum (Eq. 13 with the viscous term, body force and wall model), the optional energy
/// equation (Eq. 14) and the XSPH correction, for fluid particles; walls get zeros.
pub(crate) fn forces<R: Real, K: Kernel>(
    c: &Consts<R>,
    grid: &Grid<R>,
    bins: &Bins<'_>,
    f: &Fields<'_, R>,
    lo: usize,
    out: &mut Rates<'_, R>,
) -> PairStats {
    let mut stats = PairStats { max_neighbours: 0, coincident: 0 };
    let half = R::from_f64(0.5);
    let wall_on = !c.wall.is_none();
    for k in 0..out.ax.len() {
        let i = lo + k;
        let aux = k < out.du.len();
        if f.kind[i] != Kind::Fluid {
            out.ax[k] = R::ZERO;
            out.ay[k] = R::ZERO;
            if aux {
                out.du[k] = R::ZERO;
                out.xsx[k] = R::ZERO;
                out.xsy[k] = R::ZERO;
            }
            continue;
        }
        let (xi, yi) = (f.x[i], f.y[i]);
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
        let (mut xsx, mut xsy) = (R::ZERO, R::ZERO);
        let mut neighbours = 0u32;
        for_each_pair::<R, K, _>(c, grid, bins, f, i, |j, xij, yij, r, w, dw| {
            if j == i {
                return;
            }
            neighbours += 1;
            let (gx, gy) = grad(xij, yij, r, dw);
            let mj = f.m[j];
            let rhoj = f.rho[j];
            let (vxij, vyij) = (vxi - f.vx[j], vyi - f.vy[j]);
            let prj = f.p[j] / (rhoj * rhoj);
            // pressure
            let pp = pri + prj;
            let mut fx = -pp * gx;
            let mut fy = -pp * gy;
            match c.visc {
                Visc::None => {}
                Visc::Stress { mu } => {
                    let s = mu / (rhoj * rhoj);
                    let (txx, txy, tyy) = (txxi + s * f.exx[j], txyi + s * f.exy[j], tyyi + s * f.eyy[j]);
                    fx += txx * gx + txy * gy;
                    fy += txy * gx + tyy * gy;
                }
                Visc::Morris { two_mu } => {
                    let s = two_mu * (xij * gx + yij * gy) / (rhoi * rhoj * (r * r + c.eta2));
                    fx += s * vxij;
                    fy += s * vyij;
                }
                Visc::Artificial { alpha_c, beta, h } => {
                    let vr = vxij * xij + vyij * yij;
                    if vr < R::ZERO {
                        let mu_ij = h * vr / (r * r + c.eta2);
                        let pi = (-alpha_c * mu_ij + beta * mu_ij * mu_ij) / (half * (rhoi + rhoj));
                        fx -= pi * gx;
                        fy -= pi * gy;
                    }
                }
            }
            ax += mj * fx;
            ay += mj * fy;
            if c.energy {
                du += half * mj * pp * (vxij * gx + vyij * gy);
            }
            if c.xsph_on {
                let s = mj * w / (half * (rhoi + rhoj));
                xsx -= s * vxij;
                xsy -= s * vyij;
            }
        });
        // wall model: every wall particle inside its range, whether or not walls are sources
        if wall_on {
            for_each_near(grid, bins, f.x, f.y, xi, yi, |j, xij, yij, r2| {
                let j = j as usize;
                if f.kind[j] != Kind::Wall || r2 >= c.wall_r2 {
                    return;
                }
                let kick = c.wall.acceleration(xij, yij, r2, vxi - f.vx[j], vyi - f.vy[j]);
                ax += kick.ax;
                ay += kick.ay;
                if kick.coincident {
                    stats.coincident += 1;
                }
            });
        }
        if c.energy {
            if let Visc::Stress { mu } = c.visc {
                let (exx, exy, eyy) = (f.exx[i], f.exy[i], f.eyy[i]);
                let ee = exx * exx + R::from_f64(2.0) * exy * exy + eyy * eyy;
                du += half * mu / rhoi * ee;
            }
        }
        out.ax[k] = ax + c.body[0];
        out.ay[k] = ay + c.body[1];
        if aux {
            out.du[k] = du;
            out.xsx[k] = c.xsph * xsx;
            out.xsy[k] = c.xsph * xsy;
        }
        stats.max_neighbours = stats.max_neighbours.max(neighbours);
    }
    stats
}
