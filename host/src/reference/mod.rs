//! Grid reference solvers.
