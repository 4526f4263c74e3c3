//! The core builds for the microcontroller targets (no std in their sysroots, so a successful
//! build shows nothing links std). `.ci/run` installs the targets with rustup.

use std::process::Command;

fn build(target: &str) {
    let root = wcsph_tests::repo("");
    let status = Command::new(env!("CARGO"))
        .args(["build", "-p", "wcsph-core", "--release", "--target", target])
        .env("CARGO_TARGET_DIR", root.join("target/no-std"))
        .current_dir(&root)
        .status()
        .expect("cargo runs");
    assert!(status.success(), "wcsph-core does not build for {target} (is the target installed? rustup target add {target})");
}

#[test]
fn core_builds_for_thumbv6m() {
    build("thumbv6m-none-eabi");
}

#[test]
fn core_builds_for_thumbv7em() {
    build("thumbv7em-none-eabihf");
}
