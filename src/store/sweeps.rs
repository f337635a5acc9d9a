//! The `sweep_runs` table: the runs of a sweep job as tasks any worker can
//! claim (one statement, like a job claim), each run's row stored the moment
//! it finishes, the job's progress the fraction done. A `kill -9` loses only
//! the runs in flight: [`Store::recover_sweep_runs`] puts them back in the
//! queue and finished runs are never claimed again.

use uuid::Uuid;

use super::{Store, StoreError};

/// A run a worker has just claimed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClaimedRun {
    pub job_id: Uuid,
    pub run_index: usize,
    /// This claim's number; finishing checks it.
    pub attempt: u32,
}

/// How far a sweep is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepCounts {
    pub runs: usize,
    pub done: usize,
}

#[derive(sqlx::FromRow)]
struct ClaimRow {
    job_id: String,
    run_index: i64,
    attempts: i64,
}

fn index(i: i64) -> Result<usize, StoreError> {
    usize::try_from(i).map_err(|e| StoreError::Corrupt(format!("run index {i}: {e}")))
}

impl Store {
    /// Queues the `runs` runs of a sweep job (in one transaction).
    pub async fn insert_sweep_runs(&self, job_id: Uuid, runs: usize) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        for i in 0..runs {
            sqlx::query("INSERT INTO sweep_runs (job_id, run_index) VALUES (?1, ?2)")
                .bind(job_id.to_string())
                .bind(i as i64)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Claims the next queued run of the oldest sweep job not being
    /// cancelled, in one statement (two workers never get the same run).
    pub async fn claim_sweep_run(&self) -> Result<Option<ClaimedRun>, StoreError> {
        let row: Option<ClaimRow> = sqlx::query_as(
            "UPDATE sweep_runs SET status = 'running', attempts = attempts + 1 \
             WHERE (job_id, run_index) = ( \
                 SELECT r.job_id, r.run_index FROM sweep_runs r JOIN jobs j ON j.id = r.job_id \
                 WHERE r.status = 'queued' AND NOT j.cancel_requested \
                 ORDER BY j.created_at, j.seq, r.run_index LIMIT 1) \
             RETURNING job_id, run_index, attempts",
        )
        .fetch_optional(&self.pool)
        .await?;
        row.map(|r| {
            Ok(ClaimedRun {
                job_id: Uuid::parse_str(&r.job_id)
                    .map_err(|e| StoreError::Corrupt(format!("job id: {e}")))?,
                run_index: index(r.run_index)?,
                attempt: u32::try_from(r.attempts)
                    .map_err(|e| StoreError::Corrupt(e.to_string()))?,
            })
        })
        .transpose()
    }

    /// Stores a finished run's row and the job's progress, in one
    /// transaction, guarded by the claim: false if the run was re-queued or
    /// cancelled meanwhile (nothing written).
    pub async fn finish_sweep_run(
        &self,
        run: &ClaimedRun,
        row_json: &str,
    ) -> Result<bool, StoreError> {
        let id = run.job_id.to_string();
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE sweep_runs SET status = 'done', row = ?1 \
             WHERE job_id = ?2 AND run_index = ?3 AND status = 'running' AND attempts = ?4",
        )
        .bind(row_json.to_owned())
        .bind(id.clone())
        .bind(run.run_index as i64)
        .bind(i64::from(run.attempt))
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if done == 1 {
            sqlx::query(
                "UPDATE jobs SET progress = ( \
                     SELECT CAST(SUM(status = 'done') AS REAL) / COUNT(*) \
                     FROM sweep_runs WHERE job_id = ?1) \
                 WHERE id = ?1",
            )
            .bind(id)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(done == 1)
    }

    /// The stored rows of a sweep, `(run_index, row JSON)`, in run order.
    pub async fn sweep_rows(&self, job_id: Uuid) -> Result<Vec<(usize, String)>, StoreError> {
        let rows: Vec<(i64, String)> = sqlx::query_as(
            "SELECT run_index, row FROM sweep_runs \
             WHERE job_id = ?1 AND status = 'done' ORDER BY run_index",
        )
        .bind(job_id.to_string())
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(|(i, r)| Ok((index(i)?, r))).collect()
    }

    /// Runs in all and runs done.
    pub async fn sweep_counts(&self, job_id: Uuid) -> Result<SweepCounts, StoreError> {
        let (runs, done): (i64, i64) = sqlx::query_as(
            "SELECT COUNT(*), COALESCE(SUM(status = 'done'), 0) FROM sweep_runs WHERE job_id = ?1",
        )
        .bind(job_id.to_string())
        .fetch_one(&self.pool)
        .await?;
        Ok(SweepCounts {
            runs: index(runs)?,
            done: index(done)?,
        })
    }

    /// Cancels every queued run of a job; runs in flight finish or are
    /// stopped by their workers. Returns how many were cancelled.
    pub async fn cancel_sweep_runs(&self, job_id: Uuid) -> Result<u64, StoreError> {
        Ok(sqlx::query(
            "UPDATE sweep_runs SET status = 'cancelled' WHERE job_id = ?1 AND status = 'queued'",
        )
        .bind(job_id.to_string())
        .execute(&self.pool)
        .await?
        .rows_affected())
    }

    /// On start: the runs an earlier process left running go back to the
    /// queue (their claim counted); finished runs stay done.
    pub async fn recover_sweep_runs(&self) -> Result<u64, StoreError> {
        Ok(
            sqlx::query("UPDATE sweep_runs SET status = 'queued' WHERE status = 'running'")
                .execute(&self.pool)
                .await?
                .rows_affected(),
        )
    }
}

#[cfg(test)]
mod tests {
    use chrono::Utc;

    use super::*;

    async fn store() -> (Store, tempfile::TempDir) {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("t.db").display());
        (Store::connect(&url).await.unwrap(), dir)
    }

    #[tokio::test]
    async fn two_claimers_share_a_sweep_and_a_crash_loses_only_runs_in_flight() {
        let (store, _dir) = store().await;
        let id = Uuid::new_v4();
        store.insert_job(id, None, "{}", Utc::now()).await.unwrap();
        store.insert_sweep_runs(id, 5).await.unwrap();
        // Two workers claim in turn: distinct runs, in order.
        let a = store.claim_sweep_run().await.unwrap().unwrap();
        let b = store.claim_sweep_run().await.unwrap().unwrap();
        assert_eq!((a.run_index, b.run_index), (0, 1));
        assert!(store.finish_sweep_run(&a, r#"{"r":0}"#).await.unwrap());
        let job = store.get_job(id).await.unwrap().unwrap();
        assert!((job.progress - 0.2).abs() < 1e-12);
        // kill -9 with b in flight: b is queued again, a stays done.
        assert_eq!(store.recover_sweep_runs().await.unwrap(), 1);
        assert!(!store.finish_sweep_run(&b, "{}").await.unwrap());
        let again = store.claim_sweep_run().await.unwrap().unwrap();
        assert_eq!((again.run_index, again.attempt), (1, 2));
        assert!(store.finish_sweep_run(&again, r#"{"r":1}"#).await.unwrap());
        assert_eq!(
            store.sweep_rows(id).await.unwrap(),
            vec![(0, r#"{"r":0}"#.to_owned()), (1, r#"{"r":1}"#.to_owned())]
        );
        // Cancel: the queued runs go, nothing more is claimed.
        assert_eq!(store.cancel_sweep_runs(id).await.unwrap(), 3);
        assert!(store.claim_sweep_run().await.unwrap().is_none());
        assert_eq!(
            store.sweep_counts(id).await.unwrap(),
            SweepCounts { runs: 5, done: 2 }
        );
    }
}
