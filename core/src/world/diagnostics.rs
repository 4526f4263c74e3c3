//! What a step reports: the time-step limits, penetrations, density range and the measured wall force.

use super::{EvalSummary, WorldIn};
use crate::storage::Storage;
use crate::exec::{self, Executor, Serial, Stat};
use crate::grid::NO_CELL;
use crate::error::WorldError;
use crate::particle::Kind;
use crate::real::Real;
use crate::report::{DtLimits, StepReport};

impl<R: Real, St: Storage> WorldIn<R, St> {
    /// Evaluates the rates at the current state without advancing it and returns the time-step
    /// limits they imply (for checking a time step before a run). Only valid before the first
    /// step; afterwards it returns the limits of the last step's report.
    pub fn initial_limits(&mut self) -> Result<DtLimits, WorldError> {
        if !self.configured {
            return Err(WorldError::NotConfigured);
        }
        let summary = self.evaluate(&Serial);
        Ok(self.limits(summary.vmax, summary.amax))
    }

    pub(super) fn limits(&self, vmax: R, amax: R) -> DtLimits {
        let h = self.params.h;
        let vmax = vmax.to_f64();
        let amax = amax.to_f64();
        DtLimits {
            cfl: 0.25 * h / (self.params.c + vmax),
            viscous: if self.params.nu > 0.0 {
                0.125 * h * h / self.params.nu
            } else {
                f64::INFINITY
            },
            force: if amax > 0.0 {
                0.25 * libm::sqrt(h / amax)
            } else {
                f64::INFINITY
            },
        }
    }

    pub(super) fn diagnose<E: Executor>(&self, exec: &E, eval: &EvalSummary<R>) -> StepReport {
        let n = self.n;
        let b = &self.params.barriers;
        let periodic = self.params.domain.periodic;
        let mut r = StepReport {
            step: self.step,
            time: self.time(),
            max_neighbours: eval.max_neighbours,
            coincident_pairs: eval.coincident,
            pairs: eval.pairs,
            wall_force: eval.wall_force,
            limits: self.limits(eval.vmax, eval.amax),
            ..StepReport::default()
        };
        let mut occupancy = 0u32;
        let cells = self.grid.cells();
        for c in 0..cells {
            occupancy = occupancy.max(self.start[c + 1] - self.start[c]);
        }
        r.max_cell_occupancy = occupancy;
        // counts, extremes and the first bad index over the executor's split (all exact
        // whatever the order); the kinetic energy, a sum, serially in index order below
        let energy = self.params.energy;
        let (grid, kind) = (&self.grid, &self.kind[..n]);
        let (x, y, vx, vy, rho, p, u) = (&self.x[..n], &self.y[..n], &self.vx[..n], &self.vy[..n], &self.rho[..n], &self.p[..n], &self.u[..]);
        let scan: Scan<R> = exec::fill(exec, 0, (), n, &|i| {
            let mut s: Scan<R> = Scan::default();
            let vals = [x[i], y[i], vx[i], vy[i], rho[i], p[i]];
            // (energy on implies the auxiliary arrays hold n values)
            let bad = vals.iter().filter(|v| !v.is_finite()).count() as u32 + u32::from(energy && !u[i].is_finite());
            s.non_finite = bad;
            if bad > 0 {
                s.first_non_finite = Some(i as u32);
            }
            s.out_of_domain = u32::from(grid.cell_of(x[i], y[i]) == NO_CELL);
            if kind[i] == Kind::Fluid {
                s.fluid = 1;
                s.vmax2 = s.vmax2.max(vx[i] * vx[i] + vy[i] * vy[i]);
                let rho = rho[i].to_f64();
                s.nonpositive_density = u32::from(rho.is_nan() || rho <= 0.0);
                s.rho_min = s.rho_min.min(rho);
                s.rho_max = s.rho_max.max(rho);
                s.penetrations = u32::from(b.penetrated(periodic, x[i].to_f64(), y[i].to_f64()));
            }
            ((), s)
        });
        r.non_finite = scan.non_finite;
        r.first_non_finite = scan.first_non_finite;
        r.out_of_domain = scan.out_of_domain;
        r.fluid = scan.fluid;
        r.nonpositive_density = scan.nonpositive_density;
        r.rho_min = scan.rho_min;
        r.rho_max = scan.rho_max;
        r.penetrations = scan.penetrations;
        let vmax2 = scan.vmax2;
        let half = R::from_f64(0.5);
        let mut ke = R::ZERO;
        for i in 0..n {
            if kind[i] == Kind::Fluid {
                let v2 = vx[i] * vx[i] + vy[i] * vy[i];
                ke += half * self.m[i] * v2;
            }
        }
        r.kinetic_energy = ke.to_f64();
        r.max_speed = vmax2.sqrt().to_f64();
        // finite velocities whose squares overflow: the state has blown up
        if !r.kinetic_energy.is_finite() || !r.max_speed.is_finite() {
            r.non_finite += 1;
        }
        if r.fluid == 0 {
            r.rho_min = 0.0;
            r.rho_max = 0.0;
        }
        r
    }
}

/// One stretch of particles' share of the step report ([`WorldIn::diagnose`]).
struct Scan<R> {
    non_finite: u32,
    first_non_finite: Option<u32>,
    out_of_domain: u32,
    fluid: u32,
    vmax2: R,
    nonpositive_density: u32,
    rho_min: f64,
    rho_max: f64,
    penetrations: u32,
}

impl<R: Real> Default for Scan<R> {
    fn default() -> Self {
        Self {
            non_finite: 0,
            first_non_finite: None,
            out_of_domain: 0,
            fluid: 0,
            vmax2: R::ZERO,
            nonpositive_density: 0,
            rho_min: f64::INFINITY,
            rho_max: f64::NEG_INFINITY,
            penetrations: 0,
        }
    }
}

impl<R: Real> Stat for Scan<R> {
    fn merge(self, o: Self) -> Self {
        Self {
            non_finite: self.non_finite + o.non_finite,
            first_non_finite: match (self.first_non_finite, o.first_non_finite) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            },
            out_of_domain: self.out_of_domain + o.out_of_domain,
            fluid: self.fluid + o.fluid,
            // squares are never negative and a NaN never enters (the max keeps its left side)
            vmax2: self.vmax2.max(o.vmax2),
            nonpositive_density: self.nonpositive_density + o.nonpositive_density,
            rho_min: self.rho_min.min(o.rho_min),
            rho_max: self.rho_max.max(o.rho_max),
            penetrations: self.penetrations + o.penetrations,
        }
    }
}
