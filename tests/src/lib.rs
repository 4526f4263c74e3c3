//! Shared helpers for the cross-check tests.

use std::path::PathBuf;

/// Path of a file in the repository.
pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// Path of a file in `../shared/reference` (read-only).
pub fn reference(rel: &str) -> PathBuf {
    repo("../shared/reference").join(rel)
}
