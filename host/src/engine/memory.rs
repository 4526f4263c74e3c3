//! What a case holds and the memory it takes.
//!
//! Memory figures are exact (`size_of` of the core's `World`, a `const fn`), not estimates:
//!
//! - the host's world: the heap-backed world the host builds for the scene
//!   ([`sim::capacity_for`]: the scene's own capacities), its value plus its buffers;
//! - the exact fit: `World<R, n, cells, A>` with the scene's own particle and cell counts and
//!   `A = n` only if the scene needs the auxiliary arrays
//!   ([`wcsph_core::Params::needs_auxiliary`]), else `A = 0` — what a firmware built for this
//!   scene takes in `.bss` (the layout
//!   is the host's: on a 32-bit target a few `usize` fields are 4 bytes shorter, so the world
//!   is up to 16 bytes smaller there — 8 for the paper cavity);
//! - bytes per particle (the per-slot cost of the particle arrays, plus the auxiliary arrays when
//!   the scene needs them), per scalar backend (f32 and micromath: 4-byte values; f64 and I32F32
//!   fixed point: 8);
//! - the firmware: flash and static RAM of every firmware ELF found (built by `cargo build` in
//!   `firmware/` or by `tests/tests/embedded/embedded.rs` under `target/firmware/`), from the ELF's
//!   section headers (flash = allocated sections with contents; static RAM = writable
//!   allocated sections, `.data` + `.bss` + `.uninit`). The stack is not in the ELF: the
//!   firmware measures it at run time (`stack_used=` in its output line).
//!
//! `--json` prints the same as one JSON object (the `memory` key holds the memory report).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;
use wcsph_core::real::Fix;
use wcsph_core::{Capacity, Heap, Real, World, WorldIn};

use crate::scenes::Scene;
use crate::engine::sim;

/// The RAM the paper cavity must fit in on the Cortex-M4F build (issue 5): 128 KiB.
pub const TARGET_RAM: usize = 128 * 1024;

/// The layout of `World<R, N, C, A, S, E>` as an affine function of its capacities:
/// `size = round_up(base + particle·N + cell·C + aux·A + copy·S + strain·E, align)`, with
/// `S = N` (the default world) or `S = 0` (without the cell-order copy of the positions, as the
/// firmware), and `E = N` (a scene with the stress viscosity) or `E = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Layout {
    /// Bytes independent of the capacities (parameters, constants, grid geometry, counters).
    pub base: usize,
    /// Bytes per particle slot: 13 scalar arrays, the kind byte and the sorted index.
    pub particle: usize,
    /// Bytes per slot of the cell-order copy of the positions (2 scalar arrays) and the cell
    /// index of the threaded binning (4 B).
    pub copy: usize,
    /// Bytes per strain-rate slot (3 scalar arrays; the stress viscosity only).
    pub strain: usize,
    /// Bytes per grid cell slot (the cell start index).
    pub cell: usize,
    /// Bytes per auxiliary slot: 18 scalar arrays (energy, its predictor and rate, the XSPH
    /// correction, the measured-wall force, the wall state: viscous and transport velocities,
    /// wall pressure and density, density gradient, surface λ, shift).
    pub aux: usize,
    /// Alignment of the world.
    pub align: usize,
}

impl Layout {
    /// The layout of `World<R, …>`, from the sizes of a few instances.
    pub fn of<R: Real>() -> Layout {
        const K: usize = 64;
        let padded = World::<R, 0, 0, 0, 0, 0>::static_bytes();
        let align = core::mem::align_of::<World<R, 0, 0, 0, 0, 0>>();
        let particle = (World::<R, K, 0, 0, 0, 0>::static_bytes() - padded) / K;
        let copy = (World::<R, 0, 0, 0, K, 0>::static_bytes() - padded) / K;
        let strain = (World::<R, 0, 0, 0, 0, K>::static_bytes() - padded) / K;
        let cell = (World::<R, 0, K, 0, 0, 0>::static_bytes() - padded) / K;
        let aux = (World::<R, 0, 0, K, 0, 0>::static_bytes() - padded) / K;
        // `padded` is the fixed part rounded up to the alignment; the fixed part itself is the
        // one value that rounds like the worlds of 1 to 8 particles do (the particle slot has
        // an odd size, the kind byte, so these cover every remainder)
        let small = [
            World::<R, 1, 0, 0, 0, 0>::static_bytes(),
            World::<R, 2, 0, 0, 0, 0>::static_bytes(),
            World::<R, 3, 0, 0, 0, 0>::static_bytes(),
            World::<R, 4, 0, 0, 0, 0>::static_bytes(),
            World::<R, 5, 0, 0, 0, 0>::static_bytes(),
            World::<R, 6, 0, 0, 0, 0>::static_bytes(),
            World::<R, 7, 0, 0, 0, 0>::static_bytes(),
            World::<R, 8, 0, 0, 0, 0>::static_bytes(),
        ];
        let round = |b: usize| b.div_ceil(align) * align;
        let base = (0..align)
            .map(|d| padded - d)
            .filter(|&b| {
                small
                    .iter()
                    .enumerate()
                    .all(|(j, &s)| round(b + particle * (j + 1)) == s)
            })
            .min()
            .unwrap_or(padded);
        Layout {
            base,
            particle,
            copy,
            strain,
            cell,
            aux,
            align,
        }
    }

    /// `World::<R, n, cells, aux, n, strain>::static_bytes()` (the default world, with the
    /// cell-order copy) for run-time capacities.
    pub fn bytes(&self, n: usize, cells: usize, aux: usize, strain: usize) -> usize {
        self.bytes_with_copy(n, cells, aux, n, strain)
    }

    /// `World::<R, n, cells, aux, 0, strain>::static_bytes()`: without the cell-order copy (the
    /// firmware's world).
    pub fn lean_bytes(&self, n: usize, cells: usize, aux: usize, strain: usize) -> usize {
        self.bytes_with_copy(n, cells, aux, 0, strain)
    }

    fn bytes_with_copy(&self, n: usize, cells: usize, aux: usize, copy: usize, strain: usize) -> usize {
        let raw = self.base
            + self.particle * n
            + self.cell * cells
            + self.aux * aux
            + self.copy * copy
            + self.strain * strain;
        raw.div_ceil(self.align) * self.align
    }
}

/// One scalar backend's memory for the scene.
#[derive(Clone, Debug, Serialize)]
pub struct BackendMemory {
    /// `f32` (also micromath's `Approx32`), `f64` or `fixed` (I32F32).
    pub scalar: &'static str,
    /// Bytes per value.
    pub value_bytes: usize,
    /// The world's layout.
    pub layout: Layout,
    /// The host's world for the scene (its value and its heap buffers), bytes.
    pub host_bytes: usize,
    /// The exact-fit world for the scene (`N = particles`, `C = cells`, `A = particles` only if
    /// the scene needs the auxiliary arrays), bytes.
    pub exact_bytes: usize,
    /// Bytes per particle in the exact fit: the particle slot, the cell-order copy and, if
    /// needed, the auxiliary slot.
    pub bytes_per_particle: usize,
    /// The exact fit divided by the particle count (cells and the fixed part included).
    pub exact_bytes_per_particle: f64,
    /// The exact fit without the cell-order copy of the positions (`S = 0`, as the firmware),
    /// bytes.
    pub lean_bytes: usize,
    /// Bytes per particle of the lean exact fit: the particle slot and, where the scene needs
    /// them, the auxiliary and strain-rate slots.
    pub lean_bytes_per_particle: usize,
    /// Does the lean exact fit fit in [`TARGET_RAM`]?
    pub fits_128k: bool,
}

/// Flash and static RAM of a firmware ELF.
#[derive(Clone, Debug, Serialize)]
pub struct FirmwareSize {
    /// The ELF.
    pub path: PathBuf,
    /// Board and backend, from the build directory (`an386`, `an385-fixed`, …), if known.
    pub build: Option<String>,
    /// Target triple, from the path, if known.
    pub target: Option<String>,
    /// Allocated sections with contents (`.vector_table`, `.text`, `.rodata`, `.data`): bytes.
    pub flash: u64,
    /// Writable allocated sections (`.data`, `.bss`, `.uninit`): the static RAM, bytes.
    pub ram: u64,
    /// Every allocated section: name and size.
    pub sections: Vec<(String, u64)>,
}

/// The capacities of the host's world ([`wcsph_core::Capacity`]).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct HostCapacity {
    /// Particle slots.
    pub particles: usize,
    /// Grid cell slots.
    pub cells: usize,
    /// Auxiliary slots.
    pub aux: usize,
    /// Slots of the cell-order copy of the positions.
    pub copy: usize,
    /// Strain-rate slots.
    pub strain: usize,
    /// Pairs per particle of the pair list that `--pair-list` keeps (0: the scene scans each
    /// particle once per step, so it has none); it adds `4 × (list_pairs + 1)` bytes per
    /// particle slot to the host world, which the other fields here leave out.
    pub list_pairs: usize,
}

/// The memory report.
#[derive(Clone, Debug, Serialize)]
pub struct Memory {
    /// Particles in the scene.
    pub particles: usize,
    /// Grid cell slots the scene needs.
    pub cells: usize,
    /// The capacities of the host's world.
    pub host: HostCapacity,
    /// Does the scene need the auxiliary arrays?
    pub needs_aux: bool,
    /// Does the scene need the strain-rate arrays (the stress viscosity)?
    pub needs_strain: bool,
    /// Which of its settings need them (`energy`, `xsph`, `measured walls`, `generalised walls`,
    /// `transport velocity`, `delta-SPH diffusion`, `shifting`).
    pub aux_reasons: Vec<&'static str>,
    /// Per scalar backend.
    pub backends: Vec<BackendMemory>,
    /// [`TARGET_RAM`].
    pub target_ram: usize,
    /// Firmware builds found.
    pub firmware: Vec<FirmwareSize>,
}

/// The whole `wcsph info` report.
#[derive(Clone, Debug, Serialize)]
pub struct Info {
    /// Case file.
    pub case: PathBuf,
    /// Scene name.
    pub name: String,
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles.
    pub wall: usize,
    /// Steps.
    pub steps: u64,
    /// Time step (s).
    pub dt: f64,
    /// The memory report.
    pub memory: Memory,
}

/// Which settings of `scene` need the auxiliary arrays (empty: none do).
pub fn aux_reasons(scene: &Scene) -> Vec<&'static str> {
    scene.params.auxiliary_uses().iter().filter(|&&(_, on)| on).map(|&(name, _)| name).collect()
}

fn backend<R: Real>(
    scalar: &'static str,
    n: usize,
    cells: usize,
    host: Capacity,
    aux: bool,
    strain: bool,
) -> BackendMemory {
    let layout = Layout::of::<R>();
    let a = if aux { n } else { 0 };
    let e = if strain { n } else { 0 };
    let exact = layout.bytes(n, cells, a, e);
    BackendMemory {
        scalar,
        value_bytes: R::BYTES,
        layout,
        host_bytes: core::mem::size_of::<WorldIn<R, Heap>>() + host.buffer_bytes::<R>(),
        exact_bytes: exact,
        bytes_per_particle: layout.particle
            + layout.copy
            + if aux { layout.aux } else { 0 }
            + if strain { layout.strain } else { 0 },
        exact_bytes_per_particle: exact as f64 / n.max(1) as f64,
        lean_bytes: layout.lean_bytes(n, cells, a, e),
        lean_bytes_per_particle: layout.particle + if aux { layout.aux } else { 0 } + if strain { layout.strain } else { 0 },
        fits_128k: layout.lean_bytes(n, cells, a, e) <= TARGET_RAM,
    }
}

/// The memory report of `scene`; `firmware` lists the ELFs to size.
pub fn memory(scene: &Scene, firmware: &[PathBuf]) -> Result<Memory> {
    let n = scene.particles.len();
    let cells = sim::cells_needed(scene);
    let host = sim::capacity_for(scene, n)?;
    let reasons = aux_reasons(scene);
    let aux = !reasons.is_empty();
    let strain = scene.params.needs_strain();
    let mut fw = Vec::new();
    for p in firmware {
        fw.push(firmware_size(p).with_context(|| format!("reading {}", p.display()))?);
    }
    Ok(Memory {
        particles: n,
        cells,
        host: HostCapacity {
            particles: host.particles,
            cells: host.cells,
            aux: host.aux,
            copy: host.copy,
            strain: host.strain,
            list_pairs: sim::list_pairs(scene, host.particles),
        },
        needs_aux: aux,
        needs_strain: strain,
        aux_reasons: reasons,
        backends: vec![
            backend::<f32>("f32", n, cells, host, aux, strain),
            backend::<f64>("f64", n, cells, host, aux, strain),
            backend::<Fix>("fixed", n, cells, host, aux, strain),
        ],
        target_ram: TARGET_RAM,
        firmware: fw,
    })
}

/// The checkout's root: the nearest directory above the working directory with
/// `firmware/Cargo.toml`, else the one this binary was built from.
pub fn checkout_root() -> PathBuf {
    if let Ok(cwd) = std::env::current_dir() {
        for d in cwd.ancestors() {
            if d.join("firmware/Cargo.toml").is_file() {
                return d.to_path_buf();
            }
        }
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every firmware ELF built in the checkout: `firmware/target/<triple>/release/wcsph-firmware`
/// and `target/firmware/<build>/<triple>/release/wcsph-firmware`, sorted.
pub fn find_firmware(root: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let triples = |dir: &Path, found: &mut Vec<PathBuf>| {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("thumb") || name.starts_with("riscv") {
                let elf = e.path().join("release/wcsph-firmware");
                if elf.is_file() {
                    found.push(elf);
                }
            }
        }
    };
    triples(&root.join("firmware/target"), &mut found);
    if let Ok(rd) = std::fs::read_dir(root.join("target/firmware")) {
        for e in rd.flatten() {
            triples(&e.path(), &mut found);
        }
    }
    found.sort();
    found
}

/// Flash and RAM of the ELF at `path`.
pub fn firmware_size(path: &Path) -> Result<FirmwareSize> {
    let data = std::fs::read(path)?;
    let sections = elf_sections(&data)?;
    let (mut flash, mut ram) = (0u64, 0u64);
    let mut list = Vec::new();
    for s in &sections {
        if s.flags & SHF_ALLOC == 0 || s.size == 0 {
            continue;
        }
        if s.kind != SHT_NOBITS {
            flash += s.size;
        }
        if s.flags & SHF_WRITE != 0 {
            ram += s.size;
        }
        list.push((s.name.clone(), s.size));
    }
    // …/<build>/<triple>/release/wcsph-firmware
    let comps: Vec<String> = path
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let k = comps.len();
    let target = (k >= 3)
        .then(|| comps[k - 3].clone())
        .filter(|t| t.contains('-'));
    let build = (k >= 4 && target.is_some())
        .then(|| comps[k - 4].clone())
        .map(|b| {
            if b == "target" {
                "firmware/target".to_string()
            } else {
                b
            }
        });
    Ok(FirmwareSize {
        path: path.to_path_buf(),
        build,
        target,
        flash,
        ram,
        sections: list,
    })
}

const SHF_WRITE: u64 = 0x1;
const SHF_ALLOC: u64 = 0x2;
const SHT_NOBITS: u32 = 8;

/// A section header, the fields the size report needs.
#[derive(Clone, Debug, PartialEq)]
struct Section {
    name: String,
    kind: u32,
    flags: u64,
    size: u64,
}

/// The section headers of a little- or big-endian ELF32 or ELF64 file.
fn elf_sections(d: &[u8]) -> Result<Vec<Section>> {
    anyhow::ensure!(d.len() >= 52 && d[..4] == *b"\x7fELF", "not an ELF file");
    let wide = match d[4] {
        1 => false,
        2 => true,
        c => anyhow::bail!("unknown ELF class {c}"),
    };
    let le = match d[5] {
        1 => true,
        2 => false,
        e => anyhow::bail!("unknown ELF data encoding {e}"),
    };
    let get = |off: usize, len: usize| -> Result<u64> {
        let b = d.get(off..off + len).context("truncated ELF")?;
        let mut v = 0u64;
        for i in 0..len {
            let byte = if le { b[len - 1 - i] } else { b[i] };
            v = (v << 8) | u64::from(byte);
        }
        Ok(v)
    };
    let (shoff, shentsize, shnum, shstrndx) = if wide {
        (get(0x28, 8)?, get(0x3a, 2)?, get(0x3c, 2)?, get(0x3e, 2)?)
    } else {
        (get(0x20, 4)?, get(0x2e, 2)?, get(0x30, 2)?, get(0x32, 2)?)
    };
    let (shoff, shentsize, shnum) = (shoff as usize, shentsize as usize, shnum as usize);
    anyhow::ensure!(
        shentsize >= if wide { 64 } else { 40 },
        "bad section header size"
    );
    let raw = |i: usize| -> Result<(u64, u32, u64, u64, u64)> {
        let h = shoff + i * shentsize;
        Ok(if wide {
            (
                get(h, 4)?,
                get(h + 4, 4)? as u32,
                get(h + 8, 8)?,
                get(h + 0x18, 8)?,
                get(h + 0x20, 8)?,
            )
        } else {
            (
                get(h, 4)?,
                get(h + 4, 4)? as u32,
                get(h + 8, 4)?,
                get(h + 0x10, 4)?,
                get(h + 0x14, 4)?,
            )
        })
    };
    let strtab = if (shstrndx as usize) < shnum {
        let (_, _, _, off, size) = raw(shstrndx as usize)?;
        d.get(off as usize..(off + size) as usize)
            .context("truncated section names")?
    } else {
        &[][..]
    };
    let mut out = Vec::with_capacity(shnum);
    for i in 0..shnum {
        let (name, kind, flags, _off, size) = raw(i)?;
        let name = strtab
            .get(name as usize..)
            .map(|s| {
                let end = s.iter().position(|&c| c == 0).unwrap_or(s.len());
                String::from_utf8_lossy(&s[..end]).into_owned()
            })
            .unwrap_or_default();
        out.push(Section {
            name,
            kind,
            flags,
            size,
        });
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn check<R: Real, const N: usize, const C: usize, const A: usize>() {
        assert_eq!(
            Layout::of::<R>().bytes(N, C, A, N),
            World::<R, N, C, A>::static_bytes(),
            "{N} {C} {A}"
        );
        assert_eq!(
            Layout::of::<R>().lean_bytes(N, C, A, N),
            World::<R, N, C, A, 0>::static_bytes(),
            "{N} {C} {A} without the copy"
        );
        assert_eq!(
            Layout::of::<R>().lean_bytes(N, C, A, 0),
            World::<R, N, C, A, 0, 0>::static_bytes(),
            "{N} {C} {A} without the copy and the strain rates"
        );
        assert_eq!(
            Layout::of::<R>().bytes(N, C, A, 0),
            World::<R, N, C, A, N, 0>::static_bytes(),
            "{N} {C} {A} without the strain rates"
        );
    }

    #[test]
    fn layout_is_exact() {
        check::<f32, 1760, 325, 0>();
        check::<f32, 1760, 325, 1760>();
        check::<f32, 1761, 327, 3>();
        check::<f32, 1, 1, 1>();
        check::<f64, 1920, 785, 1920>();
        check::<f64, 97, 65, 0>();
        check::<Fix, 1760, 325, 0>();
        check::<Fix, 33, 7, 5>();
        check::<f32, 2048, 4096, 2048>();
        check::<f64, 8192, 16384, 8192>();
    }

    /// The heap world's buffers ([`Capacity::buffer_bytes`]) hold what the fixed world's arrays
    /// hold: the same bytes per particle, auxiliary, copy and cell slot.
    fn heap_matches<R: Real>() {
        let l = Layout::of::<R>();
        let one = |particles, cells, aux, copy, strain| Capacity { particles, cells, aux, copy, strain, pairs: 0 }.buffer_bytes::<R>();
        assert_eq!(one(1, 0, 0, 0, 0), l.particle);
        assert_eq!(one(0, 1, 0, 0, 0), l.cell);
        assert_eq!(one(0, 0, 1, 0, 0), l.aux);
        assert_eq!(one(0, 0, 0, 1, 0), l.copy);
        assert_eq!(one(0, 0, 0, 0, 1), l.strain);
        let cap = Capacity { particles: 37, cells: 11, aux: 37, copy: 37, strain: 37, pairs: 0 };
        let w = WorldIn::<R, Heap>::with_capacity(cap).unwrap();
        assert_eq!(w.capacities(), cap);
        assert_eq!(w.bytes(), core::mem::size_of::<WorldIn<R, Heap>>() + one(37, 11, 37, 37, 37));
    }

    #[test]
    fn heap_world_buffers_match_the_fixed_layout() {
        heap_matches::<f32>();
        heap_matches::<f64>();
        heap_matches::<Fix>();
    }

    #[test]
    fn paper_cavity_fits_128k_in_f32() {
        // the firmware's world: 40 × 40 fluid + 160 wall, 325 cell slots, no auxiliary arrays,
        // the strain rates of the stress viscosity
        let l = Layout::of::<f32>();
        let b = l.lean_bytes(1760, 325, 0, 1760);
        assert_eq!(b, World::<f32, 1760, 325, 0, 0>::static_bytes());
        assert!(b <= TARGET_RAM, "{b}");
    }

    #[test]
    fn elf_parse_rejects_garbage() {
        assert!(elf_sections(
            b"not an elf at all, but long enough to have a header of fifty-two bytes"
        )
        .is_err());
    }

    #[test]
    fn parses_this_binarys_own_elf() {
        // the test executable is an ELF on Linux: it has a .text
        if let Ok(exe) = std::env::current_exe() {
            if let Ok(d) = std::fs::read(&exe) {
                if d.starts_with(b"\x7fELF") {
                    let s = elf_sections(&d).expect("parses");
                    assert!(s.iter().any(|s| s.name == ".text" && s.size > 0));
                }
            }
        }
    }
}
