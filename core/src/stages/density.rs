//! The density sums (continuity, summation), the generalised wall's state and the δ⁺ shift.

use crate::grid::for_each_near;
use crate::kernel::Kernel;
use crate::particle::Kind;
use crate::real::Real;
use super::*;

impl<R: Real> Ctx<'_, R> {
    /// Calls `g(j, x_ij, y_ij, r, W, dW/dr)` for every source neighbour j of i inside the
    /// support (i itself included, at r = 0). Walls are sources unless the scene says otherwise.
    #[inline(always)]
    pub(super) fn for_each_pair<K: Kernel, F: FnMut(usize, R, R, R, R, R)>(&self, i: usize, mut g: F) {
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
}
