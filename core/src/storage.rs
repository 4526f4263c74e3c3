//! Where a world keeps its arrays: fixed-size arrays ([`Fixed`], compile-time capacities, no
//! allocation, a `static` on a microcontroller) or, with the `alloc` feature, boxed slices sized
//! when the world is made ([`Heap`], for hosts: a world of exactly the scene's size, of any size).
//!
//! The step reads and writes the arrays only as slices, so both give the same bits.

use core::ops::{Deref, DerefMut};
use core::sync::atomic::AtomicU32;

use crate::particle::Kind;
use crate::real::Real;

/// A world's storage: one buffer type per capacity class. Every buffer derefs to a slice whose
/// length is the class's capacity.
pub trait Storage {
    /// Per particle slot (capacity `N`).
    type Slots<T: Copy>: Deref<Target = [T]> + DerefMut;
    /// The auxiliary arrays (capacity `A`: energy, XSPH, measured walls, the wall state).
    type Aux<T: Copy>: Deref<Target = [T]> + DerefMut;
    /// The cell-order copy of the positions and each particle's cell (capacity `S`).
    type Copy<T: Copy>: Deref<Target = [T]> + DerefMut;
    /// The strain rates of the stress viscosity (capacity `E`).
    type Strain<T: Copy>: Deref<Target = [T]> + DerefMut;
    /// The cell start indices (capacity `C`).
    type Cells: Deref<Target = [u32]> + DerefMut;
    /// The pair list shared by a step's pair passes ([`Capacity::pairs`]; none in a
    /// [`Fixed`] world). Atomic slots, written with plain (relaxed) stores: each particle fills
    /// its own row in the first pass that reads it, from whichever thread runs that particle.
    type List: Deref<Target = [AtomicU32]> + DerefMut;
    /// Does the storage live outside the world value (its bytes are not in `size_of`)?
    const HEAP: bool;
}

/// A fixed-size array that derefs to a slice (the buffers of [`Fixed`]).
#[derive(Clone, Copy, Debug)]
pub struct Arr<T, const K: usize>(pub [T; K]);

impl<T, const K: usize> Deref for Arr<T, K> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        &self.0
    }
}

impl<T, const K: usize> DerefMut for Arr<T, K> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.0
    }
}

/// Compile-time capacities in arrays inside the world: `N` particles, `C` cell slots, `A`
/// auxiliary slots, `S` slots of the cell-order copy, `E` slots of the strain rates.
/// Allocates nothing.
#[derive(Clone, Copy, Debug)]
pub struct Fixed<const N: usize, const C: usize, const A: usize, const S: usize, const E: usize>;

impl<const N: usize, const C: usize, const A: usize, const S: usize, const E: usize> Storage for Fixed<N, C, A, S, E> {
    type Slots<T: Copy> = Arr<T, N>;
    type Aux<T: Copy> = Arr<T, A>;
    type Copy<T: Copy> = Arr<T, S>;
    type Strain<T: Copy> = Arr<T, E>;
    type Cells = Arr<u32, C>;
    type List = Arr<AtomicU32, 0>;
    const HEAP: bool = false;
}

/// Run-time capacities in boxed slices, allocated once when the world is made
/// ([`crate::world::WorldIn::with_capacity`]); the step allocates nothing.
#[cfg(feature = "alloc")]
#[derive(Clone, Copy, Debug)]
pub struct Heap;

#[cfg(feature = "alloc")]
impl Storage for Heap {
    type Slots<T: Copy> = alloc::boxed::Box<[T]>;
    type Aux<T: Copy> = alloc::boxed::Box<[T]>;
    type Copy<T: Copy> = alloc::boxed::Box<[T]>;
    type Strain<T: Copy> = alloc::boxed::Box<[T]>;
    type Cells = alloc::boxed::Box<[u32]>;
    type List = alloc::boxed::Box<[AtomicU32]>;
    const HEAP: bool = true;
}

/// The capacities of a [`Heap`] world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Particle slots.
    pub particles: usize,
    /// Grid cell slots (the grid's cells + 1, [`crate::Params::grid_cells`]).
    pub cells: usize,
    /// Auxiliary slots: 0, or at least the particle count for a scene that needs them.
    pub aux: usize,
    /// Slots of the cell-order copy of the positions: 0, or at least the particle count.
    pub copy: usize,
    /// Slots of the strain rates: 0, or at least the particle count for a scene with the stress
    /// viscosity ([`crate::Params::needs_strain`]).
    pub strain: usize,
    /// Pairs kept per particle in the pair list of a step with more than one batched pair pass
    /// for a kind of particle (the wall state, the shift, the strain rates, the forces): the
    /// first pass that scans a particle fills its row and the later ones read it (4 B per pair
    /// and 4 for the count): 0 for none. A particle with more pairs is scanned by every pass,
    /// as without the list; the results are the same bits either way.
    pub pairs: usize,
}

impl Capacity {
    /// Bytes of the buffers of a world of scalar `R` with these capacities.
    pub const fn buffer_bytes<R: Real>(&self) -> usize {
        let r = core::mem::size_of::<R>();
        self.particles * (SLOT_ARRAYS * r + core::mem::size_of::<Kind>() + 4)
            + self.aux * AUX_ARRAYS * r
            + self.copy * (2 * r + 4)
            + self.strain * STRAIN_ARRAYS * r
            + self.cells * 4
            + self.list_len() * 4
    }

    /// Length of the pair list: a row of `pairs + 1` slots per particle, or 0.
    pub const fn list_len(&self) -> usize {
        if self.pairs == 0 {
            0
        } else {
            self.particles * (self.pairs + 1)
        }
    }
}

/// Scalar arrays per particle slot.
pub const SLOT_ARRAYS: usize = 13;
/// Scalar arrays per strain-rate slot.
pub const STRAIN_ARRAYS: usize = 3;
/// Scalar arrays per auxiliary slot.
pub const AUX_ARRAYS: usize = 18;

#[cfg(feature = "alloc")]
pub(crate) fn boxed<T: Copy>(len: usize, v: T) -> Result<alloc::boxed::Box<[T]>, usize> {
    let mut b = alloc::vec::Vec::new();
    b.try_reserve_exact(len).map_err(|_| len.saturating_mul(core::mem::size_of::<T>()))?;
    b.resize(len, v);
    Ok(b.into_boxed_slice())
}

/// [`boxed`] for the pair list's atomic slots, all 0.
#[cfg(feature = "alloc")]
pub(crate) fn boxed_atomic(len: usize) -> Result<alloc::boxed::Box<[AtomicU32]>, usize> {
    let mut b = alloc::vec::Vec::new();
    b.try_reserve_exact(len).map_err(|_| len.saturating_mul(core::mem::size_of::<AtomicU32>()))?;
    b.resize_with(len, || AtomicU32::new(0));
    Ok(b.into_boxed_slice())
}
