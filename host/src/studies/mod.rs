//! The studies: the paper's cases, validation, stability, the wall envelope, benchmarks and
//! sweeps. Each builds scenes ([`crate::scenes`]), runs them through the engine
//! ([`crate::engine`]) and analyses what they wrote ([`crate::analysis`]); the commands
//! ([`crate::cmd`]) call them and print.

pub mod backends;
pub mod bench;
pub mod cylinder;
pub mod dambreak;
pub mod envelope;
pub mod paper;
pub mod perf;
pub mod shard;
pub mod stability;
pub mod sweep;
pub mod validate;
