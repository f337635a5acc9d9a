//! Persistence (sqlx only): jobs, their results and series, in SQLite (the
//! default, no setup) or PostgreSQL (many processes on many machines).
//!
//! [`Store`] is one interface over the two implementations, chosen by the
//! database URL; each has its own migrations (`migrations/sqlite`,
//! `migrations/postgres`) and the same column layout. Row types stay
//! private to each; callers see [`JobRecord`], [`ClaimedJob`] and
//! [`StoredSeries`]. Every state change of a job is a single statement or
//! one transaction, so a `kill -9` at any moment leaves a queued, running or
//! finished job. A running job is held by a lease (`lease_until`, on the
//! database's clock) that its worker's heartbeat extends; once it has
//! expired any worker may claim the job again.

mod blob;
mod postgres;
mod sqlite;

use std::str::FromStr;
use std::time::Duration;

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use tokio::task::JoinHandle;
use uuid::Uuid;

pub use postgres::PgStore;
pub use sqlite::SqliteStore;

/// Why the store could not answer.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    #[error("unsupported database URL {0:?}: use sqlite://FILE or postgres://...")]
    Url(String),
    #[error("migration failed: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A stored value that this code did not write (a corrupt or foreign row).
    #[error("corrupt row: {0}")]
    Corrupt(String),
}

impl From<serde_json::Error> for StoreError {
    fn from(e: serde_json::Error) -> Self {
        StoreError::Corrupt(e.to_string())
    }
}

/// Where a job is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobStatus {
    /// The spelling in the database and on the wire.
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }

    /// Succeeded, failed or cancelled: nothing will change it any more.
    pub fn is_finished(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }
}

impl FromStr for JobStatus {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "queued" => JobStatus::Queued,
            "running" => JobStatus::Running,
            "succeeded" => JobStatus::Succeeded,
            "failed" => JobStatus::Failed,
            "cancelled" => JobStatus::Cancelled,
            other => return Err(format!("unknown job status {other:?}")),
        })
    }
}

impl std::fmt::Display for JobStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a job failed, as the job resource shows it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct JobFailure {
    pub title: String,
    pub detail: String,
}

/// One job as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    pub id: Uuid,
    /// Position in submission order (what list cursors encode).
    pub seq: i64,
    pub name: Option<String>,
    pub status: JobStatus,
    /// 0..=1
    pub progress: f64,
    /// The normalised spec as run (JSON text).
    pub spec: String,
    pub created_at: DateTime<Utc>,
    pub started_at: Option<DateTime<Utc>>,
    pub finished_at: Option<DateTime<Utc>>,
    pub attempts: u32,
    pub cancel_requested: bool,
    pub error: Option<JobFailure>,
    /// Goes up with every change of status or progress (event stream ids).
    pub revision: i64,
    /// A sweep's run count (its sweep runs and static crawls); `None` for a
    /// single run.
    pub runs: Option<u32>,
    /// Runs of a sweep finished and stored.
    pub runs_done: u32,
}

/// A job a worker has just claimed: what it needs to run it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimedJob {
    pub id: Uuid,
    /// The normalised spec (JSON text).
    pub spec: String,
    /// This claim's number (1 for the first); finishing writes check it.
    pub attempt: u32,
}

/// How a sweep job's runs are grouped into claimable tasks (each a range
/// of run indices).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskPlan {
    pub runs: u32,
    pub tasks: Vec<std::ops::Range<u32>>,
}

/// A task of a sweep a worker has just claimed.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimedTask {
    pub job_id: Uuid,
    pub task: u32,
    pub runs: std::ops::Range<u32>,
    /// The job's normalised spec (JSON text).
    pub spec: String,
    /// This claim's number of the task; its writes check it.
    pub attempt: u32,
}

/// One series as stored: `t` and one column per probe, car or contact point.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredSeries {
    pub name: String,
    pub unit: String,
    /// s
    pub t: Vec<f64>,
    pub columns: Vec<StoredColumn>,
}

/// One column of a [`StoredSeries`].
#[derive(Debug, Clone, PartialEq)]
pub struct StoredColumn {
    pub label: String,
    /// The probe a bridge column belongs to, as JSON (`{span, x, y}`).
    pub probe: Option<serde_json::Value>,
    pub values: Vec<f64>,
}

/// What a succeeded job stores: the bodies of `GET .../results` and
/// `.../envelopes`, the series, and a sweep's report.
#[derive(Debug, Clone, Copy)]
pub struct StoredResults<'a> {
    pub results: &'a str,
    pub envelopes: &'a str,
    pub series: &'a [StoredSeries],
    pub sweep: Option<&'a str>,
}

/// One page of a newest-first listing.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    pub jobs: Vec<JobRecord>,
    /// `seq` to continue below, when there are more.
    pub next_before: Option<i64>,
}

impl Page {
    /// A page from up to `limit + 1` rows: the extra row says there is more.
    fn from_rows(mut jobs: Vec<JobRecord>, limit: u32) -> Page {
        let next_before = if jobs.len() > limit as usize {
            jobs.truncate(limit as usize);
            jobs.last().map(|j| j.seq)
        } else {
            None
        };
        Page { jobs, next_before }
    }
}

/// What a cancel request did.
#[derive(Debug, Clone, PartialEq)]
pub enum CancelOutcome {
    /// It was queued and is now cancelled.
    Cancelled(JobRecord),
    /// It is running; the worker has been asked to stop.
    Requested(JobRecord),
    /// It had already finished with this status.
    AlreadyFinished(JobStatus),
    NotFound,
}

/// What a delete did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeleteOutcome {
    Deleted,
    /// Queued or running: not deleted.
    NotFinished(JobStatus),
    NotFound,
}

/// How a claim holds a job: the lease length and how many claims a job
/// gets before a lost lease fails it instead of re-queueing it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LeaseTerms {
    pub lease: Duration,
    pub max_attempts: u32,
}

/// What `GET /healthz` tells about the store.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoreStats {
    /// `sqlite` or `postgres`.
    pub backend: &'static str,
    /// Bytes on disk: SQLite `page_count * page_size`, PostgreSQL
    /// `pg_database_size`.
    pub size_bytes: i64,
    pub queued: i64,
    pub running: i64,
}

/// The failure written when a lease expires on a job's last attempt.
fn abandoned(attempts: u32, max_attempts: u32) -> JobFailure {
    JobFailure {
        title: "abandoned after repeated interruptions".to_owned(),
        detail: format!(
            "the worker running this job stopped without finishing it {attempts} times \
             (the limit is {max_attempts}); it will not be retried"
        ),
    }
}

/// The failure written when a sweep's task keeps losing its lease.
fn abandoned_task(max_attempts: u32) -> JobFailure {
    JobFailure {
        title: "abandoned after repeated interruptions".to_owned(),
        detail: format!(
            "the workers running one part of this sweep stopped without finishing it \
             {max_attempts} times (the limit); it will not be retried"
        ),
    }
}

/// Rows one multi-row INSERT carries at most: with a few parameters a row,
/// far below either database's limit on parameters in one statement.
const ROWS_PER_INSERT: usize = 1000;

/// The database of the service: SQLite or PostgreSQL, by URL.
#[derive(Debug, Clone)]
pub enum Store {
    Sqlite(SqliteStore),
    Postgres(PgStore),
}

/// Calls the same method on whichever implementation this is.
macro_rules! dispatch {
    ($self:ident, $s:ident => $call:expr) => {
        match $self {
            Store::Sqlite($s) => $call,
            Store::Postgres($s) => $call,
        }
    };
}

impl Store {
    /// Opens the database at `url` (`sqlite://FILE`, created if missing, or
    /// `postgres://...`) and applies its migrations.
    pub async fn connect(url: &str) -> Result<Store, StoreError> {
        if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            Ok(Store::Postgres(PgStore::connect(url).await?))
        } else if url.starts_with("sqlite:") {
            Ok(Store::Sqlite(SqliteStore::connect(url).await?))
        } else {
            Err(StoreError::Url(url.to_owned()))
        }
    }

    /// `sqlite` or `postgres`.
    pub fn backend(&self) -> &'static str {
        match self {
            Store::Sqlite(_) => "sqlite",
            Store::Postgres(_) => "postgres",
        }
    }

    /// Answers when the database does (`GET /healthz`).
    pub async fn ping(&self) -> Result<(), StoreError> {
        dispatch!(self, s => s.ping().await)
    }

    /// Size and queue depth (`GET /healthz`).
    pub async fn stats(&self) -> Result<StoreStats, StoreError> {
        dispatch!(self, s => s.stats().await)
    }

    /// Closes every connection (after the workers stopped).
    pub async fn close(&self) {
        dispatch!(self, s => s.close().await)
    }

    /// Calls `wake` whenever a job becomes claimable in another process
    /// (PostgreSQL `LISTEN`); `None` on SQLite, where workers poll.
    pub fn watch_queue(&self, wake: impl Fn() + Send + 'static) -> Option<JoinHandle<()>> {
        match self {
            Store::Sqlite(_) => None,
            Store::Postgres(s) => Some(s.watch_queue(wake)),
        }
    }

    /// Stores a new queued job, with the tasks of its runs when it is a
    /// sweep (one transaction).
    pub async fn insert_job(
        &self,
        id: Uuid,
        name: Option<&str>,
        spec_json: &str,
        plan: Option<&TaskPlan>,
        now: DateTime<Utc>,
    ) -> Result<JobRecord, StoreError> {
        dispatch!(self, s => s.insert_job(id, name, spec_json, plan, now).await)
    }

    /// One job, if it exists.
    pub async fn get_job(&self, id: Uuid) -> Result<Option<JobRecord>, StoreError> {
        dispatch!(self, s => s.get_job(id).await)
    }

    /// Up to `limit` jobs, newest first, optionally of one status, below
    /// `before` (a `seq` from an earlier page).
    pub async fn list_jobs(
        &self,
        status: Option<JobStatus>,
        before: Option<i64>,
        limit: u32,
    ) -> Result<Page, StoreError> {
        dispatch!(self, s => s.list_jobs(status, before, limit).await)
    }

    /// Ends the claims whose lease expired with no attempts left: such a
    /// job fails (or is cancelled, if a cancel was asked), and so does a
    /// sweep with such a task. Workers call it before they claim, at most
    /// every lease/4: until then such a claim is only not claimable.
    pub async fn expire_leases(
        &self,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<(), StoreError> {
        dispatch!(self, s => {
            s.expire_exhausted(max_attempts, now).await?;
            s.expire_exhausted_tasks(max_attempts, now).await
        })
    }

    /// Claims the oldest claimable job: queued, or running under an expired
    /// lease with attempts left (one statement); a sweep only once all its
    /// tasks are done. It becomes `running` under
    /// a new lease and its attempt count goes up.
    pub async fn claim_next(
        &self,
        terms: LeaseTerms,
        now: DateTime<Utc>,
    ) -> Result<Option<ClaimedJob>, StoreError> {
        dispatch!(self, s => s.claim_next(terms.lease, terms.max_attempts, now).await)
    }

    /// Extends the lease of a running attempt and records its progress.
    /// Returns whether a cancel was requested, or `None` when the attempt no
    /// longer owns the job (the lease was lost).
    pub async fn heartbeat(
        &self,
        id: Uuid,
        attempt: u32,
        progress: f64,
        lease: Duration,
    ) -> Result<Option<bool>, StoreError> {
        let progress = if progress.is_finite() {
            progress.clamp(0.0, 1.0)
        } else {
            0.0
        };
        dispatch!(self, s => s.heartbeat(id, attempt, progress, lease).await)
    }

    /// Marks a running attempt succeeded and stores its results (and a
    /// sweep's report), in one transaction. `false` when the attempt no
    /// longer owns the job.
    pub async fn finish_succeeded(
        &self,
        id: Uuid,
        attempt: u32,
        results: &StoredResults<'_>,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        dispatch!(self, s => s.finish_succeeded(id, attempt, results, now).await)
    }

    /// Claims the first claimable task of the oldest sweep: queued, or
    /// running under an expired lease with attempts left. Its job becomes
    /// `running`.
    pub async fn claim_task(&self, terms: LeaseTerms) -> Result<Option<ClaimedTask>, StoreError> {
        dispatch!(self, s => s.claim_task(terms.lease, terms.max_attempts).await)
    }

    /// Extends a task's lease. Whether its job no longer wants it
    /// (cancelled, failed), or `None` when the attempt lost the task.
    pub async fn task_heartbeat(
        &self,
        task: &ClaimedTask,
        lease: Duration,
    ) -> Result<Option<bool>, StoreError> {
        dispatch!(self, s => s.task_heartbeat(task, lease).await)
    }

    /// The runs of a task already stored (by an earlier attempt).
    pub async fn runs_stored(&self, task: &ClaimedTask) -> Result<Vec<u32>, StoreError> {
        dispatch!(self, s => s.runs_stored(task).await)
    }

    /// Stores finished runs (`(run, row)`) and counts them in the job's
    /// progress (one transaction). `false`, and nothing stored, when the
    /// attempt no longer holds the task, the job is no longer running or
    /// a run was already stored. No runs: nothing to store, `true`.
    pub async fn store_runs(
        &self,
        task: &ClaimedTask,
        runs: &[(u32, String)],
    ) -> Result<bool, StoreError> {
        if runs.is_empty() {
            return Ok(true);
        }
        dispatch!(self, s => s.store_runs(task, runs).await)
    }

    /// Marks a task done. `false` when the attempt no longer holds it.
    pub async fn finish_task(&self, task: &ClaimedTask) -> Result<bool, StoreError> {
        dispatch!(self, s => s.finish_task(task).await)
    }

    /// Gives a task back (its worker is stopping; the attempt is not counted).
    pub async fn requeue_task(&self, task: &ClaimedTask) -> Result<bool, StoreError> {
        dispatch!(self, s => s.requeue_task(task).await)
    }

    /// Fails the sweep of a task (one of its runs failed). `false` when the
    /// job is no longer running.
    pub async fn fail_sweep(
        &self,
        task: &ClaimedTask,
        failure: &JobFailure,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        dispatch!(self, s => s.fail_sweep(task, failure, now).await)
    }

    /// Every stored run of a sweep: index and row (JSON text).
    pub async fn sweep_rows(&self, id: Uuid) -> Result<Vec<(u32, String)>, StoreError> {
        dispatch!(self, s => s.sweep_rows(id).await)
    }

    /// The stored report of a succeeded sweep (JSON text).
    pub async fn sweep_report(&self, id: Uuid) -> Result<Option<String>, StoreError> {
        dispatch!(self, s => s.sweep_report(id).await)
    }

    /// Marks a running attempt failed. `false` when it no longer owns the job.
    pub async fn finish_failed(
        &self,
        id: Uuid,
        attempt: u32,
        failure: &JobFailure,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        dispatch!(self, s => s.finish_failed(id, attempt, failure, now).await)
    }

    /// Marks a running attempt cancelled (its solver stopped on request).
    pub async fn finish_cancelled(
        &self,
        id: Uuid,
        attempt: u32,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        dispatch!(self, s => s.finish_cancelled(id, attempt, now).await)
    }

    /// Gives a running attempt back to the queue because its worker is
    /// stopping (not the job's fault: the attempt is not counted), or
    /// cancels it if a cancel was requested meanwhile.
    pub async fn requeue(
        &self,
        id: Uuid,
        attempt: u32,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        dispatch!(self, s => s.requeue(id, attempt, now).await)
    }

    /// Cancels a queued job at once, or asks the worker of a running one to
    /// stop (one statement).
    pub async fn request_cancel(
        &self,
        id: Uuid,
        now: DateTime<Utc>,
    ) -> Result<CancelOutcome, StoreError> {
        let job = dispatch!(self, s => s.request_cancel(id, now).await)?;
        match job {
            Some(job) if job.status == JobStatus::Cancelled => Ok(CancelOutcome::Cancelled(job)),
            Some(job) => Ok(CancelOutcome::Requested(job)),
            None => Ok(match self.get_job(id).await? {
                Some(job) => CancelOutcome::AlreadyFinished(job.status),
                None => CancelOutcome::NotFound,
            }),
        }
    }

    /// Deletes a finished job with its results (one statement; the results
    /// and series go by `ON DELETE CASCADE`).
    pub async fn delete_job(&self, id: Uuid) -> Result<DeleteOutcome, StoreError> {
        if dispatch!(self, s => s.delete_finished(id).await)? {
            return Ok(DeleteOutcome::Deleted);
        }
        Ok(match self.get_job(id).await? {
            Some(job) => DeleteOutcome::NotFinished(job.status),
            None => DeleteOutcome::NotFound,
        })
    }

    /// Deletes every job that finished before `cutoff`, with its results
    /// (retention). Returns how many.
    pub async fn delete_finished_before(&self, cutoff: DateTime<Utc>) -> Result<u64, StoreError> {
        dispatch!(self, s => s.delete_finished_before(cutoff).await)
    }

    /// The body of `GET /v1/jobs/{id}/results` (JSON text), once stored.
    pub async fn results_index(&self, id: Uuid) -> Result<Option<String>, StoreError> {
        dispatch!(self, s => s.results_index(id).await)
    }

    /// The body of `GET /v1/jobs/{id}/envelopes` (JSON text), once stored.
    pub async fn envelopes(&self, id: Uuid) -> Result<Option<String>, StoreError> {
        dispatch!(self, s => s.envelopes(id).await)
    }

    /// One stored series with all its columns, if the job has it.
    pub async fn series(&self, id: Uuid, name: &str) -> Result<Option<StoredSeries>, StoreError> {
        dispatch!(self, s => s.series(id, name).await)
    }
}

#[cfg(test)]
mod tests;
