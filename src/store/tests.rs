//! The store against a real SQLite file.

use chrono::Utc;
use uuid::Uuid;

use super::*;

async fn store() -> (Store, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("t.db").display());
    (Store::connect(&url).await.unwrap(), dir)
}

async fn queued(store: &Store) -> Uuid {
    let id = Uuid::new_v4();
    store.insert_job(id, None, "{}", Utc::now()).await.unwrap();
    id
}

#[tokio::test]
async fn claims_are_oldest_first_and_never_shared() {
    let (store, _dir) = store().await;
    let mut ids = Vec::new();
    for _ in 0..6 {
        ids.push(queued(&store).await);
    }
    // Eight claimers race for six jobs: each job goes to exactly one.
    let claims = futures_join(&store, 8).await;
    let mut claimed: Vec<Uuid> = claims.iter().flatten().map(|c| c.id).collect();
    assert_eq!(claimed.len(), 6);
    claimed.sort();
    claimed.dedup();
    assert_eq!(claimed.len(), 6);
    assert!(claims.iter().flatten().all(|c| c.attempt == 1));
    assert!(store.claim_next(Utc::now()).await.unwrap().is_none());
}

async fn futures_join(store: &Store, n: usize) -> Vec<Option<ClaimedJob>> {
    let tasks: Vec<_> = (0..n)
        .map(|_| {
            let s = store.clone();
            tokio::spawn(async move { s.claim_next(Utc::now()).await.unwrap() })
        })
        .collect();
    let mut out = Vec::new();
    for t in tasks {
        out.push(t.await.unwrap());
    }
    out
}

#[tokio::test]
async fn the_oldest_job_is_claimed_first() {
    let (store, _dir) = store().await;
    let first = queued(&store).await;
    let _second = queued(&store).await;
    assert_eq!(
        store.claim_next(Utc::now()).await.unwrap().unwrap().id,
        first
    );
}

#[tokio::test]
async fn recovery_requeues_then_fails_after_max_attempts() {
    let (store, _dir) = store().await;
    let id = queued(&store).await;
    for attempt in 1..=3 {
        let c = store.claim_next(Utc::now()).await.unwrap().unwrap();
        assert_eq!((c.id, c.attempt), (id, attempt));
        // The process dies here; the next start recovers.
        let r = store.recover(3, Utc::now()).await.unwrap();
        let job = store.get_job(id).await.unwrap().unwrap();
        if attempt < 3 {
            assert_eq!(r.requeued, 1);
            assert_eq!(job.status, JobStatus::Queued);
            assert_eq!(job.progress, 0.0);
        } else {
            assert_eq!(r.failed, 1);
            assert_eq!(job.status, JobStatus::Failed);
            let e = job.error.unwrap();
            assert!(e.detail.contains("3 times"), "{}", e.detail);
        }
    }
}

#[tokio::test]
async fn a_stale_attempt_cannot_finish_the_job() {
    let (store, _dir) = store().await;
    let id = queued(&store).await;
    let first = store.claim_next(Utc::now()).await.unwrap().unwrap();
    store.recover(3, Utc::now()).await.unwrap();
    let second = store.claim_next(Utc::now()).await.unwrap().unwrap();
    assert_eq!(second.attempt, 2);
    assert!(
        !store
            .finish_cancelled(id, first.attempt, Utc::now())
            .await
            .unwrap()
    );
    assert_eq!(
        store
            .write_progress(id, first.attempt, 0.5, Utc::now())
            .await
            .unwrap(),
        None
    );
    assert_eq!(
        store
            .write_progress(id, second.attempt, 0.5, Utc::now())
            .await
            .unwrap(),
        Some(false)
    );
    let series = [StoredSeries {
        name: "s".into(),
        unit: "m".into(),
        t: vec![0.0, 1.0],
        columns: vec![StoredColumn {
            label: "a".into(),
            probe: None,
            values: vec![1.0, 2.0],
        }],
    }];
    assert!(
        store
            .finish_succeeded(id, second.attempt, "{}", "{}", &series, Utc::now())
            .await
            .unwrap()
    );
    assert_eq!(store.series(id, "s").await.unwrap().unwrap(), series[0]);
    // Deleting takes the results with it.
    assert_eq!(store.delete_job(id).await.unwrap(), DeleteOutcome::Deleted);
    assert!(store.series(id, "s").await.unwrap().is_none());
    assert!(store.results_index(id).await.unwrap().is_none());
}

#[tokio::test]
async fn cancel_and_requeue() {
    let (store, _dir) = store().await;
    let id = queued(&store).await;
    let c = store.claim_next(Utc::now()).await.unwrap().unwrap();
    // Shutdown: back to the queue, the attempt not counted.
    assert!(store.requeue(id, c.attempt, Utc::now()).await.unwrap());
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!((job.status, job.attempts), (JobStatus::Queued, 0));
    // Running, cancel requested, then the process stops: cancelled.
    let c = store.claim_next(Utc::now()).await.unwrap().unwrap();
    assert!(matches!(
        store.request_cancel(id, Utc::now()).await.unwrap(),
        CancelOutcome::Requested(_)
    ));
    assert_eq!(
        store
            .write_progress(id, c.attempt, 0.1, Utc::now())
            .await
            .unwrap(),
        Some(true)
    );
    assert_eq!(store.recover(3, Utc::now()).await.unwrap().cancelled, 1);
    assert!(matches!(
        store.request_cancel(id, Utc::now()).await.unwrap(),
        CancelOutcome::AlreadyFinished(JobStatus::Cancelled)
    ));
    assert_eq!(
        store
            .request_cancel(Uuid::new_v4(), Utc::now())
            .await
            .unwrap(),
        CancelOutcome::NotFound
    );
}

#[tokio::test]
async fn a_claim_timed_before_a_late_submission_never_starts_it_before_its_creation() {
    // A worker reads the clock, then waits for the write lock while a job is
    // submitted: the job must not appear to start before it was created.
    let (store, _dir) = store().await;
    let worker_clock = Utc::now();
    let created = worker_clock + chrono::Duration::milliseconds(5);
    let id = Uuid::new_v4();
    store.insert_job(id, None, "{}", created).await.unwrap();
    store.claim_next(worker_clock).await.unwrap().unwrap();
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.started_at, Some(job.created_at));
}
