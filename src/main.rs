//! The `carcass` command: `solve` or `load` one spec, `serve` the HTTP API, `migrate` its store, manage its API `keys`, print its `openapi` document; `worker` (hidden) is the process `serve` runs each job in.

use clap::{Parser, Subcommand};
use std::io::Write as _;
use std::process::ExitCode;

/// The system allocator, its large blocks in transparent huge pages where the
/// server or a job's worker has tuned the heap (`service::heap`).
#[global_allocator]
static ALLOCATOR: carcass::service::heap::HugePages = carcass::service::heap::HugePages;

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
    /// Serve the HTTP API (embedded SQLite store under the data directory, or PostgreSQL).
    Serve(carcass::service::ServeArgs),
    /// Bring the store's schema up to date and exit (serve does it too at start-up).
    Migrate(carcass::service::StoreArgs),
    /// Make, revoke and list the service's API keys (`serve --api-keys` requires them).
    Keys(carcass::service::access::KeysArgs),
    /// GET a URL and succeed on a 2xx answer (a container health check without curl).
    Probe(carcass::service::probe::ProbeArgs),
    /// Print the OpenAPI document the service serves (as in api/openapi.yaml).
    Openapi,
    /// Run one job read from standard input, reporting on standard output: the
    /// worker process `serve` starts for each job.
    #[command(hide = true)]
    Worker(carcass::service::jobs::worker::WorkerArgs),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Solve(args) => carcass::cli::run(args),
        Command::Load(args) => carcass::cli::run_load(args),
        Command::Serve(args) => carcass::service::run(args),
        Command::Migrate(args) => carcass::service::migrate(args),
        Command::Keys(args) => carcass::service::access::keys(args),
        Command::Probe(args) => {
            carcass::service::probe::probe(&args.url, args.timeout.0).map(|_| ())
        }
        Command::Worker(args) => carcass::service::jobs::worker::work(args),
        Command::Openapi => std::io::stdout()
            .lock()
            .write_all(carcass::service::openapi_yaml().as_bytes())
            .map_err(Into::into),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader went away (`carcass load ... | head`): stop quietly, as a filter does.
        Err(e) if broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e:?}");
            ExitCode::FAILURE
        }
    }
}

fn broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
