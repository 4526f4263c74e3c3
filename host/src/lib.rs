//! The wcsph host: case files, the run loop, output, and reference solvers for the
//! `wcsph-core` kernel.

pub mod case;
pub mod reference;
pub mod scene;
