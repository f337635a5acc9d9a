//! The `jobs` table on SQLite: submit, read, list, claim, heartbeat,
//! finish, cancel, delete.

use std::time::Duration;

use chrono::{DateTime, Utc};
use uuid::Uuid;

use super::{SqliteStore, db_now, lease_modifier, parse_timestamp, timestamp, unsigned};
use crate::store::{
    ClaimedJob, JobFailure, JobRecord, JobStatus, Page, ROWS_PER_INSERT, StoreError, StoredResults,
    TaskPlan, abandoned, blob,
};
use sqlx::{QueryBuilder, Sqlite};

/// The columns of a [`JobRow`], in its order.
macro_rules! job_columns {
    () => {
        "seq, id, name, status, progress, spec, created_at, started_at, finished_at, \
         attempts, cancel_requested, error_title, error_detail, revision, runs, runs_done"
    };
}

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
    revision: i64,
    runs: Option<i64>,
    runs_done: i64,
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
            attempts: unsigned(r.attempts)?,
            cancel_requested: r.cancel_requested,
            error: r.error_title.map(|title| JobFailure {
                title,
                detail: r.error_detail.unwrap_or_default(),
            }),
            revision: r.revision,
            runs: r.runs.map(unsigned).transpose()?,
            runs_done: unsigned(r.runs_done)?,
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

impl SqliteStore {
    pub(crate) async fn insert_job(
        &self,
        id: Uuid,
        name: Option<&str>,
        spec_json: &str,
        plan: Option<&TaskPlan>,
        now: DateTime<Utc>,
    ) -> Result<JobRecord, StoreError> {
        let mut tx = self.writer.begin().await?;
        let row: JobRow = sqlx::query_as(concat!(
            "INSERT INTO jobs (id, name, status, spec, created_at, runs) \
             VALUES (?1, ?2, 'queued', ?3, ?4, ?5) RETURNING ",
            job_columns!()
        ))
        .bind(id.to_string())
        .bind(name.map(str::to_owned))
        .bind(spec_json.to_owned())
        .bind(timestamp(now))
        .bind(plan.map(|p| p.runs as i64))
        .fetch_one(&mut *tx)
        .await?;
        for (task, runs) in plan.iter().flat_map(|p| p.tasks.iter()).enumerate() {
            sqlx::query(
                "INSERT INTO sweep_tasks (job_id, task, first_run, end_run) VALUES (?1, ?2, ?3, ?4)",
            )
            .bind(id.to_string())
            .bind(task as i64)
            .bind(runs.start as i64)
            .bind(runs.end as i64)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        row.try_into()
    }

    pub(crate) async fn get_job(&self, id: Uuid) -> Result<Option<JobRecord>, StoreError> {
        let row: Option<JobRow> = sqlx::query_as(concat!(
            "SELECT ",
            job_columns!(),
            " FROM jobs WHERE id = ?1"
        ))
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?;
        row.map(JobRecord::try_from).transpose()
    }

    pub(crate) async fn list_jobs(
        &self,
        status: Option<JobStatus>,
        before: Option<i64>,
        limit: u32,
    ) -> Result<Page, StoreError> {
        let rows: Vec<JobRow> = sqlx::query_as(concat!(
            "SELECT ",
            job_columns!(),
            " FROM jobs WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR seq < ?2) \
             ORDER BY seq DESC LIMIT ?3"
        ))
        .bind(status.map(JobStatus::as_str))
        .bind(before)
        .bind(i64::from(limit) + 1)
        .fetch_all(&self.pool)
        .await?;
        let jobs = rows
            .into_iter()
            .map(JobRecord::try_from)
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Page::from_rows(jobs, limit))
    }

    /// Expired leases of jobs with no attempts left: cancelled if a cancel
    /// was requested, failed otherwise (one transaction).
    pub(crate) async fn expire_exhausted(
        &self,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<(), StoreError> {
        let mut tx = self.writer.begin().await?;
        sqlx::query(concat!(
            "UPDATE jobs SET status = 'cancelled', finished_at = ?1, lease_until = NULL, \
                 revision = revision + 1 \
             WHERE status = 'running' AND cancel_requested \
               AND (lease_until IS NULL OR lease_until < ",
            db_now!(),
            ")"
        ))
        .bind(timestamp(now))
        .execute(&mut *tx)
        .await?;
        let exhausted: Vec<(String, i64)> = sqlx::query_as(concat!(
            "SELECT id, attempts FROM jobs WHERE status = 'running' AND attempts >= ?1 \
               AND (lease_until IS NULL OR lease_until < ",
            db_now!(),
            ")"
        ))
        .bind(i64::from(max_attempts))
        .fetch_all(&mut *tx)
        .await?;
        for (id, n) in exhausted {
            let failure = abandoned(unsigned(n)?, max_attempts);
            sqlx::query(
                "UPDATE jobs SET status = 'failed', finished_at = ?2, lease_until = NULL, \
                     error_title = ?3, error_detail = ?4, revision = revision + 1 \
                 WHERE id = ?1",
            )
            .bind(id)
            .bind(timestamp(now))
            .bind(failure.title)
            .bind(failure.detail)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// One statement: the oldest queued job, or a running one whose lease
    /// expired with attempts left (one with a cancel requested is left to
    /// `expire_exhausted`, which cancels it).
    pub(crate) async fn claim_next(
        &self,
        lease: Duration,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<Option<ClaimedJob>, StoreError> {
        let row: Option<ClaimRow> = sqlx::query_as(concat!(
            "UPDATE jobs SET \
                 status = 'running', started_at = MAX(?1, created_at), \
                 lease_until = strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?2), \
                 progress = CASE WHEN runs IS NULL THEN 0 ELSE progress END, \
                 attempts = attempts + 1, revision = revision + 1 \
             WHERE seq = (SELECT seq FROM jobs \
                          WHERE (status = 'queued' \
                                 OR (status = 'running' AND NOT cancel_requested AND attempts < ?3 \
                                     AND (lease_until IS NULL OR lease_until < ",
            db_now!(),
            "))) \
                            AND NOT EXISTS (SELECT 1 FROM sweep_tasks t \
                                            WHERE t.job_id = jobs.id AND t.status <> 'done') \
                          ORDER BY seq LIMIT 1) \
             RETURNING id, spec, attempts"
        ))
        .bind(timestamp(now))
        .bind(lease_modifier(lease))
        .bind(i64::from(max_attempts))
        .fetch_optional(&self.writer)
        .await?;
        row.map(|r| {
            Ok(ClaimedJob {
                id: parse_id(&r.id)?,
                spec: r.spec,
                attempt: unsigned(r.attempts)?,
            })
        })
        .transpose()
    }

    pub(crate) async fn heartbeat(
        &self,
        id: Uuid,
        attempt: u32,
        progress: f64,
        lease: Duration,
    ) -> Result<Option<bool>, StoreError> {
        Ok(sqlx::query_scalar(
            "UPDATE jobs SET progress = ?3, revision = revision + (progress <> ?3), \
                 lease_until = strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?4) \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2 \
             RETURNING cancel_requested",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(progress)
        .bind(lease_modifier(lease))
        .fetch_optional(&self.writer)
        .await?)
    }

    pub(crate) async fn finish_succeeded(
        &self,
        id: Uuid,
        attempt: u32,
        results: &StoredResults<'_>,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let id_text = id.to_string();
        let mut tx = self.writer.begin().await?;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'succeeded', progress = 1, finished_at = ?3, \
                 lease_until = NULL, error_title = NULL, error_detail = NULL, \
                 revision = revision + 1 \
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
        sqlx::query(
            "INSERT INTO results (job_id, results, envelopes, sweep) VALUES (?1, ?2, ?3, ?4)",
        )
        .bind(id_text.clone())
        .bind(results.results.to_owned())
        .bind(results.envelopes.to_owned())
        .bind(results.sweep.map(str::to_owned))
        .execute(&mut *tx)
        .await?;
        // Multi-row INSERTs: a job's results are a few series and up to
        // hundreds of columns, one round trip each otherwise.
        if !results.series.is_empty() {
            let mut insert = QueryBuilder::<Sqlite>::new(
                "INSERT INTO series (job_id, name, unit, position, t) ",
            );
            insert.push_values(
                results.series.iter().enumerate(),
                |mut row, (position, s)| {
                    row.push_bind(id_text.clone())
                        .push_bind(s.name.clone())
                        .push_bind(s.unit.clone())
                        .push_bind(position as i64)
                        .push_bind(blob::encode(&s.t));
                },
            );
            insert.build().execute(&mut *tx).await?;
        }
        let columns: Vec<_> = results
            .series
            .iter()
            .flat_map(|s| s.columns.iter().enumerate().map(move |(p, c)| (s, p, c)))
            .collect();
        for chunk in columns.chunks(ROWS_PER_INSERT) {
            let mut insert = QueryBuilder::<Sqlite>::new(
                "INSERT INTO series_columns (job_id, name, position, label, probe, samples) ",
            );
            insert.push_values(chunk, |mut row, &(s, position, c)| {
                row.push_bind(id_text.clone())
                    .push_bind(s.name.clone())
                    .push_bind(position as i64)
                    .push_bind(c.label.clone())
                    .push_bind(c.probe.as_ref().map(|p| p.to_string()))
                    .push_bind(blob::encode_column(&c.values));
            });
            insert.build().execute(&mut *tx).await?;
        }
        tx.commit().await?;
        Ok(true)
    }

    pub(crate) async fn finish_failed(
        &self,
        id: Uuid,
        attempt: u32,
        failure: &JobFailure,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'failed', finished_at = ?3, lease_until = NULL, \
                 error_title = ?4, error_detail = ?5, revision = revision + 1 \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .bind(failure.title.clone())
        .bind(failure.detail.clone())
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(crate) async fn finish_cancelled(
        &self,
        id: Uuid,
        attempt: u32,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'cancelled', finished_at = ?3, lease_until = NULL, \
                 revision = revision + 1 \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(crate) async fn requeue(
        &self,
        id: Uuid,
        attempt: u32,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET \
                 status = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END, \
                 finished_at = CASE WHEN cancel_requested THEN ?3 ELSE NULL END, \
                 started_at = CASE WHEN cancel_requested OR runs IS NOT NULL \
                     THEN started_at ELSE NULL END, \
                 progress = CASE WHEN cancel_requested OR runs IS NOT NULL THEN progress ELSE 0 END, \
                 attempts = attempts - 1, lease_until = NULL, revision = revision + 1 \
             WHERE id = ?1 AND status = 'running' AND attempts = ?2",
        )
        .bind(id.to_string())
        .bind(i64::from(attempt))
        .bind(timestamp(now))
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// The job after the request, or `None` when it was not queued or
    /// running.
    pub(crate) async fn request_cancel(
        &self,
        id: Uuid,
        now: DateTime<Utc>,
    ) -> Result<Option<JobRecord>, StoreError> {
        let row: Option<JobRow> = sqlx::query_as(concat!(
            "UPDATE jobs SET \
                 status = CASE WHEN status = 'queued' OR runs IS NOT NULL AND lease_until IS NULL \
                     THEN 'cancelled' ELSE status END, \
                 finished_at = CASE WHEN status = 'queued' OR runs IS NOT NULL AND lease_until IS NULL \
                     THEN ?2 ELSE finished_at END, \
                 revision = revision + (status = 'queued' OR runs IS NOT NULL AND lease_until IS NULL), \
                 cancel_requested = 1 \
             WHERE id = ?1 AND status IN ('queued', 'running') \
             RETURNING ",
            job_columns!()
        ))
        .bind(id.to_string())
        .bind(timestamp(now))
        .fetch_optional(&self.writer)
        .await?;
        row.map(JobRecord::try_from).transpose()
    }

    /// Whether a finished job was deleted.
    pub(crate) async fn delete_finished(&self, id: Uuid) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "DELETE FROM jobs WHERE id = ?1 AND status IN ('succeeded', 'failed', 'cancelled')",
        )
        .bind(id.to_string())
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(crate) async fn delete_finished_before(
        &self,
        cutoff: DateTime<Utc>,
    ) -> Result<u64, StoreError> {
        let done = sqlx::query(
            "DELETE FROM jobs WHERE finished_at IS NOT NULL AND finished_at < ?1 \
               AND status IN ('succeeded', 'failed', 'cancelled')",
        )
        .bind(timestamp(cutoff))
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected())
    }
}
