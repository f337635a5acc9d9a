//! The processes: `tbis serve` (open the store, start the worker pool,
//! serve HTTP) and `tbis worker` (the pool alone), each shutting down
//! gracefully.
//!
//! Shutdown order: stop accepting requests and stop claiming; running jobs
//! are asked to stop and go back to the queue (any worker runs them next);
//! then the pool closes. A process that dies instead leaves its jobs under
//! leases that expire (see [`crate::store`]).

use std::future::Future;
use std::net::SocketAddr;

use anyhow::Context as _;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing_subscriber::EnvFilter;

use crate::api::{self, AppState, Cors, HttpSettings};
use crate::config::{ServeConfig, WorkerConfig};
use crate::jobs::{Jobs, WorkerPool};
use crate::store::Store;

/// Logs to stderr, filtered by `RUST_LOG` (default: info, sqlx quieter).
pub fn init_telemetry() {
    use std::io::IsTerminal;
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn,tower_http=info"));
    // A second init (tests start several servers) keeps the first.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// Runs `tbis serve` until SIGTERM or Ctrl-C.
pub async fn run(config: ServeConfig) -> anyhow::Result<()> {
    let server = Server::start(&config).await?;
    server.run_until(shutdown_signal()).await
}

/// Runs `tbis worker` until SIGTERM or Ctrl-C: claims and runs jobs, no HTTP.
pub async fn run_worker(config: WorkerConfig) -> anyhow::Result<()> {
    let store = Store::connect(&config.queue.database_url)
        .await
        .with_context(|| {
            format!(
                "opening the database {}",
                redact(&config.queue.database_url)
            )
        })?;
    let jobs = Jobs::new(store.clone());
    let (shutdown, stop) = watch::channel(false);
    let retention = config
        .queue
        .retention_days
        .map(|days| jobs.start_retention(days, stop.clone()));
    let workers = WorkerPool::start(&jobs, config.worker_settings(), stop);
    tracing::info!(
        workers = config.workers,
        lease_seconds = config.queue.lease_seconds,
        database = store.backend(),
        "worker started"
    );
    shutdown_signal().await;
    tracing::info!("shutting down");
    let _ = shutdown.send(true);
    workers.join().await;
    if let Some(retention) = retention {
        let _ = retention.await;
    }
    store.close().await;
    tracing::info!("stopped");
    Ok(())
}

/// A database URL fit for a log line: without its password.
fn redact(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let credentials = &url[scheme + 3..at];
            match credentials.split_once(':') {
                Some((user, _)) => format!("{}{user}:***{}", &url[..scheme + 3], &url[at..]),
                None => url.to_owned(),
            }
        }
        _ => url.to_owned(),
    }
}

/// A started server: listening, workers running.
#[derive(Debug)]
pub struct Server {
    addr: SocketAddr,
    shutdown: watch::Sender<bool>,
    http: JoinHandle<std::io::Result<()>>,
    workers: WorkerPool,
    retention: Option<JoinHandle<()>>,
    store: Store,
}

impl Server {
    /// Opens the store, binds, starts the workers and the HTTP server.
    pub async fn start(config: &ServeConfig) -> anyhow::Result<Server> {
        let cors = Cors::parse(&config.cors_origin).map_err(anyhow::Error::msg)?;
        let store = Store::connect(&config.queue.database_url)
            .await
            .with_context(|| {
                format!(
                    "opening the database {}",
                    redact(&config.queue.database_url)
                )
            })?;
        let jobs = Jobs::new(store.clone());

        let listener = TcpListener::bind(config.addr)
            .await
            .with_context(|| format!("binding {}", config.addr))?;
        let addr = listener.local_addr()?;

        let (shutdown, stop) = watch::channel(false);
        let workers = WorkerPool::start(&jobs, config.worker_settings(), stop.clone());
        let retention = config
            .queue
            .retention_days
            .map(|days| jobs.start_retention(days, stop.clone()));
        let settings = HttpSettings {
            body_limit: config.body_limit,
            cors,
        };
        let router = api::router(AppState { jobs }, &settings);
        let mut stop_http = stop;
        let http = tokio::spawn(async move {
            axum::serve(listener, router)
                .with_graceful_shutdown(async move {
                    let _ = stop_http.wait_for(|stop| *stop).await;
                })
                .await
        });
        tracing::info!(%addr, workers = config.workers, database = store.backend(), "listening");
        Ok(Server {
            addr,
            shutdown,
            http,
            workers,
            retention,
            store,
        })
    }

    /// The address the server listens on (the port, when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Serves until `signal` completes (or the HTTP server fails), then
    /// shuts down.
    pub async fn run_until(mut self, signal: impl Future<Output = ()>) -> anyhow::Result<()> {
        let early = tokio::select! {
            _ = signal => None,
            result = &mut self.http => Some(result),
        };
        match early {
            None => self.shutdown().await,
            Some(result) => {
                let _ = self.shutdown.send(true);
                self.workers.join().await;
                if let Some(retention) = self.retention {
                    let _ = retention.await;
                }
                self.store.close().await;
                result??;
                anyhow::bail!("the HTTP server stopped unexpectedly")
            }
        }
    }

    /// Stops claiming, gives running jobs back to the queue, stops HTTP and
    /// closes the store.
    pub async fn shutdown(self) -> anyhow::Result<()> {
        tracing::info!("shutting down");
        let _ = self.shutdown.send(true);
        self.workers.join().await;
        if let Some(retention) = self.retention {
            let _ = retention.await;
        }
        let http = self.http.await;
        self.store.close().await;
        http??;
        tracing::info!("stopped");
        Ok(())
    }
}

/// SIGTERM or Ctrl-C.
async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!(error = %e, "cannot listen for Ctrl-C");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = terminate => {}
    }
}

#[cfg(test)]
mod tests {
    use super::redact;

    #[test]
    fn a_logged_url_has_no_password() {
        assert_eq!(
            redact("postgres://tbis:s3cret@db:5432/tbis"),
            "postgres://tbis:***@db:5432/tbis"
        );
        assert_eq!(redact("postgres://tbis@db/tbis"), "postgres://tbis@db/tbis");
        assert_eq!(redact("sqlite://tbis.db"), "sqlite://tbis.db");
    }
}
