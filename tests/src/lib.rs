//! Shared helpers for the cross-check tests.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// Path of a file in the repository.
pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// Path of a file in `../shared/reference` (read-only).
pub fn reference(rel: &str) -> PathBuf {
    repo("../shared/reference").join(rel)
}

/// The `wcsph` binary, built once per test process from the current sources.
///
/// Cargo builds a package's own binaries for its integration tests, but not another package's,
/// so the tests here build `wcsph` themselves (in the optimised test profile, sharing the test
/// build's compiled dependencies) instead of trusting whatever binary a previous build left.
pub fn wcsph_bin() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let root = repo("");
        let status = Command::new(env!("CARGO"))
            .args(["build", "-p", "wcsph", "--bin", "wcsph", "--profile", "test"])
            .current_dir(&root)
            .status()
            .expect("cargo runs");
        assert!(status.success(), "building the wcsph binary failed");
        let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
        target.join("debug").join(format!("wcsph{}", std::env::consts::EXE_SUFFIX))
    })
    .clone()
}

/// An `assert_cmd` command for the freshly built `wcsph`.
pub fn wcsph() -> assert_cmd::Command {
    assert_cmd::Command::new(wcsph_bin())
}
