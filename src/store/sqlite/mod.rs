//! The SQLite store: one file in WAL mode, no setup. Several processes on
//! one machine may share it (SQLite runs writers one at a time, so a claim
//! is atomic); its lease clock is SQLite's `'now'`, the machine's clock.

mod jobs;
mod results;
mod sweeps;

use std::str::FromStr;
use std::time::Duration;

use chrono::{DateTime, SecondsFormat, Utc};
use sqlx::SqlitePool;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};

use super::{StoreError, StoreStats};

/// Connections to one SQLite file: readers, and one writer.
///
/// SQLite runs one write transaction at a time. Writers of this process
/// queue for the one writer connection instead of meeting SQLite's lock,
/// whose busy handler sleeps a millisecond or more per retry (two workers
/// storing the runs of the beam sweep of `cargo bench`: 1.6 ms a batch on
/// one pool, 1.0 ms queued). Other processes still meet the lock and wait
/// on `busy_timeout`.
#[derive(Debug, Clone)]
pub struct SqliteStore {
    pool: SqlitePool,
    writer: SqlitePool,
}

impl SqliteStore {
    /// Opens (creating if missing) the database at `url`, in WAL mode, and
    /// applies `migrations/sqlite`.
    pub(super) async fn connect(url: &str) -> Result<SqliteStore, StoreError> {
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(Duration::from_secs(5));
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options.clone())
            .await?;
        sqlx::migrate!("./migrations/sqlite").run(&writer).await?;
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .connect_with(options)
            .await?;
        Ok(SqliteStore { pool, writer })
    }

    pub(super) async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    pub(super) async fn stats(&self) -> Result<StoreStats, StoreError> {
        let (size_bytes, queued, running): (i64, i64, i64) = sqlx::query_as(
            "SELECT (SELECT page_count FROM pragma_page_count()) * \
                    (SELECT page_size FROM pragma_page_size()), \
                    (SELECT COUNT(*) FROM jobs WHERE status = 'queued'), \
                    (SELECT COUNT(*) FROM jobs WHERE status = 'running')",
        )
        .fetch_one(&self.pool)
        .await?;
        Ok(StoreStats {
            backend: "sqlite",
            size_bytes,
            queued,
            running,
        })
    }

    pub(super) async fn close(&self) {
        self.pool.close().await;
        self.writer.close().await;
    }
}

/// Fixed-width RFC 3339 (microseconds, `Z`), so that text order is time order.
fn timestamp(t: DateTime<Utc>) -> String {
    t.to_rfc3339_opts(SecondsFormat::Micros, true)
}

fn parse_timestamp(s: &str) -> Result<DateTime<Utc>, StoreError> {
    DateTime::parse_from_rfc3339(s)
        .map(|t| t.with_timezone(&Utc))
        .map_err(|e| StoreError::Corrupt(format!("timestamp {s:?}: {e}")))
}

/// SQLite's clock as lease timestamps are written (milliseconds, `Z`); a
/// lease is only ever compared with this clock.
macro_rules! db_now {
    () => {
        "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')"
    };
}
use db_now;

/// The `strftime` modifier that moves `'now'` forward by `lease`.
fn lease_modifier(lease: Duration) -> String {
    format!("+{:.3} seconds", lease.as_secs_f64())
}

/// A count or position as stored, back as an unsigned number.
fn unsigned(n: i64) -> Result<u32, StoreError> {
    u32::try_from(n).map_err(|e| StoreError::Corrupt(format!("{n} is not a count: {e}")))
}
