//! Determinism: the state digest is a function of the scene, the step count and the scalar
//! backend alone (docs/embedded.md). The same digest
//!
//! - across repeated runs, after every step (f32, f64, micromath, fixed);
//! - across a checkpoint (`World::state`, copied out) and a restore (`World::restore`) in the
//!   middle of a run, into a world of another capacity;
//! - across capacities (`N`, `C`, `A` of `World`): the unused slots never enter a sum;
//! - between a debug build (opt-level 0, overflow checks, `core/examples/digest.rs` built by
//!   `cargo build` into `target/determinism-debug`) and this optimised in-process build;
//! - on x86-64, between a release build of the example for this machine's widest vectors
//!   (`-C target-cpu=native`, into `target/determinism-native`) and this baseline build: the
//!   pair loops' SIMD lanes give the same bits at any width.
//!
//! Thread counts are covered by `threads.rs`, other targets by `embedded.rs`.

use std::path::PathBuf;
use std::process::Command;

use wcsph::scenes::Scene;
use wcsph_core::real::{Approx32, Fix};
use wcsph_core::scenes::{self, PAPER_COLLISION};
use wcsph_core::{Kind, ParticleInit, Real, State, World};
use wcsph_tests::repo;

/// The 40 × 40 paper cavity.
const PER_SIDE: u32 = 40;
/// Capacity of the cavity exactly (what the firmware uses).
const N: usize = scenes::paper_cavity_len(PER_SIDE);
const C: usize = scenes::paper_cavity_cells(PER_SIDE);

/// Runs `f` on a thread with room for a few worlds on its stack.
fn big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(128 << 20)
        .spawn(f)
        .expect("thread starts")
        .join()
        .expect("world thread")
}

/// The paper cavity in `R`: SI units for the IEEE types, natural units otherwise (as the
/// digest example, the firmware and `wcsph backends` build it).
fn build<R: Real, const N2: usize, const C2: usize, const A: usize>(
    w: &mut World<R, N2, C2, A>,
    natural: bool,
) {
    if natural {
        scenes::build_paper_cavity_natural(w, PER_SIDE, PAPER_COLLISION).expect("scene builds");
    } else {
        scenes::build_paper_cavity(w, PER_SIDE, PAPER_COLLISION).expect("scene builds");
    }
}

/// Digests after steps 0..=steps of the paper cavity in `R`.
fn cavity_digests<R: Real>(steps: u64, natural: bool) -> Vec<u64> {
    let mut w = Box::new(World::<R, N, C>::new());
    build(&mut *w, natural);
    let mut d = vec![w.digest()];
    for _ in 0..steps {
        let r = w.step().expect("steps");
        assert_eq!(r.non_finite, 0, "step {}", r.step);
        d.push(w.digest());
    }
    d
}

fn repeatable<R: Real>(name: &str, steps: u64, natural: bool) -> Vec<u64> {
    let runs: Vec<Vec<u64>> = (0..3)
        .map(|_| cavity_digests::<R>(steps, natural))
        .collect();
    assert_eq!(runs[0], runs[1], "{name}: run 1 vs run 2");
    assert_eq!(runs[0], runs[2], "{name}: run 1 vs run 3");
    // the digest follows the state: every step changes it
    for k in 1..runs[0].len() {
        assert_ne!(
            runs[0][k],
            runs[0][k - 1],
            "{name}: digest unchanged at step {k}"
        );
    }
    runs[0].clone()
}

#[test]
fn repeated_runs_give_the_same_digest_in_every_backend() {
    big_stack(|| {
        let f32s = repeatable::<f32>("f32", 60, false);
        let f64s = repeatable::<f64>("f64", 60, false);
        let approx = repeatable::<Approx32>("micromath", 60, true);
        let fixed = repeatable::<Fix>("fixed", 30, true);
        // four different computations: no two agree after the first step
        let last = |v: &[u64], k: usize| v[k];
        let ends = [
            last(&f32s, 30),
            last(&f64s, 30),
            last(&approx, 30),
            last(&fixed, 30),
        ];
        for i in 0..4 {
            for j in i + 1..4 {
                assert_ne!(
                    ends[i], ends[j],
                    "backends {i} and {j} gave the same digest"
                );
            }
        }
    });
}

/// The host's run loop (case file, presets, engine) twice: the same final digest.
#[test]
fn repeated_host_runs_of_a_case_give_the_same_digest() {
    use wcsph::engine::run::{run, RunOptions};
    let mut s = wcsph::scenes::case::load(&repo("cases/cavity_liu.toml")).expect("case");
    s.steps = 100;
    let opts = RunOptions {
        threads: 1,
        ..RunOptions::default()
    };
    let a = run(&s, &opts).expect("run").final_digest;
    let b = run(&s, &opts).expect("run").final_digest;
    assert_eq!(a, b);
}

/// A checkpoint as a file would hold it: the state's arrays copied out of the world.
struct Checkpoint<R> {
    step: u64,
    kind: Vec<Kind>,
    v: [Vec<R>; 11],
}

impl<R: Real> Checkpoint<R> {
    fn save(s: &State<'_, R>) -> Self {
        Self {
            step: s.step,
            kind: s.kind.to_vec(),
            v: [
                s.x, s.y, s.vx, s.vy, s.rho, s.drho, s.ax, s.ay, s.u, s.du, s.mass,
            ]
            .map(<[R]>::to_vec),
        }
    }
    fn state(&self) -> State<'_, R> {
        let [x, y, vx, vy, rho, drho, ax, ay, u, du, mass] = &self.v;
        State {
            step: self.step,
            kind: &self.kind,
            x,
            y,
            vx,
            vy,
            rho,
            drho,
            ax,
            ay,
            u,
            du,
            mass,
        }
    }
}

/// Runs `total` steps straight, and `half` steps, checkpoint, restore into a world of another
/// capacity, `total - half` more: the digests agree after every step of the second half.
fn restore_check<R: Real>(
    name: &str,
    params: &wcsph_core::Params,
    parts: &[(Kind, ParticleInit)],
    half: u64,
    total: u64,
) {
    fn fill<R: Real, const N2: usize, const C2: usize, const A: usize>(
        w: &mut World<R, N2, C2, A>,
        params: &wcsph_core::Params,
        parts: &[(Kind, ParticleInit)],
    ) {
        w.configure(params).expect("configure");
        for (k, p) in parts {
            match k {
                Kind::Fluid => w.push_fluid(p),
                Kind::Wall => w.push_wall(p),
            }
            .expect("push");
        }
    }
    let mut a = Box::new(World::<R, 2048, 4096, 2048>::new());
    fill(&mut *a, params, parts);
    let mut straight = Vec::new();
    let mut saved = None;
    for k in 1..=total {
        a.step().expect("step");
        straight.push(a.digest());
        if k == half {
            saved = Some(Checkpoint::save(&a.state()));
        }
    }
    let saved = saved.expect("checkpoint taken");
    // another capacity: as small as the scene allows (the auxiliary arrays only if it needs them)
    let mut b = Box::new(World::<R, 2048, 1024, 2048>::new());
    b.restore(params, &saved.state()).expect("restore");
    assert_eq!(
        b.digest(),
        straight[half as usize - 1],
        "{name}: digest right after restore"
    );
    for k in half + 1..=total {
        b.step().expect("step");
        assert_eq!(
            b.digest(),
            straight[k as usize - 1],
            "{name}: step {k} after a restore at {half}"
        );
    }
}

fn scene_parts(s: &Scene) -> Vec<(Kind, ParticleInit)> {
    s.particles
        .iter()
        .map(|p| {
            let k = p.kind;
            (
                k,
                ParticleInit {
                    x: p.x,
                    v: p.v,
                    rho: p.rho,
                    mass: p.mass,
                },
            )
        })
        .collect()
}

#[test]
fn checkpoint_and_restore_mid_run_continue_bit_for_bit() {
    big_stack(|| {
        // the paper cavity (continuity density, collision wall, no auxiliary arrays) ...
        let paper = wcsph::scenes::case::load(&repo("cases/cavity_paper.toml")).expect("case");
        let parts = scene_parts(&paper);
        restore_check::<f32>("paper f32", &paper.params, &parts, 40, 80);
        // ... in fixed point, natural units
        let nat = paper.scaled(wcsph::scenes::natural_units(&paper));
        restore_check::<Fix>("paper fixed", &nat.params, &scene_parts(&nat), 10, 20);
        // the Liu & Liu cavity (summation density, XSPH: the auxiliary arrays are in use)
        let liu = wcsph::scenes::case::load(&repo("cases/cavity_liu.toml")).expect("case");
        restore_check::<f32>("liu f32", &liu.params, &scene_parts(&liu), 40, 80);
        restore_check::<f64>("liu f64", &liu.params, &scene_parts(&liu), 20, 40);
    });
}

/// The capacity is not part of the computation: the exact-fit world the firmware uses, a host
/// preset with the auxiliary arrays and a bigger grid give the same digest at every step.
#[test]
fn capacity_does_not_change_the_digest() {
    big_stack(|| {
        let exact = cavity_digests::<f32>(40, false);
        let mut w = Box::new(World::<f32, 8192, 16384, 8192>::new());
        build(&mut *w, false);
        let mut d = vec![w.digest()];
        for _ in 0..40 {
            w.step().expect("steps");
            d.push(w.digest());
        }
        assert_eq!(exact, d);
    });
}

/// The digest of an empty world `w` filled with `parts` under `params`, then after each of
/// `steps` steps.
fn step_digests<R: Real, St: wcsph_core::Storage>(
    w: &mut wcsph_core::WorldIn<R, St>,
    params: &wcsph_core::Params,
    parts: &[(Kind, ParticleInit)],
    steps: u64,
) -> Vec<u64> {
    w.configure(params).expect("configure");
    for (k, p) in parts {
        w.push(*k, p).expect("push");
    }
    let mut d = vec![w.digest()];
    for _ in 0..steps {
        w.step().expect("steps");
        d.push(w.digest());
    }
    d
}

/// The storage is not part of the computation: the host's heap-backed world of the scene's
/// exact capacities (`wcsph::engine::sim::world_for`, [`wcsph_core::Heap`]) and a
/// fixed-capacity world of other capacities give the same digest at every step, for scenes
/// with and without the auxiliary arrays (the paper cavity; the Liu & Liu cavity with
/// summation density and XSPH; the accurate Re = 100 cavity with generalised walls, transport
/// velocity and δ⁺ shifting; the dam break with Lennard-Jones walls), in f32 and f64.
#[test]
fn heap_storage_does_not_change_the_digest() {
    fn compare<R: Real + Send>(case: &str, set: &[&str], steps: u64) {
        let sets: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let scene = wcsph::scenes::overrides::load(&repo(case), &sets).expect("case");
        let parts = scene_parts(&scene);
        let params = scene.params;
        let mut heap = wcsph::engine::sim::world_for::<R>(&scene, 0).expect("heap world");
        let cap = heap.capacities();
        assert_eq!(cap.particles, parts.len(), "{case}: exactly the scene's particles");
        assert_eq!(cap.aux, if params.needs_auxiliary() { parts.len() } else { 0 }, "{case}");
        assert_eq!(cap.strain, if params.needs_strain() { parts.len() } else { 0 }, "{case}");
        let fixed = big_stack(move || {
            let mut w = Box::new(World::<R, 8192, 16384, 8192>::new());
            step_digests(&mut *w, &params, &parts, steps)
        });
        let mut d = vec![heap.digest()];
        for _ in 0..steps {
            heap.step().expect("steps");
            d.push(heap.digest());
        }
        assert_eq!(fixed, d, "{case} {set:?}: heap and fixed storage");
        assert!(fixed.windows(2).all(|w| w[0] != w[1]), "{case}: the state moves");
    }
    compare::<f32>("cases/cavity_paper.toml", &[], 30);
    compare::<f64>("cases/cavity_paper.toml", &[], 10);
    compare::<f32>("cases/cavity_liu.toml", &[], 20);
    compare::<f32>("cases/cavity_re100_accurate.toml", &[], 20);
    compare::<f32>("cases/dam_break.toml", &["wall.model=lennard-jones"], 20);
}

/// The pair list is not part of the computation: a world whose batched passes read each
/// particle's pairs from the list filled once per step, one without a list (every pass scans)
/// and one whose rows are too short for most particles (those scanned, the rest listed) give
/// the same digest at every step. Scenes with two or more batched passes for a kind of
/// particle: the stress viscosity (the paper cavity, walls as sources); the generalised wall
/// with the transport velocity; δ⁺-SPH with the generalised wall in a channel periodic in x
/// (the cylinder with a fringe) and in x and y (Sohankar's open channel), whose pairs across
/// the periodic bounds carry the shift of their image.
#[test]
fn pair_list_does_not_change_the_digest() {
    use wcsph_core::{Capacity, Heap, WorldIn};
    fn compare<R: Real + Send>(case: &str, set: &[&str], steps: u64, short: usize) {
        let sets: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let mut scene = wcsph::scenes::overrides::load(&repo(case), &sets).expect("case");
        let parts = scene_parts(&scene);
        let params = scene.params;
        assert_eq!(wcsph::engine::sim::capacity_for(&scene, 0).expect("capacity").pairs, 0, "{case}: no list unless asked");
        scene.pair_list = true;
        let cap = wcsph::engine::sim::capacity_for(&scene, 0).expect("capacity");
        assert!(cap.pairs > 0, "{case}: `--pair-list` gives the scene a pair list");
        let run = |pairs: usize| {
            let (parts, params) = (parts.clone(), params);
            big_stack(move || {
                let mut w = WorldIn::<R, Heap>::with_capacity(Capacity { pairs, ..cap }).expect("world");
                assert_eq!(w.capacities().pairs, pairs);
                step_digests(&mut w, &params, &parts, steps)
            })
        };
        let listed = run(cap.pairs);
        assert_eq!(listed, run(0), "{case}: with and without the pair list");
        assert_eq!(listed, run(short), "{case}: rows of {short} pairs");
        assert!(listed.windows(2).all(|w| w[0] != w[1]), "{case}: the state moves");
    }
    compare::<f32>("cases/cavity_paper.toml", &[], 20, 30);
    compare::<f64>("cases/cavity_paper.toml", &[], 5, 30);
    compare::<f32>("cases/cavity_re100_accurate.toml", &[], 15, 24);
    compare::<f32>("cases/square_cylinder_fringe_8.toml", &[], 5, 24);
    compare::<f32>("cases/square_cylinder_open_8.toml", &[], 3, 24);
    // a scene that scans each particle once per step pays nothing for the flag
    let mut dam = wcsph::scenes::overrides::load(&repo("cases/dam_break.toml"), &[]).expect("case");
    dam.pair_list = true;
    assert_eq!(wcsph::engine::sim::capacity_for(&dam, 0).expect("capacity").pairs, 0, "dam break: one pass, no list");
}

/// `core/examples/digest.rs` built with `cargo build` (the dev profile: opt-level 0, debug
/// assertions and overflow checks) into its own target directory.
fn debug_example() -> PathBuf {
    example("target/determinism-debug", &["--features", "micromath,fixed"], None, "debug")
}

/// `core/examples/digest.rs` built into `dir` with the extra cargo arguments `args` and, if
/// given, `RUSTFLAGS`; `profile` names the output folder (`debug` or `release`).
fn example(dir: &str, args: &[&str], rustflags: Option<&str>, profile: &str) -> PathBuf {
    let root = repo("");
    let target_dir = root.join(dir);
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["build", "-p", "wcsph-core", "--example", "digest"])
        .args(args)
        .current_dir(&root)
        .env("CARGO_TARGET_DIR", &target_dir)
        // the profile as written: no flags or profile overrides from the outer build
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_RUSTFLAGS")
        .env_remove("CARGO_PROFILE_DEV_OPT_LEVEL")
        .env_remove("CARGO_PROFILE_DEV_DEBUG_ASSERTIONS")
        .env_remove("CARGO_PROFILE_DEV_OVERFLOW_CHECKS");
    if let Some(flags) = rustflags {
        cmd.env("RUSTFLAGS", flags);
    }
    let status = cmd.status().expect("cargo runs");
    assert!(
        status.success(),
        "the digest example does not build ({profile}, {args:?}, {rustflags:?})"
    );
    let exe = target_dir
        .join(profile)
        .join("examples")
        .join(format!("digest{}", std::env::consts::EXE_SUFFIX));
    assert!(exe.is_file(), "no example at {}", exe.display());
    exe
}

/// Runs the debug example and returns its `digest=` and `ke_bits=` fields.
fn debug_digest(exe: &std::path::Path, steps: u64, backend: &str) -> (u64, u64) {
    example_digest(exe, steps, backend, "debug")
}

/// Runs a digest example built in `profile` and returns its `digest=` and `ke_bits=` fields.
fn example_digest(exe: &std::path::Path, steps: u64, backend: &str, profile: &str) -> (u64, u64) {
    let out = Command::new(exe)
        .args([PER_SIDE.to_string(), steps.to_string(), backend.to_string()])
        .output()
        .expect("the example runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "digest example ({backend}) failed: {:?}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(&format!("profile={profile}")),
        "not a {profile} build: {stdout}"
    );
    let field = |key: &str| {
        let v = stdout
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key} in {stdout}"));
        u64::from_str_radix(v, 16).unwrap_or_else(|e| panic!("{key}{v}: {e}"))
    };
    (field("digest="), field("ke_bits="))
}

/// In-process (this test binary, opt-level 3) digest and kinetic-energy bits.
fn release_digest<R: Real>(steps: u64, natural: bool) -> (u64, u64) {
    big_stack(move || {
        let mut w = Box::new(World::<R, N, C>::new());
        build(&mut *w, natural);
        let mut ke = 0.0f64;
        for _ in 0..steps {
            ke = w.step().expect("steps").kinetic_energy;
        }
        (w.digest(), ke.to_bits())
    })
}

#[test]
fn debug_build_gives_the_optimised_builds_digest() {
    let exe = debug_example();
    let steps = 20;
    for (backend, release) in [
        ("f32", release_digest::<f32>(steps, false)),
        ("f64", release_digest::<f64>(steps, false)),
        ("micromath", release_digest::<Approx32>(steps, true)),
        ("fixed", release_digest::<Fix>(steps, true)),
    ] {
        let debug = debug_digest(&exe, steps, backend);
        eprintln!(
            "{backend}: debug digest {:016x}, optimised {:016x}",
            debug.0, release.0
        );
        assert_eq!(
            debug, release,
            "{backend}: debug build vs optimised build after {steps} steps"
        );
    }
}

/// The pair loops compute their terms in SIMD lanes: a release build for this machine's widest
/// vectors (`-C target-cpu=native`, AVX-512 on the CI machines) with the host's square roots
/// (`std`) gives the digests of this test binary (baseline x86-64, SSE2) in every backend.
#[cfg(target_arch = "x86_64")]
#[test]
fn a_build_for_wider_vectors_gives_the_same_digest() {
    let exe = example(
        "target/determinism-native",
        &["--release", "--features", "micromath,fixed,std"],
        Some("-C target-cpu=native"),
        "release",
    );
    let steps = 20;
    for (backend, baseline) in [
        ("f32", release_digest::<f32>(steps, false)),
        ("f64", release_digest::<f64>(steps, false)),
        ("micromath", release_digest::<Approx32>(steps, true)),
        ("fixed", release_digest::<Fix>(steps, true)),
    ] {
        let native = example_digest(&exe, steps, backend, "release");
        eprintln!("{backend}: native digest {:016x}, baseline {:016x}", native.0, baseline.0);
        assert_eq!(native, baseline, "{backend}: native build vs baseline after {steps} steps");
    }
}
