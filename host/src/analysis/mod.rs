//! The analysis layer: what the commands compute from a run's outputs.

pub mod signal;
pub mod compare;
