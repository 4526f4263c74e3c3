//! The command line.

pub mod backends;
pub mod bench;
pub mod compare;
pub mod cylinder;
pub mod dambreak;
pub mod envelope;
pub mod info;
pub mod merge;
pub mod paper;
pub mod reference;
pub mod run;
pub mod stability;
pub mod sweep;
pub mod validate;


use anyhow::Result;
use clap::{Parser, Subcommand};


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
    Run(run::RunArgs),
    /// Continue a run from the checkpoint in its output directory.
    Resume(run::ResumeArgs),
    /// Print what a case holds and the memory it takes.
    Info(info::Args),
    /// σ between two line probes (SPH against a reference), after the paper's Eq. 28.
    Compare(compare::CompareArgs),
    /// Grid reference solutions.
    #[command(subcommand)]
    Reference(reference::ReferenceCommand),
    /// Run the validation cases against references.
    Validate(validate::Args),
    /// Reproduce the paper's cavity comparison (Table 1, Figs. 4-8).
    Paper(paper::Args),
    /// Speed against error at increasing resolution.
    Bench(bench::Args),
    /// Run a case over a grid of parameter values.
    Sweep(sweep::Args),
    /// The square cylinder in a periodic channel (SPEC §5.2): forces, St, recovery, τ_xy, maps.
    Cylinder(cylinder::Args),
    /// Compare the scalar backends (f64, f32, micromath, fixed) on a cavity case.
    Backends(backends::Args),
    /// Dam break: surge front and column height against Martin & Moyce and Koshizuka & Oka.
    Dambreak(dambreak::Args),
    /// Stability suite: hard cases for each wall model.
    Stability(stability::Args),
    /// Where each wall model lets a lone particle through: critical approach speed over the
    /// model's parameters, angle, corner and time step (envelope.csv, PNG maps).
    Envelope(envelope::Args),
    /// Combine the output directories of a sharded sweep, envelope or validation
    /// (`--shard K/N`) into the tables and figures of one run.
    Merge(merge::Args),
}

/// Parses the command line and runs it.
pub fn main_with(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Resume(a) => run::resume(a),
        Command::Info(a) => info::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Reference(r) => reference::run(r),
        Command::Validate(a) => validate::run(&a),
        Command::Paper(a) => paper::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Backends(a) => backends::run(&a),
        Command::Cylinder(a) => cylinder::run(&a),
        Command::Dambreak(a) => dambreak::run(&a),
        Command::Stability(a) => stability::run(&a),
        Command::Envelope(a) => envelope::run(&a),
        Command::Merge(a) => merge::run(&a),
    }
}
