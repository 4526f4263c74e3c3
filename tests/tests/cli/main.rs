//! The command line: runs, summaries, errors, sweeps and the perf benchmark's quick mode.

mod cli;
mod perf;
mod shard;
mod sweep;
