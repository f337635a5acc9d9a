//! The life of a job: submit, read, cancel, delete, retention, and the
//! worker pool that claims and runs queued jobs under leases. No numerics (that is
//! [`crate::solver`]) and no SQL (that is [`crate::store`]).

mod blocking;
mod error;
mod worker;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use chrono::Utc;
use tokio::sync::{Notify, watch};
use uuid::Uuid;

use crate::solver::output::{Column, Envelopes, Series};
use crate::spec::Spec;
use crate::store::{CancelOutcome, DeleteOutcome, Store, TaskPlan};
use crate::sweep;

pub use crate::store::{
    JobFailure, JobRecord, JobStatus, LeaseTerms, Page, StoreStats, StoredColumn, StoredSeries,
};
pub use error::JobError;
pub use worker::{WorkerPool, WorkerSettings};

/// How often retention looks for old finished jobs.
const RETENTION_PERIOD: std::time::Duration = std::time::Duration::from_secs(3600);

/// The job service: what the HTTP layer and the workers share.
#[derive(Debug, Clone)]
pub struct Jobs {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    store: Store,
    /// Wakes one idle worker when a job is submitted.
    wake: Notify,
    /// Counts the status changes made in this process (a job claimed, a
    /// job or sweep ended, a cancel): what the event streams wait on besides
    /// their poll (a sweep's first task making it `running` is not counted:
    /// its tasks are claimed every few ms).
    status_changes: watch::Sender<u64>,
    /// The runs this process is running.
    running: Mutex<HashMap<RunKey, Arc<RunControl>>>,
    /// When a worker of this process last ended the expired leases.
    last_expiry: Mutex<Option<std::time::Instant>>,
}

/// A job, or one task of a sweep job.
type RunKey = (Uuid, Option<u32>);

/// Shared between a worker and the solver's progress callback of one run.
#[derive(Debug, Default)]
struct RunControl {
    /// Completed fraction as `f64` bits.
    progress: AtomicU64,
    /// Set to make the next progress callback return `Control::Stop`.
    stop: AtomicBool,
}

impl RunControl {
    fn set_progress(&self, fraction: f64) {
        let fraction = if fraction.is_finite() {
            fraction.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.progress.store(fraction.to_bits(), Ordering::Relaxed);
    }

    fn progress(&self) -> f64 {
        f64::from_bits(self.progress.load(Ordering::Relaxed))
    }

    fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// What the solver's progress callback answers.
    fn control(&self) -> crate::solver::Control {
        if self.stop_requested() {
            crate::solver::Control::Stop
        } else {
            crate::solver::Control::Continue
        }
    }
}

impl Jobs {
    /// A job service over `store`.
    pub fn new(store: Store) -> Self {
        Jobs {
            inner: Arc::new(Inner {
                store,
                wake: Notify::new(),
                status_changes: watch::Sender::new(0),
                running: Mutex::new(HashMap::new()),
                last_expiry: Mutex::new(None),
            }),
        }
    }

    /// Whether the expired leases are due to be ended ([`Store::expire_leases`]):
    /// not in the last `every` by any worker of this process (a claim does
    /// not need it, and it costs writes). True marks them as ended now.
    fn expiry_due(&self, every: std::time::Duration) -> bool {
        let mut last = self
            .inner
            .last_expiry
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        let due = last.is_none_or(|at| at.elapsed() >= every);
        if due {
            *last = Some(std::time::Instant::now());
        }
        due
    }

    fn store(&self) -> &Store {
        &self.inner.store
    }

    /// Tells the event streams that a job's status changed in this process.
    fn status_changed(&self) {
        self.inner
            .status_changes
            .send_modify(|n| *n = n.wrapping_add(1));
    }

    /// Changes whenever a job's status changes in this process; a change
    /// made by another process shows only in the store.
    pub fn status_changes(&self) -> watch::Receiver<u64> {
        self.inner.status_changes.subscribe()
    }

    /// Queues a validated spec (stored as run: normalised), with the tasks
    /// of its runs when it is a sweep, and wakes a worker.
    pub async fn submit(&self, spec: &Spec) -> Result<JobRecord, JobError> {
        let spec_json =
            serde_json::to_string(spec).map_err(|e| JobError::Internal(e.to_string()))?;
        let plan = spec.sweep.is_some().then(|| TaskPlan {
            runs: count(sweep::run_count(spec)),
            tasks: sweep::tasks(spec)
                .into_iter()
                .map(|r| count(r.start)..count(r.end))
                .collect(),
        });
        let id = Uuid::new_v4();
        let job = self
            .store()
            .insert_job(
                id,
                spec.name.as_deref(),
                &spec_json,
                plan.as_ref(),
                Utc::now(),
            )
            .await?;
        tracing::info!(job_id = %id, runs = plan.as_ref().map(|p| p.runs), "job queued");
        self.inner.wake.notify_waiters();
        Ok(job)
    }

    /// One job.
    pub async fn get(&self, id: Uuid) -> Result<JobRecord, JobError> {
        self.store()
            .get_job(id)
            .await?
            .ok_or(JobError::NotFound(id))
    }

    /// Newest first, optionally of one status, below `before` (a `seq`).
    pub async fn list(
        &self,
        status: Option<JobStatus>,
        before: Option<i64>,
        limit: u32,
    ) -> Result<Page, JobError> {
        Ok(self.store().list_jobs(status, before, limit).await?)
    }

    /// Cancels a queued job, or makes a running one stop at its next
    /// progress callback. A finished job is a conflict.
    pub async fn cancel(&self, id: Uuid) -> Result<JobRecord, JobError> {
        match self.store().request_cancel(id, Utc::now()).await? {
            CancelOutcome::Cancelled(job) => {
                // A sweep between runs is cancelled at once; its runs in
                // this process stop now, those elsewhere at their heartbeat.
                self.stop_local_runs(id);
                self.status_changed();
                tracing::info!(job_id = %id, "job cancelled");
                Ok(job)
            }
            CancelOutcome::Requested(job) => {
                self.stop_local_runs(id);
                tracing::info!(job_id = %id, "cancel requested for a running job");
                Ok(job)
            }
            CancelOutcome::AlreadyFinished(status) => Err(JobError::Conflict(format!(
                "job {id} has already {}; there is nothing to cancel",
                finished_verb(status)
            ))),
            CancelOutcome::NotFound => Err(JobError::NotFound(id)),
        }
    }

    /// Deletes a finished job and its results; a queued or running job is a
    /// conflict (cancel it first).
    pub async fn delete(&self, id: Uuid) -> Result<(), JobError> {
        match self.store().delete_job(id).await? {
            DeleteOutcome::Deleted => {
                tracing::info!(job_id = %id, "job deleted");
                Ok(())
            }
            DeleteOutcome::NotFinished(status) => Err(JobError::Conflict(format!(
                "job {id} is {status}; cancel it and wait until it has finished before deleting it"
            ))),
            DeleteOutcome::NotFound => Err(JobError::NotFound(id)),
        }
    }

    /// The result index (JSON text) of a succeeded job.
    pub async fn results(&self, id: Uuid) -> Result<String, JobError> {
        self.ensure_succeeded(id).await?;
        self.store()
            .results_index(id)
            .await?
            .ok_or(JobError::NotFound(id))
    }

    /// The envelopes (JSON text) of a succeeded job.
    pub async fn envelopes(&self, id: Uuid) -> Result<String, JobError> {
        self.ensure_succeeded(id).await?;
        self.store()
            .envelopes(id)
            .await?
            .ok_or(JobError::NotFound(id))
    }

    /// One series of a succeeded job.
    pub async fn series(&self, id: Uuid, name: &str) -> Result<StoredSeries, JobError> {
        self.ensure_succeeded(id).await?;
        self.store()
            .series(id, name)
            .await?
            .ok_or_else(|| JobError::UnknownSeries {
                job: id,
                name: name.to_owned(),
            })
    }

    /// One series of a succeeded job, decoded for plotting, with the job's label.
    pub async fn plot_series(&self, id: Uuid, name: &str) -> Result<PlotInput<Series>, JobError> {
        let job = self.ensure_succeeded(id).await?;
        let stored =
            self.store()
                .series(id, name)
                .await?
                .ok_or_else(|| JobError::UnknownSeries {
                    job: id,
                    name: name.to_owned(),
                })?;
        Ok(PlotInput {
            label: label(&job),
            data: Series::try_from(stored)?,
        })
    }

    /// The envelopes of a succeeded job, decoded for plotting, with the job's label.
    pub async fn plot_envelopes(&self, id: Uuid) -> Result<PlotInput<Envelopes>, JobError> {
        let job = self.ensure_succeeded(id).await?;
        let text = self
            .store()
            .envelopes(id)
            .await?
            .ok_or(JobError::NotFound(id))?;
        Ok(PlotInput {
            label: label(&job),
            data: serde_json::from_str(&text)?,
        })
    }

    /// The report of a sweep job from the runs stored so far (any status),
    /// with its document: the stored one once it has succeeded.
    pub async fn sweep(&self, id: Uuid) -> Result<SweepState, JobError> {
        let job = self.get(id).await?;
        let spec: Spec = serde_json::from_str(&job.spec)?;
        let Some(runs) = job.runs.filter(|_| spec.sweep.is_some()) else {
            return Err(JobError::NotASweep(id));
        };
        let outcomes = self.stored_outcomes(id).await?;
        let runs_done = outcomes.len();
        let report = sweep::report(&spec, outcomes);
        let stored = match job.status {
            JobStatus::Succeeded => self.store().sweep_report(id).await?,
            _ => None,
        };
        let document = match stored {
            Some(text) => serde_json::from_str(&text)?,
            None => worker::sweep_document(&report, runs as usize, runs_done, None),
        };
        Ok(SweepState {
            label: label(&job),
            report,
            document,
        })
    }

    /// Every stored run of a sweep job, decoded.
    async fn stored_outcomes(&self, id: Uuid) -> Result<Vec<sweep::RunOutcome>, JobError> {
        let rows = self.store().sweep_rows(id).await?;
        Ok(rows
            .iter()
            .map(|(_, row)| serde_json::from_str(row))
            .collect::<Result<_, _>>()?)
    }

    /// Whether the store answers, how big it is and how deep the queue.
    pub async fn health(&self) -> Result<StoreStats, JobError> {
        Ok(self.store().stats().await?)
    }

    /// Deletes jobs that finished more than `age` ago, with their results.
    pub async fn purge_finished(&self, age: chrono::Duration) -> Result<u64, JobError> {
        let deleted = self
            .store()
            .delete_finished_before(Utc::now() - age)
            .await?;
        if deleted > 0 {
            tracing::info!(deleted, "retention: deleted old finished jobs");
        }
        Ok(deleted)
    }

    /// Purges finished jobs older than `days` now and every hour, until
    /// `shutdown` becomes true. Every process may run this: deleting is
    /// idempotent.
    pub fn start_retention(
        &self,
        days: u32,
        mut shutdown: tokio::sync::watch::Receiver<bool>,
    ) -> tokio::task::JoinHandle<()> {
        let jobs = self.clone();
        let age = chrono::Duration::days(i64::from(days));
        tokio::spawn(async move {
            let mut every = tokio::time::interval(RETENTION_PERIOD);
            loop {
                tokio::select! {
                    _ = every.tick() => {
                        if let Err(e) = jobs.purge_finished(age).await {
                            tracing::warn!(error = %e, "retention: could not delete old jobs");
                        }
                    }
                    changed = shutdown.changed() => {
                        if changed.is_err() || *shutdown.borrow() {
                            break;
                        }
                    }
                }
            }
        })
    }

    /// The job, if it has succeeded; a conflict otherwise.
    async fn ensure_succeeded(&self, id: Uuid) -> Result<JobRecord, JobError> {
        let job = self.get(id).await?;
        match job.status {
            JobStatus::Succeeded => Ok(job),
            status => Err(JobError::Conflict(format!(
                "job {id} is {status}: results exist only once it has succeeded"
            ))),
        }
    }

    /// Asks every run of job `id` in this process to stop.
    fn stop_local_runs(&self, id: Uuid) {
        for ((job, _), control) in self.lock_running().iter() {
            if *job == id {
                control.request_stop();
            }
        }
    }

    fn lock_running(&self) -> std::sync::MutexGuard<'_, HashMap<RunKey, Arc<RunControl>>> {
        // A panic while holding this lock cannot leave the map inconsistent.
        self.inner
            .running
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// A sweep job's report as far as its runs go.
#[derive(Debug, Clone)]
pub struct SweepState {
    /// The job's name, or its id (for plot titles).
    pub label: String,
    pub report: sweep::SweepReport,
    /// The body of `GET /v1/jobs/{id}/sweep`.
    pub document: serde_json::Value,
}

/// What a plot of a succeeded job is drawn from.
#[derive(Debug, Clone)]
pub struct PlotInput<T> {
    /// The job's name, or its id when it has none (for plot titles).
    pub label: String,
    pub data: T,
}

/// How a job is named to people: its `name`, else its id.
fn label(job: &JobRecord) -> String {
    job.name.clone().unwrap_or_else(|| job.id.to_string())
}

/// A stored series back in the solver's shape (the probes were stored as
/// JSON by the worker; failing to read them back is a broken store).
impl TryFrom<StoredSeries> for Series {
    type Error = JobError;
    fn try_from(s: StoredSeries) -> Result<Self, JobError> {
        let columns = s
            .columns
            .into_iter()
            .map(|c| {
                Ok(Column {
                    label: c.label,
                    probe: c.probe.map(serde_json::from_value).transpose()?,
                    values: c.values,
                })
            })
            .collect::<Result<Vec<_>, JobError>>()?;
        Ok(Series {
            name: s.name,
            unit: s.unit,
            t: s.t,
            columns,
        })
    }
}

/// A run count as the store keeps it (the spec's limits keep it far below).
fn count(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

fn finished_verb(status: JobStatus) -> &'static str {
    match status {
        JobStatus::Succeeded => "succeeded",
        JobStatus::Failed => "failed",
        JobStatus::Cancelled => "been cancelled",
        JobStatus::Queued | JobStatus::Running => "finished",
    }
}
