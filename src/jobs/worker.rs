//! The worker pool: N workers claim jobs atomically and run them under a
//! lease.
//!
//! Each worker registers for the wake-up before it looks for work, then
//! waits on the wake-up (a submit in this process, or PostgreSQL `NOTIFY`
//! from another), the poll interval and shutdown. While a job runs, the
//! solver is on the blocking pool and the worker's async loop (which the
//! solver cannot starve, also during assembly and eigenvalues) sends a
//! heartbeat: progress when it changed (at most every [`PROGRESS_PERIOD`])
//! and at least every lease/4, extending the lease. A heartbeat that
//! updates no row means another worker holds the job now: the run stops
//! and records nothing.
//!
//! A claim is a [`Claim`]: a job, or a task of a sweep (a few of its runs,
//! each stored as it finishes). Both run under the same lease loop
//! ([`Worker::supervise`]); a sweep job itself is claimed once all its
//! tasks are done, to build its report and rerun its deciding run.

use std::sync::Arc;
use std::time::Duration;

use chrono::Utc;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing::Instrument;

use super::blocking::spawn_blocking_in_span;
use super::{JobFailure, Jobs, RunControl, RunKey};
use crate::solver::{self, BridgeCache, Control, SimulationOutput, SolveError};
use crate::spec::Spec;
use crate::store::{
    ClaimedJob, ClaimedTask, LeaseTerms, Store, StoreError, StoredColumn, StoredResults,
    StoredSeries,
};
use crate::sweep;

/// How often a running job's progress is written (at most).
pub const PROGRESS_PERIOD: Duration = Duration::from_millis(250);

/// How long a finished sweep run waits for others to share its
/// transaction: runs of the modal recursion finish every few milliseconds,
/// and a transaction costs about as much as a run.
const COMMIT_WINDOW: Duration = Duration::from_millis(20);

/// How long a stopping worker waits for its solver to honour `Stop` before
/// giving the job back to the queue regardless.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(5);

/// Settings of the pool.
#[derive(Debug, Clone)]
pub struct WorkerSettings {
    /// Jobs run at once.
    pub workers: usize,
    /// How often idle workers look for work besides being woken.
    pub poll_interval: Duration,
    /// Prepared bridges shared by every worker.
    pub bridges: Arc<BridgeCache>,
    /// How long a claim holds a job without a heartbeat, and how many
    /// claims a job gets.
    pub lease: LeaseTerms,
}

/// The running workers.
#[derive(Debug)]
pub struct WorkerPool {
    handles: Vec<JoinHandle<()>>,
    /// The PostgreSQL `LISTEN` task, if any.
    listener: Option<JoinHandle<()>>,
}

impl WorkerPool {
    /// Starts `settings.workers` workers; they stop when `shutdown` becomes true.
    pub fn start(jobs: &Jobs, settings: WorkerSettings, shutdown: watch::Receiver<bool>) -> Self {
        let listener = if settings.workers > 0 {
            let waker = jobs.clone();
            jobs.store()
                .watch_queue(move || waker.inner.wake.notify_waiters())
        } else {
            None
        };
        let handles = (0..settings.workers)
            .map(|n| {
                let worker = Worker {
                    jobs: jobs.clone(),
                    poll_interval: settings.poll_interval,
                    bridges: Arc::clone(&settings.bridges),
                    terms: settings.lease,
                    shutdown: shutdown.clone(),
                };
                tokio::spawn(
                    worker
                        .run()
                        .instrument(tracing::info_span!("worker", worker = n)),
                )
            })
            .collect();
        WorkerPool { handles, listener }
    }

    /// Waits until every worker has stopped (after shutdown was signalled).
    pub async fn join(self) {
        for handle in self.handles {
            if let Err(e) = handle.await {
                tracing::error!(error = %e, "a worker ended abnormally");
            }
        }
        if let Some(listener) = self.listener {
            listener.abort();
        }
    }
}

struct Worker {
    jobs: Jobs,
    poll_interval: Duration,
    bridges: Arc<BridgeCache>,
    terms: LeaseTerms,
    shutdown: watch::Receiver<bool>,
}

/// What a worker holds: a job (a single run, or a sweep whose runs are all
/// done), or one task of a sweep.
enum Claim {
    Job(ClaimedJob),
    Task(ClaimedTask),
}

impl Claim {
    fn key(&self) -> RunKey {
        match self {
            Claim::Job(j) => (j.id, None),
            Claim::Task(t) => (t.job_id, Some(t.task)),
        }
    }
}

/// A run's output as the store keeps it.
struct Encoded {
    results: String,
    envelopes: String,
    series: Vec<StoredSeries>,
    /// A sweep's report (`GET /v1/jobs/{id}/sweep`).
    sweep: Option<String>,
}

/// How a job's run ended, as far as the job's state is concerned.
enum Ending {
    Succeeded(Box<Encoded>),
    Cancelled,
    /// The server is stopping: back to the queue.
    Interrupted,
    Failed(JobFailure),
    /// Another worker holds the job now: nothing to record.
    LeaseLost,
}

/// How supervising the blocking work of a claim ended.
enum Supervised<T> {
    /// The work returned; `interrupted` if the server asked it to stop;
    /// `unstored`: a sweep task's runs finished since its last store.
    Returned {
        value: T,
        interrupted: bool,
        unstored: Vec<StoredRun>,
    },
    Panicked(String),
    /// The server is stopping and the work did not stop in time.
    Abandoned,
    /// Another worker holds the claim now, or its results could not be
    /// stored: nothing more is recorded.
    LeaseLost,
}

/// A finished sweep run on its way from the solver to the store.
type StoredRun = (u32, String);

impl Worker {
    async fn run(mut self) {
        tracing::debug!("worker started");
        // The end of the last sweep task, if any: it runs once the next
        // claim is in, alongside that claim's work, so that the core does
        // not wait on the store between two tasks.
        let mut ending: Option<TaskEnd> = None;
        loop {
            let jobs = self.jobs.clone();
            let wake = jobs.inner.wake.notified();
            tokio::pin!(wake);
            wake.as_mut().enable();
            if self.stopping() {
                break;
            }
            let claimed = self.claim().await;
            match (claimed, ending.take()) {
                (Some(claim), Some(end)) => {
                    ending = tokio::join!(end, self.run_claim(claim)).1;
                    continue;
                }
                (Some(claim), None) => {
                    ending = self.run_claim(claim).await;
                    continue;
                }
                // Its end may make its sweep's job claimable: look again.
                (None, Some(end)) => {
                    end.await;
                    continue;
                }
                (None, None) => {}
            }
            tokio::select! {
                _ = &mut wake => {}
                _ = tokio::time::sleep(self.poll_interval) => {}
                changed = self.shutdown.changed() => {
                    // The sender is gone: nobody can stop us later, so stop now.
                    if changed.is_err() {
                        break;
                    }
                }
            }
        }
        if let Some(end) = ending {
            end.await;
        }
        tracing::debug!("worker stopped");
    }

    fn stopping(&self) -> bool {
        *self.shutdown.borrow()
    }

    /// A job first (single runs stay responsive during a long sweep), else a
    /// task of a sweep.
    async fn claim(&self) -> Option<Claim> {
        let store = self.jobs.store();
        if self.jobs.expiry_due(self.terms.lease / 4)
            && let Err(e) = store
                .expire_leases(self.terms.max_attempts, Utc::now())
                .await
        {
            tracing::error!(error = %e, "could not end the expired leases");
        }
        match store.claim_next(self.terms, Utc::now()).await {
            Ok(Some(job)) => {
                self.jobs.status_changed();
                return Some(Claim::Job(job));
            }
            Ok(None) => {}
            Err(e) => tracing::error!(error = %e, "could not claim a job"),
        }
        match store.claim_task(self.terms).await {
            Ok(task) => task.map(Claim::Task),
            Err(e) => {
                tracing::error!(error = %e, "could not claim a sweep task");
                None
            }
        }
    }

    /// Runs a claim; for a sweep task whose runs all finished, what is left
    /// of its end ([`end_task`]).
    async fn run_claim(&mut self, claim: Claim) -> Option<TaskEnd> {
        let span = match &claim {
            Claim::Job(j) => tracing::info_span!("job", job_id = %j.id, attempt = j.attempt),
            Claim::Task(t) => tracing::info_span!(
                "task", job_id = %t.job_id, task = t.task, attempt = t.attempt
            ),
        };
        let end = async {
            match &claim {
                Claim::Job(job) => {
                    tracing::info!("job started");
                    let ending = self.execute(&claim, job).await;
                    self.record(job, ending).await;
                    None
                }
                Claim::Task(task) => {
                    tracing::info!(runs = ?task.runs, "sweep task started");
                    self.execute_task(&claim, task).await
                }
            }
        }
        .instrument(span.clone())
        .await;
        end.map(|end| Box::pin(end.instrument(span)) as TaskEnd)
    }

    /// Runs a job: one simulation, or the end of a sweep (its report and
    /// the rerun of its deciding run with full outputs).
    async fn execute(&mut self, claim: &Claim, job: &ClaimedJob) -> Ending {
        let spec: Spec = match serde_json::from_str(&job.spec) {
            Ok(spec) => spec,
            Err(e) => return Ending::Failed(unreadable_spec(&e)),
        };
        let control = Arc::new(RunControl::default());
        let bridges = Arc::clone(&self.bridges);
        let callback_control = Arc::clone(&control);
        let work: Box<dyn FnOnce() -> Result<Encoded, SolveError> + Send> = if spec.sweep.is_some()
        {
            let outcomes = match self.jobs.stored_outcomes(job.id).await {
                Ok(outcomes) => outcomes,
                Err(e) => {
                    return Ending::Failed(JobFailure {
                        title: "the sweep's stored runs could not be read".to_owned(),
                        detail: e.to_string(),
                    });
                }
            };
            // The job's progress counts its runs, all done by now.
            control.set_progress(1.0);
            Box::new(move || {
                finish_sweep(&spec, outcomes, &bridges, &mut |_| {
                    callback_control.control()
                })
            })
        } else {
            Box::new(move || {
                let mut progress = |fraction: f64| {
                    callback_control.set_progress(fraction);
                    callback_control.control()
                };
                let (bridge, origin) = bridges.get_or_prepare(&spec)?;
                let output = solver::simulate_on(&bridge, origin, &spec, &mut progress)?;
                encode_output(output, None).map_err(|e| SolveError::ModelContract(e.to_string()))
            })
        };
        match self.supervise(claim, control, work, None).await {
            Supervised::Returned {
                value: Ok(encoded), ..
            } => Ending::Succeeded(Box::new(encoded)),
            Supervised::Returned {
                value: Err(SolveError::Cancelled { .. }),
                interrupted: true,
                ..
            }
            | Supervised::Abandoned => Ending::Interrupted,
            Supervised::Returned {
                value: Err(SolveError::Cancelled { step }),
                ..
            } => {
                tracing::info!(step, "solver stopped on request");
                Ending::Cancelled
            }
            Supervised::Returned { value: Err(e), .. } => Ending::Failed(failure_of(&e)),
            Supervised::Panicked(panic) => Ending::Failed(crashed(panic)),
            Supervised::LeaseLost => Ending::LeaseLost,
        }
    }

    /// Runs the runs of a sweep task not yet stored, storing them as they
    /// finish, and records how the task ended; for a task whose runs all
    /// finished, returns the rest of its end instead ([`end_task`]).
    async fn execute_task(&mut self, claim: &Claim, task: &ClaimedTask) -> Option<TaskEnd> {
        let store = self.jobs.store().clone();
        let spec: Spec = match serde_json::from_str(&task.spec) {
            Ok(spec) => spec,
            Err(e) => {
                self.fail_sweep(task, &unreadable_spec(&e)).await;
                return None;
            }
        };
        let stored = match store.runs_stored(task).await {
            Ok(stored) => stored,
            Err(e) => {
                tracing::warn!(error = %e, "could not read the task's stored runs; giving it back");
                retrying(|| store.requeue_task(task)).await;
                return None;
            }
        };
        let todo: Vec<u32> = task.runs.clone().filter(|r| !stored.contains(r)).collect();
        let spec = Arc::new(spec);
        let run_spec = Arc::clone(&spec);
        let control = Arc::new(RunControl::default());
        let callback_control = Arc::clone(&control);
        let bridges = Arc::clone(&self.bridges);
        let (sender, receiver) = tokio::sync::mpsc::unbounded_channel::<StoredRun>();
        let work = move || -> Result<(), (u32, SolveError)> {
            for run in todo {
                let outcome = sweep::run(&run_spec, run as usize, &bridges, &mut |_| {
                    callback_control.control()
                })
                .map_err(|e| (run, e))?;
                let row = serde_json::to_string(&outcome)
                    .map_err(|e| (run, SolveError::ModelContract(e.to_string())))?;
                // The receiver is gone only when the task was given up.
                if sender.send((run, row)).is_err() {
                    break;
                }
            }
            Ok(())
        };
        let mut ended = self.supervise(claim, control, work, Some(receiver)).await;
        if let Supervised::Returned {
            value, unstored, ..
        } = &mut ended
        {
            let unstored = std::mem::take(unstored);
            // Done: its last runs are stored and the task ended after the
            // next claim (see `run`), while that claim's work runs.
            if value.is_ok() {
                return Some(Box::pin(end_task(store, task.clone(), unstored)));
            }
            if !self.store_runs(claim, unstored).await {
                ended = Supervised::LeaseLost;
            }
        }
        let written = match ended {
            Supervised::Returned { value: Ok(()), .. } => {
                unreachable!("a finished task returned above")
            }
            Supervised::Returned {
                value: Err((_, SolveError::Cancelled { .. })),
                interrupted: true,
                ..
            }
            | Supervised::Abandoned => {
                tracing::info!("sweep task given back to the queue");
                retrying(|| store.requeue_task(task)).await
            }
            // The job was cancelled, or failed elsewhere: nothing to add.
            Supervised::Returned {
                value: Err((_, SolveError::Cancelled { .. })),
                ..
            }
            | Supervised::LeaseLost => Some(true),
            Supervised::Returned {
                value: Err((run, e)),
                ..
            } => {
                let mut failure = failure_of(&e);
                failure.detail = format!(
                    "{}: {}",
                    sweep::run_label(&spec, run as usize),
                    failure.detail
                );
                tracing::warn!(title = %failure.title, detail = %failure.detail, "a sweep run failed");
                self.fail_sweep(task, &failure).await
            }
            Supervised::Panicked(panic) => self.fail_sweep(task, &crashed(panic)).await,
        };
        if written == Some(false) {
            tracing::warn!("the task changed hands meanwhile; its ending is not recorded");
        }
        None
    }

    /// Fails a task's sweep job ([`crate::store::Store::fail_sweep`]).
    async fn fail_sweep(&self, task: &ClaimedTask, failure: &JobFailure) -> Option<bool> {
        let written = retrying(|| self.jobs.store().fail_sweep(task, failure, Utc::now())).await;
        if written == Some(true) {
            self.jobs.status_changed();
        }
        written
    }

    /// Runs `work` on the blocking pool and watches it: heartbeats (with
    /// the progress of a job), cancel, shutdown, and the finished runs of a
    /// sweep task, stored within [`COMMIT_WINDOW`] of finishing (those
    /// finished meanwhile in the same transaction).
    async fn supervise<T: Send + 'static>(
        &mut self,
        claim: &Claim,
        control: Arc<RunControl>,
        work: impl FnOnce() -> T + Send + 'static,
        mut runs: Option<tokio::sync::mpsc::UnboundedReceiver<StoredRun>>,
    ) -> Supervised<T> {
        self.jobs
            .lock_running()
            .insert(claim.key(), Arc::clone(&control));
        let _registered = Registered {
            jobs: &self.jobs,
            key: claim.key(),
        };
        let solve = spawn_blocking_in_span(tracing::Span::current(), work);
        tokio::pin!(solve);

        let lease = self.terms.lease;
        let beat_every = lease / 4;
        let mut ticker = tokio::time::interval(PROGRESS_PERIOD.min(beat_every));
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut written = f64::NAN;
        let mut last_beat = tokio::time::Instant::now();
        let mut interrupted = false;
        let mut deadline = None;
        let mut pending = Vec::new();
        let mut commit_at = None;
        loop {
            tokio::select! {
                outcome = &mut solve => {
                    // With the runs sent just before the work returned.
                    let unstored = match runs.as_mut() {
                        Some(receiver) => waiting(receiver, std::mem::take(&mut pending)),
                        None => Vec::new(),
                    };
                    return match outcome {
                        Ok(value) => Supervised::Returned { value, interrupted, unstored },
                        Err(panic) => {
                            if !unstored.is_empty() && !self.store_runs(claim, unstored).await {
                                return Supervised::LeaseLost;
                            }
                            Supervised::Panicked(panic)
                        }
                    };
                }
                Some(run) = next_run(&mut runs) => {
                    pending.push(run);
                    commit_at.get_or_insert(tokio::time::Instant::now() + COMMIT_WINDOW);
                }
                _ = tokio::time::sleep_until(commit_at.unwrap_or_else(tokio::time::Instant::now)),
                    if commit_at.is_some() => {
                    commit_at = None;
                    let receiver = runs.as_mut().expect("runs are pending");
                    let finished = waiting(receiver, std::mem::take(&mut pending));
                    if !self.store_runs(claim, finished).await {
                        control.request_stop();
                        return Supervised::LeaseLost;
                    }
                }
                _ = ticker.tick() => {
                    let fraction = control.progress();
                    if fraction == written && last_beat.elapsed() < beat_every {
                        continue;
                    }
                    match self.heartbeat(claim, fraction).await {
                        Beat::Held { cancel } => {
                            written = fraction;
                            last_beat = tokio::time::Instant::now();
                            if cancel {
                                control.request_stop();
                            }
                        }
                        Beat::Lost => {
                            tracing::warn!("the lease was lost (another worker may hold the work); stopping");
                            control.request_stop();
                            return Supervised::LeaseLost;
                        }
                        Beat::Failed if last_beat.elapsed() >= lease => {
                            tracing::warn!("no heartbeat for a whole lease; giving the run up");
                            control.request_stop();
                            return Supervised::LeaseLost;
                        }
                        Beat::Failed => {}
                    }
                }
                _ = self.shutdown.changed(), if !interrupted => {
                    tracing::info!("stopping: asking the solver to stop");
                    interrupted = true;
                    control.request_stop();
                    deadline = Some(Box::pin(tokio::time::sleep(SHUTDOWN_GRACE)));
                }
                _ = async { deadline.as_mut().expect("set with interrupted").await }, if deadline.is_some() => {
                    tracing::warn!("the solver did not stop in time; giving the work back");
                    return Supervised::Abandoned;
                }
            }
        }
    }

    /// Stores finished sweep runs; `false` when the task is no longer this
    /// attempt's (or the job no longer running), or the store keeps
    /// refusing (the runs are then redone after the lease expires).
    async fn store_runs(&self, claim: &Claim, runs: Vec<StoredRun>) -> bool {
        let Claim::Task(task) = claim else {
            return false;
        };
        store_runs(self.jobs.store(), task, &runs).await
    }

    /// Extends the lease (and writes a job's progress).
    async fn heartbeat(&self, claim: &Claim, fraction: f64) -> Beat {
        let store = self.jobs.store();
        let beat = match claim {
            Claim::Job(job) => {
                store
                    .heartbeat(job.id, job.attempt, fraction, self.terms.lease)
                    .await
            }
            Claim::Task(task) => store.task_heartbeat(task, self.terms.lease).await,
        };
        match beat {
            Ok(Some(cancel)) => Beat::Held { cancel },
            Ok(None) => Beat::Lost,
            // A busy database must not stop the run while the lease lasts.
            Err(e) => {
                tracing::warn!(error = %e, "heartbeat failed");
                Beat::Failed
            }
        }
    }

    /// Writes how a job ended, retrying a busy database a few times. If
    /// it still fails the job stays `running` until its lease expires, and
    /// then another worker runs it again.
    async fn record(&self, job: &ClaimedJob, ending: Ending) {
        let store = self.jobs.store();
        let written = match &ending {
            Ending::Succeeded(e) => {
                let results = StoredResults {
                    results: &e.results,
                    envelopes: &e.envelopes,
                    series: &e.series,
                    sweep: e.sweep.as_deref(),
                };
                retrying(|| store.finish_succeeded(job.id, job.attempt, &results, Utc::now())).await
            }
            Ending::Cancelled => {
                retrying(|| store.finish_cancelled(job.id, job.attempt, Utc::now())).await
            }
            Ending::Interrupted => {
                retrying(|| store.requeue(job.id, job.attempt, Utc::now())).await
            }
            Ending::Failed(failure) => {
                retrying(|| store.finish_failed(job.id, job.attempt, failure, Utc::now())).await
            }
            Ending::LeaseLost => return,
        };
        match written {
            Some(true) => {
                self.jobs.status_changed();
                match &ending {
                    Ending::Succeeded(_) => tracing::info!("job succeeded"),
                    Ending::Cancelled => tracing::info!("job cancelled"),
                    Ending::Interrupted => tracing::info!("job given back to the queue"),
                    Ending::Failed(f) => {
                        tracing::warn!(title = %f.title, detail = %f.detail, "job failed")
                    }
                    Ending::LeaseLost => {}
                }
            }
            Some(false) => {
                tracing::warn!("the job changed hands meanwhile; its ending is not recorded")
            }
            None => tracing::error!(
                "could not record the job's ending; it runs again once its lease expires"
            ),
        }
    }
}

/// Runs a store write, retrying a busy database three times (0.1, 0.4,
/// 1.6 s apart). `None` when every try failed.
async fn retrying<F, Fut>(mut write: F) -> Option<bool>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<bool, StoreError>>,
{
    let mut delay = Duration::from_millis(100);
    for attempt in 1..=4 {
        match write().await {
            Ok(done) => return Some(done),
            Err(e) if attempt < 4 => {
                tracing::warn!(error = %e, attempt, "a store write failed; retrying");
                tokio::time::sleep(delay).await;
                delay *= 4;
            }
            Err(e) => tracing::error!(error = %e, "a store write failed"),
        }
    }
    None
}

/// The next finished run of a sweep task; never for a job.
async fn next_run(
    runs: &mut Option<tokio::sync::mpsc::UnboundedReceiver<StoredRun>>,
) -> Option<StoredRun> {
    match runs {
        Some(receiver) => receiver.recv().await,
        None => std::future::pending().await,
    }
}

/// Stores finished sweep runs (see [`Worker::store_runs`]).
async fn store_runs(store: &Store, task: &ClaimedTask, runs: &[StoredRun]) -> bool {
    let stored = retrying(|| store.store_runs(task, runs)).await == Some(true);
    if stored {
        for (run, _) in runs {
            tracing::debug!(run, "sweep run stored");
        }
    }
    stored
}

/// The end of a task whose runs all finished: its last runs stored, then
/// the task marked done (nothing, if the attempt lost the task).
async fn end_task(store: Store, task: ClaimedTask, runs: Vec<StoredRun>) {
    if !store_runs(&store, &task, &runs).await {
        return;
    }
    let done = retrying(|| store.finish_task(&task)).await;
    tracing::info!("sweep task done");
    if done == Some(false) {
        tracing::warn!("the task changed hands meanwhile; its ending is not recorded");
    }
}

/// What is left of a finished sweep task once its runs are done:
/// [`end_task`].
type TaskEnd = std::pin::Pin<Box<dyn std::future::Future<Output = ()> + Send>>;

/// `runs` and every run already waiting in `receiver`.
fn waiting(
    receiver: &mut tokio::sync::mpsc::UnboundedReceiver<StoredRun>,
    mut runs: Vec<StoredRun>,
) -> Vec<StoredRun> {
    while let Ok(run) = receiver.try_recv() {
        runs.push(run);
    }
    runs
}

/// The end of a sweep: its report from the stored runs, and the deciding
/// run again with every output, as the job's results.
fn finish_sweep(
    spec: &Spec,
    outcomes: Vec<sweep::RunOutcome>,
    bridges: &BridgeCache,
    control: &mut dyn FnMut(f64) -> Control,
) -> Result<Encoded, SolveError> {
    let runs = outcomes.len();
    let report = sweep::report(spec, outcomes);
    let Some((check, run)) = sweep::deciding_run(spec, &report) else {
        return Err(SolveError::ModelContract(
            "a finished sweep has no run to keep".into(),
        ));
    };
    let output = sweep::deciding_output(spec, &run, bridges, control)?;
    let document = sweep_document(
        &report,
        runs,
        runs,
        Some(ResultsRun {
            check,
            train: &run.label,
            speed_kmh: run.speed_kmh,
        }),
    );
    encode_output(output, Some(document)).map_err(|e| SolveError::ModelContract(e.to_string()))
}

/// Which run's histories the results of a finished sweep are.
#[derive(serde::Serialize)]
pub(super) struct ResultsRun<'a> {
    pub check: &'a str,
    pub train: &'a str,
    pub speed_kmh: f64,
}

/// The body of `GET /v1/jobs/{id}/sweep`: the report with the run counts
/// and, once finished, which run the job's results hold.
pub(super) fn sweep_document(
    report: &sweep::SweepReport,
    runs: usize,
    runs_done: usize,
    results_run: Option<ResultsRun<'_>>,
) -> serde_json::Value {
    let mut document = serde_json::json!({
        "runs": runs,
        "runs_done": runs_done,
        "results_run": results_run,
    });
    if let (Some(map), Ok(serde_json::Value::Object(report))) =
        (document.as_object_mut(), serde_json::to_value(report))
    {
        map.extend(report);
    }
    document
}

fn unreadable_spec(e: &serde_json::Error) -> JobFailure {
    JobFailure {
        title: "the stored spec could not be read".to_owned(),
        detail: e.to_string(),
    }
}

fn crashed(panic: String) -> JobFailure {
    JobFailure {
        title: "the solver crashed".to_owned(),
        detail: panic,
    }
}

/// What a heartbeat found.
enum Beat {
    /// The lease was extended; whether a cancel was requested.
    Held { cancel: bool },
    /// No row matched: the attempt no longer owns the job.
    Lost,
    /// The database did not answer.
    Failed,
}

/// Removes a run from the registry when it ends, however it ends.
struct Registered<'a> {
    jobs: &'a Jobs,
    key: RunKey,
}

impl Drop for Registered<'_> {
    fn drop(&mut self) {
        self.jobs.lock_running().remove(&self.key);
    }
}

/// A solver error as the job resource shows it. Every one is fatal: the
/// same spec would fail the same way again.
fn failure_of(e: &SolveError) -> JobFailure {
    let title = match e {
        SolveError::Diverged { .. } => "the response diverged",
        SolveError::Factorization(_) => "the system matrix could not be factorised",
        _ => "the simulation failed",
    };
    JobFailure {
        title: title.to_owned(),
        detail: e.to_string(),
    }
}

/// The index and envelopes as JSON text, the series as stored columns
/// (moved, not copied: they can be tens of MB).
fn encode_output(
    output: SimulationOutput,
    sweep: Option<serde_json::Value>,
) -> Result<Encoded, serde_json::Error> {
    let results = serde_json::to_string(&output.results)?;
    let envelopes = serde_json::to_string(&output.envelopes)?;
    let series = output
        .series
        .into_iter()
        .map(|s| {
            Ok(StoredSeries {
                name: s.name,
                unit: s.unit,
                t: s.t,
                columns: s
                    .columns
                    .into_iter()
                    .map(|c| {
                        Ok(StoredColumn {
                            label: c.label,
                            probe: c.probe.as_ref().map(serde_json::to_value).transpose()?,
                            values: c.values,
                        })
                    })
                    .collect::<Result<Vec<_>, serde_json::Error>>()?,
            })
        })
        .collect::<Result<Vec<_>, serde_json::Error>>()?;
    Ok(Encoded {
        results,
        envelopes,
        series,
        sweep: sweep.map(|s| s.to_string()),
    })
}
