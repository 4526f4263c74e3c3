//! The firmware (`firmware/`) on emulated Cortex-M against the host, bit for bit (SPEC §7).
//!
//! Each test builds the firmware for one board with `cargo build --release` in `firmware/`
//! (its own target directory under `target/firmware/`, so the tests can run in parallel),
//! boots it in `qemu-system-arm` with semihosting, reads its one `wcsph …` line and checks that
//! the digest (and the kinetic energy's bits) equal those of the same scene, built from
//! `wcsph_core::scenes` and stepped the same number of times, on the host.
//!
//! Needs `qemu-system-arm` (`.ci/install-qemu`) and the thumbv6m/thumbv7em targets; a missing
//! QEMU fails the tests, it does not skip them.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use wcsph::engine::memory::{firmware_size, Layout};
use wcsph::scenes::natural_units;
use wcsph_core::real::Fix;
use wcsph_core::scenes::{self, PAPER_COLLISION};
use wcsph_core::{Kind, ParticleInit, World};

/// One board: how to build the firmware for it and how QEMU runs it.
struct Board {
    /// Name the firmware prints (`board=`).
    name: &'static str,
    /// Scalar backend the firmware prints (`backend=`): `f32`, or `fixed` (feature `fixed`).
    backend: &'static str,
    /// Steps to build in (`WCSPH_STEPS`), or the firmware's default (20).
    steps: Option<u32>,
    target: &'static str,
    features: &'static [&'static str],
    machine: &'static str,
    /// Cavity size the firmware runs on this board.
    per_side: u32,
    /// Wall-clock limit for the QEMU run (the build is not counted).
    limit: Duration,
}

/// Builds the firmware for `b` and returns the ELF.
fn build(b: &Board) -> PathBuf {
    let root = wcsph_tests::repo("");
    let dir = root.join("firmware");
    let sub = if b.backend == "f32" {
        b.name.to_string()
    } else {
        format!("{}-{}", b.name, b.backend)
    };
    let target_dir = root.join("target/firmware").join(sub);
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["build", "--release", "--target", b.target])
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", &target_dir)
        // host flags (say `-C target-cpu=native`) must not reach the thumb build
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET");
    match b.steps {
        Some(n) => cmd.env("WCSPH_STEPS", n.to_string()),
        None => cmd.env_remove("WCSPH_STEPS"),
    };
    if !b.features.is_empty() {
        cmd.args(["--features", &b.features.join(",")]);
    }
    let status = cmd.status().expect("cargo runs");
    assert!(
        status.success(),
        "the firmware does not build for {} (is the target installed? rustup target add {})",
        b.target,
        b.target
    );
    let elf = target_dir.join(b.target).join("release/wcsph-firmware");
    assert!(elf.is_file(), "no ELF at {}", elf.display());
    elf
}

/// What a QEMU run gave.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    wall: Duration,
}

/// Boots `elf` on `machine`; kills QEMU after `limit`.
fn qemu(machine: &str, elf: &Path, limit: Duration) -> Run {
    let mut child = Command::new("qemu-system-arm")
        .args([
            "-machine",
            machine,
            "-nographic",
            "-semihosting-config",
            "enable=on,target=native",
            "-kernel",
        ])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| {
            panic!("cannot start qemu-system-arm ({e}): install it with .ci/install-qemu")
        });
    let pipe = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = pipe(Box::new(child.stdout.take().expect("stdout piped")));
    let err = pipe(Box::new(child.stderr.take().expect("stderr piped")));
    let t0 = Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().expect("wait on qemu") {
            break status.code();
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            let (o, e) = (
                out.join().unwrap_or_default(),
                err.join().unwrap_or_default(),
            );
            panic!("qemu -machine {machine} still running after {limit:?}: killed\nstdout:\n{o}\nstderr:\n{e}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let wall = t0.elapsed();
    Run {
        code,
        stdout: out.join().expect("stdout reader"),
        stderr: err.join().expect("stderr reader"),
        wall,
    }
}

/// The `key=value` fields of the firmware's `wcsph …` line.
fn fields(stdout: &str) -> HashMap<String, String> {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("wcsph "))
        .unwrap_or_else(|| panic!("no `wcsph …` line in the guest's output:\n{stdout}"));
    line.split_whitespace()
        .skip(1)
        .filter_map(|kv| kv.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// A number field, decimal or (`radix16`) hexadecimal.
fn field<T: TryFrom<u64>>(f: &HashMap<String, String>, key: &str, radix16: bool) -> T {
    let s = f
        .get(key)
        .unwrap_or_else(|| panic!("no `{key}=` in the guest's line: {f:?}"));
    let v = if radix16 {
        u64::from_str_radix(s, 16)
    } else {
        s.parse::<u64>()
    };
    let v = v.unwrap_or_else(|e| panic!("`{key}={s}`: {e}"));
    T::try_from(v).unwrap_or_else(|_| panic!("`{key}={s}` out of range"))
}

/// The host's digest, particle count and kinetic-energy bits of the cavity after `steps`.
fn host(per_side: u32, steps: u64) -> (u64, usize, u64) {
    fn go<const N: usize, const C: usize>(per_side: u32, steps: u64) -> (u64, usize, u64) {
        let mut w = World::<f32, N, C>::new();
        scenes::build_paper_cavity(&mut w, per_side, PAPER_COLLISION).expect("scene builds");
        let mut ke = 0.0f64;
        for _ in 0..steps {
            ke = w.step().expect("host steps").kinetic_energy;
        }
        (w.digest(), w.len(), ke.to_bits())
    }
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || match per_side {
            // the firmware's own capacities (they do not change the digest, but the same type
            // is the closest check)
            8 => go::<{ scenes::paper_cavity_len(8) }, { scenes::paper_cavity_cells(8) }>(8, steps),
            40 => go::<{ scenes::paper_cavity_len(40) }, { scenes::paper_cavity_cells(40) }>(
                40, steps,
            ),
            _ => go::<8192, 16384>(per_side, steps),
        })
        .expect("thread starts")
        .join()
        .expect("host world")
}

/// The host's digest, particle count and kinetic-energy bits of `cases/cavity_paper.toml` in
/// I32F32 fixed point after `steps`, the way `wcsph backends` runs it: the case file loaded
/// by the host and scaled to natural units by `Scene::scaled(natural_units(…))`.
fn host_fixed(steps: u64) -> (u64, usize, u64) {
    let scene = wcsph::scenes::case::load(&wcsph_tests::repo("cases/cavity_paper.toml")).expect("case");
    let scaled = scene.scaled(natural_units(&scene));
    wcsph::engine::sim::with_engine::<Fix, _, _>(&scaled, |e| {
        let mut ke = 0.0f64;
        for _ in 0..steps {
            ke = e
                .step()
                .map_err(|err| anyhow::anyhow!("{err}"))?
                .kinetic_energy;
        }
        Ok((e.digest(), scaled.particles.len(), ke.to_bits()))
    })
    .expect("host fixed run")
}

/// Builds, boots and cross-checks one board.
fn check(b: &Board) {
    let elf = build(b);
    let run = qemu(b.machine, &elf, b.limit);
    assert_eq!(
        run.code,
        Some(0),
        "the guest on {} failed\nstdout:\n{}\nstderr:\n{}",
        b.machine,
        run.stdout,
        run.stderr
    );
    let f = fields(&run.stdout);
    assert_eq!(f.get("board").map(String::as_str), Some(b.name), "{f:?}");
    assert_eq!(
        f.get("backend").map(String::as_str),
        Some(b.backend),
        "{f:?}"
    );
    let per_side: u32 = field(&f, "per_side", false);
    assert_eq!(per_side, b.per_side);
    let steps: u64 = field(&f, "steps", false);
    assert!(steps > 0);
    let n: usize = field(&f, "n", false);
    let digest: u64 = field(&f, "digest", true);
    let ke_bits: u64 = field(&f, "ke_bits", true);
    let stack: usize = field(&f, "stack_used", false);
    let world_bytes: usize = field(&f, "world_bytes", false);
    eprintln!(
        "{} ({}): per_side={per_side} n={n} steps={steps} digest={digest:016x} \
         world_bytes={world_bytes} stack_used={stack} qemu_wall={:.2?}",
        b.name, b.machine, run.wall
    );
    if let Some(n) = b.steps {
        assert_eq!(steps, u64::from(n), "WCSPH_STEPS was not applied");
    }
    let (h_digest, h_n, h_ke) = match b.backend {
        "fixed" => {
            assert_eq!(
                per_side, 40,
                "the host's fixed run is the 40 × 40 case file"
            );
            host_fixed(steps)
        }
        _ => host(per_side, steps),
    };
    assert_eq!(n, h_n, "particle count");
    assert_eq!(n, scenes::paper_cavity_len(per_side));
    assert_eq!(
        digest, h_digest,
        "{} digest {digest:016x} != host {h_digest:016x} after {steps} steps",
        b.name
    );
    assert_eq!(ke_bits, h_ke, "kinetic-energy bits {} vs host", b.name);
    assert!(stack > 0, "the stack measurement read nothing");
    sizes_agree(b, &elf, n, per_side, world_bytes);
}

/// `wcsph info`'s memory figures for this build agree with the firmware and with binutils: its
/// layout gives the world size the firmware prints (to the few bytes that `usize` fields take
/// more on the 64-bit host), and its ELF reading gives the flash and RAM that
/// `arm-none-eabi-size` does (when installed).
fn sizes_agree(b: &Board, elf: &Path, n: usize, per_side: u32, world_bytes: usize) {
    let cells = scenes::paper_cavity_cells(per_side);
    let layout = match b.backend {
        "fixed" => Layout::of::<Fix>(),
        _ => Layout::of::<f32>(),
    };
    // the host's layout of the firmware's world (no cell-order copy; the stress viscosity's
    // strain rates): a few `usize` fields are 8 bytes there and 4 on the thumb targets
    let host_bytes = layout.lean_bytes(n, cells, 0, n);
    assert!(
        world_bytes <= host_bytes && host_bytes - world_bytes <= 16,
        "wcsph info's world size {host_bytes} (host layout) vs the firmware's {world_bytes}"
    );
    let size = firmware_size(elf).expect("the firmware ELF parses");
    assert!(size.ram as usize >= world_bytes, "{size:?}");
    assert!(size.flash > 0, "{size:?}");
    if let Ok(out) = Command::new("arm-none-eabi-size").arg(elf).output() {
        let text = String::from_utf8_lossy(&out.stdout);
        let v: Vec<u64> = text
            .lines()
            .nth(1)
            .unwrap_or("")
            .split_whitespace()
            .take(3)
            .filter_map(|x| x.parse().ok())
            .collect();
        assert_eq!(v.len(), 3, "arm-none-eabi-size printed {text}");
        let (t, d, bss) = (v[0], v[1], v[2]);
        assert_eq!(
            (size.flash, size.ram),
            (t + d, d + bss),
            "vs arm-none-eabi-size: {text}"
        );
    }
}

/// Cortex-M4F with FPU (thumbv7em-none-eabihf) on mps2-an386: the paper's 40 × 40 cavity.
#[test]
fn m4f_an386_paper_cavity_matches_host_bit_for_bit() {
    check(&Board {
        name: "an386",
        backend: "f32",
        steps: None,
        target: "thumbv7em-none-eabihf",
        features: &[],
        machine: "mps2-an386",
        per_side: 40,
        limit: Duration::from_secs(120),
    });
}

/// Cortex-M0 (thumbv6m-none-eabi, soft float) on the micro:bit, 16 KiB RAM: an 8 × 8 cavity.
#[test]
fn m0_microbit_small_cavity_matches_host_bit_for_bit() {
    check(&Board {
        name: "microbit",
        backend: "f32",
        steps: None,
        target: "thumbv6m-none-eabi",
        features: &[],
        machine: "microbit",
        per_side: 8,
        limit: Duration::from_secs(120),
    });
}

/// The thumbv6m (soft-float) build of the full 40 × 40 cavity, on mps2-an385 (a Cortex-M3,
/// which runs v6m code, with 4 MiB RAM): the same bits as the M4F's hardware FPU and the host.
#[test]
fn thumbv6m_soft_float_paper_cavity_on_an385_matches_host_bit_for_bit() {
    check(&Board {
        name: "an385",
        backend: "f32",
        steps: None,
        target: "thumbv6m-none-eabi",
        features: &["an385"],
        machine: "mps2-an385",
        per_side: 40,
        limit: Duration::from_secs(300),
    });
}

/// The natural-unit cavity the fixed-point firmware builds (`scenes::paper_cavity_natural`,
/// `scenes::scale_particle`) is, bit for bit, the host's `cases/cavity_paper.toml` scaled by
/// `Scene::scaled(natural_units(…))`.
#[test]
fn natural_unit_paper_cavity_equals_the_hosts_scaled_case() {
    let scene = wcsph::scenes::case::load(&wcsph_tests::repo("cases/cavity_paper.toml")).expect("case");
    let units = natural_units(&scene);
    let core_units = scenes::paper_natural_units();
    assert_eq!(
        (units.length, units.time, units.mass),
        (core_units.length, core_units.time, core_units.mass)
    );
    let scaled = scene.scaled(units);
    assert_eq!(
        scenes::paper_cavity_natural(40, PAPER_COLLISION),
        scaled.params
    );
    let mut ours: Vec<(Kind, ParticleInit)> = Vec::new();
    scenes::paper_cavity_particles(40, |k, p| {
        ours.push((k, scenes::scale_particle(p, core_units)))
    });
    assert_eq!(ours.len(), scaled.particles.len());
    for (i, ((k, p), q)) in ours.iter().zip(&scaled.particles).enumerate() {
        assert_eq!(*k, q.kind, "particle {i}");
        assert_eq!(
            (p.x, p.v, p.rho, p.mass),
            (q.x, q.v, q.rho, q.mass),
            "particle {i}"
        );
    }
}

/// I32F32 fixed point on the FPU-less thumbv6m build (mps2-an385, 40 × 40 cavity in natural
/// units): no floating point in the step, and the same bits as the host's `Fix` run of the
/// scaled case file. Fixed point on an M0 is slow under QEMU (software 64 × 64 → 128-bit
/// products and divisions, about 5 s of CPU time per step in QEMU, against about 1 s in soft
/// float f32), so this board runs 5 steps; the limit leaves room for a loaded machine.
#[test]
fn fixed_point_thumbv6m_paper_cavity_on_an385_matches_host_bit_for_bit() {
    check(&Board {
        name: "an385",
        backend: "fixed",
        steps: Some(5),
        target: "thumbv6m-none-eabi",
        features: &["an385", "fixed"],
        machine: "mps2-an385",
        per_side: 40,
        limit: Duration::from_secs(480),
    });
}
