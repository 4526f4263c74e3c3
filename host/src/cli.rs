//! The command line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use crate::checkpoint::Origin;
use crate::run::{self, Precision, RunOptions};
use crate::compare;

/// Weakly-compressible SPH with Lennard-Jones and particle-collision walls.
#[derive(Parser, Debug)]
#[command(name = "wcsph", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a case file.
    Run(RunArgs),
    /// Continue a run from the checkpoint in its output directory.
    Resume {
        /// The run's output directory (holding checkpoint.bin).
        dir: PathBuf,
        /// Threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Print what a case holds and the memory it takes.
    Info(crate::info::Args),
    /// σ between two line probes (SPH against a reference), after the paper's Eq. 28.
    Compare(compare::CompareArgs),
    /// Grid reference solutions.
    #[command(subcommand)]
    Reference(crate::reference_cli::ReferenceCommand),
    /// Run the validation cases against references.
    Validate(crate::validate::Args),
    /// Reproduce the paper's cavity comparison (Table 1, Figs. 4-8).
    Paper(crate::paper::Args),
    /// Speed against error at increasing resolution.
    Bench(crate::bench::Args),
    /// Run a case over a grid of parameter values.
    Sweep(crate::sweep::Args),
    /// The square cylinder in a periodic channel (SPEC §5.2): forces, St, recovery, τ_xy, maps.
    Cylinder(crate::cylinder::Args),
    /// Compare the scalar backends (f64, f32, micromath, fixed) on a cavity case.
    Backends(crate::backends::Args),
    /// Dam break: surge front and column height against Martin & Moyce and Koshizuka & Oka.
    Dambreak(crate::dambreak::Args),
    /// Stability suite: hard cases for each wall model.
    Stability(crate::stability::Args),
    /// Where each wall model lets a lone particle through: critical approach speed over the
    /// model's parameters, angle, corner and time step (envelope.csv, PNG maps).
    Envelope(crate::envelope::Args),
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Case file (TOML).
    case: PathBuf,
    /// Output directory (default out/NAME).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Wall model, overriding the case: none, lennard-jones, collision.
    #[arg(long)]
    wall: Option<String>,
    /// Steps, overriding the case.
    #[arg(long)]
    steps: Option<u64>,
    /// Write particles and a log row every N steps (0: final state only), overriding the case.
    #[arg(long)]
    output_every: Option<u64>,
    /// Run even if dt exceeds a stability limit.
    #[arg(long)]
    allow_unstable: bool,
    /// Also write VTK files.
    #[arg(long)]
    vtk: bool,
    /// Compute in f64 instead of f32.
    #[arg(long)]
    f64: bool,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Threads for the particle loops (0: all cores). Results are bit-identical for any count.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Re-sort fluid particles into cell order every N steps (0: never). Part of the numerics:
    /// the digest depends on it.
    #[arg(long, default_value_t = 0)]
    sort_every: u64,
    /// Divide every spacing by K (K² times the particles, same geometry and end time).
    #[arg(long, default_value_t = 1)]
    refine: u32,
    /// Write a checkpoint (DIR/checkpoint.bin, atomic) every N steps; `wcsph resume DIR` continues.
    #[arg(long, default_value_t = 0)]
    checkpoint_every: u64,
}

fn execute(
    scene: &crate::scene::Scene,
    origin: &Origin,
    out: PathBuf,
    threads: usize,
    json: bool,
    resume: Option<crate::checkpoint::Checkpoint>,
) -> Result<()> {
    anyhow::ensure!(
        origin.checkpoint_every == 0 || origin.refine >= 1,
        "--checkpoint-every needs a case file"
    );
    let opts = RunOptions {
        out: Some(out.clone()),
        allow_unstable: origin.allow_unstable,
        progress: true,
        precision: if origin.f64 { Precision::F64 } else { Precision::F32 },
        threads,
        sort_every: origin.sort_every,
        checkpoint_every: origin.checkpoint_every,
        origin: Some(origin.clone()),
        resume,
    };
    let s = run::run(scene, &opts)?;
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

/// Parses the command line and runs it.
pub fn main_with(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => {
            let text = std::fs::read_to_string(&a.case)
                .with_context(|| format!("{}: cannot read the case file", a.case.display()))?;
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
                sort_every: a.sort_every,
                checkpoint_every: a.checkpoint_every,
            };
            let scene = crate::engine::scene_of(&origin, Some(&a.case))?;
            let out = a.out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            execute(&scene, &origin, out, a.threads, a.json, None)
        }
        Command::Resume { dir, threads, json } => {
            let ck = crate::checkpoint::read(&dir)?;
            let origin = ck.origin.clone();
            let scene = crate::engine::scene_of(&origin, None)?;
            execute(&scene, &origin, dir, threads, json, Some(ck))
        }
        Command::Info(a) => crate::info::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Reference(r) => crate::reference_cli::run(r),
        Command::Validate(a) => crate::validate::run(&a),
        Command::Paper(a) => crate::paper::run(&a),
        Command::Bench(a) => crate::bench::run(&a),
        Command::Sweep(a) => crate::sweep::run(&a),
        Command::Backends(a) => crate::backends::run(&a),
        Command::Cylinder(a) => crate::cylinder::run(&a),
        Command::Dambreak(a) => crate::dambreak::run(&a),
        Command::Stability(a) => crate::stability::run(&a),
        Command::Envelope(a) => crate::envelope::run(&a),
    }
}
