//! The `jobs` table: submit, read, list, claim, progress, finish, cancel,
//! delete, recover.

use chrono::{DateTime, Utc};
use uuid::Uuid;

use super::{
    ClaimedJob, JobFailure, JobRecord, JobStatus, Store, StoreError, StoredSeries, blob,
    parse_timestamp, timestamp,
};

/// A row of `jobs`, as SQLite hands it over.
#[derive(sqlx::FromRow)]
struct JobRow {
    seq: i64,
    id: String,
    name: Option<String>,
    status: String,
    progress: f64,
    spec: String,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    attempts: i64,
    cancel_requested: bool,
    error_title: Option<String>,
    error_detail: Option<String>,
}

impl TryFrom<JobRow> for JobRecord {
    type Error = StoreError;
    fn try_from(r: JobRow) -> Result<Self, StoreError> {
        let time = |s: Option<String>| s.as_deref().map(parse_timestamp).transpose();
        Ok(JobRecord {
            id: parse_id(&r.id)?,
            seq: r.seq,
            name: r.name,
            status: r.status.parse().map_err(StoreError::Corrupt)?,
            progress: r.progress,
            spec: r.spec,
            created_at: parse_timestamp(&r.created_at)?,
            started_at: time(r.started_at)?,
            finished_at: time(r.finished_at)?,
            attempts: u32::try_from(r.attempts).map_err(|e| StoreError::Corrupt(e.to_string()))?,
            cancel_requested: r.cancel_requested,
            error: match (r.error_title, r.error_detail) {
                (Some(title), detail) => Some(JobFailure {
                    title,
                    detail: detail.unwrap_or_default(),
                }),
                (None, _) => None,
            },
        })
    }
}

#[derive(sqlx::FromRow)]
struct ClaimRow {
    id: String,
    spec: String,
    attempts: i64,
}

fn parse_id(s: &str) -> Result<Uuid, StoreError> {
    Uuid::parse_str(s).map_err(|e| StoreError::Corrupt(format!("job id {s:?}: {e}")))
}

/// One page of a newest-first listing.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    pub jobs: Vec<JobRecord>,
    /// `seq` to continue below, when there are more.
    pub next_before: Option<i64>,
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

/// What [`Store::recover`] did with jobs an earlier process left running.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    pub requeued: u64,
    pub failed: u64,
    pub cancelled: u64,
}

impl Store {
    /// Stores a new queued job.
    pub async fn insert_job(
        &self,
        id: Uuid,
        name: Option<&str>,
        spec_json: &str,
        now: DateTime<Utc>,
    ) -> Result<JobRecord, StoreError> {
        let row: JobRow = sqlx::query_as(
            "INSERT INTO jobs (id, name, status, spec, created_at) VALUES (?1, ?2, 'queued', ?3, ?4) \
             RETURNING seq, id, name, status, progress, spec, created_at, started_at, \
             finished_at, attempts, cancel_requested, error_title, error_detail",
        )
        .bind(id.to_string())
        .bind(name.map(str::to_owned))
        .bind(spec_json.to_owned())
        .bind(timestamp(now))
        .fetch_one(&self.pool)
        .await?;
        row.try_into()
    }

    /// One job, if it exists.
    pub async fn get_job(&self, id: Uuid) -> Result<Option<JobRecord>, StoreError> {
        let row: Option<JobRow> = sqlx::query_as(
            "SELECT seq, id, name, status, progress, spec, created_at, started_at, \
             finished_at, attempts, cancel_requested, error_title, error_detail \
             FROM jobs WHERE id = ?1",
        )
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?;
        row.map(JobRecord::try_from).transpose()
    }

    /// Up to `limit` jobs, newest first, optionally of one status, below
    /// `before` (a `seq` from an earlier page).
    pub async fn list_jobs(
        &self,
        status: Option<JobStatus>,
        before: Option<i64>,
        limit: u32,
    ) -> Result<Page, StoreError> {
        let rows: Vec<JobRow> = sqlx::query_as(
            "SELECT seq, id, name, status, progress, spec, created_at, started_at, \
             finished_at, attempts, cancel_requested, error_title, error_detail \
             FROM jobs WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR seq < ?2) \
             ORDER BY seq DESC LIMIT ?3",
        )
        .bind(status.map(JobStatus::as_str))
        .bind(before)
        .bind(i64::from(limit) + 1)
        .fetch_all(&self.pool)
        .await?;
        let mut jobs = rows
            .into_iter()
            .map(JobRecord::try_from)
            .collect::<Result<Vec<_>, _>>()?;
        let next_before = if jobs.len() > limit as usize {
            jobs.truncate(limit as usize);
            jobs.last().map(|j| j.seq)
        } else {
            None
        };
        Ok(Page { jobs, next_before })
    }

    /// Claims the oldest queued job, atomically (one statement): it becomes
    /// `running` and its attempt count goes up. `now` is read before the
    /// statement waits for the write lock, so a job submitted meanwhile may be
    /// newer than it: `started_at` is never before `created_at`.
    pub async fn claim_next(&self, now: DateTime<Utc>) -> Result<Option<ClaimedJob>, StoreError> {
        let row: Option<ClaimRow> = sqlx::query_as(
            "UPDATE jobs SET status = 'running', started_at = MAX(?1, created_at), heartbeat_at = ?1, \
                 progress = 0, attempts = attempts + 1 \
             WHERE id = (SELECT id FROM jobs WHERE status = 'queued' \
                         ORDER BY created_at, seq LIMIT 1) \
             RETURNING id, spec, attempts",
        )
        .bind(timestamp(now))
        .fetch_optional(&self.pool)
        .await?;
        row.map(|r| {
            Ok(ClaimedJob {
                id: parse_id(&r.id)?,
                spec: r.spec,
                attempt: u32::try_from(r.attempts)
                    .map_err(|e| StoreError::Corrupt(e.to_string()))?,
            })
        })
        .transpose()
    }

    /// Records the progress of a running attempt (and its heartbeat).
    /// Returns whether a cancel was requested, or `None` when the attempt no
    /// longer owns the job.
    pub async fn write_progress(
        &self,
        id: Uuid,
        attempt: u32,
        progress: f64,
        now: DateTime<Utc>,
    ) -> Result<Option<bool>, StoreError> {
        let cancel: Option<bool> = sqlx::query_scalar(
            "UPDATE jobs SET progress = ?3, heartbeat_at = ?4 \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2 \
             RETURNING cancel_requested",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(progress.clamp(0.0, 1.0))
        .bind(timestamp(now))
        .fetch_optional(&self.pool)
        .await?;
        Ok(cancel)
    }

    /// Marks a running attempt succeeded and stores its results, in one
    /// transaction. `false` when the attempt no longer owns the job.
    pub async fn finish_succeeded(
        &self,
        id: Uuid,
        attempt: u32,
        results_json: &str,
        envelopes_json: &str,
        series: &[StoredSeries],
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let id_text = id.to_string();
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'succeeded', progress = 1, finished_at = ?3, \
                 heartbeat_at = NULL, error_title = NULL, error_detail = NULL \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id_text.clone())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 0 {
            tx.rollback().await?;
            return Ok(false);
        }
        sqlx::query("INSERT INTO results (job_id, results, envelopes) VALUES (?1, ?2, ?3)")
            .bind(id_text.clone())
            .bind(results_json.to_owned())
            .bind(envelopes_json.to_owned())
            .execute(&mut *tx)
            .await?;
        for (position, s) in series.iter().enumerate() {
            sqlx::query(
                "INSERT INTO series (job_id, name, unit, position, t) VALUES (?1, ?2, ?3, ?4, ?5)",
            )
            .bind(id_text.clone())
            .bind(s.name.clone())
            .bind(s.unit.clone())
            .bind(position as i64)
            .bind(blob::encode(&s.t))
            .execute(&mut *tx)
            .await?;
            for (position, c) in s.columns.iter().enumerate() {
                sqlx::query(
                    "INSERT INTO series_columns (job_id, name, position, label, probe, samples) \
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                )
                .bind(id_text.clone())
                .bind(s.name.clone())
                .bind(position as i64)
                .bind(c.label.clone())
                .bind(c.probe.as_ref().map(|p| p.to_string()))
                .bind(blob::encode(&c.values))
                .execute(&mut *tx)
                .await?;
            }
        }
        tx.commit().await?;
        Ok(true)
    }

    /// Marks a running attempt failed. `false` when it no longer owns the job.
    pub async fn finish_failed(
        &self,
        id: Uuid,
        attempt: u32,
        failure: &JobFailure,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'failed', finished_at = ?3, heartbeat_at = NULL, \
                 error_title = ?4, error_detail = ?5 \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .bind(failure.title.clone())
        .bind(failure.detail.clone())
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// Marks a running attempt cancelled (its solver stopped on request).
    pub async fn finish_cancelled(
        &self,
        id: Uuid,
        attempt: u32,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'cancelled', finished_at = ?3, heartbeat_at = NULL \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// Gives a running attempt back to the queue because the server is
    /// stopping (not the job's fault: the attempt is not counted), or
    /// cancels it if a cancel was requested meanwhile.
    pub async fn requeue(
        &self,
        id: Uuid,
        attempt: u32,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET \
                 status = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END, \
                 finished_at = CASE WHEN cancel_requested THEN ?3 ELSE NULL END, \
                 started_at = CASE WHEN cancel_requested THEN started_at ELSE NULL END, \
                 progress = CASE WHEN cancel_requested THEN progress ELSE 0 END, \
                 attempts = attempts - 1, heartbeat_at = NULL \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// Cancels a queued job at once, or asks the worker of a running one to
    /// stop (one statement).
    pub async fn request_cancel(
        &self,
        id: Uuid,
        now: DateTime<Utc>,
    ) -> Result<CancelOutcome, StoreError> {
        let row: Option<JobRow> = sqlx::query_as(
            "UPDATE jobs SET \
                 status = CASE WHEN status = 'queued' THEN 'cancelled' ELSE status END, \
                 finished_at = CASE WHEN status = 'queued' THEN ?2 ELSE finished_at END, \
                 cancel_requested = 1 \
             WHERE id = ?1 AND status IN ('queued', 'running') \
             RETURNING seq, id, name, status, progress, spec, created_at, started_at, \
             finished_at, attempts, cancel_requested, error_title, error_detail",
        )
        .bind(id.to_string())
        .bind(timestamp(now))
        .fetch_optional(&self.pool)
        .await?;
        match row.map(JobRecord::try_from).transpose()? {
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
        let done = sqlx::query(
            "DELETE FROM jobs WHERE id = ?1 AND status IN ('succeeded', 'failed', 'cancelled')",
        )
        .bind(id.to_string())
        .execute(&self.pool)
        .await?;
        if done.rows_affected() == 1 {
            return Ok(DeleteOutcome::Deleted);
        }
        Ok(match self.get_job(id).await? {
            Some(job) => DeleteOutcome::NotFinished(job.status),
            None => DeleteOutcome::NotFound,
        })
    }

    /// On start: jobs an earlier process left `running` are cancelled (if a
    /// cancel was requested), failed (after `max_attempts` claims) or
    /// queued again, in one transaction.
    pub async fn recover(
        &self,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<Recovery, StoreError> {
        let now = timestamp(now);
        let mut tx = self.pool.begin().await?;
        let cancelled = sqlx::query(
            "UPDATE jobs SET status = 'cancelled', finished_at = ?1, heartbeat_at = NULL \
             WHERE status = 'running' AND cancel_requested",
        )
        .bind(now.clone())
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let failed = sqlx::query(
            "UPDATE jobs SET status = 'failed', finished_at = ?1, heartbeat_at = NULL, \
                 error_title = 'abandoned after repeated interruptions', \
                 error_detail = 'the server stopped while running this job ' || attempts || \
                     ' times (the limit is ' || ?2 || '); it will not be retried' \
             WHERE status = 'running' AND attempts >= ?2",
        )
        .bind(now.clone())
        .bind(i64::from(max_attempts))
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let requeued = sqlx::query(
            "UPDATE jobs SET status = 'queued', started_at = NULL, heartbeat_at = NULL, \
                 progress = 0 \
             WHERE status = 'running'",
        )
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        Ok(Recovery {
            requeued,
            failed,
            cancelled,
        })
    }
}
