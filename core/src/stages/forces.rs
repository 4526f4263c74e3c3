//! The force pass (batched): pressure, viscous, body and wall forces, continuity and energy rates.

use crate::batch::{grad_select, Pairs};
use crate::kernel::Kernel;
use crate::particle::Kind;
use crate::real::Real;
use super::*;

/// A term's flag inside the lane loop: the const of its monomorphised copy or, with the
/// `compact` feature (one copy of the loop for every scene: a fraction of the code, for small
/// flash), the scene's flag read at run time. The same operations run either way, so the bits
/// are the same.
#[cfg(not(feature = "compact"))]
macro_rules! on {
    ($c:ident, $fi:expr, $f:ident) => {
        $c
    };
}
#[cfg(feature = "compact")]
macro_rules! on {
    ($c:ident, $fi:expr, $f:ident) => {
        $fi.sel.$f
    };
}

impl<R: Real> Ctx<'_, R> {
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
        let diffusion = with_continuity && c.diffusion_on;
        // each term is a const of the lane loop, so a scene pays only for the terms it asks for
        // (a run-time test in the lane loop keeps it from being vectorised); the pick is made
        // once per particle, not per batch
        let sel = Terms {
            aux: c.energy || c.xsph_on,
            diffusion,
            delta: diffusion && c.delta_sph,
            generalised: c.generalised,
            transport: c.transport_on,
        };
        let fi = ForceI {
            #[cfg(feature = "compact")]
            sel,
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
        let sums = self.force_aux::<K>(sel, w, &fi, with_continuity);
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

    /// Evaluates and sums one force batch, then empties it; the const flags pick the terms, as
    /// in [`Ctx::force_visc`].
    #[inline(always)]
    fn force_batch<
        K: Kernel,
        const AUX: bool,
        const DIFF: bool,
        const DELTA: bool,
        const GEN: bool,
        const TV: bool,
    >(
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
        // the viscous velocity differs from the velocity only on a generalised wall
        let (gvx, gvy) = if on!(GEN, fi, generalised) { (&f.gvx[..len], &f.gvy[..len]) } else { (&[][..], &[][..]) };
        let (tvx, tvy) = if on!(TV, fi, transport) { (&f.tvx[..len], &f.tvy[..len]) } else { (&[][..], &[][..]) };
        let (grx, gry) = if on!(DELTA, fi, delta) { (&f.grx[..len], &f.gry[..len]) } else { (&[][..], &[][..]) };
        // the sums in locals for the batch (kept in registers, not stored back at every pair);
        // the same additions in the same order
        let mut acc = *sums;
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
            acc.neighbours += u32::from(src);
            g.vx[k] = vx[j];
            g.vy[k] = vy[j];
            g.m[k] = m[j];
            g.rho[k] = rho[j];
            g.p[k] = p[j];
            if on!(GEN, fi, generalised) {
                g.gvx[k] = gvx[j];
                g.gvy[k] = gvy[j];
            }
            if on!(TV, fi, transport) {
                g.tvx[k] = tvx[j];
                g.tvy[k] = tvy[j];
            }
            if on!(DELTA, fi, delta) {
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
                acc.wx += w.ax;
                acc.wy += w.ay;
                acc.coincident += u32::from(w.coincident);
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
        self.force_visc::<K, AUX, DIFF, DELTA, GEN, TV>(b, g, t, fi);
        let (energy, xsph) = (c.energy, c.xsph_on);
        for k in 0..n {
            if measuring {
                // the measured share meets a pair's kick before its source term
                acc.bx += t.kick_x[k];
                acc.by += t.kick_y[k];
            }
            if !g.src[k] {
                continue;
            }
            acc.ax += t.ax[k];
            acc.ay += t.ay[k];
            if with_continuity {
                acc.drho += t.cont[k];
            }
            if on!(DIFF, fi, diffusion) && g.fluid[k] {
                acc.diff += t.diff[k];
            }
            if measuring && t.measured[k] {
                acc.bx += t.ax[k];
                acc.by += t.ay[k];
            }
            if energy {
                acc.du += t.du[k];
            }
            if xsph {
                acc.xsx -= t.xs[k];
                acc.xsy -= t.ys[k];
            }
        }
        *sums = acc;
        b.n = 0;
    }

    /// Scans particle i's pairs with the force batch of `sel`'s terms, one const flag at a time.
    #[inline(always)]
    fn force_aux<K: Kernel>(
        &self,
        sel: Terms,
        w: &mut ForceScratch<R>,
        fi: &ForceI<R>,
        with_continuity: bool,
    ) -> ForceSums<R> {
        #[cfg(feature = "compact")]
        {
            let _ = sel;
            self.force_scan::<K, true, true, true, true, true>(w, fi, with_continuity)
        }
        #[cfg(not(feature = "compact"))]
        if sel.aux {
            self.force_diff::<K, true>(sel, w, fi, with_continuity)
        } else {
            self.force_diff::<K, false>(sel, w, fi, with_continuity)
        }
    }

    #[cfg(not(feature = "compact"))]
    #[inline(always)]
    fn force_diff<K: Kernel, const AUX: bool>(
        &self,
        sel: Terms,
        w: &mut ForceScratch<R>,
        fi: &ForceI<R>,
        with_continuity: bool,
    ) -> ForceSums<R> {
        match (sel.diffusion, sel.delta) {
            (false, _) => self.force_gen::<K, AUX, false, false>(sel, w, fi, with_continuity),
            (true, false) => self.force_gen::<K, AUX, true, false>(sel, w, fi, with_continuity),
            (true, true) => self.force_gen::<K, AUX, true, true>(sel, w, fi, with_continuity),
        }
    }

    #[cfg(not(feature = "compact"))]
    #[inline(always)]
    fn force_gen<K: Kernel, const AUX: bool, const DIFF: bool, const DELTA: bool>(
        &self,
        sel: Terms,
        w: &mut ForceScratch<R>,
        fi: &ForceI<R>,
        with_continuity: bool,
    ) -> ForceSums<R> {
        match (sel.generalised, sel.transport) {
            (false, false) => self.force_scan::<K, AUX, DIFF, DELTA, false, false>(w, fi, with_continuity),
            (true, false) => self.force_scan::<K, AUX, DIFF, DELTA, true, false>(w, fi, with_continuity),
            (false, true) => self.force_scan::<K, AUX, DIFF, DELTA, false, true>(w, fi, with_continuity),
            (true, true) => self.force_scan::<K, AUX, DIFF, DELTA, true, true>(w, fi, with_continuity),
        }
    }

    /// Sums particle i's force batches with the lanes of the given terms.
    #[inline(always)]
    fn force_scan<
        K: Kernel,
        const AUX: bool,
        const DIFF: bool,
        const DELTA: bool,
        const GEN: bool,
        const TV: bool,
    >(
        &self,
        w: &mut ForceScratch<R>,
        fi: &ForceI<R>,
        with_continuity: bool,
    ) -> ForceSums<R> {
        let f = &self.f;
        let mut sums = ForceSums::default();
        let ForceScratch { b, g, t } = w;
        b.n = 0;
        self.list.pairs(self.grid, &self.bins, self.near, fi.i, f.x[fi.i], f.y[fi.i], self.c.kernel.support2, b, |b| {
            self.force_batch::<K, AUX, DIFF, DELTA, GEN, TV>(b, g, t, fi, with_continuity, &mut sums);
        });
        sums
    }

    /// The pair terms of a force batch, for the scene's viscosity; `AUX`: with the energy and
    /// XSPH terms; `DIFF`: with the density diffusion term, `DELTA`: in δ-SPH's form (with the
    /// density gradients); `GEN`: the viscous term sees the generalised wall's velocity;
    /// `TV`: with the transport velocity's extra stress.
    #[inline(always)]
    fn force_visc<
        K: Kernel,
        const AUX: bool,
        const DIFF: bool,
        const DELTA: bool,
        const GEN: bool,
        const TV: bool,
    >(
        &self,
        b: &Pairs<R>,
        g: &Gathered<R>,
        t: &mut ForceTerms<R>,
        fi: &ForceI<R>,
    ) {
        let c = self.c;
        let half = R::from_f64(0.5);
        match c.visc {
            Visc::None => self.force_lanes::<K, AUX, DIFF, DELTA, GEN, TV, _>(b, g, t, fi, |_, _, fx, fy| (fx, fy)),
            Visc::Stress { mu } => self.force_lanes::<K, AUX, DIFF, DELTA, GEN, TV, _>(b, g, t, fi, |k, p, fx, fy| {
                let s = mu / (p.rhoj * p.rhoj);
                let (txx, txy, tyy) = (fi.txx + s * g.exx[k], fi.txy + s * g.exy[k], fi.tyy + s * g.eyy[k]);
                (fx + (txx * p.gx + txy * p.gy), fy + (txy * p.gx + tyy * p.gy))
            }),
            Visc::Morris { two_mu } => self.force_lanes::<K, AUX, DIFF, DELTA, GEN, TV, _>(b, g, t, fi, |_, p, fx, fy| {
                let s = two_mu * (p.xij * p.gx + p.yij * p.gy) / (fi.rho * p.rhoj * (p.r2 + c.eta2));
                (fx + s * p.gvxij, fy + s * p.gvyij)
            }),
            Visc::Artificial { alpha_c, beta, h } => {
                self.force_lanes::<K, AUX, DIFF, DELTA, GEN, TV, _>(b, g, t, fi, |_, p, fx, fy| {
                    let vr = p.gvxij * p.xij + p.gvyij * p.yij;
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
    fn force_lanes<
        K: Kernel,
        const AUX: bool,
        const DIFF: bool,
        const DELTA: bool,
        const GEN: bool,
        const TV: bool,
        V: Fn(usize, &PairIn<R>, R, R) -> (R, R),
    >(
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
            // the relative velocity the viscous term sees (a generalised wall's extrapolated one)
            let (gvxij, gvyij) =
                if on!(GEN, fi, generalised) { (fi.vx - g.gvx[k], fi.vy - g.gvy[k]) } else { (vxij, vyij) };
            let p = PairIn { xij, yij, r2, gx, gy, gvxij, gvyij, rhoj };
            let (mut fx, mut fy) = visc(k, &p, -pp * gx, -pp * gy);
            if on!(TV, fi, transport) {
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
            if on!(DIFF, fi, diffusion) {
                // i itself and coincident pairs (r = 0) have no direction: +0, as in the gradient
                let d = (rhoj - fi.rho) + (c.hydro[0] * xij + c.hydro[1] * yij);
                let term = if on!(DELTA, fi, delta) {
                    let (grx, gry) = (fi.grx + g.grx[k], fi.gry + g.gry[k]);
                    (d * (dw / r) + half * (grx * gx + gry * gy)) * (mj / rhoj)
                } else {
                    d * (dw / r) * (mj / rhoj)
                };
                t.diff[k] = keep(r > R::ZERO, term);
            }
            if on!(AUX, fi, aux) {
                t.du[k] = half * mj * pp * dot;
                let s = mj * w / (half * (fi.rho + rhoj));
                t.xs[k] = s * vxij;
                t.ys[k] = s * vyij;
            }
        }
    }
}

/// Which terms a force batch's lanes compute.
#[derive(Clone, Copy)]
pub(super) struct Terms {
    /// The energy and XSPH terms.
    pub(super) aux: bool,
    /// The density diffusion term ...
    pub(super) diffusion: bool,
    /// ... in δ-SPH's form.
    pub(super) delta: bool,
    /// The generalised wall's viscous velocity.
    pub(super) generalised: bool,
    /// The transport velocity's extra stress.
    pub(super) transport: bool,
}

/// What a force lane's viscous term reads.
struct PairIn<R> {
    xij: R,
    yij: R,
    r2: R,
    gx: R,
    gy: R,
    /// The relative velocity the viscous term sees.
    gvxij: R,
    gvyij: R,
    rhoj: R,
}
