//! The `jobs` table on PostgreSQL: submit, read, list, claim, heartbeat,
//! finish, cancel, delete.

use std::time::Duration;

use chrono::{DateTime, Utc};
use uuid::Uuid;

use super::{PgStore, count, unsigned};
use crate::store::{
    ClaimedJob, JobFailure, JobRecord, JobStatus, Page, ROWS_PER_INSERT, StoreError, StoredResults,
    TaskPlan, abandoned, blob,
};
use sqlx::{Postgres, QueryBuilder};

/// The columns of a [`JobRow`], in its order.
macro_rules! job_columns {
    () => {
        "seq, id, name, status, progress, spec, created_at, started_at, finished_at, \
         attempts, cancel_requested, error_title, error_detail, revision, runs, runs_done"
    };
}

/// A row of `jobs`, as PostgreSQL hands it over.
#[derive(sqlx::FromRow)]
struct JobRow {
    seq: i64,
    id: Uuid,
    name: Option<String>,
    status: String,
    progress: f64,
    spec: String,
    created_at: DateTime<Utc>,
    started_at: Option<DateTime<Utc>>,
    finished_at: Option<DateTime<Utc>>,
    attempts: i32,
    cancel_requested: bool,
    error_title: Option<String>,
    error_detail: Option<String>,
    revision: i64,
    runs: Option<i32>,
    runs_done: i32,
}

impl TryFrom<JobRow> for JobRecord {
    type Error = StoreError;
    fn try_from(r: JobRow) -> Result<Self, StoreError> {
        Ok(JobRecord {
            id: r.id,
            seq: r.seq,
            name: r.name,
            status: r.status.parse().map_err(StoreError::Corrupt)?,
            progress: r.progress,
            spec: r.spec,
            created_at: r.created_at,
            started_at: r.started_at,
            finished_at: r.finished_at,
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
    id: Uuid,
    spec: String,
    attempts: i32,
}

impl PgStore {
    pub(crate) async fn insert_job(
        &self,
        id: Uuid,
        name: Option<&str>,
        spec_json: &str,
        plan: Option<&TaskPlan>,
        now: DateTime<Utc>,
    ) -> Result<JobRecord, StoreError> {
        let mut tx = self.pool.begin().await?;
        let row: JobRow = sqlx::query_as(concat!(
            "INSERT INTO jobs (id, name, status, spec, created_at, runs) \
             VALUES ($1, $2, 'queued', $3, $4, $5) RETURNING ",
            job_columns!()
        ))
        .bind(id)
        .bind(name.map(str::to_owned))
        .bind(spec_json.to_owned())
        .bind(now)
        .bind(plan.map(|p| p.runs as i32))
        .fetch_one(&mut *tx)
        .await?;
        for (task, runs) in plan.iter().flat_map(|p| p.tasks.iter()).enumerate() {
            sqlx::query(
                "INSERT INTO sweep_tasks (job_id, task, first_run, end_run) VALUES ($1, $2, $3, $4)",
            )
            .bind(id)
            .bind(task as i32)
            .bind(runs.start as i32)
            .bind(runs.end as i32)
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
            " FROM jobs WHERE id = $1"
        ))
        .bind(id)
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
            " FROM jobs WHERE ($1::text IS NULL OR status = $1) AND ($2::bigint IS NULL OR seq < $2) \
             ORDER BY seq DESC LIMIT $3"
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
    /// was requested, failed otherwise. Each statement locks only rows no
    /// one else holds, so workers running this together never wait.
    pub(crate) async fn expire_exhausted(
        &self,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<(), StoreError> {
        sqlx::query(
            "UPDATE jobs SET status = 'cancelled', finished_at = $1, \
                 lease_until = NULL, revision = revision + 1 \
             WHERE seq IN (SELECT seq FROM jobs \
                           WHERE status = 'running' AND cancel_requested \
                             AND (lease_until IS NULL OR lease_until < now()) \
                           FOR UPDATE SKIP LOCKED)",
        )
        .bind(now)
        .execute(&self.pool)
        .await?;
        let mut tx = self.pool.begin().await?;
        let exhausted: Vec<(i64, i32)> = sqlx::query_as(
            "SELECT seq, attempts FROM jobs \
             WHERE status = 'running' AND attempts >= $1 \
               AND (lease_until IS NULL OR lease_until < now()) \
             FOR UPDATE SKIP LOCKED",
        )
        .bind(count(max_attempts))
        .fetch_all(&mut *tx)
        .await?;
        for (seq, n) in exhausted {
            let failure = abandoned(unsigned(n)?, max_attempts);
            sqlx::query(
                "UPDATE jobs SET status = 'failed', finished_at = $2, \
                     lease_until = NULL, error_title = $3, error_detail = $4, \
                     revision = revision + 1 \
                 WHERE seq = $1",
            )
            .bind(seq)
            .bind(now)
            .bind(failure.title)
            .bind(failure.detail)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// One statement: the oldest queued job, or a running one whose lease
    /// expired with attempts left. The CTE is `MATERIALIZED` so that the
    /// `LIMIT 1` and the row lock hold before the update; `SKIP LOCKED`
    /// lets concurrent claimers take the next row instead of waiting.
    pub(crate) async fn claim_next(
        &self,
        lease: Duration,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<Option<ClaimedJob>, StoreError> {
        let row: Option<ClaimRow> = sqlx::query_as(
            "WITH next AS MATERIALIZED ( \
                 SELECT seq FROM jobs \
                 WHERE (status = 'queued' \
                        OR (status = 'running' AND NOT cancel_requested AND attempts < $3 \
                            AND (lease_until IS NULL OR lease_until < now()))) \
                   AND NOT EXISTS (SELECT 1 FROM sweep_tasks t \
                                   WHERE t.job_id = jobs.id AND t.status <> 'done') \
                 ORDER BY seq LIMIT 1 \
                 FOR UPDATE SKIP LOCKED) \
             UPDATE jobs SET status = 'running', started_at = GREATEST($1, created_at), \
                 lease_until = now() + make_interval(secs => $2), \
                 progress = CASE WHEN runs IS NULL THEN 0 ELSE progress END, \
                 attempts = attempts + 1, revision = revision + 1 \
             FROM next WHERE jobs.seq = next.seq \
             RETURNING jobs.id, jobs.spec, jobs.attempts",
        )
        .bind(now)
        .bind(lease.as_secs_f64())
        .bind(count(max_attempts))
        .fetch_optional(&self.pool)
        .await?;
        row.map(|r| {
            Ok(ClaimedJob {
                id: r.id,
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
            "UPDATE jobs SET progress = $3, \
                 revision = revision + CASE WHEN progress <> $3 THEN 1 ELSE 0 END, \
                 lease_until = now() + make_interval(secs => $4) \
             WHERE id = $1 AND status = 'running' AND attempts = $2 \
             RETURNING cancel_requested",
        )
        .bind(id)
        .bind(count(attempt))
        .bind(progress)
        .bind(lease.as_secs_f64())
        .fetch_optional(&self.pool)
        .await?)
    }

    pub(crate) async fn finish_succeeded(
        &self,
        id: Uuid,
        attempt: u32,
        results: &StoredResults<'_>,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'succeeded', progress = 1, finished_at = $3, \
                 lease_until = NULL, error_title = NULL, error_detail = NULL, \
                 revision = revision + 1 \
             WHERE id = $1 AND status = 'running' AND attempts = $2",
        )
        .bind(id)
        .bind(count(attempt))
        .bind(now)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 0 {
            tx.rollback().await?;
            return Ok(false);
        }
        sqlx::query(
            "INSERT INTO results (job_id, results, envelopes, sweep) VALUES ($1, $2, $3, $4)",
        )
        .bind(id)
        .bind(results.results.to_owned())
        .bind(results.envelopes.to_owned())
        .bind(results.sweep.map(str::to_owned))
        .execute(&mut *tx)
        .await?;
        // Multi-row INSERTs: a job's results are a few series and up to
        // hundreds of columns, one round trip each otherwise.
        if !results.series.is_empty() {
            let mut insert = QueryBuilder::<Postgres>::new(
                "INSERT INTO series (job_id, name, unit, position, t) ",
            );
            insert.push_values(
                results.series.iter().enumerate(),
                |mut row, (position, s)| {
                    row.push_bind(id)
                        .push_bind(s.name.clone())
                        .push_bind(s.unit.clone())
                        .push_bind(position as i32)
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
            let mut insert = QueryBuilder::<Postgres>::new(
                "INSERT INTO series_columns (job_id, name, position, label, probe, samples) ",
            );
            insert.push_values(chunk, |mut row, &(s, position, c)| {
                row.push_bind(id)
                    .push_bind(s.name.clone())
                    .push_bind(position as i32)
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
            "UPDATE jobs SET status = 'failed', finished_at = $3, lease_until = NULL, \
                 error_title = $4, error_detail = $5, revision = revision + 1 \
             WHERE id = $1 AND status = 'running' AND attempts = $2",
        )
        .bind(id)
        .bind(count(attempt))
        .bind(now)
        .bind(failure.title.clone())
        .bind(failure.detail.clone())
        .execute(&self.pool)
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
            "UPDATE jobs SET status = 'cancelled', finished_at = $3, \
                 lease_until = NULL, revision = revision + 1 \
             WHERE id = $1 AND status = 'running' AND attempts = $2",
        )
        .bind(id)
        .bind(count(attempt))
        .bind(now)
        .execute(&self.pool)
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
                 finished_at = CASE WHEN cancel_requested THEN $3 ELSE NULL END, \
                 started_at = CASE WHEN cancel_requested OR runs IS NOT NULL \
                     THEN started_at ELSE NULL END, \
                 progress = CASE WHEN cancel_requested OR runs IS NOT NULL THEN progress ELSE 0 END, \
                 attempts = attempts - 1, lease_until = NULL, revision = revision + 1 \
             WHERE id = $1 AND status = 'running' AND attempts = $2",
        )
        .bind(id)
        .bind(count(attempt))
        .bind(now)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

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
                     THEN $2 ELSE finished_at END, \
                 revision = revision + CASE WHEN status = 'queued' OR runs IS NOT NULL \
                     AND lease_until IS NULL THEN 1 ELSE 0 END, \
                 cancel_requested = true \
             WHERE id = $1 AND status IN ('queued', 'running') \
             RETURNING ",
            job_columns!()
        ))
        .bind(id)
        .bind(now)
        .fetch_optional(&self.pool)
        .await?;
        row.map(JobRecord::try_from).transpose()
    }

    pub(crate) async fn delete_finished(&self, id: Uuid) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "DELETE FROM jobs WHERE id = $1 AND status IN ('succeeded', 'failed', 'cancelled')",
        )
        .bind(id)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(crate) async fn delete_finished_before(
        &self,
        cutoff: DateTime<Utc>,
    ) -> Result<u64, StoreError> {
        let done = sqlx::query(
            "DELETE FROM jobs WHERE finished_at < $1 \
               AND status IN ('succeeded', 'failed', 'cancelled')",
        )
        .bind(cutoff)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected())
    }
}
