//! Determinism: bit-identical runs across repeats, thread counts, cell orders, checkpoints and scalar backends.

mod backends;
mod cell_order;
mod checkpoint;
mod determinism;
mod threads;
