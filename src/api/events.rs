//! `GET /v1/jobs/{id}/events`: a job's status and progress, live, as
//! server-sent events.
//!
//! The stream reads the store (so it works whichever process runs the job,
//! on either store) every [`POLL`], and at once when a job's status
//! changes in this process (a job claimed, ended or cancelled here), and
//! sends a `progress` event whenever the job's revision has moved; at a
//! terminal state it sends a `status` event and ends. Event ids are the
//! job's revision, which only rises: a client reconnecting with
//! `Last-Event-ID` gets only what changed since.

use std::convert::Infallible;
use std::time::Duration;

use axum::extract::State;
use axum::http::{HeaderMap, Method};
use axum::response::sse::{Event, KeepAlive, Sse};
use futures_util::Stream;
use serde_json::json;
use uuid::Uuid;

use super::extract::ApiPath;
use super::{ApiError, AppState, Route, route};
use crate::jobs::{JobError, JobRecord, Jobs};

/// How often the store is read for a change made by any process.
const POLL: Duration = Duration::from_millis(250);

/// How often a comment keeps an idle connection open.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

pub(super) fn routes() -> Vec<Route> {
    vec![route(Method::GET, "/v1/jobs/{id}/events", events)]
}

/// `GET /v1/jobs/{id}/events`: 404 for an unknown job, else the stream.
async fn events(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    headers: HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let job = state.jobs.get(id).await?;
    let seen = headers
        .get("last-event-id")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<i64>().ok());
    let watch = Watch {
        changes: state.jobs.status_changes(),
        jobs: state.jobs.clone(),
        id,
        seen,
        next: Some(job),
        done: false,
    };
    let stream = futures_util::stream::unfold(watch, |mut watch| async move {
        watch.next_event().await.map(|event| (Ok(event), watch))
    });
    Ok(Sse::new(stream).keep_alive(KeepAlive::new().interval(KEEP_ALIVE)))
}

/// One client's view of one job.
struct Watch {
    jobs: Jobs,
    changes: tokio::sync::watch::Receiver<u64>,
    id: Uuid,
    /// The revision the client has seen.
    seen: Option<i64>,
    /// A record already read and not yet looked at.
    next: Option<JobRecord>,
    done: bool,
}

impl Watch {
    /// The next event, once there is one; `None` ends the stream.
    async fn next_event(&mut self) -> Option<Event> {
        if self.done {
            return None;
        }
        loop {
            let job = match self.next.take() {
                Some(job) => job,
                None => {
                    tokio::select! {
                        () = tokio::time::sleep(POLL) => {}
                        changed = self.changes.changed() => {
                            // The job service is gone: poll only.
                            if changed.is_err() {
                                tokio::time::sleep(POLL).await;
                            }
                        }
                    }
                    match self.jobs.get(self.id).await {
                        Ok(job) => job,
                        // Deleted meanwhile: nothing more will happen.
                        Err(JobError::NotFound(_)) => return None,
                        Err(e) => {
                            tracing::warn!(job_id = %self.id, error = %e, "event stream: cannot read the job");
                            continue;
                        }
                    }
                }
            };
            let new = self.seen.is_none_or(|seen| job.revision > seen);
            if job.status.is_finished() {
                self.done = true;
                return new.then(|| event("status", &job));
            }
            if new {
                self.seen = Some(job.revision);
                return Some(event("progress", &job));
            }
        }
    }
}

/// `{status, progress}` under `name`, with the revision as its id.
fn event(name: &str, job: &JobRecord) -> Event {
    Event::default()
        .event(name)
        .id(job.revision.to_string())
        .data(json!({ "status": job.status, "progress": job.progress }).to_string())
}
