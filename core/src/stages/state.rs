//! The wall-state pass (the generalised wall, the transport velocity, δ-SPH's density gradient,
//! shifting's `λ`) and the δ⁺ shift (batched).

use crate::batch::{lane, Lane, Pairs, BATCH};
use crate::kernel::Kernel;
use crate::particle::Kind;
use crate::real::Real;
use super::*;

/// Buffers of the wall-state and shift batches, reused from particle to particle.
pub(crate) struct StateScratch<R> {
    b: Pairs<R>,
    g: StateGathered<R>,
    t: [Lane<R>; 8],
}

impl<R: Real> StateScratch<R> {
    pub(crate) fn new() -> Self {
        Self { b: Pairs::new(), g: StateGathered::new(), t: [lane(); 8] }
    }
}

/// The neighbours' fields of a batch, in pair order.
struct StateGathered<R> {
    m: Lane<R>,
    rho: Lane<R>,
    p: Lane<R>,
    vx: Lane<R>,
    vy: Lane<R>,
    lam: Lane<R>,
    /// The pair is summed: a source neighbour (walls are sources unless the scene says not).
    src: [bool; BATCH],
    /// The neighbour is fluid.
    fluid: [bool; BATCH],
}

impl<R: Real> StateGathered<R> {
    fn new() -> Self {
        Self {
            m: lane(),
            rho: lane(),
            p: lane(),
            vx: lane(),
            vy: lane(),
            lam: lane(),
            src: [false; BATCH],
            fluid: [false; BATCH],
        }
    }
}

/// Which fields a batch gathers.
#[derive(Clone, Copy)]
enum Gather {
    /// `m, ρ, p, v` (the generalised wall).
    Wall,
    /// `m, ρ` (the fluid's wall-state sums).
    Fluid,
    /// `m, ρ, λ` (the shift).
    Shift,
}

/// The running sums of a fluid particle's wall-state pass.
#[derive(Default, Clone, Copy)]
pub(super) struct FluidSums<R> {
    /// Transport: `Σ m_j (1/ρ_i² + 1/ρ_j²) ∇W`.
    pub(super) sx: R,
    pub(super) sy: R,
    /// δ-SPH: `Σ x_ji ⊗ ∇W V_j` (xx, xy, yy) and `Σ (ρ_j - ρ_i) ∇W V_j` over fluid j.
    pub(super) fxx: R,
    pub(super) fxy: R,
    pub(super) fyy: R,
    pub(super) bx: R,
    pub(super) by: R,
    /// Shifting: the same matrix over every source.
    pub(super) mxx: R,
    pub(super) mxy: R,
    pub(super) myy: R,
}

/// The shift from its sums `[M (xx, xy, yy), Σ ∇W V, Σ [1 + R (W/W(Δx))^4] ∇W V]`
/// ([`Ctx::shift`]): `shift` times the last, only its tangential part `near` the surface.
#[inline(always)]
pub(super) fn finish_shift<R: Real>(shift: R, near: bool, s: [R; 7]) -> (R, R) {
    let z = R::ZERO;
    let [mxx, mxy, myy, kx, ky, hx, hy] = s;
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

impl<R: Real> Ctx<'_, R> {
    /// The neighbours' fields of a batch, and which pairs are summed.
    #[inline(always)]
    fn state_gather(&self, b: &Pairs<R>, g: &mut StateGathered<R>, what: Gather) {
        let f = &self.f;
        let len = f.kind.len();
        let sorted = self.bins.sorted;
        let sources = self.c.sources;
        let (kind, m, rho) = (&f.kind[..len], &f.m[..len], &f.rho[..len]);
        for k in 0..b.len() {
            let j = sorted.get(b.k[k] as usize).map_or(len, |&j| j as usize);
            g.src[k] = false;
            g.fluid[k] = false;
            if j >= len {
                continue;
            }
            g.src[k] = sources || kind[j] != Kind::Wall;
            g.fluid[k] = kind[j] == Kind::Fluid;
            g.m[k] = m[j];
            g.rho[k] = rho[j];
            match what {
                Gather::Wall => {
                    if let (Some(&p), Some(&vx), Some(&vy)) = (f.p.get(j), f.vx.get(j), f.vy.get(j)) {
                        g.p[k] = p;
                        g.vx[k] = vx;
                        g.vy[k] = vy;
                    }
                }
                Gather::Fluid => {}
                Gather::Shift => {
                    if let Some(&l) = f.lam.get(j) {
                        g.lam[k] = l;
                    }
                }
            }
        }
    }

    /// The wall state (after the EOS, before the strain rate and the forces).
    ///
    /// - A wall particle under the generalised wall ([`crate::params::WallSums::Generalised`],
    ///   Adami, Hu & Adams 2012, Eqs. 22-23 and 27): over its fluid neighbours f, with
    ///   `x_wf = x_w - x_f`, `p_w = (Σ p_f W + g·Σ ρ_f x_wf W) / Σ W`, `ρ_w` = the inverse EOS of
    ///   `p_w`, and the viscous velocity `2 v_w - Σ v_f W / Σ W` (no-slip) or `Σ v_f W / Σ W`
    ///   (free-slip). A wall particle with no fluid neighbour keeps `ρ0`, `EOS(ρ0)` and its own
    ///   velocity (no fluid particle sees it).
    /// - A fluid particle, from the same pass over its neighbours:
    ///   - with the transport velocity (Adami, Hu & Adams 2013, Eq. 13):
    ///     `ṽ - v = -p_b (dt/2) Σ_j m_j (1/ρ_i² + 1/ρ_j²) ∇_i W_ij` over every source neighbour
    ///     (the half-step kick of the background pressure, as in the paper's integrator);
    ///   - with δ-SPH diffusion ([`crate::params::DiffusionForm::DeltaSph`]), the renormalised
    ///     density gradient `L_i Σ_f (ρ_f - ρ_i) ∇_i W_if V_f` over fluid neighbours;
    ///   - with shifting ([`crate::params::Shifting`]), `λ_i`, the smaller eigenvalue of
    ///     `Σ_j x_ji ⊗ ∇_i W_ij V_j` over every source neighbour (Marrone et al. 2010), which
    ///     [`Ctx::shift`] reads.
    ///
    /// Everything else keeps its values. Sums run in the grid's pair order, in pair batches
    /// ([`crate::batch`]) with the bits of the one-pair-at-a-time loop.
    pub(crate) fn wall_state<K: Kernel>(&self, w: &mut StateScratch<R>, i: usize) -> WallState<R> {
        let f = &self.f;
        let c = self.c;
        let mut out = WallState {
            p: f.p[i],
            rho: f.rho[i],
            gvx: f.vx[i],
            gvy: f.vy[i],
            ..WallState::default()
        };
        let StateScratch { b, g, t } = w;
        b.n = 0;
        if f.kind[i] == Kind::Wall && c.generalised {
            // Σ W, Σ p W, Σ ρ x W, Σ v W over fluid neighbours
            let mut s = [R::ZERO; 6];
            self.list.pairs(self.grid, &self.bins, self.near, i, f.x[i], f.y[i], c.kernel.support2, b, |b| {
                self.wall_batch::<K>(b, g, t, &mut s);
            });
            self.finish_wall(i, s, &mut out);
        } else if f.kind[i] == Kind::Fluid && (c.transport_on || c.delta_sph || c.shift_on) {
            let (transport, delta, shifting) = (c.transport_on, c.delta_sph, c.shift_on);
            let rhoi = f.rho[i];
            let inv_i = R::ONE / (rhoi * rhoi);
            let mut s = FluidSums::default();
            self.list.pairs(self.grid, &self.bins, self.near, i, f.x[i], f.y[i], c.kernel.support2, b, |b| {
                match (transport, delta || shifting) {
                    (true, true) => self.fluid_batch::<K, true, true>(b, g, t, rhoi, inv_i, &mut s),
                    (true, false) => self.fluid_batch::<K, true, false>(b, g, t, rhoi, inv_i, &mut s),
                    _ => self.fluid_batch::<K, false, true>(b, g, t, rhoi, inv_i, &mut s),
                }
            });
            self.finish_fluid(&s, &mut out);
        }
        out
    }

    /// A generalised wall particle's state from its sums `[Σ W, Σ p W, Σ ρ x W, Σ v W]` over
    /// its fluid neighbours ([`Self::wall_state`]).
    #[inline(always)]
    pub(super) fn finish_wall(&self, i: usize, s: [R; 6], out: &mut WallState<R>) {
        let (f, c) = (&self.f, self.c);
        let [sw, sp, srx, sry, svx, svy] = s;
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
    }

    /// A fluid particle's transport velocity, δ-SPH density gradient and shifting eigenvalue
    /// from its sums ([`Self::wall_state`]); only the terms the scene has.
    #[inline(always)]
    pub(super) fn finish_fluid(&self, s: &FluidSums<R>, out: &mut WallState<R>) {
        let c = self.c;
        if c.transport_on {
            out.tvx = c.transport * s.sx;
            out.tvy = c.transport * s.sy;
        }
        if c.delta_sph {
            // the gradient where the matrix is well conditioned (det > 1e-3 (tr/2)²), else 0
            let (fxx, fxy, fyy) = (s.fxx, s.fxy, s.fyy);
            let det = fxx * fyy - fxy * fxy;
            let tr = fxx + fyy;
            if tr > R::ZERO && det > R::from_f64(0.25e-3) * (tr * tr) {
                out.grx = (fyy * s.bx - fxy * s.by) / det;
                out.gry = (fxx * s.by - fxy * s.bx) / det;
            }
        }
        if c.shift_on {
            out.lam = min_eigenvalue(s.mxx, s.mxy, s.myy);
        }
    }

    /// One batch of a generalised wall particle's sums, then empties it.
    #[inline(always)]
    fn wall_batch<K: Kernel>(&self, b: &mut Pairs<R>, g: &mut StateGathered<R>, t: &mut [Lane<R>; 8], s: &mut [R; 6]) {
        let n = b.len();
        if n == 0 {
            return;
        }
        self.state_gather(b, g, Gather::Wall);
        let c = self.c;
        let [tw, tp, tx, ty, tvx, tvy, _, _] = t;
        for k in 0..b.lanes() {
            let r = b.r2[k].sqrt();
            let (w, _dw) = c.kernel.eval::<K>(r);
            tw[k] = w;
            tp[k] = g.p[k] * w;
            let rw = g.rho[k] * w;
            tx[k] = rw * b.xij[k];
            ty[k] = rw * b.yij[k];
            tvx[k] = g.vx[k] * w;
            tvy[k] = g.vy[k] * w;
        }
        // the sums in locals for the batch (in registers); the same additions in the same order
        let [mut sw, mut sp, mut srx, mut sry, mut svx, mut svy] = *s;
        for k in 0..n {
            if !(g.src[k] && g.fluid[k]) {
                continue;
            }
            sw += tw[k];
            sp += tp[k];
            srx += tx[k];
            sry += ty[k];
            svx += tvx[k];
            svy += tvy[k];
        }
        *s = [sw, sp, srx, sry, svx, svy];
        b.n = 0;
    }

    /// One batch of a fluid particle's wall-state sums, then empties it; `TV`: the transport
    /// velocity's terms; `MAT`: the `x_ji ⊗ ∇W V_j` matrix (δ-SPH, shifting) and δ-SPH's
    /// density differences.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn fluid_batch<K: Kernel, const TV: bool, const MAT: bool>(
        &self,
        b: &mut Pairs<R>,
        g: &mut StateGathered<R>,
        t: &mut [Lane<R>; 8],
        rhoi: R,
        inv_i: R,
        s: &mut FluidSums<R>,
    ) {
        let n = b.len();
        if n == 0 {
            return;
        }
        self.state_gather(b, g, Gather::Fluid);
        let c = self.c;
        let [rr, t0, t1, axx, axy, ayy, dx, dy] = t;
        for k in 0..b.lanes() {
            let (xij, yij) = (b.xij[k], b.yij[k]);
            let r = b.r2[k].sqrt();
            rr[k] = r;
            let (_w, dw) = c.kernel.eval::<K>(r);
            let rhoj = g.rho[k];
            if TV {
                let s = g.m[k] * (inv_i + R::ONE / (rhoj * rhoj)) * (dw / r);
                t0[k] = s * xij;
                t1[k] = s * yij;
            }
            if MAT {
                let vol = g.m[k] / rhoj;
                let sv = (dw / r) * vol;
                // x_ji ⊗ ∇_i W V_j = -x_ij x_ij^T (dW/dr / r) V_j
                axx[k] = sv * xij * xij;
                axy[k] = sv * xij * yij;
                ayy[k] = sv * yij * yij;
                let (gx, gy) = (sv * xij, sv * yij);
                let d = rhoj - rhoi;
                dx[k] = d * gx;
                dy[k] = d * gy;
            }
        }
        let (delta, shifting) = (c.delta_sph, c.shift_on);
        // the sums in locals for the batch (in registers); the same additions in the same order
        let mut acc = *s;
        for k in 0..n {
            // i itself and coincident pairs have no direction
            if !g.src[k] || rr[k] <= R::ZERO {
                continue;
            }
            if TV {
                acc.sx += t0[k];
                acc.sy += t1[k];
            }
            if MAT {
                if delta && g.fluid[k] {
                    acc.fxx -= axx[k];
                    acc.fxy -= axy[k];
                    acc.fyy -= ayy[k];
                    acc.bx += dx[k];
                    acc.by += dy[k];
                }
                if shifting {
                    acc.mxx -= axx[k];
                    acc.mxy -= axy[k];
                    acc.myy -= ayy[k];
                }
            }
        }
        *s = acc;
        b.n = 0;
    }

    /// The δ⁺ shift `δr_i` of fluid particle i ([`crate::params::Shifting`]; 0 for walls), after
    /// the wall-state pass has given every particle its `λ` (`f.lam`); `shift` is
    /// `-2 factor dt s U` (U the step's largest fluid speed).
    ///
    /// `δr_i = shift Σ_j [1 + R (W_ij / W(Δx))^4] ∇_i W_ij V_j` over every source neighbour
    /// (R = 0.2), then: 0 where `λ_i < 0.4`; near the free surface, where `λ_i < 0.75` or a
    /// fluid neighbour inside the support has `λ_j < 0.75`, only the tangential part
    /// `(I - n⊗n) δr_i`, with the normal `n ∝ -L_i Σ_j ∇_i W_ij V_j` (0 where that vanishes);
    /// elsewhere `δr_i` itself. Summed in pair batches with the bits of the one-pair loop.
    pub(crate) fn shift<K: Kernel>(&self, w: &mut StateScratch<R>, i: usize, shift: R) -> (R, R) {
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
        let mut near = lam < interior;
        // M (xx, xy, yy), Σ ∇W V, Σ [1 + R (W/W(Δx))^4] ∇W V
        let mut s = [z; 7];
        let StateScratch { b, g, t } = w;
        b.n = 0;
        self.list.pairs(self.grid, &self.bins, self.near, i, f.x[i], f.y[i], c.kernel.support2, b, |b| {
            self.shift_batch::<K>(b, g, t, interior, &mut near, &mut s);
        });
        let [mxx, mxy, myy, kx, ky, hx, hy] = s;
        finish_shift(shift, near, [mxx, mxy, myy, kx, ky, hx, hy])
    }

    /// One batch of the shift's sums, then empties it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn shift_batch<K: Kernel>(
        &self,
        b: &mut Pairs<R>,
        g: &mut StateGathered<R>,
        t: &mut [Lane<R>; 8],
        interior: R,
        near: &mut bool,
        s: &mut [R; 7],
    ) {
        let n = b.len();
        if n == 0 {
            return;
        }
        self.state_gather(b, g, Gather::Shift);
        let c = self.c;
        let r_coeff = R::from_f64(0.2);
        let [rr, axx, axy, ayy, gx, gy, hx, hy] = t;
        for k in 0..b.lanes() {
            let (xij, yij) = (b.xij[k], b.yij[k]);
            let r = b.r2[k].sqrt();
            rr[k] = r;
            let (w, dw) = c.kernel.eval::<K>(r);
            let vol = g.m[k] / g.rho[k];
            let sv = (dw / r) * vol;
            let (x, y) = (sv * xij, sv * yij);
            gx[k] = x;
            gy[k] = y;
            axx[k] = sv * xij * xij;
            axy[k] = sv * xij * yij;
            ayy[k] = sv * yij * yij;
            let q = w * c.inv_wdx;
            let q2 = q * q;
            let fac = R::ONE + r_coeff * (q2 * q2);
            hx[k] = fac * x;
            hy[k] = fac * y;
        }
        // the sums in locals for the batch (in registers); the same additions in the same order
        let [mut mxx, mut mxy, mut myy, mut kx, mut ky, mut sx, mut sy] = *s;
        let mut close = *near;
        for k in 0..n {
            // i itself and coincident pairs have no direction
            if !g.src[k] || rr[k] <= R::ZERO {
                continue;
            }
            close |= g.fluid[k] && g.lam[k] < interior;
            mxx -= axx[k];
            mxy -= axy[k];
            myy -= ayy[k];
            kx += gx[k];
            ky += gy[k];
            sx += hx[k];
            sy += hy[k];
        }
        *s = [mxx, mxy, myy, kx, ky, sx, sy];
        *near = close;
        b.n = 0;
    }
}
