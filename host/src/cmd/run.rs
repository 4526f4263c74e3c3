//! `wcsph run` and `wcsph resume`: one case file through the engine, its outputs in a directory.

use std::path::PathBuf;

use anyhow::Result;

use crate::engine::checkpoint::Origin;
use crate::engine::run::{self, Precision, RunOptions};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output directory (default out/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Wall model, overriding the case.
    #[arg(long, value_parser = crate::cli::wall_names())]
    pub wall: Option<String>,
    /// Steps, overriding the case.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Write particles and a log row every N steps (0: final state only), overriding the case.
    #[arg(long)]
    pub output_every: Option<u64>,
    /// Run even if dt exceeds a stability limit.
    #[arg(long)]
    pub allow_unstable: bool,
    /// Also write VTK files.
    #[arg(long)]
    pub vtk: bool,
    /// Compute in f64 instead of f32.
    #[arg(long)]
    f64: bool,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Threads for the particle loops (0: all cores). Results are bit-identical for any count.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Re-sort fluid particles into cell order every N steps (0: never), instead of the case's
    /// `[time] sort_every` (default 0). Part of the numerics: the digest depends on it.
    #[arg(long)]
    pub sort_every: Option<u64>,
    /// Divide every spacing by K (K² times the particles, same geometry and end time).
    #[arg(long, default_value_t = 1)]
    pub refine: u32,
    /// Write a checkpoint (DIR/checkpoint.bin, atomic) every N steps; `wcsph resume DIR` continues.
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Set a case key before the case is validated, e.g. `--set time.dt=1e-4`,
    /// `--set wall.collision.r0=0.1`, `--set probe[0].points=50` (repeatable, applied in order).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Keep a pair list shared by the step's pair passes: faster where a step scans the same
    /// particles twice or more (the stress viscosity, the generalised walls), at 4 B per pair
    /// and particle (`wcsph info` prints how many). The results are the same bits either way.
    #[arg(long)]
    pub pair_list: bool,
}

fn execute(
    scene: &crate::scenes::Scene,
    origin: &Origin,
    out: PathBuf,
    threads: usize,
    json: bool,
    sort_every: Option<u64>,
    resume: Option<crate::engine::checkpoint::Checkpoint>,
) -> Result<()> {
    anyhow::ensure!(
        origin.checkpoint_every == 0 || origin.refine >= 1,
        "--checkpoint-every needs a case file"
    );
    // a decomposed run: every rank runs the same loop; rank 0 writes the outputs, the others
    // write theirs into a scratch directory that is removed at the end
    #[cfg(feature = "mpi")]
    let _universe = crate::engine::distributed::init()?;
    #[cfg(feature = "mpi")]
    let (rank, ranks) = crate::engine::distributed::ranks().unwrap_or((0, 1));
    #[cfg(not(feature = "mpi"))]
    let (rank, ranks) = (0usize, 1usize);
    let scratch = (rank > 0).then(|| std::env::temp_dir().join(format!("wcsph-rank{rank}-{}", std::process::id())));
    if let Some(dir) = &scratch {
        std::fs::create_dir_all(dir)?;
        if resume.is_some() {
            // the observers continue the run's files: give them copies (particle dumps excepted)
            for entry in std::fs::read_dir(&out)? {
                let p = entry?.path();
                let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if p.is_file() && !name.starts_with("particles_") {
                    std::fs::copy(&p, dir.join(name))?;
                }
            }
        }
    }
    let opts = RunOptions {
        out: Some(scratch.clone().unwrap_or_else(|| out.clone())),
        allow_unstable: origin.allow_unstable,
        progress: rank == 0,
        precision: if origin.f64 { Precision::F64 } else { Precision::F32 },
        threads,
        sort_every,
        checkpoint_every: origin.checkpoint_every,
        origin: Some(origin.clone()),
        resume,
    };
    let res = run::run(scene, &opts);
    if let Some(dir) = &scratch {
        let _ = std::fs::remove_dir_all(dir);
    }
    let s = res?;
    if rank > 0 {
        return Ok(());
    }
    if ranks > 1 {
        eprintln!("{ranks} MPI ranks");
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!(
            "{}: {} fluid + {} wall particles, {} steps ({} s simulated) with wall model {}\n  \
             {:.2} s, {:.3e} particle-steps/s; penetrations {} (max {}), out of domain {} (max {}); \
             digest {}\n  output in {}",
            s.name,
            s.fluid_particles,
            s.wall_particles,
            s.steps,
            s.simulated_time,
            s.wall_model,
            s.wall_seconds,
            s.particle_steps_per_second,
            s.penetrations,
            s.max_penetrations,
            s.out_of_domain,
            s.max_out_of_domain,
            s.final_digest,
            out.display()
        );
    }
    Ok(())
}

/// Arguments of `wcsph resume`.
#[derive(clap::Args, Debug)]
pub struct ResumeArgs {
    /// The run's output directory (holding checkpoint.bin).
    pub dir: PathBuf,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// End at this step instead of the run's own end (e.g. to stop short of a blow-up, or to
    /// run on past the planned end).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Write particles and a log row every N steps from here on (0: final state only); the
    /// numerics, and so the digest, do not depend on it.
    #[arg(long)]
    pub output_every: Option<u64>,
    /// Write a checkpoint every N steps from here on (0: none).
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Re-sort the fluid particles into cell order every N steps from here on (0: never),
    /// instead of the run's own interval. It restores the memory order a long run loses as the
    /// flow mixes its particles, but it is part of the numerics: the sums meet their terms in
    /// another order, so the digest from here on differs from the uninterrupted run's.
    #[arg(long)]
    pub sort_every: Option<u64>,
    /// Keep a pair list shared by the step's pair passes (as `wcsph run --pair-list`; not part
    /// of the numerics, so a run may be resumed with it or without).
    #[arg(long)]
    pub pair_list: bool,
}

/// `wcsph run`.
pub fn run(a: RunArgs) -> Result<()> {
    let text = crate::scenes::case::read(&a.case)?;
    let origin = Origin {
        case_path: a.case.display().to_string(),
        case_text: text,
        wall: a.wall.clone(),
        steps: a.steps,
        output_every: a.output_every,
        refine: a.refine,
        vtk: a.vtk,
        f64: a.f64,
        allow_unstable: a.allow_unstable,
        // the engine records the interval the run uses (the flag's, else the case's)
        sort_every: 0,
        checkpoint_every: a.checkpoint_every,
        sets: a.sets.clone(),
    };
    let mut scene = crate::engine::scene_of(&origin)?;
    scene.pair_list = a.pair_list;
    let out = a.out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    execute(&scene, &origin, out, a.threads, a.json, a.sort_every, None)
}

/// `wcsph resume`.
pub fn resume(a: ResumeArgs) -> Result<()> {
    let ResumeArgs { dir, threads, json, steps, output_every, checkpoint_every, sort_every, pair_list } = a;
    let ck = crate::engine::checkpoint::read(&dir)?;
    let mut origin = ck.origin.clone();
    if let Some(n) = steps {
        anyhow::ensure!(
            n > ck.step,
            "--steps {n}: the checkpoint in {} is at step {}; the run must end after it",
            dir.display(),
            ck.step
        );
        origin.steps = Some(n);
    }
    if output_every.is_some() {
        origin.output_every = output_every;
    }
    if let Some(n) = checkpoint_every {
        origin.checkpoint_every = n;
    }
    if let Some(n) = sort_every {
        if n != origin.sort_every {
            eprintln!(
                "note: re-sorting every {n} steps from step {} (the run's own interval: {}); the \
                 digest from here on differs from the uninterrupted run's",
                ck.step, origin.sort_every
            );
        }
        origin.sort_every = n;
    }
    let mut scene = crate::engine::scene_of(&origin)?;
    scene.pair_list = pair_list;
    execute(&scene, &origin, dir, threads, json, Some(origin.sort_every), Some(ck))
}
