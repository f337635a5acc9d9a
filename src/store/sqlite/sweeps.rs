//! The tasks and stored runs of sweeps on SQLite (migrations/sqlite,
//! `*_sweeps.sql`).

use std::time::Duration;

use chrono::{DateTime, Utc};
use sqlx::{QueryBuilder, Sqlite};
use uuid::Uuid;

use super::{SqliteStore, db_now, lease_modifier, timestamp, unsigned};
use crate::store::{ClaimedTask, JobFailure, StoreError, abandoned_task};

#[derive(sqlx::FromRow)]
struct TaskRow {
    job_id: String,
    task: i64,
    first_run: i64,
    end_run: i64,
    attempts: i64,
}

impl SqliteStore {
    /// Fails every sweep with an expired task that has no attempts left.
    pub(crate) async fn expire_exhausted_tasks(
        &self,
        max_attempts: u32,
        now: DateTime<Utc>,
    ) -> Result<(), StoreError> {
        let failure = abandoned_task(max_attempts);
        sqlx::query(concat!(
            "UPDATE jobs SET status = 'failed', finished_at = ?1, lease_until = NULL, \
                 error_title = ?2, error_detail = ?3, revision = revision + 1 \
             WHERE status IN ('queued', 'running') AND id IN ( \
                 SELECT job_id FROM sweep_tasks WHERE status = 'running' AND attempts >= ?4 \
                   AND lease_until < ",
            db_now!(),
            ")"
        ))
        .bind(timestamp(now))
        .bind(failure.title)
        .bind(failure.detail)
        .bind(i64::from(max_attempts))
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    pub(crate) async fn claim_task(
        &self,
        lease: Duration,
        max_attempts: u32,
    ) -> Result<Option<ClaimedTask>, StoreError> {
        let mut tx = self.writer.begin().await?;
        let row: Option<TaskRow> = sqlx::query_as(concat!(
            "UPDATE sweep_tasks SET status = 'running', attempts = attempts + 1, \
                 lease_until = strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?1) \
             WHERE rowid = (SELECT t.rowid FROM sweep_tasks t JOIN jobs j ON j.id = t.job_id \
                            WHERE j.status IN ('queued', 'running') AND NOT j.cancel_requested \
                              AND (t.status = 'queued' OR (t.status = 'running' AND t.attempts < ?2 \
                                   AND t.lease_until < ",
            db_now!(),
            ")) \
                            ORDER BY j.seq, t.task LIMIT 1) \
             RETURNING job_id, task, first_run, end_run, attempts"
        ))
        .bind(lease_modifier(lease))
        .bind(i64::from(max_attempts))
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            tx.rollback().await?;
            return Ok(None);
        };
        let spec: String = sqlx::query_scalar(
            "UPDATE jobs SET status = 'running', \
                 started_at = COALESCE(started_at, strftime('%Y-%m-%dT%H:%M:%fZ', 'now')), \
                 revision = revision + (status = 'queued') \
             WHERE id = ?1 RETURNING spec",
        )
        .bind(row.job_id.clone())
        .fetch_one(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(Some(ClaimedTask {
            job_id: Uuid::parse_str(&row.job_id)
                .map_err(|e| StoreError::Corrupt(format!("job id {:?}: {e}", row.job_id)))?,
            task: unsigned(row.task)?,
            runs: unsigned(row.first_run)?..unsigned(row.end_run)?,
            spec,
            attempt: unsigned(row.attempts)?,
        }))
    }

    pub(crate) async fn task_heartbeat(
        &self,
        task: &ClaimedTask,
        lease: Duration,
    ) -> Result<Option<bool>, StoreError> {
        Ok(sqlx::query_scalar(
            "UPDATE sweep_tasks SET lease_until = strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?4) \
             WHERE job_id = ?1 AND task = ?2 AND attempts = ?3 AND status = 'running' \
             RETURNING (SELECT status <> 'running' OR cancel_requested FROM jobs \
                        WHERE id = sweep_tasks.job_id)",
        )
        .bind(task.job_id.to_string())
        .bind(i64::from(task.task))
        .bind(i64::from(task.attempt))
        .bind(lease_modifier(lease))
        .fetch_optional(&self.writer)
        .await?)
    }

    pub(crate) async fn runs_stored(&self, task: &ClaimedTask) -> Result<Vec<u32>, StoreError> {
        let runs: Vec<i64> = sqlx::query_scalar(
            "SELECT run FROM sweep_rows WHERE job_id = ?1 AND run >= ?2 AND run < ?3 ORDER BY run",
        )
        .bind(task.job_id.to_string())
        .bind(i64::from(task.runs.start))
        .bind(i64::from(task.runs.end))
        .fetch_all(&self.pool)
        .await?;
        runs.into_iter().map(unsigned).collect()
    }

    pub(crate) async fn store_runs(
        &self,
        task: &ClaimedTask,
        runs: &[(u32, String)],
    ) -> Result<bool, StoreError> {
        let id = task.job_id.to_string();
        // One statement for the batch; a run stored before leaves it short.
        let mut insert =
            QueryBuilder::<Sqlite>::new("INSERT INTO sweep_rows (job_id, run, row) SELECT ");
        insert
            .push_bind(id.clone())
            .push(", column1, column2 FROM (");
        insert.push_values(runs, |mut values, (run, row)| {
            values.push_bind(i64::from(*run)).push_bind(row.as_str());
        });
        insert
            .push(
                ") WHERE EXISTS ( \
                 SELECT 1 FROM sweep_tasks t JOIN jobs j ON j.id = t.job_id \
                 WHERE t.job_id = ",
            )
            .push_bind(id.clone())
            .push(" AND t.task = ")
            .push_bind(i64::from(task.task))
            .push(" AND t.attempts = ")
            .push_bind(i64::from(task.attempt))
            .push(" AND t.status = 'running' AND j.status = 'running') ON CONFLICT DO NOTHING");
        let insert = insert.build();
        let mut tx = self.writer.begin().await?;
        let stored = insert.execute(&mut *tx).await?;
        if stored.rows_affected() != runs.len() as u64 {
            tx.rollback().await?;
            return Ok(false);
        }
        sqlx::query(
            "UPDATE jobs SET runs_done = runs_done + ?2, \
                 progress = MIN(1.0, (runs_done + ?2) * 1.0 / runs), revision = revision + 1 \
             WHERE id = ?1",
        )
        .bind(id)
        .bind(runs.len() as i64)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(true)
    }

    pub(crate) async fn finish_task(&self, task: &ClaimedTask) -> Result<bool, StoreError> {
        let query = sqlx::query(
            "UPDATE sweep_tasks SET status = 'done', lease_until = NULL \
             WHERE job_id = ?1 AND task = ?2 AND attempts = ?3 AND status = 'running'",
        );
        self.end_task(query, task).await
    }

    pub(crate) async fn requeue_task(&self, task: &ClaimedTask) -> Result<bool, StoreError> {
        let query = sqlx::query(
            "UPDATE sweep_tasks SET status = 'queued', attempts = attempts - 1, lease_until = NULL \
             WHERE job_id = ?1 AND task = ?2 AND attempts = ?3 AND status = 'running'",
        );
        self.end_task(query, task).await
    }

    /// Runs `query`, which ends the attempt's hold on `task`.
    async fn end_task(
        &self,
        query: sqlx::query::Query<'_, sqlx::Sqlite, sqlx::sqlite::SqliteArguments>,
        task: &ClaimedTask,
    ) -> Result<bool, StoreError> {
        let done = query
            .bind(task.job_id.to_string())
            .bind(i64::from(task.task))
            .bind(i64::from(task.attempt))
            .execute(&self.writer)
            .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(crate) async fn fail_sweep(
        &self,
        task: &ClaimedTask,
        failure: &JobFailure,
        now: DateTime<Utc>,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'failed', finished_at = ?2, lease_until = NULL, \
                 error_title = ?3, error_detail = ?4, revision = revision + 1 \
             WHERE id = ?1 AND status = 'running'",
        )
        .bind(task.job_id.to_string())
        .bind(timestamp(now))
        .bind(failure.title.clone())
        .bind(failure.detail.clone())
        .execute(&self.writer)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    pub(crate) async fn sweep_rows(&self, id: Uuid) -> Result<Vec<(u32, String)>, StoreError> {
        let rows: Vec<(i64, String)> =
            sqlx::query_as("SELECT run, row FROM sweep_rows WHERE job_id = ?1 ORDER BY run")
                .bind(id.to_string())
                .fetch_all(&self.pool)
                .await?;
        rows.into_iter()
            .map(|(run, row)| Ok((unsigned(run)?, row)))
            .collect()
    }

    pub(crate) async fn sweep_report(&self, id: Uuid) -> Result<Option<String>, StoreError> {
        let report: Option<Option<String>> =
            sqlx::query_scalar("SELECT sweep FROM results WHERE job_id = ?1")
                .bind(id.to_string())
                .fetch_optional(&self.pool)
                .await?;
        Ok(report.flatten())
    }
}
