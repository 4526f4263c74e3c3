//! Scalar pair loops, one pair at a time: the oracles the batched loops are tested against.

use crate::grid::for_each_near;
use crate::kernel::Kernel;
use crate::particle::Kind;
use crate::real::Real;
use super::*;

impl<R: Real> Ctx<'_, R> {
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
    #[cfg(test)]
    pub(crate) fn wall_state_scalar<K: Kernel>(&self, i: usize) -> WallState<R> {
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
            self.finish_wall(i, [sw, sp, srx, sry, svx, svy], &mut out);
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
            let sums = state::FluidSums { sx, sy, fxx, fxy, fyy, bx, by, mxx, mxy, myy };
            self.finish_fluid(&sums, &mut out);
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
    #[cfg(test)]
    pub(crate) fn shift_scalar<K: Kernel>(&self, i: usize, shift: R) -> (R, R) {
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
        state::finish_shift(shift, near, [mxx, mxy, myy, kx, ky, hx, hy])
    }
}
