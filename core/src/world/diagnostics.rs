//! What a step reports: the time-step limits, penetrations, density range and the measured wall force.

use super::{EvalSummary, WorldIn};
use crate::storage::Storage;
use crate::exec::Serial;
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

    pub(super) fn diagnose(&self, eval: &EvalSummary<R>) -> StepReport {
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
            rho_min: f64::INFINITY,
            rho_max: f64::NEG_INFINITY,
            ..StepReport::default()
        };
        let mut ke = R::ZERO;
        let mut vmax2 = R::ZERO;
        let mut occupancy = 0u32;
        let cells = self.grid.cells();
        for c in 0..cells {
            occupancy = occupancy.max(self.start[c + 1] - self.start[c]);
        }
        r.max_cell_occupancy = occupancy;
        let half = R::from_f64(0.5);
        for i in 0..n {
            let vals = [
                self.x[i],
                self.y[i],
                self.vx[i],
                self.vy[i],
                self.rho[i],
                self.p[i],
            ];
            let bad = vals.iter().filter(|v| !v.is_finite()).count() as u32
                + u32::from(self.params.energy && !self.u[i].is_finite());
            // (energy on implies the auxiliary arrays hold n values)
            r.non_finite += bad;
            if bad > 0 && r.first_non_finite.is_none() {
                r.first_non_finite = Some(i as u32);
            }
            if self.grid.cell_of(self.x[i], self.y[i]) == NO_CELL {
                r.out_of_domain += 1;
            }
            if self.kind[i] != Kind::Fluid {
                continue;
            }
            r.fluid += 1;
            let v2 = self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i];
            vmax2 = vmax2.max(v2);
            ke += half * self.m[i] * v2;
            let rho = self.rho[i].to_f64();
            if rho.is_nan() || rho <= 0.0 {
                r.nonpositive_density += 1;
            }
            r.rho_min = r.rho_min.min(rho);
            r.rho_max = r.rho_max.max(rho);
            if b.penetrated(periodic, self.x[i].to_f64(), self.y[i].to_f64()) {
                r.penetrations += 1;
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
