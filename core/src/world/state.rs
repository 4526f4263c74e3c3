//! The state of a world: saved, restored and digested.

use super::{ParticleInit, State, WorldIn};
use crate::storage::Storage;
use crate::error::{CapacityError, Resource, WorldError};
use crate::params::Params;
use crate::real::Real;

impl<R: Real, St: Storage> WorldIn<R, St> {
    /// The state, for a checkpoint.
    pub fn state(&self) -> State<'_, R> {
        let n = self.n;
        State {
            step: self.step,
            kind: &self.kind[..n],
            x: &self.x[..n],
            y: &self.y[..n],
            vx: &self.vx[..n],
            vy: &self.vy[..n],
            rho: &self.rho[..n],
            drho: &self.drho[..n],
            ax: &self.ax[..n],
            ay: &self.ay[..n],
            u: &self.u[..self.na()],
            du: &self.du[..self.na()],
            mass: &self.m[..n],
        }
    }

    /// Configures the world with `params` and loads a saved state: the next step continues
    /// bit for bit as the saved world would have.
    pub fn restore(&mut self, params: &Params, s: &State<'_, R>) -> Result<(), WorldError> {
        let n = s.kind.len();
        let lens = [
            s.x.len(),
            s.y.len(),
            s.vx.len(),
            s.vy.len(),
            s.rho.len(),
            s.drho.len(),
            s.ax.len(),
            s.ay.len(),
            s.mass.len(),
        ];
        let aux_ok = |l: usize| l == n || l == 0;
        if lens.iter().any(|&l| l != n) || !aux_ok(s.u.len()) || s.u.len() != s.du.len() {
            return Err(WorldError::StateMismatch);
        }
        self.configure(params)?;
        if n > self.kind.len() {
            return Err(CapacityError {
                what: Resource::Particles,
                needed: n,
                capacity: self.kind.len(),
            }
            .into());
        }
        for i in 0..n {
            let init = ParticleInit {
                x: [s.x[i].to_f64(), s.y[i].to_f64()],
                v: [s.vx[i].to_f64(), s.vy[i].to_f64()],
                rho: self.params.rho0,
                mass: 1.0,
            };
            self.push(s.kind[i], &init)?;
            // exact values, not their f64 round trip
            self.x[i] = s.x[i];
            self.y[i] = s.y[i];
            self.vx[i] = s.vx[i];
            self.vy[i] = s.vy[i];
            self.vpx[i] = s.vx[i];
            self.vpy[i] = s.vy[i];
            self.rho[i] = s.rho[i];
            self.rhoe[i] = s.rho[i];
            self.drho[i] = s.drho[i];
            self.ax[i] = s.ax[i];
            self.ay[i] = s.ay[i];
            if self.aux() {
                self.u[i] = s.u.get(i).copied().unwrap_or(R::ZERO);
                self.du[i] = s.du.get(i).copied().unwrap_or(R::ZERO);
            }
            self.m[i] = s.mass[i];
            self.p[i] = self.consts.pressure(self.rhoe[i]);
        }
        self.step = s.step;
        Ok(())
    }

    /// FNV-1a (64 bit) over the step count and the bit patterns of every value the next step
    /// depends on: kind, position, half-step velocity, density, density rate, acceleration,
    /// energy and its rate, for every particle in index order. NaNs hash canonically.
    pub fn digest(&self) -> u64 {
        digest_state(&self.state())
    }
}

/// [`World::digest`] of a state (e.g. one gathered from the parts of a decomposed run): the
/// same hash for the same values in the same order. `u` and `du` may be empty (hashed as 0).
pub fn digest_state<R: Real>(s: &State<'_, R>) -> u64 {
    let mut h = crate::digest::Fnv1a::new();
    h.write_u64(s.step);
    h.write_u64(s.kind.len() as u64);
    for i in 0..s.kind.len() {
        h.write_u64(s.kind[i] as u64);
        // energy and its rate are hashed as 0 when the scene does not use them, so worlds
        // with and without auxiliary storage hash alike
        let (u, du) = match (s.u.get(i), s.du.get(i)) {
            (Some(&u), Some(&du)) => (u, du),
            _ => (R::ZERO, R::ZERO),
        };
        for v in [s.x[i], s.y[i], s.vx[i], s.vy[i], s.rho[i], s.drho[i], s.ax[i], s.ay[i], u, du] {
            h.write_u64(v.digest_bits());
        }
    }
    h.finish()
}
