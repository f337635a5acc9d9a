//! Typed settings: command line flags with environment fallbacks (clap),
//! validated once here so the rest of the service never re-checks them.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};

/// `tbis`: train–bridge interaction simulation.
#[derive(Debug, Parser)]
#[command(name = "tbis", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the HTTP service and its worker pool.
    Serve(ServeConfig),
    /// Run one job spec in-process, without a server, and print the summary.
    Run(RunArgs),
}

/// Settings of `tbis serve`.
#[derive(Debug, Clone, Args)]
pub struct ServeConfig {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "TBIS_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,

    /// SQLite database; the file is created if missing.
    #[arg(long, env = "TBIS_DATABASE_URL", default_value = "sqlite://tbis.db")]
    pub database_url: String,

    /// Jobs run at once (0: accept and store jobs but run none).
    #[arg(long, env = "TBIS_WORKERS", default_value_t = 2,
          value_parser = clap::value_parser!(u16).range(0..=64))]
    pub workers: u16,

    /// Origins allowed by CORS (comma separated, or `*`); none by default.
    #[arg(long, env = "TBIS_CORS_ORIGIN", value_delimiter = ',')]
    pub cors_origin: Vec<String>,

    /// Largest accepted request body, bytes (a `profile` irregularity can be big).
    #[arg(long, env = "TBIS_BODY_LIMIT", default_value_t = 8 * 1024 * 1024)]
    pub body_limit: usize,

    /// How often idle workers look for queued jobs besides being woken, ms.
    #[arg(long, env = "TBIS_POLL_INTERVAL_MS", default_value_t = 1000,
          value_parser = clap::value_parser!(u64).range(10..))]
    pub poll_interval_ms: u64,

    /// Claims of one job (server stopped while it ran) before it is failed.
    #[arg(long, env = "TBIS_MAX_ATTEMPTS", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub max_attempts: u32,

    /// Memory for prepared bridges (assembled decks, modes, factors) that
    /// later jobs on the same deck reuse, MiB (0: keep none).
    #[arg(long, env = "TBIS_BRIDGE_CACHE_MIB", default_value_t = DEFAULT_BRIDGE_CACHE_MIB)]
    pub bridge_cache_mib: u64,
}

/// Default of `--bridge-cache-mib`: a few paper plate decks.
pub const DEFAULT_BRIDGE_CACHE_MIB: u64 = 512;

impl ServeConfig {
    /// The defaults of `tbis serve` with another address and database:
    /// what tests start.
    pub fn new(addr: SocketAddr, database_url: impl Into<String>) -> Self {
        Self {
            addr,
            database_url: database_url.into(),
            workers: 2,
            cors_origin: Vec::new(),
            body_limit: 8 * 1024 * 1024,
            poll_interval_ms: 1000,
            max_attempts: 3,
            bridge_cache_mib: DEFAULT_BRIDGE_CACHE_MIB,
        }
    }

    /// The bridge cache bound, bytes.
    pub fn bridge_cache_bytes(&self) -> u64 {
        self.bridge_cache_mib.saturating_mul(1024 * 1024)
    }

    /// The poll interval as a [`Duration`].
    pub fn poll_interval(&self) -> Duration {
        Duration::from_millis(self.poll_interval_ms)
    }
}

/// Arguments of `tbis run`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The job spec (JSON).
    pub spec: PathBuf,
    /// Also write results.json, envelopes.json and one CSV per series here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serve_defaults_match_the_contract() {
        let cli = Cli::try_parse_from(["tbis", "serve"]).unwrap();
        let Command::Serve(cfg) = cli.command else {
            panic!("not serve")
        };
        assert_eq!(cfg.addr.to_string(), "127.0.0.1:8080");
        assert_eq!(cfg.database_url, "sqlite://tbis.db");
        assert_eq!(cfg.workers, 2);
        assert!(cfg.cors_origin.is_empty());
        assert_eq!(cfg.bridge_cache_mib, DEFAULT_BRIDGE_CACHE_MIB);
    }

    #[test]
    fn run_takes_a_spec_and_an_out_dir() {
        let cli = Cli::try_parse_from(["tbis", "run", "s.json", "--out", "o"]).unwrap();
        let Command::Run(args) = cli.command else {
            panic!("not run")
        };
        assert_eq!(args.spec, PathBuf::from("s.json"));
        assert_eq!(args.out, Some(PathBuf::from("o")));
    }

    #[test]
    fn too_many_workers_is_refused() {
        assert!(Cli::try_parse_from(["tbis", "serve", "--workers", "1000"]).is_err());
    }
}
