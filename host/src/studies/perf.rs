//! Throughput (`wcsph bench --perf`) of the step, per stage, across sizes and thread counts.
//!
//! For each case (default the paper cavity and the dam break) and each target particle count
//! (default 10⁴, 10⁵, 10⁶; `--quick` 10³, 10⁴), the case is refined by the integer
//! `k = round(sqrt(target / particles at k = 1))` (`wcsph run --refine K`, host/src/scenes/refine.rs),
//! so the particle counts are about the targets. Each size is stepped from the same state for
//! every repeat and thread count: the state is saved once, and each measured run restores it
//! and takes `steps` steps, the thread counts interleaved so that their ratio is taken under
//! the same load. The first round is a warm-up and is not counted; the figures are medians
//! over the `--repeats` rounds that follow. Every run of a size ends with the same digest,
//! whatever the thread count: this is checked, and a mismatch is an error.
//!
//! Steps per run: `ceil(budget / particles)` with a budget of 1.5 M particle-steps (`--quick`:
//! 10⁵), so that each run takes about a second whatever the size.
//!
//! Stage times come from the core's stage hook ([`wcsph_core::Executor::stage`]) through
//! [`crate::engine::sim::Timed`], which reads the clock between stages and changes nothing else.
//! Pair interactions are the fluid–neighbour pairs of the force loop ([`StepReport::pairs`]),
//! one per ordered pair and step (the strain-rate or continuity loop visits the same pairs
//! again). Bytes per particle: the static memory of the world used divided by the particles.
//!
//! Writes `perf.csv` to `--out` and prints a table. Wall times depend on the machine and its
//! load: this is a benchmark, not a test.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use wcsph_core::Stage;

use crate::engine::{self, Policy};
use crate::engine::sim::{self, Engine, StageClock, Threads};
use std::sync::Arc;

/// Stage columns of perf.csv, in step order (the host's sort first).
pub const STAGES: [&str; 10] = [
    "sort", "predict", "bin", "density", "eos", "strain", "forces", "reduce", "integrate", "diagnose",
];

/// What `--perf` measures.
#[derive(Clone, Debug)]
pub struct PerfArgs {
    /// Case files.
    pub cases: Vec<PathBuf>,
    /// Target particle counts.
    pub targets: Vec<usize>,
    /// Thread counts.
    pub threads: Vec<usize>,
    /// Measured rounds (after one warm-up round).
    pub repeats: usize,
    /// Particle-steps per run.
    pub budget: f64,
    /// Cell-order sort every this many steps within a run (0: never, as `wcsph run`).
    pub sort_every: u64,
    /// Keep the pair list shared by the step's pair passes ([`crate::scenes::Scene::pair_list`]).
    pub pair_list: bool,
    /// Output directory.
    pub out: PathBuf,
}

impl PerfArgs {
    /// The defaults, or the `--quick` ones.
    pub fn new(quick: bool, out: PathBuf) -> Self {
        Self {
            cases: vec![PathBuf::from("cases/cavity_paper.toml"), PathBuf::from("cases/dam_break.toml")],
            targets: if quick { vec![1_000, 10_000] } else { vec![10_000, 100_000, 1_000_000] },
            threads: vec![1, 2],
            repeats: if quick { 3 } else { 5 },
            budget: if quick { 1.0e5 } else { 1.5e6 },
            sort_every: 0,
            pair_list: false,
            out,
        }
    }
}

/// One row of perf.csv: a case at one size and thread count.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PerfRow {
    /// Case name.
    pub case: String,
    /// Refinement factor.
    pub refine: u32,
    /// Particles (fluid + wall).
    pub particles: usize,
    /// Fluid particles.
    pub fluid: usize,
    /// Threads.
    pub threads: usize,
    /// Steps per run.
    pub steps: u64,
    /// Measured runs.
    pub repeats: usize,
    /// Median seconds per step.
    pub step_s: f64,
    /// Fastest run's seconds per step.
    pub step_s_min: f64,
    /// Particles / median step time.
    pub particle_steps_per_s: f64,
    /// Force-loop pairs per step.
    pub pairs_per_step: f64,
    /// Pairs per step / median step time.
    pub pair_interactions_per_s: f64,
    /// Median step time per particle (ns).
    pub ns_per_particle_step: f64,
    /// Median step time per force-loop pair (ns).
    pub ns_per_pair: f64,
    /// Median step time at 1 thread / this row's (1 for the 1-thread row).
    pub speedup: f64,
    /// Static world bytes / particles.
    pub bytes_per_particle: f64,
    /// Median seconds per step in the host's cell-order sort.
    pub sort_s: f64,
    /// Median seconds per step in each core stage.
    pub predict_s: f64,
    /// Binning.
    pub bin_s: f64,
    /// Density / continuity (when not fused).
    pub density_s: f64,
    /// EOS.
    pub eos_s: f64,
    /// Strain rate (+ continuity).
    pub strain_s: f64,
    /// Forces.
    pub forces_s: f64,
    /// Reductions.
    pub reduce_s: f64,
    /// Integration.
    pub integrate_s: f64,
    /// Step report.
    pub diagnose_s: f64,
    /// Digest after each run (equal for every run of a size).
    pub digest: String,
}

impl PerfRow {
    /// The stage times in [`STAGES`] order.
    pub fn stages(&self) -> [f64; 10] {
        [
            self.sort_s,
            self.predict_s,
            self.bin_s,
            self.density_s,
            self.eos_s,
            self.strain_s,
            self.forces_s,
            self.reduce_s,
            self.integrate_s,
            self.diagnose_s,
        ]
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The refinement factor that brings a case of `n1` particles nearest `target`.
pub fn refine_for(n1: usize, target: usize) -> u32 {
    let k = (target as f64 / n1.max(1) as f64).sqrt().round();
    k.max(1.0) as u32
}

/// One measured run: restore, `steps` timed steps. Returns (seconds, stage seconds, pairs, digest).
fn one_run(
    e: &mut dyn Engine,
    params: &wcsph_core::Params,
    saved: &(u64, Vec<Vec<u64>>),
    steps: u64,
    threads: &Threads,
    sort_every: u64,
    clock: &Arc<StageClock>,
) -> Result<(f64, [f64; Stage::COUNT], u64, u64)> {
    e.restore_arrays(params, saved.0, &saved.1)?;
    clock.reset();
    let policy = Policy {
        end_step: saved.0 + steps,
        dt: params.dt,
        sort_every,
        clock: Some(Arc::clone(clock)),
        ..Default::default()
    };
    let outcome = engine::drive(e, params, threads, &policy, None, &mut [])?;
    if !outcome.stop.completed() {
        bail!("{}", outcome.stop);
    }
    Ok((outcome.session_seconds, clock.seconds(), outcome.stats.pairs, e.digest()))
}

/// Measures one case at one refinement; returns a row per thread count.
fn measure(path: &Path, k: u32, a: &PerfArgs, pools: &[Threads]) -> Result<Vec<PerfRow>> {
    let mut scene = crate::scenes::refine::load(path, k)?;
    scene.pair_list = a.pair_list;
    let n = scene.particles.len();
    let steps = ((a.budget / n as f64).ceil() as u64).max(1);
    eprintln!("bench --perf: {} ×{k}: {n} particles, {steps} steps per run ...", scene.name);
    let params = scene.params;
    let nt = pools.len();
    sim::with_engine::<f32, _, _>(&scene, |e| {
        let saved = (e.step_count(), e.state_arrays());
        let clock = Arc::new(StageClock::default());
        // times[t] = per-round (seconds, stages, pairs)
        let mut times: Vec<Vec<(f64, [f64; Stage::COUNT], u64)>> = vec![Vec::new(); nt];
        let mut digest: Option<u64> = None;
        for round in 0..=a.repeats {
            for (t, threads) in pools.iter().enumerate() {
                let (s, st, p, d) = one_run(e, &params, &saved, steps, threads, a.sort_every, &clock)?;
                match digest {
                    None => digest = Some(d),
                    Some(d0) if d0 != d => bail!(
                        "{}: digest {d:016x} with {} threads differs from {d0:016x}",
                        scene.name,
                        threads.count()
                    ),
                    _ => {}
                }
                if round > 0 {
                    times[t].push((s, st, p));
                }
            }
        }
        let bytes = e.static_bytes() as f64 / n as f64;
        let mut rows = Vec::new();
        let mut base = f64::NAN;
        for (t, threads) in pools.iter().enumerate() {
            let per_step: Vec<f64> = times[t].iter().map(|r| r.0 / steps as f64).collect();
            let step_s = median(&mut per_step.clone());
            let step_s_min = per_step.iter().copied().fold(f64::INFINITY, f64::min);
            let pairs = times[t].first().map_or(0, |r| r.2) as f64 / steps as f64;
            let mut stage = [0.0; Stage::COUNT];
            for (s, v) in stage.iter_mut().enumerate() {
                let mut xs: Vec<f64> = times[t].iter().map(|r| r.1[s] / steps as f64).collect();
                *v = median(&mut xs);
            }
            if t == 0 {
                base = step_s;
            }
            let sp = if threads.count() == pools[0].count() { 1.0 } else { base / step_s };
            rows.push(PerfRow {
                case: scene.name.clone(),
                refine: k,
                particles: n,
                fluid: scene.n_fluid(),
                threads: threads.count(),
                steps,
                repeats: a.repeats,
                step_s,
                step_s_min,
                particle_steps_per_s: n as f64 / step_s,
                pairs_per_step: pairs,
                pair_interactions_per_s: pairs / step_s,
                ns_per_particle_step: 1e9 * step_s / n as f64,
                ns_per_pair: if pairs > 0.0 { 1e9 * step_s / pairs } else { f64::NAN },
                speedup: sp,
                bytes_per_particle: bytes,
                sort_s: stage[Stage::Done as usize],
                predict_s: stage[Stage::Predict as usize],
                bin_s: stage[Stage::Bin as usize],
                density_s: stage[Stage::Density as usize],
                eos_s: stage[Stage::Eos as usize],
                strain_s: stage[Stage::Strain as usize],
                forces_s: stage[Stage::Forces as usize],
                reduce_s: stage[Stage::Reduce as usize],
                integrate_s: stage[Stage::Integrate as usize],
                diagnose_s: stage[Stage::Diagnose as usize],
                digest: format!("{:016x}", digest.unwrap_or(0)),
            });
        }
        Ok(rows)
    })
}

/// Runs `wcsph bench --perf`.
pub fn run(a: &PerfArgs) -> Result<Vec<PerfRow>> {
    anyhow::ensure!(a.repeats >= 1, "--repeats must be at least 1");
    anyhow::ensure!(!a.threads.is_empty(), "--threads needs at least one count");
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let pools = a.threads.iter().map(|&t| Threads::new(t)).collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    for path in &a.cases {
        let n1 = crate::scenes::case::load(path)?.particles.len();
        let mut ks: Vec<u32> = a.targets.iter().map(|&t| refine_for(n1, t)).collect();
        ks.dedup();
        for k in ks {
            rows.extend(measure(path, k, a, &pools)?);
            write_csv(&a.out.join("perf.csv"), &rows)?;
        }
    }
    print_table(&rows);
    println!("\nperf.csv in {}", a.out.display());
    Ok(rows)
}

fn write_csv(path: &Path, rows: &[PerfRow]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// Prints the throughput table, the stage table and the cost per particle-step across sizes.
pub fn print_table(rows: &[PerfRow]) {
    println!(
        "{:<13} {:>3} {:>9} {:>3} {:>6} {:>10} {:>11} {:>11} {:>8} {:>7} {:>6} {:>6}",
        "case", "k", "particles", "thr", "steps", "ms/step", "p-steps/s", "pairs/s", "ns/p-st", "ns/pair", "speedup", "B/part"
    );
    for r in rows {
        println!(
            "{:<13} {:>3} {:>9} {:>3} {:>6} {:>10.3} {:>11.3e} {:>11.3e} {:>8.1} {:>7.2} {:>6.2} {:>6.1}",
            r.case,
            r.refine,
            r.particles,
            r.threads,
            r.steps,
            1e3 * r.step_s,
            r.particle_steps_per_s,
            r.pair_interactions_per_s,
            r.ns_per_particle_step,
            r.ns_per_pair,
            r.speedup,
            r.bytes_per_particle
        );
    }
    println!("\nstage times, ms per step (median), and % of the step:");
    print!("{:<13} {:>9} {:>3}", "case", "particles", "thr");
    for s in STAGES {
        print!(" {:>9}", s);
    }
    println!();
    for r in rows {
        print!("{:<13} {:>9} {:>3}", r.case, r.particles, r.threads);
        let st = r.stages();
        let total: f64 = st.iter().sum();
        for v in st {
            print!(" {:>5.2}/{:>2.0}%", 1e3 * v, 100.0 * v / total.max(1e-300));
        }
        println!();
    }
    // linearity: cost per particle-step at each size relative to the smallest, per case and threads
    println!("\ncost per particle-step relative to the smallest size (1 = linear in N):");
    let mut keys: Vec<(String, usize)> = rows.iter().map(|r| (r.case.clone(), r.threads)).collect();
    keys.dedup();
    keys.sort();
    keys.dedup();
    for (case, t) in keys {
        let sel: Vec<&PerfRow> = rows.iter().filter(|r| r.case == case && r.threads == t).collect();
        if let Some(first) = sel.first() {
            let parts: Vec<String> = sel
                .iter()
                .map(|r| format!("N={}: {:.2}", r.particles, r.ns_per_particle_step / first.ns_per_particle_step))
                .collect();
            println!("  {case}, {t} thread(s): {}", parts.join(", "));
        }
    }
}
