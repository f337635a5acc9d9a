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
//! A claim is a [`ClaimedJob`]; another kind of claimable task (a sweep
//! run) needs its own claim statement and an arm in [`Worker::run`], while
//! the lease loop ([`Worker::execute`]) is the same for every kind.

use std::sync::Arc;
use std::time::Duration;

use chrono::Utc;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing::Instrument;
use uuid::Uuid;

use super::blocking::spawn_blocking_in_span;
use super::{JobFailure, Jobs, RunControl};
use crate::solver::{self, BridgeCache, Control, SimulationOutput, SolveError};
use crate::spec::Spec;
use crate::store::{ClaimedJob, LeaseTerms, StoreError, StoredColumn, StoredSeries};

/// How often a running job's progress is written (at most).
pub const PROGRESS_PERIOD: Duration = Duration::from_millis(250);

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
                .watch_queue(move || waker.inner.wake.notify_one())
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

/// A run's output as the store keeps it.
struct Encoded {
    results: String,
    envelopes: String,
    series: Vec<StoredSeries>,
}

/// How a run ended, as far as the job's state is concerned.
enum Ending {
    Succeeded(Encoded),
    Cancelled,
    /// The server is stopping: back to the queue.
    Interrupted,
    Failed(JobFailure),
    /// Another worker holds the job now: nothing to record.
    LeaseLost,
}

impl Worker {
    async fn run(mut self) {
        tracing::debug!("worker started");
        loop {
            let jobs = self.jobs.clone();
            let wake = jobs.inner.wake.notified();
            tokio::pin!(wake);
            wake.as_mut().enable();
            if self.stopping() {
                break;
            }
            match self.jobs.store().claim_next(self.terms, Utc::now()).await {
                Ok(Some(job)) => {
                    self.run_job(job).await;
                    continue;
                }
                Ok(None) => {}
                Err(e) => tracing::error!(error = %e, "could not claim a job"),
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
        tracing::debug!("worker stopped");
    }

    fn stopping(&self) -> bool {
        *self.shutdown.borrow()
    }

    async fn run_job(&mut self, job: ClaimedJob) {
        let span = tracing::info_span!("job", job_id = %job.id, attempt = job.attempt);
        async {
            tracing::info!("job started");
            let ending = self.execute(&job).await;
            self.record(&job, ending).await;
        }
        .instrument(span)
        .await
    }

    /// Runs the solver and watches it: progress, cancel, shutdown.
    async fn execute(&mut self, job: &ClaimedJob) -> Ending {
        let spec: Spec = match serde_json::from_str(&job.spec) {
            Ok(spec) => spec,
            Err(e) => {
                return Ending::Failed(JobFailure {
                    title: "the stored spec could not be read".to_owned(),
                    detail: e.to_string(),
                });
            }
        };
        let control = Arc::new(RunControl::default());
        self.jobs
            .lock_running()
            .insert(job.id, Arc::clone(&control));
        let _registered = Registered {
            jobs: &self.jobs,
            id: job.id,
        };

        let callback_control = Arc::clone(&control);
        let bridges = Arc::clone(&self.bridges);
        let solve = spawn_blocking_in_span(tracing::Span::current(), move || {
            let mut progress = |fraction: f64| {
                callback_control.set_progress(fraction);
                if callback_control.stop_requested() {
                    Control::Stop
                } else {
                    Control::Continue
                }
            };
            let (bridge, origin) = bridges.get_or_prepare(&spec)?;
            solver::simulate_on(&bridge, origin, &spec, &mut progress)
        });
        tokio::pin!(solve);

        let lease = self.terms.lease;
        let beat_every = lease / 4;
        let mut ticker = tokio::time::interval(PROGRESS_PERIOD.min(beat_every));
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut written = 0.0;
        let mut last_beat = tokio::time::Instant::now();
        let mut interrupted = false;
        let mut deadline = None;
        let outcome = loop {
            tokio::select! {
                outcome = &mut solve => break Some(outcome),
                _ = ticker.tick() => {
                    let fraction = control.progress();
                    if fraction == written && last_beat.elapsed() < beat_every {
                        continue;
                    }
                    match self.heartbeat(job, fraction).await {
                        Beat::Held { cancel } => {
                            written = fraction;
                            last_beat = tokio::time::Instant::now();
                            if cancel {
                                control.request_stop();
                            }
                        }
                        Beat::Lost => {
                            tracing::warn!("the lease was lost (another worker may hold the job); stopping the run");
                            control.request_stop();
                            return Ending::LeaseLost;
                        }
                        Beat::Failed if last_beat.elapsed() >= lease => {
                            tracing::warn!("no heartbeat for a whole lease; giving the run up");
                            control.request_stop();
                            return Ending::LeaseLost;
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
                    tracing::warn!("the solver did not stop in time; giving the job back");
                    break None;
                }
            }
        };
        match outcome {
            None => Ending::Interrupted,
            Some(Ok(Ok(output))) => match encode_output(&output) {
                Ok(encoded) => Ending::Succeeded(encoded),
                Err(e) => Ending::Failed(JobFailure {
                    title: "the results could not be encoded".to_owned(),
                    detail: e.to_string(),
                }),
            },
            Some(Ok(Err(SolveError::Cancelled { .. }))) if interrupted => Ending::Interrupted,
            Some(Ok(Err(SolveError::Cancelled { step }))) => {
                tracing::info!(step, "solver stopped on request");
                Ending::Cancelled
            }
            Some(Ok(Err(e))) => Ending::Failed(failure_of(&e)),
            Some(Err(panic)) => Ending::Failed(JobFailure {
                title: "the solver crashed".to_owned(),
                detail: panic,
            }),
        }
    }

    /// Extends the lease and writes the progress.
    async fn heartbeat(&self, job: &ClaimedJob, fraction: f64) -> Beat {
        match self
            .jobs
            .store()
            .heartbeat(job.id, job.attempt, fraction, self.terms.lease)
            .await
        {
            Ok(Some(cancel)) => Beat::Held { cancel },
            Ok(None) => Beat::Lost,
            // A busy database must not stop the run while the lease lasts.
            Err(e) => {
                tracing::warn!(error = %e, "heartbeat failed");
                Beat::Failed
            }
        }
    }

    /// Writes how the run ended, retrying a busy database a few times. If
    /// it still fails the job stays `running` until its lease expires, and
    /// then another worker runs it again.
    async fn record(&self, job: &ClaimedJob, ending: Ending) {
        if matches!(ending, Ending::LeaseLost) {
            return;
        }
        let store = self.jobs.store();
        let mut delay = Duration::from_millis(100);
        for attempt in 1..=4 {
            let now = Utc::now();
            let written: Result<bool, StoreError> = match &ending {
                Ending::Succeeded(e) => {
                    store
                        .finish_succeeded(
                            job.id,
                            job.attempt,
                            &e.results,
                            &e.envelopes,
                            &e.series,
                            now,
                        )
                        .await
                }
                Ending::Cancelled => store.finish_cancelled(job.id, job.attempt, now).await,
                Ending::Interrupted => store.requeue(job.id, job.attempt, now).await,
                Ending::Failed(failure) => {
                    store.finish_failed(job.id, job.attempt, failure, now).await
                }
                Ending::LeaseLost => return,
            };
            match written {
                Ok(true) => {
                    match &ending {
                        Ending::Succeeded(_) => tracing::info!("job succeeded"),
                        Ending::Cancelled => tracing::info!("job cancelled"),
                        Ending::Interrupted => tracing::info!("job given back to the queue"),
                        Ending::Failed(f) => {
                            tracing::warn!(title = %f.title, detail = %f.detail, "job failed")
                        }
                        Ending::LeaseLost => {}
                    }
                    return;
                }
                Ok(false) => {
                    tracing::warn!("the job changed hands meanwhile; its ending is not recorded");
                    return;
                }
                Err(e) if attempt < 4 => {
                    tracing::warn!(error = %e, attempt, "could not record the job's ending; retrying");
                    tokio::time::sleep(delay).await;
                    delay *= 4;
                }
                Err(e) => {
                    tracing::error!(error = %e, "could not record the job's ending; it runs again once its lease expires");
                }
            }
        }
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
    id: Uuid,
}

impl Drop for Registered<'_> {
    fn drop(&mut self) {
        self.jobs.lock_running().remove(&self.id);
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

/// The index and envelopes as JSON text, the series as stored columns.
fn encode_output(output: &SimulationOutput) -> Result<Encoded, serde_json::Error> {
    let results = serde_json::to_string(&output.results)?;
    let envelopes = serde_json::to_string(&output.envelopes)?;
    let series = output
        .series
        .iter()
        .map(|s| {
            Ok(StoredSeries {
                name: s.name.clone(),
                unit: s.unit.clone(),
                t: s.t.clone(),
                columns: s
                    .columns
                    .iter()
                    .map(|c| {
                        Ok(StoredColumn {
                            label: c.label.clone(),
                            probe: c.probe.as_ref().map(serde_json::to_value).transpose()?,
                            values: c.values.clone(),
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
    })
}
