//! The store contract: every test runs against SQLite (a fresh file) and
//! PostgreSQL (a fresh database in the cluster `TBIS_TEST_POSTGRES_URL`
//! names; `.ci/postgres.sh` starts one). Without that variable the
//! PostgreSQL half is skipped with a message, except under CI, where it fails.

use std::time::Duration;

use chrono::Utc;
use uuid::Uuid;

use super::*;

/// A store and what keeps its database alive.
struct Db {
    store: Store,
    _dir: Option<tempfile::TempDir>,
}

async fn sqlite() -> Db {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("t.db").display());
    Db {
        store: Store::connect(&url).await.unwrap(),
        _dir: Some(dir),
    }
}

/// A fresh database on the test cluster, or `None` (skipped) outside CI.
async fn postgres(test: &str) -> Option<Db> {
    let Ok(admin) = std::env::var("TBIS_TEST_POSTGRES_URL") else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI must run the PostgreSQL store tests: set TBIS_TEST_POSTGRES_URL (.ci/postgres.sh)"
        );
        eprintln!(
            "SKIPPED: PostgreSQL half of store::{test}: TBIS_TEST_POSTGRES_URL is not set \
             (start a cluster with .ci/postgres.sh)"
        );
        return None;
    };
    let name = format!("tbis_test_{}", Uuid::new_v4().simple());
    let mut conn = <sqlx::PgConnection as sqlx::Connection>::connect(&admin)
        .await
        .expect("the test cluster answers");
    sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
        .execute(&mut conn)
        .await
        .unwrap();
    let (base, _) = admin.rsplit_once('/').expect("a URL with a database");
    Some(Db {
        store: Store::connect(&format!("{base}/{name}")).await.unwrap(),
        _dir: None,
    })
}

/// Each test once per backend.
macro_rules! contract {
    ($($name:ident),* $(,)?) => {
        mod on_sqlite {
            $( #[tokio::test] async fn $name() { super::$name(super::sqlite().await).await } )*
        }
        mod on_postgres {
            $(
                #[tokio::test]
                async fn $name() {
                    if let Some(db) = super::postgres(stringify!($name)).await {
                        super::$name(db).await
                    }
                }
            )*
        }
    };
}

contract!(
    claims_are_oldest_first_and_never_shared,
    the_oldest_job_is_claimed_first,
    a_live_lease_is_not_claimed_and_an_expired_one_is,
    a_job_whose_leases_keep_expiring_fails_after_max_attempts,
    an_expired_lease_with_a_cancel_request_is_cancelled,
    a_stale_attempt_cannot_finish_the_job,
    cancel_and_requeue,
    a_claim_timed_before_a_late_submission_never_starts_it_before_its_creation,
    revisions_rise_with_every_visible_change,
    retention_deletes_only_old_finished_jobs,
    stats_count_the_queue,
    a_sweep_is_shared_by_task_and_claimed_as_a_job_once_every_task_is_done,
    an_expired_task_is_claimed_again_and_keeps_its_stored_runs,
    a_task_that_keeps_losing_its_lease_fails_the_sweep,
    cancelling_a_sweep_between_runs_is_immediate,
);

const LONG: LeaseTerms = LeaseTerms {
    lease: Duration::from_secs(30),
    max_attempts: 3,
};

fn short(max_attempts: u32) -> LeaseTerms {
    LeaseTerms {
        lease: Duration::from_millis(300),
        max_attempts,
    }
}

async fn queued(store: &Store) -> Uuid {
    let id = Uuid::new_v4();
    store
        .insert_job(id, None, "{}", None, Utc::now())
        .await
        .unwrap();
    id
}

fn results<'a>(index: &'a str, series: &'a [StoredSeries]) -> StoredResults<'a> {
    StoredResults {
        results: index,
        envelopes: "{}",
        series,
        sweep: None,
    }
}

/// A queued sweep of `runs` runs in tasks of `per_task`.
async fn queued_sweep(store: &Store, runs: u32, per_task: u32) -> Uuid {
    let id = Uuid::new_v4();
    let plan = TaskPlan {
        runs,
        tasks: (0..runs)
            .step_by(per_task as usize)
            .map(|s| s..(s + per_task).min(runs))
            .collect(),
    };
    store
        .insert_job(id, None, "{}", Some(&plan), Utc::now())
        .await
        .unwrap();
    id
}

/// A worker's claim: expired leases ended first, then the oldest job.
async fn claim(store: &Store, terms: LeaseTerms) -> Option<ClaimedJob> {
    store
        .expire_leases(terms.max_attempts, Utc::now())
        .await
        .unwrap();
    store.claim_next(terms, Utc::now()).await.unwrap()
}

/// A worker's claim of a sweep task: expired leases ended first.
async fn claim_task(store: &Store, terms: LeaseTerms) -> Option<ClaimedTask> {
    store
        .expire_leases(terms.max_attempts, Utc::now())
        .await
        .unwrap();
    store.claim_task(terms).await.unwrap()
}

async fn claims_are_oldest_first_and_never_shared(db: Db) {
    let store = db.store;
    for _ in 0..6 {
        queued(&store).await;
    }
    // Eight claimers race for six jobs: each job goes to exactly one.
    let tasks: Vec<_> = (0..8)
        .map(|_| {
            let s = store.clone();
            tokio::spawn(async move { claim(&s, LONG).await })
        })
        .collect();
    let mut claims = Vec::new();
    for t in tasks {
        claims.push(t.await.unwrap());
    }
    let mut claimed: Vec<Uuid> = claims.iter().flatten().map(|c| c.id).collect();
    assert_eq!(claimed.len(), 6);
    claimed.sort();
    claimed.dedup();
    assert_eq!(claimed.len(), 6);
    assert!(claims.iter().flatten().all(|c| c.attempt == 1));
    assert!(claim(&store, LONG).await.is_none());
}

async fn the_oldest_job_is_claimed_first(db: Db) {
    let first = queued(&db.store).await;
    let _second = queued(&db.store).await;
    assert_eq!(claim(&db.store, LONG).await.unwrap().id, first);
}

async fn a_live_lease_is_not_claimed_and_an_expired_one_is(db: Db) {
    let store = db.store;
    let id = queued(&store).await;
    let first = claim(&store, short(3)).await.unwrap();
    // The heartbeat keeps it: past the first lease, nobody can claim it.
    for _ in 0..3 {
        tokio::time::sleep(Duration::from_millis(150)).await;
        assert_eq!(
            store
                .heartbeat(id, first.attempt, 0.2, short(3).lease)
                .await
                .unwrap(),
            Some(false)
        );
        assert!(claim(&store, short(3)).await.is_none());
    }
    // Its worker dies: once the lease has expired, another worker takes it.
    tokio::time::sleep(Duration::from_millis(400)).await;
    let second = claim(&store, LONG).await.unwrap();
    assert_eq!((second.id, second.attempt), (id, 2));
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!((job.status, job.progress), (JobStatus::Running, 0.0));
    // The first worker wakes up: its heartbeat says the lease is lost.
    assert_eq!(
        store
            .heartbeat(id, first.attempt, 0.9, LONG.lease)
            .await
            .unwrap(),
        None
    );
}

async fn a_job_whose_leases_keep_expiring_fails_after_max_attempts(db: Db) {
    let store = db.store;
    let id = queued(&store).await;
    for attempt in 1..=2 {
        let c = claim(&store, short(2)).await.unwrap();
        assert_eq!((c.id, c.attempt), (id, attempt));
        tokio::time::sleep(Duration::from_millis(400)).await;
    }
    assert!(claim(&store, short(2)).await.is_none());
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.status, JobStatus::Failed);
    assert!(job.finished_at.is_some());
    let e = job.error.unwrap();
    assert_eq!(e.title, "abandoned after repeated interruptions");
    assert!(e.detail.contains("2 times"), "{}", e.detail);
}

async fn an_expired_lease_with_a_cancel_request_is_cancelled(db: Db) {
    let store = db.store;
    let id = queued(&store).await;
    claim(&store, short(3)).await.unwrap();
    assert!(matches!(
        store.request_cancel(id, Utc::now()).await.unwrap(),
        CancelOutcome::Requested(_)
    ));
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert!(claim(&store, short(3)).await.is_none());
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.status, JobStatus::Cancelled);
}

async fn a_stale_attempt_cannot_finish_the_job(db: Db) {
    let store = db.store;
    let id = queued(&store).await;
    let first = claim(&store, short(3)).await.unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    let second = claim(&store, LONG).await.unwrap();
    assert_eq!(second.attempt, 2);
    assert!(
        !store
            .finish_cancelled(id, first.attempt, Utc::now())
            .await
            .unwrap()
    );
    let failure = JobFailure {
        title: "t".into(),
        detail: "d".into(),
    };
    assert!(
        !store
            .finish_failed(id, first.attempt, &failure, Utc::now())
            .await
            .unwrap()
    );
    let series = [StoredSeries {
        name: "s".into(),
        unit: "m".into(),
        t: vec![0.0, 1.0, -0.0],
        columns: vec![
            StoredColumn {
                label: "a".into(),
                probe: Some(serde_json::json!({"span": 0, "x": 12.5, "y": 0.0})),
                values: vec![1.0, 2.0, f64::MIN_POSITIVE],
            },
            // Stored as its one value, read back at every sample.
            StoredColumn {
                label: "axle0 left".into(),
                probe: None,
                values: vec![85_000.0; 3],
            },
        ],
    }];
    assert!(
        !store
            .finish_succeeded(id, first.attempt, &results("{}", &series), Utc::now())
            .await
            .unwrap()
    );
    assert!(
        store
            .finish_succeeded(
                id,
                second.attempt,
                &results("{\"a\":1}", &series),
                Utc::now()
            )
            .await
            .unwrap()
    );
    // Written once: a second finish of the same attempt changes nothing.
    assert!(
        !store
            .finish_succeeded(id, second.attempt, &results("{}", &series), Utc::now())
            .await
            .unwrap()
    );
    assert_eq!(store.series(id, "s").await.unwrap().unwrap(), series[0]);
    assert_eq!(
        store.results_index(id).await.unwrap().as_deref(),
        Some("{\"a\":1}")
    );
    // Deleting takes the results with it.
    assert_eq!(store.delete_job(id).await.unwrap(), DeleteOutcome::Deleted);
    assert!(store.series(id, "s").await.unwrap().is_none());
    assert!(store.results_index(id).await.unwrap().is_none());
    assert_eq!(store.delete_job(id).await.unwrap(), DeleteOutcome::NotFound);
}

async fn cancel_and_requeue(db: Db) {
    let store = db.store;
    let id = queued(&store).await;
    let c = claim(&store, LONG).await.unwrap();
    assert_eq!(
        store.delete_job(id).await.unwrap(),
        DeleteOutcome::NotFinished(JobStatus::Running)
    );
    // Shutdown: back to the queue, the attempt not counted.
    assert!(store.requeue(id, c.attempt, Utc::now()).await.unwrap());
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!((job.status, job.attempts), (JobStatus::Queued, 0));
    // Running, cancel requested: the heartbeat says so; a requeue cancels.
    let c = claim(&store, LONG).await.unwrap();
    assert!(matches!(
        store.request_cancel(id, Utc::now()).await.unwrap(),
        CancelOutcome::Requested(_)
    ));
    assert_eq!(
        store
            .heartbeat(id, c.attempt, 0.1, LONG.lease)
            .await
            .unwrap(),
        Some(true)
    );
    assert!(store.requeue(id, c.attempt, Utc::now()).await.unwrap());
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
    // A queued job is cancelled at once.
    let other = queued(&store).await;
    assert!(matches!(
        store.request_cancel(other, Utc::now()).await.unwrap(),
        CancelOutcome::Cancelled(_)
    ));
}

async fn a_claim_timed_before_a_late_submission_never_starts_it_before_its_creation(db: Db) {
    // A worker reads the clock, then waits for the write lock while a job is
    // submitted: the job must not appear to start before it was created.
    let store = db.store;
    let worker_clock = Utc::now();
    let created = worker_clock + chrono::Duration::milliseconds(5);
    let id = Uuid::new_v4();
    store
        .insert_job(id, None, "{}", None, created)
        .await
        .unwrap();
    store.claim_next(LONG, worker_clock).await.unwrap().unwrap();
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.started_at, Some(job.created_at));
}

async fn revisions_rise_with_every_visible_change(db: Db) {
    let store = db.store;
    let id = queued(&store).await;
    let revision = |store: Store| async move { store.get_job(id).await.unwrap().unwrap().revision };
    let r0 = revision(store.clone()).await;
    let c = claim(&store, LONG).await.unwrap();
    let r1 = revision(store.clone()).await;
    store
        .heartbeat(id, c.attempt, 0.5, LONG.lease)
        .await
        .unwrap();
    let r2 = revision(store.clone()).await;
    // A heartbeat without new progress is not a change a watcher sees.
    store
        .heartbeat(id, c.attempt, 0.5, LONG.lease)
        .await
        .unwrap();
    let r3 = revision(store.clone()).await;
    store
        .finish_cancelled(id, c.attempt, Utc::now())
        .await
        .unwrap();
    let r4 = revision(store.clone()).await;
    assert!(
        r0 < r1 && r1 < r2 && r2 == r3 && r3 < r4,
        "{r0} {r1} {r2} {r3} {r4}"
    );
}

async fn retention_deletes_only_old_finished_jobs(db: Db) {
    let store = db.store;
    let old = queued(&store).await;
    let c = claim(&store, LONG).await.unwrap();
    let long_ago = Utc::now() - chrono::Duration::days(10);
    store
        .finish_cancelled(old, c.attempt, long_ago)
        .await
        .unwrap();
    let recent = queued(&store).await;
    let c = claim(&store, LONG).await.unwrap();
    store
        .finish_cancelled(recent, c.attempt, Utc::now())
        .await
        .unwrap();
    let waiting = queued(&store).await;
    let cutoff = Utc::now() - chrono::Duration::days(7);
    assert_eq!(store.delete_finished_before(cutoff).await.unwrap(), 1);
    assert!(store.get_job(old).await.unwrap().is_none());
    assert!(store.get_job(recent).await.unwrap().is_some());
    assert!(store.get_job(waiting).await.unwrap().is_some());
}

async fn stats_count_the_queue(db: Db) {
    let store = db.store;
    for _ in 0..3 {
        queued(&store).await;
    }
    claim(&store, LONG).await.unwrap();
    let stats = store.stats().await.unwrap();
    assert_eq!((stats.queued, stats.running), (2, 1));
    assert!(stats.size_bytes > 0);
}

async fn a_sweep_is_shared_by_task_and_claimed_as_a_job_once_every_task_is_done(db: Db) {
    let store = db.store;
    let id = queued_sweep(&store, 7, 3).await;
    assert!(claim(&store, LONG).await.is_none(), "tasks come first");
    // Four claimers race for three tasks: each goes to exactly one.
    let racers: Vec<_> = (0..4)
        .map(|_| {
            let s = store.clone();
            tokio::spawn(async move { s.claim_task(LONG).await.unwrap() })
        })
        .collect();
    let mut tasks = Vec::new();
    for r in racers {
        tasks.extend(r.await.unwrap());
    }
    tasks.sort_by_key(|t| t.task);
    let ranges: Vec<_> = tasks.iter().map(|t| t.runs.clone()).collect();
    assert_eq!(ranges, [0..3, 3..6, 6..7]);
    assert!(tasks.iter().all(|t| t.job_id == id && t.attempt == 1));
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(
        (job.status, job.runs, job.runs_done),
        (JobStatus::Running, Some(7), 0)
    );

    for t in &tasks {
        assert_eq!(
            store.task_heartbeat(t, LONG.lease).await.unwrap(),
            Some(false)
        );
        // The first run alone, the rest in one batch.
        let rows: Vec<(u32, String)> = t
            .runs
            .clone()
            .map(|run| (run, format!("{{\"run\":{run}}}")))
            .collect();
        assert!(store.store_runs(t, &rows[..1]).await.unwrap());
        assert!(store.store_runs(t, &rows[1..]).await.unwrap());
        // A run is stored once: a batch holding a stored one stores nothing.
        let again = [(t.runs.end + 100, "{}".to_owned()), rows[0].clone()];
        assert!(!store.store_runs(t, &again).await.unwrap());
    }
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.runs_done, 7);
    assert!((job.progress - 1.0).abs() < 1e-12, "{}", job.progress);
    assert!(claim(&store, LONG).await.is_none(), "tasks are still open");
    for t in &tasks {
        assert!(store.finish_task(t).await.unwrap());
        assert!(!store.finish_task(t).await.unwrap(), "done once");
    }
    assert!(claim_task(&store, LONG).await.is_none());
    let finale = claim(&store, LONG).await.expect("the sweep itself");
    assert_eq!(finale.id, id);
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.progress, 1.0, "claiming the sweep keeps its progress");
    let rows = store.sweep_rows(id).await.unwrap();
    assert_eq!(rows.len(), 7);
    assert_eq!(rows[4], (4, "{\"run\":4}".to_owned()));
    let done = StoredResults {
        sweep: Some("{\"rows\":[]}"),
        ..results("{}", &[])
    };
    assert!(
        store
            .finish_succeeded(id, finale.attempt, &done, Utc::now())
            .await
            .unwrap()
    );
    assert_eq!(
        store.sweep_report(id).await.unwrap().as_deref(),
        Some("{\"rows\":[]}")
    );
    assert!(store.delete_job(id).await.unwrap() == DeleteOutcome::Deleted);
    assert!(
        store.sweep_rows(id).await.unwrap().is_empty(),
        "rows go with the job"
    );
}

async fn an_expired_task_is_claimed_again_and_keeps_its_stored_runs(db: Db) {
    let store = db.store;
    let id = queued_sweep(&store, 4, 4).await;
    let first = claim_task(&store, short(3)).await.unwrap();
    assert!(
        store
            .store_runs(&first, &[(1, "{}".to_owned())])
            .await
            .unwrap()
    );
    assert!(claim_task(&store, short(3)).await.is_none(), "leased");
    tokio::time::sleep(Duration::from_millis(400)).await;
    let second = claim_task(&store, short(3)).await.unwrap();
    assert_eq!((second.job_id, second.task, second.attempt), (id, 0, 2));
    assert_eq!(store.runs_stored(&second).await.unwrap(), [1]);
    // The first attempt lost the task: it can neither store nor finish.
    assert!(
        !store
            .store_runs(&first, &[(2, "{}".to_owned())])
            .await
            .unwrap()
    );
    assert_eq!(
        store.task_heartbeat(&first, LONG.lease).await.unwrap(),
        None
    );
    assert!(!store.finish_task(&first).await.unwrap());
    // Giving it back does not count the attempt.
    assert!(store.requeue_task(&second).await.unwrap());
    let third = claim_task(&store, short(3)).await.unwrap();
    assert_eq!(third.attempt, 2);
}

async fn a_task_that_keeps_losing_its_lease_fails_the_sweep(db: Db) {
    let store = db.store;
    let id = queued_sweep(&store, 2, 1).await;
    let task = claim_task(&store, short(1)).await.unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    // The other task is claimable, but the sweep fails first.
    assert!(claim_task(&store, short(1)).await.is_none());
    let job = store.get_job(id).await.unwrap().unwrap();
    assert_eq!(job.status, JobStatus::Failed);
    assert!(job.error.unwrap().detail.contains("1 times"));
    assert!(
        !store
            .store_runs(&task, &[(0, "{}".to_owned())])
            .await
            .unwrap()
    );
}

async fn cancelling_a_sweep_between_runs_is_immediate(db: Db) {
    let store = db.store;
    let id = queued_sweep(&store, 4, 2).await;
    let task = claim_task(&store, LONG).await.unwrap();
    match store.request_cancel(id, Utc::now()).await.unwrap() {
        CancelOutcome::Cancelled(job) => assert_eq!(job.status, JobStatus::Cancelled),
        other => panic!("{other:?}"),
    }
    // The running task hears it at its next heartbeat and stores nothing.
    assert_eq!(
        store.task_heartbeat(&task, LONG.lease).await.unwrap(),
        Some(true)
    );
    assert!(
        !store
            .store_runs(&task, &[(0, "{}".to_owned())])
            .await
            .unwrap()
    );
    assert!(claim_task(&store, LONG).await.is_none());
    assert!(claim(&store, LONG).await.is_none());
}
