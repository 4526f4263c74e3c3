//! The command line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use crate::run::{self, Precision, RunOptions};
use crate::{case, compare, sim};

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
    /// Print what a case holds and the memory it takes.
    Info {
        /// Case file (TOML).
        case: PathBuf,
    },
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
}

/// Parses the command line and runs it.
pub fn main_with(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => {
            let mut scene = crate::refine::load(&a.case, a.refine)?;
            if let Some(w) = &a.wall {
                scene.set_wall(w).map_err(anyhow::Error::msg).context("--wall")?;
            }
            if let Some(s) = a.steps {
                anyhow::ensure!(s > 0, "--steps must be at least 1");
                scene.steps = s;
            }
            if let Some(e) = a.output_every {
                scene.output.every = e;
            }
            if a.vtk {
                scene.output.vtk = true;
            }
            let out = a.out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            let opts = RunOptions {
                out: Some(out.clone()),
                allow_unstable: a.allow_unstable,
                progress: true,
                precision: if a.f64 { Precision::F64 } else { Precision::F32 },
                threads: a.threads,
                sort_every: a.sort_every,
            };
            let s = run::run(&scene, &opts)?;
            if a.json {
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
        Command::Info { case: path } => {
            let scene = case::load(&path)?;
            let (n, c) = sim::pick_preset(&scene)?;
            let bytes = sim::with_engine::<f32, _, _>(&scene, |e| Ok(e.static_bytes()))?;
            let p = &scene.params;
            println!("case: {}", path.display());
            println!("name: {}", scene.name);
            println!("particles: {} fluid + {} wall = {}", scene.n_fluid(), scene.n_wall(), scene.particles.len());
            println!("kernel: {:?}, h = {:e} m, support = {:e} m", p.kernel, p.h, p.support());
            println!("density: {:?}; viscosity: {:?}; eos: {:?}", p.density, p.viscosity, p.eos);
            println!("wall model: {:?} (walls are sources: {})", p.wall, p.walls_are_sources);
            println!("dt = {:e} s, steps = {}, simulated time = {:e} s", p.dt, scene.steps, p.dt * scene.steps as f64);
            println!("grid cells needed: {}", sim::cells_needed(&scene));
            println!("capacity preset: {n} particles, {c} cells; static memory {bytes} bytes ({:.1} bytes per particle slot)",
                bytes as f64 / n as f64);
            Ok(())
        }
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
    }
}
