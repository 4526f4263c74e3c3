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
}
