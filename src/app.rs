//! The service: open the store (migrations, recovery), start the worker
//! pool, serve HTTP, and shut down gracefully.
//!
//! Shutdown order: stop accepting requests and stop claiming; running jobs
//! are asked to stop and go back to the queue (the next start runs them);
//! then the pool closes.

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::Context as _;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing_subscriber::EnvFilter;

use crate::api::{self, AppState, Cors, HttpSettings};
use crate::config::ServeConfig;
use crate::jobs::{Jobs, WorkerPool, WorkerSettings};
use crate::solver::BridgeCache;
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

/// A started server: listening, workers running.
#[derive(Debug)]
pub struct Server {
    addr: SocketAddr,
    shutdown: watch::Sender<bool>,
    http: JoinHandle<std::io::Result<()>>,
    workers: WorkerPool,
    store: Store,
}

impl Server {
    /// Opens the store, recovers interrupted jobs, binds, starts the
    /// workers and the HTTP server.
    pub async fn start(config: &ServeConfig) -> anyhow::Result<Server> {
        let cors = Cors::parse(&config.cors_origin).map_err(anyhow::Error::msg)?;
        let store = Store::connect(&config.database_url)
            .await
            .with_context(|| format!("opening the database {}", config.database_url))?;
        let jobs = Jobs::new(store.clone());
        jobs.recover(config.max_attempts).await?;

        let listener = TcpListener::bind(config.addr)
            .await
            .with_context(|| format!("binding {}", config.addr))?;
        let addr = listener.local_addr()?;

        let (shutdown, stop) = watch::channel(false);
        let workers = WorkerPool::start(
            &jobs,
            WorkerSettings {
                workers: usize::from(config.workers),
                poll_interval: config.poll_interval(),
                bridges: Arc::new(BridgeCache::new(config.bridge_cache_bytes())),
            },
            stop.clone(),
        );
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
        tracing::info!(%addr, workers = config.workers, database = %config.database_url, "listening");
        Ok(Server {
            addr,
            shutdown,
            http,
            workers,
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
