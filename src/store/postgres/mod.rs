//! The PostgreSQL store: any number of API and worker processes, on any
//! machines, share one database. Claims lock with `FOR UPDATE SKIP LOCKED`;
//! leases run on the database's clock (`now()`); `LISTEN tbis_queue` wakes
//! idle workers when a job becomes claimable (a trigger notifies).

mod jobs;
mod results;
mod sweeps;

use std::time::Duration;

use sqlx::PgPool;
use sqlx::postgres::{PgConnectOptions, PgListener, PgPoolOptions};
use tokio::task::JoinHandle;

use super::{StoreError, StoreStats};

/// The channel the `jobs_notify_queue` trigger notifies.
const QUEUE_CHANNEL: &str = "tbis_queue";

/// A pool of connections to one PostgreSQL database.
#[derive(Debug, Clone)]
pub struct PgStore {
    pool: PgPool,
}

impl PgStore {
    /// Connects to `url` and applies `migrations/postgres` (the migrator
    /// takes an advisory lock, so processes starting together are safe).
    pub(super) async fn connect(url: &str) -> Result<PgStore, StoreError> {
        let options: PgConnectOptions = url.parse()?;
        let pool = PgPoolOptions::new()
            .max_connections(10)
            .acquire_timeout(Duration::from_secs(10))
            .connect_with(options)
            .await?;
        sqlx::migrate!("./migrations/postgres").run(&pool).await?;
        Ok(PgStore { pool })
    }

    pub(super) async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    pub(super) async fn stats(&self) -> Result<StoreStats, StoreError> {
        let (size_bytes, queued, running): (i64, i64, i64) = sqlx::query_as(
            "SELECT pg_database_size(current_database()), \
                    (SELECT COUNT(*) FROM jobs WHERE status = 'queued'), \
                    (SELECT COUNT(*) FROM jobs WHERE status = 'running')",
        )
        .fetch_one(&self.pool)
        .await?;
        Ok(StoreStats {
            backend: "postgres",
            size_bytes,
            queued,
            running,
        })
    }

    pub(super) async fn close(&self) {
        self.pool.close().await;
    }

    /// A task that calls `wake` on every notification; it reconnects after
    /// a lost connection (the workers poll meanwhile).
    pub(super) fn watch_queue(&self, wake: impl Fn() + Send + 'static) -> JoinHandle<()> {
        let pool = self.pool.clone();
        tokio::spawn(async move {
            loop {
                let mut listener = match PgListener::connect_with(&pool).await {
                    Ok(l) => l,
                    Err(e) => {
                        tracing::warn!(error = %e, "cannot LISTEN for new jobs; polling only");
                        tokio::time::sleep(Duration::from_secs(5)).await;
                        continue;
                    }
                };
                if let Err(e) = listener.listen(QUEUE_CHANNEL).await {
                    tracing::warn!(error = %e, "cannot LISTEN for new jobs; polling only");
                    tokio::time::sleep(Duration::from_secs(5)).await;
                    continue;
                }
                // `recv` reconnects by itself after a lost connection.
                loop {
                    match listener.recv().await {
                        Ok(_) => wake(),
                        Err(e) => {
                            tracing::warn!(error = %e, "LISTEN failed; reconnecting");
                            tokio::time::sleep(Duration::from_secs(1)).await;
                            break;
                        }
                    }
                }
            }
        })
    }
}
