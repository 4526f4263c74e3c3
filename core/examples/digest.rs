//! Prints the state digest of the paper cavity (`wcsph_core::scenes`) after N steps, using
//! only `wcsph-core`: the same program in a debug and a release build must print the same
//! line (`tests/tests/determinism/determinism.rs` builds it in debug and compares).
//!
//! ```text
//! cargo run -p wcsph-core --example digest -- [PER_SIDE] [STEPS] [f32|f64|micromath|fixed]
//! digest backend=f32 per_side=40 steps=20 n=1760 digest=… ke_bits=… profile=debug
//! ```
//!
//! `f32` and `f64` run the scene in SI units, as the firmware does; `fixed` (feature `fixed`)
//! and `micromath` (feature `micromath`) run it in natural units
//! ([`scenes::build_paper_cavity_natural`]), as `wcsph backends` and the fixed-point firmware do.
//! Exit code 2 on a bad argument or a refused scene, 3 on a non-finite state.

use std::process::ExitCode;

use wcsph_core::scenes::{self, PAPER_COLLISION};
use wcsph_core::{Real, World};

/// Capacity: the 40 × 40 cavity (1760 particles, 325 cell slots) and anything smaller.
const N: usize = scenes::paper_cavity_len(40);
const C: usize = scenes::paper_cavity_cells(40);

/// Digest, particle count and kinetic-energy bits after `steps`, or an error message.
fn run<R: Real>(per_side: u32, steps: u64, natural: bool) -> Result<(u64, usize, u64), String> {
    let mut w = Box::new(World::<R, N, C>::new());
    let built = if natural {
        scenes::build_paper_cavity_natural(&mut *w, per_side, PAPER_COLLISION)
    } else {
        scenes::build_paper_cavity(&mut *w, per_side, PAPER_COLLISION)
    };
    built.map_err(|e| e.to_string())?;
    let mut ke = 0.0f64;
    for _ in 0..steps {
        let r = w.step().map_err(|e| e.to_string())?;
        if r.non_finite > 0 {
            return Err(format!("non-finite state at step {}", r.step));
        }
        ke = r.kinetic_energy;
    }
    Ok((w.digest(), w.len(), ke.to_bits()))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let per_side: u32 = match args.first().map(|s| s.parse()) {
        None => 40,
        Some(Ok(v)) if (1..=40).contains(&v) => v,
        _ => {
            eprintln!("PER_SIDE must be 1 to 40");
            return ExitCode::from(2);
        }
    };
    let steps: u64 = match args.get(1).map(|s| s.parse()) {
        None => 20,
        Some(Ok(v)) => v,
        Some(Err(e)) => {
            eprintln!("STEPS: {e}");
            return ExitCode::from(2);
        }
    };
    let backend = args.get(2).cloned().unwrap_or_else(|| "f32".to_string());
    let name = backend.clone();
    let go = move || match name.as_str() {
        "f32" => run::<f32>(per_side, steps, false),
        "f64" => run::<f64>(per_side, steps, false),
        #[cfg(feature = "micromath")]
        "micromath" => run::<wcsph_core::real::Approx32>(per_side, steps, true),
        #[cfg(feature = "fixed")]
        "fixed" => run::<wcsph_core::real::Fix>(per_side, steps, true),
        other => Err(format!(
            "unknown backend {other:?} (f32, f64; micromath and fixed need the core features)"
        )),
    };
    // a debug build copies the world on the stack while building it: give it room
    let result = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(go)
        .map_err(|e| e.to_string())
        .and_then(|h| {
            h.join()
                .map_err(|_| "the world thread panicked".to_string())
        })
        .and_then(|r| r);
    match result {
        Ok((digest, n, ke_bits)) => {
            let profile = if cfg!(debug_assertions) {
                "debug"
            } else {
                "release"
            };
            println!(
                "digest backend={backend} per_side={per_side} steps={steps} n={n} \
                 digest={digest:016x} ke_bits={ke_bits:016x} profile={profile}"
            );
            ExitCode::SUCCESS
        }
        Err(e) if e.starts_with("non-finite") => {
            eprintln!("digest: {e}");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("digest: {e}");
            ExitCode::from(2)
        }
    }
}
