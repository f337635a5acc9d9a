//! `tbis serve`, `tbis worker` and `tbis run SPEC [--out DIR]`: config ->
//! telemetry -> run.

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use tbis::config::{Cli, Command};

fn main() -> ExitCode {
    // An error here is for a person at a terminal: its message chain, not a
    // stack trace (which `anyhow` would print under RUST_BACKTRACE).
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    tbis::app::init_telemetry();
    match cli.command {
        Command::Serve(config) => {
            let runtime = tokio::runtime::Runtime::new()?;
            let result = runtime.block_on(tbis::app::run(config));
            // A solver that ignores Stop must not hold the process open.
            runtime.shutdown_timeout(Duration::from_secs(2));
            result
        }
        Command::Worker(config) => {
            let runtime = tokio::runtime::Runtime::new()?;
            let result = runtime.block_on(tbis::app::run_worker(config));
            runtime.shutdown_timeout(Duration::from_secs(2));
            result
        }
        Command::Run(args) => tbis::cli::run(&args.spec, args.out.as_deref()),
    }
}
