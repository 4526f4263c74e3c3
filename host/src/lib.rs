//! The wcsph host: case files, the run loop, output, and reference solvers for the
//! `wcsph-core` kernel.

// `!(a > b)` is how the host rejects NaN along with the out-of-range values (as the core does)
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// sample lists are tuples of numbers, plainer than a type per call site
#![allow(clippy::type_complexity)]

pub mod analysis;
pub mod cli;
pub mod cmd;
pub mod engine;
pub mod plot;
pub mod reference;
pub mod scenes;
pub mod studies;
