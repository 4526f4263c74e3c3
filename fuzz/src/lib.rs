//! Helpers shared by the wcsph fuzz targets (see `fuzz/README.md`).
//!
//! - [`num`]: turning fuzzer bytes into numbers that are mostly in a useful range and
//!   sometimes arbitrary bit patterns.
//! - [`check`]: the step invariants, checked against a world's state after every step: the
//!   report's counters recounted from the state, no unreported non-finite value, every
//!   particle still integrated (never dropped), walls untouched.
//! - [`walls`]: the `wall_penetration` target's input, decoded into the host's wall scenes
//!   (`wcsph::scenes::walls`, re-exported) and run with the step checks.

pub mod check;
pub mod num;
pub mod walls;
