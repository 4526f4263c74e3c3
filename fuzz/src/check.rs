//! Step invariants, checked from the outside against a world's public state.
//!
//! After every [`World::step`]:
//! - the particle count and the fluid count are unchanged, and `report.fluid` says so;
//! - `report.non_finite` and `report.first_non_finite` equal a recount over position,
//!   velocity, density, pressure (and energy when on), plus one for an overflowing kinetic
//!   energy or largest speed; and when the report says 0, every value of the saved [`State`]
//!   (accelerations and rates included) is finite: nothing non-finite goes unreported;
//! - `report.out_of_domain` equals the number of particles the grid cannot bin, and a particle
//!   clearly outside the domain box (non-periodic axes) is among them; one clearly inside is not;
//! - `report.penetrations` and `report.nonpositive_density` equal a recount;
//! - nothing is dropped: every fluid particle moved by exactly `x + dt v` (wrapped on periodic
//!   axes) with `v` its new velocity (plus the transport velocity's shift `ṽ - v` when on; plus
//!   the δ⁺ shift `δr` when on), and (without XSPH) that velocity is exactly the old one
//!   plus `kdt a`; a fluid particle that was out of the domain felt the body force only; wall
//!   particles did not move and kept their velocity;
//! - on a periodic axis, a particle that was inside and moved less than half a period is
//!   inside after the wrap.

use std::sync::OnceLock;

use wcsph_core::grid::{Grid, NO_CELL};
use wcsph_core::{CollisionForm, Kind, Real, State, StepReport, WallModel, World};

/// Checks for bugs that are reported and not fixed yet are off unless the environment sets
/// `WCSPH_FUZZ_KNOWN_BUGS=1`, so that a campaign is not stopped by the same known crash over
/// and over; each such gate names the `#[ignore]`d regression test of its bug. None is open
/// now. Fixed, with their gates removed (`tests/tests/issue_*.rs`): the periodic wrap landing on
/// or, by the binning's test, past the upper bound; barriers compared unrounded with `f32`
/// positions; the case parser's overlap-cell overflow and its O(N²) search on huge domains;
/// `push_*` and `configure` accepting values that overflow `R`.
pub fn known_bugs() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var("WCSPH_FUZZ_KNOWN_BUGS").is_ok_and(|v| v == "1"))
}

/// What a step needs to be checked against: the state before it.
pub struct Before<R> {
    /// Positions.
    pub x: Vec<R>,
    /// Positions.
    pub y: Vec<R>,
    /// Half-step velocities.
    pub vx: Vec<R>,
    /// Half-step velocities.
    pub vy: Vec<R>,
    /// Binned by the grid at the start of the step.
    pub binned: Vec<bool>,
    /// Fluid particles.
    pub fluid: u32,
}

/// The grid a configured world uses (the same construction as `World::configure`).
pub fn grid_of<R: Real, const N: usize, const C: usize, const A: usize>(
    w: &World<R, N, C, A>,
) -> Grid<R> {
    let p = w.params();
    match Grid::new(&p.domain, p.support()) {
        Ok(g) => g,
        Err(e) => panic!("configured world whose grid cannot be built: {e:?}"),
    }
}

/// Records the state before a step.
pub fn before<R: Real, const N: usize, const C: usize, const A: usize>(
    w: &World<R, N, C, A>,
    g: &Grid<R>,
) -> Before<R> {
    Before {
        x: w.x().to_vec(),
        y: w.y().to_vec(),
        vx: w.vx().to_vec(),
        vy: w.vy().to_vec(),
        binned: w
            .x()
            .iter()
            .zip(w.y())
            .map(|(&x, &y)| g.cell_of(x, y) != NO_CELL)
            .collect(),
        fluid: w.kinds().iter().filter(|k| **k == Kind::Fluid).count() as u32,
    }
}

fn same<R: Real>(a: R, b: R) -> bool {
    a.digest_bits() == b.digest_bits()
}

fn inside_axis<R: Real>(g: &Grid<R>, v: R, a: usize) -> bool {
    let rel = v - g.origin()[a];
    rel >= R::ZERO && rel < g.extent(a)
}

/// Every value of a saved state is finite.
pub fn state_finite<R: Real>(s: &State<'_, R>) -> bool {
    [
        s.x, s.y, s.vx, s.vy, s.rho, s.drho, s.ax, s.ay, s.u, s.du, s.mass,
    ]
    .iter()
    .all(|a| a.iter().all(|v| v.is_finite()))
}

/// Checks one step's report and state against the state before it (see the module doc).
pub fn check_step<R: Real, const N: usize, const C: usize, const A: usize>(
    w: &World<R, N, C, A>,
    g: &Grid<R>,
    b: &Before<R>,
    r: &StepReport,
) -> Result<(), String> {
    let n = w.len();
    let p = *w.params();
    if n != b.x.len() {
        return Err(format!("particle count changed: {} -> {n}", b.x.len()));
    }
    let kinds = w.kinds();
    let (x, y, vx, vy) = (w.x(), w.y(), w.vx(), w.vy());
    let (rho, pr, m, u) = (w.rho(), w.p(), w.mass(), w.energy());
    let (ax, ay) = w.acceleration();

    // --- counters
    let fluid = kinds.iter().filter(|k| **k == Kind::Fluid).count() as u32;
    if fluid != b.fluid || r.fluid != fluid {
        return Err(format!(
            "fluid count: before {}, now {fluid}, reported {}",
            b.fluid, r.fluid
        ));
    }
    let mut non_finite = 0u32;
    let mut first = None;
    let mut ke = R::ZERO;
    let mut vmax2 = R::ZERO;
    let half = R::from_f64(0.5);
    let mut out = 0u32;
    let mut pen = 0u32;
    let mut nonpos = 0u32;
    let bar = p.barriers;
    let per = p.domain.periodic;
    for i in 0..n {
        let vals = [x[i], y[i], vx[i], vy[i], rho[i], pr[i]];
        let bad = vals.iter().filter(|v| !v.is_finite()).count() as u32
            + u32::from(p.energy && !u[i].is_finite());
        non_finite += bad;
        if bad > 0 && first.is_none() {
            first = Some(i as u32);
        }
        if g.cell_of(x[i], y[i]) == NO_CELL {
            out += 1;
        }
        if kinds[i] != Kind::Fluid {
            continue;
        }
        let v2 = vx[i] * vx[i] + vy[i] * vy[i];
        vmax2 = vmax2.max(v2);
        ke += half * m[i] * v2;
        if !(rho[i].to_f64() > 0.0) {
            nonpos += 1;
        }
        let (xf, yf) = (x[i].to_f64(), y[i].to_f64());
        let mut is_pen = false;
        if let Some(cb) = bar.container {
            let outside = |v: f64, a: usize| !(per[a] || (v >= cb.min[a] && v <= cb.max[a]));
            is_pen |= outside(xf, 0) || outside(yf, 1);
        }
        for s in bar.solids.iter().flatten() {
            is_pen |= xf > s.min[0] && xf < s.max[0] && yf > s.min[1] && yf < s.max[1];
        }
        pen += u32::from(is_pen);
    }
    if !ke.to_f64().is_finite() || !vmax2.sqrt().to_f64().is_finite() {
        non_finite += 1;
    }
    let want = (non_finite, first, out, pen, nonpos);
    let got = (
        r.non_finite,
        r.first_non_finite,
        r.out_of_domain,
        r.penetrations,
        r.nonpositive_density,
    );
    if want != got {
        return Err(format!(
            "report (non_finite, first_non_finite, out_of_domain, penetrations, nonpositive_density) \
             = {got:?}, recount {want:?}"
        ));
    }
    if r.non_finite == 0 && !state_finite(&w.state()) {
        return Err("report says no non-finite value, but the saved state has one".into());
    }

    // --- the domain box, in f64 with a tolerance for the scalar type's rounding
    let bd = p.domain.bounds;
    for i in 0..n {
        let c = [x[i].to_f64(), y[i].to_f64()];
        if !(c[0].is_finite() && c[1].is_finite()) {
            continue;
        }
        let mut clearly_out = false;
        let mut clearly_in = true;
        for a in 0..2 {
            let len = bd.max[a] - bd.min[a];
            let tol = 1e-4 * len + 1e-6 * (bd.min[a].abs() + bd.max[a].abs());
            if c[a] < bd.min[a] - tol || c[a] >= bd.max[a] + tol {
                clearly_out |= !per[a];
                clearly_in = false;
            } else if c[a] < bd.min[a] + tol || c[a] >= bd.max[a] - tol {
                clearly_in = false;
            }
        }
        let binned = g.cell_of(x[i], y[i]) != NO_CELL;
        if clearly_out && binned {
            return Err(format!(
                "particle {i} at {c:?} is outside the domain {bd:?} but binned"
            ));
        }
        if clearly_in && !binned {
            return Err(format!(
                "particle {i} at {c:?} is inside the domain {bd:?} but not binned"
            ));
        }
    }

    // --- integration: nothing dropped, walls untouched
    let dt = R::from_f64(p.dt);
    let kdt = if w.step_count() == 1 {
        R::from_f64(0.5 * p.dt)
    } else {
        dt
    };
    let body = [
        R::ZERO + R::from_f64(p.body_force[0]),
        R::ZERO + R::from_f64(p.body_force[1]),
    ];
    // the collision's impulse form changes the velocity of fluid particles within its reach of a
    // wall particle (its range r0, the drift guard's min(2 r0, support)) at the evaluation's
    // positions, i.e. before the drift
    let impulse = match p.wall {
        WallModel::Collision { r0, form, .. } if form != CollisionForm::Literal => {
            let reach = (2.0 * r0).min(p.support());
            Some(reach * (1.0 + 1e-6) + 1e-12 * reach)
        }
        _ => None,
    };
    let walls_at_rest = (0..n).all(|j| kinds[j] != Kind::Wall || (b.vx[j] == R::ZERO && b.vy[j] == R::ZERO));
    let near_wall = |i: usize| {
        let reach = impulse.unwrap_or(0.0);
        (0..n).any(|j| {
            if kinds[j] != Kind::Wall {
                return false;
            }
            let mut d = [b.x[i].to_f64() - b.x[j].to_f64(), b.y[i].to_f64() - b.y[j].to_f64()];
            for (a, da) in d.iter_mut().enumerate() {
                if per[a] {
                    let len = g.extent(a).to_f64();
                    *da -= len * (*da / len).round();
                }
            }
            d[0].hypot(d[1]) <= reach
        })
    };
    for i in 0..n {
        if kinds[i] != Kind::Fluid {
            if !(same(x[i], b.x[i])
                && same(y[i], b.y[i])
                && same(vx[i], b.vx[i])
                && same(vy[i], b.vy[i]))
            {
                return Err(format!("wall particle {i} moved or changed velocity"));
            }
            continue;
        }
        // with the transport velocity the drift adds its shift `ṽ - v`
        let (tvx, tvy) = w.transport_shift();
        let (sx, sy) = match (tvx.get(i), tvy.get(i)) {
            (Some(&a), Some(&b)) => (vx[i] + a, vy[i] + b),
            _ => (vx[i], vy[i]),
        };
        // with shifting the drift adds `δr` after `x + dt v`
        let (shx, shy) = w.shift();
        let (xe, ye) = match (shx.get(i), shy.get(i)) {
            (Some(&a), Some(&b2)) => (b.x[i] + dt * sx + a, b.y[i] + dt * sy + b2),
            _ => (b.x[i] + dt * sx, b.y[i] + dt * sy),
        };
        let xe = g.wrap(xe, 0);
        let ye = g.wrap(ye, 1);
        if !(same(x[i], xe) && same(y[i], ye)) {
            return Err(format!(
                "fluid particle {i} at ({:?}, {:?}), expected ({xe:?}, {ye:?}) from x + dt v",
                x[i], y[i]
            ));
        }
        if p.xsph == 0.0 {
            let (vxe, vye) = (b.vx[i] + kdt * ax[i], b.vy[i] + kdt * ay[i]);
            if impulse.is_none() || !near_wall(i) {
                if !(same(vx[i], vxe) && same(vy[i], vye)) {
                    return Err(format!("fluid particle {i}: velocity is not v + kdt a"));
                }
            } else if walls_at_rest {
                // the impulse is a contraction toward the walls' velocity (0 here) and the drift
                // guard only takes away normal approach speed: the speed cannot grow
                let (s0, s1) = (
                    (vxe.to_f64()).hypot(vye.to_f64()),
                    (vx[i].to_f64()).hypot(vy[i].to_f64()),
                );
                if s0.is_finite() && !(s1 <= s0 * (1.0 + 1e-4) + 1e-30) {
                    return Err(format!(
                        "fluid particle {i}: the collision impulse raised the speed from {s0:e} to {s1:e}"
                    ));
                }
            }
        }
        if !b.binned[i] && !(same(ax[i], body[0]) && same(ay[i], body[1])) {
            return Err(format!(
                "fluid particle {i} was out of the domain but felt ({:?}, {:?}), not the body force",
                ax[i], ay[i]
            ));
        }
        for a in 0..2 {
            if !per[a] {
                continue;
            }
            let (old, new, v) = if a == 0 {
                (b.x[i], x[i], vx[i])
            } else {
                (b.y[i], y[i], vy[i])
            };
            let moved = (dt * v).abs();
            if inside_axis(g, old, a) && moved < half * g.extent(a) && !inside_axis(g, new, a) {
                return Err(format!(
                    "periodic axis {a}: fluid particle {i} went from {old:?} to {new:?} (moved {moved:?}) \
                     and the wrap left it outside [{:?}, {:?} + {:?})",
                    g.origin()[a],
                    g.origin()[a],
                    g.extent(a)
                ));
            }
        }
    }
    Ok(())
}

/// Steps `w` once and checks the step; panics with the failure (the fuzzer's crash).
pub fn step_checked<R: Real, const N: usize, const C: usize, const A: usize>(
    w: &mut World<R, N, C, A>,
    g: &Grid<R>,
) -> StepReport {
    let b = before(w, g);
    let r = match w.step() {
        Ok(r) => r,
        Err(e) => panic!("step of a configured world failed: {e}"),
    };
    if let Err(e) = check_step(w, g, &b, &r) {
        panic!("step {}: {e}\nreport: {r:?}", r.step);
    }
    r
}
