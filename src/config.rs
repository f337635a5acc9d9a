//! Typed settings: command line flags with environment fallbacks (clap),
//! validated once here so the rest of the service never re-checks them.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};

use crate::jobs::{LeaseTerms, WorkerSettings};
use crate::solver::BridgeCache;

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
    /// Claim and run jobs from the database, without HTTP (scale-out).
    Worker(WorkerConfig),
    /// Run one job spec in-process, without a server, and print the summary.
    Run(RunArgs),
}

/// Settings of `tbis serve`.
#[derive(Debug, Clone, Args)]
pub struct ServeConfig {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "TBIS_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,

    /// Jobs run at once (0: serve the API only; `tbis worker` runs them).
    #[arg(long, env = "TBIS_WORKERS", default_value_t = 2,
          value_parser = clap::value_parser!(u16).range(0..=64))]
    pub workers: u16,

    /// Origins allowed by CORS (comma separated, or `*`); none by default.
    #[arg(long, env = "TBIS_CORS_ORIGIN", value_delimiter = ',')]
    pub cors_origin: Vec<String>,

    /// Largest accepted request body, bytes (a `profile` irregularity can be big).
    #[arg(long, env = "TBIS_BODY_LIMIT", default_value_t = 8 * 1024 * 1024)]
    pub body_limit: usize,

    #[command(flatten)]
    pub queue: QueueConfig,
}

/// Settings of `tbis worker`.
#[derive(Debug, Clone, Args)]
pub struct WorkerConfig {
    /// Jobs run at once (one per core is the usual choice).
    #[arg(long, env = "TBIS_WORKERS", default_value_t = 2,
          value_parser = clap::value_parser!(u16).range(1..=64))]
    pub workers: u16,

    #[command(flatten)]
    pub queue: QueueConfig,
}

/// The database and the queue, as `serve` and `worker` both take them.
#[derive(Debug, Clone, Args)]
pub struct QueueConfig {
    /// `sqlite://FILE` (created if missing) or `postgres://USER@HOST/DB`.
    #[arg(long, env = "TBIS_DATABASE_URL", default_value = "sqlite://tbis.db")]
    pub database_url: String,

    /// How often idle workers look for queued jobs besides being woken, ms.
    #[arg(long, env = "TBIS_POLL_INTERVAL_MS", default_value_t = 1000,
          value_parser = clap::value_parser!(u64).range(10..))]
    pub poll_interval_ms: u64,

    /// Claims of one job (its worker died while running it) before it is failed.
    #[arg(long, env = "TBIS_MAX_ATTEMPTS", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub max_attempts: u32,

    /// Memory for prepared bridges (assembled decks, modes, factors) that
    /// later jobs on the same deck reuse, MiB (0: keep none).
    #[arg(long, env = "TBIS_BRIDGE_CACHE_MIB", default_value_t = DEFAULT_BRIDGE_CACHE_MIB)]
    pub bridge_cache_mib: u64,

    /// How long a claim holds a job without a heartbeat, s: a dead worker's
    /// job runs again this long after it died.
    #[arg(long, env = "TBIS_LEASE_SECONDS", default_value_t = 30,
          value_parser = clap::value_parser!(u64).range(1..=86_400))]
    pub lease_seconds: u64,

    /// Delete finished jobs (and their results) this many days after they
    /// finished; off when not given.
    #[arg(long, env = "TBIS_RETENTION_DAYS",
          value_parser = clap::value_parser!(u32).range(1..))]
    pub retention_days: Option<u32>,
}

impl WorkerConfig {
    /// The pool's settings.
    pub fn worker_settings(&self) -> WorkerSettings {
        self.queue.worker_settings(self.workers)
    }
}

/// Default of `--bridge-cache-mib`: a few paper plate decks.
pub const DEFAULT_BRIDGE_CACHE_MIB: u64 = 512;

impl ServeConfig {
    /// The defaults of `tbis serve` with another address and database:
    /// what tests start.
    pub fn new(addr: SocketAddr, database_url: impl Into<String>) -> Self {
        Self {
            addr,
            workers: 2,
            cors_origin: Vec::new(),
            body_limit: 8 * 1024 * 1024,
            queue: QueueConfig {
                database_url: database_url.into(),
                poll_interval_ms: 1000,
                max_attempts: 3,
                lease_seconds: 30,
                retention_days: None,
                bridge_cache_mib: DEFAULT_BRIDGE_CACHE_MIB,
            },
        }
    }

    /// The pool's settings.
    pub fn worker_settings(&self) -> WorkerSettings {
        self.queue.worker_settings(self.workers)
    }
}

impl QueueConfig {
    /// The settings of a pool of `workers`.
    fn worker_settings(&self, workers: u16) -> WorkerSettings {
        WorkerSettings {
            workers: usize::from(workers),
            poll_interval: Duration::from_millis(self.poll_interval_ms),
            lease: LeaseTerms {
                lease: Duration::from_secs(self.lease_seconds),
                max_attempts: self.max_attempts,
            },
            bridges: Arc::new(BridgeCache::new(
                self.bridge_cache_mib.saturating_mul(1024 * 1024),
            )),
        }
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
        assert_eq!(cfg.queue.database_url, "sqlite://tbis.db");
        assert_eq!(cfg.workers, 2);
        assert!(cfg.cors_origin.is_empty());
        assert_eq!(cfg.queue.bridge_cache_mib, DEFAULT_BRIDGE_CACHE_MIB);
        assert_eq!(cfg.queue.lease_seconds, 30);
        assert_eq!(cfg.queue.retention_days, None);
    }

    #[test]
    fn a_worker_takes_the_database_slots_and_lease() {
        let cli = Cli::try_parse_from([
            "tbis",
            "worker",
            "--database-url",
            "postgres://db/tbis",
            "--workers",
            "4",
            "--lease-seconds",
            "5",
        ])
        .unwrap();
        let Command::Worker(cfg) = cli.command else {
            panic!("not worker")
        };
        let settings = cfg.worker_settings();
        assert_eq!(settings.workers, 4);
        assert_eq!(settings.lease.lease, Duration::from_secs(5));
        assert_eq!(cfg.queue.database_url, "postgres://db/tbis");
        assert!(Cli::try_parse_from(["tbis", "worker", "--workers", "0"]).is_err());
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
