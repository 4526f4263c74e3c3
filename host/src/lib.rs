//! The wcsph host: case files, the run loop, output, and reference solvers for the
//! `wcsph-core` kernel.

pub mod backends;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod cli;
pub mod compare;
pub mod cylinder;
pub mod dambreak;
pub mod envelope;
pub mod info;
pub mod output;
pub mod paper;
pub mod perf;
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
