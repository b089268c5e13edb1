//! The `carcass` command: `solve` or `load` one spec, `serve` the HTTP API, print its `openapi` document.

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "carcass",
    version,
    about = "Shell-theory tire model: solver and HTTP service"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve one tire spec and print a summary (or JSON), optionally writing fields and plots.
    Solve(carcass::cli::SolveArgs),
    /// Press an inflated tire on a flat road: axle forces, contact patch, stiffness.
    Load(carcass::cli::LoadArgs),
    /// Serve the HTTP API (embedded SQLite store under the data directory).
    Serve(carcass::service::ServeArgs),
    /// Print the OpenAPI document the service serves (as in api/openapi.yaml).
    Openapi,
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Solve(args) => carcass::cli::run(args),
        Command::Load(args) => carcass::cli::run_load(args),
        Command::Serve(args) => carcass::service::run(args),
        Command::Openapi => {
            print!("{}", carcass::service::openapi_yaml());
            Ok(())
        }
    }
}
