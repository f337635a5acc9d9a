//! The worker pool: N workers claim queued jobs atomically and run them.
//!
//! Each worker registers for the wake-up before it looks for work, then
//! waits on the wake-up, the poll interval and shutdown. While a job runs,
//! the worker writes its progress (at most every [`PROGRESS_PERIOD`]) and
//! forwards cancel requests to the solver's progress callback.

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
use crate::store::{ClaimedJob, StoreError, StoredColumn, StoredSeries};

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
}

/// The running workers.
#[derive(Debug)]
pub struct WorkerPool {
    handles: Vec<JoinHandle<()>>,
}

impl WorkerPool {
    /// Starts `settings.workers` workers; they stop when `shutdown` becomes true.
    pub fn start(jobs: &Jobs, settings: WorkerSettings, shutdown: watch::Receiver<bool>) -> Self {
        let handles = (0..settings.workers)
            .map(|n| {
                let worker = Worker {
                    jobs: jobs.clone(),
                    poll_interval: settings.poll_interval,
                    bridges: Arc::clone(&settings.bridges),
                    shutdown: shutdown.clone(),
                };
                tokio::spawn(
                    worker
                        .run()
                        .instrument(tracing::info_span!("worker", worker = n)),
                )
            })
            .collect();
        WorkerPool { handles }
    }

    /// Waits until every worker has stopped (after shutdown was signalled).
    pub async fn join(self) {
        for handle in self.handles {
            if let Err(e) = handle.await {
                tracing::error!(error = %e, "a worker ended abnormally");
            }
        }
    }
}

struct Worker {
    jobs: Jobs,
    poll_interval: Duration,
    bridges: Arc<BridgeCache>,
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
            match self.jobs.store().claim_next(Utc::now()).await {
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

        let mut ticker = tokio::time::interval(PROGRESS_PERIOD);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut written = 0.0;
        let mut interrupted = false;
        let mut deadline = None;
        let outcome = loop {
            tokio::select! {
                outcome = &mut solve => break Some(outcome),
                _ = ticker.tick() => {
                    let fraction = control.progress();
                    if fraction != written {
                        written = fraction;
                        self.write_progress(job, fraction, &control).await;
                    }
                }
                _ = self.shutdown.changed(), if !interrupted => {
                    tracing::info!("server stopping: asking the solver to stop");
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

    async fn write_progress(&self, job: &ClaimedJob, fraction: f64, control: &RunControl) {
        match self
            .jobs
            .store()
            .write_progress(job.id, job.attempt, fraction, Utc::now())
            .await
        {
            Ok(Some(true)) => control.request_stop(),
            Ok(Some(false)) => {}
            Ok(None) => {
                tracing::warn!("the job is no longer this attempt's; stopping the solver");
                control.request_stop();
            }
            // Progress is advisory: a busy database must not stop the run.
            Err(e) => tracing::warn!(error = %e, "could not write progress"),
        }
    }

    /// Writes how the run ended, retrying a busy database a few times. If
    /// it still fails the job stays `running` and the next start re-queues it.
    async fn record(&self, job: &ClaimedJob, ending: Ending) {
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
                    tracing::error!(error = %e, "could not record the job's ending; it stays running until the next start");
                }
            }
        }
    }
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
