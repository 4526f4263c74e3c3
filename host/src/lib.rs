//! The wcsph host: case files, the run loop, output, and reference solvers for the
//! `wcsph-core` kernel.

// `!(a > b)` is how the host rejects NaN along with the out-of-range values (as the core does)
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// sample lists are tuples of numbers, plainer than a type per call site
#![allow(clippy::type_complexity)]

pub mod backends;
pub mod analysis;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod cli;
pub mod compare;
pub mod cylinder;
pub mod dambreak;
pub mod engine;
pub mod envelope;
pub mod info;
pub mod output;
pub mod paper;
pub mod perf;
pub mod plot;
pub mod probe;
pub mod reference;
pub mod refine;
pub mod reference_cli;
pub mod run;
pub mod scene;
pub mod sim;
pub mod stability;
pub mod sweep;
pub mod validate;
pub mod walls;
