//! Bare-metal runner of wcsph-core for QEMU's Cortex-M machines.
//!
//! Builds the paper cavity from [`wcsph_core::scenes`] in a static world sized for the board,
//! steps it [`STEPS`] times and prints one line over semihosting:
//!
//! ```text
//! wcsph board=an386 backend=f32 per_side=40 n=1760 steps=20 digest=… ke=… ke_bits=… world_bytes=… stack_used=…
//! ```
//!
//! then exits with code 0. A refused scene or a failed step prints `wcsph error: …` on stderr
//! and exits with 2; a panic prints its message and exits with 101 (the `semihosting`
//! crate's panic handler), so a broken guest never hangs QEMU.
//!
//! Boards (chosen by build.rs from the target): `an386` (thumbv7em-none-eabihf, mps2-an386,
//! Cortex-M4F, 4 MiB RAM) and `an385` (thumbv6m-none-eabi with feature `an385`, mps2-an385)
//! run the paper's 40 × 40 cavity; `microbit` (thumbv6m-none-eabi, Cortex-M0, 16 KiB RAM)
//! runs an 8 × 8 one. `WCSPH_STEPS=N` at build time changes the step count.
//!
//! Feature `fixed`: the world computes in I32F32 fixed point ([`wcsph_core::real::Fix`], no
//! floating point in the step at all) on the cavity scaled to natural units; the line then says
//! `backend=fixed` and its digest equals the host's `Fix` run of `cases/cavity_paper.toml`
//! scaled by `Units::natural`.
#![no_std]
#![no_main]

use cortex_m as _; // the critical-section implementation singleton! needs
use cortex_m_rt::entry;
use semihosting::{eprintln, println, process};
use wcsph_core::scenes::{self, PAPER_COLLISION};
use wcsph_core::World;

/// Board name, from build.rs.
const BOARD: &str = env!("WCSPH_BOARD");

/// Fluid particles per side of the cavity.
#[cfg(any(wcsph_board = "an386", wcsph_board = "an385"))]
pub const PER_SIDE: u32 = scenes::PAPER_PER_SIDE;
/// Fluid particles per side of the cavity (16 KiB of RAM).
#[cfg(wcsph_board = "microbit")]
pub const PER_SIDE: u32 = 8;

/// Particle capacity: exactly the scene.
const N: usize = scenes::paper_cavity_len(PER_SIDE);
/// Grid cell slots: exactly what the scene's grid needs.
const C: usize = scenes::paper_cavity_cells(PER_SIDE);

/// Steps to run: 20, or `WCSPH_STEPS` at build time.
pub const STEPS: u32 = match option_env!("WCSPH_STEPS") {
    Some(s) => parse_u32(s),
    None => 20,
};

/// A decimal `u32` at compile time (a bad value fails the build).
const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    assert!(!b.is_empty(), "WCSPH_STEPS is empty");
    let mut v: u32 = 0;
    let mut i = 0;
    while i < b.len() {
        assert!(
            b[i].is_ascii_digit(),
            "WCSPH_STEPS must be a decimal number"
        );
        v = v * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    v
}

/// The scalar the world computes in: f32, or I32F32 fixed point with feature `fixed`.
#[cfg(not(feature = "fixed"))]
type Scalar = f32;
/// The scalar the world computes in: f32, or I32F32 fixed point with feature `fixed`.
#[cfg(feature = "fixed")]
type Scalar = wcsph_core::real::Fix;

/// Backend name the firmware prints (`backend=`).
const BACKEND: &str = if cfg!(feature = "fixed") {
    "fixed"
} else {
    "f32"
};

/// No auxiliary arrays, and no cell-order copy of the positions (`S = 0`): the scans read the
/// positions through the cell index (the same bits), and the world keeps its RAM.
type Cavity = World<Scalar, N, C, 0, 0>;

/// Builds the cavity: in SI units for f32 (as `cases/cavity_paper.toml`), in natural units for
/// fixed point (lengths in h, velocities in U, masses in ρ0 h², as `wcsph backends` runs it).
fn build(world: &mut Cavity) -> Result<(), wcsph_core::WorldError> {
    if cfg!(feature = "fixed") {
        scenes::build_paper_cavity_natural(world, PER_SIDE, PAPER_COLLISION)
    } else {
        scenes::build_paper_cavity(world, PER_SIDE, PAPER_COLLISION)
    }
}

#[entry]
fn main() -> ! {
    // The world lives in a `.bss` static that `singleton!` hands out once as `&'static mut`.
    let Some(world) = cortex_m::singleton!(WORLD: Cavity = Cavity::new()) else {
        fail("the world was already taken")
    };
    if let Err(e) = build(world) {
        fail(e)
    }
    let mut ke = 0.0f64;
    for _ in 0..STEPS {
        match world.step() {
            Ok(report) => {
                if report.non_finite > 0 {
                    fail("non-finite values in the state")
                }
                ke = report.kinetic_energy;
            }
            Err(e) => fail(e),
        }
    }
    println!(
        "wcsph board={BOARD} backend={BACKEND} per_side={PER_SIDE} n={} steps={} digest={:016x} ke={:e} \
         ke_bits={:016x} world_bytes={} stack_used={}",
        world.len(),
        world.step_count(),
        world.digest(),
        ke,
        ke.to_bits(),
        Cavity::static_bytes(),
        stack_used(),
    );
    process::exit(0)
}

fn fail(e: impl core::fmt::Display) -> ! {
    eprintln!("wcsph error: {e}");
    process::exit(2)
}

/// Bytes of stack used so far: cortex-m-rt's `paint-stack` fills `[_stack_end, _stack_start)`
/// (all RAM above the statics) with [`cortex_m_rt::STACK_PAINT_VALUE`] at reset; the stack grows
/// down from `_stack_start`, so the lowest word that lost the paint marks its deepest point.
fn stack_used() -> usize {
    extern "C" {
        static _stack_end: u32;
        static _stack_start: u32;
    }
    let lo = core::ptr::addr_of!(_stack_end) as usize;
    let hi = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = lo;
    while p < hi {
        // SAFETY: `p` is word-aligned (both symbols are, the linker script asserts it) and in
        // `[_stack_end, _stack_start)`, which is RAM the program owns and nothing else maps;
        // a volatile read of a `u32` there has no side effect.
        #[allow(unsafe_code)]
        let word = unsafe { core::ptr::read_volatile(p as *const u32) };
        if word != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        p += 4;
    }
    hi - p
}
