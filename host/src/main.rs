//! `wcsph`: the command-line front end.

use clap::Parser;

fn main() {
    let cli = wcsph::cmd::Cli::parse();
    if let Err(e) = wcsph::cmd::main_with(cli) {
        eprintln!("Error: {e:#}");
        std::process::exit(1);
    }
}
