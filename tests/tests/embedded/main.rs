//! The embedded builds: no_std targets, firmware sizes, the QEMU runs.

mod embedded;
mod no_std_targets;
