//! The strain rate pass (batched).

use crate::batch::{grad_select, Lane, Pairs};
use crate::kernel::Kernel;
use crate::particle::Kind;
use crate::real::Real;
use super::*;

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
        self.list.pairs(self.grid, &self.bins, self.near, i, f.x[i], f.y[i], c.kernel.support2, b, |b| {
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
        // the sums in locals for the batch (in registers); the same additions in the same order
        let [mut sxx, mut sxy, mut syy, mut drho] = *sums;
        for k in 0..n {
            if !g.src[k] {
                continue;
            }
            // v_ij · ∇W = -(v_ji · ∇W), so the term is -m_j div: subtracting it gives the bits
            // of adding m_j (v_ij · ∇W) (negation is exact; the two can differ only in the sign
            // of a zero term, and a sum that starts at +0 never becomes -0)
            if cont {
                drho -= tm[k];
            }
            sxx += txx[k];
            sxy += txy[k];
            syy += tyy[k];
        }
        *sums = [sxx, sxy, syy, drho];
        b.n = 0;
    }
}
