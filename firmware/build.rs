//! Writes `memory.x` for the board the target selects and passes the linker script.
//!
//! | target | feature | QEMU machine | FLASH | RAM |
//! |---|---|---|---|---|
//! | thumbv7em-none-eabihf | – | mps2-an386 (Cortex-M4F) | 4 MiB at 0x0 | 4 MiB at 0x2000_0000 |
//! | thumbv6m-none-eabi | – | microbit (Cortex-M0, nRF51) | 256 KiB at 0x0 | 16 KiB at 0x2000_0000 |
//! | thumbv6m-none-eabi | `an385` | mps2-an385 (Cortex-M3, runs v6m code) | 4 MiB at 0x0 | 4 MiB at 0x2000_0000 |
//!
//! The link arguments are emitted here, not in `.cargo/config.toml`: config is found from the
//! working directory, so `cargo build --manifest-path firmware/Cargo.toml` from elsewhere would
//! drop the linker script and link an empty image (TOOLING.md §2).

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(wcsph_board, values(\"an386\", \"microbit\", \"an385\"))");
    println!("cargo:rerun-if-changed=build.rs");
    let target = env::var("TARGET").unwrap_or_default();
    let an385 = env::var_os("CARGO_FEATURE_AN385").is_some();
    let (board, flash, ram) = if target.starts_with("thumbv7em") {
        ("an386", "4M", "4M")
    } else if target.starts_with("thumbv6m") {
        if an385 {
            ("an385", "4M", "4M")
        } else {
            ("microbit", "256K", "16K")
        }
    } else {
        // host `cargo check` and the like: nothing to link
        return;
    };
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    let memory = format!(
        "/* {board} (written by build.rs) */\n\
         MEMORY\n{{\n  FLASH : ORIGIN = 0x00000000, LENGTH = {flash}\n  \
         RAM : ORIGIN = 0x20000000, LENGTH = {ram}\n}}\n"
    );
    if let Err(e) = fs::write(out.join("memory.x"), memory) {
        println!("cargo::error=cannot write memory.x: {e}");
        return;
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=--nmagic");
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rustc-cfg=wcsph_board=\"{board}\"");
    println!("cargo:rustc-env=WCSPH_BOARD={board}");
}
