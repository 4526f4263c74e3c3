//! Grid reference solvers.
//!
//! Incompressible Navier–Stokes solutions on uniform grids, to validate the SPH runs against:
//!
//! * [`cavity`]: the lid-driven square cavity (stream function–vorticity, second order).
//! * [`channel`]: the periodic channel with a square obstacle, and the open channel of
//!   Sohankar et al. (lattice Boltzmann, TRT).
//!
//! The pieces a second geometry (e.g. a periodic channel with an obstacle) would share live in
//! their own modules: [`poisson`] (fast direct Poisson solve), `transport` (node fields,
//! central-difference velocity and vorticity-transport stencils, stable time step, SSP-RK3
//! integrator, and the `Closure` hook through which a geometry sets its boundary conditions) and
//! `fft` (batched FFT and sine transforms).
#![warn(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

pub mod cavity;
pub mod channel;
mod fft;
pub mod poisson;
mod transport;
