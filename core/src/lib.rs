//! # wcsph-core
//!
//! A `no_std`, allocation-free weakly-compressible SPH kernel in 2-D, after Wang & Wang (2018),
//! *Modeling of the new boundary of reaction force based on particle collision in SPH*, with
//! both of its wall models: Lennard-Jones repulsion and the particle-collision reaction force.
//!
//! - [`World`] owns the particles in fixed-capacity structure-of-arrays storage
//!   (`World<R, N, C>`: scalar type, particles, grid cells); it can live in a `static`.
//! - [`Params`] describes a scene; [`World::configure`] validates it.
//! - [`World::step`] runs one leapfrog step and returns a [`StepReport`]; [`World::digest`]
//!   hashes the state bit for bit.
//!
//! The step, in order (see [`World::step`]): predict → bin particles → density → EOS → strain
//! rate → forces (pressure, viscous, body, wall model) → integrate → diagnostics.
//!
//! ## Non-finite values
//! The core never panics on a value. Inputs are checked where they enter
//! ([`World::configure`], `push_*`). During a run, non-finite values are counted at the end of
//! every step ([`StepReport::non_finite`], [`StepReport::first_non_finite`]); a particle whose
//! position is non-finite drops out of the grid and is counted as out of domain. Stopping the
//! run is the caller's decision.
//!
//! ## Determinism
//! Same scene, same build ⇒ the same bits after every step: particles are binned in index order,
//! cells scanned in a fixed stencil order, every sum is accumulated in that order, no fused
//! multiply-add is used, square roots are correctly rounded (libm, or with the `std` feature the
//! compiler's intrinsic: the same values), and integer powers are written out. The pair loops
//! compute their terms over SIMD-friendly lanes and sum them in pair order
//! (`batch`), with the bits of a one-pair-at-a-time loop.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;

mod batch;
pub mod digest;
pub mod error;
pub mod exec;
pub mod geometry;
pub mod grid;
pub mod kernel;
pub mod params;
pub mod particle;
pub mod real;
pub mod report;
pub mod scenes;
pub mod stages;
pub mod storage;
pub mod wall;
pub mod world;

pub use exec::{Executor, Serial, Stage};
/// The most particles a world's pair list can name ([`Capacity::pairs`]).
pub const LIST_SLOTS: usize = batch::LIST_MAX;
pub use kernel::KernelKind;
pub use error::{Param, ParamError};
pub use geometry::{Aabb, Domain};
pub use params::{
    Barriers, DensityMethod, DiffusionForm, Eos, Fringe, FringeProfile, Params, Shifting,
    Viscosity, WallSums, MAX_SOLIDS,
};
pub use real::Real;
pub use report::{DtLimits, StepReport};
pub use particle::Kind;
pub use wall::{CollisionForm, WallModel};
pub use error::{CapacityError, Resource, WorldError};
#[cfg(feature = "fixed")]
pub use world::LeanFixedWorld;
pub use world::{digest_state, LeanWorld, ParticleInit, State, World, WorldIn};
pub use storage::{Capacity, Fixed, Storage};
#[cfg(feature = "alloc")]
pub use storage::Heap;
