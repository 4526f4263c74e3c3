//! `wcsph info`: what a case holds and the memory it takes ([`crate::engine::memory`]).

use std::path::PathBuf;
use anyhow::Result;
use crate::engine::memory::*;

/// Arguments of `wcsph info`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Firmware ELF files to size (default: every `wcsph-firmware` ELF built in this checkout,
    /// under `firmware/target/` and `target/firmware/`).
    #[arg(long = "firmware", value_name = "ELF")]
    pub firmware: Vec<PathBuf>,
    /// Set a case key before the case is validated (repeatable), as for `wcsph run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// `wcsph info`.
pub fn run(a: &Args) -> Result<()> {
    let scene = crate::scenes::overrides::load(&a.case, &a.sets)?;
    let firmware = if a.firmware.is_empty() {
        find_firmware(&checkout_root())
    } else {
        a.firmware.clone()
    };
    let mem = memory(&scene, &firmware)?;
    let p = &scene.params;
    if a.json {
        let info = Info {
            case: a.case.clone(),
            name: scene.name.clone(),
            fluid: scene.n_fluid(),
            wall: scene.n_wall(),
            steps: scene.steps,
            dt: p.dt,
            memory: mem,
        };
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("case: {}", a.case.display());
    println!("name: {}", scene.name);
    println!(
        "particles: {} fluid + {} wall = {}",
        scene.n_fluid(),
        scene.n_wall(),
        scene.particles.len()
    );
    println!(
        "kernel: {:?}, h = {:e} m, support = {:e} m",
        p.kernel,
        p.h,
        p.support()
    );
    println!(
        "density: {:?}; viscosity: {:?}; eos: {:?}",
        p.density, p.viscosity, p.eos
    );
    println!(
        "wall model: {:?} (walls are sources: {})",
        p.wall, p.walls_are_sources
    );
    println!(
        "dt = {:e} s, steps = {}, simulated time = {:e} s",
        p.dt,
        scene.steps,
        p.dt * scene.steps as f64
    );
    println!("grid cells needed: {}", mem.cells);
    let h = mem.host;
    let f32m = &mem.backends[0];
    println!(
        "host world: {} particles, {} cells, {} auxiliary slots, {} strain-rate slots; {} bytes in f32 ({:.1} bytes per particle, {:.3}× the exact fit)",
        h.particles,
        h.cells,
        h.aux,
        h.strain,
        f32m.host_bytes,
        f32m.host_bytes as f64 / h.particles.max(1) as f64,
        f32m.host_bytes as f64 / f32m.exact_bytes.max(1) as f64
    );
    if h.list_pairs > 0 {
        let (fluid, wall) = p.pair_passes();
        println!(
            "pair list (--pair-list): {} pairs per particle, {} more bytes per particle; it serves {} pair passes per step for a fluid particle, {} for a wall particle",
            h.list_pairs,
            4 * (h.list_pairs + 1),
            fluid,
            wall
        );
    } else {
        println!("pair list (--pair-list): none (no particle is scanned twice in a step)");
    }
    println!("memory:");
    if mem.needs_aux {
        println!(
            "  auxiliary arrays: needed ({})",
            mem.aux_reasons.join(", ")
        );
    } else {
        println!(
            "  auxiliary arrays: not needed (no energy equation, XSPH, measured walls or wall-state pass): not stored"
        );
    }
    if mem.needs_strain {
        println!("  strain-rate arrays: needed (stress viscosity)");
    } else {
        println!("  strain-rate arrays: not needed (no stress viscosity): not stored");
    }
    println!(
        "  {:<7} {:>6} {:>11} {:>12} {:>13} {:>12} {:>11} {:>12}  lean fits 128 KiB",
        "scalar", "B/val", "B/particle", "exact fit", "B/particle*", "lean (S=0)", "lean B/part", "host"
    );
    for b in &mem.backends {
        println!(
            "  {:<7} {:>6} {:>11} {:>12} {:>13.1} {:>12} {:>11} {:>12}  {}",
            b.scalar,
            b.value_bytes,
            b.bytes_per_particle,
            b.exact_bytes,
            b.exact_bytes_per_particle,
            b.lean_bytes,
            b.lean_bytes_per_particle,
            b.host_bytes,
            if b.fits_128k { "yes" } else { "no" }
        );
    }
    println!(
        "  (B/particle: particle slot + cell-order copy{}{}; exact fit: World<R, {}, {}, {}, {}, {}>, the scene's \
         own capacities; B/particle*: exact fit / particles; lean: the exact fit without the \
         cell-order copy of the positions (S = 0, as the firmware); host: the host's heap-backed world (its value and buffers); 64-bit layout, \
         up to 16 B less on 32-bit targets. f32 also stands for micromath.)",
        if mem.needs_aux { " + auxiliary slot" } else { "" },
        if mem.needs_strain { " + strain-rate slot" } else { "" },
        mem.particles,
        mem.cells,
        if mem.needs_aux { mem.particles } else { 0 },
        mem.particles,
        if mem.needs_strain { mem.particles } else { 0 },
    );
    if mem.firmware.is_empty() {
        println!("firmware: no wcsph-firmware ELF built (cd firmware && cargo build --release --target thumbv7em-none-eabihf)");
    } else {
        println!("firmware (flash = text + rodata + data; RAM = data + bss, static only; the stack is measured at run time):");
        for f in &mem.firmware {
            println!(
                "  {:<14} {:<22} flash {:>8} B  RAM {:>8} B  {}",
                f.build.as_deref().unwrap_or("?"),
                f.target.as_deref().unwrap_or("?"),
                f.flash,
                f.ram,
                f.path.display()
            );
        }
    }
    Ok(())
}
